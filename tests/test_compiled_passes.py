"""The compiled passes that replaced array expressions give the same numbers to the bit (the
expressions they replaced are written out here as the reference)."""

import numpy as np
import pytest

from dropsph import lattice
from dropsph.kernels import _w
from dropsph.neighbours import Boundaries, build_pairs
from dropsph.operators import _correction_matrices
from dropsph.physics import surface
from dropsph.physics.rigid import RigidBodies, _cross

L0 = 0.25e-3
LAYOUTS = [(2, Boundaries()), (2, Boundaries(mirror=((0, 0.0),))), (3, Boundaries()), (3, Boundaries(mirror=((2, 0.0),)))]


def _cloud(dim, boundaries, rng):
    x = lattice.ball((12 if dim == 2 else 6) * L0, L0, dim)
    x = x + 0.1 * L0 * rng.standard_normal(x.shape)
    for axis, at in boundaries.mirror:
        x = x[x[:, axis] > at]
    return x, build_pairs(x, 1.55 * L0, boundaries)


@pytest.mark.parametrize("dim, boundaries", LAYOUTS)
def test_smoothed_normals_and_curvature_equal_their_array_expressions(dim, boundaries, rng):
    x, pairs = _cloud(dim, boundaries, rng)
    n = len(x)
    raw = rng.normal(size=(n, dim)) * (rng.uniform(size=(n, 1)) < 0.5)
    smooth = raw * _w(0.0, pairs.h, dim)
    for a in range(dim):
        smooth[:, a] += np.bincount(pairs.i, weights=raw[pairs.j, a] * pairs.sign[:, a] * pairs.w, minlength=n)
    expected = smooth / np.maximum(np.linalg.norm(smooth, axis=1), 1e-300)[:, None]
    assert np.array_equal(surface.smoothed_normals(raw, pairs), expected)

    vol, active = np.full(n, L0 ** dim), np.ones(n, bool)
    grad_c = raw / L0
    gn = np.linalg.norm(grad_c, axis=1)
    band = (gn * pairs.h > surface.BAND_THRESHOLD) & active
    pb = pairs.restrict(band)
    normal = np.where(band[:, None], grad_c / np.maximum(gn, 1e-300)[:, None], 0.0)
    div = np.zeros(n)
    corr = _correction_matrices(vol, pb.indptr, pb.j, pb.xij, pb.r, pb.dwdr)
    fac = vol[pb.j] * pb.dwdr / np.where(pb.r > 0, pb.r, np.inf)
    for a in range(dim):
        diff = (normal[pb.j, a] * pb.sign[:, a] - normal[pb.i, a]) * fac
        part = np.stack([np.bincount(pb.i, weights=diff * pb.xij[:, b], minlength=n) for b in range(dim)], axis=1)
        div += np.einsum("nb,nb->n", corr[:, a, :], part)
    expected = np.where(band, -div, 0.0)
    assert np.any(expected != 0)
    assert np.array_equal(surface._curvature_signed(x, grad_c, vol, pairs.h, pairs, active), expected)


@pytest.mark.parametrize("dim", [2, 3])
def test_rigid_body_velocities_equal_the_per_body_sums(dim, rng):
    x = lattice.box((0,) * dim, (6 * L0,) * dim, L0)
    x = x + 0.05 * L0 * rng.standard_normal(x.shape)
    body = rng.integers(-1, 7, len(x))  # bodies of different sizes (8 to 60 particles), some particles free
    m = rng.uniform(0.5, 2.0, len(x)) * 1e-9
    v = rng.normal(size=x.shape) * 1e-3
    bodies = RigidBodies.from_particles(x, m, body)
    V, omega, v_new = bodies.rigid_velocities(x, v, m)
    for b, sel in enumerate(bodies.members()):
        mb = m[sel]
        M = mb.sum()
        X = np.sum(mb[:, None] * x[sel], axis=0) / M
        rel = x[sel] - X
        Vb = np.sum(mb[:, None] * v[sel], axis=0) / M
        assert np.array_equal(V[b], Vb)
        if dim == 2:
            L = np.sum(mb * _cross(rel, v[sel] - Vb))
            w = L / np.sum(mb * np.einsum("na,na->n", rel, rel))
            assert omega[b] == w
            assert np.array_equal(v_new[sel], Vb + w * np.stack([-rel[:, 1], rel[:, 0]], axis=1))
        else:
            L = np.sum(mb[:, None] * np.cross(rel, v[sel] - Vb), axis=0)
            r2 = np.einsum("na,na->n", rel, rel)
            inertia = np.sum(mb[:, None, None] * (r2[:, None, None] * np.eye(3) - rel[:, :, None] * rel[:, None, :]), axis=0)
            w = np.linalg.solve(inertia, L)
            assert np.array_equal(omega[b], w)
            assert np.array_equal(v_new[sel], Vb + np.cross(w, rel))
    free = body < 0
    assert np.array_equal(v_new[free], v[free])
