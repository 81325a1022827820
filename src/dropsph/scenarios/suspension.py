"""The paper's 2-D suspension droplet (Figures 2 and 3), ``geometry.kind = "suspension"``.

A disc of liquid particles on a square lattice (spacing ``l0``) with solid discs of a given
diameter placed on a coarser square lattice (pitch) inside it; each solid disc is one rigid body
of the same density as the liquid.  Cohesion and wetting by the pair force of eq 22 with strength
``s`` [m s^-2] and the phase-pair factors, given as a surface tension and a contact angle
(:mod:`~dropsph.scenarios.suspension_capillarity`) or as ``s`` and the factors, or, with
``flow.capillarity = "continuum"``, by the balanced continuum surface force with a resolved
contact angle on every disc (2-D, discs of 8 spacings or more); drying with the paper's scaling (``layers`` particle
layers per second from a flat surface); moving particles by :class:`~dropsph.isph.FlowSolver`.
``geometry.solids = false`` leaves the solids out (the liquid disc: the drying-rate control).
Seeded random initial states (``[random]``, what the members of an ensemble vary): the solid
discs at random lattice nodes instead of the square lattice (:func:`solid_centres`) and a
jitter of every liquid particle and every disc (:func:`suspension_particles`).

History rows (``history.csv``) of a suspension run, one per output time:

``liquid_mass_kg`` (per metre depth in 2-D), ``liquid_mass_fraction`` (of the initial liquid),
``evaporated_mass_kg``, ``evaporation_rate_kg_s`` (mean over the last output interval),
``normalised_drying_rate`` (that rate over the rate of a pure liquid disc of the droplet's
current condensed area, ``m'' 2 pi R_eq``: 1 in the first drying period, falling when solids
cover the surface), ``surface_solid_fraction``, ``solid_cluster_count``, ``mean_cluster_size``,
``largest_cluster``, ``porosity``, ``mean_pore_size_m``, ``liquid_particles``,
``detached_particles`` (condensed particles outside the droplet's largest body), ``steps``.

The summary adds ``first_period_end_s``: the first output time at which the normalised drying
rate falls below ``morphology.first_period_threshold`` (NaN while it has not),
``detached_particles_max``, the largest ``detached_particles`` of any row; the structure at the
end (:func:`~dropsph.morphology.radial_structure`, :func:`~dropsph.morphology.coordination_numbers`):
``outer_shell_solid_fraction`` (solid share of the outermost spacing of the envelope),
``shell_thickness_m`` (solid fraction >= 0.5 from the outside in), ``hollowness`` (1 - the solid
share within half the radius), ``core_void_fraction``, ``coordination_number`` (mean number
of solids each solid touches), ``shrinkage`` (the envelope's equivalent radius over the
start's), ``radial_solid_fraction`` (per spacing-wide shell, ``r_over_R``); and the capillarity
against the drying (:func:`~dropsph.scenarios.suspension_capillarity.capillarity_summary`):
``surface_tension_N_m``, ``pair_strength_m_s2``, ``liquid_solid_factor``, ``contact_angle_deg``, ``drying_velocity_m_s``,
``capillary_number`` (``mu U / sigma``), ``capillary_time_s`` (``sqrt(rho R^3 / sigma)``) and
``capillary_over_drying_time`` (over ``R / U``), ``capillarity_model`` (``pair`` or ``continuum``), and the same with water's surface tension
(``water_...``).
"""

from __future__ import annotations

import numpy as np

from ..config import Case
from ..isph import FlowModels, FlowSolver
from ..lattice import ball
from ..loop import grown_box
from ..morphology import (coordination_numbers, detached_particles, equivalent_radius, pore_structure, radial_structure,
                          solid_clusters, surface_solid_fraction)
from ..particles import Particles, Phase
from ..physics.evaporation import ScaledEvaporation, scaled_flux
from ..physics.pairwise import strength_table
from ..physics.surface import surface_areas
from ..physics.wetting import Wetting
from .base import ALL, CaseJob, Scenario, check_radius_spacings
from .suspension_capillarity import (capillarity_sections, capillarity_summary, check_capillarity, continuum,
                                     pair_parameters, surface_tension)
from .suspension_drying import (TRANSFER_SECTIONS, check_drying, drying_sections, transfer_evaporation, transfer_headline,
                                transfer_state)

MORPHOLOGY_KEYS = ("liquid_mass_fraction", "porosity", "mean_pore_size_m", "solid_cluster_count", "mean_cluster_size",
                   "largest_cluster", "surface_solid_fraction", "first_period_end_s", "outer_shell_solid_fraction",
                   "shell_thickness_m", "hollowness", "core_void_fraction", "coordination_number", "shrinkage")


def _grid(axis: np.ndarray, dim: int) -> np.ndarray:
    """Every point of ``axis`` x ... x ``axis`` (``dim`` times), (n, dim), the last axis fastest."""
    return np.stack(np.meshgrid(*([axis] * dim), indexing="ij"), axis=-1).reshape(-1, dim)


def solid_centres(radius_spacings: float, solid_diameter_spacings: float, solid_pitch_spacings: float,
                  placement: str = "lattice", rng: np.random.Generator | None = None, dim: int = 2) -> np.ndarray:
    """Centres (n, ``dim``) of the solid discs (2-D) or balls (3-D) [spacings], every solid at
    least two spacings inside the surface.

    ``"lattice"``: the nodes of a square (cubic) lattice of ``solid_pitch_spacings`` through the
    centre.  ``"random"``: as many centres, drawn by random sequential addition (a random order of
    the candidate nodes, each kept if it is at least one diameter plus one spacing from every kept
    one) among the particle-lattice nodes (or cell centres, for an even diameter) that the
    lattice rule allows; every solid then has the same particles as on the lattice, so the solid
    fraction and the solid size are those of the lattice exactly.  ``ValueError`` when the
    packing cannot hold them (solid fraction too high for a random packing)."""
    r_solid = 0.5 * solid_diameter_spacings
    limit = radius_spacings - 2.0 - r_solid
    n = int(radius_spacings // solid_pitch_spacings) + 1
    nodes = _grid(np.arange(-n, n + 1) * solid_pitch_spacings, dim)
    lattice = nodes[np.linalg.norm(nodes, axis=1) < limit]
    if placement == "lattice":
        return lattice
    if rng is None:
        raise ValueError("random.solid_placement: a random placement needs a seeded generator")
    m = int(np.ceil(radius_spacings)) + 1
    cand = _grid(np.arange(-m, m + 1, dtype=float), dim)
    cand = cand[np.linalg.norm(cand, axis=1) < limit]
    gap2 = (solid_diameter_spacings + 1.0) ** 2
    for _ in range(20):  # a few fresh orders before giving up
        kept = np.empty((len(lattice), dim))
        k = 0
        for c in cand[rng.permutation(len(cand))]:
            if k == len(lattice):
                break
            if k == 0 or np.min(np.sum((kept[:k] - c) ** 2, axis=1)) >= gap2:
                kept[k] = c
                k += 1
        if k == len(lattice):
            return kept
    what = "discs" if dim == 2 else "balls"
    raise ValueError(f"random.solid_placement: {len(lattice)} solid {what} of {solid_diameter_spacings:g} spacings do not "
                     f"fit a random packing in a droplet of {radius_spacings:g} spacings; use a larger "
                     f"geometry.solid_pitch_spacings or the lattice")


def suspension_particles(radius_spacings: float = 20.0, spacing: float = 0.25e-3, solid_diameter_spacings: float = 4.0,
                         solid_pitch_spacings: float = 7.0, density: float = 998.0, solids: bool = True,
                         placement: str = "lattice", jitter_spacings: float = 0.0, seed: int | None = None,
                         dim: int = 2) -> Particles:
    """Liquid disc (``dim`` 2) or sphere (``dim`` 3) of ``radius_spacings`` on the square (cubic)
    lattice with solid discs (balls), each a rigid body (``body`` index), at the centres of
    :func:`solid_centres` (``placement``); ``solids=False``: the liquid alone.
    ``jitter_spacings`` > 0 moves each liquid particle, and each solid as a whole, by a uniform
    random displacement within +-that in each axis.  ``seed`` seeds numpy's PCG64 for the random
    placement and the jitter (the placement draws first)."""
    x = ball(radius_spacings * spacing, spacing, dim)
    body = np.full(len(x), -1, dtype=np.int64)
    rng = np.random.default_rng(seed) if seed is not None else None
    r_solid = 0.5 * solid_diameter_spacings * spacing
    centres = (solid_centres(radius_spacings, solid_diameter_spacings, solid_pitch_spacings, placement, rng, dim) * spacing
               if solids else np.zeros((0, dim)))
    # the particles sit at cell centres (k + 1/2) l0: even diameters centre the solid on a particle,
    # odd ones on a lattice node between 2^dim particles
    shift = 0.0 if int(round(solid_diameter_spacings)) % 2 else 0.5 * spacing
    b = 0
    for c in centres:
        inside = (np.linalg.norm(x - c - shift, axis=1) < r_solid + 1e-9 * spacing) & (body < 0)
        if np.any(inside):
            body[inside] = b
            b += 1
    if jitter_spacings > 0:
        if rng is None:
            raise ValueError("random.jitter_spacings: a jitter needs a seeded generator")
        step = jitter_spacings * spacing
        liquid = body < 0
        x[liquid] += rng.uniform(-step, step, (int(liquid.sum()), dim))
        shifts = rng.uniform(-step, step, (b, dim))
        x[~liquid] += shifts[body[~liquid]]
    phase = np.where(body >= 0, Phase.SOLID, Phase.LIQUID).astype(np.int8)
    return Particles.from_arrays(x, phase, spacing, 300.0, density, body=body)


def suspension_droplet(radius_spacings: float = 20.0, spacing: float = 0.25e-3, solid_diameter_spacings: float = 4.0,
                       solid_pitch_spacings: float = 7.0, cohesion: float = 1.0, liquid_solid: float = 1.2,
                       solid_solid: float = 1.0, liquid_liquid: float = 1.0, density: float = 998.0,
                       viscosity: float = 1e-3, layers_per_s: float = 5.0, shifting: float = 0.0,
                       relax: float = 0.0, cutoff_spacings: float = 3.1, solids: bool = True, placement: str = "lattice",
                       jitter_spacings: float = 0.0, seed: int | None = None, dim: int = 2,
                       surface_tension: float = 0.0, contact_angle_deg: float = 90.0) -> FlowSolver:
    """A ready-to-run :class:`~dropsph.isph.FlowSolver` of a suspension droplet (``dim`` 2: disc,
    3: sphere).

    Lengths in spacings except ``spacing`` [m]; ``cohesion`` is ``s`` [m s^-2]; ``liquid_solid``,
    ``solid_solid``, ``liquid_liquid`` its phase-pair factors; ``density`` kg m^-3, ``viscosity``
    Pa s; ``layers_per_s`` the drying-rate scaling (0: no drying); ``solids``, ``placement``,
    ``jitter_spacings``, ``seed`` and ``dim`` as in :func:`suspension_particles`.
    ``surface_tension`` > 0 [N/m]: the continuum capillarity instead of the pair force's
    (:mod:`~dropsph.scenarios.suspension_capillarity`): the balanced surface force with the
    contact angle ``contact_angle_deg`` on every disc, the pair force between solids of different
    bodies only (inside one body it squeezed the body in the projection, docs/method.md)."""
    p = suspension_particles(radius_spacings, spacing, solid_diameter_spacings, solid_pitch_spacings, density, solids=solids,
                             placement=placement, jitter_spacings=jitter_spacings, seed=seed, dim=dim)
    evaporation = (ScaledEvaporation(flux=scaled_flux(spacing, density, layers=layers_per_s), cutoff_spacings=cutoff_spacings)
                   if layers_per_s > 0 else None)
    wetting = None
    if surface_tension > 0:
        liquid_liquid = liquid_solid = 0.0
        wetting = Wetting(contact_angle_deg, wall_point=None)
    models = FlowModels(density=density, viscosity=viscosity, shifting=shifting, relax=relax,
                        cohesion=strength_table(cohesion, liquid_liquid=liquid_liquid, solid_solid=solid_solid,
                                                liquid_solid=liquid_solid),
                        cohesion_in_bodies=wetting is None, evaporation=evaporation, cutoff_spacings=cutoff_spacings,
                        surface_tension=surface_tension, wetting=wetting)
    return FlowSolver(p, models)


def build_suspension(case: Case) -> FlowSolver:
    """The :class:`~dropsph.isph.FlowSolver` of a suspension case (with ``drying.mode = "transfer"``
    the drying law of :mod:`~dropsph.scenarios.suspension_drying`, the particles at the initial temperature)."""
    g, f, r = case.geometry, case.flow, case.random
    transfer = case.drying.mode == "transfer"
    cohesion, liquid_solid = pair_parameters(case)
    solver = suspension_droplet(
        radius_spacings=g.radius_m / g.spacing_m, spacing=g.spacing_m, solid_diameter_spacings=g.solid_diameter_spacings,
        solid_pitch_spacings=g.solid_pitch_spacings, cohesion=cohesion, liquid_solid=liquid_solid,
        solid_solid=f.solid_solid, liquid_liquid=f.liquid_liquid, density=f.density_kg_m3, viscosity=f.viscosity_Pa_s,
        layers_per_s=0.0 if transfer else case.drying.layers_per_s, shifting=f.shifting, relax=f.relax,
        cutoff_spacings=case.numerics.cutoff_spacings, solids=g.solids, placement=r.solid_placement,
        jitter_spacings=r.jitter_spacings, seed=r.seed, dim=g.dim,
        surface_tension=surface_tension(case) if continuum(case) else 0.0,
        contact_angle_deg=case.solids.contact_angle_deg)
    solver.models.position_update = f.position_update
    if f.capillary_step and not continuum(case):
        solver.models.pair_tension = surface_tension(case)
    if transfer:
        solver.models.evaporation = transfer_evaporation(case)
        solver.p.T = np.full(solver.p.n, float(case.initial.temperature_K))
    return solver


def outline_areas(solver: FlowSolver) -> np.ndarray:
    """Surface area of every condensed particle (liquid and solid) [m^(dim-1)], from the colour with
    the particles' flow volumes (the droplet outline that the gas would see)."""
    p = solver.p
    area, _ = surface_areas(p.x, solver.flow_mass / p.rho, p.condensed, solver.pairs(), p.spacing,
                            solver.models.cutoff_spacings)
    return area


def first_period_end(t, normalised_rate, threshold: float) -> float:
    """First time [s] at which the normalised drying rate falls below ``threshold`` (NaN if never)."""
    t, r = np.asarray(t, float), np.asarray(normalised_rate, float)
    below = np.flatnonzero(r < threshold)
    return float(t[below[0]]) if below.size else float("nan")


class SuspensionJob(CaseJob):
    """A suspension run; its rows are the morphology history of the module docstring."""

    def __init__(self, case: Case):
        solver = build_suspension(case)
        super().__init__(case, solver, domain=grown_box(solver.p.x, 20.0))  # no walls: only a particle flung far out
        p = solver.p
        self.liquid0 = float(p.m[p.liquid].sum())
        self.flux = scaled_flux(p.spacing, case.flow.density_kg_m3, layers=case.drying.layers_per_s)
        self.transfer = case.drying.mode == "transfer"
        self.last = None
        self.capillarity = capillarity_summary(case)
        mo = case.morphology
        self.envelope0 = pore_structure(p.x, p.phase, p.spacing, mo.voxels_per_spacing, mo.closing_spacings).envelope_volume

    @property
    def by_gas(self) -> bool:
        """Whether the run dries by the gas (``drying.mode = "transfer"``; False for a checkpoint written without the mode)."""
        return bool(self.__dict__.get("transfer"))

    def evaporated(self) -> float:
        ev = self.model.models.evaporation
        return float(ev.evaporated) if ev is not None else 0.0

    def observe(self) -> dict:
        """The history row of the current state; its surface areas, cluster sizes and pore
        structure are kept (``area``, ``sizes``, ``pores``) for the snapshot and the summary."""
        s, p, mo = self.model, self.model.p, self.case.morphology
        area = self.area = outline_areas(s)
        cond = p.condensed
        liquid_mass = float(p.m[p.liquid].sum())
        evaporated = self.evaporated()
        T = float(self.case.initial.temperature_K)
        extra, flux, rate = {"T_min_K": T, "T_mean_K": T, "T_max_K": T, "T_surface_K": T}, self.flux, None
        speed = 1.0  # drying time per flow time
        if self.by_gas:
            extra, flux, rate = transfer_state(s)
            speed = s.models.evaporation.acceleration
        if self.last is None or s.t <= self.last[0]:
            rate = float(self.flux * area[p.liquid].sum()) if rate is None else rate  # the instantaneous rate at the start
        else:
            rate = (evaporated - self.last[1]) / (speed * (s.t - self.last[0]))
        self.last = (s.t, evaporated)
        dim = p.x.shape[1]
        r_eq = equivalent_radius(float(np.sum(s.flow_mass[cond] / p.rho[cond])), dim)
        # the rate of a pure liquid disc (sphere) of the condensed volume
        reference_rate = flux * 2.0 * np.pi * r_eq if dim == 2 else flux * 4.0 * np.pi * r_eq**2
        sizes = self.sizes = solid_clusters(p.x, p.body, p.phase, p.spacing, mo.contact_spacings)
        pores = self.pores = pore_structure(p.x, p.phase, p.spacing, mo.voxels_per_spacing, mo.closing_spacings)
        return {
            "t_s": s.t, "liquid_mass_kg": liquid_mass, "equivalent_radius_m": r_eq, **extra,
            "evaporation_rate_kg_s": rate, "evaporated_mass_kg": evaporated,
            "liquid_mass_fraction": liquid_mass / self.liquid0 if self.liquid0 > 0 else float("nan"),
            "normalised_drying_rate": rate / reference_rate if reference_rate > 0 else float("nan"),
            "surface_solid_fraction": surface_solid_fraction(area, p.phase),
            "solid_cluster_count": int(sizes.size), "mean_cluster_size": float(sizes.mean()) if sizes.size else float("nan"),
            "largest_cluster": int(sizes[0]) if sizes.size else 0,
            "porosity": pores.porosity, "mean_pore_size_m": pores.mean_pore_size_m,
            "liquid_particles": int(np.count_nonzero(p.liquid)),
            "detached_particles": detached_particles(s.pairs(), cond), "steps": s.steps,
        }

    def stop(self, row) -> bool:
        """A ``transfer`` run ends when its mass-equivalent radius falls below ``run.stop_radius_fraction`` of the start's."""
        return self.by_gas and (
            row["mass_equivalent_radius_m"] < self.case.run.stop_radius_fraction * self.rows[0]["mass_equivalent_radius_m"])

    def fields(self) -> dict:
        """Snapshot fields of the state last observed."""
        s, p = self.model, self.model.p
        out = {"x": p.x, "v": p.v, "m": p.m, "phase": p.phase, "body": p.body, "pressure": s.pressure,
               "surface_area": self.area}
        return {**out, "T": p.T} if self.by_gas else out

    def arrays(self):
        s = self.model
        out = {"position": s.p.x, "velocity": s.p.v, "mass": s.p.m, "pressure": s.pressure}
        return {**out, "temperature": s.p.T} if self.by_gas else out

    def positions(self):
        return self.model.p.x

    def summary(self) -> dict:
        """Morphology numbers of the last observed state plus the first-period end and the distributions."""
        case, rows = self.case, self.rows
        p, mo = self.model.p, case.morphology
        last = rows[-1]
        sizes, pores = self.sizes, self.pores
        t = [r["t_s"] for r in rows]
        radial = radial_structure(p.x, p.phase, p.spacing, voxels_per_spacing=mo.voxels_per_spacing,
                                  closing_spacings=mo.closing_spacings)
        contacts = coordination_numbers(p.x, p.body, p.phase, p.spacing, mo.contact_spacings)
        dim = p.x.shape[1]
        envelope0 = self.__dict__.get("envelope0", float("nan"))  # NaN for a checkpoint written without it
        structure = {
            "outer_shell_solid_fraction": radial.outer_shell_solid_fraction if radial else float("nan"),
            "shell_thickness_m": radial.shell_thickness_m if radial else float("nan"),
            "hollowness": radial.hollowness if radial else float("nan"),
            "core_void_fraction": radial.core_void_fraction if radial else float("nan"),
            "coordination_number": float(contacts.mean()) if contacts.size else float("nan"),
            "shrinkage": (equivalent_radius(pores.envelope_volume, dim) / equivalent_radius(envelope0, dim)
                          if envelope0 > 0 else float("nan")),
            "radial_solid_fraction": {"r_over_R": [float(v) for v in radial.r_over_R] if radial else [],
                                      "solid_fraction": [float(v) for v in radial.solid_fraction] if radial else []},
        }
        return {
            "case": case.name, "model": case.model, "t_end_s": float(last["t_s"]),
            "liquid_mass_fraction": last["liquid_mass_fraction"],
            "porosity": pores.porosity, "mean_pore_size_m": pores.mean_pore_size_m,
            "solid_cluster_count": int(sizes.size), "mean_cluster_size": float(sizes.mean()) if sizes.size else float("nan"),
            "largest_cluster": int(sizes[0]) if sizes.size else 0,
            "surface_solid_fraction": last["surface_solid_fraction"],
            "first_period_end_s": first_period_end(t, [r["normalised_drying_rate"] for r in rows], mo.first_period_threshold),
            "detached_particles_max": max(int(r.get("detached_particles", 0)) for r in rows),
            "solid_bodies": int(p.body.max()) + 1 if p.body.size and p.body.max() >= 0 else 0,
            "solid_area_fraction": float(np.count_nonzero(p.phase == Phase.SOLID) / p.n),
            "cluster_sizes": [int(v) for v in sizes],
            "pore_size_distribution": {"diameter_m": [float(v) for v in pores.pore_diameters_m],
                                       "volume_fraction": [float(v) for v in pores.pore_volume_fraction]},
            "final_T_surface_K": float(case.initial.temperature_K), "final_T_mean_K": float(case.initial.temperature_K),
            "steps": self.model.steps, "particles": self.model.p.n, **structure, **self.capillarity,
            **(transfer_headline(case, rows) if self.by_gas else {}),
        }


class Suspension(Scenario):
    kind = "suspension"
    description = ("droplet of liquid and rigid solids with moving particles (paper Figures 2-3; 2-D disc or 3-D sphere), "
                   "dried by the scaled flux or by the gas")
    reads = {"geometry": {"kind", "radius_m", "spacing_m", "solid_diameter_spacings", "solid_pitch_spacings", "solids",
                          "dim"},
             "flow": ALL, "drying": ALL, "morphology": ALL, "random": ALL, "numerics": ALL,
             **{section: ALL for section in TRANSFER_SECTIONS}, "liquid": {"reference_temperature_K", "surface_tension_N_m"},
             "solids": {"contact_angle_deg"}, "reference1d": ALL}
    summary_keys = MORPHOLOGY_KEYS + ("heatup_time_s", "evaporation_constant_m2_s", "wet_bulb_temperature_K", "wall_s")
    products = ("snapshots.png",)
    resolution_key = "geometry.spacing_m"

    def particles(self, case):
        g = case.geometry
        n = g.radius_m / g.spacing_m
        return (np.pi * n**2 if g.dim == 2 else 4.0 / 3.0 * np.pi * n**3), g.dim

    def check(self, case):
        super().check(case)
        check_radius_spacings(case, "a suspension")
        check_drying(case)
        check_capillarity(case)
        g = case.geometry
        if g.solid_pitch_spacings < g.solid_diameter_spacings:
            raise ValueError("geometry.solid_pitch_spacings: must be at least geometry.solid_diameter_spacings")
        if g.solids and case.random.solid_placement == "random":  # the packing fits (a few ms)
            solid_centres(g.radius_m / g.spacing_m, g.solid_diameter_spacings, g.solid_pitch_spacings, "random",
                          np.random.default_rng(case.random.seed), g.dim)

    def sections_of(self, case):
        return capillarity_sections(drying_sections(self.sections(), case), case)

    def random_inputs(self, case):
        r = case.random
        keys = ["random.solid_placement"] if case.geometry.solids and r.solid_placement == "random" else []
        return keys + (["random.jitter_spacings"] if r.jitter_spacings > 0 else [])

    def job(self, case):
        return SuspensionJob(case)

    def figures(self, case, rows, folder):
        from ..plotting import suspension_history_figure, suspension_snapshots_figure

        suspension_history_figure({case.name: rows}, folder / "history.png")
        suspension_snapshots_figure({case.name: folder / "snapshots.h5"}, folder / "snapshots.png")


SUSPENSION = Suspension()
