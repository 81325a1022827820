"""Moving-particle incompressible SPH: liquid by projection, suspended solids as rigid bodies.

One step of :meth:`FlowSolver.step`, in this fixed order (Shao & Lo 2003; Koshizuka et al. 1998):

1. neighbours at ``x^n``; accelerations ``a``: viscosity (eq 20), body force, pair forces (eq 22);
2. predictor ``v* = v^n + dt a``, ``x* = x^n + dt v*``;
3. neighbours at ``x*``; free surface from ``div r`` (in open space every connected liquid has one); with a surface tension the balanced continuum
   surface force at ``x*`` is added to ``v*`` (:mod:`dropsph.physics.capillarity`); PPE (``p = 0`` on
   the free surface; by default the exact discrete projection ``D G p = -D v*/dt``; an enclosed liquid,
   without free-surface particles, by Shao & Lo's Laplacian and, in step 4, the difference-form gradient,
   which vanishes for a constant on any particle set: Cummins & Rudman 1999) solved directly
   or by preconditioned CG; with a surface tension the free-surface rows of ``G`` and of the surface
   force are renormalised (one-sided supports; the PPE is solved directly); with a contact angle
   (:mod:`dropsph.physics.wetting`) the curvature has the contact-line kink, the solids take the
   force too, and rigid discs the liquid surface's pull at their contact lines and, in step 4, the
   liquid's pressure on them (not the surface force on their own particles);
4. corrector ``v^{n+1} = v* - dt grad p / rho`` (eq 19), ``x^{n+1} = x^n + dt (v^n + v^{n+1})/2``
   (``position_update = "symplectic"``: ``x^n + dt v^{n+1}`` as the rigid bodies move, less the pressure
   force's torque about ``x^n``, :func:`~.physics.momentum.without_net_torque`), and :mod:`~.physics.shifting`
   with the velocity's Taylor correction;
5. rigid bodies: each body's particles take the body's rigid velocity (momentum conserving) and
   move rigidly from ``x^n`` (:mod:`dropsph.physics.rigid`); bodies closer than ``l0`` to each
   other or to fixed particles are pushed apart (inelastic contact);
6. evaporation of liquid surface particles (:mod:`dropsph.physics.evaporation`), if set.

Solid particles take part in steps 1-4 as liquid.  Drying liquid particles keep their initial
mass and volume in the flow (steps 1-5) until they are empty and removed: a fixed parcel of the
liquid's volume whose water the surface flux drains (:mod:`dropsph.physics.evaporation`); a
shrinking SPH volume would open holes in the divergence, the free-surface test and the PPE.  SI units.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .kernels import smoothing_length
from .neighbours import Boundaries, connected_groups, within_reach
from .verlet import VerletList
from .operators import density_summation, gradient
from .particles import Particles, Phase
from .physics.capillarity import (capillary_time_step, csf_acceleration, free_surface_curvature, interior_curvature,
                                  surface_curvature, without_net_force)
from .physics.pairwise import cohesion_acceleration
from .physics.momentum import pressure_acceleration, viscous_acceleration, without_net_torque
from .physics.exact_operator import ExactOperator
from .physics.projection import (PressureSolver, divergence, enclosed_system, exact_projection_operator, free_surface,
                                 free_surface_renormalisation, ppe_matrix, renormalised_rows)
from .physics.rigid import RigidBodies
from .physics.shifting import shifted_velocity, shifting_displacement
from .threads import serial_blas


#: Steps [s] below which the density-invariant source's weight falls in proportion to the step (its
#: velocity ``relax * (density error) * l0 / dt``: with a fixed weight a step of 1e-13 s, cut at an
#: output time, threw a 2-D droplet at rest apart at 492 m/s); below the built-in cases' steps.
RELAX_MIN_STEP = 2.5e-4


@dataclass
class FlowModels:
    """Flow settings: ``density`` kg m^-dim (rest density of the liquid), ``viscosity`` Pa s,
    ``body_force`` (dim,) m s^-2, ``cohesion`` phase-pair strength table m s^-2 (eq 22) or None,
    ``cohesion_in_bodies`` (False: not between particles of one rigid body, :mod:`~dropsph.physics.pairwise`),
    ``cutoff_spacings``, ``relax`` weight of the density-invariant source (the fraction of the density
    error it corrects per step; below :data:`RELAX_MIN_STEP` scaled with the step, so that its 1/dt
    velocity stays bounded; with a surface tension only where no free-surface particle is in the
    support, where the kernel's truncation shortens the sum: correcting it stirred a drop at rest),
    ``free_surface_threshold`` (fraction of ``dim`` for ``div r``), ``free_surface`` (False: the liquid fills
    its periodic or walled domain and is projected as enclosed, step 3), ``tol``: relative residual of an iterative PPE
    solve (:class:`~dropsph.physics.projection.PressureSolver`: the divergence left relative to the predictor's;
    the direct solve of small systems is exact); ``ppe``: ``"exact"`` (the PPE is the product of the SPH
    divergence and eq 19's gradient: divergence-free to the solver's tolerance) or ``"shao-lo"`` (Shao & Lo's Laplacian);
    ``shifting``: coefficient ``A`` of Lind et al.'s particle shifting (0: off; 2-5 in long runs);
    ``position_update``: ``"trapezoid"`` or ``"symplectic"`` (step 4; the trapezoid stirs a pair-force
    liquid in proportion to the step, docs/method.md); ``evaporation``: e.g. :class:`~dropsph.physics.evaporation.ScaledEvaporation`, applied after the
    corrector (None: no drying); ``surface_tension`` N/m of the liquid's free surface as a
    balanced continuum surface force (:mod:`dropsph.physics.capillarity`; 0: none; with solids
    only in 2-D, on a fixed flat wall or rigid discs, with a ``wetting``:
    :class:`~dropsph.physics.wetting.Wetting`, their contact angle); ``pair_tension`` N/m: the
    pair force's σ, for the capillary step limit only (0: none)."""

    density: float = 998.0
    viscosity: float = 1e-3
    body_force: tuple = ()
    cohesion: np.ndarray | None = None
    cohesion_in_bodies: bool = True
    cutoff_spacings: float = 3.1
    relax: float = 0.0
    free_surface_threshold: float = 0.75
    free_surface: bool = True
    tol: float = 3e-3
    ppe: str = "exact"
    shifting: float = 0.0
    position_update: str = "trapezoid"
    evaporation: object = None
    surface_tension: float = 0.0
    wetting: object = None
    pair_tension: float = 0.0
    solver: PressureSolver = field(default_factory=PressureSolver)

    def __post_init__(self):
        if not self.density > 0:
            raise ValueError(f"FlowModels.density: must be > 0, got {self.density}")
        if not self.viscosity >= 0:
            raise ValueError(f"FlowModels.viscosity: must be >= 0 Pa s, got {self.viscosity}")
        if self.ppe not in ("exact", "shao-lo"):
            raise ValueError(f"FlowModels.ppe: must be 'exact' or 'shao-lo', got {self.ppe!r}")
        if self.position_update not in ("trapezoid", "symplectic"):
            raise ValueError(f"FlowModels.position_update: must be 'trapezoid' or 'symplectic', got {self.position_update!r}")
        if not 2.0 <= self.cutoff_spacings <= 5.0:
            raise ValueError(f"FlowModels.cutoff_spacings: must be 2-5, got {self.cutoff_spacings}")
        for name, value in (("surface_tension", self.surface_tension), ("pair_tension", self.pair_tension)):
            if not (value >= 0 and np.isfinite(value)):
                raise ValueError(f"FlowModels.{name}: must be a finite value >= 0 N/m, got {value}")
        if not (0 <= self.relax <= 1 and self.shifting >= 0 and self.tol > 0):
            raise ValueError("FlowModels: relax must be 0-1, shifting >= 0 and tol > 0")


class FlowSolver:
    """Incompressible SPH of liquid and rigid solids (2-D or 3-D), see the module docstring."""

    def __init__(self, particles: Particles, models: FlowModels, boundaries: Boundaries = Boundaries(),
                 fixed: np.ndarray | None = None):
        """``fixed`` (N,) bool: particles held in place (walls); they take part in the pair forces
        and the projection like solids but keep their positions and zero velocity."""
        self.p, self.models, self.boundaries = particles, models, boundaries
        self.fixed = np.zeros(particles.n, bool) if fixed is None else np.asarray(fixed, bool).copy()
        self.h = smoothing_length(particles.spacing, models.cutoff_spacings)
        self.eta = 0.1 * self.h
        self.t, self.steps = 0.0, 0
        self.pressure = np.zeros(particles.n)
        self.flow_mass = particles.m.copy()  # kinematic mass (kg, per unit depth in 2-D)
        models.solver.tol = models.tol
        solid = particles.phase == Phase.SOLID
        if models.surface_tension > 0 and np.any(solid) and (models.wetting is None or particles.x.shape[1] != 2
                                                               or np.any(solid & ~self.fixed & (particles.body < 0))):
            raise ValueError("FlowModels.surface_tension: solids need a contact angle, which is modelled in 2-D on a fixed "
                             "flat wall and on rigid discs (FlowModels.wetting); use the eq-22 pair force (cohesion) otherwise")
        self.wall = solid if models.wetting is not None else None
        self._band = None
        in_body = particles.body >= 0
        self.bodies = RigidBodies.from_particles(particles.x, particles.m, particles.body) if np.any(in_body) else None
        if models.wetting is not None and self.bodies is not None:  # each disc's surface half a spacing out
            reach = np.linalg.norm(self.bodies.offsets, axis=1)
            self.disc_radii = np.array([reach[k].max() for k in self.bodies.members()]) + 0.5 * particles.spacing
        self.last = {}
        self._pairs_cache = self._acc_cache = None

    def __getstate__(self):
        """Checkpoint state: everything but the kept neighbour lists and the last step's
        diagnostics (rebuilt when needed; the search is deterministic)."""
        return {**self.__dict__, "_pairs_cache": None, "_acc_cache": None, "_verlet": None, "last": {}}

    def pairs_at(self, x, active):
        """Neighbour pairs at positions ``x`` among ``active`` particles; the last list is kept, so
        the time-step limit, the predictor and the evaporation of the previous step share it.
        The pairs come from a Verlet list (:class:`~dropsph.verlet.VerletList`), equal to a
        fresh cell search."""
        c = self._pairs_cache
        if c is not None and np.array_equal(c[0], x) and np.array_equal(c[1], active):
            return c[2]
        pairs = self.verlet().pairs(x, active)
        self._pairs_cache = (x.copy(), active.copy(), pairs)
        return pairs

    def verlet(self) -> VerletList:
        """The solver's Verlet list (made when first needed, also after a restart)."""
        v = self.__dict__.get("_verlet")
        if v is None:
            v = self._verlet = VerletList(self.h, self.boundaries)
        return v

    def active(self) -> np.ndarray:
        """The particles that take part in the flow (liquid and solid) (N,) bool."""
        ph = self.p.phase
        return (ph == Phase.LIQUID) | (ph == Phase.SOLID)

    def pairs(self):
        """The neighbour pairs of the current positions among the active particles (kept, see :meth:`pairs_at`)."""
        return self.pairs_at(self.p.x, self.active())

    def accelerations(self, pairs) -> np.ndarray:
        """Viscosity (eq 20), body force and pair forces (eq 22) at the current state (N, dim)
        [m s^-2].  The last result is kept: :meth:`stable_dt` and the step that follows it ask
        for the same state (same pair list, velocities and settings)."""
        p, m = self.p, self.models
        key = (m.viscosity, tuple(m.body_force), None if m.cohesion is None else np.asarray(m.cohesion).tobytes(),
               m.cohesion_in_bodies)
        c = self.__dict__.get("_acc_cache")
        if c is not None and c[0] is pairs and c[1] == key and np.array_equal(c[2], p.v) and np.array_equal(c[3], p.phase):
            return c[4].copy()
        a = self._accelerations(pairs)
        self._acc_cache = (pairs, key, p.v.copy(), p.phase.copy(), a.copy())
        return a

    def _accelerations(self, pairs) -> np.ndarray:
        p, m = self.p, self.models
        band = self.__dict__.get("_band")
        if band is not None and band.size == p.n:  # the contact line slips (physics.wetting)
            keep = m.wetting.slip(pairs, band, self.wall)
            pairs = pairs.restrict_pairs(keep)
        a = viscous_acceleration(p.v, self.flow_mass, p.rho, m.viscosity, pairs, self.eta)
        if len(m.body_force):
            a += np.asarray(m.body_force, float)
        if m.cohesion is not None:
            a += cohesion_acceleration(p.phase, m.cohesion, pairs, p.spacing, 2.0 * self.h,
                                       None if m.cohesion_in_bodies else p.body)
        return a

    def step(self, dt: float) -> None:
        """Advance by ``dt`` s (the steps of the module docstring), with BLAS on one thread
        (:func:`~dropsph.threads.serial_blas`)."""
        with serial_blas():
            self._step(dt)

    def _step(self, dt: float) -> None:
        p, m = self.p, self.models
        active = self.active()
        pairs = self.pairs_at(p.x, active)
        moving = active & ~self.fixed
        v_star = p.v + dt * np.where(moving[:, None], self.accelerations(pairs), 0.0)
        x_star = p.x + dt * v_star
        pairs_s = self.verlet().pairs(x_star, active)
        vol = self.flow_mass / p.rho
        open_space = m.free_surface and not (self.boundaries.mirror or self.boundaries.periodic or np.any(self.fixed))
        groups = connected_groups(pairs_s, active) if open_space or m.surface_tension > 0 else None  # inactive: alone
        free = (free_surface(vol, pairs_s, m.free_surface_threshold, groups if open_space else None) if m.free_surface
                else False) | ~active
        enclosed = bool(np.any(active)) and not np.any(free & active)
        kappa = renormal = None
        if m.surface_tension > 0:
            if m.wetting is None:
                kappa = surface_curvature(x_star, np.where(active, vol, 0.0), free & active, pairs_s, groups)
            else:
                kappa = self._wetting_curvature(x_star, vol, free, active, pairs_s)
            if m.ppe == "exact" and not enclosed:
                renormal = free_surface_renormalisation(vol, pairs_s, free & active)
            a_s = csf_acceleration(m.surface_tension, kappa, free, self.flow_mass, p.rho, pairs_s, groups, renormal)
            # a wall's particles take the force too: the projection sees the balanced force there
            v_star = v_star + dt * np.where((active if m.wetting is not None else moving)[:, None], a_s, 0.0)
            if m.wetting is not None and self.bodies is not None:
                v_star = v_star + dt * self._disc_pull(x_star, active)
        div_star = divergence(v_star, vol, pairs_s)
        rhs = div_star / dt
        if m.relax > 0:
            # the fraction relax of the density error per step, at most at the rate relax / RELAX_MIN_STEP
            weight = m.relax * min(1.0, dt / RELAX_MIN_STEP)
            error = p.rho - density_summation(self.flow_mass, pairs_s)
            if m.surface_tension > 0:  # near the surface the sum is short by the kernel's truncation
                error = np.where(within_reach(pairs_s, free & active), 0.0, error)
            rhs = rhs + weight * error / (p.rho * dt * dt)
        if m.ppe not in ("exact", "shao-lo"):
            raise ValueError(f"ppe must be 'exact' or 'shao-lo', got {m.ppe!r}")
        b = np.where(free, 0.0, -vol * rhs)
        x0 = np.where(free, 0.0, self.pressure)
        pres = None
        exact = m.ppe == "exact" and not enclosed  # an enclosed liquid: Shao & Lo's Laplacian, see below
        if exact and m.solver.uses_matrix_free(p.n, p.x.shape[1], renormal is None):
            pres = m.solver.solve_operator(ExactOperator(vol, self.flow_mass, p.rho, pairs_s, free), b, x0)
        if pres is None:
            A = (exact_projection_operator(vol, self.flow_mass, p.rho, pairs_s, free, renormal) if exact
                 else ppe_matrix(vol, p.rho, pairs_s, self.eta, free))
            A, b = enclosed_system(A, b, free) if enclosed else (A, b)
            # renormalised rows: symmetric too, but solved as general (direct), as CG/AMG stall on it
            pres = m.solver.solve(A, b, x0=x0, symmetric=renormal is None, dim=p.x.shape[1])
        pres = np.where(free, 0.0, pres)
        if enclosed:  # Cummins & Rudman's projection: a gradient that vanishes for a constant on any particle set
            pres = np.where(free, 0.0, pres - pres[~free].mean())
            a_p = -gradient(pres, vol, pairs_s) / p.rho[:, None]
        else:
            a_p = renormalised_rows(pressure_acceleration(pres, self.flow_mass, p.rho, pairs_s), renormal)
        if renormal is not None:
            # renormalised free-surface rows do not cancel pairwise: the net force of pressure and
            # surface tension together on each body is taken out (a uniform, divergence-free shift)
            a_p = without_net_force(a_s + a_p, self.flow_mass, pairs_s, groups) - a_s
        if m.position_update == "symplectic" and not (self.boundaries.mirror or self.boundaries.periodic):
            a_p = without_net_torque(a_p, p.x, self.flow_mass, groups or connected_groups(pairs_s, active))  # central about x*
        v_new = v_star + dt * a_p
        if m.wetting is not None and self.bodies is not None and kappa is not None:
            v_new = self._liquid_on_bodies(v_new, dt, a_s, pres, renormal, pairs_s, active)
        v_new = np.where(moving[:, None], v_new, np.where(self.fixed[:, None], 0.0, p.v))
        x_new = p.x + dt * v_new if m.position_update == "symplectic" else p.x + 0.5 * dt * (p.v + v_new)
        if m.shifting > 0:
            vmax = float(np.max(np.linalg.norm(v_new, axis=1))) if p.n else 0.0
            shift = shifting_displacement(vol, pairs_s, free & active, m.shifting * self.h * vmax * dt, p.spacing)
            shift = np.where((moving & (p.body < 0))[:, None], shift, 0.0)
            x_new, v_new = x_new + shift, shifted_velocity(v_new, shift, vol, pairs_s)
        if self.bodies is not None:
            V, omega, v_new = self.bodies.rigid_velocities(x_new, v_new, self.flow_mass)
            x_new, v_new = self.bodies.advance(V, omega, dt, x_new, v_new)
            x_new, v_new = self.bodies.resolve_contacts(x_new, v_new, self.flow_mass, p.spacing, self.fixed)
        if np.any(self.fixed):
            x_new = np.where(self.fixed[:, None], p.x, x_new)
        if self.boundaries.periodic:
            wrap = moving & (p.body < 0)  # rigid bodies are not split across a periodic boundary
            for axis, lo, hi in self.boundaries.periodic:
                x_new[wrap, axis] = lo + np.mod(x_new[wrap, axis] - lo, hi - lo)
        if m.evaporation is not None:
            p.x = x_new
            m.evaporation.evaporated += m.evaporation.apply(p, self.pairs_at(x_new, active), dt)
        self.last = {"div_predictor": div_star, "free": free, "pairs": pairs_s, "v_star": v_star, "x_star": x_star,
                     "kappa": kappa}
        p.x, p.v, self.pressure = x_new, v_new, pres
        self.t += dt
        self.steps += 1

    def _disc_pull(self, x, active) -> np.ndarray:
        """Accelerations (N, dim) [m s^-2]: the liquid surface's pull on each disc at its contact lines
        (:meth:`~dropsph.physics.wetting.Wetting.disc_forces`) as the disc's rigid acceleration, its
        reaction spread over the liquid by mass (momentum conserving)."""
        force, torque = self.models.wetting.disc_forces(self.models.surface_tension)
        a = np.zeros_like(x)
        m = self.flow_mass
        for b, members in enumerate(self.bodies.members()):
            if not (np.any(force[b]) or torque[b]):
                continue
            r = x[members] - self.models.wetting.centres[b]
            mass, inertia = m[members].sum(), float(np.sum(m[members] * np.sum(r * r, axis=1)))
            a[members] = force[b] / mass + (torque[b] / inertia) * np.c_[-r[:, 1], r[:, 0]]
        liquid, liquid_mass = self._reacting_liquid(active)
        if liquid_mass > 0:
            a[liquid] -= force.sum(axis=0) / liquid_mass
        return a

    def _reacting_liquid(self, active):
        """The moving liquid particles (N,) bool, which take the reaction of what acts on the rigid
        bodies by mass, and their mass [kg, per unit depth in 2-D]."""
        liquid = active & (self.p.body < 0) & ~self.fixed
        return liquid, float(self.flow_mass[liquid].sum())

    def _liquid_on_bodies(self, v, dt, a_s, pres, renormal, pairs, active) -> np.ndarray:
        """The velocities ``v`` (N, dim) [m/s] with the rigid bodies' particles moved only by what the
        liquid exerts on them: the continuum's ``F = -integral p n dA + sum sigma t`` over a body's
        wetted surface and contact lines.  Taken out of the body's particles: the balanced surface
        force (the pseudo-pressure ``sigma kappa chi`` through which the projection holds the
        liquid's Laplace pressure, which on the body's own particles cancelled the liquid's pressure
        on the body, :mod:`dropsph.physics.capillarity`) and the pressure between particles of the
        same body (a rigid body does not push itself; the renormalised free-surface rows leave those
        pairs unbalanced).  With both, a disc of 4 spacings centred on the surface of a drop of 20 at
        135 deg went inwards, from 20.0 to 15.4 spacings from the drop's centre in 0.024 s, where
        the circles meeting at 135 deg put it at 23.1.  What is taken from the bodies is given to
        the liquid by mass (momentum conserving)."""
        p = self.p
        inb = p.body >= 0
        inner = inb[pairs.i] & (p.body[pairs.i] == p.body[pairs.j])
        a_inner = renormalised_rows(pressure_acceleration(pres, self.flow_mass, p.rho, pairs.restrict_pairs(inner)), renormal)
        taken = np.where(inb[:, None], a_s + a_inner, 0.0)
        liquid, liquid_mass = self._reacting_liquid(active)
        v = v - dt * taken
        if liquid_mass > 0:
            v[liquid] += dt * (self.flow_mass[:, None] * taken).sum(axis=0) / liquid_mass
        return v

    def _wetting_curvature(self, x, vol, free, active, pairs):
        """The curvature (N,) [1/m] with a contact angle on the solids, a fixed wall and rigid discs
        (:mod:`dropsph.physics.wetting`): the liquid's free-surface curvature with the contact-line
        kink, inside the kernel average, the solids the liquid's next to them; the band is kept for
        the next step's slip (and checkpointed with the solver)."""
        liquid = active & ~self.wall
        lfree = free & liquid
        if self.bodies is not None:
            body, m = self.p.body, self.flow_mass
            inb = body >= 0
            mass = np.bincount(body[inb], weights=m[inb], minlength=self.bodies.count)
            centres = np.stack([np.bincount(body[inb], weights=m[inb] * x[inb, a], minlength=self.bodies.count)
                                for a in range(x.shape[1])], axis=1) / mass[:, None]
            exposed = np.bincount(body[inb & free & active], minlength=self.bodies.count) > 0
            self.models.wetting.set_discs(centres, self.disc_radii, exposed)
        kappa, normal = free_surface_curvature(x, np.where(liquid, vol, 0.0), lfree, pairs)
        kappa, self._band = self.models.wetting.contact_line(x, liquid, lfree, kappa, normal, self.p.spacing, pairs)
        kappa = interior_curvature(kappa, lfree, liquid, pairs)
        return self.models.wetting.wall_curvature(kappa, liquid, self.wall, pairs)

    def stable_dt(self, cfl: float = 0.25, visc: float = 0.125, force: float = 0.25) -> float:
        """Time-step limits [s]: CFL ``cfl h / |v|max``, viscous ``visc h^2 / nu``, force
        ``force sqrt(h / |a|max)`` (Monaghan 1992), with the accelerations of the current state, and
        with a surface tension (or ``pair_tension``) the capillary limit ``0.25 sqrt(rho h^3 / (2 pi sigma))``
        (Brackbill et al. 1992), and the drying law's mass-change limit where it has one (``max_dt``)."""
        p, m = self.p, self.models
        dt = np.inf
        vmax = float(np.max(np.linalg.norm(p.v, axis=1))) if p.n else 0.0
        if vmax > 0:
            dt = cfl * self.h / vmax
        nu = m.viscosity / m.density
        if nu > 0:
            dt = min(dt, visc * self.h * self.h / nu)
        dt = min(dt, capillary_time_step(m.density, self.h, max(m.surface_tension, m.pair_tension)))
        active = self.active()
        if np.any(active):
            a = self.accelerations(self.pairs_at(p.x, active))
            moving = active & ~self.fixed
            amax = float(np.max(np.linalg.norm(a[moving], axis=1))) if np.any(moving) else 0.0
            if amax > 0:
                dt = min(dt, force * np.sqrt(self.h / amax))
            limit = getattr(m.evaporation, "max_dt", None)  # a drying law's mass-change limit
            if limit is not None:
                dt = min(dt, limit(p, self.pairs_at(p.x, active)))
        return dt
