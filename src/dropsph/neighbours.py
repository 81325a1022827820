"""Fixed-radius neighbour search with cell-linked lists, plus mirror and periodic ghosts.

Conventions used across dropsph: for a pair ``(i, j)``, ``x_ij = x_i - x_j``,
``r_ij = |x_ij|``, ``e_ij = x_ij / r_ij`` and ``dW_ij = dW/dr (r_ij)``, so that
``grad_i W_ij = e_ij dW_ij`` (paper eq 6).

Neighbours are found in O(N) with a cell-linked list of cell size ``>= r_cut``.  Symmetry
planes and periodic directions are handled with ghost particles: copies of real particles
within ``r_cut`` of a boundary, placed on the other side.  A ghost carries the index of its
source particle and a sign per axis (-1 where it was mirrored), so scalar fields are read
from the source and vector fields flip the mirrored components.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import njit, prange

from .pair_kernels import _both_active, _copy_kept, _gradients, _group_labels, _kept_per_row, _pair_geometry, _reach


@dataclass(frozen=True)
class Boundaries:
    """Symmetry planes and periodic directions of a domain.

    ``mirror``: tuples ``(axis, position_m)`` of symmetry planes; particles must lie on one side.
    ``periodic``: tuples ``(axis, lo_m, hi_m)``; the period is ``hi - lo``.
    """

    mirror: tuple[tuple[int, float], ...] = ()
    periodic: tuple[tuple[int, float, float], ...] = ()


@dataclass
class Ghosts:
    """Real particles followed by ghosts: ``x`` (M, dim) m, ``source`` (M,), ``sign`` (M, dim);
    ``image`` (M,): which boundary copies made each point, one bit per copy in the order they
    are applied (0 for the real particles), so ``(source, image)`` names an image whatever the cut-off."""

    x: np.ndarray
    source: np.ndarray
    sign: np.ndarray
    n_real: int
    image: np.ndarray = None


def make_ghosts(x: np.ndarray, boundaries: Boundaries, r_cut: float) -> Ghosts:
    """Append mirror and periodic ghost particles within ``r_cut`` [m] of each boundary.

    Boundaries are applied one after another to the real particles and the ghosts made so
    far, so corners (e.g. the three planes of an octant) get all their images.
    """
    x = np.ascontiguousarray(x, dtype=float)
    n, dim = x.shape
    xs = x.copy()
    src = np.arange(n, dtype=np.int64)
    sgn = np.ones((n, dim))
    img = np.zeros(n, dtype=np.int64)
    bit = 1
    for axis, pos in boundaries.mirror:
        if not 0 <= axis < dim:
            raise ValueError(f"mirror axis {axis} outside 0..{dim - 1}")
        near = np.abs(xs[:, axis] - pos) < r_cut
        g = xs[near].copy()
        g[:, axis] = 2.0 * pos - g[:, axis]
        gs = sgn[near].copy()
        gs[:, axis] *= -1.0
        xs, src, sgn = np.vstack([xs, g]), np.concatenate([src, src[near]]), np.vstack([sgn, gs])
        img = np.concatenate([img, img[near] | bit])
        bit <<= 1
    for axis, lo, hi in boundaries.periodic:
        if not 0 <= axis < dim:
            raise ValueError(f"periodic axis {axis} outside 0..{dim - 1}")
        length = hi - lo
        if length < r_cut:
            raise ValueError(f"periodic length {length} m along axis {axis} is below the cut-off {r_cut} m")
        lo_near = xs[:, axis] - lo < r_cut
        hi_near = hi - xs[:, axis] < r_cut
        g_lo, g_hi = xs[lo_near].copy(), xs[hi_near].copy()
        g_lo[:, axis] += length
        g_hi[:, axis] -= length
        xs = np.vstack([xs, g_lo, g_hi])
        src = np.concatenate([src, src[lo_near], src[hi_near]])
        sgn = np.vstack([sgn, sgn[lo_near], sgn[hi_near]])
        img = np.concatenate([img, img[lo_near] | bit, img[hi_near] | (bit << 1)])
        bit <<= 2
    return Ghosts(x=xs, source=src, sign=sgn, n_real=n, image=img)


@njit(cache=True)
def _cell_grid(x3, r_cut, n):
    lo = np.empty(3)
    hi = np.empty(3)
    for a in range(3):
        lo[a] = x3[:, a].min()
        hi[a] = x3[:, a].max()
    size = r_cut
    # Enlarge cells when the box is sparse, so the cell array stays O(N).
    while True:
        nc = np.empty(3, dtype=np.int64)
        total = 1
        for a in range(3):
            nc[a] = int((hi[a] - lo[a]) / size) + 1
            total *= nc[a]
        if total <= 8 * n + 64:
            break
        size *= 1.5
    return lo, size, nc


@njit(cache=True)
def _cell_of(xa, lo, size, nc):
    c = int((xa - lo) / size)
    if c < 0:
        c = 0
    if c >= nc:
        c = nc - 1
    return c


@njit(cache=True)
def _cell_keys(x3, lo, size, nc):
    m = x3.shape[0]
    keys = np.empty(m, dtype=np.int64)
    for k in range(m):
        cx = _cell_of(x3[k, 0], lo[0], size, nc[0])
        cy = _cell_of(x3[k, 1], lo[1], size, nc[1])
        cz = _cell_of(x3[k, 2], lo[2], size, nc[2])
        keys[k] = (cx * nc[1] + cy) * nc[2] + cz
    return keys


@njit(cache=True)
def _bin(x3, lo, size, nc):
    m = x3.shape[0]
    keys = _cell_keys(x3, lo, size, nc)
    order = np.argsort(keys, kind="mergesort")
    ncell = nc[0] * nc[1] * nc[2]
    start = np.zeros(ncell + 1, dtype=np.int64)
    for k in range(m):
        start[keys[k] + 1] += 1
    for c in range(ncell):
        start[c + 1] += start[c]
    return order, start


@njit(cache=True, inline="always")
def _closer(x3, i, j, r2max):
    """Whether points ``i`` and ``j`` of ``x3`` are closer than ``sqrt(r2max)``."""
    d0 = x3[i, 0] - x3[j, 0]
    d1 = x3[i, 1] - x3[j, 1]
    d2 = x3[i, 2] - x3[j, 2]
    return d0 * d0 + d1 * d1 + d2 * d2 < r2max


@njit(cache=True, parallel=True)
def _search(x3, n_query, r_cut, lo, size, nc, order, start, fill, indptr, out_j):
    r2max = r_cut * r_cut
    for i in prange(n_query):
        cx = _cell_of(x3[i, 0], lo[0], size, nc[0])
        cy = _cell_of(x3[i, 1], lo[1], size, nc[1])
        cz = _cell_of(x3[i, 2], lo[2], size, nc[2])
        cnt = 0
        pos = indptr[i] if fill else 0
        for ax in range(max(cx - 1, 0), min(cx + 2, nc[0])):
            for ay in range(max(cy - 1, 0), min(cy + 2, nc[1])):
                for az in range(max(cz - 1, 0), min(cz + 2, nc[2])):
                    c = (ax * nc[1] + ay) * nc[2] + az
                    for s in range(start[c], start[c + 1]):
                        j = order[s]
                        if j == i:
                            continue
                        if _closer(x3, i, j, r2max):
                            if fill:
                                out_j[pos + cnt] = j
                            cnt += 1
        if not fill:
            indptr[i + 1] = cnt


def padded3(x: np.ndarray) -> np.ndarray:
    """``x`` (M, dim) as (M, 3) with zeros in the missing axes (the cell search's layout)."""
    x3 = np.zeros((x.shape[0], 3))
    x3[:, :x.shape[1]] = x
    return x3


def neighbour_lists(x: np.ndarray, r_cut: float, n_query: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """CSR neighbour lists: for each of the first ``n_query`` points, all other points within ``r_cut``.

    ``x`` has shape (M, dim) in metres.  Returns ``(indptr, j)``; the neighbours of point ``i``
    are ``j[indptr[i]:indptr[i + 1]]`` (indices into ``x``, excluding ``i`` itself).
    """
    x = np.asarray(x, dtype=float)
    m = x.shape[0]
    nq = m if n_query is None else int(n_query)
    x3 = padded3(x)
    if m == 0:
        return np.zeros(nq + 1, dtype=np.int64), np.zeros(0, dtype=np.int64)
    lo, size, nc = _cell_grid(x3, float(r_cut), m)
    order, start = _bin(x3, lo, size, nc)
    indptr = np.zeros(nq + 1, dtype=np.int64)
    dummy = np.zeros(0, dtype=np.int64)
    _search(x3, nq, float(r_cut), lo, size, nc, order, start, False, indptr, dummy)
    np.cumsum(indptr, out=indptr)
    out = np.empty(indptr[-1], dtype=np.int64)
    _search(x3, nq, float(r_cut), lo, size, nc, order, start, True, indptr, out)
    return indptr, out


def unit_signs(nnz: int, dim: int) -> np.ndarray:
    """The mirror signs (nnz, dim) of pairs without mirror ghosts: ones, as a read-only broadcast
    (nothing to write or to read per pair)."""
    return np.broadcast_to(np.ones(dim), (nnz, dim))


@dataclass
class PairList:
    """Neighbour pairs of the real particles in CSR form, with their geometry.

    ``indptr`` (N+1,); per pair: ``j`` source index (N-range), ``jext`` index into the
    ghost-extended set, ``sign`` (nnz, dim) mirror signs of ``j``, ``xij`` (nnz, dim) m,
    ``r`` (nnz,) m, ``w`` (nnz,) m^-dim, ``dwdr`` (nnz,) m^-(dim+1).  ``h`` m, ``dim``;
    ``boundaries``: the symmetry planes and periodic directions the ghosts stand for.  Without
    mirror planes every sign is 1 and ``sign`` is a read-only broadcast of ones (:func:`unit_signs`).
    """

    indptr: np.ndarray
    j: np.ndarray
    jext: np.ndarray
    sign: np.ndarray
    xij: np.ndarray
    r: np.ndarray
    w: np.ndarray
    dwdr: np.ndarray
    h: float
    dim: int
    i: np.ndarray = field(default=None)
    boundaries: Boundaries = field(default_factory=Boundaries)

    def __post_init__(self):
        if self.i is None:
            self.i = np.repeat(np.arange(self.indptr.size - 1), np.diff(self.indptr))

    @property
    def n(self) -> int:
        return self.indptr.size - 1

    @property
    def mirrored(self) -> bool:
        """Whether any pair is with a mirror ghost (some ``sign`` is -1)."""
        return bool(self.boundaries.mirror)

    def gradients(self) -> np.ndarray:
        """``grad_i W_ij`` per pair (nnz, dim) [m^-(dim+1)] (zero for coincident particles):
        ``x_ij dW/dr / r``, one compiled pass."""
        out = np.empty_like(self.xij)
        _gradients(self.xij, self.r, self.dwdr, out)
        return out

    def restrict(self, active: np.ndarray) -> "PairList":
        """The pairs whose both ends are ``active`` (N,) bool; rows of inactive particles become empty."""
        keep = np.empty(self.j.size, np.bool_)
        _both_active(self.indptr, self.j, np.ascontiguousarray(active, np.bool_), keep)
        return self.restrict_pairs(keep)

    def restrict_pairs(self, keep: np.ndarray) -> "PairList":
        """The pairs where ``keep`` (nnz,) bool is set, in their order (one compiled pass)."""
        keep = np.ascontiguousarray(keep, np.bool_)
        counts = np.zeros(self.n + 1, np.int64)
        _kept_per_row(self.indptr, keep, counts)
        indptr = np.cumsum(counts)
        nnz, dim = int(indptr[-1]), self.dim
        j, jext, i = np.empty(nnz, self.j.dtype), np.empty(nnz, self.jext.dtype), np.empty(nnz, self.i.dtype)
        xij, r, w, dwdr = np.empty((nnz, dim)), np.empty(nnz), np.empty(nnz), np.empty(nnz)
        sign = self.sign[keep] if self.mirrored else unit_signs(nnz, dim)
        _copy_kept(self.indptr, keep, indptr, self.j, self.jext, self.i, self.xij, self.r, self.w, self.dwdr, j, jext, i,
                   xij, r, w, dwdr)
        return PairList(indptr=indptr, j=j, jext=jext, sign=sign, xij=xij, r=r, w=w, dwdr=dwdr, h=self.h, dim=dim, i=i,
                        boundaries=self.boundaries)


def build_pairs(x: np.ndarray, h: float, boundaries: Boundaries = Boundaries(), active: np.ndarray | None = None) -> PairList:
    """All pairs within ``2 h`` among the particles at ``x`` (N, dim) [m], with ghosts of ``boundaries``.

    ``active`` (N,) bool excludes particles (e.g. removed ones) from every pair; the pair list
    keeps one (then empty) row per particle so that indices stay stable.
    """
    x = np.ascontiguousarray(x, dtype=float)
    g = make_ghosts(x, boundaries, 2.0 * h)
    indptr, jext = neighbour_lists(g.x, 2.0 * h, x.shape[0])
    return _pair_list(x, g, indptr, jext, h, boundaries, active)


def _pair_list(x, g: Ghosts, indptr, jext, h, boundaries, active) -> PairList:
    """The :class:`PairList` of the neighbour lists ``(indptr, jext)`` into ``g``: pairs with an
    inactive end dropped, geometry and kernel values computed."""
    n, dim = x.shape
    if active is not None and not np.all(active):
        rows = np.repeat(np.arange(n), np.diff(indptr))
        keep = active[rows] & active[g.source[jext]]
        jext = jext[keep]
        indptr = np.concatenate([[0], np.cumsum(np.bincount(rows[keep], minlength=n))]).astype(np.int64)
    nnz = jext.size
    xij = np.empty((nnz, dim))
    r = np.empty(nnz)
    w = np.empty(nnz)
    dwdr = np.empty(nnz)
    ghosts = g.x.shape[0] > n  # without ghosts every pair's source is its index
    j = np.empty(nnz, dtype=np.int64) if ghosts else jext
    mirrored = bool(boundaries.mirror)
    sign = np.empty((nnz, dim)) if mirrored else unit_signs(nnz, dim)
    i = np.empty(nnz, dtype=np.int64)
    _pair_geometry(x, g.x, indptr, jext, float(h), dim, xij, r, w, dwdr, g.source, np.ascontiguousarray(g.sign), j,
                   sign if mirrored else np.empty((0, dim)), i, mirrored, ghosts)
    return PairList(indptr=indptr, j=j, jext=jext, sign=sign, xij=xij, r=r, w=w, dwdr=dwdr, h=float(h), dim=dim, i=i,
                    boundaries=boundaries)


def within_reach(pairs: PairList, mask: np.ndarray) -> np.ndarray:
    """Particles (N,) bool in ``mask`` or with a ``mask`` particle in their support."""
    out = np.empty(pairs.n, np.bool_)
    _reach(pairs.indptr, pairs.j, np.ascontiguousarray(mask, np.bool_), out)
    return out


def connected_groups(pairs: PairList, present: np.ndarray) -> tuple[int, np.ndarray]:
    """The connected groups of the ``present`` (N,) particles: two are in one group when a chain of
    neighbour pairs (within the kernel support, mirror and periodic images included) joins them.
    Returns the number of groups and each particle's label (N,), numbered in the order of each
    group's smallest index; a particle that is not present is a group of its own (the labels of
    scipy.sparse.csgraph.connected_components, tests, by union-find over the pairs)."""
    labels = np.empty(pairs.n, np.int32)
    count = _group_labels(pairs.indptr, pairs.j, np.ascontiguousarray(present, np.bool_), labels)
    return int(count), labels
