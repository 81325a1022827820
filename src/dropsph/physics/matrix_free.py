"""The exact PPE operator ``A = V D G`` (:mod:`dropsph.physics.exact_operator`, paper eq 19;
Cummins & Rudman 1999) applied without its matrix: :class:`ExactOperator`, two passes over the
pairs per product, the pressure solve's matrix-free path
(:meth:`~dropsph.physics.projection.PressureSolver.solve_operator`).  Units as in
:mod:`dropsph.physics.projection`.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from ..neighbours import PairList
from ..pair_kernels import einsum_dot


@njit(cache=True, parallel=True)
def _exact_apply(qm, indptr, j, sign, mirrored, grad, g, out):
    """``out = V D (G q)`` for 2-D or 3-D pairs.  Per particle ``qm`` (N, 2) holds ``q / rho^2``
    and the mass, and ``g`` (N, dim + 1) takes ``G q`` beside the volume in its last column, so
    that each neighbour's numbers are one read (the passes are bound by the reads of the pairs
    and of their neighbours' numbers).  Scalar accumulators; mirror signs only where the pair
    list has mirror ghosts."""
    n = indptr.size - 1
    three = grad.shape[1] == 3
    last = grad.shape[1]
    for l in prange(n):  # G q: eq 19's gradient (-grad q / rho), as pressure_acceleration
        ql = qm[l, 0]
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        for k in range(indptr[l], indptr[l + 1]):
            jj = j[k]
            c = -qm[jj, 1] * (ql + qm[jj, 0])
            s0 += c * grad[k, 0]
            s1 += c * grad[k, 1]
            if three:
                s2 += c * grad[k, 2]
        g[l, 0] = s0
        g[l, 1] = s1
        if three:
            g[l, 2] = s2
    for i in prange(n):  # V D (G q): the divergence, as divergence()
        g0 = g[i, 0]
        g1 = g[i, 1]
        g2 = g[i, 2] if three else 0.0
        acc = 0.0
        for k in range(indptr[i], indptr[i + 1]):
            l = j[k]
            if mirrored:
                t = (g[l, 0] * sign[k, 0] - g0) * grad[k, 0] + (g[l, 1] * sign[k, 1] - g1) * grad[k, 1]
                if three:
                    t += (g[l, 2] * sign[k, 2] - g2) * grad[k, 2]
            else:
                t = (g[l, 0] - g0) * grad[k, 0] + (g[l, 1] - g1) * grad[k, 1]
                if three:
                    t += (g[l, 2] - g2) * grad[k, 2]
            acc += g[l, last] * t
        out[i] = g[i, last] * acc


@njit(cache=True, parallel=True)
def _exact_diagonal(vol, m, irho2, indptr, j, grad, free, out):
    """The diagonal of :meth:`ExactOperator.diagonal` in one pass over each particle's pairs."""
    n = indptr.size - 1
    three = grad.shape[1] == 3
    for i in prange(n):
        if free[i]:
            out[i] = 1.0
            continue
        s1 = 0.0
        v0 = v1 = v2 = m0 = m1 = m2 = 0.0
        for k in range(indptr[i], indptr[i + 1]):
            jj = j[k]
            g0 = grad[k, 0]
            g1 = grad[k, 1]
            g2 = grad[k, 2] if three else 0.0
            s1 += vol[jj] * einsum_dot(g0, g1, g2, g0, g1, g2, three)
            v0 += vol[jj] * g0
            v1 += vol[jj] * g1
            v2 += vol[jj] * g2
            m0 += m[jj] * g0
            m1 += m[jj] * g1
            m2 += m[jj] * g2
        out[i] = vol[i] * irho2[i] * (m[i] * s1 + einsum_dot(v0, v1, v2, m0, m1, m2, three))


class ExactOperator:
    """The symmetric exact PPE ``A = V D G`` of :func:`~dropsph.physics.exact_operator.exact_projection_matrix`
    as a product ``A q`` of two passes over the pairs (eq 19's gradient, then the divergence)
    instead of its matrix: free-surface rows are the identity and their columns drop out (``q = 0``
    there).  Equal to the assembled matrix's product to round-off (tests)."""

    def __init__(self, vol, m, rho, pairs: PairList, free: np.ndarray):
        self.vol, self.m = np.asarray(vol, float), np.asarray(m, float)
        self.irho2 = 1.0 / np.asarray(rho, float) ** 2
        self.pairs, self.free = pairs, np.asarray(free, bool)
        self.grad = np.ascontiguousarray(pairs.gradients())
        self.sign, self.mirrored = pairs.sign, pairs.mirrored
        self.shape = (pairs.n, pairs.n)
        self._j = pairs.j.astype(np.int32) if pairs.n < np.iinfo(np.int32).max else pairs.j
        self._qm = np.empty((pairs.n, 2))
        self._qm[:, 1] = self.m
        self._g = np.empty((pairs.n, pairs.dim + 1))
        self._g[:, -1] = self.vol

    def matvec(self, x) -> np.ndarray:
        x = np.asarray(x, float).reshape(-1)
        q = np.where(self.free, 0.0, x)
        out = np.empty(self.shape[0])
        self._qm[:, 0] = q * self.irho2
        _exact_apply(self._qm, self.pairs.indptr, self._j, self.sign, self.mirrored, self.grad, self._g, out)
        return np.where(self.free, x, out)

    def diagonal(self) -> np.ndarray:
        """``A_ii`` from each particle's own pairs, ``V_i/rho_i^2 (m_i sum_j V_j |g_ij|^2 +
        (sum_j V_j g_ij) . (sum_j m_j g_ij))`` with ``g_ij = grad_i W_ij`` (exact without mirror
        ghosts; a preconditioner in any case); 1 on free-surface rows; one compiled pass
        (:func:`_exact_diagonal`)."""
        out = np.empty(self.shape[0])
        _exact_diagonal(self.vol, self.m, self.irho2, self.pairs.indptr, self.pairs.j, self.grad, self.free, out)
        return out
