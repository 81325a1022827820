"""CSF surface weights: the interface area density of each particle (paper eq 12-13).

A flux per unit area ``f_A`` becomes a flux per unit volume ``f_V = f_A * s_i`` (eq 12) with the
surface weight ``s_i`` [m^-1].  dropsph computes it from the colour gradient (eq 13) with the
colour 1 on every condensed particle (liquid and solid) and 0 elsewhere, so a liquid particle
shielded by solids gets no surface:

    s_i = |grad c_i| / [c]_eff * (1 + delta * kappa_i)

Two corrections make the summed effective area ``sum_i V_i s_i`` equal the geometric area:

* ``[c]_eff``: with the gas omitted, the colour gradient summed over the condensed side covers
  only about half of the jump (DESIGN erratum 6).  ``[c]_eff`` is the measured area density of a
  flat lattice surface, so flat surfaces are exact.
* ``1 + delta kappa_i``: the condensed-side sum lies at a mean depth below the surface, where a
  curved surface has less area.  ``kappa_i`` is the local total curvature (``-div n``, with
  ``n = grad c/|grad c|``, evaluated with a corrected gradient among surface-band particles);
  ``delta`` [m] is measured once per kernel and dimension on a disc (2-D) or a sphere (3-D)
  of 16 spacings radius; the tests check other radii, flat surfaces and cut-outs.

Both constants depend only on the kernel, cut-off and dimension and are computed by
:func:`surface_calibration` (cached).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..kernels import smoothing_length
from ..lattice import ball, box
from ..neighbours import Boundaries, PairList, build_pairs
from ..operators import _correction_matrices, colour_gradient, kernel_sum

BAND_THRESHOLD = 0.1  # |grad c| * h above which a particle belongs to the surface band


@dataclass(frozen=True)
class SurfaceCalibration:
    """``jump``: effective colour jump [-]; ``delta_spacings``: curvature depth coefficient;
    ``band_depth_spacings``: mean depth of the colour-gradient weights below a flat surface."""

    jump: float
    delta_spacings: float
    band_depth_spacings: float


def surface_weight(x, vol, condensed, pairs: PairList, spacing: float, cutoff_spacings: float):
    """Surface weight ``s_i`` [m^-1] (N,), colour gradient (N, dim) [m^-1] and curvature ``kappa`` (N,) [m^-1].

    ``x`` (N, dim) m, ``vol`` (N,) m^dim, ``condensed`` (N,) bool (liquid or solid, not removed).
    Non-condensed particles get zero weight.
    """
    dim = x.shape[1]
    cal = surface_calibration(dim, float(cutoff_spacings))
    colour = condensed.astype(float)
    vol_c = np.where(condensed, vol, 0.0)
    grad_c = colour_gradient(colour, vol_c, pairs)
    h = pairs.h
    kappa = _curvature_signed(x, grad_c, vol_c, h, pairs, condensed)
    s = np.linalg.norm(grad_c, axis=1) / cal.jump * (1.0 + cal.delta_spacings * spacing * kappa)
    return np.where(condensed, np.maximum(s, 0.0), 0.0), grad_c, kappa


def surface_areas(x, vol, present, pairs: PairList, spacing: float, cutoff_spacings: float):
    """Effective surface area of every particle, ``A_i = V_i s_i`` (eq 12-13) [m^(dim-1)], zero where
    not ``present``, and the curvature ``kappa`` (N,) [m^-1]; colour 1 on the ``present`` particles
    with volumes ``vol`` [m^dim].  The one area function of the fixed particles, the evaporation of
    moving ones and the suspension's outline."""
    s, _, kappa = surface_weight(x, vol, present, pairs, spacing, cutoff_spacings)
    return np.where(present, s * vol, 0.0), kappa


def _curvature_signed(x, grad_c, vol, h, pairs, active):
    """Total curvature ``-div n`` [m^-1] on the surface band, honouring mirror signs of ghosts."""
    gn = np.linalg.norm(grad_c, axis=1)
    band = (gn * h > BAND_THRESHOLD) & active
    pb = pairs.restrict(band)
    normal = np.where(band[:, None], grad_c / np.maximum(gn, 1e-300)[:, None], 0.0)
    dim = x.shape[1]
    div = np.zeros(len(x))
    # d n_a / d x_a with the corrected gradient; ghost values are the source's times the mirror sign
    corr = _correction_matrices(vol, pb.indptr, pb.j, pb.xij, pb.r, pb.dwdr)
    fac = vol[pb.j] * pb.dwdr / np.where(pb.r > 0, pb.r, np.inf)
    for a in range(dim):
        nj = normal[pb.j, a] * pb.sign[:, a]
        diff = (nj - normal[pb.i, a]) * fac
        raw = np.zeros((len(x), dim))
        for b in range(dim):
            raw[:, b] = np.bincount(pb.i, weights=diff * pb.xij[:, b], minlength=len(x))
        div += np.einsum("nb,nb->n", corr[:, a, :], raw)
    return np.where(band, -div, 0.0)


@lru_cache(maxsize=None)
def surface_calibration(dim: int, cutoff_spacings: float = 3.1) -> SurfaceCalibration:
    """Measure ``[c]_eff`` on a flat lattice surface and ``delta`` on a disc (2-D) or sphere (3-D) of radius 16.

    Lengths in units of the spacing; the result holds for any spacing.
    """
    if dim == 1:
        jump, depth = _flat_jump(1, cutoff_spacings)
        return SurfaceCalibration(jump=jump, delta_spacings=0.0, band_depth_spacings=depth)
    jump, band_depth = _flat_jump(dim, cutoff_spacings)
    h = smoothing_length(1.0, cutoff_spacings)
    radius = 16.0
    x = ball(radius, 1.0, dim, sector=True)
    bnd = Boundaries(mirror=tuple((a, 0.0) for a in range(dim)))
    n_full = len(x) * 2**dim
    r_eq = np.sqrt(n_full / np.pi) if dim == 2 else (3.0 * n_full / (4.0 * np.pi)) ** (1.0 / 3.0)
    area = (2.0 * np.pi * r_eq if dim == 2 else 4.0 * np.pi * r_eq**2) / 2**dim
    vol = np.ones(len(x))
    cond = np.ones(len(x), bool)
    pairs = build_pairs(x, h, bnd)
    grad_c = colour_gradient(vol, vol, pairs)
    gn = np.linalg.norm(grad_c, axis=1)
    kappa = _curvature_signed(x, grad_c, vol, h, pairs, cond)
    delta = (area * jump - gn.sum()) / (gn * kappa).sum()
    return SurfaceCalibration(jump=jump, delta_spacings=float(delta), band_depth_spacings=band_depth)


def _flat_jump(dim, cutoff_spacings):
    """Area density per unit flat area, and mean depth (spacings) of the weights below the surface."""
    h = smoothing_length(1.0, cutoff_spacings)
    width, depth = 4.0, 4.0 * h + 2.0
    lower = [0.0] * dim
    upper = [width] * (dim - 1) + [depth]
    x = box(lower, upper, 1.0)
    bnd = Boundaries(periodic=tuple((a, 0.0, width) for a in range(dim - 1)),
                     mirror=((dim - 1, 0.0),))
    pairs = build_pairs(x, h, bnd)
    ones = np.ones(len(x))
    gn = np.linalg.norm(colour_gradient(ones, ones, pairs), axis=1)
    below = x[:, -1].max() + 0.5 - x[:, -1]  # surface half a spacing above the top particle centres
    return float(gn.sum() / width ** (dim - 1)), float(np.sum(below * gn) / gn.sum())


def moved_surface_area(area, kappa, vol0, fill, pairs: PairList, spacing: float, cutoff_spacings: float = 3.1):
    """Surface areas [m^2] of fixed particles whose outer layer has partly evaporated (or grown
    by condensation).

    ``area`` (N,) are the areas of the present particles (all counted full, colour 1), ``fill``
    (N,) the liquid fraction ``m / m0`` of each particle.  The true surface lies inside the
    present particles by the missing depth ``d_i``, the kernel-smoothed missing volume over the
    kernel-smoothed surface area, ``d_i = sum_j V0_j (1 - fill_j) W_ij / sum_j A_j W_ij`` (negative,
    outside, where condensation overfilled them); a curved surface has ``A_i (1 - kappa_s d_i)``
    there.  ``kappa`` (total curvature)
    is measured at the particles, a mean band depth ``b`` below the surface; the surface's own is
    ``kappa_s = kappa / (1 + kappa b / (dim - 1))``.
    """
    from ..kernels import _w

    dim = pairs.dim
    if dim > 1:
        b = surface_calibration(dim, float(cutoff_spacings)).band_depth_spacings * spacing
        kappa = kappa / np.maximum(1.0 + kappa * b / (dim - 1), 1e-3)

    w0 = _w(0.0, pairs.h, pairs.dim)
    missing = np.minimum(1.0 - fill, 1.0) * vol0  # negative where condensation overfilled a particle
    num = missing * w0 + kernel_sum(missing, pairs)
    den = area * w0 + kernel_sum(area, pairs)
    depth = np.divide(num, den, out=np.zeros_like(num), where=den > 0)
    return area * np.clip(1.0 - kappa * depth, 0.0, None)
