"""Command-line interface: ``dropsph cases | run | sweep | validate | figure | compare | calibrate | rve | movie``; a thin
layer on the Python API."""

from __future__ import annotations

import argparse
import sys
import tomllib
from pathlib import Path

from . import cases
from .version import __version__
from .config import CaseError, apply_override, resolve
from .loop import Interrupted, NumericalFailure
from .run_folder import read_history
from .scenarios import read_case_file, scenario_of, validate
from .scenarios.suspension import MORPHOLOGY_KEYS


EXIT_INTERRUPTED = 4  # stopped by SIGTERM or SIGINT with a checkpoint: --resume continues


def _cmd_cases(args) -> int:
    if args.reference:
        from .scenarios import reference

        print(reference(), end="")
        return 0
    for name in cases.names():
        desc = tomllib.loads(cases.text(name)).get("description", "")
        print(f"{name:24s} {desc}")
    return 0


def _cmd_run(args) -> int:
    from .runner import resume_case, run_case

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


def _summary(folder: str) -> dict:
    import json

    path = Path(folder) / "summary.json"
    try:
        data = json.loads(path.read_text())
    except (FileNotFoundError, NotADirectoryError):
        raise CaseError(f"not a run folder (no summary.json): {folder}") from None
    except OSError as err:
        raise CaseError(f"cannot read {path}: {err.strerror}") from None
    except (json.JSONDecodeError, UnicodeDecodeError):
        raise CaseError(f"{path}: not valid JSON") from None
    if not isinstance(data, dict) or not isinstance(data.get("case", ""), str):
        raise CaseError(f"{path}: not a dropsph summary (a JSON object naming its case)")
    return data


def _cmd_compare(args) -> int:
    sums = [_summary(f) for f in args.runs]
    names = [s.get("case", Path(f).name) for s, f in zip(sums, args.runs)]
    keys = [k for k in MORPHOLOGY_KEYS if any(k in s for s in sums)] or sorted({k for s in sums for k in s
                                                                               if isinstance(s[k], (int, float))})
    width = max(14, *(len(n) for n in names))
    print(f"{'':26s}" + "".join(f"{n:>{width + 2}s}" for n in names))
    for k in keys:
        vals = []
        for s in sums:
            v = s.get(k)
            vals.append("n/a" if v is None else (f"{v:.4g}" if isinstance(v, float) else str(v)))
        print(f"{k:26s}" + "".join(f"{v:>{width + 2}s}" for v in vals))
    return 0


def _cmd_figure(args) -> int:
    from .plotting import suspension_history_figure, suspension_snapshots_figure

    if args.out is None:
        return _redraw(args.runs)
    runs, hist = {}, {}
    for folder in args.runs:
        s = _summary(folder)
        label = s.get("case", Path(folder).name)
        snap = Path(folder) / "snapshots.h5"
        if not snap.exists():
            raise CaseError(f"not a run folder (no snapshots.h5): {folder}")
        runs[label] = snap
        h = read_history(Path(folder) / "history.csv")
        if "normalised_drying_rate" not in h:
            raise CaseError(f"{folder}: not a suspension run (no morphology history)")
        n = len(h["t_s"])
        hist[label] = [{k: h[k][i] for k in h} for i in range(n)]
    out = Path(args.out)
    if out.is_dir():
        raise CaseError(f"--out {out}: is a folder; name the figure file (e.g. {out / 'suspension.png'})")
    if out.suffix.lower() not in (".png", ".pdf", ".svg", ".jpg", ".jpeg"):
        raise CaseError(f"--out {out}: a figure file ends in .png, .pdf, .svg or .jpg")
    out.parent.mkdir(parents=True, exist_ok=True)
    try:
        suspension_snapshots_figure(runs, out)
    except ValueError as err:
        raise CaseError(str(err)) from None
    rates = out.with_name(out.stem + "-drying" + out.suffix)
    suspension_history_figure(hist, rates)
    print(f"snapshots: {out}")
    print(f"drying:    {rates}")
    return 0


def _redraw(folders) -> int:
    """Draw the figures of finished run folders again, as their runs drew them."""
    for folder in folders:
        folder = Path(folder)
        _summary(folder)
        case = read_case_file(folder / "config.toml") if (folder / "config.toml").is_file() else None
        if case is None:
            raise CaseError(f"not a run folder (no config.toml): {folder}")
        h = read_history(folder / "history.csv")
        rows = [{k: float(v[i]) for k, v in h.items()} for i in range(len(h["t_s"]))]
        try:
            scenario_of(case).figures(case, rows, folder)
        except (ValueError, KeyError) as err:
            raise CaseError(f"{folder}: {err}") from None
        print(f"figures: {folder}")
    return 0


def _cmd_calibrate(args) -> int:
    from .calibrate import contact_angle, flat_surface_tension, laplace_surface_tension, relaxed_surface_tension

    _within("--s", args.s, 0.0, 1e4, "m/s^2")
    _within("--spacing", args.spacing, 0.0, 0.01, "m")
    _within("--average", args.average, 0.0, 10.0, "s")
    slabs = [_whole("--slab", w, 4, 64) for w in _floats(args.slab, "--slab")]
    discs = [_within("--laplace", r, 3.0, 64.0, "spacings") for r in _floats(args.laplace, "--laplace")]
    factors = [_within("--contact-angle", f, 0.0, 10.0, "") for f in _floats(args.contact_angle, "--contact-angle")]
    sigma = flat_surface_tension(args.s, args.spacing)
    print(f"pair strength s = {args.s:g} m/s^2, spacing {args.spacing:g} m, cut-off 3.1 spacings")
    print(f"flat-surface tension (Kirkwood-Buff, lattice)   {sigma:.6g} N/m")
    for w in slabs:
        res = relaxed_surface_tension(args.s, int(w), int(round(1.5 * w)), args.spacing)
        print(f"relaxed slab {int(w)} x {int(round(1.5 * w))} spacings ({res.particles} particles, steps <= "
              f"{res.dt_s:.3g} s): sigma = {res.sigma_N_m:.5g} ± {res.sigma_error_N_m:.2g} N/m")
    for r in discs:
        res = laplace_surface_tension(args.s, r, args.spacing, average_s=args.average)
        print(f"Laplace disc R = {r:g} spacings ({res.particles} particles): p_in = {res.pressure_Pa:.4g} Pa "
              f"(spread {res.pressure_spread_Pa:.3g} Pa), sigma = p R = {res.sigma_N_m:.4g} "
              f"± {res.sigma_error_N_m:.2g} N/m")
    for f in factors:
        res = contact_angle(f, args.s, spacing=args.spacing)
        print(f"contact angle, liquid-solid factor {f:g}: {res.angle_deg:.1f} deg (spread {res.angle_spread_deg:.1f} deg "
              f"over {res.samples} samples; Young estimate 2f-1: {res.young_deg:.1f} deg)")
    return 0


def _cmd_rve(args) -> int:
    import numpy as np

    from .run_folder import write_json
    from .rve import effective_diffusivity, random_packing, square_array, structure_from_csv, structure_from_run

    sources = [a for a in ("array", "random", "structure", "run") if getattr(args, a) is not None]
    if len(sources) != 1:
        raise CaseError("give exactly one of --array PHI, --random PHI, --structure FILE.csv, --run DIR")
    if args.dim not in (2, 3):
        raise CaseError(f"--dim: must be 2 or 3, got {args.dim}")
    _within("--spacing", args.spacing, 0.0, 0.01, "m")
    if not 1 <= args.samples <= 1000:
        raise CaseError(f"--samples: must be 1-1000, got {args.samples}")
    _within("--cell", args.cell, 0.0, 1.0, "m")
    _within("--radius", args.radius, 0.0, 1.0, "m")
    _within("--window", args.window, 0.0, 1.0, "")
    box = _floats(args.box, "--box")
    if box and (len(box) != args.dim or not all(0 < b < 1.0 for b in box)):
        raise CaseError(f"--box: needs {args.dim} sizes in (0, 1) m, got '{args.box}'")
    sizes = box or [args.cell] * args.dim
    cells = 1.0
    for size in sizes:
        cells *= size / args.spacing
    if cells > RVE_MAX_PARTICLES:
        raise CaseError(f"--spacing: the box holds about {cells:.3g} particles; at most {RVE_MAX_PARTICLES:g} "
                        f"(a coarser spacing or a smaller --cell/--box)")
    samples = args.samples if args.random is not None else 1
    rng = np.random.default_rng(args.seed)
    results = []
    try:
        for _ in range(samples):
            if args.array is not None:
                cells = tuple([1] * (args.dim - 1) + [2])
                s = square_array(args.array, args.cell, cells, args.dim)
            elif args.random is not None:
                size = box or [args.cell] * args.dim
                s = random_packing(args.random, args.radius, size, rng)
            elif args.structure is not None:
                if not box:
                    raise CaseError("--structure needs --box with the box sizes, m")
                if not Path(args.structure).is_file():
                    raise CaseError(f"--structure: no such file '{args.structure}'")
                s = structure_from_csv(args.structure, box)
            else:
                snap = Path(args.run) / "snapshots.h5"
                if not snap.is_file():
                    raise CaseError(f"--run: no snapshots.h5 in '{args.run}'")
                s = structure_from_run(snap, args.spacing, args.window)
            results.append(effective_diffusivity(s, args.spacing).as_dict())
    except ValueError as err:
        raise CaseError(str(err)) from None
    keys = ("porosity", "closed_porosity", "D_eff_over_D", "tortuosity")
    out = {k: float(np.mean([r[k] for r in results])) for k in keys}
    if len(results) > 1:
        out["std"] = {k: float(np.std([r[k] for r in results], ddof=1)) for k in keys}
    out["samples"] = results
    for k in keys:
        spread = f" ± {out['std'][k]:.3g}" if "std" in out else ""
        print(f"{k:16s} {out[k]:.4g}{spread}")
    if args.out:
        write_json(Path(args.out), out)
        print(f"record: {args.out}")
    return 0


def _cmd_movie(args) -> int:
    from .plotting import snapshot_movie

    snap = Path(args.run) / "snapshots.h5"
    if not snap.is_file():
        raise CaseError(f"not a run folder (no snapshots.h5): {args.run}")
    if args.fps < 1:
        raise CaseError(f"--fps: must be >= 1, got {args.fps}")
    out = Path(args.out) if args.out else Path(args.run) / "movie.mp4"
    try:
        written = snapshot_movie(snap, out, args.field, args.fps)
    except (ValueError, OSError, KeyError) as err:
        raise CaseError(str(err)) from None
    print(f"movie: {written}")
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


RVE_MAX_PARTICLES = 2e6


def _within(name: str, value: float, lo: float, hi: float, unit: str) -> float:
    """``value`` if it is a number with ``lo < value <= hi``; else a one-line CaseError."""
    if not (isinstance(value, (int, float)) and lo < value <= hi):
        raise CaseError(f"{name}: must be a number in ({lo:g}, {hi:g}]{' ' + unit if unit else ''}, got {value}")
    return value


def _whole(name: str, value: float, lo: int, hi: int) -> int:
    if not (lo <= value <= hi and value == int(value)):
        raise CaseError(f"{name}: must be whole numbers {lo}-{hi}, got {value:g}")
    return int(value)


def _floats(text, name):
    if not text:
        return []
    try:
        return [float(v) for v in text.split(",")]
    except ValueError:
        raise CaseError(f"{name}: expected comma-separated numbers, got '{text}'") from None


def _cmd_validate(args) -> int:
    from .validation import validate_fig1, validate_suspension

    if args.which == "suspension":
        args.out = args.out or "results/validate-suspension"
        record = validate_suspension(args.out, progress=not args.quiet and sys.stderr.isatty(), overrides=args.set or [])
        for c in record["checks"]:
            print(f"{'PASS' if c['passed'] else 'FAIL'}  {c['name']:75s} {c['measured']:.4g} {c['relation']} {c['against']:.4g}")
        print(f"figure: {record['figure']}")
        print(f"record: {Path(args.out) / 'validation.json'}")
        return 0 if record["passed"] else 1
    if args.which != "fig1":
        raise CaseError(f"unknown validation '{args.which}' (available: fig1, suspension)")
    res = [_within("--resolutions", r, 3.0 - 1e-12, 80.0, "particles per radius")
           for r in _floats(args.resolutions, "--resolutions")] or None
    args.out = args.out or "results/validate-fig1"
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
    p = sub.add_parser("validate", help="validate SPH against the 1-D model (fig1) or the paper's suspension claims (suspension)")
    p.add_argument("which", help="fig1 or suspension")
    p.add_argument("--out", help="output folder (default results/validate-<which>)")
    p.add_argument("--resolutions", help="comma-separated extra SPH resolutions in particles per radius, e.g. 8,10,14")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a key in every case of the validation")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_validate)
    p = sub.add_parser("figure", help="a run's own figures again, or snapshot rows (0, 75, 500, 1000, 2000 ms) and "
                                      "drying curves of suspension runs side by side (--out)")
    p.add_argument("runs", nargs="+", help="run folders (with --out: suspension runs, one row each)")
    p.add_argument("--out", help="figure file of the side-by-side rows (the drying curves go beside it); "
                                 "without it each run's own figures are drawn again in its folder")
    p.set_defaults(func=_cmd_figure)
    p = sub.add_parser("compare", help="morphology numbers of runs side by side")
    p.add_argument("runs", nargs="+", help="run folders")
    p.set_defaults(func=_cmd_compare)
    p = sub.add_parser("calibrate", help="surface tension and contact angle of the pair force (eq 22)")
    p.add_argument("--s", type=float, default=1.0, help="pair strength s, m/s^2 (default 1)")
    p.add_argument("--spacing", type=float, default=0.25e-3, help="particle spacing, m")
    p.add_argument("--slab", help="widths in spacings of relaxed periodic slabs (thickness 1.5 x width), e.g. 8,16,32")
    p.add_argument("--laplace", help="disc radii in spacings for the Laplace-pressure measurement, e.g. 8,12,16")
    p.add_argument("--average", type=float, default=0.15, help="averaging time of the Laplace measurement, s")
    p.add_argument("--contact-angle", help="liquid-solid factors for sessile-drop contact angles, e.g. 0.5,0.9")
    p.set_defaults(func=_cmd_calibrate)
    p = sub.add_parser("movie", help="render a run's snapshots to MP4 (GIF where no encoder is present)")
    p.add_argument("run", help="run folder")
    p.add_argument("--field", default="phase", help="colour by phase (default) or a snapshot field, e.g. T, vapour_pressure")
    p.add_argument("--out", help="movie file (default RUN/movie.mp4; .gif without ffmpeg)")
    p.add_argument("--fps", type=int, default=8, help="frames per second")
    p.set_defaults(func=_cmd_movie)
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
    p.set_defaults(func=_cmd_rve)
    args = parser.parse_args(argv)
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


if __name__ == "__main__":
    sys.exit(main())
