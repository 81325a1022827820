"""Sparse kernels of the iterative pressure solve (:class:`~dropsph.physics.projection.PressureSolver`):
the matrix without its weak entries (:func:`drop_weak_entries`), parallel products
(:func:`csr_product`), the symmetric Gauss-Seidel preconditioner (:func:`symmetric_gauss_seidel`)
and conjugate gradients preconditioned by it in compiled loops (:func:`sgs_cg`).  Dimensionless
linear algebra; the units are the caller's.
"""

from __future__ import annotations

import numpy as np
import pyamg
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numba import njit, prange


@njit(cache=True, parallel=True)
def _strong_entries(indptr, indices, data, d, drop, count, keep):
    for i in prange(indptr.size - 1):
        c = 0
        for k in range(indptr[i], indptr[i + 1]):
            jj = indices[k]
            keep[k] = jj == i or abs(data[k]) >= drop * d[i] * d[jj]
            c += keep[k]
        count[i] = c


@njit(cache=True, parallel=True)
def _copy_kept(indptr, indices, data, keep, start, out_indices, out_data):
    for i in prange(indptr.size - 1):
        c = start[i]
        for k in range(indptr[i], indptr[i + 1]):
            if keep[k]:
                out_indices[c] = indices[k]
                out_data[c] = data[k]
                c += 1


def drop_weak_entries(A: sp.csr_matrix, drop: float) -> sp.csr_matrix:
    """``A`` without its off-diagonal entries ``|a_ij| < drop sqrt(a_ii a_jj)`` (the diagonal
    kept as it is): a sparser matrix of nearly the same spectrum on which a multigrid hierarchy
    is cheaper to build and to smooth with.  About half of the exact PPE's entries (the pairs
    near twice the kernel support) are below 0.5 % of the diagonal."""
    A = A.tocsr()
    n = A.shape[0]
    d = np.sqrt(np.abs(A.diagonal()))
    count = np.empty(n, np.int64)
    keep = np.empty(A.nnz, np.bool_)
    _strong_entries(A.indptr, A.indices, A.data, d, float(drop), count, keep)
    indptr = np.zeros(n + 1, np.int64)
    np.cumsum(count, out=indptr[1:])
    indices = np.empty(indptr[-1], A.indices.dtype)
    data = np.empty(indptr[-1], A.data.dtype)
    _copy_kept(A.indptr, A.indices, A.data, keep, indptr, indices, data)
    return sp.csr_matrix((data, indices, indptr), shape=A.shape)


@njit(cache=True, inline="always")
def _row_product(indptr, indices, data, x, i):
    s = 0.0
    for k in range(indptr[i], indptr[i + 1]):
        s += data[k] * x[indices[k]]
    return s


@njit(cache=True, parallel=True)
def _csr_product(indptr, indices, data, x, out):
    for i in prange(indptr.size - 1):
        out[i] = _row_product(indptr, indices, data, x, i)


@njit(cache=True)
def _csr_product_serial(indptr, indices, data, x, out):
    for i in range(indptr.size - 1):
        out[i] = _row_product(indptr, indices, data, x, i)


def csr_product(A: sp.csr_matrix) -> spla.LinearOperator:
    """``A`` (CSR) as an operator whose product runs over its rows in parallel (scipy's is serial)."""
    indptr, indices, data = A.indptr, A.indices, A.data

    def matvec(x):
        out = np.empty(A.shape[0])
        _csr_product(indptr, indices, data, np.ascontiguousarray(np.ravel(x), float), out)
        return out

    return spla.LinearOperator(A.shape, matvec=matvec, dtype=float)


def symmetric_gauss_seidel(M: sp.csr_matrix) -> spla.LinearOperator:
    """The symmetric Gauss-Seidel preconditioner of ``M``: one forward and one backward sweep
    from zero, ``(D + U)^-1 D (D + L)^-1 r`` (symmetric positive definite for a symmetric positive
    definite ``M``, so a preconditioner of CG; Saad, Iterative Methods for Sparse Linear Systems,
    2003, sec 10.2)."""
    M = M.tocsr()

    def apply(r):
        r = np.ascontiguousarray(np.ravel(r), float)
        x = np.zeros_like(r)
        pyamg.relaxation.relaxation.gauss_seidel(M, x, r, iterations=1, sweep="symmetric")
        return x

    return spla.LinearOperator(M.shape, matvec=apply, dtype=float)


@njit(cache=True)
def _sgs_sweeps(indptr, indices, data, r, z):
    """``z`` = one forward then one backward Gauss-Seidel sweep on ``M z = r`` from ``z = 0``
    (pyamg's ``gauss_seidel(..., sweep="symmetric")``)."""
    n = r.size
    for i in range(n):
        z[i] = 0.0
    for rng in range(2):
        for q in range(n):
            i = q if rng == 0 else n - 1 - q
            s = r[i]
            d = 0.0
            for k in range(indptr[i], indptr[i + 1]):
                c = indices[k]
                if c == i:
                    d = data[k]
                else:
                    s -= data[k] * z[c]
            z[i] = s / d


@njit(cache=True)
def _cg_step(x, r, p, q, z, m_indptr, m_indices, m_data, rz):
    """One CG update after ``q = A p``: ``x``, ``r`` moved along ``p``, then ``z = M^-1 r``
    and ``p = z + beta p``; returns ``(r . z, |r|^2, alpha)`` (``alpha`` NaN on a breakdown)."""
    n = x.size
    pq = 0.0
    for i in range(n):
        pq += p[i] * q[i]
    if not pq > 0.0:
        return rz, 0.0, np.nan
    alpha = rz / pq
    rr = 0.0
    for i in range(n):
        x[i] += alpha * p[i]
        r[i] -= alpha * q[i]
        rr += r[i] * r[i]
    _sgs_sweeps(m_indptr, m_indices, m_data, r, z)
    rz_new = 0.0
    for i in range(n):
        rz_new += r[i] * z[i]
    beta = rz_new / rz if rz != 0.0 else 0.0
    for i in range(n):
        p[i] = z[i] + beta * p[i]
    return rz_new, rr, alpha


@njit(cache=True)
def _true_residual(a_indptr, a_indices, a_data, b, x, q, r):
    """``r = b - A x`` (``q`` work); returns ``|r|^2``."""
    _csr_product_serial(a_indptr, a_indices, a_data, x, q)
    rr = 0.0
    for i in range(b.size):
        r[i] = b[i] - q[i]
        rr += r[i] * r[i]
    return rr


@njit(cache=True)
def _first_direction(m_indptr, m_indices, m_data, r, z, p):
    """``z = M^-1 r``, ``p = z``; returns ``r . z``."""
    _sgs_sweeps(m_indptr, m_indices, m_data, r, z)
    rz = 0.0
    for i in range(r.size):
        p[i] = z[i]
        rz += r[i] * z[i]
    return rz


@njit(cache=True)
def _sgs_cg_serial(a_indptr, a_indices, a_data, m_indptr, m_indices, m_data, b, x, target, maxiter):
    """:func:`sgs_cg`'s iteration in one compiled loop (one thread); returns the iterations, -1
    on a breakdown or without convergence."""
    n = b.size
    r, q, z, p = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    if _true_residual(a_indptr, a_indices, a_data, b, x, q, r) <= target:
        return 0
    rz = _first_direction(m_indptr, m_indices, m_data, r, z, p)
    for it in range(1, maxiter + 1):
        _csr_product_serial(a_indptr, a_indices, a_data, p, q)
        rz, rr, alpha = _cg_step(x, r, p, q, z, m_indptr, m_indices, m_data, rz)
        if not np.isfinite(alpha):
            return -1
        if rr <= target:
            if _true_residual(a_indptr, a_indices, a_data, b, x, q, r) <= target:
                return it
            rz = _first_direction(m_indptr, m_indices, m_data, r, z, p)  # the recurrence drifted: restart
    return -1


#: Rows from which the products of :func:`sgs_cg` run in parallel (below, one thread: the
#: paper's droplet of 1,264 particles has 1,264 rows of about 100 entries).
PARALLEL_ROWS = 8000


def sgs_cg(A: sp.csr_matrix, M: sp.csr_matrix, b: np.ndarray, x0: np.ndarray | None, tol: float,
           maxiter: int) -> tuple[np.ndarray, int]:
    """Conjugate gradients on ``A x = b`` (``A`` symmetric positive definite, CSR) from ``x0``,
    preconditioned by one symmetric Gauss-Seidel sweep on ``M`` (:func:`symmetric_gauss_seidel`;
    Saad 2003, algorithm 9.1), until ``|r| <= tol |b|`` for the true residual ``r = b - A x``
    (the recurred residual is checked against it before stopping).  Returns ``x`` and the
    iterations, or NaNs if the iteration broke down or did not converge in ``maxiter``."""
    A, M = A.tocsr(), M.tocsr()
    n = A.shape[0]
    b = np.ascontiguousarray(b, float)
    x = np.zeros(n) if x0 is None else np.array(x0, float)
    r, q, z = np.empty(n), np.empty(n), np.empty(n)
    nb = float(np.sqrt(b @ b))
    if nb == 0.0:
        return np.zeros(n), 0
    target = (tol * nb) ** 2
    if n < PARALLEL_ROWS:
        it = _sgs_cg_serial(A.indptr, A.indices, A.data, M.indptr, M.indices, M.data, b, x, target, maxiter)
        return (x, it) if it >= 0 else (np.full(n, np.nan), maxiter)
    p = np.empty(n)
    _csr_product(A.indptr, A.indices, A.data, x, q)
    np.subtract(b, q, out=r)
    if r @ r <= target:
        return x, 0
    rz = _first_direction(M.indptr, M.indices, M.data, r, z, p)
    for it in range(1, maxiter + 1):
        _csr_product(A.indptr, A.indices, A.data, p, q)
        rz, rr, alpha = _cg_step(x, r, p, q, z, M.indptr, M.indices, M.data, rz)
        if not np.isfinite(alpha):
            break
        if rr <= target:
            _csr_product(A.indptr, A.indices, A.data, x, q)
            np.subtract(b, q, out=r)
            if r @ r <= target:
                return x, it
            rz = _first_direction(M.indptr, M.indices, M.data, r, z, p)  # the recurrence drifted: restart
    return np.full(n, np.nan), maxiter
