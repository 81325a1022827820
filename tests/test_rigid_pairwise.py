import numpy as np
import pytest

from dropsph.kernels import smoothing_length
from dropsph.lattice import ball, box
from dropsph.neighbours import build_pairs
from dropsph.particles import Phase
from dropsph.physics.pairwise import cohesion_acceleration, pair_force, strength_table
from dropsph.physics.rigid import RigidBodies

L0 = 0.25e-3
RC = 3.1 * L0


def test_eq22_attracts_beyond_l0_repels_below_and_is_continuous():
    r = np.linspace(0.05 * L0, 1.2 * RC, 2000)
    f = pair_force(r, L0, RC)
    assert np.all(f[(r > L0 * 1.001) & (r < RC * 0.999)] < 0)  # attraction
    assert np.all(f[r < L0 * 0.999] > 0)  # repulsion
    assert np.all(f[r >= RC] == 0)
    assert pair_force(L0, L0, RC) == pytest.approx(0.0, abs=1e-12)
    assert np.max(np.abs(np.diff(f))) < 0.05 * 10  # no jump anywhere
    # repulsion is ten times the attraction at mirrored distances
    d = 0.1 * L0
    assert pair_force(L0 - d, L0, RC) == pytest.approx(-10 * pair_force(L0 + d * (RC - L0) / (RC - L0), L0, RC))


def test_cohesion_conserves_momentum_and_uses_the_phase_table(rng):
    x = box([0, 0], [10 * L0, 10 * L0], L0) + rng.normal(0, 0.05 * L0, (100, 2))
    phase = np.where(x[:, 0] < 5 * L0, Phase.LIQUID, Phase.SOLID).astype(np.int8)
    pairs = build_pairs(x, smoothing_length(L0))
    table = strength_table(50 * L0, liquid_solid=1.2)
    a = cohesion_acceleration(phase, table, pairs, L0, RC)
    assert np.allclose(a.sum(axis=0), 0.0, atol=1e-12 * np.abs(a).max())
    zero = cohesion_acceleration(phase, strength_table(0.0), pairs, L0, RC)
    assert np.all(zero == 0)


def test_the_pair_force_can_leave_out_the_pairs_inside_one_body(rng):
    """Two solid blocks (bodies 0 and 1) and liquid: with the bodies given, a pair inside one
    body adds nothing, every other pair the same as without them."""
    x = box([0, 0], [12 * L0, 6 * L0], L0)
    x = x + rng.normal(0, 0.05 * L0, x.shape)
    body = np.where(x[:, 0] < 4 * L0, 0, np.where(x[:, 0] < 8 * L0, 1, -1))
    phase = np.where(body >= 0, Phase.SOLID, Phase.LIQUID).astype(np.int8)
    pairs = build_pairs(x, smoothing_length(L0))
    table = strength_table(50 * L0, liquid_solid=1.2)
    full = cohesion_acceleration(phase, table, pairs, L0, RC)
    out = cohesion_acceleration(phase, table, pairs, L0, RC, body)
    inside = (body[pairs.i] >= 0) & (body[pairs.i] == body[pairs.j])
    assert inside.any() and (~inside).any()
    assert np.allclose(out, cohesion_acceleration(phase, table, pairs.restrict_pairs(~inside), L0, RC), rtol=0, atol=1e-12)
    assert not np.allclose(out, full)
    assert np.array_equal(cohesion_acceleration(phase, table, pairs, L0, RC, np.full(len(x), -1)), full)
    assert np.allclose(out.sum(axis=0), 0.0, atol=1e-12 * np.abs(out).max())


def disc_body(rng, dim=2):
    x = ball(4 * L0, L0, dim) + 1e-3
    m = np.full(len(x), 1000.0 * L0**dim)
    v = rng.normal(0, 1e-3, x.shape)
    return x, m, v


@pytest.mark.parametrize("dim", [2, 3])
def test_rigid_projection_conserves_linear_and_angular_momentum(rng, dim):
    x, m, v = disc_body(rng, dim)
    bodies = RigidBodies.from_particles(x, m, np.zeros(len(x), int))
    V, omega, v_rigid = bodies.rigid_velocities(x, v, m)
    X = np.sum(m[:, None] * x, axis=0) / m.sum()
    p0, p1 = np.sum(m[:, None] * v, axis=0), np.sum(m[:, None] * v_rigid, axis=0)
    cross = (lambda a, b: a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]) if dim == 2 else np.cross
    L0_, L1_ = (np.sum((m * cross(x - X, v).T).T, axis=0), np.sum((m * cross(x - X, v_rigid).T).T, axis=0))
    assert np.allclose(p1, p0, rtol=1e-10, atol=1e-10 * np.abs(p0).max())
    assert np.allclose(L1_, L0_, rtol=1e-10, atol=1e-10 * np.abs(L0_).max())


@pytest.mark.parametrize("dim", [2, 3])
def test_rigid_motion_keeps_distances_over_10000_steps(rng, dim):
    x, m, v = disc_body(rng, dim)
    bodies = RigidBodies.from_particles(x, m, np.zeros(len(x), int))
    d0 = np.linalg.norm(x[:, None] - x[None], axis=-1)
    V, omega, v = bodies.rigid_velocities(x, v * 100, m)
    X = np.sum(m[:, None] * x, axis=0) / m.sum()
    cross = (lambda a, b: a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]) if dim == 2 else np.cross
    L_start = np.sum((m * cross(x - X, v).T).T, axis=0)
    for _ in range(10_000):
        x, v = bodies.advance(V, omega, 1e-4, x, v)
        V, omega, v = bodies.rigid_velocities(x, v, m)
    d1 = np.linalg.norm(x[:, None] - x[None], axis=-1)
    assert np.max(np.abs(d1 - d0)) < 1e-10 * d0.max()
    X = np.sum(m[:, None] * x, axis=0) / m.sum()
    L_end = np.sum((m * cross(x - X, v).T).T, axis=0)
    assert np.allclose(L_end, L_start, rtol=1e-10, atol=1e-10 * np.abs(L_start).max())
    assert np.allclose(np.sum(m[:, None] * v, axis=0), m.sum() * V[0])


def test_body_members_are_each_bodys_particles_in_order(rng):
    """The per-body index lists that the rigid-body loops use equal the masks they replace, for
    bodies whose particles are scattered through the arrays and a body of one particle."""
    body = rng.integers(-1, 5, size=200)
    body[17] = 5  # a body of one particle
    x = rng.normal(size=(200, 2))
    bodies = RigidBodies.from_particles(x, np.ones(200), body)
    members = bodies.members()
    assert len(members) == 6
    for b, sel in enumerate(members):
        assert np.array_equal(sel, np.flatnonzero(body == b))
    assert bodies.members() is members  # computed once
