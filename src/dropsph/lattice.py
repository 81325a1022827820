"""Particle lattices for building cases: boxes and balls on a cubic (square) lattice.

Lattice points sit at ``(k + 1/2) l0`` so that a symmetry plane through the origin maps
the lattice onto itself; each particle stands for a cell of volume ``l0^dim``.
"""

from __future__ import annotations

import numpy as np


def box(lower, upper, spacing: float) -> np.ndarray:
    """Cell centres of the cubic lattice of spacing ``l0`` [m] filling the box ``[lower, upper]`` [m]; (N, dim)."""
    lower = np.atleast_1d(np.asarray(lower, float))
    upper = np.atleast_1d(np.asarray(upper, float))
    axes = []
    for lo, hi in zip(lower, upper):
        n = int(round((hi - lo) / spacing))
        if n < 1:
            raise ValueError(f"box edge {hi - lo} m is shorter than the spacing {spacing} m")
        axes.append(lo + (np.arange(n) + 0.5) * spacing)
    grid = np.meshgrid(*axes, indexing="ij")
    return np.stack([g.ravel() for g in grid], axis=1)


def ball(radius: float, spacing: float, dim: int, sector: bool = False) -> np.ndarray:
    """Lattice cell centres inside a disc (2-D) or sphere (3-D) of ``radius`` [m] about the origin.

    ``sector=True`` keeps the positive quadrant/octant only (for use with symmetry planes
    through the origin on every axis).  Returns (N, dim) m.
    """
    n = int(np.ceil(radius / spacing)) + 1
    axis = (np.arange(-n, n) + 0.5) * spacing
    if sector:
        axis = axis[axis > 0]
    grid = np.meshgrid(*([axis] * dim), indexing="ij")
    x = np.stack([g.ravel() for g in grid], axis=1)
    return x[np.einsum("na,na->n", x, x) <= radius * radius]
