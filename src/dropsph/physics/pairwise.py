"""Inter-particle cohesion and wetting force (paper eq 22, after Tartakovsky & Meakin 2005).

Acceleration of particle ``i`` from its neighbour ``j`` [m s^-2]:

    a_ij = -k s_ij cos(pi (r_ij - (r_c + l0)/2) / (r_c - l0)) e_ij,
    k = 1 for l0 <= r_ij < r_c,   k = 10 for r_ij < l0

so that ``j`` attracts ``i`` between the spacing ``l0`` and the cut-off ``r_c``, and repels it
ten times more strongly below ``l0``; the force vanishes at ``l0`` and at ``r_c`` and is
continuous.  (The paper prints ``k = 1`` and ``k = -10``, which, with ``e_ij`` pointing from
``j`` to ``i``, makes both branches repulsive; DESIGN erratum 3.)  ``s_ij = factor[phase_i,
phase_j] * s`` from a symmetric phase-pair table.  ``s`` carries units of an acceleration,
m s^-2 (the paper sets ``s = 50 l0`` per s^2 for particles of one kind).  Pair terms are
antisymmetric for equal masses, so linear momentum is conserved.

Pairs inside one rigid body can be left out (the ``body`` argument): their forces cancel in the
body's rigid motion, but in the incompressible step they act on the predicted velocities, and the
projection, which solves for the body's particles with the liquid's, answers their squeeze of the
body with a pressure the liquid around the body feels (measured in docs/method.md).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..neighbours import PairList
from ..particles import Phase

REPULSION = 10.0  # ratio of the short-range repulsion to the attraction


def pair_force(r, spacing: float, cutoff: float, strength: float = 1.0):
    """Magnitude of eq 22 along ``e_ij`` [m s^-2] for distances ``r`` [m]: positive repels."""
    r = np.asarray(r, float)
    arg = np.pi * (r - 0.5 * (cutoff + spacing)) / (cutoff - spacing)
    k = np.where(r < spacing, REPULSION, 1.0)
    return np.where(r < cutoff, -k * strength * np.cos(arg), 0.0)


@njit(cache=True, parallel=True)
def _cohesion(phase, table, indptr, j, xij, r, spacing, cutoff, body, out):
    n = indptr.size - 1
    dim = xij.shape[1]
    width = cutoff - spacing
    centre = 0.5 * (cutoff + spacing)
    for i in prange(n):
        pi_ = phase[i]
        for a in range(dim):
            out[i, a] = 0.0
        if pi_ < 0 or pi_ >= table.shape[0]:
            continue
        bi = body[i]
        for k in range(indptr[i], indptr[i + 1]):
            jj = j[k]
            pj = phase[jj]
            rr = r[k]
            if pj < 0 or pj >= table.shape[0] or rr <= 0.0 or rr >= cutoff:
                continue
            if bi >= 0 and body[jj] == bi:
                continue
            s = table[pi_, pj]
            mag = -s * math.cos(math.pi * (rr - centre) / width)
            if rr < spacing:
                mag *= 10.0
            for a in range(dim):
                out[i, a] += mag * xij[k, a] / rr


def cohesion_acceleration(phase: np.ndarray, strengths: np.ndarray, pairs: PairList, spacing: float,
                          cutoff: float, body: np.ndarray | None = None) -> np.ndarray:
    """Summed eq 22 accelerations (N, dim) [m s^-2] for phases (N,) and a phase-pair table of
    strengths ``s_ij`` (P, P) [m s^-2], indexed by :class:`~dropsph.particles.Phase` values;
    with ``body`` (N,) (rigid body of each particle, -1 none) the pairs inside one body are left
    out (module docstring)."""
    out = np.zeros((pairs.n, pairs.dim))
    body = np.full(pairs.n, -1, np.int64) if body is None else np.asarray(body, np.int64)
    _cohesion(np.asarray(phase, np.int64), np.ascontiguousarray(strengths, float), pairs.indptr, pairs.j,
              pairs.xij, pairs.r, float(spacing), float(cutoff), body, out)
    return out


def strength_table(s: float, liquid_liquid: float = 1.0, solid_solid: float = 1.0, liquid_solid: float = 1.0) -> np.ndarray:
    """Symmetric phase-pair table of ``s_ij = factor * s`` [m s^-2] for liquid and solid particles."""
    n = max(int(Phase.LIQUID), int(Phase.SOLID)) + 1
    t = np.zeros((n, n))
    t[Phase.LIQUID, Phase.LIQUID] = liquid_liquid * s
    t[Phase.SOLID, Phase.SOLID] = solid_solid * s
    t[Phase.LIQUID, Phase.SOLID] = t[Phase.SOLID, Phase.LIQUID] = liquid_solid * s
    return t
