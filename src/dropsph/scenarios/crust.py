"""The two-period 1-D droplet with suspended solids (``geometry.kind = "crust-droplet"``): a
constant-rate period, a crust once the surface solid fraction reaches ``crust.threshold``, then a
diffusion-limited period through the crust with ``D_eff/D`` from ``crust.D_eff_over_D`` or a
``dropsph rve`` record (:mod:`dropsph.crust1d`; the paper's Outlook)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..config import Case, CaseError
from ..crust1d import CrustDroplet
from ..loop import output_times
from .base import ALL, Scenario, Solved
from .common import liquid_properties, transfer_law


def crust_ratio(case: Case) -> float:
    """``D_eff/D`` of the crust: from the ``crust.rve`` record when given, else ``crust.D_eff_over_D``."""
    if not case.crust.rve:
        return case.crust.D_eff_over_D
    path = Path(case.crust.rve)
    if "\0" in case.crust.rve:
        raise CaseError("crust.rve: a NUL byte in the path")
    if path.exists() and not path.is_file():
        raise CaseError(f"crust.rve: '{path}' is not a file")
    if path.is_file() and path.stat().st_size > 1 << 24:
        raise CaseError(f"crust.rve: '{path}' is larger than 16 MiB; not a dropsph rve record")
    try:
        ratio = float(json.loads(path.read_text())["D_eff_over_D"])
    except FileNotFoundError:
        raise CaseError(f"crust.rve: no such file '{path}'") from None
    except OSError as err:
        raise CaseError(f"crust.rve: cannot read '{path}' ({err.strerror})") from None
    except (json.JSONDecodeError, UnicodeDecodeError, KeyError, TypeError, ValueError):
        raise CaseError(f"crust.rve: '{path}' is not a dropsph rve record (needs a number D_eff_over_D)") from None
    if not ratio > 0:
        raise CaseError(f"crust.rve: D_eff_over_D in '{path}' must be > 0 (no path through the crust), got {ratio}")
    return ratio


class CrustDropletScenario(Scenario):
    kind = "crust-droplet"
    description = "1-D droplet with suspended solids: constant-rate period, crust, diffusion-limited period"
    models = ("reference1d",)
    reads = {"geometry": {"kind", "radius_m"}, "gas": ALL, "transfer": ALL, "vapour_pressure": ALL,
             "liquid": {"reference_temperature_K"}, "crust": ALL}
    summary_keys = ("crust_time_s", "drying_time_s", "D_eff_over_D", "biot_number", "final_T_K", "wall_s")

    def check(self, case):
        super().check(case)
        if case.crust.threshold <= case.crust.solid_fraction:
            raise ValueError("crust.threshold: must exceed crust.solid_fraction")
        if not (case.transfer.heat and case.transfer.mass):
            raise ValueError("transfer: the two-period crust model needs heat and mass transfer on")
        crust_ratio(case)  # a crust.rve record that cannot be read stops the run before it starts

    def solve(self, case):
        c = case.crust
        ratio = crust_ratio(case)
        model = CrustDroplet(liquid_properties(case), transfer_law(case), case.geometry.radius_m,
                             case.initial.temperature_K, c.solid_fraction, c.threshold, ratio, c.solid_density_kg_m3,
                             c.solid_heat_capacity_J_kgK)
        times = output_times(case.run.t_end_s, case.run.output_interval_s)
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
        return Solved(rows, summary)

    def figures(self, case, rows, folder):
        from ..plotting import crust_figure

        crust_figure({case.name: rows}, folder / "history.png")


CRUST_DROPLET = CrustDropletScenario()
