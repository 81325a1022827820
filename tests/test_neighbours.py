import numpy as np
import pytest

from dropsph.neighbours import Boundaries, build_pairs, make_ghosts, neighbour_lists


def brute_force(x, r_cut, n_query):
    out = []
    for i in range(n_query):
        d = np.linalg.norm(x - x[i], axis=1)
        out.append(sorted(int(j) for j in np.flatnonzero(d < r_cut) if j != i))
    return out


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_cell_lists_equal_brute_force(dim, rng):
    x = rng.uniform(0, 1, (400, dim)) * [1.0, 0.5, 2.0][:dim]
    r_cut = 0.13
    indptr, j = neighbour_lists(x, r_cut)
    got = [sorted(j[indptr[i]:indptr[i + 1]].tolist()) for i in range(len(x))]
    assert got == brute_force(x, r_cut, len(x))


def test_sparse_domain_stays_correct(rng):
    x = np.vstack([rng.uniform(0, 1, (50, 3)), rng.uniform(0, 1, (50, 3)) + 1e3])
    indptr, j = neighbour_lists(x, 0.3)
    got = [sorted(j[indptr[i]:indptr[i + 1]].tolist()) for i in range(len(x))]
    assert got == brute_force(x, 0.3, len(x))


def test_mirror_ghosts_equal_the_reflected_full_set(rng):
    # particles in the positive octant with three mirror planes see exactly the neighbours they
    # would see in the full, reflected particle set
    xo = rng.uniform(0.0, 1.0, (200, 3))
    b = Boundaries(mirror=((0, 0.0), (1, 0.0), (2, 0.0)))
    r_cut = 0.3
    g = make_ghosts(xo, b, r_cut)
    full = np.vstack([xo * s for s in np.array(np.meshgrid([1, -1], [1, -1], [1, -1])).T.reshape(-1, 3)])
    indptr, j = neighbour_lists(g.x, r_cut, len(xo))
    for i in range(len(xo)):
        mine = np.sort(np.linalg.norm(g.x[j[indptr[i]:indptr[i + 1]]] - xo[i], axis=1))
        d = np.linalg.norm(full - xo[i], axis=1)
        ref = np.sort(d[(d < r_cut) & (d > 0)])
        assert np.allclose(mine, ref)
    # ghosts carry their source and the mirror signs
    assert np.allclose(np.abs(g.x), np.abs(xo[g.source]))
    assert np.allclose(g.x, xo[g.source] * g.sign)


def test_periodic_ghosts_equal_minimum_image(rng):
    L = 1.0
    x = rng.uniform(0, L, (300, 2))
    b = Boundaries(periodic=((0, 0.0, L), (1, 0.0, L)))
    r_cut = 0.2
    pairs = build_pairs(x, r_cut / 2, b)
    for i in range(len(x)):
        d = x - x[i]
        d -= L * np.round(d / L)
        r = np.linalg.norm(d, axis=1)
        ref = sorted(int(k) for k in np.flatnonzero((r < r_cut) & (np.arange(len(x)) != i)))
        got = sorted(pairs.j[pairs.indptr[i]:pairs.indptr[i + 1]].tolist())
        assert got == ref


def test_periodic_box_shorter_than_cutoff_is_rejected():
    with pytest.raises(ValueError, match="periodic length"):
        make_ghosts(np.zeros((1, 2)), Boundaries(periodic=((0, 0.0, 0.1),)), 0.5)


def test_inactive_particles_leave_every_pair(rng):
    x = rng.uniform(0, 1, (100, 2))
    active = np.ones(100, bool)
    active[::3] = False
    p = build_pairs(x, 0.1, active=active)
    assert np.all(active[p.j]) and np.all(active[p.i])
    assert np.all(np.diff(p.indptr)[~active] == 0)
