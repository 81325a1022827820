"""``dropsph validate fig1``: SPH against the 1-D reference model on the paper's Figure 1 cases.

Checks (limits from the project's acceptance criteria): heat-up time within 5 %; d^2-law
evaporation constant within 5 %; basin surface temperature within 1 K at every output time and
evaporated mass within 5 % at the end.  With ``resolutions`` the SPH runs are repeated at those
particle resolutions and the deviations are reported per resolution.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np

from . import cases
from .config import apply_override, validate
from .io import write_json
from .plotting import figure1
from .runner import run_case

FIG1 = ("fig1-heatup", "fig1-d2law", "fig1-basin")


def _case(name, overrides=()):
    data = tomllib.loads(cases.text(name))
    for o in overrides:
        apply_override(data, o)
    return validate(data)


def deviations(name: str, sph, ref) -> dict[str, float]:
    """Measured SPH-vs-1-D deviations of one Figure 1 case."""
    if name == "fig1-heatup":
        a, b = sph.summary["heatup_time_s"], ref.summary["heatup_time_s"]
        return {"heatup_time_rel": abs(a - b) / b}
    if name == "fig1-d2law":
        a, b = sph.summary["evaporation_constant_m2_s"], ref.summary["evaporation_constant_m2_s"]
        return {"evaporation_constant_rel": abs(a - b) / b}
    t_s = np.array([r["t_s"] for r in sph.history])
    t_r = np.array([r["t_s"] for r in ref.history])
    Ts = np.array([r["T_surface_K"] for r in sph.history])
    Tr = np.interp(t_s, t_r, [r["T_surface_K"] for r in ref.history])
    ms = sph.history[-1]["evaporated_mass_kg_m2"]
    mr = ref.history[-1]["evaporated_mass_kg_m2"]
    return {"surface_temperature_max_abs_K": float(np.max(np.abs(Ts - Tr))), "evaporated_mass_rel": abs(ms - mr) / abs(mr)}


LIMITS = {"heatup_time_rel": 0.05, "evaporation_constant_rel": 0.05, "surface_temperature_max_abs_K": 1.0, "evaporated_mass_rel": 0.05}


def _resolution_override(name: str, level: float) -> str:
    if name == "fig1-basin":
        return f"geometry.spacing_m={0.25e-3 * 10.0 / level!r}"
    return f"geometry.particles_per_radius={level!r}"


def validate_fig1(out: str | Path, resolutions: list[float] | None = None, progress: bool = False, overrides=()) -> dict:
    """Run the three Figure 1 cases in SPH and 1-D, write the figure and ``validation.json``.

    ``resolutions``: extra SPH resolutions (particles per radius; for the basin the spacing is
    scaled alike, 10 = 0.25 mm).  Returns the validation record.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    checks, results, study = [], {}, {}
    for name in FIG1:
        case = _case(name, overrides)
        ref = run_case(case.model_copy(update={"model": "reference1d"}), out / name / "ref1d")
        sph = run_case(case, out / name / "sph", progress=progress)
        results[name] = (sph.history, ref.history)
        for key, value in deviations(name, sph, ref).items():
            checks.append({"name": f"{name}: {key}", "measured": value, "limit": LIMITS[key], "passed": bool(value <= LIMITS[key])})
        if resolutions:
            study[name] = []
            for level in resolutions:
                c = _case(name, [*overrides, _resolution_override(name, level)])
                run = run_case(c, out / name / f"sph-res{level:g}", figures=False)
                study[name].append({"resolution": level, "particles": run.summary["particles"],
                                    "wall_s": run.summary["wall_s"], **deviations(name, run, ref)})
    figure1(results, out / "figure1.png")
    record = {"checks": checks, "passed": all(c["passed"] for c in checks), "figure": str(out / "figure1.png")}
    if study:
        record["resolution_study"] = study
    write_json(out / "validation.json", record)
    return record
