"""Momentum terms of the moving particles: the pressure gradient of eq 19 and the viscous term
of eq 20, as accelerations.

    a_p,i = -sum_j m_j (p_i / rho_i^2 + p_j / rho_j^2) grad_i W_ij                          (eq 19)
    a_v,i = sum_j 4 m_j (mu_i + mu_j) r_ij . grad_i W_ij / ((rho_i + rho_j)^2 (r_ij^2 + eta^2)) v_ij  (eq 20)

(Morris et al. 1997 for the viscous form, paper ref [12]).  Both are symmetric in the pair, so
they conserve momentum.  Units: p Pa, m kg (per unit depth in 2-D), rho kg m^-dim, mu Pa s,
v m/s, accelerations m s^-2.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from ..neighbours import PairList


@njit(cache=True, parallel=True)
def _pressure_acc(p, m, rho, indptr, j, xij, r, dwdr, out):
    n = indptr.size - 1
    dim = xij.shape[1]
    for i in prange(n):
        for a in range(dim):
            out[i, a] = 0.0
        pi_ = p[i] / (rho[i] * rho[i])
        for k in range(indptr[i], indptr[i + 1]):
            if r[k] <= 0.0:
                continue
            jj = j[k]
            c = -m[jj] * (pi_ + p[jj] / (rho[jj] * rho[jj])) * dwdr[k] / r[k]
            for a in range(dim):
                out[i, a] += c * xij[k, a]


def pressure_acceleration(p, m, rho, pairs: PairList) -> np.ndarray:
    """``-grad p / rho`` of eq 19 (N, dim) [m s^-2]: ``-sum_j m_j (p_i/rho_i^2 + p_j/rho_j^2) grad_i W_ij``."""
    out = np.zeros((pairs.n, pairs.dim))
    _pressure_acc(np.asarray(p, float), np.asarray(m, float), np.asarray(rho, float), pairs.indptr, pairs.j,
                  pairs.xij, pairs.r, pairs.dwdr, out)
    return out


@njit(cache=True, parallel=True)
def _viscous_acc(v, m, rho, mu, indptr, j, sign, xij, r, dwdr, eta2, out):
    n = indptr.size - 1
    dim = xij.shape[1]
    for i in prange(n):
        for a in range(dim):
            out[i, a] = 0.0
        for k in range(indptr[i], indptr[i + 1]):
            if r[k] <= 0.0:
                continue
            jj = j[k]
            rs = rho[i] + rho[jj]
            # x_ij . grad_i W = r dW/dr
            c = 4.0 * m[jj] * (mu[i] + mu[jj]) * r[k] * dwdr[k] / (rs * rs * (r[k] * r[k] + eta2))
            for a in range(dim):
                out[i, a] += c * (v[i, a] - v[jj, a] * sign[k, a])


def viscous_acceleration(v, m, rho, mu, pairs: PairList, eta: float) -> np.ndarray:
    """Viscous term of eq 20 (Morris et al. 1997 form, paper ref [12]) (N, dim) [m s^-2];
    ``mu`` Pa s, ``eta`` m (``0.1 h`` usual)."""
    out = np.zeros((pairs.n, pairs.dim))
    _viscous_acc(np.asarray(v, float), np.asarray(m, float), np.asarray(rho, float),
                 np.broadcast_to(np.asarray(mu, float), (pairs.n,)).copy(), pairs.indptr, pairs.j, pairs.sign,
                 pairs.xij, pairs.r, pairs.dwdr, float(eta) ** 2, out)
    return out


def without_net_torque(a, x, m, groups) -> np.ndarray:
    """``a`` (N, dim) [m s^-2] less, on each connected body (``groups``: ``(count, label)`` as from
    :func:`~dropsph.neighbours.connected_groups`), the rigid rotation ``alpha x (x - X)`` about its
    centre of mass ``X`` that carries its net torque: ``I alpha = sum m (x - X) x a``.  Used on the
    projection's pressure acceleration, which is central about the predicted positions ``x*`` but
    moves the particles from ``x^n``: its torque about ``x^n``, ``-dt sum m v* x a_p``, spun a
    pair-force sphere at rest up from round-off (docs/method.md).  A rigid rotation has no SPH
    divergence (``(omega x x_ij) . grad W_ij = 0``), so the projection stays divergence-free, and
    no net force.  ``x`` m, ``m`` kg."""
    a = np.array(a, float)
    count, body = groups
    dim = x.shape[1]
    mass = np.bincount(body, weights=m, minlength=count)
    centre = np.stack([np.bincount(body, weights=m * x[:, k], minlength=count) for k in range(dim)], axis=1)
    r = x - (centre / np.where(mass > 0, mass, 1.0)[:, None])[body]
    r2 = np.einsum("na,na->n", r, r)
    if dim == 2:
        torque = np.bincount(body, weights=m * (r[:, 0] * a[:, 1] - r[:, 1] * a[:, 0]), minlength=count)
        inertia = np.bincount(body, weights=m * r2, minlength=count)
        alpha = np.divide(torque, inertia, out=np.zeros(count), where=inertia > 0)[body]
        return a - alpha[:, None] * np.stack([-r[:, 1], r[:, 0]], axis=1)
    torque = np.stack([np.bincount(body, weights=m * t, minlength=count) for t in np.cross(r, a).T], axis=1)
    inertia = np.zeros((count, 3, 3))
    for p in range(3):
        for q in range(3):
            inertia[:, p, q] = np.bincount(body, weights=m * ((r2 if p == q else 0.0) - r[:, p] * r[:, q]), minlength=count)
    scale = np.trace(inertia, axis1=1, axis2=2) / 3.0
    ok = np.linalg.det(inertia) > (1e-9 * scale) ** 3
    alpha = np.zeros((count, 3))
    if np.any(ok):
        alpha[ok] = np.linalg.solve(inertia[ok], torque[ok][:, :, None])[:, :, 0]
    return a - np.cross(alpha[body], r)
