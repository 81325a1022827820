"""Surface tension: the balanced continuum surface force and its curvature (dropsph.physics.capillarity)."""

import math

import numpy as np
import pytest

import dropsph.isph as isph
from dropsph.capillarity_validation import DENSITY, SIGMA, SPACING, equivalent_radius, liquid_drop, rest_drop
from dropsph.isph import FlowModels
from dropsph.kernels import smoothing_length
from dropsph.lattice import ball
from dropsph.neighbours import build_pairs
from dropsph.physics.capillarity import _flat_colour, capillary_time_step, csf_acceleration, surface_curvature
from dropsph.physics.momentum import pressure_acceleration
from dropsph.physics.projection import free_surface


def ring_disc(radius, spacing):
    """A disc of concentric rings of particles (ring radii (k + 1/2) spacing, arc spacing ~ spacing)."""
    pts = [np.zeros((1, 2))]
    k = 1
    while k * spacing < radius - 0.5 * spacing:
        r = k * spacing
        n = max(1, int(round(2 * math.pi * r / spacing)))
        a = 2 * math.pi * (np.arange(n) + 0.5 * (k % 2)) / n
        pts.append(np.column_stack([r * np.cos(a), r * np.sin(a)]))
        k += 1
    return np.vstack(pts)


def curvatures(x, spacing):
    pairs = build_pairs(x, smoothing_length(spacing))
    vol = np.full(len(x), spacing ** x.shape[1])
    free = free_surface(vol, pairs)
    return surface_curvature(x, vol, free, pairs), free


def test_capillary_time_step_is_brackbills_limit():
    h = smoothing_length(SPACING)
    assert capillary_time_step(998.0, h, 0.072) == pytest.approx(0.25 * math.sqrt(998.0 * h**3 / (2 * math.pi * 0.072)), rel=1e-15)
    assert capillary_time_step(998.0, h, 0.0) == math.inf
    solver = liquid_drop(ball(8 * SPACING, SPACING, 2))
    assert solver.stable_dt() <= capillary_time_step(DENSITY, solver.h, SIGMA)
    solver.models.surface_tension = 4 * SIGMA
    assert solver.stable_dt() <= capillary_time_step(DENSITY, solver.h, 4 * SIGMA) < capillary_time_step(DENSITY, solver.h, SIGMA)


@pytest.mark.parametrize("dim", [2, 3])
def test_flat_colour_profile_runs_from_a_half_to_one(dim):
    z, c = _flat_colour(dim)
    assert c[0] == pytest.approx(0.5, abs=2e-4) and c[-1] == pytest.approx(1.0, abs=1e-12)
    assert np.all(np.diff(c) > 0)


@pytest.mark.parametrize("radius", [10, 20, 40])
def test_curvature_of_a_ring_disc_is_one_over_its_radius(radius):
    x = ring_disc(radius, 1.0)
    kappa, free = curvatures(x, 1.0)
    outer = free & (np.linalg.norm(x, axis=1) > radius - 2.0)
    r_true = math.sqrt(len(x) / math.pi)
    k = kappa[outer] * r_true
    assert abs(k.mean() - 1.0) < 0.03, k.mean()
    assert k.std() < 0.05, k.std()


def test_curvature_of_a_flat_surface_is_zero_and_inside_follows_the_surface():
    x = np.array([(i, j) for i in range(-12, 13) for j in range(-8, 1)], float)
    kappa, free = curvatures(x, 1.0)
    top = free & (x[:, 1] == 0) & (np.abs(x[:, 0]) < 5)  # six spacings from the corners
    assert np.max(np.abs(kappa[top])) < 1e-6
    x = ball(12.0, 1.0, 2)
    kappa, free = curvatures(x, 1.0)
    deep = np.linalg.norm(x, axis=1) < 6.0
    assert np.allclose(kappa[deep], kappa[free].mean(), rtol=1e-12)  # the body's mean deep inside


def test_uniform_curvature_is_balanced_exactly_by_the_projection(monkeypatch):
    """Balanced force: with one curvature everywhere the step returns p = sigma kappa inside,
    p = 0 on the free surface and zero velocity, whatever the arrangement of the particles."""
    rng = np.random.default_rng(3)
    x = ball(10 * SPACING, SPACING, 2) + 0.05 * SPACING * rng.standard_normal((len(ball(10 * SPACING, SPACING, 2)), 2))
    solver = liquid_drop(x, viscosity=1e-3)
    kappa = 1.0 / equivalent_radius(solver)
    monkeypatch.setattr(isph, "surface_curvature", lambda x, vol, free, pairs, *args, **kw: np.full(len(x), kappa))
    solver.step(1e-5)
    free = solver.last["free"]
    assert np.allclose(solver.pressure[~free], SIGMA * kappa, rtol=1e-6)
    assert np.all(solver.pressure[free] == 0.0)
    assert np.max(np.abs(solver.p.v)) < 1e-9 * math.sqrt(SIGMA * kappa / DENSITY)


def test_csf_acceleration_is_minus_the_pressure_gradient_of_sigma_kappa_chi():
    x = ball(8 * SPACING, SPACING, 2)
    solver = liquid_drop(x)
    pairs = solver.pairs()
    vol = solver.flow_mass / solver.p.rho
    free = free_surface(vol, pairs)
    kappa = np.linspace(100.0, 300.0, len(x))
    a = csf_acceleration(SIGMA, kappa, free, solver.flow_mass, solver.p.rho, pairs)
    # where kappa is uniform the force is the pressure gradient of sigma kappa chi, sign reversed
    b = -pressure_acceleration(SIGMA * 200.0 * (~free), solver.flow_mass, solver.p.rho, pairs)
    a200 = csf_acceleration(SIGMA, np.full(len(x), 200.0), free, solver.flow_mass, solver.p.rho, pairs)
    assert np.allclose(a200, b, rtol=1e-12, atol=1e-12 * np.abs(b).max())
    # it pulls the surface inwards on a convex drop
    r = x / np.linalg.norm(x, axis=1)[:, None]
    assert np.mean(np.sum(a[free] * r[free], axis=1)) < 0


def test_negative_or_infinite_surface_tension_is_refused():
    for bad in (-0.01, math.inf, math.nan):
        with pytest.raises(ValueError, match="surface_tension"):
            FlowModels(surface_tension=bad)


def test_small_drop_relaxes_to_its_laplace_pressure():
    r = rest_drop(6, 2, capillary_times=2.0)
    assert r["laplace_rel"] < 0.05, r
    assert r["rms_speed_over_capillary"] < 0.02, r


def test_surface_tension_with_solids_needs_their_contact_angle_and_2_d():
    from dropsph.particles import Particles, Phase
    from dropsph.isph import FlowSolver

    x = ball(6 * SPACING, SPACING, 2)
    phase = np.where(np.linalg.norm(x, axis=1) < 2 * SPACING, Phase.SOLID, Phase.LIQUID).astype(np.int8)
    p = Particles.from_arrays(x, phase, SPACING, 300.0, DENSITY, body=np.where(phase == Phase.SOLID, 0, -1))
    from dropsph.physics.wetting import Wetting
    with pytest.raises(ValueError, match="solids need a contact angle"):
        FlowSolver(p, FlowModels(surface_tension=SIGMA))
    FlowSolver(p, FlowModels(surface_tension=SIGMA, wetting=Wetting(60.0, wall_point=None)))  # a rigid disc
    x3 = ball(4 * SPACING, SPACING, 3)
    phase3 = np.where(np.linalg.norm(x3, axis=1) < 2 * SPACING, Phase.SOLID, Phase.LIQUID).astype(np.int8)
    p3 = Particles.from_arrays(x3, phase3, SPACING, 300.0, DENSITY, body=np.where(phase3 == Phase.SOLID, 0, -1))
    with pytest.raises(ValueError, match="solids need a contact angle"):  # 3-D contact angles are not modelled
        FlowSolver(p3, FlowModels(surface_tension=SIGMA, wetting=Wetting(60.0, wall_point=None)))


def test_surface_force_adds_no_net_force_to_a_body():
    rng = np.random.default_rng(5)
    x = ball(8 * SPACING, SPACING, 2)
    x = x + 0.1 * SPACING * rng.standard_normal(x.shape)
    solver = liquid_drop(x)
    pairs = solver.pairs()
    vol = solver.flow_mass / solver.p.rho
    free = free_surface(vol, pairs)
    kappa = surface_curvature(x, vol, free, pairs)
    a = csf_acceleration(SIGMA, kappa, free, solver.flow_mass, solver.p.rho, pairs)
    net = np.abs(np.sum(solver.flow_mass[:, None] * a, axis=0))
    assert np.all(net <= 1e-12 * np.sum(solver.flow_mass[:, None] * np.abs(a), axis=0))
    assert np.mean(np.sum(a[free] * (x[free] / np.linalg.norm(x[free], axis=1)[:, None]), axis=1)) < 0


def test_deformed_drop_accelerates_as_rayleighs_mode():
    """A relaxed 2-D drop of 8 spacings stretched into its mode-2 shape, released from rest: the
    step's acceleration against the potential flow of Rayleigh's mode, ``a = -omega^2 eps (x, -y)``.
    Its Rayleigh quotient (whole drop) and the free-surface particles' tangential part must both
    follow it; the one-sided pressure gradient of unrenormalised free-surface rows gave 0.61 and 0.14."""
    solver = liquid_drop(ball(8 * SPACING, SPACING, 2), SIGMA, 0.05)
    while solver.t < 1.5 * math.sqrt(DENSITY * equivalent_radius(solver) ** 3 / SIGMA):
        solver.step(solver.stable_dt())
    x = solver.p.x - solver.p.x.mean(axis=0)
    eps = 0.03
    x[:, 0] *= 1 + eps
    x[:, 1] /= 1 + eps
    drop = liquid_drop(x, SIGMA, 0.0)
    omega2 = 6 * SIGMA / (DENSITY * equivalent_radius(drop) ** 3)
    dt = 1e-7
    drop.step(dt)
    a = drop.p.v / dt
    mode = -omega2 * eps * np.column_stack([x[:, 0], -x[:, 1]])
    assert abs(np.sum(a * mode) / np.sum(mode * mode) - 1.0) < 0.05
    free = drop.last["free"]
    t = np.column_stack([-x[:, 1], x[:, 0]]) / np.linalg.norm(x, axis=1)[:, None]
    at, mt = np.sum(a[free] * t[free], axis=1), np.sum(mode[free] * t[free], axis=1)
    assert np.sum(at * mt) / np.sum(mt * mt) > 0.8
