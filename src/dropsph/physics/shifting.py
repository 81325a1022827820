"""Particle shifting (Lind, Xu, Stansby & Rogers 2012, J. Comput. Phys. 231, 1499).

After each projection step particles are moved down the gradient of their own concentration,

    dx_i = -D grad C_i,   grad C_i = sum_j V_j grad_i W_ij,   D = A h |v|_max dt  (A ~ 2)

which evens out the particle distribution without changing the flow (Fickian shifting).  On the
free surface only the tangential part is applied, so the surface does not swell: ``dx`` loses its
component along the surface normal ``n = -grad C / |grad C|``.  The shift is limited to
``max_fraction`` of the spacing.  Lengths m, t s.
"""

from __future__ import annotations

import numpy as np

from ..neighbours import PairList
from ..operators import gradient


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
