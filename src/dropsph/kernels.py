"""Cubic spline smoothing kernel (paper eq 8) and its radial derivative (eq 6).

The kernel is written in terms of ``q = r / h`` with compact support ``q < 2``::

    W(q) = a [(2 - q)^3 - 4 (1 - q)^3]   0 <= q <= 1
    W(q) = a (2 - q)^3                   1 <= q <= 2
    W(q) = 0                             q > 2

The normalisation ``a`` makes the kernel integrate to one:
``a = 1/(6 h)`` in 1-D, ``a = 5/(14 pi h^2)`` in 2-D and ``a = 1/(4 pi h^3)`` in 3-D.
The paper prints ``15/(14 pi h^2)`` for 2-D; with the printed shape that value integrates
to 3, so ``5/(14 pi h^2)`` is used (Monaghan 2005, paper ref [4]); the test suite checks
the zeroth moment in every dimension.

Lengths are in metres; ``W`` has units m^-dim and ``dW/dr`` m^-(dim+1).
The cut-off radius is ``2 h``; dropsph sets ``h = cutoff / 2`` with the cut-off given in
particle spacings (3.1 in the paper).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

SUPPORT_Q = 2.0


@njit(cache=True, inline="always")
def _norm(h: float, dim: int) -> float:
    if dim == 1:
        return 1.0 / (6.0 * h)
    if dim == 2:
        return 5.0 / (14.0 * math.pi * h * h)
    return 1.0 / (4.0 * math.pi * h * h * h)


@njit(cache=True, inline="always")
def _w(r: float, h: float, dim: int) -> float:
    q = r / h
    if q >= 2.0:
        return 0.0
    a = _norm(h, dim)
    t2 = (2.0 - q) ** 3
    if q < 1.0:
        return a * (t2 - 4.0 * (1.0 - q) ** 3)
    return a * t2


@njit(cache=True, inline="always")
def _dwdr(r: float, h: float, dim: int) -> float:
    q = r / h
    if q >= 2.0:
        return 0.0
    a = _norm(h, dim)
    d = -3.0 * (2.0 - q) ** 2
    if q < 1.0:
        d += 12.0 * (1.0 - q) ** 2
    return a * d / h


def kernel_norm(h: float, dim: int) -> float:
    """Normalisation constant ``a`` of eq 8 for smoothing length ``h`` [m] in ``dim`` dimensions."""
    if dim not in (1, 2, 3):
        raise ValueError(f"dim must be 1, 2 or 3, got {dim}")
    return float(_norm(float(h), int(dim)))


def cubic_spline(r, h: float, dim: int) -> np.ndarray:
    """Kernel value ``W(r, h)`` (eq 8) for distances ``r`` [m], any shape; returns m^-dim."""
    r = np.asarray(r, dtype=float)
    q = r / h
    a = kernel_norm(h, dim)
    w = np.where(q < 2.0, np.clip(2.0 - q, 0.0, None) ** 3, 0.0)
    w = w - np.where(q < 1.0, 4.0 * np.clip(1.0 - q, 0.0, None) ** 3, 0.0)
    return a * w


def cubic_spline_derivative(r, h: float, dim: int) -> np.ndarray:
    """Radial derivative ``dW/dr`` (used in eq 6, 7, 11) for distances ``r`` [m]; m^-(dim+1)."""
    r = np.asarray(r, dtype=float)
    q = r / h
    a = kernel_norm(h, dim)
    d = np.where(q < 2.0, -3.0 * np.clip(2.0 - q, 0.0, None) ** 2, 0.0)
    d = d + np.where(q < 1.0, 12.0 * np.clip(1.0 - q, 0.0, None) ** 2, 0.0)
    return a * d / h


def smoothing_length(spacing: float, cutoff_spacings: float = 3.1) -> float:
    """Smoothing length ``h`` [m] for particle spacing ``l0`` [m] and cut-off in spacings (``r_cut = 2 h``)."""
    return 0.5 * cutoff_spacings * spacing
