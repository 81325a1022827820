"""Verlet neighbour lists (Verlet 1967): the pairs of :func:`dropsph.neighbours.build_pairs`
kept between steps of moving particles.

Candidates within ``2 h + skin`` (with their mirror and periodic images) are searched once and
reused while no particle has moved more than ``skin / 2``; each call keeps the candidates
closer than ``2 h`` at the new positions in the cell search's order (by cell key, then index),
so a list equals a fresh search's field by field.  Lengths m.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from .neighbours import (Boundaries, PairList, _cell_grid, _cell_keys, _closer, _pair_list, make_ghosts, neighbour_lists,
                         padded3)

_IMAGE_BITS = 10  # a ghost's image code has one bit per mirror plane and two per periodic axis (at most 9)


@njit(cache=True, parallel=True)
def _verlet_rows(x3, cand_ptr, cand, r2max, keys, present, fill, indptr, out_j):
    """The candidates ``cand`` (indices into ``x3``, -1: no such point now) of each of the first
    rows that are closer than ``sqrt(r2max)``, in the order of the cell search (by cell key,
    then index), both ends ``present``; counts to ``indptr[i + 1]`` without ``fill``."""
    n = cand_ptr.size - 1
    for i in prange(n):
        cnt = 0
        start = indptr[i] if fill else 0
        for k in range(cand_ptr[i], cand_ptr[i + 1] if present[i] else cand_ptr[i]):
            j = cand[k]
            if j < 0 or not present[j]:
                continue
            if _closer(x3, i, j, r2max):
                if fill:
                    q = start + cnt
                    while q > start and _before(keys, j, out_j[q - 1]):
                        out_j[q] = out_j[q - 1]
                        q -= 1
                    out_j[q] = j
                cnt += 1
        if not fill:
            indptr[i + 1] = cnt


@njit(cache=True)
def _before(keys, a, b):
    """Whether point ``a`` comes before point ``b`` in a cell search: by cell key, then index."""
    return keys[a] < keys[b] or (keys[a] == keys[b] and a < b)


@njit(cache=True, parallel=True)
def _sort_rows(indptr, jext, keys):
    """Each row of ``jext`` sorted in place into cell-search order (insertion sort)."""
    for i in prange(indptr.size - 1):
        for k in range(indptr[i] + 1, indptr[i + 1]):
            v = jext[k]
            q = k
            while q > indptr[i] and _before(keys, v, jext[q - 1]):
                jext[q] = jext[q - 1]
                q -= 1
            jext[q] = v


class VerletList:
    """Neighbour pairs within ``2 h`` kept between calls (a Verlet list, Verlet 1967): the
    candidates within ``2 h + skin``, with their mirror and periodic images, are searched once
    and reused while no particle has moved more than ``skin / 2`` from where they were searched
    (then no pair can have entered the ``2 h`` sphere unseen); each call keeps the candidates
    closer than ``2 h`` at the new positions.  :meth:`pairs` returns exactly what
    :func:`build_pairs` returns (the same pairs in the same order with the same geometry, so
    results do not depend on when the list was rebuilt; tests).  ``h``, ``skin`` m;
    ``rebuilds`` counts the searches."""

    def __init__(self, h: float, boundaries: Boundaries = Boundaries(), skin: float | None = None):
        self.h, self.boundaries = float(h), boundaries
        self.skin = 0.3 * self.h if skin is None else float(skin)
        if not self.skin > 0:
            raise ValueError(f"VerletList.skin: must be > 0 m, got {self.skin}")
        self.rebuilds, self.calls = 0, 0
        self._ref = None

    def _search(self, x):
        g = make_ghosts(x, self.boundaries, 2.0 * self.h + self.skin)
        indptr, jext = neighbour_lists(g.x, 2.0 * self.h + self.skin, x.shape[0])
        # candidates in the order of a 2h cell search at these positions, so that the lists of
        # the next calls, which must be in that order, come nearly sorted
        near = make_ghosts(x, self.boundaries, 2.0 * self.h)
        lo, size, nc = _cell_grid(padded3(near.x), 2.0 * self.h, near.x.shape[0])
        _sort_rows(indptr, jext, _cell_keys(padded3(g.x), lo, size, nc))
        key = (g.source << _IMAGE_BITS) | g.image
        cand_key, real = key[jext], jext < x.shape[0]
        # the real candidates' indices do not change until the next search; ghosts' are looked up per call
        self._ref = (x.copy(), indptr, cand_key, real, np.where(real, cand_key >> _IMAGE_BITS, -1), bool(np.all(real)))
        self.rebuilds += 1

    def pairs(self, x: np.ndarray, active: np.ndarray | None = None) -> PairList:
        """The pairs of :func:`build_pairs` ``(x, h, boundaries, active)``."""
        x = np.ascontiguousarray(x, dtype=float)
        n, dim = x.shape
        self.calls += 1
        ref = self._ref
        if ref is None or ref[0].shape != x.shape or (n and np.max(np.sum((x - ref[0]) ** 2, axis=1)) > 0.25 * self.skin ** 2):
            self._search(x)
        _, cand_ptr, cand_key, real, cand, all_real = self._ref
        g = make_ghosts(x, self.boundaries, 2.0 * self.h)
        if not all_real:
            cand = cand.copy()
            # a ghost candidate is the ghost of today's set with the same source and image, if any
            gkey = (g.source[n:] << _IMAGE_BITS) | g.image[n:]
            order = np.argsort(gkey)
            known = gkey[order]
            wanted = cand_key[~real]
            at = np.minimum(np.searchsorted(known, wanted), max(known.size - 1, 0))
            found = np.zeros(wanted.size, bool) if known.size == 0 else known[at] == wanted
            cand[~real] = np.where(found, n + order[at] if known.size else -1, -1)
        m = g.x.shape[0]
        x3 = padded3(g.x)
        r_cut = 2.0 * self.h
        if m:
            lo, size, nc = _cell_grid(x3, r_cut, m)
            keys = _cell_keys(x3, lo, size, nc)
        else:
            keys = np.zeros(0, np.int64)
        present = np.ones(m, bool) if active is None else np.asarray(active, bool)[g.source]
        indptr = np.zeros(n + 1, dtype=np.int64)
        _verlet_rows(x3, cand_ptr, cand, r_cut * r_cut, keys, present, False, indptr, np.zeros(0, np.int64))
        np.cumsum(indptr, out=indptr)
        jext = np.empty(indptr[-1], dtype=np.int64)
        _verlet_rows(x3, cand_ptr, cand, r_cut * r_cut, keys, present, True, indptr, jext)
        return _pair_list(x, g, indptr, jext, self.h, self.boundaries, None)
