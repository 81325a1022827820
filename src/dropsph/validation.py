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
