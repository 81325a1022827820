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


PAIR_FIELDS = ("indptr", "j", "jext", "sign", "xij", "r", "w", "dwdr", "i")


def assert_same_pairs(a, b):
    for name in PAIR_FIELDS:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name


@pytest.mark.parametrize("dim, boundaries", [
    (2, Boundaries()),
    (2, Boundaries(mirror=((0, 0.0),), periodic=((1, 0.0, 1.0),))),
    (3, Boundaries()),
    (3, Boundaries(mirror=((0, 0.0), (1, 0.0)), periodic=((2, 0.0, 1.0),))),
])
def test_verlet_list_equals_the_cell_search_at_every_call(dim, boundaries, rng):
    """Particles drift (mirror planes kept, periodic ones wrapped), some are removed as by
    evaporation and some are created: every list the Verlet list gives equals the fresh
    search's, field by field and in order, and it searched less often than it was asked."""
    from dropsph.verlet import VerletList

    n, h = (800, 0.03) if dim == 2 else (1500, 0.06)
    x = rng.uniform(0, 1, (n, dim))
    verlet = VerletList(h, boundaries)
    active = np.ones(n, bool)
    for step in range(30):
        x = x + rng.normal(scale=0.02 * h, size=x.shape)
        for axis, pos in boundaries.mirror:
            x[:, axis] = pos + np.abs(x[:, axis] - pos)
        for axis, lo, hi in boundaries.periodic:
            x[:, axis] = lo + np.mod(x[:, axis] - lo, hi - lo)
        if step % 7 == 3:
            active[rng.integers(0, n, 20)] = False
        if step % 11 == 5:  # new particles at the end of the arrays
            x = np.vstack([x, rng.uniform(0.4, 0.6, (10, dim))])
            active = np.append(active, np.ones(10, bool))
        assert_same_pairs(verlet.pairs(x, active), build_pairs(x, h, boundaries, active=active))
        assert_same_pairs(verlet.pairs(x), build_pairs(x, h, boundaries))
    assert verlet.calls == 60 and 1 <= verlet.rebuilds < 30


def test_verlet_list_searches_again_when_a_particle_moved_half_the_skin(rng):
    from dropsph.verlet import VerletList

    x = rng.uniform(0, 1, (300, 2))
    verlet = VerletList(0.05, skin=0.02)
    verlet.pairs(x)
    moved = x.copy()
    moved[7, 0] += 0.0099  # under half the skin: the list is kept
    assert_same_pairs(verlet.pairs(moved), build_pairs(moved, 0.05))
    assert verlet.rebuilds == 1
    moved[7, 0] += 0.0002  # past half the skin: searched again
    assert_same_pairs(verlet.pairs(moved), build_pairs(moved, 0.05))
    assert verlet.rebuilds == 2
    assert_same_pairs(verlet.pairs(x[:200]), build_pairs(x[:200], 0.05))  # other particles: searched again
    assert verlet.rebuilds == 3
    with pytest.raises(ValueError, match="skin"):
        VerletList(0.05, skin=0.0)


@pytest.mark.parametrize("boundaries", [Boundaries(), Boundaries(mirror=((0, 0.0),)), Boundaries(periodic=((1, 0.0, 1.0),))])
def test_connected_groups_are_scipys_components_with_their_numbering(boundaries, rng):
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    from dropsph.neighbours import connected_groups

    # clusters of points far enough apart to make several groups, some points absent
    x = np.vstack([rng.uniform(0, 0.25, (60, 2)) + c for c in ([0.05, 0.05], [0.6, 0.1], [0.1, 0.6], [0.62, 0.62])])
    x = x[rng.permutation(len(x))]
    pairs = build_pairs(x, 0.03, boundaries)
    for present in (np.ones(len(x), bool), rng.uniform(size=len(x)) < 0.7):
        keep = present[pairs.i] & present[pairs.j]
        graph = coo_matrix((np.ones(int(keep.sum())), (pairs.i[keep], pairs.j[keep])), shape=(pairs.n, pairs.n)).tocsr()
        count, labels = connected_components(graph, directed=False)
        got_count, got = connected_groups(pairs, present)
        assert got_count == count and count > 4
        assert np.array_equal(got, labels)
