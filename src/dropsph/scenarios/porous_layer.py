"""The porous layer of the paper's Figure 4, ``geometry.kind = "porous-layer"``: diffusion-limited
drying of a liquid-filled layer with large pores on the left and small ones on the right
(:class:`~dropsph.porous.VapourDrying`, eq 16-17), isothermal at ``initial.temperature_K``.  The
fixed gas above holds ``gas.relative_humidity`` times the saturation pressure of the configured
vapour-pressure model at that temperature, the liquid that saturation pressure.

History rows: ``t_s``, ``liquid_mass_kg``, ``vapour_mass_kg``, ``vapour_left_kg``, ``water_total_kg``,
``water_balance_error``, ``evaporated_mass_kg``, ``front_depth_large_pores_m``,
``front_depth_small_pores_m`` (mean depth of the emptied pore space of each half), ``gas_particles``
and ``drying_rate_kg_s`` (since the previous row); all per metre of depth.
"""

from __future__ import annotations

import numpy as np

from ..config import Case
from ..loop import grown_box
from ..particles import Phase
from ..porous import PorousLayer, VapourDrying, porous_layer
from ..properties import water_liquid
from .base import ALL, CaseJob, Scenario
from .common import far_field_vapour_pressure, saturation_model


def porous_layer_of(case: Case) -> PorousLayer:
    """The :class:`~dropsph.porous.PorousLayer` that a porous-layer case describes."""
    po = case.porous
    return porous_layer(case.geometry.spacing_m, po.width_spacings, po.depth_spacings, po.gas_spacings,
                        tuple(po.radii_spacings), po.pitch_large_spacings, po.pitch_small_spacings)


def front_depths(drying: VapourDrying, layer: PorousLayer, initial_liquid: np.ndarray, liquid_density: float):
    """Mean depth [m] of the emptied pore space of each half, ``(emptied pore area) / (pore area)
    * depth``: 0 while full, the layer's depth when empty; (large-pore side, small-pore side)."""
    out = []
    for s in (0, 1):
        pores = initial_liquid & (layer.side == s)
        full = pores.sum() * liquid_density * drying.vol
        left = drying.m[pores & (drying.phase == Phase.LIQUID)].sum()
        out.append(float((full - left) / full * layer.depth))
    return tuple(out)


def summarise_porous(rows: list[dict]) -> dict:
    """Early and late drying rates (means over the first and last fifth of the run), final front
    depths of both sides and the largest water-balance error."""
    t = np.array([r["t_s"] for r in rows])
    rate = np.array([r["drying_rate_kg_s"] for r in rows])
    n = len(rows)
    k = max(1, n // 5)
    early = float(np.nanmean(rate[1:1 + k])) if n > 1 else float("nan")
    late = float(np.nanmean(rate[-k:])) if n > 1 else float("nan")
    return {"t_end_s": float(t[-1]), "drying_rate_early_kg_s": early, "drying_rate_late_kg_s": late,
            "front_depth_large_pores_m": rows[-1]["front_depth_large_pores_m"],
            "front_depth_small_pores_m": rows[-1]["front_depth_small_pores_m"],
            "water_balance_error": float(max(abs(r["water_balance_error"]) for r in rows)),
            "evaporated_mass_kg": rows[-1]["evaporated_mass_kg"]}


class PorousJob(CaseJob):
    """A porous-layer run (see the module docstring)."""

    def __init__(self, case: Case):
        po, T = case.porous, case.initial.temperature_K
        self.layer = porous_layer_of(case)
        self.p_inf = far_field_vapour_pressure(case, T)
        self.rho_l = water_liquid(T, case.gas.pressure_Pa).density / po.speedup
        model = VapourDrying(self.layer.x, self.layer.phase, self.layer.spacing, T, self.p_inf, self.rho_l,
                             move_gas=po.move_gas, cutoff_spacings=case.numerics.cutoff_spacings,
                             saturation=saturation_model(case))
        super().__init__(case, model, domain=grown_box(self.layer.x, 0.1))
        self.initial_liquid = model.phase == Phase.LIQUID
        self.start = model.balance()

    def observe(self):
        d, start = self.model, self.start
        previous = self.rows[-1] if self.rows else None
        b = d.balance()
        large, small = front_depths(d, self.layer, self.initial_liquid, self.rho_l)
        row = {"t_s": d.t, "liquid_mass_kg": b.liquid, "vapour_mass_kg": b.vapour, "vapour_left_kg": b.left,
               "water_total_kg": b.total, "water_balance_error": (b.total - start.total) / start.total,
               "evaporated_mass_kg": start.liquid - b.liquid,
               "front_depth_large_pores_m": large, "front_depth_small_pores_m": small,
               "gas_particles": int(np.sum(d.phase == Phase.GAS))}
        if previous is not None:
            row["drying_rate_kg_s"] = (previous["liquid_mass_kg"] - b.liquid) / (d.t - previous["t_s"])
        else:
            row["drying_rate_kg_s"] = float("nan")
        return row

    def fields(self):
        d = self.model
        return {"x": d.x, "phase": d.phase, "vapour_pressure": d.p, "m": d.m}

    def arrays(self):
        return {"vapour pressure": self.model.p, "mass": self.model.m}

    def positions(self):
        return self.model.x if self.model.gas_flow is not None else None  # fixed unless the gas moves

    def summary(self):
        d, layer = self.model, self.layer
        out = {"case": self.case.name, "model": "sph-porous-layer", **summarise_porous(self.rows), "steps": d.steps,
               "particles": int(len(layer.x)), "liquid_density_kg_m3": self.rho_l, "p_inf_Pa": self.p_inf,
               "p_sat_Pa": d.p_sat, "vapour_diffusivity_m2_s": d.D}
        for name, side in (("large", 0), ("small", 1)):
            out[f"porosity_{name}_pores"] = float(np.mean(layer.phase[layer.side == side] == 0))
        return out


class PorousLayerScenario(Scenario):
    kind = "porous-layer"
    description = "2-D diffusion-limited drying of a liquid-filled porous layer (paper Figure 4)"
    reads = {"geometry": {"kind", "spacing_m"}, "porous": ALL, "gas": {"relative_humidity", "pressure_Pa"},
             "vapour_pressure": {"model", "antoine_A", "antoine_B", "antoine_C"}, "numerics": ALL}
    summary_keys = ("drying_rate_early_kg_s", "drying_rate_late_kg_s", "front_depth_large_pores_m",
                    "front_depth_small_pores_m", "water_balance_error", "steps", "wall_s")
    products = ("snapshots.png",)
    resolution_key = "porous.width_spacings"

    def particles(self, case):
        po = case.porous
        return (po.width_spacings + 6) * (po.depth_spacings + po.gas_spacings + 6), 2

    def check(self, case):
        super().check(case)
        po = case.porous
        if min(po.radii_spacings) <= 0:
            raise ValueError("porous.radii_spacings: radii must be > 0")
        for key in ("pitch_large_spacings", "pitch_small_spacings"):
            if 2 * max(po.radii_spacings) > getattr(po, key):
                raise ValueError(f"porous.{key}: below the largest disc diameter (discs would overlap)")
        if not 274.0 <= case.initial.temperature_K <= 370.0:
            raise ValueError("initial.temperature_K: a porous layer dries isothermally at 274-370 K")
        if case.gas.relative_humidity >= 1.0:
            raise ValueError("gas.relative_humidity: a porous layer dries only below saturation (< 1)")

    def job(self, case):
        return PorousJob(case)

    def figures(self, case, rows, folder):
        from ..plotting import porous_history_figure, porous_snapshots_figure

        porous_history_figure(rows, folder / "history.png")
        porous_snapshots_figure(folder / "snapshots.h5", folder / "snapshots.png")


POROUS_LAYER = PorousLayerScenario()
