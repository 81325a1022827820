"""SPH sums over a :class:`~dropsph.neighbours.PairList` (paper eq 4-7, 9, 11, 13).

All functions take per-particle arrays of length N (the real particles) and return arrays
of the same length; neighbour values are read from each pair's source particle, so mirror
and periodic ghosts are included automatically.  Volumes are ``V = m / rho`` [m^dim].
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import scipy.sparse as sp
from numba import njit, prange

from .kernels import _w
from .neighbours import PairList


@njit(cache=True, parallel=True)
def _density(m, indptr, j, w, w0):
    n = indptr.size - 1
    out = np.empty(n)
    for i in prange(n):
        s = m[i] * w0
        for k in range(indptr[i], indptr[i + 1]):
            s += m[j[k]] * w[k]
        out[i] = s
    return out


@njit(cache=True, parallel=True)
def _kernel_sum(f, indptr, j, w):
    n = indptr.size - 1
    out = np.empty(n)
    for i in prange(n):
        s = 0.0
        for k in range(indptr[i], indptr[i + 1]):
            s += f[j[k]] * w[k]
        out[i] = s
    return out


def kernel_sum(f: np.ndarray, pairs: PairList) -> np.ndarray:
    """``sum_j f_j W_ij`` over the neighbours ``j != i`` (no self term); [f] m^-dim."""
    return _kernel_sum(np.asarray(f, float), pairs.indptr, pairs.j, pairs.w)


def density_summation(m: np.ndarray, pairs: PairList) -> np.ndarray:
    """Density by summation, eq 9: ``rho_i = sum_j m_j W_ij`` (self term included); kg m^-dim."""
    w0 = _w(0.0, pairs.h, pairs.dim)
    return _density(np.asarray(m, float), pairs.indptr, pairs.j, pairs.w, w0)


@njit(cache=True, parallel=True)
def _gradient(f, vol, indptr, j, xij, r, dwdr, difference):
    n = indptr.size - 1
    dim = xij.shape[1]
    out = np.zeros((n, dim))
    for i in prange(n):
        for k in range(indptr[i], indptr[i + 1]):
            if r[k] <= 0.0:
                continue
            fj = f[j[k]] - f[i] if difference else f[j[k]]
            c = vol[j[k]] * fj * dwdr[k] / r[k]
            for a in range(dim):
                out[i, a] += c * xij[k, a]
    return out


@njit(cache=True, parallel=True)
def _correction_matrices(vol, indptr, j, xij, r, dwdr):
    n = indptr.size - 1
    dim = xij.shape[1]
    out = np.zeros((n, dim, dim))
    for i in prange(n):
        a_mat = np.zeros((dim, dim))
        for k in range(indptr[i], indptr[i + 1]):
            if r[k] <= 0.0:
                continue
            c = vol[j[k]] * dwdr[k] / r[k]
            for a in range(dim):
                for b in range(dim):
                    # sum_j V_j (x_j - x_i)_a (grad_i W_ij)_b
                    a_mat[a, b] -= c * xij[k, a] * xij[k, b]
        if abs(np.linalg.det(a_mat)) > 1e-12 * max(1.0, np.abs(a_mat).max() ** dim):
            out[i] = np.linalg.inv(a_mat)
        else:
            for a in range(dim):
                out[i, a, a] = 1.0
    return out


def gradient(f: np.ndarray, vol: np.ndarray, pairs: PairList, form: str = "difference") -> np.ndarray:
    """SPH gradient of the scalar ``f`` (N,), returns (N, dim) in [f] m^-1.

    ``form="plain"``: eq 5, ``sum_j V_j f_j grad_i W_ij``.
    ``form="difference"`` (default): ``sum_j V_j (f_j - f_i) grad_i W_ij``, which vanishes for
    constant ``f`` also near a truncated support.
    ``form="corrected"``: the difference form multiplied by the kernel correction matrix
    ``L_i = [sum_j V_j (x_j - x_i) (x) grad_i W_ij]^-1`` (Bonet & Lok 1999, paper ref [20]);
    exact for linear fields on any particle set.
    """
    f = np.asarray(f, float)
    vol = np.asarray(vol, float)
    if form not in ("plain", "difference", "corrected"):
        raise ValueError(f"unknown gradient form {form!r}")
    g = _gradient(f, vol, pairs.indptr, pairs.j, pairs.xij, pairs.r, pairs.dwdr, form != "plain")
    if form == "corrected":
        corr = _correction_matrices(vol, pairs.indptr, pairs.j, pairs.xij, pairs.r, pairs.dwdr)
        g = np.einsum("nab,nb->na", corr, g)
    return g


@njit(cache=True, parallel=True)
def _laplacian(f, vol, indptr, j, r, dwdr, normalise, dim):
    n = indptr.size - 1
    out = np.zeros(n)
    for i in prange(n):
        s = 0.0
        norm = 0.0
        for k in range(indptr[i], indptr[i + 1]):
            if r[k] <= 0.0:
                continue
            s += vol[j[k]] * (f[i] - f[j[k]]) / r[k] * dwdr[k]
            norm += vol[j[k]] * r[k] * dwdr[k]
        s *= 2.0
        if normalise and norm != 0.0:
            s *= -dim / norm
        out[i] = s
    return out


def laplacian(f: np.ndarray, vol: np.ndarray, pairs: PairList, normalise: bool = False) -> np.ndarray:
    """SPH Laplacian, eq 7: ``2 sum_j V_j (f_i - f_j) / r_ij dW_ij``; returns [f] m^-2.

    ``normalise=True`` divides by the discrete value of ``-sum_j V_j r_ij dW_ij / dim`` (which
    is 1 in the continuum), so the operator is exact for quadratic fields on a full support.
    """
    return _laplacian(np.asarray(f, float), np.asarray(vol, float), pairs.indptr, pairs.j, pairs.r, pairs.dwdr, normalise, pairs.dim)


@njit(cache=True, parallel=True)
def _pair_coefficients(coef, cap, m, rho, indptr, j, r, dwdr, active, scale, c, diag):
    n = indptr.size - 1
    for i in prange(n):
        d = 0.0
        ki = coef[i]
        for k in range(indptr[i], indptr[i + 1]):
            jj = j[k]
            kj = coef[jj]
            val = 0.0
            if jj != i and active[i] and r[k] > 0.0 and m[jj] != 0.0 and ki + kj > 0.0:
                hm = 2.0 * ki * kj / (ki + kj)
                val = scale * 2.0 / cap[i] * m[jj] / (rho[i] * rho[jj]) * hm * dwdr[k] / r[k]
            c[k] = val
            d -= val
        diag[i] = d


@njit(cache=True, parallel=True)
def _pair_rate(f, c, indptr, j):
    n = indptr.size - 1
    out = np.zeros(n)
    for i in prange(n):
        s = 0.0
        for k in range(indptr[i], indptr[i + 1]):
            s += c[k] * (f[i] - f[j[k]])
        out[i] = s
    return out


def diffusion_coefficients(coef, capacity, m, rho, pairs: PairList, active=None, scale: float = 1.0):
    """The pair coefficients of the diffusion equation in Cleary's form (paper eq 11, 16), the one
    place where this law is written:

    ``df_i/dt = sum_j c_ij (f_i - f_j)``,  ``c_ij = scale (2 / C_i) m_j / (rho_i rho_j) * (2 k_i k_j / (k_i + k_j)) / r_ij dW_ij/dr``

    with the harmonic mean of the coefficient ``k`` (thermal conductivity W m^-1 K^-1 for heat,
    with ``C = c_p`` J kg^-1 K^-1; or ``D`` with ``C = 1``, ``m = V`` and ``rho = 1`` for Fickian
    diffusion); ``scale`` a kernel renormalisation (:func:`lattice_laplacian_factor`).  Arrays (N,);
    ``m`` kg, ``rho`` kg m^-dim.  Particles of zero mass take no part as sources; rows of particles
    that are not ``active`` (N,) bool are zero.  Multiplied by ``m_i C_i / rho_i`` the pair terms are
    antisymmetric, so ``sum_i m_i C_i f_i / rho_i`` is conserved.  Returns ``c`` (one per pair, in the
    pair list's layout) and ``diag = -sum_j c_ij`` (N,)."""
    n = pairs.n
    act = np.ones(n, dtype=np.bool_) if active is None else np.asarray(active, dtype=np.bool_)
    c = np.empty(pairs.j.size)
    diag = np.empty(n)
    _pair_coefficients(np.asarray(coef, float), np.asarray(capacity, float), np.asarray(m, float),
                       np.asarray(rho, float), pairs.indptr, pairs.j, pairs.r, pairs.dwdr, act, float(scale), c, diag)
    return c, diag


def pair_rate(f, c, pairs: PairList) -> np.ndarray:
    """``sum_j c_ij (f_i - f_j)`` (N,) for the pair coefficients ``c`` of :func:`diffusion_coefficients`."""
    return _pair_rate(np.asarray(f, float), c, pairs.indptr, pairs.j)


def diffusion_rate(f, coef, capacity, m, rho, pairs: PairList, scale: float = 1.0) -> np.ndarray:
    """Rate ``df_i/dt`` [f/s] of the diffusion equation (N,), see :func:`diffusion_coefficients`."""
    c, _ = diffusion_coefficients(coef, capacity, m, rho, pairs, scale=scale)
    return pair_rate(f, c, pairs)


def diffusion_matrix(coef, capacity, m, rho, pairs: PairList, active=None, scale: float = 1.0):
    """The diffusion equation as ``df/dt = -(diag * f + off @ f)``, for backward-Euler steps:
    ``diag`` (N,) [1/s] and ``off``, an (N, N) CSR matrix [1/s] in the pair list's own layout (a
    column may repeat where several ghosts share a source; products sum them)."""
    c, diag = diffusion_coefficients(coef, capacity, m, rho, pairs, active, scale)
    return diag, sp.csr_matrix((c, pairs.j, pairs.indptr), shape=(pairs.n, pairs.n))


def colour_gradient(colour: np.ndarray, vol: np.ndarray, pairs: PairList) -> np.ndarray:
    """Colour gradient of CSF (Brackbill et al., paper eq 13 after Morris): ``sum_j V_j c_j grad_i W_ij``.

    ``colour`` (N,) is 1 for condensed particles (liquid and solid) and 0 otherwise; returns (N, dim) m^-1.
    """
    return gradient(colour, vol, pairs, form="plain")


@lru_cache(maxsize=None)
def lattice_laplacian_factor(dim: int, cutoff_spacings: float = 3.1) -> float:
    """``-dim / sum_j V_j r_ij dW_ij`` for a particle with full support on the cubic lattice.

    The continuum value of the sum is ``-dim``; on a lattice at a fixed ratio ``h / l0`` the
    quadrature misses it by a constant (2 % in 1-D, 0.04 % in 2-D, 0.4 % in 3-D at 3.1 spacings),
    which does not shrink under refinement.  Multiplying eq 7/11 by this factor makes them exact
    for quadratic fields on the lattice while keeping the pair terms antisymmetric (conservative).
    """
    from .kernels import cubic_spline_derivative, smoothing_length

    h = smoothing_length(1.0, cutoff_spacings)
    n = int(np.ceil(2 * h)) + 1
    axis = np.arange(-n, n + 1, dtype=float)
    grid = np.stack([g.ravel() for g in np.meshgrid(*([axis] * dim), indexing="ij")], axis=1)
    r = np.linalg.norm(grid, axis=1)
    r = r[r > 0]
    return float(-dim / np.sum(r * cubic_spline_derivative(r, h, dim)))
