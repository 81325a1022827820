"""Run a case with SPH or the 1-D reference model and write its run folder.

``run_case`` is what ``dropsph run`` calls and ``resume_case`` what ``dropsph run --resume`` calls;
a run works in ``OUT.partial`` with checkpoints (:mod:`dropsph.driver`) and becomes ``OUT`` when
it has finished.  The same files come out of both models:
``config.toml``, ``history.csv``, ``snapshots.h5`` with ``snapshots.xdmf`` beside it (ParaView;
particle runs), ``summary.json`` and ``history.png`` (the two-period crust model, lumped in
temperature, writes no ``snapshots.h5``).
"""

from __future__ import annotations

import json
import shutil
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import __version__
from .analysis import evaporation_constant, heatup_time
from .config import Case, CaseError, load, resolve, to_toml, validate, with_overrides
from .crust1d import CrustDroplet
from .driver import CHECKPOINT, FAILURE, PARTS, HistoryLog, SnapshotParts, drive, make_job, read_checkpoint
from .io import SnapshotWriter, read_history, replace_folder, write_json, write_xdmf
from .reference1d import quasi_steady
from .scenarios import build_reference, liquid_properties, transfer_law


@dataclass
class RunResult:
    """What a run produced: the folder, its history rows and its summary."""

    folder: Path
    history: list[dict]
    summary: dict


def output_times(case: Case) -> np.ndarray:
    r = case.run
    n = int(np.floor(r.t_end_s / r.output_interval_s + 1e-9))
    t = np.arange(n + 1) * r.output_interval_s
    return t if np.isclose(t[-1], r.t_end_s) else np.append(t, r.t_end_s)


def _progress(total: float, enabled: bool):
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="s", desc="simulated", bar_format="{l_bar}{bar}| {n:.3g}/{total:.3g} s [{elapsed}<{remaining}]")


def run_reference(case: Case, folder: Path) -> tuple[list[dict], dict]:
    model = build_reference(case)
    times = output_times(case)
    frac = case.run.stop_radius_fraction if case.geometry.kind == "droplet" else 0.0
    res = model.run(times[-1], t_eval=times, min_size_fraction=max(frac, 1e-3))
    droplet = case.geometry.kind == "droplet"
    rows = []
    for k in range(res.t.size):
        row = {
            "t_s": res.t[k], "liquid_mass_kg": res.liquid_mass[k],
            "equivalent_radius_m": res.radius[k] if droplet else float("nan"),
            "T_min_K": res.T_min[k], "T_mean_K": res.T_mean[k], "T_max_K": res.T_max[k],
            "T_surface_K": res.T_surface[k], "evaporation_rate_kg_s": res.evaporation_rate[k],
            "evaporated_mass_kg": res.evaporated_mass[k],
        }
        if not droplet:
            row["evaporated_mass_kg_m2"] = res.evaporated_mass[k]
            row["liquid_depth_m"] = res.radius[k]
        rows.append(row)
    snaps = SnapshotWriter(folder / "snapshots.h5", to_toml(case), __version__)
    try:
        for k in range(res.t.size):
            if k % case.run.snapshot_every == 0 or k == res.t.size - 1:
                snaps.write(res.t[k], {"r": res.xi * res.radius[k], "T": res.profiles[k]})
    finally:
        snaps.close()
    return rows, {"cells": case.reference1d.cells}


def porous_layer_of(case: Case):
    """The :class:`~dropsph.porous.PorousLayer` that a porous-layer case describes."""
    from .porous import porous_layer

    po = case.porous
    return porous_layer(case.geometry.spacing_m, po.width_spacings, po.depth_spacings, po.gas_spacings,
                        tuple(po.radii_spacings), po.pitch_large_spacings, po.pitch_small_spacings)


def crust_ratio(case: Case) -> float:
    """``D_eff/D`` of the crust: from the ``crust.rve`` record when given, else ``crust.D_eff_over_D``."""
    if not case.crust.rve:
        return case.crust.D_eff_over_D
    path = Path(case.crust.rve)
    try:
        ratio = float(json.loads(path.read_text())["D_eff_over_D"])
    except FileNotFoundError:
        raise CaseError(f"crust.rve: no such file '{path}'") from None
    except (json.JSONDecodeError, KeyError, TypeError, ValueError):
        raise CaseError(f"crust.rve: '{path}' is not a dropsph rve record (needs a number D_eff_over_D)") from None
    if not ratio > 0:
        raise CaseError(f"crust.rve: D_eff_over_D in '{path}' must be > 0 (no path through the crust), got {ratio}")
    return ratio


def run_crust(case: Case, folder: Path) -> tuple[list[dict], dict]:
    """The two-period 1-D droplet (dropsph.crust1d) of the case."""
    c = case.crust
    ratio = crust_ratio(case)
    model = CrustDroplet(liquid_properties(case), transfer_law(case), case.geometry.radius_m, case.initial.temperature_K,
                         c.solid_fraction, c.threshold, ratio, c.solid_density_kg_m3, c.solid_heat_capacity_J_kgK)
    times = output_times(case)
    res = model.run(times[-1], n_out=len(times) - 1)
    rows = []
    for k in range(res.t.size):
        T = res.T[k]  # lumped: one temperature for core and crust
        rows.append({"t_s": res.t[k], "liquid_mass_kg": res.water_mass[k], "equivalent_radius_m": res.radius[k],
                     "T_min_K": T, "T_mean_K": T, "T_max_K": T, "T_surface_K": T,
                     "evaporation_rate_kg_s": res.rate[k], "evaporated_mass_kg": res.water_mass[0] - res.water_mass[k],
                     "core_radius_m": res.core_radius[k], "moisture_kg_kg": res.moisture[k],
                     "period": 2 if res.t[k] >= res.crust_time else 1})
    first = res.rate[res.t < res.crust_time] if np.isfinite(res.crust_time) else res.rate
    summary = {"case": case.name, "model": "reference1d-crust", "t_end_s": float(res.t[-1]),
               "crust_time_s": res.crust_time, "drying_time_s": res.drying_time, "D_eff_over_D": ratio,
               "biot_number": res.biot, "max_first_period_rate_kg_s": float(np.max(first)),
               "final_rate_kg_s": float(res.rate[-1]), "final_T_K": float(res.T[-1]),
               "final_moisture_kg_kg": float(res.moisture[-1])}
    return rows, summary


def summarise(case: Case, rows: list[dict]) -> dict:
    """Headline numbers of a run's history (see the README's output contract)."""
    t = np.array([r["t_s"] for r in rows])
    out = {"case": case.name, "model": case.model, "t_end_s": float(t[-1])}
    law = transfer_law(case)
    if case.geometry.kind == "droplet":
        radius = np.array([r["equivalent_radius_m"] for r in rows])
        if law is not None and law.mass and law.heat:
            qs = quasi_steady(law, liquid_properties(case), 2.0 * case.geometry.radius_m)
            out["wet_bulb_temperature_K"] = qs.wet_bulb_temperature
            out["theory_evaporation_constant_m2_s"] = qs.evaporation_constant
            out["heatup_time_s"] = heatup_time(t, [r["T_mean_K"] for r in rows], case.initial.temperature_K,
                                               qs.wet_bulb_temperature)
        else:
            out["heatup_time_s"] = float("nan")
        out["evaporation_constant_m2_s"] = evaporation_constant(t, radius)
        out["final_radius_m"] = float(radius[-1])
    else:
        out["evaporated_mass_kg_m2"] = float(rows[-1].get("evaporated_mass_kg_m2", float("nan")))
    out["final_T_surface_K"] = float(rows[-1]["T_surface_K"])
    out["final_T_mean_K"] = float(rows[-1]["T_mean_K"])
    return out


def load_case(spec: str | Path, overrides: dict | None = None) -> Case:
    """A built-in case name or a case file, with ``overrides`` (``{"gas.temperature_K": 350.0}``),
    validated as by the command line; :class:`~dropsph.config.CaseError` names a bad key."""
    return with_overrides(resolve(str(spec)), overrides or {})


def run(spec: str | Path | Case, out: str | Path | None = None, overrides: dict | None = None,
        progress: bool = False, figures: bool = True) -> RunResult:
    """Run a built-in case, a case file or a :class:`~dropsph.config.Case` (with ``overrides``)
    into ``out`` (default ``runs/<name>-<model>``), as ``dropsph run`` does.  A given Case is
    validated again as a whole (a section changed on its own is checked alone; the checks across
    sections run here)."""
    if isinstance(spec, Case):
        case = with_overrides(spec.model_dump(exclude_none=True), overrides or {})
    else:
        case = load_case(spec, overrides)
    out = Path(out) if out is not None else Path("runs") / f"{case.name}-{case.model}"
    return run_case(case, out, progress=progress, figures=figures)


def partial_folder(out: str | Path) -> Path:
    """The folder a run works in until it has finished: ``OUT.partial`` beside ``OUT``."""
    out = Path(out)
    return out.with_name(out.name + ".partial")


def run_case(case: Case, out: str | Path, progress: bool = False, figures: bool = True) -> RunResult:
    """Run ``case`` and write its run folder ``out``.

    The run works in ``OUT.partial`` (checkpoints, history and snapshots as it goes; see
    :mod:`dropsph.driver`) and replaces ``out`` when it has finished, so ``out`` is always a
    complete result.  A killed run can be continued with :func:`resume_case`; a numerical failure
    raises :class:`~dropsph.driver.NumericalFailure` and leaves the partial folder with the last
    good state."""
    out = Path(out)
    work = partial_folder(out)
    start = time.perf_counter()
    if work.exists():
        shutil.rmtree(work)
    work.mkdir(parents=True)
    (work / "config.toml").write_text(to_toml(case))
    job = make_job(case)
    _drive(job, work, case, progress)
    return _finish(case, job, work, out, start, figures)


def _drive(job, work: Path, case: Case, progress: bool) -> None:
    """Step ``job`` (None: a 1-D model, solved in :func:`_finish`) with a progress bar."""
    if job is None:
        return
    bar = _progress(case.run.t_end_s, progress)
    if bar is not None:
        bar.update(job.t)
    try:
        drive(job, work, bar)
    finally:
        if bar is not None:
            bar.close()


def resume_case(folder: str | Path, progress: bool = False, figures: bool = True) -> RunResult:
    """Continue the run of ``folder`` (``OUT`` or ``OUT.partial``) from its last checkpoint, or
    from the start where it wrote none (the 1-D models are one solve and always start again).
    The resumed run ends in the same state as one never interrupted (see :mod:`dropsph.driver`).
    :class:`~dropsph.config.CaseError` when there is nothing to resume."""
    folder = Path(folder)
    work = folder if folder.name.endswith(".partial") else partial_folder(folder)
    out = work.with_name(work.name.removesuffix(".partial"))
    if not work.is_dir():
        if (out / "summary.json").exists():
            raise CaseError(f"{out} is a finished run; nothing to resume")
        raise CaseError(f"nothing to resume: no run folder {work}")
    config = work / "config.toml"
    if not config.exists():
        raise CaseError(f"{work}: not a run folder (no config.toml)")
    case = validate(load(config))
    if not (work / CHECKPOINT).exists() and (work / "summary.json").exists():
        # killed after every file was written, before the rename: finish that
        shutil.rmtree(work / PARTS, ignore_errors=True)
        replace_folder(work, out)
        h = read_history(out / "history.csv")
        rows = [{k: float(v[i]) for k, v in h.items()} for i in range(len(h["t_s"]))]
        return RunResult(folder=out, history=rows, summary=json.loads((out / "summary.json").read_text()))
    start = time.perf_counter()
    job = read_checkpoint(work) if (work / CHECKPOINT).exists() else make_job(case)
    (work / FAILURE).unlink(missing_ok=True)
    _drive(job, work, case, progress)
    return _finish(case, job, work, out, start, figures)


def _finish(case: Case, job, work: Path, out: Path, start: float, figures: bool) -> RunResult:
    """Summary, gathered snapshots, ParaView file and figures in ``work``; then ``work`` becomes ``out``."""
    suspension = case.geometry.kind == "suspension"
    crust = case.crust.solid_fraction > 0
    porous = case.geometry.kind == "porous-layer"
    if job is not None:
        rows, summary = job.rows, job.summary()
        SnapshotParts(work).gather(work / "snapshots.h5", to_toml(case))
    elif crust:
        rows, summary = run_crust(case, work)
    else:
        rows, info = run_reference(case, work)
        summary = summarise(case, rows)
        summary.update(info)
    HistoryLog(work / "history.csv").rewrite(rows)  # atomic: a kill here leaves the old rows whole
    summary["wall_s"] = time.perf_counter() - start
    write_json(work / "summary.json", summary)
    if (work / "snapshots.h5").exists():
        write_xdmf(work / "snapshots.h5")
    if figures and porous:
        from .plotting import porous_history_figure, porous_snapshots_figure

        porous_history_figure(rows, work / "history.png")
        porous_snapshots_figure(work / "snapshots.h5", work / "snapshots.png")
    elif figures and crust:
        from .plotting import crust_figure

        crust_figure({case.name: rows}, work / "history.png")
    elif figures and suspension:
        from .plotting import suspension_history_figure, suspension_snapshots_figure

        suspension_history_figure({case.name: rows}, work / "history.png")
        suspension_snapshots_figure({case.name: work / "snapshots.h5"}, work / "snapshots.png")
    elif figures:
        from .plotting import history_figure

        history_figure(rows, work / "history.png", title=f"{case.name} ({case.model})", droplet=case.geometry.kind == "droplet")
    # everything is written: from here on a resume has only the rename left to do
    (work / CHECKPOINT).unlink(missing_ok=True)
    shutil.rmtree(work / PARTS, ignore_errors=True)
    replace_folder(work, out)
    return RunResult(folder=out, history=rows, summary=summary)
