"""Particle shifting (Lind, Xu, Stansby & Rogers 2012, J. Comput. Phys. 231, 1499).

After each projection step particles are moved down the gradient of their own concentration,

    dx_i = -D grad C_i,   grad C_i = sum_j V_j grad_i W_ij,   D = A h |v|_max dt  (A ~ 2)

which evens out the particle distribution without changing the flow (Fickian shifting).  On the
free surface only the tangential part is applied, so the surface does not swell: ``dx`` loses its
component along the surface normal ``n = -grad C / |grad C|``.  The shift is limited to
``max_fraction`` of the spacing.  A shifted particle takes the velocity of the flow where it
lands, by the first term of the Taylor series, ``v_i' = v_i + (dx_i . grad) v_i`` (Xu, Stansby &
Laurence 2009, J. Comput. Phys. 228, 6703; Lind et al. 2012), with the kernel-corrected gradient
(:func:`~dropsph.operators.gradient`, ``form="corrected"``).  Lengths m, t s, velocities m/s.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from ..neighbours import PairList
from ..operators import _correction_matrices, gradient
from ..pair_kernels import vector_difference_sums


def shifting_displacement(vol, pairs: PairList, free: np.ndarray, diffusion: float, spacing: float,
                          max_fraction: float = 0.2) -> np.ndarray:
    """Shift ``dx`` (N, dim) [m] for shifting coefficient ``diffusion`` [m^2] (``D`` above)."""
    grad_c = gradient(np.ones(pairs.n), vol, pairs, form="plain")
    dx = -diffusion * grad_c
    norm = np.linalg.norm(grad_c, axis=1)
    normal = np.divide(-grad_c, norm[:, None], out=np.zeros_like(grad_c), where=norm[:, None] > 0)
    along = np.einsum("na,na->n", dx, normal)
    dx = np.where(free[:, None], dx - along[:, None] * normal, dx)
    length = np.linalg.norm(dx, axis=1)
    limit = max_fraction * spacing
    scale = np.where(length > limit, limit / np.maximum(length, 1e-300), 1.0)
    return dx * scale[:, None]


@njit(cache=True, parallel=True)
def _taylor(v, dx, vol, indptr, j, sign, xij, r, dwdr, corr):
    n, dim = v.shape
    out = v.copy()
    for i in prange(n):
        g = vector_difference_sums(v, i, vol, indptr, j, sign, xij, r, dwdr)  # g[c, b]: d v_c / d x_b, uncorrected
        for c in range(dim):
            s = 0.0
            for a in range(dim):
                ga = 0.0
                for b in range(dim):
                    ga += corr[i, a, b] * g[c, b]
                s += ga * dx[i, a]
            out[i, c] += s
    return out


def shifted_velocity(v, dx, vol, pairs: PairList) -> np.ndarray:
    """The velocities (N, dim) [m/s] at the shifted positions: ``v_i + (dx_i . grad) v_i`` (module
    docstring) for shifts ``dx`` (N, dim) [m]; mirror ghosts flip their components."""
    vol = np.asarray(vol, float)
    corr = _correction_matrices(vol, pairs.indptr, pairs.j, pairs.xij, pairs.r, pairs.dwdr)
    return _taylor(np.asarray(v, float), np.asarray(dx, float), vol, pairs.indptr, pairs.j, pairs.sign,
                   pairs.xij, pairs.r, pairs.dwdr, corr)
