"""Headline numbers of drying curves (SI units)."""

from __future__ import annotations

import numpy as np


def heatup_time(t, T_mean, T_start: float, T_steady: float, fraction: float = 0.95) -> float:
    """Time [s] when the mean temperature has covered ``fraction`` of its way from ``T_start`` to
    ``T_steady`` [K] (linear interpolation between rows); NaN if it never gets there."""
    t, T_mean = np.asarray(t, float), np.asarray(T_mean, float)
    span = T_steady - T_start
    if span == 0:
        return 0.0
    f = (T_mean - T_start) / span
    hit = np.flatnonzero(f >= fraction)
    if hit.size == 0:
        return float("nan")
    k = hit[0]
    if k == 0:
        return float(t[0])
    return float(t[k - 1] + (fraction - f[k - 1]) / (f[k] - f[k - 1]) * (t[k] - t[k - 1]))


def evaporation_constant(t, radius, upper: float = 0.9, lower: float = 0.3) -> float:
    """d^2-law constant ``K = -d(d^2)/dt`` [m^2/s]: least-squares slope of ``d^2(t)`` where
    ``d^2`` lies between ``lower`` and ``upper`` times ``d0^2``; NaN with fewer than 3 such rows."""
    t, radius = np.asarray(t, float), np.asarray(radius, float)
    d2 = (2.0 * radius) ** 2
    sel = (d2 <= upper * d2[0]) & (d2 >= lower * d2[0])
    if np.count_nonzero(sel) < 3:
        return float("nan")
    return float(-np.polyfit(t[sel], d2[sel], 1)[0])
