"""Calibration of the pair force (eq 22): the surface tension and the contact angle it produces.

The paper parameterises cohesion and wetting by the strength ``s`` of eq 22 and phase-pair
factors, and asks that this parameterisation "be validated intensely".  Three measurements:

* :func:`flat_surface_tension`: the mechanical (Kirkwood-Buff / Irving-Kirkwood) surface tension
  of a flat liquid surface on the particle lattice, ``sigma = (1/2L) sum_{i<j} m f(r_ij)
  (y_ij^2 - x_ij^2) / r_ij`` for a periodic slab with two surfaces (normal ``y``), ``f`` the pair
  acceleration (positive repels).  Isotropic pressure does not contribute.  Exact for the lattice,
  no dynamics; ``sigma`` is linear in ``s``.
* :func:`relaxed_surface_tension`: the same mechanical surface tension of a periodic liquid slab
  that has moved under its own forces (the surface layers relax from the lattice), averaged over
  time, with the kinetic term of the particles' agitation, ``+ sum_i m (v_y^2 - v_x^2) / 2L`` (the
  kinetic part of the pressure tensor, ``P_kin = sum_i m v_i v_i / V``, enters ``p_N - p_T`` like the
  virial part, as the Laplace estimate below adds it to the pressure).
  It converges as the slab grows (tested; ``dropsph calibrate --slab``) and with the time step:
  the particles' agitation grows with the step, so the default step is a quarter of a
  millisecond at ``s = 1 m s^-2`` (scaled by ``1/sqrt(s)``, the model's time scale).
* :func:`laplace_surface_tension`: a disc of liquid at rest (cohesion only) is run until it has
  settled; the mean mechanical pressure inside (the projection pressure, the virial pressure
  of the pair forces, ``p_vir,i = (rho_i / 2 dim) sum_j r_ij . f_ij``, and the kinetic pressure of
  the particles' agitation, ``rho_i |v_i - <v>|^2 / dim``) gives
  ``sigma = p_in R`` (2-D Laplace law), measured for growing discs so that its convergence shows.
* :func:`contact_angle`: a sessile half-disc of liquid on a solid slab (several particle layers,
  one free rigid body like the suspended solids) settles; a circle fitted to its free surface
  above the slab meets the slab's plane at the contact angle, ``cos theta = (y_wall - y_centre) / R``
  (in the slab's frame).  For pair forces of one shape and equal
  number densities, Young's law with ``sigma_SV ~ s_SS``, ``sigma_LV ~ s_LL`` and
  ``sigma_SL ~ s_SS + s_LL - 2 s_LS`` predicts ``cos theta = 2 f_LS - 1`` (reported beside it).

Inputs in physical units (the suspension's ``liquid.surface_tension_N_m`` and
``solids.contact_angle_deg``) are mapped to ``s`` and the liquid-solid factor by these
measurements, made once and kept here: :func:`pair_strength` by the relaxed slabs
(:data:`PAIR_TENSION_PER_S`), :func:`liquid_solid_factor` by the sessile drops
(:data:`PAIR_CONTACT_ANGLES`).

2-D unless ``dim`` says otherwise, SI units: ``s`` [m s^-2], ``sigma`` [N m^-1] (in 2-D force
per unit depth per unit length).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .isph import FlowModels, FlowSolver
from .kernels import smoothing_length
from .lattice import ball, box
from .loop import Job, StepPolicy, drive
from .neighbours import Boundaries, build_pairs
from .particles import Particles, Phase
from .physics.pairwise import pair_force, strength_table

#: The position update of every measurement here and of the stored calibrations below: the
#: suspension cases' default (``flow.position_update``; the trapezoid stirs a pair-force liquid in
#: proportion to the step, docs/method.md).
POSITION_UPDATE = "symplectic"


def flat_surface_tension(s: float, spacing: float = 0.25e-3, cutoff_spacings: float = 3.1, density: float = 998.0,
                         width_spacings: int = 8, thickness_spacings: int = 20, dim: int = 2) -> float:
    """Surface tension [N/m] of a flat lattice surface for the pair strength ``s`` [m s^-2]: a
    slab periodic along its ``width_spacings`` (2-D: x; 3-D: x and y), its normal the last axis."""
    L = width_spacings * spacing
    x = box((0.0,) * dim, (L,) * (dim - 1) + (thickness_spacings * spacing,), spacing)
    cutoff = cutoff_spacings * spacing
    periodic = tuple((a, 0.0, L) for a in range(dim - 1))
    pairs = build_pairs(x, smoothing_length(spacing, cutoff_spacings), Boundaries(periodic=periodic))
    return _slab_tension(x, np.zeros_like(x), pairs, spacing, cutoff, s, density, L)


def _slab_tension(x, v, pairs, spacing, cutoff, s, density, L):
    """Kirkwood-Buff sum of a periodic slab (two surfaces, normal the last axis): pair forces
    (each pair is listed from both sides, hence 1/2) and the kinetic term, ``p_N - p_T`` with
    ``p_T`` the mean of the tangential components, over the area ``L^(dim-1)`` of each surface."""
    dim = x.shape[1]

    def normal_minus_tangential(a):
        return a[:, -1] ** 2 - np.mean(a[:, :-1] ** 2, axis=1)

    f = pair_force(pairs.r, spacing, cutoff, s)
    w = f * normal_minus_tangential(pairs.xij) / np.where(pairs.r > 0, pairs.r, np.inf)
    m = density * spacing**dim
    kinetic = m * float(np.sum(normal_minus_tangential(v - v.mean(axis=0))))  # p_N - p_T of the agitation
    return float((0.5 * m * w.sum() + kinetic) / (2.0 * L ** (dim - 1)))


class _Sampled(Job):
    """A calibration run through the loop: ``t_end`` [s] in steps of at most ``dt_max``;
    ``sample(solver)`` after every step from ``start`` [s] on (``every`` [s] apart, 0: every step),
    its values kept in ``samples``; ``wrap``: the period of x to fold positions back into."""

    def __init__(self, solver, t_end, dt_max, start, sample, every=0.0, wrap=None):
        super().__init__(solver, [0.0, t_end], StepPolicy(dt_max=dt_max))
        self.sample, self.start, self.every, self.wrap = sample, start, every, wrap
        self.samples: list = []
        self.next = start

    def after_step(self):
        s = self.model
        if self.wrap is not None:
            s.p.x[:, :-1] = np.mod(s.p.x[:, :-1], self.wrap)  # back into the periodic cell (all but the last axis)
        if s.t >= self.next:
            self.samples.append(self.sample(s))
            if self.every > 0:
                self.next += self.every


def _sampled(solver, t_end, dt_max, start, sample, every=0.0, wrap=None) -> list:
    """The samples of :class:`_Sampled` (see there) after :func:`~dropsph.loop.drive` ran it."""
    job = _Sampled(solver, t_end, dt_max, start, sample, every, wrap)
    drive(job)
    return job.samples


@dataclass
class SlabResult:
    """``sigma_N_m`` (time mean), ``sigma_error_N_m`` (standard error from 10 blocks of samples),
    ``lattice_N_m`` (the unrelaxed lattice value, :func:`flat_surface_tension`), ``particles``,
    ``samples``, ``dt_s`` (largest step)."""

    sigma_N_m: float
    sigma_error_N_m: float
    lattice_N_m: float
    particles: int
    samples: int
    dt_s: float


def relaxed_surface_tension(s: float, width_spacings: int = 16, thickness_spacings: int = 24, spacing: float = 0.25e-3,
                            density: float = 998.0, viscosity: float = 1e-3, settle_s: float = 0.3,
                            average_s: float = 0.3, dt_max: float | None = None,
                            cutoff_spacings: float = 3.1, dim: int = 2,
                            position_update: str = POSITION_UPDATE) -> SlabResult:
    """Mechanical surface tension [N/m] of a relaxed, periodic liquid slab for the pair strength
    ``s`` [m s^-2] (see the module docstring; ``dim`` 2: periodic along x, 3: along x and y, the
    normal the last axis).  ``dt_max`` [s] defaults to ``2.5e-4 / sqrt(s / 1 m s^-2)``; times in s."""
    if not (s > 0 and width_spacings >= 4 and thickness_spacings >= 4):
        raise ValueError("s must be > 0 and the slab at least 4 x 4 spacings")
    dt_max = 2.5e-4 / np.sqrt(s) if dt_max is None else dt_max
    L = width_spacings * spacing
    x = box((0.0,) * dim, (L,) * (dim - 1) + (thickness_spacings * spacing,), spacing)
    p = Particles.from_arrays(x, Phase.LIQUID, spacing, 300.0, density)
    periodic = tuple((a, 0.0, L) for a in range(dim - 1))
    solver = FlowSolver(p, FlowModels(density=density, viscosity=viscosity, cohesion=strength_table(s),
                                      cutoff_spacings=cutoff_spacings, position_update=position_update),
                        Boundaries(periodic=periodic))
    cutoff = cutoff_spacings * spacing
    samples = _sampled(solver, settle_s + average_s, dt_max, settle_s,
                       lambda sv: _slab_tension(sv.p.x, sv.p.v, sv.pairs(), spacing, cutoff, s, density, L), wrap=L)
    sig = np.array(samples)
    blocks = np.array([b.mean() for b in np.array_split(sig, 10) if b.size])
    error = float(blocks.std(ddof=1) / np.sqrt(blocks.size)) if blocks.size > 1 else float("nan")
    return SlabResult(float(sig.mean()), error, flat_surface_tension(s, spacing, cutoff_spacings, density, dim=dim), p.n,
                      len(samples), float(dt_max))


def virial_pressure(solver: FlowSolver) -> np.ndarray:
    """Pressure [Pa] of the pair forces on each particle, ``(rho_i / 2 dim) sum_j r_ij . f_ij``."""
    p, m = solver.p, solver.models
    pairs = solver.pairs()
    cutoff = 2.0 * solver.h
    table = m.cohesion
    si = table[np.clip(p.phase[pairs.i], 0, table.shape[0] - 1), np.clip(p.phase[pairs.j], 0, table.shape[0] - 1)]
    f = pair_force(pairs.r, p.spacing, cutoff, 1.0) * si  # along e_ij, positive repels
    rf = pairs.r * f
    out = np.zeros(p.n)
    np.add.at(out, pairs.i, rf)
    return p.rho * out / (2.0 * p.dim)


@dataclass
class LaplaceResult:
    """``radius_m`` of the settled disc, ``pressure_Pa`` (mechanical, inside), ``sigma_N_m`` = p R,
    ``pressure_spread_Pa`` (standard deviation of the time samples), ``sigma_error_N_m`` (standard
    error of ``sigma`` from the means of 10 consecutive blocks of samples), ``particles``."""

    radius_m: float
    pressure_Pa: float
    sigma_N_m: float
    pressure_spread_Pa: float
    particles: int
    sigma_error_N_m: float = float("nan")


def _liquid_disc(radius_spacings, spacing, s, density, viscosity):
    x = ball(radius_spacings * spacing, spacing, 2)
    p = Particles.from_arrays(x, Phase.LIQUID, spacing, 300.0, density)
    return FlowSolver(p, FlowModels(density=density, viscosity=viscosity, cohesion=strength_table(s),
                                    position_update=POSITION_UPDATE))


def laplace_surface_tension(s: float, radius_spacings: float = 10.0, spacing: float = 0.25e-3, density: float = 998.0,
                            viscosity: float = 1e-3, settle_s: float = 0.15, average_s: float = 0.15,
                            dt_max: float = 2e-3) -> LaplaceResult:
    """Surface tension [N/m] from the Laplace pressure of a settled liquid disc (2-D)."""
    solver = _liquid_disc(radius_spacings, spacing, s, density, viscosity)

    def sample(sv):
        p = sv.p
        r = np.linalg.norm(p.x - p.x.mean(axis=0), axis=1)
        R = np.sqrt(p.n * spacing**2 / np.pi)
        inside = r < 0.5 * R
        v = p.v - p.v.mean(axis=0)
        kinetic = p.rho * np.sum(v * v, axis=1) / p.dim  # momentum flux of the particles' agitation
        total = sv.pressure + virial_pressure(sv) + kinetic
        return float(total[inside].mean()), R

    samples = _sampled(solver, settle_s + average_s, dt_max, settle_s, sample)
    pres = np.array([a for a, _ in samples])
    R = samples[-1][1]
    blocks = np.array([b.mean() for b in np.array_split(pres, 10) if b.size])
    error = float(blocks.std(ddof=1) / np.sqrt(blocks.size) * R) if blocks.size > 1 else float("nan")
    return LaplaceResult(R, float(pres.mean()), float(pres.mean() * R), float(pres.std()), solver.p.n, error)


@dataclass
class ContactAngleResult:
    """``angle_deg``: mean of the angles sampled over the averaging time, ``angle_spread_deg``
    their standard deviation; Young's estimate ``young_deg`` (``cos = 2 f - 1``, clipped); the
    last fitted circle (``centre_m``, ``radius_m``) and the wall plane ``wall_y_m``, in the slab's
    frame; ``samples`` angles averaged."""

    angle_deg: float
    young_deg: float
    centre_m: tuple
    radius_m: float
    wall_y_m: float
    angle_spread_deg: float = float("nan")
    samples: int = 0


def _angle_on_slab(solver: FlowSolver, spacing: float):
    """Contact angle [deg], fitted circle centre and radius [m] and the slab plane [m] of the
    current state, in the frame of the slab (origin at its centre, x along its long axis)."""
    p = solver.p
    solid = p.phase == Phase.SOLID
    centre = p.x[solid].mean(axis=0)
    d = p.x[solid] - centre
    evals, evecs = np.linalg.eigh(d.T @ d)
    ex = evecs[:, np.argmax(evals)]
    ey = np.array([-ex[1], ex[0]])
    local = np.column_stack([(p.x - centre) @ ex, (p.x - centre) @ ey])
    if local[~solid, 1].mean() < 0:  # keep the drop on the +y side
        local[:, 1] *= -1.0
    y_wall = float(local[solid, 1].max() + 0.5 * spacing)
    free = solver.last["free"] & p.liquid
    pts = local[free & (local[:, 1] > y_wall + 2.0 * spacing)]
    # algebraic circle fit x^2 + y^2 + D x + E y + F = 0
    A = np.column_stack([pts[:, 0], pts[:, 1], np.ones(len(pts))])
    D, E, F = np.linalg.lstsq(A, -(pts[:, 0] ** 2 + pts[:, 1] ** 2), rcond=None)[0]
    xc, yc = -0.5 * D, -0.5 * E
    # the free-surface particles lie about half a spacing inside the surface
    R = float(np.sqrt(xc * xc + yc * yc - F)) + 0.5 * spacing
    angle = float(np.degrees(np.arccos(np.clip((y_wall - yc) / R, -1.0, 1.0))))
    return angle, (float(xc), float(yc)), R, y_wall


def sessile_cap(radius_spacings: float, spacing: float, start_deg: float = 90.0) -> np.ndarray:
    """Lattice points (M, 2) [m] of a circular cap on the plane ``y = 0`` with the area of the
    half disc of ``radius_spacings`` and the contact angle ``start_deg`` (in (0, 180)); at 90 deg
    the half disc itself.  A cap of angle ``t`` and circle radius ``a`` has the area
    ``a^2 (t - sin t cos t)``."""
    if not 0.0 < start_deg < 180.0:
        raise ValueError(f"start_deg: must be in (0, 180) deg, got {start_deg}")
    R0 = radius_spacings * spacing
    if start_deg == 90.0:
        drop = ball(R0, spacing, 2)
    else:
        t = np.radians(start_deg)
        a = np.sqrt(0.5 * np.pi * R0**2 / (t - np.sin(t) * np.cos(t)))
        drop = ball(a, spacing, 2) + np.array([0.0, -a * np.cos(t)])
    return drop[drop[:, 1] > 0]


def contact_angle(liquid_solid: float, s: float = 1.0, radius_spacings: float = 10.0, spacing: float = 0.25e-3,
                  density: float = 998.0, viscosity: float = 1e-3, settle_s: float = 0.6, average_s: float = 0.6,
                  dt_max: float = 2e-3, sample_every_s: float = 0.02, seed: int | None = None,
                  start_deg: float = 90.0, position_update: str = POSITION_UPDATE) -> ContactAngleResult:
    """Contact angle [deg] of a sessile liquid drop on a solid slab for the liquid-solid factor.

    The slab (four particle layers, eight drop radii wide) is one free rigid body, like the
    suspended solids of a suspension run (it moves and turns under the liquid's forces; total
    momentum is conserved).  The drop starts as a half disc; after ``settle_s`` the angle of a
    circle fitted to its free surface is sampled every ``sample_every_s`` for ``average_s``.
    ``seed``: one member of an ensemble of such drops, each liquid particle displaced at random
    within +-0.1 spacing along each axis (None: the lattice).  ``start_deg``: the drop starts as
    the cap of that angle with the half disc's area (:func:`sessile_cap`), to see where the
    contact line stops when it advances or recedes (docs/method.md: the pair force's angle
    depends on it)."""
    R0 = radius_spacings * spacing
    half = 4.0 * R0
    slab = box((-half, -4 * spacing), (half, 0.0), spacing)
    drop = sessile_cap(radius_spacings, spacing, start_deg)
    if seed is not None:
        drop = drop + np.random.default_rng(seed).uniform(-0.1 * spacing, 0.1 * spacing, drop.shape)
    x = np.vstack([slab, drop])
    phase = np.concatenate([np.full(len(slab), Phase.SOLID), np.full(len(drop), Phase.LIQUID)]).astype(np.int8)
    p = Particles.from_arrays(x, phase, spacing, 300.0, density, body=np.where(phase == Phase.SOLID, 0, -1))
    models = FlowModels(density=density, viscosity=viscosity, cohesion=strength_table(s, liquid_solid=liquid_solid),
                        position_update=position_update)
    solver = FlowSolver(p, models)
    fits = _sampled(solver, settle_s + average_s, dt_max, settle_s, lambda sv: _angle_on_slab(sv, spacing),
                    every=sample_every_s)
    if not fits:
        solver.step(min(dt_max, solver.stable_dt()))
        fits = [_angle_on_slab(solver, spacing)]
    angles, fit = [f[0] for f in fits], fits[-1]
    young = np.degrees(np.arccos(np.clip(2.0 * liquid_solid - 1.0, -1.0, 1.0)))
    spread = float(np.std(angles, ddof=1)) if len(angles) > 1 else float("nan")
    return ContactAngleResult(float(np.mean(angles)), float(young), fit[1], fit[2], fit[3], spread, len(angles))


#: Numerics of the stored calibrations: spacing [m], density [kg m^-3], cut-off [spacings].
PAIR_REFERENCE = (0.25e-3, 998.0, 3.1)

#: Surface tension of the pair force per unit strength [N m^-1 per m s^-2] at
#: :data:`PAIR_REFERENCE` with water's viscosity and steps of at most 0.25 ms: the mean of relaxed
#: periodic slabs (:func:`relaxed_surface_tension`; ``dropsph calibrate --slab``), by dimension,
#: with the symplectic position update (:data:`POSITION_UPDATE`).  2-D: slabs 8, 16, 32 spacings
#: wide give 2.8839, 2.8854, 2.8836e-4, and 2.8859e-4 with steps of 0.5 ms (the trapezoid gave
#: 2.8836, 2.8856, 2.8841e-4); 3-D: a slab of 8 x 8 x 12 spacings, 7.696e-4 (the trapezoid
#: 7.580e-4; its lattice 7.283e-4).
PAIR_TENSION_PER_S = {2: 2.884e-4, 3: 7.696e-4}

#: Contact angle [deg] of the pair force's liquid on a slab of solid particles, by liquid-solid
#: factor: the mean over seeded sessile drops of 20 spacings radius (the suspension droplets'
#: radius) at s = 1 m s^-2, each averaged over 1.2 s after 0.6 s of settling (:func:`contact_angle`,
#: ``average_s=1.2``; ``seed`` 1-4, and 9-12 above a factor of 1), 2-D, with the symplectic position
#: update; :data:`PAIR_CONTACT_ANGLE_ERRORS` are the standard errors of the means.  Not a static
#: angle: the drop starts as a half disc and its contact line stops where it pins on the slab's
#: lattice (docs/method.md); from a factor of 1.2 on the angle no longer falls (72-73 deg).
PAIR_CONTACT_ANGLES = ((0.5, 119.0), (0.7, 100.0), (0.9, 85.7), (1.1, 76.4), (1.2, 72.2), (1.3, 73.1), (1.5, 72.4))
PAIR_CONTACT_ANGLE_ERRORS = (1.1, 0.5, 0.7, 1.0, 1.3, 1.2, 0.9)


def resolved_factors() -> int:
    """How many factors of :data:`PAIR_CONTACT_ANGLES`, from the weakest, an angle resolves: each
    one's mean angle below the previous one's by more than two combined standard errors.  An
    angle maps to a factor only among them (:func:`liquid_solid_factor`)."""
    theta, error = np.array([b for _, b in PAIR_CONTACT_ANGLES]), np.array(PAIR_CONTACT_ANGLE_ERRORS)
    falls = theta[:-1] - theta[1:] > 2.0 * np.hypot(error[:-1], error[1:])
    return int(1 + (np.argmin(falls) if not np.all(falls) else falls.size))


def pair_tension(s: float, spacing: float, density: float, cutoff_spacings: float, dim: int = 2) -> float:
    """Surface tension [N/m] of the pair strength ``s`` [m s^-2] (liquid-liquid factor 1):
    :data:`PAIR_TENSION_PER_S` scaled by the flat lattice's tension (:func:`flat_surface_tension`),
    which carries the dependence on the spacing, the density and the cut-off (``sigma ~ rho s l0^2``
    at a fixed cut-off in spacings); at :data:`PAIR_REFERENCE` the stored value itself."""
    per_s = PAIR_TENSION_PER_S.get(dim)
    if per_s is None:
        raise ValueError(f"the pair force's surface tension is not calibrated in {dim}-D")
    l0, rho, cut = PAIR_REFERENCE
    scale = (flat_surface_tension(1.0, spacing, cutoff_spacings, density, dim=dim)
             / flat_surface_tension(1.0, l0, cut, rho, dim=dim))
    return s * per_s * scale


def pair_strength(sigma: float, spacing: float, density: float, cutoff_spacings: float, dim: int = 2) -> float:
    """The pair strength ``s`` [m s^-2] whose surface tension (:func:`pair_tension`) is ``sigma`` [N/m]."""
    return sigma / pair_tension(1.0, spacing, density, cutoff_spacings, dim)


def _angle_table():
    f = np.array([a for a, _ in PAIR_CONTACT_ANGLES], float)
    theta = np.array([b for _, b in PAIR_CONTACT_ANGLES], float)
    return f, theta


def pair_contact_angle(liquid_solid: float) -> float:
    """Contact angle [deg] of the liquid-solid factor by :data:`PAIR_CONTACT_ANGLES` (linear
    between its factors; NaN outside them)."""
    f, theta = _angle_table()
    if not f[0] <= liquid_solid <= f[-1]:
        return float("nan")
    return float(np.interp(liquid_solid, f, theta))


def liquid_solid_factor(contact_angle_deg: float) -> float:
    """The liquid-solid factor whose contact angle (:data:`PAIR_CONTACT_ANGLES` among the
    :func:`resolved_factors`, linear between their angles) is ``contact_angle_deg``; ValueError
    outside the angles they span (a stronger wetting is given by its factor, ``flow.liquid_solid``)."""
    f, theta = (a[:resolved_factors()] for a in _angle_table())
    lo, hi = theta[-1], theta[0]
    if not lo <= contact_angle_deg <= hi:
        raise ValueError(f"the pair force's contact angles span {lo:g}-{hi:g} deg (liquid-solid factors "
                         f"{f[-1]:g}-{f[0]:g}, calibrated on a flat slab; above {f[-1]:g} the angle no longer "
                         f"falls: give flow.liquid_solid instead)")
    return float(np.interp(contact_angle_deg, theta[::-1], f[::-1]))
