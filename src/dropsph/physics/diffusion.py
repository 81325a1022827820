"""Fickian diffusion of a scalar between particles (paper eq 16), written like eq 11.

    df_i/dt = 2 sum_j V_j * 2 D_i D_j / (D_i + D_j) * (f_i - f_j) / r_ij dW_ij

with the harmonic-mean diffusivity ``D`` [m^2/s] and particle volumes ``V`` [m^dim]; for the
vapour partial pressure ``f = p_v`` [Pa] of eq 16.  The pair terms are antisymmetric after
multiplication by ``V_i``, so ``sum_i V_i f_i`` is conserved to round-off.
"""

from __future__ import annotations

import numpy as np

from ..neighbours import PairList
from ..operators import diffusion_rate


def fickian_rate(f, diffusivity, vol, pairs: PairList, scale: float = 1.0) -> np.ndarray:
    """``df/dt`` [f/s] of eq 16 for every particle (N,); ``scale`` as in :mod:`dropsph.physics.heat`."""
    n = pairs.n
    ones = np.ones(n)
    return scale * diffusion_rate(f, np.broadcast_to(np.asarray(diffusivity, float), (n,)), ones, vol, ones, pairs)
