"""The exact PPE operator ``A = V D G``: the product of the SPH divergence and eq 19's gradient
(the exact projection of Cummins & Rudman 1999, paper eq 19), as sparse matrices
(:func:`exact_projection_matrix`), assembled in one pass over the pairs
(:func:`exact_projection_operator`), or applied without its matrix
(:class:`~dropsph.physics.matrix_free.ExactOperator`, re-exported here).  In 3-D the matrix has about
430 non-zeros per row and assembling it costs as much as 65-110 products with it.  Units as in
:mod:`dropsph.physics.projection`.
"""

from __future__ import annotations

import numba
import numpy as np
import scipy.sparse as sp
from numba import njit, prange

from ..neighbours import PairList
from .matrix_free import ExactOperator  # noqa: F401  (the matrix-free product, re-exported)


def divergence_matrix(vol, pairs: PairList) -> sp.csr_matrix:
    """Sparse ``D`` (N, N*dim) with ``(D v.ravel())_i = div v_i`` of :func:`divergence`."""
    n, dim = pairs.n, pairs.dim
    grad = pairs.gradients()
    vj = vol[pairs.j][:, None] * grad
    rows = np.repeat(pairs.i, dim)
    cols_j = (pairs.j[:, None] * dim + np.arange(dim)).ravel()
    cols_i = (pairs.i[:, None] * dim + np.arange(dim)).ravel()
    data = np.concatenate([(vj * pairs.sign).ravel(), -vj.ravel()])
    return sp.csr_matrix((data, (np.concatenate([rows, rows]), np.concatenate([cols_j, cols_i]))), shape=(n, n * dim))


def gradient_matrix(m, rho, pairs: PairList) -> sp.csr_matrix:
    """Sparse ``G`` (N*dim, N) with ``(G p).reshape(N, dim)`` equal to :func:`~dropsph.physics.momentum.pressure_acceleration`."""
    n, dim = pairs.n, pairs.dim
    grad = pairs.gradients()
    mj = m[pairs.j][:, None]
    rows = (pairs.i[:, None] * dim + np.arange(dim)).ravel()
    data_j = (-mj / rho[pairs.j][:, None] ** 2 * grad).ravel()
    data_i = (-mj / rho[pairs.i][:, None] ** 2 * grad).ravel()
    cols_j = np.repeat(pairs.j, dim)
    cols_i = np.repeat(pairs.i, dim)
    return sp.csr_matrix((np.concatenate([data_j, data_i]), (np.concatenate([rows, rows]), np.concatenate([cols_j, cols_i]))),
                         shape=(n * dim, n))


@njit(cache=True, inline="always")
def _add_entry(col, value, row, mark, acc, cols_out, start, count, fill):
    """Add ``value`` to column ``col`` of the row being built; returns the row's new length."""
    if mark[col] != row:
        mark[col] = row
        acc[col] = 0.0
        if fill:
            cols_out[start + count] = col
        count += 1
    acc[col] += value
    return count


@njit(cache=True, inline="always")
def _vdg_row(i, marker, vol, m, irho2, indptr, j, sign, grad, free, renormal, renormalised, cols_out, vals_out, start, fill,
             acc, mark, cD, w, wl):
    """Row ``i`` of ``A = V D G`` (see :func:`_vdg_rows`): its length; with ``fill`` its columns
    (ascending) and values written from ``start``.  ``marker``: a value of ``mark`` that no other
    pass over a row has used."""
    dim = grad.shape[1]
    count = 0
    if free[i]:
        if fill:
            cols_out[start] = i
            vals_out[start] = 1.0
        return 1
    # D row i: V_l grad sign on column (l, a); -sum_k V_l grad on (i, a), taken last
    for a in range(dim):
        cD[a] = 0.0
    for k in range(indptr[i], indptr[i + 1] + 1):
        if k < indptr[i + 1]:
            l = j[k]
            for a in range(dim):
                w[a] = vol[l] * grad[k, a] * sign[k, a]
                cD[a] -= vol[l] * grad[k, a]
        else:
            l = i
            for a in range(dim):
                w[a] = cD[a]
        if renormalised and free[l]:
            # D's coefficients of v_l times L_l: (L_l^T w) . g
            for a in range(dim):
                wl[a] = 0.0
                for b in range(dim):
                    wl[a] += renormal[l, b, a] * w[b]
            for a in range(dim):
                w[a] = wl[a]
        # times G rows (l, a): -m_c/rho_c^2 grad on column c, -m_c/rho_l^2 grad on column l
        self_sum = 0.0
        for k2 in range(indptr[l], indptr[l + 1]):
            c = j[k2]
            dot = 0.0
            for a in range(dim):
                dot += w[a] * grad[k2, a]
            if dot == 0.0:
                continue
            dot *= -vol[i] * m[c]
            self_sum += dot
            if not free[c]:
                count = _add_entry(c, dot * irho2[c], marker, mark, acc, cols_out, start, count, fill)
        if self_sum != 0.0 and not free[l]:
            count = _add_entry(l, self_sum * irho2[l], marker, mark, acc, cols_out, start, count, fill)
    if fill:
        # columns in ascending order (the CSR's sorted form), then their values
        cols_out[start:start + count] = np.sort(cols_out[start:start + count])
        for q in range(start, start + count):
            vals_out[q] = acc[cols_out[q]]
    return count


@njit(cache=True)
def _row_work(n, dim):
    """Work arrays of :func:`_vdg_row` for one block of rows."""
    return np.zeros(n), np.full(n, -1, np.int64), np.empty(dim), np.empty(dim), np.empty(dim)


@njit(cache=True, parallel=True)
def _vdg_rows(vol, m, irho2, indptr, j, sign, grad, free, renormal, renormalised, cols_out, vals_out, row_ptr, counts, fill,
              chunks):
    """Rows of ``A = V D G`` straight from the pairs (the product of :func:`divergence_matrix`
    and :func:`gradient_matrix` without forming them), in ``chunks`` parallel blocks of rows;
    with ``renormalised`` the free-surface rows of ``G`` are multiplied by ``renormal[l]``.
    Without ``fill`` only the row lengths are written to ``counts[i + 1]``; with it, row ``i`` is
    written from ``row_ptr[i]``."""
    n = indptr.size - 1
    for chunk in prange(chunks):
        acc, mark, cD, w, wl = _row_work(n, grad.shape[1])
        for i in range(chunk * n // chunks, (chunk + 1) * n // chunks):
            counts[i + 1] = _vdg_row(i, i, vol, m, irho2, indptr, j, sign, grad, free, renormal, renormalised, cols_out,
                                     vals_out, row_ptr[i] if fill else 0, fill, acc, mark, cD, w, wl)


@njit(cache=True, parallel=True)
def _vdg_rows_once(vol, m, irho2, indptr, j, sign, grad, free, renormal, renormalised, cols_out, vals_out, starts, counts,
                   bounds, capacity, overflow):
    """The rows of :func:`_vdg_rows` in one pass: block ``b`` of rows writes them one after the
    other into ``cols_out``/``vals_out`` from ``capacity[b]`` up to ``capacity[b + 1]``, row ``i``
    from ``starts[i]``, ``counts[i + 1]`` its length.  A row whose bound ``bounds[i]`` (its
    neighbours' pairs) does not fit in what is left is counted first; a row that does not fit
    sets ``overflow[b]`` and ends the block."""
    n = indptr.size - 1
    chunks = capacity.size - 1
    for chunk in prange(chunks):
        acc, mark, cD, w, wl = _row_work(n, grad.shape[1])
        pos, end = capacity[chunk], capacity[chunk + 1]
        for i in range(chunk * n // chunks, (chunk + 1) * n // chunks):
            if pos + bounds[i] > end:
                need = _vdg_row(i, 2 * i, vol, m, irho2, indptr, j, sign, grad, free, renormal, renormalised, cols_out,
                                vals_out, 0, False, acc, mark, cD, w, wl)
                if pos + need > end:
                    overflow[chunk] = True
                    break
            starts[i] = pos
            counts[i + 1] = _vdg_row(i, 2 * i + 1, vol, m, irho2, indptr, j, sign, grad, free, renormal, renormalised,
                                     cols_out, vals_out, pos, True, acc, mark, cD, w, wl)
            pos += counts[i + 1]


@njit(cache=True, parallel=True)
def _gather_rows(starts, counts, row_ptr, cols_in, vals_in, cols_out, vals_out):
    for i in prange(starts.size):
        a, b = starts[i], row_ptr[i]
        for q in range(counts[i + 1]):
            cols_out[b + q] = cols_in[a + q]
            vals_out[b + q] = vals_in[a + q]


#: Room per row for the one-pass assembly, in units of the row's pairs plus one (the rows of the
#: exact PPE have 3.0-3.9 times that in 2-D); rows beyond it are counted first.
ROW_ROOM = {2: 4.5, 3: 6.0}


def _index_type(size: int):
    return np.int32 if size < np.iinfo(np.int32).max else np.int64


def exact_projection_operator(vol, m, rho, pairs: PairList, free: np.ndarray, renormal=None) -> sp.csr_matrix:
    """The matrix ``A`` of :func:`exact_projection_matrix` assembled in one numba pass over the
    pairs instead of two sparse products (equal to round-off; tests), for the time loop: each
    block of rows writes its rows into room set aside for it (:data:`ROW_ROOM`), and the rows are
    gathered into place; a block that overflows makes it two passes (the lengths, then the rows),
    the same matrix to the bit (tests).  The paper's droplet: 5.5 against 7.5 ms a step."""
    n = pairs.n
    grad = pairs.gradients()
    free = np.asarray(free, np.bool_)
    lmat = np.zeros((1, pairs.dim, pairs.dim)) if renormal is None else np.ascontiguousarray(renormal, float)
    args = (np.asarray(vol, float), np.asarray(m, float), 1.0 / np.asarray(rho, float) ** 2, pairs.indptr, pairs.j,
            pairs.sign, np.ascontiguousarray(grad), free, lmat, renormal is not None)
    chunks = max(1, min(numba.get_num_threads() * 4, n))
    counts = np.zeros(n + 1, np.int64)
    # one pass into blocks with room for each row (ROW_ROOM), gathered into place; the two
    # passes (lengths, then rows) where a block overflows.  The same rows either way.
    deg = np.diff(pairs.indptr)
    bounds = (np.bincount(pairs.i, weights=deg[pairs.j] + 1, minlength=n) + 0.5).astype(np.int64) + deg + 1
    room = np.ceil(ROW_ROOM.get(pairs.dim, 6.0) * (deg + 1)).astype(np.int64)
    edges = np.array([c * n // chunks for c in range(chunks)], np.int64)
    capacity = np.r_[0, np.cumsum(np.add.reduceat(room, edges))].astype(np.int64)
    buffer_cols, buffer_vals = np.empty(capacity[-1], _index_type(capacity[-1])), np.empty(capacity[-1])
    starts, overflow = np.zeros(n, np.int64), np.zeros(chunks, np.bool_)
    _vdg_rows_once(*args, buffer_cols, buffer_vals, starts, counts, bounds, capacity, overflow)
    one_pass = not overflow.any()
    if not one_pass:
        del buffer_cols, buffer_vals
        counts[:] = 0
        _vdg_rows(*args, np.zeros(1, np.int32), np.zeros(1), counts, counts, False, chunks)
    # 32-bit indices where they fit (scipy's and SuperLU's own; a third less to read per product)
    row_ptr = np.cumsum(counts)
    row_ptr = row_ptr.astype(_index_type(row_ptr[-1]))
    cols, vals = np.empty(row_ptr[-1], row_ptr.dtype), np.empty(row_ptr[-1])
    if one_pass:
        _gather_rows(starts, counts, row_ptr, buffer_cols, buffer_vals, cols, vals)
    else:
        _vdg_rows(*args, cols, vals, row_ptr, np.zeros(n + 1, np.int64), True, chunks)
    A = sp.csr_matrix((vals, cols, row_ptr), shape=(n, n))
    A.has_sorted_indices = True  # the rows were written sorted
    return A


def exact_projection_matrix(vol, m, rho, pairs: PairList, free: np.ndarray, renormal=None):
    """``A = V D G`` (N, N) and ``D``, ``G``: solving ``A p = -V D v*/dt`` makes the corrected
    velocity divergence-free (in the sense of :func:`divergence`) on every particle that is not
    on the free surface.  For equal densities ``rho G`` is the ``V``-adjoint of ``D`` (eq 19's
    symmetric form; ``G p = -grad p / rho``), so ``A = rho G^T V G`` is symmetric positive semi-definite; free-surface rows and columns
    become the identity (``p = 0`` there).  ``renormal`` (:func:`free_surface_renormalisation`):
    the free-surface rows of ``G`` multiplied by it; ``A`` stays symmetric to round-off (each
    ``L_i`` inverts a symmetric matrix), but the iterative solvers stall on it, so the step solves
    it as a general system, directly up to ``PressureSolver.direct_limit`` unknowns."""
    D = divergence_matrix(vol, pairs)
    G = gradient_matrix(m, rho, pairs)
    if renormal is not None:
        G = (sp.block_diag(list(np.asarray(renormal, float)), format="csr") @ G).tocsr()
    A = (sp.diags(vol) @ D @ G).tocsr()
    keep = sp.diags((~free).astype(float))
    A = (keep @ A @ keep + sp.diags(free.astype(float))).tocsr()
    A.eliminate_zeros()
    return A, D, G
