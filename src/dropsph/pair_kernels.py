"""Compiled passes over the pair lists of :mod:`dropsph.neighbours`: each pair's geometry and
kernel values (paper eq 8), gradients, restriction to a subset of pairs, particles within reach
of a set, and connected groups.  Lengths in metres.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from .kernels import _dwdr, _w


@njit(cache=True, inline="always")
def einsum_dot(a0, a1, a2, b0, b1, b2, three):
    """``a . b`` of 2 or 3 components, summed in the order of numpy's einsum (``(a0 b0 + a2 b2) +
    a1 b1`` for three), so that a compiled pass equals the einsum expression it replaced to the bit."""
    if three:
        return (a0 * b0 + a2 * b2) + a1 * b1
    return a0 * b0 + a1 * b1


@njit(cache=True, inline="always")
def vector_difference_sums(f, i, vol, indptr, j, sign, xij, r, dwdr):
    """``raw[a, b] = sum_j V_j (f_j,a - f_i,a) (grad_i W_ij)_b`` (3, 3) for particle ``i`` of a
    vector field ``f`` (N, dim), mirror ghosts' components flipped by ``sign``: the difference-form
    gradient of each component, before the kernel correction; each pair's factor computed once."""
    dim = xij.shape[1]
    raw = np.zeros((3, 3))
    for k in range(indptr[i], indptr[i + 1]):
        fac = vol[j[k]] * dwdr[k] / (r[k] if r[k] > 0 else np.inf)
        for a in range(dim):
            diff = (f[j[k], a] * sign[k, a] - f[i, a]) * fac
            for b in range(dim):
                raw[a, b] += diff * xij[k, b]
    return raw


@njit(cache=True, parallel=True)
def _pair_geometry(x, xall, indptr, jext, h, dim, xij, r, w, dwdr, source, sign_all, j_out, sign_out, i_out, signs,
                   sources):
    """Each pair's ``x_ij``, ``r``, ``W``, ``dW/dr`` and row ``i``; with ``signs`` its mirror signs,
    with ``sources`` its source index (without ghosts that is ``jext`` itself)."""
    n = indptr.shape[0] - 1
    for i in prange(n):
        for k in range(indptr[i], indptr[i + 1]):
            j = jext[k]
            s = 0.0
            for a in range(dim):
                d = x[i, a] - xall[j, a]
                xij[k, a] = d
                s += d * d
                if signs:
                    sign_out[k, a] = sign_all[j, a]
            rr = np.sqrt(s)
            r[k] = rr
            w[k] = _w(rr, h, dim)
            dwdr[k] = _dwdr(rr, h, dim)
            if sources:
                j_out[k] = source[j]
            i_out[k] = i


@njit(cache=True, parallel=True)
def _gradients(xij, r, dwdr, out):
    for k in prange(r.size):
        f = dwdr[k] / r[k] if r[k] > 0 else 0.0
        for a in range(xij.shape[1]):
            out[k, a] = xij[k, a] * f


@njit(cache=True, parallel=True)
def _both_active(indptr, j, active, keep):
    for i in prange(indptr.size - 1):
        for k in range(indptr[i], indptr[i + 1]):
            keep[k] = active[i] and active[j[k]]


@njit(cache=True, parallel=True)
def _kept_per_row(indptr, keep, counts):
    for i in prange(indptr.size - 1):
        c = 0
        for k in range(indptr[i], indptr[i + 1]):
            c += keep[k]
        counts[i + 1] = c


@njit(cache=True, parallel=True)
def _copy_kept(indptr, keep, out_ptr, j, jext, ii, xij, r, w, dwdr, j2, jext2, ii2, xij2, r2, w2, dwdr2):
    dim = xij.shape[1]
    for i in prange(indptr.size - 1):
        q = out_ptr[i]
        for k in range(indptr[i], indptr[i + 1]):
            if keep[k]:
                j2[q], jext2[q], ii2[q], r2[q], w2[q], dwdr2[q] = j[k], jext[k], ii[k], r[k], w[k], dwdr[k]
                for a in range(dim):
                    xij2[q, a] = xij[k, a]
                q += 1


@njit(cache=True, parallel=True)
def _reach(indptr, j, mask, out):
    for i in prange(indptr.size - 1):
        hit = mask[i]
        k = indptr[i]
        while not hit and k < indptr[i + 1]:
            hit = mask[j[k]]
            k += 1
        out[i] = hit


@njit(cache=True)
def _root(parent, a):
    while parent[a] != a:
        parent[a] = parent[parent[a]]  # path halving
        a = parent[a]
    return a


@njit(cache=True)
def _group_labels(indptr, j, present, labels):
    """Union-find over the pairs with both ends ``present``; ``labels`` numbered in the order of
    each group's smallest index (as scipy.sparse.csgraph.connected_components numbers them).
    Returns the number of groups."""
    n = indptr.size - 1
    parent = np.arange(n)
    for i in range(n):
        if not present[i]:
            continue
        for k in range(indptr[i], indptr[i + 1]):
            c = j[k]
            if present[c]:
                a, b = _root(parent, i), _root(parent, c)
                if a != b:
                    if a < b:
                        parent[b] = a
                    else:
                        parent[a] = b
    count = 0
    for i in range(n):
        r = _root(parent, i)
        if r == i:
            labels[i] = count
            count += 1
        else:
            labels[i] = labels[r]  # the root is the group's smallest index, labelled before i
    return count
