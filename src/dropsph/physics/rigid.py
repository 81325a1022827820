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


def _cross(a, b):
    if a.shape[-1] == 2:
        return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return np.cross(a, b)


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

    def members(self) -> list[np.ndarray]:
        """Each body's particle indices, ascending (computed once: bodies keep their particles)."""
        cached = self.__dict__.get("_members")
        if cached is None or len(cached) != self.count:
            order = np.argsort(self.body, kind="stable")
            bounds = np.searchsorted(self.body[order], np.arange(self.count + 1))
            cached = [order[bounds[b]:bounds[b + 1]] for b in range(self.count)]
            self.__dict__["_members"] = cached
        return cached

    def rigid_velocities(self, x, v, m):
        """Body velocities ``V`` (B, dim) and angular velocities ``omega`` (B,) in 2-D or (B, 3) in
        3-D from the particles' momenta; returns ``(V, omega, v_rigid)`` with the particle velocities
        replaced inside bodies (others unchanged)."""
        dim = x.shape[1]
        v_new = v.copy()
        V = np.zeros((self.count, dim))
        omega = np.zeros(self.count) if dim == 2 else np.zeros((self.count, 3))
        for b, sel in enumerate(self.members()):
            mb = m[sel]
            M = mb.sum()
            X = np.sum(mb[:, None] * x[sel], axis=0) / M
            rel = x[sel] - X
            V[b] = np.sum(mb[:, None] * v[sel], axis=0) / M
            if dim == 2:
                L = np.sum(mb * _cross(rel, v[sel] - V[b]))
                inertia = np.sum(mb * np.einsum("na,na->n", rel, rel))
                omega[b] = L / inertia if inertia > 0 else 0.0
                v_new[sel] = V[b] + omega[b] * np.stack([-rel[:, 1], rel[:, 0]], axis=1)
            else:
                L = np.sum(mb[:, None] * np.cross(rel, v[sel] - V[b]), axis=0)
                r2 = np.einsum("na,na->n", rel, rel)
                inertia = np.sum(mb[:, None, None] * (r2[:, None, None] * np.eye(3) - rel[:, :, None] * rel[:, None, :]), axis=0)
                omega[b] = np.linalg.solve(inertia, L) if np.linalg.det(inertia) > 0 else 0.0
                v_new[sel] = V[b] + np.cross(omega[b], rel)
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
            else:
                v_new[sel] = V[b] + np.cross(omega[b], rel)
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
