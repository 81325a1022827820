"""CSF surface areas: the interface area of each particle (paper eq 12-13).

A flux per unit area ``f_A`` becomes a flux per unit volume ``f_V = f_A * s_i`` (eq 12) with the
surface weight ``s_i`` [m^-1]; dropsph works with the particle's area ``A_i = V_i s_i``.  The
colour is 1 on every condensed particle (liquid and solid) and 0 elsewhere, so a liquid particle
shielded by solids gets no surface.  With the colour gradient ``grad c_i = sum_j V_j grad_i W_ij``
(eq 13), ``a_i = -V_i grad c_i`` points out of the body and its size is the raw area.

The raw area is not the area: with the gas omitted the condensed side holds only about half of
the colour jump (DESIGN erratum 6), the band of weights lies a depth below the surface where a
curved surface has less area, and on a lattice the share of the jump depends on how the lattice
meets the surface.  dropsph makes it the area in three steps:

1. **Projection.**  The area element is the component of ``a_i`` along the kernel-smoothed
   normal ``nbar_i`` (``sum_j a_j W_ij`` with the self term, normalised), ``w_i = max(a_i . nbar_i, 0)``:
   the lattice's staircase tilts the raw ``a_i``; the smoothed normal does not follow it.  Only
   particles with a free-surface particle in their kernel support get a weight: beyond them the
   support is full, and the colour gradient of disordered (moving) particles is only noise.
2. **Curvature.**  ``w_i (1 + delta kappa_i)`` with the total curvature ``kappa_i = -div n`` on the
   surface band.  ``delta`` is derived, not fitted: for a continuum body bounded by a sphere or
   circle of curvature ``kappa``, the colour gradient integrated over the body is
   ``A (1/2 - delta kappa / 2 + O(kappa^2))`` with ``delta = M1 = integral_{z>0} z W d^dim s``, half of
   the flat band depth ``2 M1`` (:func:`kernel_surface_constants`).
3. **Volume.**  Each connected body is scaled so that its areas satisfy the divergence theorem
   ``sum_i A_i nbar_i . (x_i + b_i nbar_i - x0) = dim V`` with the body's volume ``V = sum_i V_i``:
   ``x_i + b_i nbar_i`` is the surface point of the weight at ``x_i``, ``b_i = b0 - beta kappa_i`` the
   band depth (``b0`` measured on the flat lattice, its curvature coefficient ``beta`` derived with
   ``delta``).  ``x0`` is the body's volume centroid, or the plane of a mirror; periodic axes (and
   axes closed by two mirrors) are left out of the sum and of ``dim``.  The factor corrects the
   share of the jump the lattice gives (the discretisation) with a quantity the model knows
   exactly, the body's volume.  A body with no usable sum (a single particle, no open axis) or
   a factor outside ``[1/2, 2]`` of the flat lattice's (a body the kernel does not resolve) keeps
   the flat normalisation ``1 / [c]_eff``.

Lengths in the constants are in particle spacings; the constants depend only on the kernel, the
cut-off and the dimension (:func:`surface_calibration`, cached).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numba import njit, prange

from ..kernels import _w, cubic_spline, smoothing_length
from ..lattice import box
from ..neighbours import Boundaries, PairList, build_pairs, connected_groups, within_reach
from ..operators import _correction_matrices, colour_gradient, kernel_sum
from ..pair_kernels import einsum_dot, vector_difference_sums
from .projection import divergence_of_position

BAND_THRESHOLD = 0.1  # |grad c| * h above which a particle belongs to the surface band
FREE_SURFACE = 0.75  # free-surface threshold of div r, as a fraction of dim (the flow's default)
FACTOR_RANGE = (0.5, 2.0)  # volume factor relative to the flat lattice's beyond which it is not used


@dataclass(frozen=True)
class SurfaceCalibration:
    """Constants of the area estimate, lengths in spacings.

    ``jump``: raw area per unit area of a flat lattice surface [-]; ``band_depth_spacings``: mean
    depth ``b0`` of the raw weights below a flat lattice surface; ``curvature_spacings``: ``delta``;
    ``depth_curvature_spacings2``: ``beta`` [spacings^2], the band depth's change with curvature."""

    jump: float
    band_depth_spacings: float
    curvature_spacings: float
    depth_curvature_spacings2: float


def surface_areas(x, vol, present, pairs: PairList, spacing: float, cutoff_spacings: float):
    """Surface area of every particle ``A_i`` (N,) [m^(dim-1)], zero where not ``present``, and the
    curvature ``kappa`` (N,) [m^-1] (paper eq 12-13 with the corrections of this module).

    ``x`` (N, dim) m; ``vol`` (N,) m^dim the particles' volumes (colour 1 on the ``present`` ones);
    the symmetry planes and periodic axes are those of ``pairs``.  The one area function of the
    fixed particles, the evaporation of moving ones and the suspension's outline.
    """
    dim = x.shape[1]
    n = len(x)
    cal = surface_calibration(dim, float(cutoff_spacings))
    vol_c = np.where(present, vol, 0.0)
    grad_c = colour_gradient(present.astype(float), vol_c, pairs)
    raw = -grad_c * vol_c[:, None]
    kappa = _curvature_signed(x, grad_c, vol_c, pairs.h, pairs, present)
    if dim == 1:
        return np.where(present, np.linalg.norm(raw, axis=1) / cal.jump, 0.0), kappa
    normal = smoothed_normals(raw, pairs)
    weight = np.maximum(np.einsum("na,na->n", raw, normal), 0.0)
    weight *= np.maximum(1.0 + cal.curvature_spacings * spacing * kappa, 0.0)
    weight *= _near_free_surface(vol_c, present, pairs)
    factor = _volume_factors(x, vol_c, present, pairs, weight, normal, kappa, spacing, cal)
    return np.where(present, factor * weight, 0.0), kappa


@njit(cache=True, parallel=True)
def _smoothed(raw, w0, indptr, j, sign, w, out):
    """``out_i = raw_i w0 + sum_j raw_j sign_ij W_ij`` over each particle's pairs, in their order."""
    dim = raw.shape[1]
    for i in prange(indptr.size - 1):
        for a in range(dim):
            acc = 0.0
            for k in range(indptr[i], indptr[i + 1]):
                acc += raw[j[k], a] * sign[k, a] * w[k]
            out[i, a] = raw[i, a] * w0 + acc


def smoothed_normals(raw: np.ndarray, pairs: PairList) -> np.ndarray:
    """Unit vectors (N, dim) of the kernel-smoothed ``raw`` vectors ``sum_j raw_j W_ij`` (self term
    included; mirror ghosts flip their components); zero rows stay zero."""
    n, dim = raw.shape
    smooth = np.empty((n, dim))
    _smoothed(np.ascontiguousarray(raw, float), float(_w(0.0, pairs.h, dim)), pairs.indptr, pairs.j,
              pairs.sign, pairs.w, smooth)
    return smooth / np.maximum(np.linalg.norm(smooth, axis=1), 1e-300)[:, None]


def _volume_factors(x, vol, present, pairs, weight, normal, kappa, spacing, cal):
    """Per particle, the factor that makes its body's areas satisfy the divergence theorem (step 3)."""
    n, dim = x.shape
    bnd = pairs.boundaries
    periodic = {a for a, _, _ in bnd.periodic}
    planes = {}
    for a, pos in bnd.mirror:
        planes.setdefault(a, []).append(pos)
    axes = [a for a in range(dim) if a not in periodic and len(planes.get(a, ())) < 2]
    flat = 1.0 / cal.jump
    if not axes:
        return np.full(n, flat)
    count, body = connected_groups(pairs, present)
    volume = np.bincount(body, weights=vol, minlength=count)
    lever = np.zeros(n)
    for a in axes:
        if a in planes:
            origin = planes[a][0]
        else:
            centroid = np.bincount(body, weights=vol * x[:, a], minlength=count)
            origin = np.divide(centroid, volume, out=np.zeros(count), where=volume > 0)[body]
        lever += normal[:, a] * (x[:, a] - origin)
    depth = (cal.band_depth_spacings - cal.depth_curvature_spacings2 * spacing * kappa) * spacing
    lever += depth * np.sum(normal[:, axes] ** 2, axis=1)
    moment = np.bincount(body, weights=weight * lever, minlength=count)
    factor = np.divide(len(axes) * volume, moment, out=np.zeros(count), where=moment > 0)
    usable = (factor > FACTOR_RANGE[0] * flat) & (factor < FACTOR_RANGE[1] * flat)
    return np.where(usable, factor, flat)[body]


def _near_free_surface(vol, present, pairs: PairList) -> np.ndarray:
    """The ``present`` particles whose kernel support holds a free-surface particle (``div r <
    FREE_SURFACE * dim``, Lee et al. 2008, as in the flow's projection), or that are one (N,) bool.
    Beyond them the support is full and the colour gradient is only the noise of the particles'
    disorder."""
    free = present & (divergence_of_position(vol, pairs) < FREE_SURFACE * pairs.dim)
    return within_reach(pairs, free) & present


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
    _corrected_divergence(normal, vol, corr, pb.indptr, pb.j, pb.sign, pb.xij, pb.r, pb.dwdr, div)
    return np.where(band, -div, 0.0)


@njit(cache=True, parallel=True)
def _corrected_divergence(normal, vol, corr, indptr, j, sign, xij, r, dwdr, div):
    """``div_i = sum_a sum_b L_i[a, b] sum_j V_j (n_j,a - n_i,a) (grad_i W_ij)_b`` (the corrected
    gradient of each component), each sum in the order of the array expressions it replaces (einsum
    sums three terms as ``(t0 + t2) + t1``), so the same numbers."""
    dim = xij.shape[1]
    three = dim == 3
    for i in prange(indptr.size - 1):
        raw = vector_difference_sums(normal, i, vol, indptr, j, sign, xij, r, dwdr)
        total = 0.0
        for a in range(dim):
            term = einsum_dot(corr[i, a, 0], corr[i, a, 1], corr[i, a, 2] if three else 0.0,
                              raw[a, 0], raw[a, 1], raw[a, 2], three)
            total = total + term if a > 0 else 0.0 + term
        div[i] = total


def kernel_surface_constants(dim: int, cutoff_spacings: float = 3.1) -> tuple[float, float, float]:
    """Flat band depth ``2 M1``, curvature coefficient ``delta`` and depth coefficient ``beta`` of the
    continuum colour gradient of the kernel (lengths in spacings).

    A continuum body bounded by a sphere (circle) of radius ``R``, ``kappa = (dim-1)/R``; a point
    at depth ``z`` below it; ``phi`` the kernel-smoothed indicator.  To first order in ``1/R``
    (the sphere bends away from the tangent plane by ``rho^2 / 2R``), with the half-space moments
    ``M_k = integral_{z>0} z^k W d^dim s`` and ``N = integral_{z>0} rho^2 W d^dim s``:
    ``integral_body |grad phi| = A (1/2 - delta kappa/2)`` with ``delta = M1``, and the weights' mean
    depth is ``2 M1 - beta kappa`` with ``beta = 2 M2 - N/(dim-1) - 2 M1^2``.  Every moment is a radial
    moment ``integral_0^2h W(s) s^k ds`` times a beta-function angle integral, evaluated exactly
    (Gauss-Legendre on the kernel's polynomial pieces).
    """
    h = smoothing_length(1.0, cutoff_spacings)
    nodes, weights = np.polynomial.legendre.leggauss(8)

    def radial(k):
        total = 0.0
        for lo, hi in ((0.0, h), (h, 2.0 * h)):
            s = 0.5 * (hi - lo) * nodes + 0.5 * (hi + lo)
            total += 0.5 * (hi - lo) * np.sum(weights * cubic_spline(s, h, dim) * s**k)
        return total

    if dim == 2:  # angles over the half plane: int cos = 2, int cos^2 = int sin^2 = pi/2
        m1, m2, nn = 2.0 * radial(2), 0.5 * np.pi * radial(3), 0.5 * np.pi * radial(3)
    elif dim == 3:  # over the half space: 2 pi int cos sin = pi, 2 pi int cos^2 sin = 2 pi/3, 2 pi int sin^3 = 4 pi/3
        m1, m2, nn = np.pi * radial(3), 2.0 * np.pi / 3.0 * radial(4), 4.0 * np.pi / 3.0 * radial(4)
    else:
        raise ValueError(f"curved surfaces need dim 2 or 3, got {dim}")
    beta = 2.0 * m2 - nn / (dim - 1) - 2.0 * m1 * m1
    return float(2.0 * m1), float(m1), float(beta)


@lru_cache(maxsize=None)
def surface_calibration(dim: int, cutoff_spacings: float = 3.1) -> SurfaceCalibration:
    """The constants of :func:`surface_areas`: ``[c]_eff`` and ``b0`` on a flat lattice surface,
    ``delta`` and ``beta`` from the continuum kernel (:func:`kernel_surface_constants`)."""
    jump, depth = _flat_jump(dim, cutoff_spacings)
    if dim == 1:
        return SurfaceCalibration(jump, depth, 0.0, 0.0)
    _, delta, beta = kernel_surface_constants(dim, cutoff_spacings)
    return SurfaceCalibration(jump, depth, delta, beta)


def _flat_jump(dim, cutoff_spacings):
    """Raw area per unit flat area, and mean depth (spacings) of the weights below the surface."""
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
