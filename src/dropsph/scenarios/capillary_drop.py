"""A free liquid body shaped by its surface tension alone, ``geometry.kind = "capillary-drop"``.

A 2-D disc or square (side ``2 radius_m``) or a 3-D sphere (an octant with three mirror planes, or
the full sphere: ``geometry.symmetry``) of liquid particles on a lattice of ``geometry.spacing_m``,
no gravity, no drying, moved by :class:`~dropsph.isph.FlowSolver` with the balanced continuum
surface force of :mod:`dropsph.physics.capillarity` for ``liquid.surface_tension_N_m`` (default:
water at ``initial.temperature_K``).  It shows what the capillarity model does with a user's
surface tension and viscosity; ``dropsph validate capillarity`` measures the same model against
theory.  ``geometry.shape = "sessile"``: a 2-D half-disc of ``radius_m`` on a fixed flat wall of
four particle layers with the contact angle ``solids.contact_angle_deg`` (:mod:`dropsph.physics.wetting`);
its rows are those of :class:`SessileDropJob`, its summary adds ``contact_angle_deg`` and
``measured_contact_angle_deg``.

History rows (``history.csv``): ``rms_speed_m_s`` (relative to the body's mean velocity),
``interior_pressure_Pa`` (mean pressure within half the equivalent radius of the centre),
``laplace_pressure_Pa`` (``(dim - 1) sigma / R`` of the disc or sphere of the body's volume),
``max_radius_m`` (the largest distance of a particle from the centre plus half a spacing),
``aspect_m`` (the 2-D extents' difference of :func:`aspect`; 0 in 3-D), ``steps``.  The summary adds ``surface_tension_N_m``, ``measured_surface_tension_N_m``
(the last interior pressure times ``R / (dim - 1)``), ``capillary_time_s`` (``sqrt(rho R^3 / sigma)``),
``ohnesorge_number`` (``mu / sqrt(rho sigma R)``) and ``rms_speed_over_capillary`` (the last rms
speed over ``sqrt(sigma / (rho R))``).  SI units.
"""

from __future__ import annotations

import math

import numpy as np

from ..config import Case
from ..isph import FlowModels, FlowSolver
from ..lattice import ball, box
from ..loop import grown_box
from ..neighbours import Boundaries
from ..particles import Particles, Phase
from ..physics.capillarity import laplace_time
from ..physics.wetting import Wetting
from .base import ALL, CaseJob, Scenario, check_radius_spacings
from .common import surface_tension


def liquid_drop(x: np.ndarray, sigma: float = 0.072, viscosity: float = 0.05, spacing: float = 0.25e-3,
                density: float = 998.0, mirrored: bool = False, temperature: float = 300.0,
                cutoff_spacings: float = 3.1) -> FlowSolver:
    """A free liquid body at positions ``x`` (N, dim) [m] with surface tension ``sigma`` N/m and
    ``viscosity`` Pa s, no gravity, no drying; ``mirrored``: symmetry planes through the origin
    on every axis (``x`` in the positive sector); ``temperature`` K (not used by the flow)."""
    p = Particles.from_arrays(np.asarray(x, float), np.full(len(x), Phase.LIQUID, np.int8), spacing, temperature, density)
    dim = p.x.shape[1]
    boundaries = Boundaries(mirror=tuple((a, 0.0) for a in range(dim))) if mirrored else Boundaries()
    models = FlowModels(density=density, viscosity=viscosity, surface_tension=sigma, cutoff_spacings=cutoff_spacings)
    return FlowSolver(p, models, boundaries)


def sessile_drop(radius_spacings: float, start_deg: float, contact_angle_deg: float, sigma: float = 0.072,
                 viscosity: float = 0.1, spacing: float = 0.25e-3, density: float = 998.0, temperature: float = 300.0,
                 cutoff_spacings: float = 3.1) -> FlowSolver:
    """A 2-D drop with the area of a half-disc of ``radius_spacings`` as a lattice cap meeting the
    wall ``y = 0`` at ``start_deg``, on a fixed wall of four particle layers wide enough for the
    cap at ``contact_angle_deg`` (:class:`~dropsph.physics.wetting.Wetting`); no gravity.  SI units."""
    def cap_radius(deg):
        t = math.radians(deg)
        return radius_spacings * math.sqrt((math.pi / 2) / (t - math.sin(t) * math.cos(t)))

    r0 = cap_radius(start_deg)
    half = int(max(r0, cap_radius(contact_angle_deg) * math.sin(math.radians(min(contact_angle_deg, 90.0)))) + 10)
    pts = box((-half * spacing, -4 * spacing), (half * spacing, (2 * r0 + 2) * spacing), spacing)
    centre_y = -r0 * spacing * math.cos(math.radians(start_deg))
    liquid = (pts[:, 1] > 0) & (np.hypot(pts[:, 0], pts[:, 1] - centre_y) < r0 * spacing)
    wall = pts[:, 1] < 0
    x = np.r_[pts[liquid], pts[wall]]
    phase = np.r_[np.full(int(liquid.sum()), Phase.LIQUID), np.full(int(wall.sum()), Phase.SOLID)].astype(np.int8)
    p = Particles.from_arrays(x, phase, spacing, temperature, density)
    models = FlowModels(density=density, viscosity=viscosity, surface_tension=sigma, wetting=Wetting(contact_angle_deg),
                        cutoff_spacings=cutoff_spacings)
    return FlowSolver(p, models, fixed=phase == Phase.SOLID)


def centre(solver: FlowSolver) -> np.ndarray:
    """The body's centre [m]: the mean position, 0 on mirrored axes."""
    c = solver.p.x.mean(axis=0)
    for axis, position in solver.boundaries.mirror:
        c[axis] = position
    return c


def equivalent_radius(solver: FlowSolver) -> float:
    """Radius [m] of the disc (sphere) with the particles' volume (with their mirror images)."""
    p = solver.p
    volume = float(np.sum(solver.flow_mass / p.rho)) * 2.0 ** len(solver.boundaries.mirror)
    dim = p.x.shape[1]
    return math.sqrt(volume / math.pi) if dim == 2 else (3.0 * volume / (4.0 * math.pi)) ** (1.0 / 3.0)


def interior_pressure(solver: FlowSolver, radius: float) -> float:
    """Mean pressure [Pa] of the particles within ``radius / 2`` of the body's centre."""
    r = np.linalg.norm(solver.p.x - centre(solver), axis=1)
    inner = r < 0.5 * radius
    return float(np.mean(solver.pressure[inner]))


def aspect(x: np.ndarray) -> float:
    """``x``-extent minus ``y``-extent [m] of the particles (second moments: ``2 (sqrt<x^2> - sqrt<y^2>)``)."""
    c = x - x.mean(axis=0)
    return float(2.0 * (math.sqrt(np.mean(c[:, 0] ** 2)) - math.sqrt(np.mean(c[:, 1] ** 2))))


def build_drop(case: Case) -> FlowSolver:
    """The :class:`~dropsph.isph.FlowSolver` of a capillary-drop case."""
    g, f = case.geometry, case.flow
    if g.shape == "sessile":
        return sessile_drop(g.radius_m / g.spacing_m, 90.0, case.solids.contact_angle_deg, surface_tension(case),
                            f.viscosity_Pa_s, g.spacing_m, f.density_kg_m3, case.initial.temperature_K,
                            case.numerics.cutoff_spacings)
    octant = g.shape == "sphere" and g.symmetry == "octant"
    if g.shape == "square":
        x = box((-g.radius_m, -g.radius_m), (g.radius_m, g.radius_m), g.spacing_m)
    else:
        x = ball(g.radius_m, g.spacing_m, 3 if g.shape == "sphere" else 2, sector=octant)
    return liquid_drop(x, surface_tension(case), f.viscosity_Pa_s, g.spacing_m, f.density_kg_m3, mirrored=octant,
                       temperature=case.initial.temperature_K, cutoff_spacings=case.numerics.cutoff_spacings)


class CapillaryDropJob(CaseJob):
    """A capillary-drop run; its rows are those of the module docstring."""

    def __init__(self, case: Case):
        solver = build_drop(case)
        super().__init__(case, solver, domain=grown_box(solver.p.x, 20.0))
        self.sigma = solver.models.surface_tension
        self.radius = equivalent_radius(solver)

    def observe(self) -> dict:
        s, p = self.model, self.model.p
        dim = p.x.shape[1]
        v = p.v - p.v.mean(axis=0)
        r = np.linalg.norm(p.x - centre(s), axis=1)
        return {"t_s": s.t, "rms_speed_m_s": math.sqrt(float(np.mean(np.sum(v * v, axis=1)))),
                "interior_pressure_Pa": interior_pressure(s, self.radius),
                "laplace_pressure_Pa": (dim - 1) * self.sigma / self.radius,
                "max_radius_m": float(r.max()) + 0.5 * p.spacing,
                "aspect_m": aspect(p.x) if dim == 2 else 0.0, "steps": s.steps}

    def fields(self) -> dict:
        s, p = self.model, self.model.p
        return {"x": p.x, "v": p.v, "m": p.m, "phase": p.phase, "pressure": s.pressure}

    def arrays(self):
        s = self.model
        return {"position": s.p.x, "velocity": s.p.v, "pressure": s.pressure}

    def positions(self):
        return self.model.p.x

    def summary(self) -> dict:
        case, last = self.case, self.rows[-1]
        f, dim = case.flow, self.model.p.x.shape[1]
        rho, mu, sigma, radius = f.density_kg_m3, f.viscosity_Pa_s, self.sigma, self.radius
        return {"case": case.name, "model": case.model, "t_end_s": float(last["t_s"]), "surface_tension_N_m": sigma,
                "laplace_pressure_Pa": last["laplace_pressure_Pa"], "interior_pressure_Pa": last["interior_pressure_Pa"],
                "measured_surface_tension_N_m": last["interior_pressure_Pa"] * radius / (dim - 1),
                "equivalent_radius_m": radius, "capillary_time_s": laplace_time(rho, radius, sigma),
                "ohnesorge_number": mu / math.sqrt(rho * sigma * radius),
                "rms_speed_over_capillary": last["rms_speed_m_s"] / math.sqrt(sigma / (rho * radius)),
                "max_radius_m": last["max_radius_m"], "steps": self.model.steps, "particles": self.model.p.n}


class SessileDropJob(CapillaryDropJob):
    """A sessile drop (``geometry.shape = "sessile"``): rows ``t_s``, ``rms_speed_m_s`` (liquid),
    ``contact_angle_deg`` (the cap's, :meth:`~dropsph.physics.wetting.Wetting.cap_angle`), ``steps``."""

    def __init__(self, case: Case):
        solver = build_drop(case)
        CaseJob.__init__(self, case, solver, domain=grown_box(solver.p.x, 20.0))
        self.sigma = self.model.models.surface_tension
        self.radius = case.geometry.radius_m
        self.free = None

    def after_step(self) -> None:
        # the last step's free-surface flags, kept by the job (a checkpoint, taken after a step,
        # does not keep the solver's diagnostics of it, and the row may come after a resume)
        self.free = self.model.last.get("free")

    def observe(self) -> dict:
        s, p = self.model, self.model.p
        liquid = p.phase == Phase.LIQUID
        free = self.free
        angle = s.models.wetting.cap_angle(p.x, free & liquid, p.spacing) if free is not None else 90.0
        return {"t_s": s.t, "rms_speed_m_s": math.sqrt(float(np.mean(np.sum(p.v[liquid] ** 2, axis=1)))),
                "contact_angle_deg": angle, "steps": s.steps}

    def summary(self) -> dict:
        case, last = self.case, self.rows[-1]
        f = case.flow
        rho, mu, sigma, radius = f.density_kg_m3, f.viscosity_Pa_s, self.sigma, self.radius
        return {"case": case.name, "model": case.model, "t_end_s": float(last["t_s"]), "surface_tension_N_m": sigma,
                "contact_angle_deg": case.solids.contact_angle_deg, "measured_contact_angle_deg": last["contact_angle_deg"],
                "capillary_time_s": laplace_time(rho, radius, sigma), "ohnesorge_number": mu / math.sqrt(rho * sigma * radius),
                "rms_speed_over_capillary": last["rms_speed_m_s"] / math.sqrt(sigma / (rho * radius)),
                "steps": self.model.steps, "particles": self.model.p.n}


class CapillaryDrop(Scenario):
    kind = "capillary-drop"
    description = "free liquid body shaped by its surface tension (2-D disc or square, 3-D sphere), or a 2-D sessile drop on a wall"
    reads = {"geometry": {"kind", "radius_m", "spacing_m", "shape", "symmetry"}, "flow": {"density_kg_m3", "viscosity_Pa_s"},
             "liquid": {"surface_tension_N_m"}, "solids": {"contact_angle_deg"}, "numerics": ALL}
    summary_keys = ("surface_tension_N_m", "measured_surface_tension_N_m", "laplace_pressure_Pa", "contact_angle_deg",
                    "measured_contact_angle_deg", "capillary_time_s", "ohnesorge_number", "rms_speed_over_capillary", "wall_s")
    resolution_key = "geometry.spacing_m"

    def sections_of(self, case):
        sections = self.sections()
        return sections if case.geometry.shape == "sessile" else {k: v for k, v in sections.items() if k != "solids"}

    def particles(self, case):
        g = case.geometry
        n = g.radius_m / g.spacing_m
        if g.shape == "sessile":  # the half-disc and its wall (4 layers, the cap's width at a low angle)
            t = math.radians(min(case.solids.contact_angle_deg, 90.0))
            base = n * math.sqrt((math.pi / 2) / (t - math.sin(t) * math.cos(t))) * math.sin(t) + 10
            return 0.5 * math.pi * n * n + 8.0 * max(n, base), 2
        if g.shape == "sphere":
            return 4.0 / 3.0 * math.pi * n**3 / (8.0 if g.symmetry == "octant" else 1.0), 3
        return (4.0 if g.shape == "square" else math.pi) * n * n, 2

    def check(self, case):
        super().check(case)
        check_radius_spacings(case, "a capillary drop")
        if case.geometry.shape != "sessile" and "contact_angle_deg" in case.solids.model_fields_set:
            raise ValueError("solids.contact_angle_deg: a contact angle needs a solid, geometry.shape = 'sessile' "
                             f"(got '{case.geometry.shape}')")

    def job(self, case):
        return SessileDropJob(case) if case.geometry.shape == "sessile" else CapillaryDropJob(case)

    def figures(self, case, rows, folder):
        from ..plotting import capillary_drop_figure, sessile_drop_figure

        if case.geometry.shape == "sessile":
            sessile_drop_figure(rows, case.solids.contact_angle_deg, folder / "history.png")
        else:
            capillary_drop_figure(rows, folder / "history.png")


CAPILLARY_DROP = CapillaryDrop()
