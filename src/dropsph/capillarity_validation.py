"""``dropsph validate capillarity``: the surface tension model against capillary theory.

Liquid drops without gravity or drying, built through :class:`~dropsph.isph.FlowSolver` with
``surface_tension`` (balanced continuum surface force, :mod:`dropsph.physics.capillarity`):

* **Laplace pressure.**  A disc (sphere) of ``R`` spacings relaxes from the square (cubic)
  lattice for 3.6 capillary times ``t_c = sqrt(rho R^3 / sigma)``; its interior pressure is then
  ``sigma kappa`` with ``kappa = 1/R`` (``2/R``), ``R`` the radius of the particles' volume.
  Measured: the mean pressure of the particles within ``R/2`` of the centre, averaged over the
  last period of the drop's mode-2 oscillation that the relaxation leaves (``2 pi t_c / sqrt 6``);
  the sphere is one octant with three symmetry planes.  Limits: 5 % in 2-D at
  8, 16, 32 spacings, the error not growing with ``R``; 10 % in 3-D at 8 and 12.
* **At rest, independent of the time step.**  The 2-D drop of 16 spacings at the capillary
  time-step limit and at half of it: the rms particle speed at the end below 1 % of
  ``sqrt(sigma / (rho R))`` at both, and the surface tension measured from the Laplace pressure
  changing by less than 2 %.
* **Oscillation.**  A 2-D drop of 16 spacings, relaxed as above, then given the velocity of its
  mode-2 oscillation ``v = (U/R)(x, -y)`` (amplitude ``U / (R omega)`` 10 %, viscosity 10 mPa s,
  Ohnesorge number 0.02, whose damping shifts the frequency by 0.1 %): the period from the zero
  crossings over two periods of the aspect ``x``-extent minus ``y``-extent, against Rayleigh's
  ``omega^2 = 6 sigma / (rho R^3)``
  (``n (n^2 - 1) sigma / (rho R^3)`` with ``n = 2`` in 2-D), within 5 %.
  Also at 24 spacings (reported: the error's trend with resolution).
* **Capillary time.**  A square patch of 20 spacings becomes a disc: the time at which its
  four-fold moment ``mean(r^4 cos 4 phi)`` first vanishes, at ``sigma`` and at ``4 sigma`` with the
  same viscosity (20 mPa s; Ohnesorge numbers 0.04 and 0.02): the ratio of the two times is 2
  within 10 % (capillary-inertial scaling ``t ~ sqrt(rho R^3 / sigma)``).

* **Static contact angle.**  A 2-D drop of the half-disc's area (``R`` = 10 and 16 spacings) on a
  fixed flat wall of four particle layers, started as a lattice cap (30° from 45°, 60° and 120°
  from 90°, 90° from 70° at 10 spacings and from 110° at 16, 150° from 135°), settles for 10 capillary times at viscosity 0.1 Pa s with the contact angle
  of :mod:`dropsph.physics.wetting`; its angle (:meth:`~dropsph.physics.wetting.Wetting.cap_angle`)
  within 5° of the prescribed 30°, 60°, 90°, 120°, 150°, the rms speed reported; with half the
  time step (60° and 120° at 16 spacings) the angle changes by less than 2° and the drop's rms
  speed stays below 1 % of ``sqrt(sigma / (rho R))``.
* **Floating disc.**  A neutrally buoyant rigid disc of 6 spacings put with its centre in the flat
  surface of a liquid layer (60 by 24 spacings, periodic along x, no gravity, 0.1 Pa s) with
  contact angles 45°, 90°, 135° on it (:func:`floating_disc`, 40 capillary times of the disc): its
  centre's height above the far interface, averaged over the last quarter, within half a spacing
  of ``-R cos theta`` (``R`` the disc's surface radius).  Also with a disc of 4 spacings, the
  solids of the continuum suspensions (:mod:`~dropsph.scenarios.suspension_capillarity`), the
  smallest the contact-line model resolves (at 2 spacings the disc sinks at 45°: docs/method.md).
* **Disc at a drop** (reported, not a check).  The disc of 4 spacings centred on the surface of a
  drop of 20 (:func:`disc_at_drop`, 0.1 Pa s, 40 capillary times of the disc): the distance of its
  centre from the drop circle's centre against the circles' equilibrium geometry
  (:func:`disc_at_drop_distance`): the contact-line model on a curved surface.

Every drop is water-like (998 kg m^-3), spacing 0.25 mm, SI units throughout.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

from .isph import FlowModels, FlowSolver
from .lattice import ball, box
from .neighbours import Boundaries
from .particles import Particles, Phase
from .physics.capillarity import capillary_time_step, laplace_time
from .physics.wetting import Wetting
from .run_folder import write_json
from .scenarios.capillary_drop import aspect, equivalent_radius, interior_pressure, liquid_drop, sessile_drop

SPACING = 0.25e-3  # m
DENSITY = 998.0  # kg m^-3
SIGMA = 0.072  # N/m, water at 298 K


def advance(solver: FlowSolver, t_end: float, dt_max: float = math.inf, every=None) -> None:
    """Steps of ``min(dt_max, stable_dt)`` up to ``t_end`` [s]; ``every(solver)`` after each step."""
    while solver.t < t_end * (1.0 - 1e-12):
        dt = min(dt_max, solver.stable_dt(), t_end - solver.t)
        solver.step(dt)
        if every is not None:
            every(solver)


def rest_drop(radius_spacings: float, dim: int, sigma: float = SIGMA, viscosity: float = 0.05, capillary_times: float = 3.6,
              dt_fraction: float = 1.0, mirrored: bool = False) -> dict:
    """Relax a drop from the lattice for ``capillary_times`` ``t_c = sqrt(rho R^3 / sigma)`` at
    ``dt_fraction`` of the capillary time-step limit; its Laplace pressure (the interior pressure
    averaged over the last mode-2 period, ``2 pi / sqrt(6)`` ``t_c``, which the relaxation
    still rings in) and final rms speed."""
    solver = liquid_drop(ball(radius_spacings * SPACING, SPACING, dim, sector=mirrored), sigma, viscosity, mirrored=mirrored)
    radius = equivalent_radius(solver)
    t_cap = laplace_time(DENSITY, radius, sigma)
    t_end = capillary_times * t_cap
    window = 2.0 * math.pi / math.sqrt(6.0) * t_cap
    dt_max = dt_fraction * capillary_time_step(DENSITY, solver.h, sigma)
    samples = []

    def sample(s):
        if s.t >= t_end - window:
            samples.append((s.t, interior_pressure(s, radius)))

    wall = time.perf_counter()
    advance(solver, t_end, dt_max, sample)
    laplace = (dim - 1) * sigma / radius
    speed = math.sqrt(float(np.mean(np.sum(solver.p.v**2, axis=1))))
    t, pressure = np.array(samples).T
    mean = float(np.sum(0.5 * (pressure[1:] + pressure[:-1]) * np.diff(t)) / (t[-1] - t[0]))  # time average
    return {"radius_spacings": radius / SPACING, "particles": solver.p.n, "steps": solver.steps,
            "pressure_Pa": mean, "laplace_Pa": laplace, "laplace_rel": abs(mean / laplace - 1.0),
            "sigma_measured_N_m": mean * radius / (dim - 1),
            "rms_speed_over_capillary": speed / math.sqrt(sigma / (DENSITY * radius)),
            "wall_s": time.perf_counter() - wall}


def oscillation_period(radius_spacings: float = 16.0, sigma: float = SIGMA, viscosity: float = 0.01,
                       amplitude: float = 0.1, periods: float = 2.0, shifting: float = 0.0) -> dict:
    """Period [s] of the mode-2 oscillation of a 2-D drop against Rayleigh's (module docstring)."""
    solver = liquid_drop(ball(radius_spacings * SPACING, SPACING, 2), sigma, 0.05)
    radius = equivalent_radius(solver)
    advance(solver, 2.0 * laplace_time(DENSITY, radius, sigma))  # relaxed from the lattice first
    solver.models.viscosity = viscosity
    solver.models.shifting = shifting
    start = solver.t
    omega = math.sqrt(6.0 * sigma / (DENSITY * radius**3))
    theory = 2.0 * math.pi / omega
    c = solver.p.x - solver.p.x.mean(axis=0)
    speed = amplitude * radius * omega  # v = (U/R)(x, -y) with U = amplitude R omega
    solver.p.v = speed / radius * np.column_stack([c[:, 0], -c[:, 1]])
    rest = aspect(solver.p.x)
    times, values = [0.0], [0.0]

    def record(s):
        times.append(s.t - start)
        values.append(aspect(s.p.x) - rest)

    wall = time.perf_counter()
    advance(solver, start + periods * theory, every=record)
    t, a = np.array(times), np.array(values)
    crossings = [t[k - 1] + (t[k] - t[k - 1]) * a[k - 1] / (a[k - 1] - a[k]) for k in range(1, len(t))
                 if a[k - 1] * a[k] < 0 and t[k] > 0.25 * theory]
    # zero crossings of the aspect at T/2, T, 3T/2: half a period apart
    period = 2.0 * float(np.mean(np.diff(crossings))) if len(crossings) > 1 else float("nan")
    return {"period_s": period, "theory_s": theory, "period_rel": abs(period / theory - 1.0),
            "crossings_s": [float(c) for c in crossings], "ohnesorge_number": viscosity / math.sqrt(DENSITY * sigma * radius),
            "steps": solver.steps, "wall_s": time.perf_counter() - wall}


def fourfold_moment(x: np.ndarray) -> float:
    """The body's four-fold moment ``mean(r^4 cos 4 phi)`` about its centre [m^4]: negative for a
    square with its sides on the axes (its corners on the diagonals), zero for a disc."""
    c = x - x.mean(axis=0)
    return float(np.mean(c[:, 0] ** 4 - 6.0 * c[:, 0] ** 2 * c[:, 1] ** 2 + c[:, 1] ** 4))


def square_to_disc_time(side_spacings: float, sigma: float, viscosity: float) -> float:
    """Time [s] at which a square patch first becomes a disc: its four-fold moment
    (:func:`fourfold_moment`) first changes sign (a quarter period of the four-fold mode,
    ``omega^2 = 60 sigma / (rho R^3)`` for an inviscid 2-D drop); NaN if not within 20 capillary times."""
    half = 0.5 * side_spacings * SPACING
    solver = liquid_drop(box([-half, -half], [half, half], SPACING), sigma, viscosity)
    t_cap = laplace_time(DENSITY, equivalent_radius(solver), sigma)
    last = [0.0, fourfold_moment(solver.p.x)]
    done = []

    def check(s):
        if not done:
            m4 = fourfold_moment(s.p.x)
            if m4 * last[1] <= 0.0:
                done.append(last[0] + (s.t - last[0]) * last[1] / (last[1] - m4))
            last[:] = [s.t, m4]

    while not done and solver.t < 20.0 * t_cap:
        advance(solver, solver.t + 0.05 * t_cap, every=check)
    return done[0] if done else float("nan")


def settled_contact_angle(radius_spacings: float, start_deg: float, contact_angle_deg: float,
                          capillary_times: float = 10.0, dt_fraction: float = 1.0) -> dict:
    """Run :func:`sessile_drop` for ``capillary_times`` of ``sqrt(rho R^3 / sigma)`` (steps of
    ``dt_fraction`` times the stable step); its cap angle [deg] and rms speed over ``sqrt(sigma/(rho R))``."""
    s = sessile_drop(radius_spacings, start_deg, contact_angle_deg)
    radius = radius_spacings * SPACING
    t0 = time.perf_counter()
    advance(s, capillary_times * laplace_time(DENSITY, radius, SIGMA), dt_max=math.inf if dt_fraction == 1.0 else
            dt_fraction * capillary_time_step(DENSITY, s.h, SIGMA))
    liquid = s.p.phase == Phase.LIQUID
    rms = float(np.sqrt(np.mean(np.sum(s.p.v[liquid] ** 2, axis=1))))
    return {"angle_deg": s.models.wetting.cap_angle(s.p.x, s.last["free"] & liquid, SPACING), "steps": s.steps,
            "rms_speed_over_capillary": rms / math.sqrt(SIGMA / (DENSITY * radius)), "wall_s": time.perf_counter() - t0}


def floating_disc(contact_angle_deg: float, radius_spacings: float = 6.0, capillary_times: float = 40.0,
                  viscosity: float = 0.1, width_spacings: int = 60, depth_spacings: int = 24) -> dict:
    """A neutrally buoyant rigid disc of ``radius_spacings`` put with its centre in the flat free
    surface of a liquid layer (periodic along x, ``width_spacings`` wide and ``depth_spacings``
    deep, no gravity) with the contact angle ``contact_angle_deg`` on the disc
    (:class:`~dropsph.physics.wetting.Wetting`), run for ``capillary_times`` of the disc's
    ``sqrt(rho R^3 / sigma)``.  Returned: the height of the disc's centre above the interface (the
    median of the free-surface particles more than three disc radii away, plus half a spacing),
    averaged over the last quarter of the run, its range there, and ``-R cos(theta)`` of the disc's
    surface radius ``R`` (spacings)."""
    s = floating_disc_solver(contact_angle_deg, radius_spacings, viscosity, width_spacings, depth_spacings)
    half = 0.5 * width_spacings * SPACING
    surface_radius = float(s.disc_radii[0])
    is_liquid = s.p.phase == Phase.LIQUID
    t_end = capillary_times * laplace_time(DENSITY, radius_spacings * SPACING, SIGMA)

    def height(sv):
        centre = sv.bodies.X[0]
        dx = (sv.p.x[:, 0] - centre[0] + half) % (2 * half) - half
        top = sv.last["free"] & is_liquid & (np.abs(dx) > 3 * surface_radius) & (sv.p.x[:, 1] > -0.5 * depth_spacings * SPACING)
        return (centre[1] - (np.median(sv.p.x[top, 1]) + 0.5 * SPACING)) / SPACING

    mean, spread, wall = _last_quarter(s, t_end, height)
    return {"height_spacings": mean, "range_spacings": spread,
            "expected_spacings": -surface_radius / SPACING * math.cos(math.radians(contact_angle_deg)),
            "steps": s.steps, "wall_s": wall}


def _last_quarter(solver: FlowSolver, t_end: float, measure) -> tuple[float, float, float]:
    """Run ``solver`` to ``t_end`` [s]; the mean and the range of ``measure(solver)`` after each
    step of the last quarter, and the wall time [s]."""
    values = []

    def sample(sv):
        if sv.t >= 0.75 * t_end:
            values.append(float(measure(sv)))

    t0 = time.perf_counter()
    advance(solver, t_end, every=sample)
    return float(np.mean(values)), float(np.ptp(values)), time.perf_counter() - t0


def floating_disc_solver(contact_angle_deg: float, radius_spacings: float = 6.0, viscosity: float = 0.1,
                         width_spacings: int = 60, depth_spacings: int = 24, centre_spacings: float = 0.0) -> FlowSolver:
    """The solver of :func:`floating_disc` at its start (the disc's centre ``centre_spacings``
    above the flat surface; below it, negative, the disc can be under a liquid film)."""
    half = 0.5 * width_spacings * SPACING
    pts = box((-half, -depth_spacings * SPACING), (half, 0.0), SPACING)
    pts = pts[pts[:, 0] < half - 1e-12]
    grid = box((-half, -depth_spacings * SPACING), (half, (radius_spacings + 1) * SPACING), SPACING)
    centre = np.array([0.0, centre_spacings * SPACING])
    disc = grid[np.linalg.norm(grid - centre, axis=1) < radius_spacings * SPACING]
    liquid = pts[np.linalg.norm(pts - centre, axis=1) >= radius_spacings * SPACING]
    return _disc_in_liquid(liquid, disc, contact_angle_deg, viscosity, Boundaries(periodic=((0, -half, half),)))


def _disc_in_liquid(liquid, disc, contact_angle_deg: float, viscosity: float,
                    boundaries: Boundaries = Boundaries()) -> FlowSolver:
    """Liquid particles at ``liquid`` (n, 2) m and one rigid disc of particles at ``disc`` with the
    contact angle ``contact_angle_deg`` on it, water's surface tension, ``viscosity`` Pa s."""
    phase = np.r_[np.full(len(liquid), Phase.LIQUID), np.full(len(disc), Phase.SOLID)].astype(np.int8)
    body = np.r_[np.full(len(liquid), -1), np.zeros(len(disc), int)]
    p = Particles.from_arrays(np.r_[liquid, disc], phase, SPACING, 300.0, DENSITY, body=body)
    models = FlowModels(density=DENSITY, viscosity=viscosity, surface_tension=SIGMA,
                        wetting=Wetting(contact_angle_deg, wall_point=None))
    return FlowSolver(p, models, boundaries)


def disc_at_drop_solver(contact_angle_deg: float, drop_spacings: float = 20.0, disc_spacings: float = 4.0,
                        viscosity: float = 0.1) -> FlowSolver:
    """A drop of ``drop_spacings`` radius on the lattice with a rigid disc of ``disc_spacings``
    centred on its surface (the liquid where the disc is left out), no gravity, the contact angle
    ``contact_angle_deg`` on the disc (:class:`~dropsph.physics.wetting.Wetting`)."""
    x = ball(drop_spacings * SPACING, SPACING, 2)
    centre = np.array([0.0, drop_spacings * SPACING])
    grid = ball((drop_spacings + disc_spacings + 2) * SPACING, SPACING, 2)
    disc = grid[np.linalg.norm(grid - centre, axis=1) < disc_spacings * SPACING]
    liquid = x[np.linalg.norm(x - centre, axis=1) >= disc_spacings * SPACING]
    return _disc_in_liquid(liquid, disc, contact_angle_deg, viscosity)


def lens_area(r1: float, r2: float, d: float) -> float:
    """Area [m^2] common to two discs of radii ``r1``, ``r2`` [m] whose centres are ``d`` [m] apart."""
    if d >= r1 + r2:
        return 0.0
    if d <= abs(r1 - r2):
        return math.pi * min(r1, r2) ** 2
    a1 = r1 * r1 * math.acos((d * d + r1 * r1 - r2 * r2) / (2.0 * d * r1))
    a2 = r2 * r2 * math.acos((d * d + r2 * r2 - r1 * r1) / (2.0 * d * r2))
    return a1 + a2 - 0.5 * math.sqrt((-d + r1 + r2) * (d + r1 - r2) * (d - r1 + r2) * (d + r1 + r2))


def disc_at_drop_distance(area: float, disc_radius: float, contact_angle_deg: float) -> float:
    """Distance [m] from the centre of a drop's circle to the centre of a disc of ``disc_radius``
    [m] in its surface at equilibrium: the circle of radius ``rho`` meets the disc at the contact
    angle, ``cos theta = (rho^2 + r^2 - d^2) / (2 rho r)`` (the angle in the liquid between the two
    circles), and the liquid's ``area`` [m^2] is the circle's less the lens it shares with the disc."""
    r, c = disc_radius, math.cos(math.radians(contact_angle_deg))

    def distance(rho):
        return math.sqrt(rho * rho + r * r - 2.0 * rho * r * c)

    def excess(rho):
        return math.pi * rho * rho - lens_area(rho, r, distance(rho)) - area

    rho = brentq(excess, 0.5 * math.sqrt(area / math.pi), 2.0 * math.sqrt(area / math.pi) + r, xtol=1e-12 * r)
    return distance(rho)


def disc_at_drop(contact_angle_deg: float, drop_spacings: float = 20.0, disc_spacings: float = 4.0,
                 capillary_times: float = 40.0, viscosity: float = 0.1) -> dict:
    """The disc of :func:`disc_at_drop_solver` run for ``capillary_times`` of the disc's
    ``sqrt(rho R^3 / sigma)``: the distance of its centre from the centre of the circle fitted
    (algebraically) to the free-surface liquid particles more than two disc radii from it,
    averaged over the last quarter, its range there, and
    :func:`disc_at_drop_distance` for the liquid's lattice area (spacings)."""
    s = disc_at_drop_solver(contact_angle_deg, drop_spacings, disc_spacings, viscosity)
    is_liquid = s.p.phase == Phase.LIQUID
    radius = float(s.disc_radii[0])
    t_end = capillary_times * laplace_time(DENSITY, disc_spacings * SPACING, SIGMA)

    def distance(sv):
        disc = sv.bodies.X[0]
        pts = sv.p.x[sv.last["free"] & is_liquid]
        pts = pts[np.linalg.norm(pts - disc, axis=1) > 2.0 * radius]
        coef = np.linalg.lstsq(np.c_[pts, np.ones(len(pts))], -(pts**2).sum(axis=1), rcond=None)[0]
        return np.linalg.norm(disc + 0.5 * coef[:2]) / SPACING

    mean, spread, wall = _last_quarter(s, t_end, distance)
    expected = disc_at_drop_distance(np.count_nonzero(is_liquid) * SPACING**2, radius, contact_angle_deg)
    return {"distance_spacings": mean, "range_spacings": spread, "expected_spacings": expected / SPACING,
            "steps": s.steps, "wall_s": wall}


def _check(name, measured, limit, **extra):
    return {"name": name, "measured": float(measured), "limit": float(limit), "passed": bool(measured <= limit), **extra}


def capillarity_checks(quick: bool = False) -> tuple[list[dict], dict]:
    """All checks of the module docstring; ``quick`` runs only the 2-D Laplace pressure at 8 spacings."""
    checks, reported = [], {}
    errors = []
    for radius in ((8,) if quick else (8, 16, 32)):
        r = rest_drop(radius, 2, viscosity=0.05 * math.sqrt(radius / 16.0))
        reported[f"laplace 2-D R={radius}"] = r
        errors.append(r["laplace_rel"])
        checks.append(_check(f"Laplace pressure 2-D R={radius} spacings: |dp/(sigma/R) - 1|", r["laplace_rel"], 0.05))
    if quick:
        return checks, reported
    checks.append(_check("Laplace pressure 2-D: error at R=32 over error at R=8", errors[-1] / max(errors[0], 1e-12), 1.0))
    for radius in (8, 12):
        r = rest_drop(radius, 3, viscosity=0.05 * math.sqrt(radius / 16.0), mirrored=True)
        reported[f"laplace 3-D R={radius}"] = r
        checks.append(_check(f"Laplace pressure 3-D R={radius} spacings: |dp/(2 sigma/R) - 1|", r["laplace_rel"], 0.10))
    full = reported["laplace 2-D R=16"]
    half = rest_drop(16, 2, viscosity=0.05, dt_fraction=0.5)
    reported["laplace 2-D R=16 half step"] = half
    for label, r in (("capillary limit", full), ("half the limit", half)):
        checks.append(_check(f"drop at rest, 2-D R=16, {label}: rms speed / sqrt(sigma/(rho R))",
                             r["rms_speed_over_capillary"], 0.01))
    change = abs(half["sigma_measured_N_m"] / full["sigma_measured_N_m"] - 1.0)
    checks.append(_check("measured sigma: change when the time step is halved", change, 0.02))
    osc = oscillation_period()
    reported["oscillation 2-D R=16"] = osc
    checks.append(_check("mode-2 oscillation period 2-D R=16: |T/T_Rayleigh - 1|", osc["period_rel"], 0.05))
    reported["oscillation 2-D R=24"] = oscillation_period(24.0, viscosity=0.01 * math.sqrt(1.5))
    t1 = square_to_disc_time(20, SIGMA, 0.02)
    t4 = square_to_disc_time(20, 4.0 * SIGMA, 0.02)
    reported["square to disc"] = {"time_sigma_s": t1, "time_4sigma_s": t4}
    checks.append(_check("square to disc: |t(sigma) / t(4 sigma) / 2 - 1|", abs(t1 / t4 / 2.0 - 1.0), 0.10))
    for radius, start90 in ((10, 70.0), (16, 110.0)):
        for angle, start in ((30.0, 45.0), (60.0, 90.0), (90.0, start90), (120.0, 90.0), (150.0, 135.0)):
            r = settled_contact_angle(radius, start, angle)
            r["start_deg"] = start
            reported[f"contact angle {angle:g} R={radius}"] = r
            error = abs(r["angle_deg"] - angle) if math.isfinite(r["angle_deg"]) else math.inf
            checks.append(_check(f"static contact angle {angle:g} deg, 2-D drop R={radius}: |theta - theta_s| (deg)", error, 5.0))
    for radius, label in ((6.0, ""), (4.0, " R=4")):  # 4: the continuum suspensions' solids
        for angle in (45.0, 90.0, 135.0):
            r = floating_disc(angle, radius_spacings=radius)
            reported[f"floating disc {angle:g}{label}"] = r
            checks.append(_check(f"floating disc R={radius:g} spacings, {angle:g} deg: |centre height - (-R cos theta)| "
                                 f"(spacings)", abs(r["height_spacings"] - r["expected_spacings"]), 0.5))
    for angle in (45.0, 90.0, 135.0):  # reported, not checked: the open limit of the disc's force (docs/method.md)
        reported[f"disc at a drop {angle:g}"] = disc_at_drop(angle)
    for angle in (60.0, 120.0):
        full = reported[f"contact angle {angle:g} R=16"]
        half = settled_contact_angle(16, 90.0, angle, dt_fraction=0.5)
        reported[f"contact angle {angle:g} R=16 half step"] = half
        checks.append(_check(f"contact angle {angle:g} deg R=16: change (deg) when the time step is halved",
                             abs(half["angle_deg"] - full["angle_deg"]), 2.0))
        checks.append(_check(f"contact angle {angle:g} deg R=16, half the step: rms speed / sqrt(sigma/(rho R))",
                             half["rms_speed_over_capillary"], 0.01))
    return checks, reported


def validate_capillarity(out: str | Path, quick: bool = False) -> dict:
    """Run :func:`capillarity_checks` and write ``validation.json`` in ``out``; returns the record."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    record_path = out / "validation.json"
    record_path.unlink(missing_ok=True)
    checks, reported = capillarity_checks(quick)
    record = {"checks": checks, "passed": all(c["passed"] for c in checks), "reported": reported}
    write_json(record_path, record)
    return record
