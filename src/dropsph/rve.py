"""Effective vapour transport of a porous structure (the paper's Outlook: "effective transport
parameters of a crust computed with SPH on small representative volumes").

A structure is a set of impermeable balls (discs in 2-D, spheres in 3-D) in a box.  The box is
filled with particles on the cubic lattice of spacing ``l0``; those inside a ball are solid, the
rest carry vapour.  Steady Fickian diffusion (paper eq 16, written like eq 11, with the
harmonic-mean diffusivity: ``D_ij = 0`` when either particle is solid, and pairs of gas
particles whose connecting segment crosses a ball are dropped, so no vapour crosses a solid even
where it is thinner than the kernel's reach) runs along the last axis between two reservoirs of fixed vapour pressure: ``p = 1`` below
the face ``y = 0`` and ``p = 0`` above ``y = L`` (``ceil(r_cut / l0)`` particle layers each); the
other axes are periodic.  The steady state solves the sparse symmetric system

    sum_j c_ij (p_i - p_j) = 0,   c_ij = -2 V_i V_j k dW_ij/dr / r_ij   (both particles gas)

with ``k`` the lattice factor of :func:`dropsph.operators.lattice_laplacian_factor` (which
makes the empty box exact), and the effective diffusivity follows from the vapour flow ``Q``
leaving the lower reservoir: ``D_eff / D = Q (L + 2 delta) / (A Delta p)`` with ``A`` the face
area (its length in 2-D) and ``delta`` the distance beyond each face at which the reservoir's
pressure acts, a constant of the lattice and kernel (:func:`reservoir_offset`, 0.615 l0 in 2-D at
3.1 spacings, from an empty box; constant in L to 1e-10).  Gas particles not connected to a reservoir (closed pores) carry no flux; they
count in the porosity and in ``closed_porosity``.  Tortuosity ``tau = porosity / (D_eff / D)``
(the definition ``D_eff = porosity D / tau``).

References for the check: Maxwell (1873) ``D_eff/D = (1 - phi)/(1 + phi)`` for impermeable
cylinders, ``2 (1 - phi)/(2 + phi)`` for spheres, at small solid fraction ``phi``; Rayleigh (1892)
for the square array of cylinders, ``1 - 2 phi / (1 + phi - 0.3058 phi^4)``.  SI units: lengths m,
diffusivities m^2/s; the vapour pressure is dimensionless (only differences matter).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from functools import lru_cache

import numpy as np
import pyamg
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph
import scipy.sparse.linalg as spla
from scipy.spatial import cKDTree

from .kernels import smoothing_length
from .lattice import box as lattice_box
from .neighbours import Boundaries, build_pairs
from .operators import diffusion_coefficients, lattice_laplacian_factor


@dataclass
class Structure:
    """Impermeable balls ``centres`` (M, dim) m with ``radii`` (M,) m in the box ``[0, size]``
    (size (dim,) m); diffusion runs along the last axis, the others are periodic.  ``wrap_last``:
    the structure is periodic along the last axis too (balls cut by a face reappear at the other)."""

    centres: np.ndarray
    radii: np.ndarray
    size: np.ndarray
    wrap_last: bool = False

    def __post_init__(self):
        self.size = np.atleast_1d(np.asarray(self.size, float))
        self.centres = np.asarray(self.centres, float).reshape(-1, self.size.size)
        self.radii = np.broadcast_to(np.asarray(self.radii, float), (self.centres.shape[0],)).copy()
        if self.size.size not in (2, 3):
            raise ValueError(f"a structure is 2-D or 3-D, got a box of {self.size.size} dimensions")
        if np.any(self.size <= 0):
            raise ValueError(f"box size must be > 0 m, got {self.size.tolist()}")
        if np.any(self.radii <= 0):
            raise ValueError("ball radii must be > 0 m")

    @property
    def dim(self) -> int:
        return self.size.size


def square_array(solid_fraction: float, cell: float, cells: tuple[int, ...], dim: int = 2) -> Structure:
    """One ball per cubic cell of edge ``cell`` [m] at its centre, radius set by ``solid_fraction``;
    ``cells`` per axis (the last one along the diffusion)."""
    if not 0.0 <= solid_fraction < (np.pi / 4 if dim == 2 else np.pi / 6):
        raise ValueError(f"solid fraction of a {dim}-D cubic array must be in [0, touching), got {solid_fraction}")
    cells = tuple(int(c) for c in cells)
    if len(cells) != dim:
        raise ValueError(f"cells needs {dim} entries, got {cells}")
    unit = np.pi if dim == 2 else 4.0 * np.pi / 3.0
    radius = cell * (solid_fraction / unit) ** (1.0 / dim)
    grid = np.meshgrid(*[(np.arange(c) + 0.5) * cell for c in cells], indexing="ij")
    centres = np.stack([g.ravel() for g in grid], axis=1)
    if solid_fraction == 0.0:
        centres = centres[:0]
    return Structure(centres, radius, np.asarray(cells, float) * cell)


def random_packing(solid_fraction: float, radius: float, size, rng: np.random.Generator,
                   max_tries: int = 200000) -> Structure:
    """Non-overlapping equal balls of ``radius`` [m] placed at random (random sequential
    addition, periodic in every axis) in the box ``size`` [m] until ``solid_fraction`` is reached
    (the last ball may overshoot it by one ball's volume)."""
    size = np.atleast_1d(np.asarray(size, float))
    dim = size.size
    limit = 0.5 if dim == 2 else 0.35  # below the RSA jamming fractions (0.547, 0.384)
    if not 0.0 <= solid_fraction <= limit:
        raise ValueError(f"random packing solid fraction must be in [0, {limit}] in {dim}-D, got {solid_fraction}")
    ball = np.pi * radius**2 if dim == 2 else 4.0 / 3.0 * np.pi * radius**3
    target = int(round(solid_fraction * np.prod(size) / ball))
    if np.any(size < 4.0 * radius):
        raise ValueError(f"box {size.tolist()} m is too small for balls of radius {radius} m (needs 4 radii)")
    centres = np.empty((0, dim))
    tries = 0
    while centres.shape[0] < target:
        if tries >= max_tries:
            raise ValueError(f"could not place {target} balls at solid fraction {solid_fraction} "
                             f"after {max_tries} tries (placed {centres.shape[0]})")
        c = rng.uniform(0.0, 1.0, dim) * size
        tries += 1
        if centres.shape[0]:
            d = centres - c
            d -= size * np.round(d / size)
            if np.min(np.einsum("na,na->n", d, d)) < (2.0 * radius) ** 2:
                continue
        centres = np.vstack([centres, c])
    return Structure(centres, radius, size, wrap_last=True)


@dataclass
class RVEResult:
    """``porosity`` (gas share of the particles in the box), ``closed_porosity`` (share in pores
    connected to neither reservoir), ``D_eff_over_D``, ``tortuosity`` (porosity / D_eff_over_D),
    ``particles`` (in the box) and ``spacing_m``."""

    porosity: float
    closed_porosity: float
    D_eff_over_D: float
    tortuosity: float
    particles: int
    spacing_m: float

    def as_dict(self) -> dict:
        return asdict(self)


def _images(s: Structure) -> np.ndarray:
    """Shifts (K, dim) m of the periodic images of the balls."""
    last = np.array([-1.0, 0.0, 1.0]) if s.wrap_last else np.array([0.0])
    axes = [np.array([-1.0, 0.0, 1.0])] * (s.dim - 1) + [last]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, s.dim) * s.size


def _blocked(xi: np.ndarray, xij: np.ndarray, s: Structure) -> np.ndarray:
    """Pairs (P,) whose segment from ``x_i`` to ``x_i - x_ij`` crosses a ball: no vapour passes
    through a solid, even one thinner than the kernel's reach."""
    out = np.zeros(xi.shape[0], bool)
    if s.centres.shape[0] == 0:
        return out
    reach = float(np.max(np.linalg.norm(xij, axis=1)))
    tree = cKDTree(xi)
    for c0, r in zip(s.centres, s.radii):
        for sh in _images(s):
            c = c0 + sh
            near = np.asarray(tree.query_ball_point(c, r + reach), dtype=np.int64)
            if near.size == 0:
                continue
            a, d = xi[near], -xij[near]  # segment a + t d, t in [0, 1]
            t = np.clip(np.einsum("na,na->n", c - a, d) / np.einsum("na,na->n", d, d), 0.0, 1.0)
            closest = a + t[:, None] * d - c
            out[near[np.einsum("na,na->n", closest, closest) < r * r]] = True
    return out


def _solid_mask(x: np.ndarray, s: Structure) -> np.ndarray:
    """Particles (N,) inside a ball, with the images of the periodic axes (all but the last)."""
    solid = np.zeros(x.shape[0], bool)
    for c, r in zip(s.centres, s.radii):
        for sh in _images(s):
            d = x - (c + sh)
            solid |= np.einsum("na,na->n", d, d) <= r * r
    return solid


@lru_cache(maxsize=None)
def reservoir_offset(dim: int, cutoff_spacings: float = 3.1) -> float:
    """Distance [spacings] beyond each reservoir face at which its pressure acts: from an empty
    box of 20 spacings, ``(L / (Q L / A) - L) / 2`` with the raw flow ``Q``."""
    size = np.full(dim, 4.0)
    size[-1] = 20.0
    raw = _flow_ratio(Structure(np.empty((0, dim)), np.empty(0), size), 1.0, cutoff_spacings)[0]
    return float((20.0 / raw - 20.0) / 2.0)


def effective_diffusivity(structure: Structure, spacing: float, cutoff_spacings: float = 3.1) -> RVEResult:
    """Porosity, effective diffusivity ratio and tortuosity of ``structure`` on particles of
    ``spacing`` [m] (see the module docstring)."""
    s = structure
    raw, porosity, closed, n_in = _flow_ratio(s, spacing, cutoff_spacings)
    L = s.size[-1]
    ratio = raw * (L + 2.0 * reservoir_offset(s.dim, cutoff_spacings) * spacing) / L
    tau = porosity / ratio if ratio > 0 else float("inf")
    return RVEResult(porosity, closed, float(ratio), float(tau), n_in, float(spacing))


def _flow_ratio(s: Structure, spacing: float, cutoff_spacings: float):
    """``Q L / A`` without the face offset, porosity, closed porosity, particles in the box."""
    dim = s.dim
    if not spacing > 0:
        raise ValueError(f"spacing must be > 0 m, got {spacing}")
    n_axis = np.round(s.size / spacing).astype(int)
    if np.any(np.abs(n_axis * spacing - s.size) > 1e-9 * s.size) or np.any(n_axis < 4):
        raise ValueError(f"box {s.size.tolist()} m must be a whole number (>= 4) of spacings {spacing} m")
    h = smoothing_length(spacing, cutoff_spacings)
    layers = int(np.ceil(2.0 * h / spacing))
    L = s.size[-1]
    lower = np.zeros(dim)
    upper = s.size.copy()
    lower[-1] -= layers * spacing
    upper[-1] += layers * spacing
    x = lattice_box(lower, upper, spacing)
    y = x[:, -1]
    inside = (y > 0.0) & (y < L)
    source, sink = y < 0.0, y > L
    solid = inside & _solid_mask(x, s)
    gas = ~solid
    periodic = tuple((a, 0.0, float(s.size[a])) for a in range(dim - 1))
    pairs = build_pairs(x, h, Boundaries(periodic=periodic))
    keep = gas[pairs.i] & gas[pairs.j] & (pairs.r > 0)
    keep[keep] = ~_blocked(x[pairs.i[keep]], pairs.xij[keep], s)
    i, j = pairs.i[keep], pairs.j[keep]
    vol = spacing**dim
    n = x.shape[0]
    # eq 16 with D = 1 in the gas, 0 in the solids, rows times V_i (symmetric); segments that cross a ball are cut
    c, _ = diffusion_coefficients(gas.astype(float), np.ones(n), np.full(n, vol), np.ones(n), pairs,
                                  scale=lattice_laplacian_factor(dim, cutoff_spacings))
    c = -vol * c[keep]
    C = sp.csr_matrix((c, (i, j)), shape=(n, n))
    C.sum_duplicates()
    # closed pores: gas connected to neither reservoir
    _, label = csgraph.connected_components(C, directed=False)
    open_labels = np.unique(label[source | sink])
    connected = np.isin(label, open_labels) & gas
    unknown = np.flatnonzero(inside & connected)
    p = np.where(source, 1.0, 0.0)
    if unknown.size:
        Cu = C[unknown]
        A = sp.diags(np.asarray(Cu.sum(axis=1)).ravel()) - Cu[:, unknown]
        b = Cu @ p  # the reservoirs' share (p = 0 elsewhere)
        p[unknown] = _solve_spd(A.tocsr(), b)
    # vapour flow out of the lower reservoir into the box [m^dim / s per unit D and unit Delta p]
    rows = C[np.flatnonzero(source)].tocoo()
    into = inside[rows.col]
    Q = float(np.sum(rows.data[into] * (1.0 - p[rows.col[into]])))
    if np.intersect1d(label[source], label[sink]).size == 0:
        Q = 0.0  # no path from face to face: the flow above is round-off
    area = float(np.prod(s.size[:-1]))
    n_in = int(inside.sum())
    porosity = float(gas[inside].sum() / n_in)
    closed = float((gas & inside & ~connected).sum() / n_in)
    return Q * L / area, porosity, closed, n_in


def _solve_spd(A: sp.csr_matrix, b: np.ndarray, tol: float = 1e-12) -> np.ndarray:
    """Symmetric positive definite solve: sparse LU for small systems, pyamg's smoothed-aggregation
    multigrid as the preconditioner of conjugate gradients above 4000 unknowns."""
    if A.shape[0] <= 4000:
        return spla.spsolve(A.tocsc(), b)
    ml = pyamg.smoothed_aggregation_solver(A, symmetry="symmetric", max_coarse=100)
    x = ml.solve(b, tol=tol, maxiter=500, accel="cg")
    res = np.linalg.norm(b - A @ x) / max(np.linalg.norm(b), 1e-300)
    if not np.isfinite(res) or res > 1e-8:
        raise RuntimeError(f"steady diffusion solve did not converge (relative residual {res:.3g})")
    return x


def maxwell(solid_fraction, dim: int = 2):
    """Maxwell's effective diffusivity ratio for dilute impermeable cylinders (2-D) or spheres (3-D)."""
    phi = np.asarray(solid_fraction, float)
    return (1.0 - phi) / (1.0 + phi) if dim == 2 else 2.0 * (1.0 - phi) / (2.0 + phi)


def rayleigh_square_array(solid_fraction):
    """Rayleigh (1892): effective diffusivity ratio of a square array of impermeable cylinders."""
    phi = np.asarray(solid_fraction, float)
    return 1.0 - 2.0 * phi / (1.0 + phi - 0.3058 * phi**4)


def structure_from_csv(path, size) -> Structure:
    """Balls from a CSV file with a header naming the columns ``x, y[, z], radius`` (m); ``size``
    the box (m), the balls' coordinates within ``[0, size]``."""
    import csv

    size = np.atleast_1d(np.asarray(size, float))
    names = ["x", "y", "z"][: size.size] + ["radius"]
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        missing = [n for n in names if n not in (reader.fieldnames or [])]
        if missing:
            raise ValueError(f"{path}: missing column(s) {', '.join(missing)} (needs {', '.join(names)})")
        rows = []
        for k, row in enumerate(reader, start=2):
            try:
                rows.append([float(row[n]) for n in names])
            except (TypeError, ValueError):
                raise ValueError(f"{path}: line {k}: expected numbers in columns {', '.join(names)}") from None
    data = np.array(rows, float).reshape(-1, len(names))
    return Structure(data[:, :-1], data[:, -1], size)


def structure_from_run(snapshots, spacing: float, window: float = 0.5) -> Structure:
    """The solids of the last snapshot of a suspension run (``snapshots.h5``) as balls, one per
    rigid body (centre of its particles, radius the farthest particle plus half a spacing), in a
    cubic window centred on the solids: edge ``window`` times the extent of the body centres,
    in whole spacings; bodies whose centres lie in the window are kept."""
    import h5py

    try:
        with h5py.File(snapshots, "r") as f:
            keys = sorted(f["snapshots"])
            if not keys:
                raise ValueError(f"{snapshots}: no snapshots")
            g = f["snapshots"][keys[-1]]
            x, body = g["x"][()], g["body"][()]
    except (OSError, KeyError) as err:
        raise ValueError(f"{snapshots}: not a readable suspension snapshot file ({err})") from None
    ids = np.unique(body[body >= 0])
    if ids.size < 2:
        raise ValueError(f"{snapshots}: the run has {ids.size} solid bodies; a structure needs at least 2")
    centres = np.array([x[body == b].mean(axis=0) for b in ids])
    radii = np.array([np.max(np.linalg.norm(x[body == b] - c, axis=1)) + 0.5 * spacing for b, c in zip(ids, centres)])
    lo, hi = centres.min(axis=0), centres.max(axis=0)
    edge = max(4, int(window * float(np.min(hi - lo)) / spacing)) * spacing
    origin = 0.5 * (lo + hi) - 0.5 * edge
    local = centres - origin
    keep = np.all((local >= 0) & (local < edge), axis=1)
    return Structure(local[keep], radii[keep], np.full(x.shape[1], edge))
