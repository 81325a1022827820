import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from dropsph.kernels import smoothing_length
from dropsph.neighbours import build_pairs
from dropsph.physics import projection
from dropsph.physics.banded import _upper_band, band_ordering, banded_cholesky_solve
from dropsph.physics.projection import PressureSolver, exact_projection_matrix, free_surface

from test_projection import L0, patch


def poisson(n):
    """The 5-point Laplacian of an n x n grid, rows shuffled so that the band ordering has work to do."""
    t = sp.diags([-1.0, 2.0, -1.0], [-1, 0, 1], shape=(n, n))
    A = (sp.kron(sp.identity(n), t) + sp.kron(t, sp.identity(n))).tocsr()
    perm = np.random.default_rng(3).permutation(n * n)
    return A[perm][:, perm].tocsr()


def exact_ppe(rng, n=16, noise=0.05):
    p = patch(n=n, noise=noise, rng=rng)
    pairs = build_pairs(p.x, smoothing_length(L0))
    free = free_surface(p.volume, pairs)
    A, _, _ = exact_projection_matrix(p.volume, p.m, p.rho, pairs, free)
    return A.tocsr(), free


def test_the_band_of_a_shuffled_grid_is_narrow_and_holds_the_upper_triangle():
    A = poisson(12)
    order, rank, width = band_ordering(A)
    assert np.array_equal(order[rank], np.arange(A.shape[0]))
    assert width <= 16  # reverse Cuthill-McKee on a 12 x 12 grid: about the grid's width (the shuffle: ~140)
    coo = sp.triu(A).tocoo()
    assert np.max(np.abs(rank[coo.col] - rank[coo.row])) == width
    ab = _upper_band(A.indptr, A.indices, A.data, rank, width)
    assert ab.flags.f_contiguous and ab.shape == (width + 1, A.shape[0])
    dense = A.toarray()[np.ix_(order, order)]
    for k in range(width + 1):  # ab[width - k, j] = A'[j - k, j]
        assert np.array_equal(ab[width - k, k:], np.diagonal(dense, k))
        assert np.all(ab[width - k, :k] == 0.0)


def test_the_banded_cholesky_solve_equals_the_sparse_lu(rng):
    for A in (poisson(20), exact_ppe(rng)[0]):
        b = rng.normal(size=A.shape[0])
        x = banded_cholesky_solve(A, b)
        ref = spla.spsolve(A.tocsc(), b)
        assert np.linalg.norm(x - ref) <= 1e-10 * np.linalg.norm(ref)
        assert np.linalg.norm(A @ x - b) <= 1e-12 * np.linalg.norm(b)


def test_the_banded_solve_declines_an_indefinite_matrix_and_a_band_over_its_limit(rng):
    A = poisson(8) - 4.0 * sp.identity(64, format="csr")  # eigenvalues of both signs
    b = rng.normal(size=64)
    assert banded_cholesky_solve(A, b) is None
    _, _, width = band_ordering(poisson(8))
    assert banded_cholesky_solve(poisson(8), b, max_entries=(width + 1) * 64 - 1) is None
    assert banded_cholesky_solve(poisson(8), b, max_entries=(width + 1) * 64) is not None
    assert banded_cholesky_solve(sp.csr_matrix((0, 0)), np.zeros(0)).shape == (0,)


def test_the_direct_path_takes_the_band_and_falls_back_to_the_lu(rng, monkeypatch):
    A, free = exact_ppe(rng)
    b = np.where(free, 0.0, rng.normal(size=A.shape[0]))
    ref = spla.spsolve(A.tocsc(), b)
    calls = []
    original = spla.splu
    monkeypatch.setattr(projection.spla, "splu", lambda *a, **k: calls.append(1) or original(*a, **k))
    s = PressureSolver(method="direct")
    x = s.solve(A, b)
    assert s.used == "direct" and s.residual < 1e-12 and not calls  # the band, not SuperLU
    assert np.linalg.norm(x - ref) <= 1e-10 * np.linalg.norm(ref)
    s.solve(A, b, symmetric=False)
    assert not calls  # given as a general system, but equal to its transpose: the band
    upper = sp.triu(A, 1)
    skewed = (A + 1e-6 * (upper - upper.T)).tocsr()  # a skew part of 1e-6 of the off-diagonal entries
    x = s.solve(skewed, b, symmetric=False)
    assert len(calls) == 1 and s.residual < 1e-12  # a non-symmetric system: SuperLU
    indefinite = (A - 2.0 * spla.norm(A, 1) * sp.identity(A.shape[0])).tocsr()
    x = s.solve(indefinite, b)
    assert len(calls) == 2 and s.residual < 1e-10  # the band's factor fails: SuperLU
    monkeypatch.setattr(projection, "BAND_MAX_ENTRIES", 10)
    x = s.solve(A, b)
    assert len(calls) == 3 and np.linalg.norm(x - ref) <= 1e-10 * np.linalg.norm(ref)
    # a band solution short of the direct solve's residual limit (1e-6) is replaced by SuperLU's
    monkeypatch.setattr(projection, "banded_cholesky_solve", lambda A, b, max_entries=None: ref * (1 + 1e-5))
    x = s.solve(A, b)
    assert len(calls) == 4 and np.linalg.norm(x - ref) <= 1e-10 * np.linalg.norm(ref)


@pytest.mark.parametrize("noise", [0.0, 0.05])
def test_the_band_solve_keeps_the_projection_as_exact_as_the_lu(rng, noise):
    """The exact PPE solved by the band leaves the divergence the LU leaves (round-off of a
    system whose condition number is 6e6 on a perturbed lattice and 6e9 on a regular one)."""
    A, free = exact_ppe(rng, noise=noise)
    b = np.where(free, 0.0, rng.normal(size=A.shape[0]))
    x = PressureSolver(method="direct").solve(A, b)
    lu = spla.splu(A.tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True}).solve(b)
    assert np.linalg.norm(A @ x - b) <= 2.0 * np.linalg.norm(A @ lu - b)
    assert np.linalg.norm(A @ x - b) <= (1e-9 if noise == 0.0 else 1e-12) * np.linalg.norm(b)
