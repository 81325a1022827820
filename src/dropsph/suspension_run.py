"""Running a suspension case: the flow solver, its morphology history and summary.

History rows (``history.csv``) of a suspension run, one per output time:

``liquid_mass_kg`` (per metre depth in 2-D), ``liquid_mass_fraction`` (of the initial liquid),
``evaporated_mass_kg``, ``evaporation_rate_kg_s`` (mean over the last output interval),
``normalised_drying_rate`` (that rate over the rate of a pure liquid disc of the droplet's
current condensed area, ``m'' 2 pi R_eq``: 1 in the first drying period, falling when solids
cover the surface), ``surface_solid_fraction``, ``solid_cluster_count``, ``mean_cluster_size``,
``largest_cluster``, ``porosity``, ``mean_pore_size_m``, ``liquid_particles``, ``steps``.

The summary adds ``first_period_end_s``: the first output time at which the normalised drying
rate falls below ``morphology.first_period_threshold`` (NaN while it has not).
"""

from __future__ import annotations

import numpy as np

from .config import Case
from .morphology import pore_structure, solid_clusters, surface_solid_fraction
from .particles import Phase
from .physics.evaporation import scaled_flux
from .physics.surface import surface_weight
from .suspension import suspension_droplet


def build_suspension(case: Case):
    """The :class:`~dropsph.flow.FlowSolver` of a ``geometry.kind = "suspension"`` case."""
    g, f = case.geometry, case.flow
    return suspension_droplet(
        radius_spacings=g.radius_m / g.spacing_m, spacing=g.spacing_m, solid_diameter_spacings=g.solid_diameter_spacings,
        solid_pitch_spacings=g.solid_pitch_spacings, cohesion=f.cohesion_m_s2, liquid_solid=f.liquid_solid,
        solid_solid=f.solid_solid, liquid_liquid=f.liquid_liquid, density=f.density_kg_m3, viscosity=f.viscosity_Pa_s,
        layers_per_s=case.drying.layers_per_s, shifting=f.shifting, relax=f.relax)


def surface_areas(solver) -> np.ndarray:
    """Surface area of every condensed particle (liquid and solid) [m^(dim-1)], from the colour with
    the particles' flow volumes (the droplet outline that the gas would see)."""
    p = solver.p
    cond = p.condensed
    pairs = solver._pairs_at(p.x, solver._active())
    vol = solver.flow_mass / p.rho
    s, _, _ = surface_weight(p.x, vol, cond, pairs, p.spacing, solver.models.cutoff_spacings)
    return np.where(cond, s * vol, 0.0)


class SuspensionObserver:
    """Builds the history rows of a suspension run (see the module docstring)."""

    def __init__(self, case: Case, solver):
        self.case, self.solver = case, solver
        p = solver.p
        self.liquid0 = float(p.m[p.liquid].sum())
        self.flux = scaled_flux(p.spacing, case.flow.density_kg_m3, layers=case.drying.layers_per_s)
        self.last = None

    def evaporated(self) -> float:
        ev = self.solver.models.evaporation
        return float(ev.evaporated) if ev is not None else 0.0

    def observe(self) -> dict:
        """The history row of the current state; its surface areas, cluster sizes and pore
        structure are kept (``area``, ``sizes``, ``pores``) for the snapshot and the summary."""
        s, p, mo = self.solver, self.solver.p, self.case.morphology
        area = self.area = surface_areas(s)
        cond = p.condensed
        liquid_mass = float(p.m[p.liquid].sum())
        evaporated = self.evaporated()
        if self.last is None or s.t <= self.last[0]:
            rate = float(self.flux * area[p.liquid].sum())  # the instantaneous rate at the start
        else:
            rate = (evaporated - self.last[1]) / (s.t - self.last[0])
        self.last = (s.t, evaporated)
        cond_area = float(np.sum(s.flow_mass[cond] / p.rho[cond]))
        r_eq = np.sqrt(cond_area / np.pi)
        reference_rate = self.flux * 2.0 * np.pi * r_eq
        sizes = self.sizes = solid_clusters(p.x, p.body, p.phase, p.spacing, mo.contact_spacings)
        pores = self.pores = pore_structure(p.x, p.phase, p.spacing, mo.voxels_per_spacing, mo.closing_spacings)
        T = float(self.case.initial.temperature_K)
        return {
            "t_s": s.t, "liquid_mass_kg": liquid_mass, "equivalent_radius_m": r_eq,
            "T_min_K": T, "T_mean_K": T, "T_max_K": T, "T_surface_K": T,
            "evaporation_rate_kg_s": rate, "evaporated_mass_kg": evaporated,
            "liquid_mass_fraction": liquid_mass / self.liquid0 if self.liquid0 > 0 else float("nan"),
            "normalised_drying_rate": rate / reference_rate if reference_rate > 0 else float("nan"),
            "surface_solid_fraction": surface_solid_fraction(area, p.phase),
            "solid_cluster_count": int(sizes.size), "mean_cluster_size": float(sizes.mean()) if sizes.size else float("nan"),
            "largest_cluster": int(sizes[0]) if sizes.size else 0,
            "porosity": pores.porosity, "mean_pore_size_m": pores.mean_pore_size_m,
            "liquid_particles": int(np.count_nonzero(p.liquid)), "steps": s.steps,
        }

    def fields(self) -> dict:
        """Snapshot fields of the state last observed."""
        s, p = self.solver, self.solver.p
        return {"x": p.x, "v": p.v, "m": p.m, "phase": p.phase, "body": p.body, "pressure": s.pressure,
                "surface_area": self.area}


def first_period_end(t, normalised_rate, threshold: float) -> float:
    """First time [s] at which the normalised drying rate falls below ``threshold`` (NaN if never)."""
    t, r = np.asarray(t, float), np.asarray(normalised_rate, float)
    below = np.flatnonzero(r < threshold)
    return float(t[below[0]]) if below.size else float("nan")


def summarise_suspension(case: Case, rows: list[dict], observer: SuspensionObserver) -> dict:
    """Morphology numbers of the last observed state plus the first-period end and the distributions."""
    p, mo = observer.solver.p, case.morphology
    last = rows[-1]
    sizes, pores = observer.sizes, observer.pores
    t = [r["t_s"] for r in rows]
    return {
        "case": case.name, "model": case.model, "t_end_s": float(last["t_s"]),
        "liquid_mass_fraction": last["liquid_mass_fraction"],
        "porosity": pores.porosity, "mean_pore_size_m": pores.mean_pore_size_m,
        "solid_cluster_count": int(sizes.size), "mean_cluster_size": float(sizes.mean()) if sizes.size else float("nan"),
        "largest_cluster": int(sizes[0]) if sizes.size else 0,
        "surface_solid_fraction": last["surface_solid_fraction"],
        "first_period_end_s": first_period_end(t, [r["normalised_drying_rate"] for r in rows], mo.first_period_threshold),
        "solid_bodies": int(p.body.max()) + 1 if p.body.size and p.body.max() >= 0 else 0,
        "solid_area_fraction": float(np.count_nonzero(p.phase == Phase.SOLID) / p.n),
        "cluster_sizes": [int(v) for v in sizes],
        "pore_size_distribution": {"diameter_m": [float(v) for v in pores.pore_diameters_m],
                                   "volume_fraction": [float(v) for v in pores.pore_volume_fraction]},
        "final_T_surface_K": float(case.initial.temperature_K), "final_T_mean_K": float(case.initial.temperature_K),
    }
