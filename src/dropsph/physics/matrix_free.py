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
def _exact_apply(q, mq, sm, sv, vol, indptr, j, grad, sgrad, g, vg, out):
    """``out = V D (G q)`` for 2-D or 3-D pairs, each sum split into a pass over the pairs and a
    per-particle term: ``(G q)_l = -(q_l sm_l + sum_j m_j q_j g_lj)`` with ``sm_l = sum_j m_j
    g_lj``, and ``(D u)_i = sum_l V_l u_l . g_il - u_i . sv_i`` with ``sv_i = sum_l V_l g_il``
    (``g_ij = grad_i W_ij``; ``q`` is ``p / rho^2``, ``mq = m q``).  So each pair costs one read of
    its neighbour's numbers and its gradient, which are single precision (``grad``, and
    ``sgrad`` with mirror ghosts' signs for the divergence): the passes are bound by the reads of
    the pairs."""
    n = indptr.size - 1
    three = grad.shape[1] == 3
    for l in prange(n):  # G q: eq 19's gradient (-grad q / rho), as pressure_acceleration
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        for k in range(indptr[l], indptr[l + 1]):
            c = mq[j[k]]
            s0 += c * grad[k, 0]
            s1 += c * grad[k, 1]
            if three:
                s2 += c * grad[k, 2]
        ql, vl = q[l], vol[l]
        g0 = -(ql * sm[l, 0] + s0)
        g1 = -(ql * sm[l, 1] + s1)
        g[l, 0], g[l, 1] = g0, g1
        vg[l, 0], vg[l, 1] = vl * g0, vl * g1
        if three:
            g2 = -(ql * sm[l, 2] + s2)
            g[l, 2], vg[l, 2] = g2, vl * g2
    for i in prange(n):  # V D (G q): the divergence, as divergence()
        acc = 0.0
        for k in range(indptr[i], indptr[i + 1]):
            l = j[k]
            t = vg[l, 0] * sgrad[k, 0] + vg[l, 1] * sgrad[k, 1]
            if three:
                t += vg[l, 2] * sgrad[k, 2]
            acc += t
        own = g[i, 0] * sv[i, 0] + g[i, 1] * sv[i, 1]
        if three:
            own += g[i, 2] * sv[i, 2]
        out[i] = vol[i] * (acc - own)


@njit(cache=True, parallel=True)
def _exact_diagonal(vol, m, irho2, indptr, j, xij, r, dwdr, free, out, grad_out, sm, sv):
    """The diagonal of :meth:`ExactOperator.diagonal` in one pass over each particle's pairs,
    from the gradients ``x_ij dW/dr / r`` (as :meth:`~dropsph.neighbours.PairList.gradients`),
    which it also writes to ``grad_out`` in that array's precision; with those written gradients
    the sums ``sm[i] = sum_j m_j grad_i W_ij`` and ``sv[i] = sum_j V_j grad_i W_ij`` (N, dim) of
    :func:`_exact_apply`."""
    n = indptr.size - 1
    dim = xij.shape[1]
    three = dim == 3
    for i in prange(n):
        s1 = 0.0
        v0 = v1 = v2 = m0 = m1 = m2 = 0.0
        for a in range(dim):
            sm[i, a] = 0.0
            sv[i, a] = 0.0
        for k in range(indptr[i], indptr[i + 1]):
            jj = j[k]
            f = dwdr[k] / r[k] if r[k] > 0 else 0.0
            g0 = xij[k, 0] * f
            g1 = xij[k, 1] * f
            g2 = xij[k, 2] * f if three else 0.0
            grad_out[k, 0] = g0
            grad_out[k, 1] = g1
            if three:
                grad_out[k, 2] = g2
            for a in range(dim):
                sm[i, a] += m[jj] * grad_out[k, a]
                sv[i, a] += vol[jj] * grad_out[k, a]
            s1 += vol[jj] * einsum_dot(g0, g1, g2, g0, g1, g2, three)
            v0 += vol[jj] * g0
            v1 += vol[jj] * g1
            v2 += vol[jj] * g2
            m0 += m[jj] * g0
            m1 += m[jj] * g1
            m2 += m[jj] * g2
        if free[i]:
            out[i] = 1.0
        else:
            out[i] = vol[i] * irho2[i] * (m[i] * s1 + einsum_dot(v0, v1, v2, m0, m1, m2, three))


class ExactOperator:
    """The symmetric exact PPE ``A = V D G`` of :func:`~dropsph.physics.exact_operator.exact_projection_matrix`
    as a product ``A q`` of two passes over the pairs (eq 19's gradient, then the divergence)
    instead of its matrix: free-surface rows are the identity and their columns drop out (``q = 0``
    there).  The product takes the pairs' kernel gradients in single precision (half the bytes
    of a pass; ``A`` stays symmetric, since a rounded ``g_ji`` is still ``-g_ij``): it equals the
    assembled matrix's product to about 2e-8 relative, far below the solve's tolerance (tests);
    :meth:`diagonal` is that of the double-precision matrix."""

    #: precision of the pairs' gradients in the product (float64: the matrix's product to round-off)
    gradient_dtype = np.float32

    def __init__(self, vol, m, rho, pairs: PairList, free: np.ndarray):
        self.vol, self.m = np.asarray(vol, float), np.asarray(m, float)
        self.irho2 = 1.0 / np.asarray(rho, float) ** 2
        self.pairs, self.free = pairs, np.asarray(free, bool)
        self.shape = (pairs.n, pairs.n)
        self._j = pairs.j.astype(np.int32) if pairs.n < np.iinfo(np.int32).max else pairs.j
        self._diagonal = np.empty(pairs.n)
        self._grad = np.empty((pairs.j.size, pairs.dim), self.gradient_dtype)
        dim = pairs.dim
        self._sm, self._sv = np.empty((pairs.n, dim)), np.empty((pairs.n, dim))
        _exact_diagonal(self.vol, self.m, self.irho2, pairs.indptr, pairs.j, pairs.xij, pairs.r, pairs.dwdr, self.free,
                        self._diagonal, self._grad, self._sm, self._sv)
        self._sgrad = np.ascontiguousarray(self._grad * pairs.sign, dtype=self.gradient_dtype) if pairs.mirrored else self._grad
        self._g, self._vg = np.empty((pairs.n, dim)), np.empty((pairs.n, dim))

    def matvec(self, x) -> np.ndarray:
        x = np.asarray(x, float).reshape(-1)
        q = np.where(self.free, 0.0, x) * self.irho2
        out = np.empty(self.shape[0])
        _exact_apply(q, self.m * q, self._sm, self._sv, self.vol, self.pairs.indptr, self._j, self._grad, self._sgrad,
                     self._g, self._vg, out)
        return np.where(self.free, x, out)

    def diagonal(self) -> np.ndarray:
        """``A_ii`` from each particle's own pairs, ``V_i/rho_i^2 (m_i sum_j V_j |g_ij|^2 +
        (sum_j V_j g_ij) . (sum_j m_j g_ij))`` with ``g_ij = grad_i W_ij`` (exact without mirror
        ghosts; a preconditioner in any case); 1 on free-surface rows; one compiled pass
        (:func:`_exact_diagonal`), with the double-precision gradients."""
        return self._diagonal.copy()
