"""Command-line interface: ``dropsph cases | run | sweep | ensemble | validate | figure | compare | calibrate | rve | movie``; a thin
layer on the Python API (the analysis commands are in :mod:`dropsph.commands`)."""

from __future__ import annotations

import argparse
import os
import sys
import tomllib
from pathlib import Path

from . import cases
from .config import CaseError, apply_override, overrides_of, resolve
from .failures import Interrupted, NumericalFailure
from .version import __version__

# the numerical modules are imported by the commands that need them: ``dropsph --help`` and
# ``dropsph cases`` start without them


EXIT_INTERRUPTED = 4  # stopped by SIGTERM or SIGINT with a checkpoint: --resume continues
EXIT_BROKEN_PIPE = 141  # 128 + SIGPIPE: stdout was closed by its reader (a shell pipeline's head)


def _cmd_cases(args) -> int:
    if args.reference:
        from .scenarios import reference

        print(reference(), end="")
        return 0
    names = cases.names()
    width = max(len(n) for n in names) + 1
    for name in names:
        desc = tomllib.loads(cases.text(name)).get("description", "")
        print(f"{name:{width}s} {desc}")
    return 0


def _cmd_run(args) -> int:
    from .runner import resume_case, run_case
    from .scenarios import read_case_file, scenario_of, validate

    progress = not args.quiet and sys.stderr.isatty()
    if args.resume:
        if args.case or args.set or args.out or args.force:
            raise CaseError("--resume DIR takes no case, --set, --out or --force (the run folder holds its case)")
        res = resume_case(args.resume, progress=progress)
        case = read_case_file(res.folder / "config.toml")
    else:
        if not args.case:
            raise CaseError("run needs a case (built-in name or case file) or --resume DIR")
        data = resolve(args.case)
        for s in args.set or []:
            apply_override(data, s)
        case = validate(data)
        out = Path(args.out) if args.out else Path("runs") / f"{case.name}-{case.model}"
        res = run_case(case, out, progress=progress, force=args.force)
    s, sc = res.summary, scenario_of(case)
    print(f"run folder: {res.folder}")
    print(f"figure:     {res.folder / 'history.png'}")
    for product in sc.products:
        print(f"snapshots:  {res.folder / product}")
    for key in sc.summary_keys:
        if key in s and s[key] == s[key]:  # skip NaN (not defined for this case)
            print(f"{key:26s} {s[key]:.6g}")
    return 0


def _cmd_sweep(args) -> int:
    from .sweep import run_sweep, sweep_folder

    rows = run_sweep(args.sweep, args.out, scheduler=args.scheduler, workers=args.workers)
    out = sweep_folder(args.sweep, args.out)
    failed = [r for r in rows if r["status"] != "ok"]
    print(f"{len(rows) - len(failed)} of {len(rows)} runs finished; table: {out / 'sweep.csv'}")
    if (out / "sweep.png").exists():
        print(f"figure: {out / 'sweep.png'}")
    return 1 if failed else 0


def _count(name: str, text: str) -> int:
    """The whole number of an integer option, else a one-line CaseError."""
    try:
        return int(text, 10)
    except (TypeError, ValueError):
        raise CaseError(f"{name}: must be a whole number, got '{text}'") from None


def _cmd_ensemble(args) -> int:
    from .scenarios import scenario_of, validate
    from .ensemble import run_ensemble

    members = _count("--members", args.members)
    workers = _count("--workers", args.workers)
    record = run_ensemble(args.case, members, args.out, overrides=overrides_of(args.set), scheduler=args.scheduler,
                          workers=workers)
    folder = Path(record["figure"]).parent
    print(f"{record['finished']} of {record['members']} members finished; table: {folder / 'ensemble.csv'}")
    for key in scenario_of(validate(record["case_data"])).summary_keys:
        d = record["summary"].get(key)
        if d and d["n"] >= 2:
            print(f"{key:26s} {d['mean']:.5g}  95 % CI [{d['ci95'][0]:.5g}, {d['ci95'][1]:.5g}]  (n = {d['n']})")
    print(f"record: {folder / 'ensemble.json'}")
    print(f"figure: {record['figure']}")
    return 1 if record["failed"] else 0


def _ensemble_options(args, default_members: str = "8") -> tuple[int, int]:
    """``--members`` (default 8; 4 for suspension3d) and ``--workers`` (default 2) of the ensemble
    validations, checked with their ``--set`` options before anything runs."""
    if args.resolutions:
        raise CaseError(f"validate {args.which}: --resolutions does not apply (use --set geometry.spacing_m=...)")
    members = _count("--members", args.members or default_members)  # its range: dropsph.ensemble.member_cases, before any write
    workers = _count("--workers", args.workers or "2")
    if workers < 1:
        raise CaseError(f"--workers: must be >= 1, got {workers}")
    for s in args.set or []:
        apply_override({}, s)  # a malformed --set is refused before anything runs
    return members, workers


def _report_claims(claims, record, out) -> int:
    """Print a study's reported claims (HOLDS/NOT), its checks and its record; the exit status of its checks."""
    from .suspension_validation import check_line

    for c in claims:
        print(check_line(c).replace("PASS  ", "HOLDS ", 1).replace("FAIL  ", "NOT   ", 1))
    for c in record["checks"]:
        print(check_line(c))
    print(f"record: {Path(out) / 'validation.json'}")
    return 0 if record["passed"] else 1


def _cmd_validate(args) -> int:
    from .validation import validate_fig1

    if args.reuse and args.which != "regime":
        raise CaseError(f"validate {args.which}: --reuse applies to the regime validation only")
    if args.which == "suspension":
        from .suspension_validation import check_line, validate_suspension

        members, workers = _ensemble_options(args)
        args.out = args.out or "results/validate-suspension"
        record = validate_suspension(args.out, members=members, workers=workers, scheduler=args.scheduler,
                                     overrides=args.set or [])
        for c in record["checks"]:
            print(check_line(c))
        print(f"figure: {record['figure']}")
        print(f"drying: {record['drying_figure']}")
        print(f"record: {Path(args.out) / 'validation.json'}")
        return 0 if record["passed"] else 1
    if args.which == "suspension3d":
        from .suspension_validation import validate_suspension3d

        members, workers = _ensemble_options(args, default_members="4")
        args.out = args.out or "results/validate-suspension3d"
        record = validate_suspension3d(args.out, members=members, workers=workers, scheduler=args.scheduler,
                                       overrides=args.set or [])
        return _report_claims(record["claims"], record, args.out)
    if args.which == "regime":
        from .suspension_validation import validate_regime

        members, workers = _ensemble_options(args)
        args.out = args.out or "results/validate-regime"
        record = validate_regime(args.out, members=members, workers=workers, scheduler=args.scheduler,
                                 overrides=args.set or [], reuse=args.reuse)
        return _report_claims([c for regime in record["regimes"] for c in regime["claims"]], record, args.out)
    if args.members or args.workers or args.scheduler:
        raise CaseError(f"validate {args.which}: --members, --workers and --scheduler apply to the suspension, suspension3d and regime validations only")
    if args.which == "capillarity":
        if args.set or args.resolutions:
            raise CaseError("validate capillarity: --set and --resolutions do not apply (its drops are fixed)")
        from .capillarity_validation import validate_capillarity

        args.out = args.out or "results/validate-capillarity"
        record = validate_capillarity(args.out)
        for c in record["checks"]:
            print(f"{'PASS' if c['passed'] else 'FAIL'}  {c['name']:75s} measured {c['measured']:.4g}  limit {c['limit']:g}")
        print(f"record: {Path(args.out) / 'validation.json'}")
        return 0 if record["passed"] else 1
    if args.which == "transfer":
        if args.resolutions:
            raise CaseError("validate transfer: --resolutions does not apply (use --set geometry.spacing_m=...)")
        from .transfer_validation import validate_transfer

        args.out = args.out or "results/validate-transfer"
        record = validate_transfer(args.out, overrides=args.set or [], progress=not args.quiet and sys.stderr.isatty())
        for c in record["checks"]:
            print(f"{'PASS' if c['passed'] else 'FAIL'}  {c['name']:75s} measured {c['measured']:.4g}  limit {c['limit']:g}")
        print(f"record: {Path(args.out) / 'validation.json'}")
        return 0 if record["passed"] else 1
    if args.which != "fig1":
        raise CaseError(f"unknown validation '{args.which}' (available: fig1, suspension, suspension3d, capillarity, regime, transfer)")
    from .commands import floats, within

    res = [within("--resolutions", r, 3.0 - 1e-12, 80.0, "particles per radius")
           for r in floats(args.resolutions, "--resolutions")] or None
    args.out = args.out or "results/validate-fig1"
    record = validate_fig1(args.out, resolutions=res, progress=not args.quiet and sys.stderr.isatty(), overrides=args.set or [])
    for c in record["checks"]:
        print(f"{'PASS' if c['passed'] else 'FAIL'}  {c['name']:45s} measured {c['measured']:.4g}  limit {c['limit']:g}")
    for name, value in record.get("reported", {}).items():
        print(f"      {name:45s} measured {value:.4g}  (reported)")
    for name, rows in record.get("resolution_study", {}).items():
        for r in rows:
            devs = ", ".join(f"{k} {v:.4g}" for k, v in r.items() if k not in ("resolution", "particles", "wall_s"))
            print(f"      {name} resolution {r['resolution']:g} ({r['particles']} particles): {devs}")
    print(f"figure: {record['figure']}")
    print(f"record: {Path(args.out) / 'validation.json'}")
    return 0 if record["passed"] else 1


def _command(name: str):
    """The handler ``name`` of :mod:`dropsph.commands`, imported when it runs."""
    def run(args) -> int:
        from . import commands

        return getattr(commands, name)(args)

    return run


def build_parser() -> argparse.ArgumentParser:
    """The command line: ``dropsph`` and its subcommands, each with its handler as ``func``."""
    parser = argparse.ArgumentParser(prog="dropsph", description="Single-droplet drying with SPH.")
    parser.add_argument("--version", action="version", version=f"dropsph {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("cases", help="list the built-in cases")
    p.add_argument("--reference", action="store_true", help="print the case-file reference (Markdown) instead")
    p.set_defaults(func=_cmd_cases)
    p = sub.add_parser("run", help="run a built-in case or a case file")
    p.add_argument("case", nargs="?", help="built-in case name or path to a TOML case file")
    p.add_argument("--out", help="run folder (default runs/<case>-<model>)")
    p.add_argument("--resume", metavar="DIR", help="continue the killed run of folder DIR from its last checkpoint")
    p.add_argument("--force", action="store_true",
                   help="replace a finished run in --out (once the new one has finished), or start a broken one again")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a case key, e.g. gas.temperature_K=350")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_run)
    p = sub.add_parser("sweep", help="a parameter study on Dask: every run of a sweep file, one table")
    p.add_argument("sweep", help="sweep file (TOML: base case, [set], [grid] or [[runs]], [figure])")
    p.add_argument("--out", help="sweep folder (default sweeps/<file stem>)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler address (default: a LocalCluster here)")
    p.add_argument("--workers", type=int, default=2, help="worker processes of the LocalCluster (default 2)")
    p.set_defaults(func=_cmd_sweep)
    p = sub.add_parser("ensemble", help="the same case N times with different seeds on Dask: means and 95 %% intervals")
    p.add_argument("case", help="built-in case name or case file (with random inputs, e.g. random.jitter_spacings)")
    p.add_argument("--members", required=True, help="number of members (2 or more); member k uses random.seed + k")
    p.add_argument("--out", help="ensemble folder (default ensembles/<case>)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a case key, e.g. random.jitter_spacings=0.05")
    p.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler address (default: a LocalCluster here)")
    p.add_argument("--workers", default="2", help="worker processes of the LocalCluster (default 2)")
    p.set_defaults(func=_cmd_ensemble)
    p = sub.add_parser("validate", help="validate SPH against the 1-D model (fig1; transfer: the moving 3-D droplet dried by "
                                        "the gas), the paper's suspension claims (suspension) or capillary theory (capillarity)")
    p.add_argument("which", help="fig1, suspension, suspension3d (its small-solid claims in 3-D), capillarity, regime (the "
                                 "suspension claims at three capillary-to-drying time ratios) or transfer")
    p.add_argument("--out", help="output folder (default results/validate-<which>)")
    p.add_argument("--resolutions", help="comma-separated extra SPH resolutions in particles per radius, e.g. 8,10,14")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a key in every case of the validation")
    p.add_argument("--members", help="suspension, regime, suspension3d: ensemble members per case (default 8; 4 for suspension3d)")
    p.add_argument("--workers", help="suspension, regime: worker processes of the LocalCluster (default 2)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="suspension, regime: Dask scheduler address (default: a LocalCluster here)")
    p.add_argument("--reuse", metavar="DIR", help="regime: take the ensembles of the same cases from this suspension "
                                                  "validation folder (their finished members are not run again)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_validate)
    p = sub.add_parser("figure", help="a run's own figures again, or snapshot rows (0, 75, 500, 1000, 2000 ms) and "
                                      "drying curves of suspension runs side by side (--out)")
    p.add_argument("runs", nargs="+", help="run folders (with --out: suspension runs, one row each)")
    p.add_argument("--out", help="figure file of the side-by-side rows (the drying curves go beside it); "
                                 "without it each run's own figures are drawn again in its folder")
    p.set_defaults(func=_command("cmd_figure"))
    p = sub.add_parser("compare", help="morphology numbers of runs side by side")
    p.add_argument("runs", nargs="+", help="run folders")
    p.set_defaults(func=_command("cmd_compare"))
    p = sub.add_parser("calibrate", help="surface tension and contact angle of the pair force (eq 22)")
    p.add_argument("--s", type=float, default=1.0, help="pair strength s, m/s^2 (default 1)")
    p.add_argument("--spacing", type=float, default=0.25e-3, help="particle spacing, m")
    p.add_argument("--slab", help="widths in spacings of relaxed periodic slabs (thickness 1.5 x width), e.g. 8,16,32")
    p.add_argument("--laplace", help="disc radii in spacings for the Laplace-pressure measurement, e.g. 8,12,16")
    p.add_argument("--average", type=float, default=0.15, help="averaging time of the Laplace measurement, s")
    p.add_argument("--contact-angle", help="liquid-solid factors for sessile-drop contact angles, e.g. 0.5,0.9")
    p.add_argument("--seeds", type=int, default=0,
                   help="with --contact-angle: this many seeded drops per factor by the protocol of the stored "
                        "calibration (20 spacings, 1.2 s average), their mean beside the stored angle (0: one lattice drop)")
    p.add_argument("--start-angle", type=float, default=90.0,
                   help="with --contact-angle: the drop starts as the cap of this angle, deg (default 90: the half disc)")
    p.add_argument("--viscosity", type=float, default=1e-3, help="with --contact-angle: the liquid's viscosity, Pa s")
    p.set_defaults(func=_command("cmd_calibrate"))
    p = sub.add_parser("movie", help="render a run's snapshots to MP4 (GIF where no encoder is present)")
    p.add_argument("run", help="run folder")
    p.add_argument("--field", default="phase", help="colour by phase (default) or a snapshot field, e.g. T, vapour_pressure")
    p.add_argument("--out", help="movie file (default RUN/movie.mp4; .gif without ffmpeg)")
    p.add_argument("--fps", type=int, default=8, help="frames per second")
    p.set_defaults(func=_command("cmd_movie"))
    p = sub.add_parser("rve", help="porosity, effective vapour diffusivity and tortuosity of a structure")
    p.add_argument("--array", type=float, metavar="PHI", help="square (cubic) array of discs (spheres) at solid fraction PHI")
    p.add_argument("--random", type=float, metavar="PHI", help="random packing of equal discs (spheres) at solid fraction PHI")
    p.add_argument("--structure", metavar="FILE", help="CSV of balls with columns x,y[,z],radius in m (needs --box)")
    p.add_argument("--run", metavar="DIR", help="final solids of a suspension run folder")
    p.add_argument("--dim", type=int, default=2, help="2 or 3 (default 2)")
    p.add_argument("--spacing", type=float, default=0.25e-3, help="particle spacing, m (default 0.25e-3)")
    p.add_argument("--cell", type=float, default=10e-3, help="array cell edge / random box edge, m (default 10e-3)")
    p.add_argument("--radius", type=float, default=1.25e-3, help="ball radius of --random, m (default 1.25e-3)")
    p.add_argument("--box", help="box sizes, m, comma-separated (diffusion along the last)")
    p.add_argument("--window", type=float, default=0.5, help="--run: window edge as a fraction of the solids' extent")
    p.add_argument("--samples", type=int, default=1, help="--random: number of realisations (mean and spread)")
    p.add_argument("--seed", type=int, default=0, help="--random: seed")
    p.add_argument("--out", help="JSON record of the result")
    p.set_defaults(func=_command("cmd_rve"))
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except CaseError as err:
        print(f"dropsph: error: {err}", file=sys.stderr)
        return 2
    except NumericalFailure as err:
        where = getattr(err, "folder", None)
        print(f"dropsph: {err}; last good state: {where / 'checkpoint.h5' if where else 'not written'}", file=sys.stderr)
        return 3
    except Interrupted as err:
        folder = getattr(err, "folder", None)
        how = f"; continue with: dropsph run --resume {folder}" if folder else ""
        print(f"dropsph: {err}{how}", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        # the reader of stdout went away (``dropsph cases | head``): no traceback, and none at exit
        # when Python flushes stdout again; the exit status of a process ended by SIGPIPE
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_BROKEN_PIPE


if __name__ == "__main__":
    sys.exit(main())
