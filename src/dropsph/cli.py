"""Command-line interface: ``dropsph cases | run | validate``; a thin layer on the Python API."""

from __future__ import annotations

import argparse
import sys
import tomllib
from pathlib import Path

from . import __version__, cases
from .config import CaseError, apply_override, load, validate


def _resolve(spec: str) -> dict:
    """A case file path or a built-in case name, as a dict."""
    if spec.endswith(".toml") or Path(spec).exists():
        return load(spec)
    if spec in cases.names():
        return tomllib.loads(cases.text(spec))
    raise CaseError(f"unknown case '{spec}' (not a file; built-in cases: {', '.join(cases.names())})")


def _cmd_cases(args) -> int:
    for name in cases.names():
        desc = tomllib.loads(cases.text(name)).get("description", "")
        print(f"{name:24s} {desc}")
    return 0


def _cmd_run(args) -> int:
    from .runner import run_case

    data = _resolve(args.case)
    for s in args.set or []:
        apply_override(data, s)
    case = validate(data)
    out = Path(args.out) if args.out else Path("runs") / f"{case.name}-{case.model}"
    res = run_case(case, out, progress=not args.quiet and sys.stderr.isatty())
    s = res.summary
    print(f"run folder: {res.folder}")
    print(f"figure:     {res.folder / 'history.png'}")
    for key in ("heatup_time_s", "evaporation_constant_m2_s", "evaporated_mass_kg_m2", "final_T_surface_K", "wall_s"):
        if key in s and s[key] == s[key]:  # skip NaN (not defined for this case)
            print(f"{key:26s} {s[key]:.6g}")
    return 0


def _cmd_validate(args) -> int:
    from .validation import validate_fig1

    if args.which != "fig1":
        raise CaseError(f"unknown validation '{args.which}' (available: fig1)")
    res = [float(r) for r in args.resolutions.split(",")] if args.resolutions else None
    record = validate_fig1(args.out, resolutions=res, progress=not args.quiet and sys.stderr.isatty(), overrides=args.set or [])
    for c in record["checks"]:
        print(f"{'PASS' if c['passed'] else 'FAIL'}  {c['name']:45s} measured {c['measured']:.4g}  limit {c['limit']:g}")
    for name, rows in record.get("resolution_study", {}).items():
        for r in rows:
            devs = ", ".join(f"{k} {v:.4g}" for k, v in r.items() if k not in ("resolution", "particles", "wall_s"))
            print(f"      {name} resolution {r['resolution']:g} ({r['particles']} particles): {devs}")
    print(f"figure: {record['figure']}")
    print(f"record: {Path(args.out) / 'validation.json'}")
    return 0 if record["passed"] else 1


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="dropsph", description="Single-droplet drying with SPH.")
    parser.add_argument("--version", action="version", version=f"dropsph {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("cases", help="list the built-in cases").set_defaults(func=_cmd_cases)
    p = sub.add_parser("run", help="run a built-in case or a case file")
    p.add_argument("case", help="built-in case name or path to a TOML case file")
    p.add_argument("--out", help="run folder (default runs/<case>-<model>)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a case key, e.g. gas.temperature_K=350")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_run)
    p = sub.add_parser("validate", help="validate SPH against the 1-D model (fig1)")
    p.add_argument("which", help="fig1")
    p.add_argument("--out", default="results/validate-fig1", help="output folder")
    p.add_argument("--resolutions", help="comma-separated extra SPH resolutions in particles per radius, e.g. 8,10,14")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a key in all three cases")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_validate)
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except CaseError as err:
        print(f"dropsph: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
