"""Direct solve of a symmetric positive definite sparse system as a band: the rows renumbered by
reverse Cuthill-McKee, the band's Cholesky factor by LAPACK (``dpbtrf``/``dpbtrs`` through
:func:`scipy.linalg.cholesky_banded`).

The exact PPE of a 2-D droplet (:mod:`dropsph.physics.exact_operator`) couples each particle to
the particles within twice the kernel's support, so reverse Cuthill-McKee numbers a droplet of
``n`` particles with a bandwidth of about ``sqrt(n)`` times that stencil's width, and the band's
factor costs ``n * bandwidth**2`` operations in dense, blocked loops.  At the paper's size (1,264
particles, bandwidth about 240) that is 3-5 ms against SuperLU's 17-20 ms for the same system
with its best ordering (minimum degree on ``A + A^T``, symmetric mode): the sparse factor has
fewer non-zeros (380,000 against 300,000 in the band) but spends its time in small supernodes.
It is 3-8 times faster than SuperLU from 500 to 16,000 particles in 2-D and in 3-D
(benchmarks/README.md); its cost grows as ``n**2`` in 2-D, where above about 4,000 particles
the iterative solve to the projection's tolerance is faster
(:class:`~dropsph.physics.projection.PressureSolver`).

George & Liu, Computer Solution of Large Sparse Positive Definite Systems (1981), ch. 4
(envelope and band orderings); Anderson et al., LAPACK Users' Guide (1999), band Cholesky.
"""

from __future__ import annotations

import numba
import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
from scipy.sparse.csgraph import reverse_cuthill_mckee


@numba.njit(cache=True)
def _bandwidth(indptr, indices, rank):
    width = 0
    for i in range(len(indptr) - 1):
        for k in range(indptr[i], indptr[i + 1]):
            d = rank[indices[k]] - rank[i]
            if d > width:
                width = d
    return width


@numba.njit(cache=True)
def _upper_band(indptr, indices, data, rank, width):
    """The upper triangle of ``A`` renumbered by ``rank`` in LAPACK's upper band storage,
    ``ab[width + i - j, j] = A[i, j]`` for ``i <= j``, as the transpose of a C array (so the
    returned array is Fortran-ordered and LAPACK takes it without a copy)."""
    n = len(indptr) - 1
    abt = np.zeros((n, width + 1))
    for i in range(n):
        ri = rank[i]
        for k in range(indptr[i], indptr[i + 1]):
            rj = rank[indices[k]]
            if rj >= ri:
                abt[rj, width + ri - rj] = data[k]
    return abt.T


def band_ordering(A: sp.csr_matrix) -> tuple[np.ndarray, np.ndarray, int]:
    """Reverse Cuthill-McKee order of the structurally symmetric ``A``: ``(order, rank, width)``
    with ``order[rank[i]] == i`` and ``width`` the largest ``rank[j] - rank[i]`` of a stored
    entry."""
    order = reverse_cuthill_mckee(A, symmetric_mode=True)
    rank = np.empty(A.shape[0], np.int64)
    rank[order] = np.arange(A.shape[0])
    return order, rank, int(_bandwidth(A.indptr, A.indices, rank))


def banded_cholesky_solve(A: sp.csr_matrix, b: np.ndarray, max_entries: int | None = None) -> np.ndarray | None:
    """``A x = b`` for a symmetric positive definite sparse ``A`` (only its upper triangle is
    read; its pattern must be symmetric), through the Cholesky factor of its band in reverse
    Cuthill-McKee order.  None if ``A`` is not positive definite (LAPACK's factor fails) or its
    band would hold more than ``max_entries`` numbers, ``(width + 1) * n``; the caller then takes
    another solver."""
    A = sp.csr_matrix(A)
    n = A.shape[0]
    if n == 0:
        return np.zeros(0)
    order, rank, width = band_ordering(A)
    if max_entries is not None and (width + 1) * n > max_entries:
        return None
    ab = _upper_band(A.indptr, A.indices, np.asarray(A.data, float), rank, width)
    try:
        factor = sla.cholesky_banded(ab, lower=False, overwrite_ab=True, check_finite=False)
    except np.linalg.LinAlgError:
        return None
    y = sla.cho_solve_banded((factor, False), np.asarray(b, float)[order], check_finite=False)
    x = np.empty(n)
    x[order] = y
    return x
