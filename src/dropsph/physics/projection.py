"""Incompressible SPH projection (Shao & Lo 2003, paper refs [12][13]; eq 19, 20).

Predictor ``v* = v + dt a`` (viscosity eq 20, body and pair forces), a pressure Poisson
equation (PPE)

    sum_j 4 V_j / (rho_i + rho_j) * (p_i - p_j) r_ij dW_ij / (r_ij^2 + eta^2) = div v*_i / dt
                                                       + relax (rho0 - rho*_i) / (rho0 dt^2)

(the Shao & Lo Laplacian of ``p / rho`` with ``m_j`` written as ``V_j (rho_i + rho_j)/2`` so the
matrix scaled by ``V_i`` is symmetric), ``p = 0`` on free-surface particles (detected by the
divergence of position, ``div r < threshold * dim``), and the corrector ``v = v* - dt grad p /
rho`` with the symmetric pressure gradient of eq 19.  ``relax = 0`` is the divergence-free source
(Cummins & Rudman 1999); ``relax > 0`` mixes in the density-invariant source.  Besides Shao &
Lo's approximate Laplacian, :func:`exact_projection_matrix` builds the PPE as the product of
the SPH divergence and eq 19's gradient, which makes the corrected velocity divergence-free to
the solver tolerance (the approximate form removes only part of it: its Laplacian and the
divergence of the gradient differ by a few per cent even for smooth fields).  The PPE is solved
by a direct solve for small systems (the Cholesky factor of its band, :mod:`.banded`; sparse LU
if that fails) and above that by conjugate gradients, warm started from the
previous pressure, preconditioned by a symmetric Gauss-Seidel sweep (2-D) or by pyamg's
smoothed-aggregation multigrid (3-D).  Units: p Pa, v m/s, rho kg m^-dim, t s.
"""

from __future__ import annotations

import warnings

import numpy as np
import pyamg
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numba import njit, prange

from ..neighbours import PairList
from .banded import banded_cholesky_solve
from .exact_operator import exact_projection_matrix, exact_projection_operator  # noqa: F401 (the PPE's operator)
from .krylov import csr_product, drop_weak_entries, sgs_cg, symmetric_gauss_seidel  # noqa: F401 (the solve's kernels)


@njit(cache=True, parallel=True)
def _div_r(vol, indptr, j, r, dwdr):
    n = indptr.size - 1
    out = np.zeros(n)
    for i in prange(n):
        s = 0.0
        for k in range(indptr[i], indptr[i + 1]):
            s -= vol[j[k]] * r[k] * dwdr[k]
        out[i] = s
    return out


def divergence_of_position(vol, pairs: PairList) -> np.ndarray:
    """``div r_i = -sum_j V_j r_ij dW_ij`` (N,): ``dim`` inside a body, less near a free surface."""
    return _div_r(np.asarray(vol, float), pairs.indptr, pairs.j, pairs.r, pairs.dwdr)


def free_surface(vol, pairs: PairList, threshold: float = 0.75, groups: tuple | None = None) -> np.ndarray:
    """Free-surface particles (N,) bool: ``div r < threshold * dim`` (Lee et al. 2008).

    With ``groups`` (the :func:`~dropsph.neighbours.connected_groups` of a liquid in open space,
    without periodic or mirror images or walls) every group of two or more particles has a free
    surface: where the test finds none in a group, its particle of least ``div r`` is taken as
    free, so that the group's pressure keeps its reference ``p = 0`` and the group is never
    projected as an enclosed liquid.  A 3-D pair-force liquid compacts its surface layer until
    ``div r`` passes the threshold there (a sphere of 6 spacings keeps 1-19 of its 408 surface
    particles after 0.5 s, and none from 2.2 s; docs/method.md)."""
    div = divergence_of_position(vol, pairs)
    free = div < threshold * pairs.dim
    if groups is not None:
        label = groups[1]
        alone = np.bincount(label, minlength=groups[0]) < 2
        found = np.bincount(label[free], minlength=groups[0]) > 0
        lost = np.flatnonzero(~(found | alone)[label])
        if lost.size:
            order = lost[np.lexsort((div[lost], label[lost]))]  # each group's least div r first
            free[order[np.r_[True, label[order][1:] != label[order][:-1]]]] = True
    return free


@njit(cache=True, parallel=True)
def _divergence(v, vol, indptr, j, sign, xij, r, dwdr):
    n = indptr.size - 1
    dim = xij.shape[1]
    out = np.zeros(n)
    for i in prange(n):
        s = 0.0
        for k in range(indptr[i], indptr[i + 1]):
            if r[k] <= 0.0:
                continue
            c = vol[j[k]] * dwdr[k] / r[k]
            for a in range(dim):
                s += c * (v[j[k], a] * sign[k, a] - v[i, a]) * xij[k, a]
        out[i] = s
    return out


def divergence(v, vol, pairs: PairList) -> np.ndarray:
    """``div v_i = sum_j V_j (v_j - v_i) . grad_i W_ij`` (N,) [1/s]; mirror ghosts flip components."""
    return _divergence(np.asarray(v, float), np.asarray(vol, float), pairs.indptr, pairs.j, pairs.sign,
                       pairs.xij, pairs.r, pairs.dwdr)


@njit(cache=True, parallel=True)
def _ppe(vol, rho, indptr, j, r, dwdr, eta2, fixed, c, diag):
    n = indptr.size - 1
    for i in prange(n):
        d = 0.0
        for k in range(indptr[i], indptr[i + 1]):
            jj = j[k]
            val = 0.0
            if not fixed[i] and jj != i and r[k] > 0.0:
                # V_i times the Laplacian coefficient (<= 0): -Laplacian is positive definite
                val = 4.0 * vol[i] * vol[jj] / (rho[i] + rho[jj]) * r[k] * dwdr[k] / (r[k] * r[k] + eta2)
                d -= val
                if fixed[jj]:
                    val = 0.0  # p_j = 0 is known: it drops out of the row
            c[k] = val
        diag[i] = 1.0 if fixed[i] else d


def ppe_matrix(vol, rho, pairs: PairList, eta: float, free: np.ndarray) -> sp.csr_matrix:
    """Symmetric positive definite PPE matrix ``V_i (-Laplacian)`` (N, N); free-surface rows are identity."""
    n = pairs.n
    c = np.empty(pairs.j.size)
    diag = np.empty(n)
    _ppe(np.asarray(vol, float), np.asarray(rho, float), pairs.indptr, pairs.j, pairs.r, pairs.dwdr,
         float(eta) ** 2, np.asarray(free, np.bool_), c, diag)
    off = sp.csr_matrix((c, pairs.j, pairs.indptr), shape=(n, n))
    off.sum_duplicates()
    return (off + sp.diags(diag)).tocsr()


def enclosed_system(A: sp.csr_matrix, b: np.ndarray, free: np.ndarray) -> tuple[sp.csr_matrix, np.ndarray]:
    """The PPE of an enclosed liquid (no free-surface row), whose pressure is defined up to a
    constant, made regular: the right-hand side loses its mean over the liquid (its component along
    the constant) and a diagonal shift of 1e-12 of the largest diagonal makes the matrix regular for
    the direct solve (relative change of the solution ~1e-12)."""
    b = np.where(free, 0.0, b - b[~free].mean())
    return (A + sp.identity(A.shape[0], format="csr") * (1e-12 * A.diagonal().max())).tocsr(), b


#: Iterations of the matrix-free solve before it falls back to the assembled matrix, per dimension:
#: 46-91 on 3-D droplets of 4k to 100k particles, 69-110 on 2-D droplets of 4k to 256k after their
#: first steps (up to 224 in the first steps at 256k, where the fallback would cost twice as much).
MATRIX_FREE_MAXITER = {2: 400, 3: 200}
MATRIX_FREE_FROM = (5000, 1500)  # the unknowns from which ``auto`` solves the exact PPE without its matrix, 2-D and 3-D
BAND_MAX_ENTRIES = 50_000_000  # the band's storage, (width + 1) * rows doubles: at most 400 MB


class PressureSolver:
    """PPE solver, one pluggable object configured once.

    ``method``: ``"direct"`` (a symmetric ``A``: the Cholesky factor of its band in reverse
    Cuthill-McKee order, :func:`~dropsph.physics.banded.banded_cholesky_solve`, 5x faster than
    SuperLU on the exact PPE, also for a system given as general that is symmetric to round-off;
    sparse LU, SuperLU, for one that is not, one that is not positive definite or whose band would
    exceed :data:`BAND_MAX_ENTRIES`), ``"amg"`` (conjugate gradients, or GMRES for a system given as
    general, warm started and preconditioned by one V-cycle of pyamg's
    smoothed-aggregation multigrid with two symmetric Gauss-Seidel sweeps before and after),
    ``"sgs"`` (conjugate gradients, warm started, preconditioned by one symmetric Gauss-Seidel
    sweep on the matrix without its entries below ``sgs_drop`` of the diagonal, in compiled
    loops, :func:`~dropsph.physics.krylov.sgs_cg`; symmetric systems only, AMG otherwise or if it does not converge) or
    ``"auto"``: direct while a symmetric ``A`` has at most ``direct_nonzeros`` non-zeros (a
    general one at most ``direct_limit`` unknowns): exact to round-off, and the path of
    every validated 2-D result (the band's factor on the 2-D droplet: 2.7 ms at 1k particles
    against 8.6 ms for the sweep to ``tol`` 3e-3, equal at 4k, benchmarks/README.md); above that the
    exact PPE of a droplet is solved without its matrix (``matrix_free_from``, below), and an assembled one by the
    sweep for a symmetric 2-D system (no setup, and the multigrid's coarse levels barely cut the
    iterations: on the 64k droplet 42 iterations at 25 ms against 20 at 91 ms and a 0.5 s setup)
    and AMG otherwise (a 3-D droplet needs 10-11 of its iterations).
    ``tol``: relative residual ``|b - A x| / |b|`` of the iterative solve; for the PPE of the
    exact projection it is the divergence left after the projection relative to the
    predictor's (``b = -V D v*/dt``, ``A x - b = V D v/dt``).  The iteration count is set by the
    operator's weakly coupled high-wavenumber modes and does not grow with the number of
    particles (benchmarks/scaling.py).  The multigrid hierarchy is built on the matrix without
    its entries below ``drop`` of the diagonal (:func:`drop_weak_entries`); if that
    preconditioner is indefinite or the iteration stalls, the solve is repeated with the
    hierarchy of the whole matrix.  ``"matrix-free"`` (and ``"auto"`` for symmetric systems of at
    least ``matrix_free_from`` unknowns): :meth:`solve_operator`, CG on the operator's
    product (:class:`~dropsph.physics.exact_operator.ExactOperator`) without assembling it, Jacobi-preconditioned; the caller
    decides with :meth:`uses_matrix_free` before assembling.  ``iterations``, ``residual`` and the
    path ``used`` of the last solve are kept.
    """

    matrix_free_from = MATRIX_FREE_FROM  # also for a solver read from a checkpoint written without it

    def __init__(self, tol: float = 1e-8, maxiter: int = 1000, method: str = "auto", direct_limit: int = 30000,
                 direct_nonzeros: int = 400_000, drop: float = 0.005, matrix_free_from: tuple[int, int] = MATRIX_FREE_FROM,
                 sgs_drop: float = 0.05):
        if method not in ("auto", "direct", "amg", "sgs", "matrix-free"):
            raise ValueError(f"PPE solver method must be 'auto', 'direct', 'amg', 'sgs' or 'matrix-free', got {method!r}")
        self.tol, self.maxiter, self.method, self.direct_limit = tol, maxiter, method, direct_limit
        self.direct_nonzeros, self.drop, self.sgs_drop = direct_nonzeros, drop, sgs_drop
        self.matrix_free_from = tuple(matrix_free_from)  # lowest unknowns in 2-D, 3-D
        self.iterations, self.residual, self.used = 0, 0.0, ""

    def uses_matrix_free(self, n: int, dim: int, symmetric: bool = True) -> bool:
        """Whether the exact PPE of ``n`` unknowns in ``dim`` dimensions is solved without its
        matrix (:meth:`solve_operator`): ``"matrix-free"``, or ``"auto"`` for a symmetric system of
        at least ``matrix_free_from[dim - 2]`` unknowns (by default 5,000 in 2-D, 1,500 in 3-D, just above where
        the direct solve's matrix reaches ``direct_nonzeros``), where assembling the operator (about
        430-600 non-zeros per row in 3-D, 100 in 2-D) costs more than Jacobi-preconditioned CG on it:
        a step of the 3-D droplet of 30k particles 3.5 s against 8.0 s with the multigrid, 91
        iterations against 15; of the 2-D droplet of 64k 0.96-1.31 s against 1.07-1.25 s with the
        sweep (medians of three alternating runs 0.98 and 1.09 s), 110 iterations against 41, and
        of 256k 4.8 s against 8.2 s (benchmarks/scaling.py)."""
        if self.method != "auto":
            return self.method == "matrix-free" and symmetric
        return symmetric and dim in (2, 3) and n >= self.matrix_free_from[dim - 2]

    def solve_operator(self, op, b: np.ndarray, x0: np.ndarray | None = None) -> np.ndarray | None:
        """``A x = b`` for the symmetric exact PPE given as its product (``op``): conjugate
        gradients preconditioned by ``A``'s diagonal, warm started, to the relative residual
        ``tol`` within :data:`MATRIX_FREE_MAXITER` iterations of its dimension (the cost of about one assembly and
        multigrid solve; a rough right-hand side, white noise, needs more); None if it does not get
        there (the caller assembles the matrix)."""
        nb = np.linalg.norm(b)
        A = spla.LinearOperator(op.shape, matvec=op.matvec, dtype=float)
        d = op.diagonal()
        if not np.all(d > 0):
            return None
        M = spla.LinearOperator(op.shape, matvec=lambda r: r / d, dtype=float)
        count = [0]

        def counted(_xk) -> None:
            count[0] += 1

        # scipy's CG: one product an iteration (pyamg's recomputes the residual every 8th)
        x, _ = spla.cg(A, b, x0=None if x0 is None else np.asarray(x0, float).copy(), rtol=self.tol,
                       maxiter=min(self.maxiter, MATRIX_FREE_MAXITER[op.pairs.dim]), M=M, callback=counted)
        residual = float(np.linalg.norm(b - op.matvec(x)) / nb) if nb > 0 else 0.0
        if not np.isfinite(residual) or residual > 1.01 * self.tol:
            return None
        self.iterations, self.residual, self.used = count[0], residual, "matrix-free"
        return x

    def uses_direct(self, A: sp.spmatrix, symmetric: bool = True) -> bool:
        """Whether :meth:`solve` takes the direct solve for ``A``."""
        if self.method != "auto":
            return self.method == "direct"
        return A.nnz <= self.direct_nonzeros if symmetric else A.shape[0] <= self.direct_limit

    def uses_sweep(self, symmetric: bool = True, dim: int = 2) -> bool:
        """Whether the iterative path of :meth:`solve` starts with the Gauss-Seidel-preconditioned CG."""
        return symmetric and (self.method == "sgs" or (self.method == "auto" and dim == 2))

    def solve(self, A: sp.csr_matrix, b: np.ndarray, x0: np.ndarray | None = None, symmetric: bool = True,
              dim: int = 2) -> np.ndarray:
        """``A x = b``; ``symmetric``: whether ``A`` is solved as a symmetric system (False: as a
        general one, GMRES instead of CG on the iterative path and direct up to ``direct_limit``
        unknowns; on the direct path a matrix equal to its transpose to round-off still takes the
        band's factor, :func:`symmetric_to_round_off`); ``dim`` of the particles (the iterative
        path's preconditioner, see the class)."""
        nb = np.linalg.norm(b)

        def relative_residual(x) -> float:
            if not np.all(np.isfinite(x)):
                return float("inf")
            return float(np.linalg.norm(b - A @ x) / nb) if nb > 0 else 0.0

        if self.uses_direct(A, symmetric):
            x, limit, residual = None, 1e-6, np.inf
            if symmetric or symmetric_to_round_off(A):
                x = banded_cholesky_solve(A, b, max_entries=BAND_MAX_ENTRIES)
                residual = np.inf if x is None else relative_residual(x)
            # a nearly singular matrix (an enclosed liquid's, shifted by 1e-12) can leave the
            # band's factor short of the limit where SuperLU's pivots still meet it
            if residual > limit:
                # the PPE matrices are structurally symmetric with a dominant diagonal: symmetric
                # mode (diagonal pivots) with minimum degree on A + A^T is about 3x faster than
                # SuperLU's default column ordering for the exact PPE
                lu = spla.splu(A.tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                               options={"SymmetricMode": True})
                x = lu.solve(b)
                residual = relative_residual(x)
            self.iterations, self.used = 0, "direct"
        else:
            residual = np.inf
            if self.uses_sweep(symmetric, dim):
                x = self._sweep_cg(A, b, x0)
                self.used = "sgs"
                residual = relative_residual(x)
            if residual > 1.01 * self.tol:
                x = self._iterate(A, b, x0, symmetric, drop_weak_entries(A, self.drop) if self.drop > 0 else A)
                self.used = "amg"
                residual = relative_residual(x)
            if residual > 1.01 * self.tol and self.drop > 0:
                x = self._iterate(A, b, x0, symmetric, A)
                self.used = "amg (whole matrix)"
                residual = relative_residual(x)
            limit = 10.0 * self.tol
        self.residual = residual
        if residual > limit:
            raise RuntimeError(f"pressure Poisson solve did not converge (relative residual {residual:.3g})")
        return x

    def _sweep_cg(self, A, b, x0) -> np.ndarray:
        M = drop_weak_entries(A, self.sgs_drop) if self.sgs_drop > 0 else A.tocsr()
        x, self.iterations = sgs_cg(A, M, b, x0, self.tol, self.maxiter)
        return x

    def _iterate(self, A, b, x0, symmetric: bool, M: sp.csr_matrix) -> np.ndarray:
        smoother = ("gauss_seidel", {"sweep": "symmetric", "iterations": 2})
        # pyamg scales the prolongation smoother by a spectral radius estimated from a random
        # start vector of numpy's global generator: seeded here (and the caller's state put back)
        # so that one matrix always gives one hierarchy and a run is repeatable (and resumes bit
        # for bit); before, two runs of a case on this path differed after the second step
        state = np.random.get_state()
        np.random.seed(0)
        try:
            ml = pyamg.smoothed_aggregation_solver(M, symmetry="symmetric" if symmetric else "nonsymmetric",
                                                   max_coarse=50, strength=("symmetric", {"theta": 0.0}),
                                                   presmoother=smoother, postsmoother=smoother)
        finally:
            np.random.set_state(state)
        return self._krylov(A, b, x0, ml.aspreconditioner(), symmetric)

    def _krylov(self, A, b, x0, M, symmetric: bool = True) -> np.ndarray:
        """CG (GMRES(100) if not ``symmetric``) on ``A x = b`` preconditioned by ``M`` from ``x0``
        to :attr:`tol`; NaNs if it breaks down; the iterations kept in :attr:`iterations`."""
        res: list[float] = []
        x0 = None if x0 is None else np.asarray(x0, float).copy()
        # pyamg reports an indefinite preconditioner as a warning that it forces on; recorded
        # here instead of printed (the caller checks the result and falls back)
        with warnings.catch_warnings(record=True):
            try:
                if symmetric:
                    x, _ = pyamg.krylov.cg(A, b, x0=x0, tol=self.tol, maxiter=self.maxiter, M=M, residuals=res)
                else:
                    x, _ = pyamg.krylov.gmres(A, b, x0=x0, tol=self.tol, restart=100, maxiter=max(1, self.maxiter // 100),
                                              orthog="mgs", M=M, residuals=res)
            except (ValueError, FloatingPointError, np.linalg.LinAlgError):
                x, res = np.full(A.shape[0], np.nan), [0.0]
        self.iterations = len(res) - 1
        return x


def symmetric_to_round_off(A: sp.spmatrix) -> bool:
    """Whether ``A`` equals its transpose within ``1e-10`` of its smallest diagonal entry (in
    magnitude).  The exact PPE with renormalised free-surface rows is (each ``L_i`` of
    :func:`free_surface_renormalisation` inverts a symmetric matrix, ``M_i``, for a radial
    kernel; measured ``6e-16`` of the diagonal on a droplet of 20k particles): its direct solve
    then takes the band's Cholesky factor, about a third of SuperLU's time from 5k particles
    (benchmarks/README.md)."""
    A = sp.csr_matrix(A)
    asymmetry = (A - A.T).tocsr()
    if asymmetry.nnz == 0:
        return True
    scale = float(np.min(np.abs(A.diagonal()))) if A.shape[0] else 0.0
    return float(np.max(np.abs(asymmetry.data))) <= 1e-10 * scale


def free_surface_renormalisation(vol, pairs: PairList, free: np.ndarray) -> np.ndarray:
    """Per-particle matrices ``L`` (N, dim, dim): on free-surface particles the inverse of
    ``M_i = sum_j V_j grad_i W_ij (x_j - x_i)^T`` (Bonet & Lok 1999's gradient correction; the
    paper's Outlook names kernel renormalisation), the identity elsewhere and where ``M_i`` is
    near singular (``|det M_i| <= 1e-3``).  ``L_i sum_j V_j (f_j - f_i) grad_i W_ij`` is exact for
    a linear ``f`` on any support; on a free surface the support is one-sided and ``M_i`` is
    about half the identity, so without it a free-surface particle feels about half of a
    pressure gradient.  ``vol`` m^dim; dimensionless."""
    n, dim = pairs.n, pairs.dim
    free = np.asarray(free, bool)
    grad = pairs.gradients()
    vg = np.asarray(vol, float)[pairs.j][:, None] * grad
    mat = np.zeros((n, dim, dim))
    for a in range(dim):
        for b in range(dim):
            mat[:, a, b] = np.bincount(pairs.i, weights=-vg[:, a] * pairs.xij[:, b], minlength=n)
    out = np.broadcast_to(np.eye(dim), (n, dim, dim)).copy()
    ok = free & (np.abs(np.linalg.det(mat)) > 1e-3)
    if np.any(ok):
        out[ok] = np.linalg.inv(mat[ok])
    return out


def renormalised_rows(a: np.ndarray, renormal: np.ndarray | None) -> np.ndarray:
    """``a`` (N, dim) with each row multiplied by its particle's ``renormal`` matrix (None: ``a``)."""
    return a if renormal is None else np.einsum("nab,nb->na", renormal, a)
