"""Rigid suspended solids (Koshizuka et al. 1998, paper ref [14]; Shao 2009, ref [15]).

The solid particles move with the liquid in the predictor-corrector step; afterwards each body's
particle velocities are replaced by the body's rigid motion ``v_k = V + omega x (x_k - X)`` with
the body's centre of mass ``X``, velocity ``V = sum m_k v_k / M`` and angular velocity
``omega = I^-1 L`` from its angular momentum ``L = sum m_k (x_k - X) x v_k`` and inertia ``I``
about ``X``.  This conserves the body's linear and angular momentum exactly.  Positions are then
moved rigidly, ``x_k = X + R r_k`` with the body-frame offsets ``r_k`` and an exact rotation
``R``, so distances inside a body stay constant to round-off.  2-D and 3-D; SI units.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from ..pair_kernels import einsum_dot


def _cross(a, b):
    if a.shape[-1] == 2:
        return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return np.cross(a, b)


@njit(cache=True)
def _pairwise(a, s, n):
    """``a[s:s + n].sum()`` added in numpy's order (its pairwise summation: eight partial sums in
    blocks of up to 128), so that the compiled body sums equal numpy's to the bit."""
    if n < 8:
        res = 0.0
        for i in range(s, s + n):
            res += a[i]
        return res
    if n <= 128:
        r0, r1, r2, r3 = a[s], a[s + 1], a[s + 2], a[s + 3]
        r4, r5, r6, r7 = a[s + 4], a[s + 5], a[s + 6], a[s + 7]
        i = 8
        while i < n - n % 8:
            r0 += a[s + i]
            r1 += a[s + i + 1]
            r2 += a[s + i + 2]
            r3 += a[s + i + 3]
            r4 += a[s + i + 4]
            r5 += a[s + i + 5]
            r6 += a[s + i + 6]
            r7 += a[s + i + 7]
            i += 8
        res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
        while i < n:
            res += a[s + i]
            i += 1
        return res
    n2 = n // 2
    n2 -= n2 % 8
    return _pairwise(a, s, n2) + _pairwise(a, s + n2, n - n2)


@njit(cache=True)
def _moments(order, bounds, x, v, m, X, V, L, inertia, rel):
    """Per body ``b`` (particles ``order[bounds[b]:bounds[b + 1]]``): centre of mass ``X``,
    velocity ``V``, angular momentum ``L`` and inertia about ``X`` (2-D: ``L[b, 0]`` and
    ``inertia[b, 0, 0]``, scalars), and each particle's offset ``rel`` from its centre, summed in
    the order of the numpy expressions they replace (the same numbers)."""
    dim = x.shape[1]
    nb = bounds.size - 1
    buf = np.empty(order.size)
    buf2 = np.empty(order.size)
    for b in range(nb):
        s, e = bounds[b], bounds[b + 1]
        k = e - s
        for q in range(k):
            buf[s + q] = m[order[s + q]]
        M = _pairwise(buf, s, k)
        for a in range(dim):
            sx = 0.0
            sv = 0.0
            for q in range(k):
                p = order[s + q]
                sx += buf[s + q] * x[p, a]
                sv += buf[s + q] * v[p, a]
            X[b, a] = sx / M
            V[b, a] = sv / M
        for q in range(k):
            p = order[s + q]
            for a in range(dim):
                rel[s + q, a] = x[p, a] - X[b, a]
        if dim == 2:
            for q in range(k):
                p = order[s + q]
                w0 = v[p, 0] - V[b, 0]
                w1 = v[p, 1] - V[b, 1]
                buf2[s + q] = buf[s + q] * (rel[s + q, 0] * w1 - rel[s + q, 1] * w0)
            L[b, 0] = _pairwise(buf2, s, k)
            for q in range(k):
                buf2[s + q] = buf[s + q] * (rel[s + q, 0] * rel[s + q, 0] + rel[s + q, 1] * rel[s + q, 1])
            inertia[b, 0, 0] = _pairwise(buf2, s, k)
        else:
            for a in range(3):
                L[b, a] = 0.0
                for c in range(3):
                    inertia[b, a, c] = 0.0
            for q in range(k):
                p = order[s + q]
                r0, r1, r2 = rel[s + q, 0], rel[s + q, 1], rel[s + q, 2]
                w0, w1, w2 = v[p, 0] - V[b, 0], v[p, 1] - V[b, 1], v[p, 2] - V[b, 2]
                mb = buf[s + q]
                L[b, 0] += mb * (r1 * w2 - r2 * w1)
                L[b, 1] += mb * (r2 * w0 - r0 * w2)
                L[b, 2] += mb * (r0 * w1 - r1 * w0)
                rr = einsum_dot(r0, r1, r2, r0, r1, r2, True)
                for a in range(3):
                    for c in range(3):
                        t = rel[s + q, a] * rel[s + q, c]
                        inertia[b, a, c] += mb * ((rr * 1.0 - t) if a == c else (rr * 0.0 - t))


@njit(cache=True)
def _rigid_rows(order, bounds, V, omega, rel, v_new):
    """``v_new = V + omega x rel`` for every body particle (2-D: ``omega[b, 0]`` about z)."""
    dim = V.shape[1]
    for b in range(bounds.size - 1):
        for q in range(bounds[b], bounds[b + 1]):
            p = order[q]
            if dim == 2:
                o = omega[b, 0]
                v_new[p, 0] = V[b, 0] + o * -rel[q, 1]
                v_new[p, 1] = V[b, 1] + o * rel[q, 0]
            else:
                o0, o1, o2 = omega[b, 0], omega[b, 1], omega[b, 2]
                r0, r1, r2 = rel[q, 0], rel[q, 1], rel[q, 2]
                v_new[p, 0] = V[b, 0] + (o1 * r2 - o2 * r1)
                v_new[p, 1] = V[b, 1] + (o2 * r0 - o0 * r2)
                v_new[p, 2] = V[b, 2] + (o0 * r1 - o1 * r0)


@dataclass
class RigidBodies:
    """Bodies given by ``body`` (N,) ints (-1 for particles in no body); state per body:
    centre ``X`` (B, dim) m, rotation ``R`` (B, dim, dim), offsets ``offsets`` (N, dim) m."""

    body: np.ndarray
    X: np.ndarray
    R: np.ndarray
    offsets: np.ndarray

    @classmethod
    def from_particles(cls, x: np.ndarray, m: np.ndarray, body: np.ndarray) -> "RigidBodies":
        body = np.asarray(body, np.int64)
        nb = int(body.max()) + 1 if body.size and body.max() >= 0 else 0
        dim = x.shape[1]
        X = np.zeros((nb, dim))
        for b in range(nb):
            sel = body == b
            X[b] = np.sum(m[sel, None] * x[sel], axis=0) / np.sum(m[sel])
        offsets = np.where(body[:, None] >= 0, x - X[np.maximum(body, 0)], 0.0)
        return cls(body=body, X=X, R=np.repeat(np.eye(dim)[None], nb, axis=0), offsets=offsets)

    @property
    def count(self) -> int:
        return self.X.shape[0]

    def _index(self):
        """The particles sorted by body (stable) and where each body's run starts: ``(order,
        bounds)``, body ``b`` being ``order[bounds[b]:bounds[b + 1]]`` (computed once)."""
        cached = self.__dict__.get("_order")
        if cached is None or cached[1].size != self.count + 1:
            order = np.argsort(self.body, kind="stable")
            cached = self.__dict__["_order"] = (order, np.searchsorted(self.body[order], np.arange(self.count + 1)))
        return cached

    def members(self) -> list[np.ndarray]:
        """Each body's particle indices, ascending (computed once: bodies keep their particles)."""
        cached = self.__dict__.get("_members")
        if cached is None or len(cached) != self.count:
            order, bounds = self._index()
            cached = [order[bounds[b]:bounds[b + 1]] for b in range(self.count)]
            self.__dict__["_members"] = cached
        return cached

    def rigid_velocities(self, x, v, m):
        """Body velocities ``V`` (B, dim) and angular velocities ``omega`` (B,) in 2-D or (B, 3) in
        3-D from the particles' momenta; returns ``(V, omega, v_rigid)`` with the particle velocities
        replaced inside bodies (others unchanged).  One compiled pass over the bodies' particles
        (:func:`_moments`), the 3-D inertia tensors solved together."""
        dim = x.shape[1]
        order, bounds = self._index()
        B = self.count
        X, V = np.zeros((B, dim)), np.zeros((B, dim))
        L, inertia, rel = np.zeros((B, 3)), np.zeros((B, 3, 3)), np.zeros((order.size, dim))
        _moments(order, bounds, np.ascontiguousarray(x, float), np.ascontiguousarray(v, float),
                 np.ascontiguousarray(m, float), X, V, L, inertia, rel)
        if dim == 2:
            I2 = inertia[:, 0, 0]
            omega = np.where(I2 > 0, L[:, 0] / np.where(I2 > 0, I2, 1.0), 0.0)
            spin = omega[:, None]
        else:
            omega = np.zeros((B, 3))
            ok = np.linalg.det(inertia) > 0 if B else np.zeros(0, bool)
            if np.any(ok):
                omega[ok] = np.linalg.solve(inertia[ok], L[ok][:, :, None])[:, :, 0]
            spin = omega
        v_new = np.array(v, float, copy=True)
        _rigid_rows(order, bounds, V, np.ascontiguousarray(spin), rel, v_new)
        return V, omega, v_new

    def advance(self, V, omega, dt: float, x: np.ndarray, v: np.ndarray):
        """Move the bodies rigidly by ``dt`` [s]; returns positions ``X + R offsets`` and the rigid
        velocities ``V + omega x (x - X)`` at them for body particles (others unchanged)."""
        dim = x.shape[1]
        x_new, v_new = x.copy(), v.copy()
        for b, sel in enumerate(self.members()):
            self.X[b] = self.X[b] + V[b] * dt
            self.R[b] = _rotation(omega[b] * dt, dim) @ self.R[b]
            rel = self.offsets[sel] @ self.R[b].T
            x_new[sel] = self.X[b] + rel
            if dim == 2:
                v_new[sel] = V[b] + omega[b] * np.stack([-rel[:, 1], rel[:, 0]], axis=1)
            else:  # V + omega x rel, written out as np.cross computes it
                o, r0, r1, r2 = omega[b], rel[:, 0], rel[:, 1], rel[:, 2]
                v_new[sel] = V[b] + np.stack([o[1] * r2 - o[2] * r1, o[2] * r0 - o[0] * r2, o[0] * r1 - o[1] * r0], axis=1)
        return x_new, v_new


    def resolve_contacts(self, x, v, m, contact: float, fixed=None, iterations: int = 4):
        """Keep bodies from interpenetrating: particles of two different bodies (or of a body and a
        ``fixed`` particle) closer than ``contact`` [m] push their bodies apart along the line
        between them, shares by inverse mass, and the approaching normal velocity is removed by an
        equal and opposite impulse (a perfectly inelastic contact; linear momentum conserved).
        Eq 22's short-range repulsion alone cannot do this: between two rigid discs the attraction
        of the many pairs within the cut-off outweighs the repulsion of the few pairs below ``l0``.
        Returns corrected ``(x, v)``; the body centres are updated."""
        from scipy.spatial import cKDTree

        fixed = np.zeros(len(x), bool) if fixed is None else np.asarray(fixed, bool)
        owner = np.where(self.body >= 0, self.body, np.where(fixed, -2, -1))
        idx = np.flatnonzero(owner != -1)
        if idx.size == 0 or self.count == 0:
            return x, v
        mass = np.bincount(self.body[self.body >= 0], weights=m[self.body >= 0], minlength=self.count)
        inv = np.where(mass > 0, 1.0 / np.where(mass > 0, mass, 1.0), 0.0)
        x, v = x.copy(), v.copy()
        members = self.members()
        for _ in range(iterations):
            pairs = cKDTree(x[idx]).query_pairs(contact, output_type="ndarray")
            if pairs.size == 0:
                break
            a, b = idx[pairs[:, 0]], idx[pairs[:, 1]]
            oa, ob = owner[a], owner[b]
            keep = (oa != ob) & ((oa >= 0) | (ob >= 0))
            if not np.any(keep):
                break
            a, b, oa, ob = a[keep], b[keep], oa[keep], ob[keep]
            d = x[a] - x[b]
            r = np.linalg.norm(d, axis=1)
            overlap = contact - r
            # the deepest contact of each pair of bodies
            key = np.minimum(oa, ob) * (self.count + 2) + np.maximum(oa, ob)
            order = np.lexsort((-overlap, key))
            first = order[np.r_[True, key[order][1:] != key[order][:-1]]]
            for k in first:
                ia, ib = oa[k], ob[k]
                n = d[k] / r[k] if r[k] > 0 else np.eye(x.shape[1])[0]
                wa = inv[ia] if ia >= 0 else 0.0
                wb = inv[ib] if ib >= 0 else 0.0
                if wa + wb == 0.0:
                    continue
                shift = overlap[k] / (wa + wb)
                va = v[a[k]] if ia >= 0 else np.zeros_like(n)
                vb = v[b[k]] if ib >= 0 else np.zeros_like(n)
                approach = float(np.dot(va - vb, n))
                impulse = -approach / (wa + wb) if approach < 0 else 0.0
                for body_id, w, sign in ((ia, wa, 1.0), (ib, wb, -1.0)):
                    if body_id < 0:
                        continue
                    sel = members[body_id]
                    x[sel] += sign * w * shift * n
                    self.X[body_id] += sign * w * shift * n
                    v[sel] += sign * w * impulse * n
        return x, v


def _rotation(angle, dim):
    """Rotation matrix by ``angle`` (2-D: scalar rad; 3-D: rotation vector, Rodrigues)."""
    if dim == 2:
        c, s = np.cos(angle), np.sin(angle)
        return np.array([[c, -s], [s, c]])
    theta = float(np.linalg.norm(angle))
    if theta == 0.0:
        return np.eye(3)
    k = np.asarray(angle) / theta
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(theta) * K + (1 - np.cos(theta)) * (K @ K)
