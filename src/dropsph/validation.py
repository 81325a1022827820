"""``dropsph validate fig1``: SPH against the 1-D reference model on the paper's Figure 1 cases.

Checks (limits from the project's acceptance criteria): heat-up time within 5 %; d^2-law
evaporation constant within 5 % of the 1-D model's, and each within 5 % (SPH) and 1 % (1-D) of
the quasi-steady theory; basin surface temperature within 1 K at every output time from 1 s on
(the t = 0 difference reported apart) and evaporated mass within 5 % at the end.  With
``resolutions`` the SPH runs are repeated at those particle resolutions and the deviations are
reported per resolution.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .plotting import figure1
from .run_folder import write_json
from .runner import run_case
from .scenarios import builtin_case

FIG1 = ("fig1-heatup", "fig1-d2law", "fig1-basin")


def deviations(name: str, sph, ref) -> dict[str, float]:
    """Measured deviations of one Figure 1 case: SPH against the 1-D model and, for the d2 law,
    each against the quasi-steady theory; the basin's surface temperature over t >= 1 s (at t = 0
    the two models define the surface temperature at different depths: reported apart)."""
    if name == "fig1-heatup":
        a, b = sph.summary["heatup_time_s"], ref.summary["heatup_time_s"]
        return {"heatup_time_rel": abs(a - b) / b}
    if name == "fig1-d2law":
        a, b = sph.summary["evaporation_constant_m2_s"], ref.summary["evaporation_constant_m2_s"]
        theory = ref.summary["theory_evaporation_constant_m2_s"]
        return {"evaporation_constant_rel": abs(a - b) / b, "evaporation_constant_sph_vs_theory_rel": abs(a - theory) / theory,
                "evaporation_constant_1d_vs_theory_rel": abs(b - theory) / theory}
    t_s = np.array([r["t_s"] for r in sph.history])
    t_r = np.array([r["t_s"] for r in ref.history])
    Ts = np.array([r["T_surface_K"] for r in sph.history])
    Tr = np.interp(t_s, t_r, [r["T_surface_K"] for r in ref.history])
    ms = sph.history[-1]["evaporated_mass_kg_m2"]
    mr = ref.history[-1]["evaporated_mass_kg_m2"]
    later = t_s >= 1.0
    return {"surface_temperature_max_abs_K": float(np.max(np.abs(Ts - Tr)[later])),
            "surface_temperature_t0_abs_K": float(abs(Ts[0] - Tr[0])), "evaporated_mass_rel": abs(ms - mr) / abs(mr)}


#: limits of the checks; deviations without one are reported only
LIMITS = {"heatup_time_rel": 0.05, "evaporation_constant_rel": 0.05, "evaporation_constant_sph_vs_theory_rel": 0.05,
          "evaporation_constant_1d_vs_theory_rel": 0.01, "surface_temperature_max_abs_K": 1.0, "evaporated_mass_rel": 0.05}


def _resolution_override(name: str, level: float) -> str:
    if name == "fig1-basin":
        return f"geometry.spacing_m={0.25e-3 * 10.0 / level!r}"
    return f"geometry.particles_per_radius={level!r}"


def validate_fig1(out: str | Path, resolutions: list[float] | None = None, progress: bool = False, overrides=()) -> dict:
    """Run the three Figure 1 cases in SPH and 1-D, write the figure and ``validation.json``
    (removed at the start, written when every run has ended).

    ``resolutions``: extra SPH resolutions (particles per radius; for the basin the spacing is
    scaled alike, 10 = 0.25 mm).  Returns the validation record.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "validation.json").unlink(missing_ok=True)  # a run that fails leaves no record
    checks, reported, results, study = [], {}, {}, {}
    for name in FIG1:
        case = builtin_case(name, overrides)
        ref = run_case(case.model_copy(update={"model": "reference1d"}), out / name / "ref1d", force=True)
        sph = run_case(case, out / name / "sph", progress=progress, force=True)
        results[name] = (sph.history, ref.history)
        for key, value in deviations(name, sph, ref).items():
            if key in LIMITS:
                checks.append({"name": f"{name}: {key}", "measured": value, "limit": LIMITS[key],
                               "passed": bool(value <= LIMITS[key])})
            else:
                reported[f"{name}: {key}"] = value
        if resolutions:
            study[name] = []
            for level in resolutions:
                c = builtin_case(name, [*overrides, _resolution_override(name, level)])
                run = run_case(c, out / name / f"sph-res{level:g}", figures=False, force=True)
                study[name].append({"resolution": level, "particles": run.summary["particles"],
                                    "wall_s": run.summary["wall_s"], **deviations(name, run, ref)})
    figure1(results, out / "figure1.png")
    record = {"checks": checks, "passed": all(c["passed"] for c in checks), "reported": reported,
              "figure": str(out / "figure1.png")}
    if study:
        record["resolution_study"] = study
    write_json(out / "validation.json", record)
    return record


SUSPENSION = ("suspension-large-strong", "suspension-large-weak", "suspension-small-strong", "suspension-small-weak")


def _at_liquid_fraction(rows: list[dict], key: str, fraction: float) -> float | None:
    """``key`` of the first history row whose liquid mass fraction is at or below ``fraction``, so
    that runs drying at different rates compare at equal stages; None if the run never got there."""
    for r in rows:
        if r["liquid_mass_fraction"] <= fraction:
            return float(r[key])
    return None


def suspension_checks(results: dict, stage: float = 0.5) -> list[dict]:
    """The paper's claims on Figures 2 and 3 as comparisons of measured numbers.

    ``results[case] = RunResult``.  Clusters, porosity and pore size are compared at the end of
    the runs (2 s, the paper's last row; none of the four dries below 28 % of its liquid by then),
    the surface coverage when a run's liquid has fallen to ``stage`` of its initial mass; a run
    that never got there fails the claim with that reason."""
    def final(case, key):
        return float(results[case].summary[key])

    ls, lw, ss, sw = SUSPENSION
    checks = []

    def add(name, a, b, relation, reason=None):
        measured = a is not None and b is not None
        passed = measured and (a > b if relation == ">" else a < b)
        check = {"name": name, "measured": a, "against": b, "relation": relation, "passed": bool(passed)}
        checks.append(check if measured else {**check, "reason": reason})

    for strong, weak in ((ls, lw), (ss, sw)):
        # "smaller clusters" is the same claim: both runs have the same bodies, and the mean
        # cluster size is their number over the cluster count
        size = strong.split("-")[1]
        add(f"{size} solids: strong attraction keeps more (so smaller) clusters (count, at the end)",
            final(strong, "solid_cluster_count"), final(weak, "solid_cluster_count"), ">")
    add("large solids: strong attraction gives the denser product (final porosity)",
        final(ls, "porosity"), final(lw, "porosity"), "<")
    add("large solids: weak attraction gives the larger pores (final mean pore size)",
        final(lw, "mean_pore_size_m"), final(ls, "mean_pore_size_m"), ">")
    for case in SUSPENSION:
        rows = results[case].history
        early = max(r["normalised_drying_rate"] for r in rows if 0 < r["t_s"] <= 0.5)
        add(f"{case}: the drying rate falls as solids cover the surface (final / first-period normalised rate)",
            rows[-1]["normalised_drying_rate"] / early, 0.5, "<")
    crust = {c: _at_liquid_fraction(results[c].history, "surface_solid_fraction", stage) for c in (sw, ss)}
    short = [f"{c} never reached liquid fraction {stage:g} (lowest "
             f"{min(r['liquid_mass_fraction'] for r in results[c].history):.3g})" for c in (sw, ss) if crust[c] is None]
    add(f"small solids, weak attraction: a partial crust (surface solid fraction, liquid at {stage:g})",
        crust[sw], crust[ss], ">", "; ".join(short) or None)
    return checks


PERTURBED = ("suspension-small-weak", "flow.liquid_solid", 0.9 * 1.001)  # a 0.1 % change of one input


def robustness_check(name: str, summary: dict | None, t_end: float, failure: str | None = None) -> dict:
    """A run finished its ``run.t_end_s`` without a numerical failure and no condensed particle ever
    left the droplet (``detached_particles_max`` 0); ``failure``: the message of a run that stopped."""
    label = f"{name}: finishes without a numerical failure or a detached particle (most detached)"
    if failure is not None:
        return {"name": label, "measured": None, "relation": "==", "against": 0, "passed": False, "reason": failure}
    detached = int(summary["detached_particles_max"])
    finished = float(summary["t_end_s"]) >= t_end * (1.0 - 1e-9)
    check = {"name": label, "measured": detached, "relation": "==", "against": 0, "t_end_s": float(summary["t_end_s"]),
             "passed": bool(finished and detached == 0)}
    if not finished:
        check["reason"] = f"stopped at t = {summary['t_end_s']:g} s of {t_end:g} s"
    return check


def check_line(c: dict) -> str:
    """One line of a suspension check: PASS/FAIL, name, measured, relation, reference (or the reason)."""
    head = f"{'PASS' if c['passed'] else 'FAIL'}  {c['name']:75s}"
    if c.get("measured") is None:
        return f"{head} {c.get('reason', 'not measured')}"
    text = f"{head} {c['measured']:.4g} {c['relation']} {c['against']:.4g}"
    return f"{text}  ({c['reason']})" if c.get("reason") else text


def validate_suspension(out: str | Path, progress: bool = False, overrides=()) -> dict:
    """Run the four suspension cases, draw the Figure 2/3 rows and check the paper's claims
    (:func:`suspension_checks`); then the robustness of each run and of ``suspension-small-weak``
    with ``flow.liquid_solid`` changed by 0.1 % (:func:`robustness_check`: it finishes without a
    numerical failure or a particle leaving the droplet).  Writes ``validation.json`` (removed at
    the start, written when every run has ended), ``suspension.png`` and ``suspension-drying.png``
    into ``out``."""
    from .loop import NumericalFailure
    from .plotting import suspension_history_figure, suspension_snapshots_figure

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "validation.json").unlink(missing_ok=True)
    base, key, value = PERTURBED
    runs = {name: (name, list(overrides)) for name in SUSPENSION}
    runs[f"{base}-perturbed"] = (base, list(overrides) + [f"{key}={value!r}"])
    results, robustness = {}, []
    for label, (name, sets) in runs.items():
        case = builtin_case(name, sets)
        try:
            results[label] = run_case(case, out / label, progress=progress, force=True)
            robustness.append(robustness_check(label, results[label].summary, case.run.t_end_s))
        except NumericalFailure as err:
            robustness.append(robustness_check(label, None, case.run.t_end_s, str(err).splitlines()[0]))
    missing = [n for n in SUSPENSION if n not in results]
    if missing:
        checks = [{"name": "the paper's claims on Figures 2 and 3", "measured": None, "relation": "", "against": None,
                   "passed": False, "reason": f"no result of {', '.join(missing)}"}]
        record = {"checks": checks + robustness, "passed": False}
        write_json(out / "validation.json", record)
        return record
    suspension_snapshots_figure({n: out / n / "snapshots.h5" for n in SUSPENSION}, out / "suspension.png")
    suspension_history_figure({n: results[n].history for n in SUSPENSION}, out / "suspension-drying.png")
    checks = suspension_checks(results) + robustness
    keys = ("liquid_mass_fraction", "porosity", "mean_pore_size_m", "solid_cluster_count", "mean_cluster_size",
            "surface_solid_fraction", "first_period_end_s", "wall_s")
    record = {"checks": checks, "passed": all(c["passed"] for c in checks), "figure": str(out / "suspension.png"),
              "summaries": {n: {k: results[n].summary.get(k) for k in keys} for n in results}}
    write_json(out / "validation.json", record)
    return record
