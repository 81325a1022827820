"""The analysis commands of the command line: ``dropsph figure | compare | calibrate | rve | movie``
(runs and validations are in :mod:`dropsph.cli`), and the checks of their numeric options."""

from __future__ import annotations

from pathlib import Path

from .config import CaseError
from .run_folder import read_history_rows
from .scenarios import read_case_file, scenario_of
from .scenarios.suspension import MORPHOLOGY_KEYS


def summary_of(folder: str) -> dict:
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


def cmd_compare(args) -> int:
    sums = [summary_of(f) for f in args.runs]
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


def cmd_figure(args) -> int:
    from .plotting import suspension_history_figure, suspension_snapshots_figure

    if args.out is None:
        return _redraw(args.runs)
    runs, hist = {}, {}
    for folder in args.runs:
        s = summary_of(folder)
        label = s.get("case", Path(folder).name)
        snap = Path(folder) / "snapshots.h5"
        if not snap.exists():
            raise CaseError(f"not a run folder (no snapshots.h5): {folder}")
        runs[label] = snap
        rows = read_history_rows(Path(folder) / "history.csv")
        if not rows or "normalised_drying_rate" not in rows[0]:
            raise CaseError(f"{folder}: not a suspension run (no morphology history)")
        hist[label] = rows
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
        summary_of(folder)
        case = read_case_file(folder / "config.toml") if (folder / "config.toml").is_file() else None
        if case is None:
            raise CaseError(f"not a run folder (no config.toml): {folder}")
        rows = read_history_rows(folder / "history.csv")
        try:
            scenario_of(case).figures(case, rows, folder)
        except (ValueError, KeyError) as err:
            raise CaseError(f"{folder}: {err}") from None
        print(f"figures: {folder}")
    return 0


def cmd_calibrate(args) -> int:
    import numpy as np

    from .calibrate import (contact_angle, flat_surface_tension, laplace_surface_tension, pair_contact_angle,
                            relaxed_surface_tension)

    within("--s", args.s, 0.0, 1e4, "m/s^2")
    within("--spacing", args.spacing, 0.0, 0.01, "m")
    within("--average", args.average, 0.0, 10.0, "s")
    slabs = [whole("--slab", w, 4, 64) for w in floats(args.slab, "--slab")]
    discs = [within("--laplace", r, 3.0, 64.0, "spacings") for r in floats(args.laplace, "--laplace")]
    factors = [within("--contact-angle", f, 0.0, 10.0, "") for f in floats(args.contact_angle, "--contact-angle")]
    seeds = whole("--seeds", args.seeds, 0, 64)
    start = within("--start-angle", args.start_angle, 0.0, 179.999, "deg")
    viscosity = within("--viscosity", args.viscosity, 0.0, 10.0, "Pa s")
    drop = {"viscosity": viscosity, "start_deg": start}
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
        if seeds:
            angles = [contact_angle(f, args.s, 20.0, args.spacing, average_s=1.2, seed=k, **drop).angle_deg
                      for k in range(1, seeds + 1)]
            error = float(np.std(angles, ddof=1) / np.sqrt(seeds)) if seeds > 1 else float("nan")
            print(f"contact angle, liquid-solid factor {f:g}, {seeds} drops of 20 spacings: {np.mean(angles):.1f} "
                  f"± {error:.1f} deg ({', '.join(f'{a:.1f}' for a in angles)}); stored {pair_contact_angle(f):.1f} deg")
            continue
        res = contact_angle(f, args.s, spacing=args.spacing, **drop)
        print(f"contact angle, liquid-solid factor {f:g}: {res.angle_deg:.1f} deg (spread {res.angle_spread_deg:.1f} deg "
              f"over {res.samples} samples; Young estimate 2f-1: {res.young_deg:.1f} deg)")
    return 0


def cmd_rve(args) -> int:
    import numpy as np

    from .run_folder import write_json
    from .rve import effective_diffusivity, random_packing, square_array, structure_from_csv, structure_from_run

    sources = [a for a in ("array", "random", "structure", "run") if getattr(args, a) is not None]
    if len(sources) != 1:
        raise CaseError("give exactly one of --array PHI, --random PHI, --structure FILE.csv, --run DIR")
    if args.dim not in (2, 3):
        raise CaseError(f"--dim: must be 2 or 3, got {args.dim}")
    within("--spacing", args.spacing, 0.0, 0.01, "m")
    if not 1 <= args.samples <= 1000:
        raise CaseError(f"--samples: must be 1-1000, got {args.samples}")
    within("--cell", args.cell, 0.0, 1.0, "m")
    within("--radius", args.radius, 0.0, 1.0, "m")
    within("--window", args.window, 0.0, 1.0, "")
    box = floats(args.box, "--box")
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


def cmd_movie(args) -> int:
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


RVE_MAX_PARTICLES = 2e6


def within(name: str, value: float, lo: float, hi: float, unit: str) -> float:
    """``value`` if it is a number with ``lo < value <= hi``; else a one-line CaseError."""
    if not (isinstance(value, (int, float)) and lo < value <= hi):
        raise CaseError(f"{name}: must be a number in ({lo:g}, {hi:g}]{' ' + unit if unit else ''}, got {value}")
    return value


def whole(name: str, value: float, lo: int, hi: int) -> int:
    if not (lo <= value <= hi and value == int(value)):
        raise CaseError(f"{name}: must be whole numbers {lo}-{hi}, got {value:g}")
    return int(value)


def floats(text, name):
    if not text:
        return []
    try:
        return [float(v) for v in text.split(",")]
    except ValueError:
        raise CaseError(f"{name}: expected comma-separated numbers, got '{text}'") from None
