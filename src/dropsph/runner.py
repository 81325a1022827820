"""Run a case with SPH or the 1-D reference model and write its run folder.

``run_case`` is what ``dropsph run`` calls; the same files come out of both models:
``config.toml``, ``history.csv``, ``snapshots.h5`` with ``snapshots.xdmf`` beside it (ParaView;
particle runs), ``summary.json`` and ``history.png`` (the two-period crust model, lumped in
temperature, writes no ``snapshots.h5``).
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import __version__
from .analysis import evaporation_constant, heatup_time
from .config import Case, CaseError, to_toml
from .crust1d import CrustDroplet
from .io import RunFolder, SnapshotWriter, write_history, write_json, write_xdmf
from .reference1d import quasi_steady
from .scenarios import build_reference, build_sph, liquid_properties, transfer_law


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


def _advance(model, t_out: float, dt_max: float, bar) -> None:
    """Step ``model`` to ``t_out`` [s] with its stable step, at most ``dt_max`` [s]."""
    while model.t < t_out - 1e-12 * max(1.0, t_out):
        t0 = model.t
        model.step(min(dt_max, model.stable_dt(), t_out - model.t))
        if bar is not None:
            bar.update(model.t - t0)


def run_sph(case: Case, folder: Path, progress: bool = False) -> tuple[list[dict], dict]:
    sim = build_sph(case)
    times = output_times(case)
    rows = [sim.observe()]
    config = to_toml(case)
    snaps = SnapshotWriter(folder / "snapshots.h5", config, __version__)
    fields = lambda: {"x": sim.p.x, "T": sim.p.T, "m": sim.p.m, "phase": sim.p.phase, "surface_area": sim.surface()}  # noqa: E731
    snaps.write(0.0, fields())
    bar = _progress(case.run.t_end_s, progress)
    r_stop = case.run.stop_radius_fraction * case.geometry.radius_m
    try:
        for k, t_out in enumerate(times[1:], start=1):
            _advance(sim, t_out, np.inf, bar)
            rows.append(sim.observe())
            if k % case.run.snapshot_every == 0 or k == len(times) - 1:
                snaps.write(sim.t, fields())
            if not np.any(sim.p.liquid):
                break
            if case.geometry.kind == "droplet" and rows[-1]["equivalent_radius_m"] < r_stop:
                snaps.write(sim.t, fields())
                break
    finally:
        snaps.close()
        if bar is not None:
            bar.close()
    return rows, {"steps": sim.steps, "particles": sim.p.n, "particles_represented": sim.p.n * sim.multiplicity}


def run_suspension(case: Case, folder: Path, progress: bool = False) -> tuple[list[dict], dict]:
    """A 2-D suspension droplet with moving particles (:mod:`dropsph.suspension_run`)."""
    from .suspension_run import SuspensionObserver, build_suspension, summarise_suspension

    solver = build_suspension(case)
    obs = SuspensionObserver(case, solver)
    times = output_times(case)
    rows = [obs.observe()]
    snaps = SnapshotWriter(folder / "snapshots.h5", to_toml(case), __version__)
    snaps.write(0.0, obs.fields())
    bar = _progress(case.run.t_end_s, progress)
    dt_max = case.numerics.dt_max_s
    try:
        for k, t_out in enumerate(times[1:], start=1):
            _advance(solver, t_out, dt_max, bar)
            rows.append(obs.observe())
            if k % case.run.snapshot_every == 0 or k == len(times) - 1:
                snaps.write(solver.t, obs.fields())
    finally:
        snaps.close()
        if bar is not None:
            bar.close()
    summary = summarise_suspension(case, rows, obs)
    summary.update({"steps": solver.steps, "particles": solver.p.n})
    return rows, summary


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


def run_porous(case: Case, folder: Path) -> tuple[list[dict], dict]:
    """The porous layer of the paper's Figure 4 (:mod:`dropsph.porous`), isothermal at the initial
    temperature; the fixed gas holds ``gas.relative_humidity`` times the saturation pressure."""
    from .porous import run_porous_layer, summarise_porous
    from .properties import saturation_pressure_iapws, water_liquid

    po, T = case.porous, case.initial.temperature_K
    layer = porous_layer_of(case)
    p_inf = case.gas.relative_humidity * float(saturation_pressure_iapws(T))
    rho_l = water_liquid(T, case.gas.pressure_Pa).density / po.speedup
    snaps = SnapshotWriter(folder / "snapshots.h5", to_toml(case), __version__)
    count = [0]

    def on_output(d, row):
        if count[0] % case.run.snapshot_every == 0:
            snaps.write(d.t, {"x": d.x, "phase": d.phase, "vapour_pressure": d.p, "m": d.m})
        count[0] += 1

    try:
        rows, d = run_porous_layer(layer, T, p_inf, rho_l, case.run.t_end_s, case.run.output_interval_s, on_output,
                                   move_gas=po.move_gas)
    finally:
        snaps.close()
    summary = {"case": case.name, "model": "sph-porous-layer", **summarise_porous(rows), "steps": d.steps,
               "particles": int(len(layer.x)), "liquid_density_kg_m3": rho_l, "p_inf_Pa": p_inf, "p_sat_Pa": d.p_sat,
               "vapour_diffusivity_m2_s": d.D}
    for name, side in (("large", 0), ("small", 1)):
        m = layer.side == side
        summary[f"porosity_{name}_pores"] = float(np.mean(layer.phase[m] == 0))
    return rows, summary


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


def run_case(case: Case, out: str | Path, progress: bool = False, figures: bool = True) -> RunResult:
    """Run ``case`` and write its run folder ``out`` (replaced atomically on success)."""
    out = Path(out)
    start = time.perf_counter()
    with RunFolder(out) as tmp:
        (tmp / "config.toml").write_text(to_toml(case))
        suspension = case.geometry.kind == "suspension"
        crust = case.crust.solid_fraction > 0
        porous = case.geometry.kind == "porous-layer"
        if suspension:
            rows, summary = run_suspension(case, tmp, progress)
        elif porous:
            rows, summary = run_porous(case, tmp)
        elif crust:
            rows, summary = run_crust(case, tmp)
        elif case.model == "sph":
            rows, info = run_sph(case, tmp, progress)
        else:
            rows, info = run_reference(case, tmp)
        write_history(tmp / "history.csv", rows)
        if not (suspension or crust or porous):
            summary = summarise(case, rows)
            summary.update(info)
        summary["wall_s"] = time.perf_counter() - start
        write_json(tmp / "summary.json", summary)
        if (tmp / "snapshots.h5").exists():
            write_xdmf(tmp / "snapshots.h5")
        if figures and porous:
            from .plotting import porous_history_figure, porous_snapshots_figure

            porous_history_figure(rows, tmp / "history.png")
            porous_snapshots_figure(tmp / "snapshots.h5", tmp / "snapshots.png")
        elif figures and crust:
            from .plotting import crust_figure

            crust_figure({case.name: rows}, tmp / "history.png")
        elif figures and suspension:
            from .plotting import suspension_history_figure, suspension_snapshots_figure

            suspension_history_figure({case.name: rows}, tmp / "history.png")
            suspension_snapshots_figure({case.name: tmp / "snapshots.h5"}, tmp / "snapshots.png")
        elif figures:
            from .plotting import history_figure

            history_figure(rows, tmp / "history.png", title=f"{case.name} ({case.model})", droplet=case.geometry.kind == "droplet")
    return RunResult(folder=out, history=rows, summary=summary)
