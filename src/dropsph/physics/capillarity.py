"""Surface tension as a continuum surface force balanced against the projection's pressure.

The capillary force per unit volume of a free surface is ``f = -sigma kappa n delta_s``
(Brackbill, Kothe & Zemach 1992, the CSF model the paper uses for its heat and mass boundary
conditions, eq 12-13; Morris 2000 and Adami, Hu & Adams 2010 in SPH), with the total curvature
``kappa`` (``1/R`` of a disc, ``2/R`` of a sphere; positive where the body is convex).  In
dropsph's free-surface projection the gas is not modelled: free-surface particles hold ``p = 0``
and the liquid's pressure is found from incompressibility.  A drop at rest then needs its
interior pressure to be exactly the Laplace pressure ``sigma kappa`` and the force to be exactly
what the discrete pressure gradient of that pressure would cancel.  dropsph writes the force
with the projection's own operator ("balanced force", Francois et al. 2006):

    a_i = sigma kappa_i sum_j m_j (chi_i / rho_i^2 + chi_j / rho_j^2) grad_i W_ij,

``chi`` = 1 on interior particles and 0 on free-surface ones, i.e. minus eq 19's acceleration
of the pressure field ``sigma kappa_i chi`` with ``kappa`` held at the particle's own value.
For a uniform curvature the projection returns ``p = sigma kappa chi`` and the velocity stays
zero to solver tolerance, whatever the particles' arrangement; where the curvature varies along
the surface, the difference drives the capillary flow.  A second term (:func:`csf_acceleration`)
gives the free-surface particles' neighbours the variation of the Laplace pressure along the
surface, and with the exact projection the free-surface rows of both the force and the
projection's gradient are renormalised
(:func:`~dropsph.physics.projection.free_surface_renormalisation`), so that the one-sided support
of a free-surface particle feels the whole pressure gradient, not half of it.  The force is computed at the
predicted positions with the projection's neighbours and free-surface set, so the balance holds
within a step.

The curvature comes from the geometry of the surface, not from derivatives of a noisy normal:

1. the outward normal ``nbar_i`` is the kernel-smoothed colour gradient (as for the areas of
   :mod:`dropsph.physics.surface`);
2. each free-surface particle's surface point is ``y_i = x_i + z_i nbar_i``: its depth ``z_i``
   below the surface follows from its colour ``c_i = sum_j V_j W_ij`` (self term included) by
   inverting the colour of a point at depth ``z`` below a flat continuum boundary,
   ``c(z) = 1 - integral_z^2h w1(t) dt`` with ``w1`` the kernel's marginal along the normal;
3. a circle (sphere) ``A |u|^2 + B . u + C = 0`` with ``B . nbar_i = 1`` is fitted by weighted
   least squares (weights ``W_ij``) to the surface points of the free-surface particles in the
   kernel support, ``u = y_j - y_i``; its curvature ``(dim - 1) 2A / sqrt(|B|^2 - 4AC)`` is the
   particle's (0 where the support holds too few points);
4. one pass of kernel averaging along the surface; interior particles take the kernel average
   of the free-surface particles in their support (the body's mean deeper down), so that
   ``kappa`` varies smoothly through the band where the force acts.

Units: sigma N/m, kappa 1/m, accelerations m/s^2, lengths m.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from numba import njit, prange

from ..kernels import _w, cubic_spline
from ..neighbours import PairList, connected_groups
from ..operators import colour_gradient, kernel_sum
from .momentum import pressure_acceleration
from .projection import renormalised_rows
from .surface import smoothed_normals

CAPILLARY_DT = 0.25  # coefficient of the capillary time-step limit (Brackbill et al. 1992)


def capillary_time_step(density: float, h: float, sigma: float, coefficient: float = CAPILLARY_DT) -> float:
    """Capillary-wave time-step limit ``coefficient sqrt(rho h^3 / (2 pi sigma))`` [s] (Brackbill
    et al. 1992, eq 61; Morris 2000) for ``rho`` kg m^-3, ``h`` m, ``sigma`` N/m; inf for ``sigma = 0``."""
    if not sigma > 0:
        return math.inf
    return coefficient * math.sqrt(density * h**3 / (2.0 * math.pi * sigma))


@lru_cache(maxsize=None)
def _flat_colour(dim: int, points: int = 401) -> tuple[np.ndarray, np.ndarray]:
    """``(z / h, c)``: the colour of a point at depth ``z`` below a flat continuum boundary, for
    ``z`` from 0 to ``2h`` (``c(0) = 1/2``, ``c(2h) = 1``), by the trapezoidal rule on the
    kernel's marginal ``w1(t)`` (2-D: ``2 int W(sqrt(t^2+s^2)) ds``; 3-D: ``2 pi int_t^2h W(r) r dr``)."""
    s = np.linspace(0.0, 2.0, 4001)
    t = np.linspace(0.0, 2.0, points)
    if dim == 2:
        marginal = np.array([2.0 * np.trapezoid(cubic_spline(np.sqrt(tt * tt + s * s), 1.0, 2), s) for tt in t])
    elif dim == 3:
        marginal = np.array([2.0 * np.pi * np.trapezoid(np.where(s >= tt, cubic_spline(s, 1.0, 3) * s, 0.0), s) for tt in t])
    else:
        raise ValueError(f"surface tension needs dim 2 or 3, got {dim}")
    cumulative = np.concatenate([[0.0], np.cumsum(0.5 * (marginal[1:] + marginal[:-1]) * np.diff(t))])
    return t, 1.0 - (cumulative[-1] - cumulative)


@njit(cache=True)
def _tangents(nv, out):
    dim = nv.size
    if dim == 2:
        out[0, 0], out[0, 1] = -nv[1], nv[0]
        return
    # a unit vector least aligned with nv, then two orthonormal tangents
    k = 0
    for a in range(1, 3):
        if abs(nv[a]) < abs(nv[k]):
            k = a
    e = np.zeros(3)
    e[k] = 1.0
    t1 = np.array([nv[1] * e[2] - nv[2] * e[1], nv[2] * e[0] - nv[0] * e[2], nv[0] * e[1] - nv[1] * e[0]])
    t1 /= math.sqrt(t1[0] ** 2 + t1[1] ** 2 + t1[2] ** 2)
    out[0] = t1
    out[1, 0] = nv[1] * t1[2] - nv[2] * t1[1]
    out[1, 1] = nv[2] * t1[0] - nv[0] * t1[2]
    out[1, 2] = nv[0] * t1[1] - nv[1] * t1[0]


@njit(cache=True, parallel=True)
def _fit_curvature(free, depth, normal, indptr, j, sign, xij, w, w0, h, out):
    n = indptr.size - 1
    dim = xij.shape[1]
    m = dim + 1  # unknowns: A, the tangential part of B, C
    for i in prange(n):
        out[i] = 0.0
        if not free[i]:
            continue
        tan = np.zeros((dim - 1, dim))
        _tangents(normal[i], tan)
        mtm = np.zeros((m, m))
        mtb = np.zeros(m)
        row = np.zeros(m)
        u = np.zeros(dim)
        count = 0
        for k in range(indptr[i], indptr[i + 1] + 1):
            if k < indptr[i + 1]:
                jj = j[k]
                if not free[jj]:
                    continue
                for a in range(dim):
                    u[a] = (-xij[k, a] + depth[jj] * sign[k, a] * normal[jj, a] - depth[i] * normal[i, a]) / h
                wk = w[k]
            else:
                for a in range(dim):
                    u[a] = 0.0
                wk = w0
            uu = 0.0
            un = 0.0
            for a in range(dim):
                uu += u[a] * u[a]
                un += u[a] * normal[i, a]
            row[0] = uu
            for b in range(dim - 1):
                s = 0.0
                for a in range(dim):
                    s += u[a] * tan[b, a]
                row[1 + b] = s
            row[m - 1] = 1.0
            for p in range(m):
                mtb[p] -= wk * row[p] * un
                for q in range(m):
                    mtm[p, q] += wk * row[p] * row[q]
            count += 1
        if count < m + 1:
            continue
        scale = 0.0
        for p in range(m):
            scale = max(scale, abs(mtm[p, p]))
        if abs(np.linalg.det(mtm)) <= 1e-12 * scale**m:
            continue
        sol = np.linalg.solve(mtm, mtb)
        b2 = 1.0
        for b in range(dim - 1):
            b2 += sol[1 + b] ** 2
        disc = b2 - 4.0 * sol[0] * sol[m - 1]
        if disc > 0.0:
            out[i] = (dim - 1) * 2.0 * sol[0] / (h * math.sqrt(disc))


def surface_curvature(x, vol, free, pairs: PairList, groups=None) -> np.ndarray:
    """Total curvature ``kappa`` (N,) [1/m] of the free surface (steps 1-4 of the module
    docstring): on the ``free`` particles the smoothed circle/sphere fit, inside their kernel
    average.  ``x`` (N, dim) m, ``vol`` (N,) m^dim (0 for particles outside the body);
    ``groups``: the bodies, ``connected_groups(pairs, vol > 0)``, where the caller has them."""
    vol = np.asarray(vol, float)
    free = np.asarray(free, np.bool_)
    kappa, _ = free_surface_curvature(x, vol, free, pairs)
    return interior_curvature(kappa, free, vol > 0, pairs, groups)


def free_surface_curvature(x, vol, free, pairs: PairList) -> tuple[np.ndarray, np.ndarray]:
    """Steps 1-3 and the averaging along the surface of step 4 (module docstring): the curvature
    (N,) [1/m] on the ``free`` particles (0 elsewhere) and the smoothed outward normals (N, dim)
    of the body of particles with ``vol`` > 0 (m^dim)."""
    x = np.asarray(x, float)
    n, dim = x.shape
    present = vol > 0
    w0 = _w(0.0, pairs.h, dim)
    normal = smoothed_normals(-colour_gradient(present.astype(float), vol, pairs) * vol[:, None], pairs)
    colour = kernel_sum(vol, pairs) + vol * w0
    zs, cz = _flat_colour(dim)
    depth = np.interp(colour, cz, zs * pairs.h)
    kappa = np.empty(n)
    _fit_curvature(free, depth, normal, pairs.indptr, pairs.j, pairs.sign, pairs.xij, pairs.w,
                   float(w0), float(pairs.h), kappa)
    along = free[pairs.i] & free[pairs.j]
    num = kappa * w0 + np.bincount(pairs.i, weights=np.where(along, pairs.w * kappa[pairs.j], 0.0), minlength=n)
    den = w0 + np.bincount(pairs.i, weights=np.where(along, pairs.w, 0.0), minlength=n)
    return np.where(free, num / den, 0.0), normal


def interior_curvature(kappa, free, present, pairs: PairList, groups=None) -> np.ndarray:
    """The curvature (N,) [1/m] with the ``present`` particles off the ``free`` surface given the
    kernel average of the free-surface values ``kappa`` in their support (the body's mean of
    them deeper down; ``groups`` as for :func:`surface_curvature`), 0 on absent particles."""
    n = pairs.n
    near = free[pairs.j]
    num = np.bincount(pairs.i, weights=np.where(near, pairs.w * kappa[pairs.j], 0.0), minlength=n)
    den = np.bincount(pairs.i, weights=np.where(near, pairs.w, 0.0), minlength=n)
    count, body = connected_groups(pairs, present) if groups is None else groups
    mean = (np.bincount(body, weights=np.where(free, kappa, 0.0), minlength=count)
            / np.maximum(np.bincount(body, weights=free.astype(float), minlength=count), 1.0))
    inside = np.where(den > 0, num / np.where(den > 0, den, 1.0), mean[body])
    return np.where(free, kappa, np.where(present, inside, 0.0))


def csf_acceleration(sigma: float, kappa, free, m, rho, pairs: PairList, groups=None, renormal=None) -> np.ndarray:
    """Balanced continuum surface force as an acceleration (N, dim) [m s^-2] (module docstring),
    ``sigma`` N/m, ``kappa`` (N,) 1/m, ``m`` kg (per unit depth in 2-D), ``rho`` kg m^-dim:

        a_i = sigma kappa_i sum_j m_j (chi_i/rho_i^2 + chi_j/rho_j^2) grad_i W_ij
              - sigma sum_{j free} m_j (kappa_j - kappa_i) / rho_j^2 grad_i W_ij

    with ``chi = ~free``.  The first term is minus the pressure gradient of ``sigma kappa_i chi``;
    the second (zero for a uniform curvature) restores the variation of the Laplace pressure
    along the surface that the free-surface particles' ``p = 0`` hides, so that with the
    projection's pressure ``p`` every particle feels the gradient of the liquid's pressure
    ``P = p + sigma kappa [free]`` (``P = sigma kappa`` on the surface, Young-Laplace).

    ``renormal`` (:func:`~dropsph.physics.projection.free_surface_renormalisation`): the
    free-surface rows multiplied by it, as the projection's gradient rows are; the caller then
    takes out the net force of the surface force and the pressure together.  Without it the
    force's mass-weighted mean over each connected body (``groups``:
    :func:`~dropsph.neighbours.connected_groups` of ``pairs``, where the caller has them) is
    taken out here, along the axes without a mirror plane (surface tension is an internal force
    of the body; for a uniform curvature the mean is zero to round-off)."""
    free = np.asarray(free, bool)
    kappa = np.asarray(kappa, float)
    m = np.asarray(m, float)
    rho = np.asarray(rho, float)
    chi = (~free).astype(float)
    a = -float(sigma) * kappa[:, None] * pressure_acceleration(chi, m, rho, pairs)
    i, j = pairs.i, pairs.j
    grad = pairs.gradients()
    c = np.where(free[j], m[j] * (kappa[j] - kappa[i]) / rho[j] ** 2, 0.0)
    for axis in range(a.shape[1]):
        a[:, axis] -= float(sigma) * np.bincount(i, weights=c * grad[:, axis], minlength=pairs.n)
    if renormal is not None:
        return renormalised_rows(a, renormal)
    return without_net_force(a, m, pairs, groups)


def without_net_force(a, m, pairs: PairList, groups=None) -> np.ndarray:
    """``a`` (N, dim) [m s^-2] less its mass-weighted mean over each connected body (``groups``
    as for :func:`csf_acceleration`), except along an axis with a mirror plane, where the images
    carry the balancing force."""
    a = np.array(a, float)
    count, body = connected_groups(pairs, np.ones(pairs.n, bool)) if groups is None else groups
    mass = np.bincount(body, weights=m, minlength=count)
    mirrored = {axis for axis, _ in pairs.boundaries.mirror}
    for axis in range(a.shape[1]):
        if axis in mirrored:
            continue
        net = np.bincount(body, weights=m * a[:, axis], minlength=count)
        a[:, axis] -= np.divide(net, mass, out=np.zeros(count), where=mass > 0)[body]
    return a


def laplace_time(density: float, radius: float, sigma: float) -> float:
    """Capillary (inertial) time ``sqrt(rho R^3 / sigma)`` [s] of a drop of radius ``R`` m."""
    return math.sqrt(density * radius**3 / sigma) if sigma > 0 else math.inf


def capillary_numbers(sigma: float, viscosity: float, density: float, radius: float, velocity: float) -> dict:
    """Capillarity of a drying droplet against its drying: the capillary number ``Ca = mu U / sigma``,
    the capillary (inertial) relaxation time ``t_sigma = sqrt(rho R^3 / sigma)`` [s], the drying
    time ``t_dry = R / U`` [s] (the surface receding by a radius at the drying velocity ``U`` m/s)
    and their ratio; ``sigma`` N/m, ``viscosity`` Pa s, ``density`` kg m^-3, ``radius`` m."""
    t_sigma = laplace_time(density, radius, sigma)
    t_dry = radius / velocity if velocity > 0 else math.inf
    return {"capillary_number": viscosity * velocity / sigma if sigma > 0 else math.inf,
            "capillary_time_s": t_sigma, "drying_time_s": t_dry,
            "capillary_over_drying_time": t_sigma / t_dry if math.isfinite(t_dry) else 0.0}

