"""Contact angle of the balanced continuum surface force on a fixed flat wall and on rigid discs (2-D).

With the balanced surface force of :mod:`dropsph.physics.capillarity` and a wall whose particles
take part in the projection (fixed particles, their surface-force term seen by the projection),
any circular cap is an equilibrium: the integral ``-sigma kappa n dA`` over a surface that ends
at a solid lacks the surface's line force at its end, so nothing sets the angle.  Young's
condition ``cos theta = cos theta_s`` (Young 1805) is the balance of that line force along the
wall; its unbalanced part ``sigma (cos theta_s - cos theta_d)`` per unit length (Huber, Keller,
Säckel et al., J. Comput. Phys. 310 (2016) 459, their contact-line force) drives the contact line.

Here it enters as what a sharp interface that meets the wall at ``theta_s`` has and the drop's
surface (at the dynamic angle ``theta_d``) lacks: a kink of the surface at the contact line, whose
curvature integrates to the turn of the tangent, ``integral kappa ds = theta_s - theta_d``
(Brackbill, Kothe & Zemach 1992 impose ``theta_s`` as the interface normal at the wall, which
makes the same kink).  The kink is a curvature, so it acts through the Laplace pressure of the
balanced force and the projection resists it as it resists any capillary pressure; a force put
on the contact-line particles directly is not resisted by their ``p = 0`` and ejects them.  Per
contact line:

1. the contact-line band: the free-surface liquid particles, each with at least
   ``min_neighbours`` liquid particles in its support (lone particles are left out), within
   ``band_width`` above the lowest of them within ``fit_radius`` (and within ``band`` of the
   wall);
2. the dynamic angle ``theta_d``: the circle of the local curvature (median of the free-surface
   curvature more than ``far`` above the wall within ``fit_radius``) fitted to the free-surface
   particle centres within ``fit_radius`` (Gauss-Newton for its centre ``c``; on a disc those
   of them that face the line's own side of the surface, so that the two sides of a neck or a
   tongue of liquid are not fitted with one circle), widened by half a
   spacing (centres lie about that deep below the surface), meets the wall plane at
   ``cos theta_d = -(c - x_w) . s / (rho + l0 / 2)``, ``s`` the wall's unit normal into the
   liquid, ``x_w`` a point of the plane;
3. each of the band's ``n_b`` particles gets the circle's curvature plus
   ``(theta_s - theta_d) / (n_b l0)`` (the kink, ``n_b l0`` the band's surface length in 2-D);
   on the wall ``n_b`` counts the band particles in the fit window, on a disc those of its own
   contact line (the band particles of that disc joined to it by steps under
   ``line_step_spacings``, two spacings): where a disc's two contact lines come within one fit
   window (a disc held by a narrow neck of liquid), counting both halved each line's kink and
   its pull on the disc;
4. the wall particles take the curvature of the liquid next to them (kernel average, spread
   into the wall layer by layer; deeper ones the liquid's mean), so that the wall under the
   contact line carries the same capillary pressure as the liquid there;
5. the contact line slips: the liquid particles of the band and those with a band particle in
   their support have no viscous coupling to the wall (no-slip elsewhere), the contact-line
   slip without which a moving contact line is pinned (Huber et al. 2016; Qian, Wang & Sheng
   2003).

On a rigid disc the height is the distance from its surface (the nearest solid surface of each
particle decides), a disc covered by liquid all round (none of its particles at the free surface)
has no contact line (a liquid film over it is not one: without this the film's surface, whose
circle does not meet the disc, took a kink of up to ``theta_s`` and pulled the film apart), the
fit window at most 1.5 disc radii, and the angle is that between the
liquid's circle (the liquid inside it for a positive curvature, outside for a negative one) and
the disc's where they meet.  A free body also takes the liquid surface's pull at its contact
lines, ``sigma t`` per contact line (``t`` the surface's tangent there, away from the body,
:meth:`Wetting.disc_forces`): the balanced force gives the surface's tension to the liquid as
its Laplace pressure only, and the end force of the surface, which a fixed wall absorbs, is what
moves a floating body (the solid's own surface tensions add no net force to a closed rigid body).

The angle of a drop (:meth:`Wetting.cap_angle`) is measured the same way on its cap (the circle fitted to
the free-surface particles more than two spacings above the wall).  2-D; SI units (lengths m,
curvature 1/m, angles in the arguments degrees).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from ..neighbours import PairList, within_reach


@dataclass
class Wetting:
    """Contact angle ``contact_angle_deg`` (0-180, measured in the liquid) on the solids: a fixed
    flat wall through ``wall_point`` (m) with unit normal ``wall_normal`` pointing into the liquid
    (``wall_point`` None: no wall), and rigid discs, whose centres and radii the solver sets
    (:meth:`set_discs`).  Lengths of the contact-line model (module docstring) in spacings; the
    fit window near a disc is at most ``1.5`` disc radii."""

    contact_angle_deg: float
    wall_point: tuple | None = (0.0, 0.0)
    wall_normal: tuple = (0.0, 1.0)
    band_spacings: float = 3.0
    band_width_spacings: float = 1.0
    fit_spacings: float = 10.0
    far_spacings: float = 3.0
    min_neighbours: int = 6
    line_step_spacings: float = 2.0

    def __post_init__(self):
        if not 0.0 < self.contact_angle_deg < 180.0:
            raise ValueError(f"contact angle: must be between 0 and 180 degrees, got {self.contact_angle_deg}")
        s = np.asarray(self.wall_normal, float)
        if s.shape != (2,) or not np.linalg.norm(s) > 0:
            raise ValueError("wall normal: must be a non-zero 2-D vector")
        self.normal = s / np.linalg.norm(s)
        self.point = None if self.wall_point is None else np.asarray(self.wall_point, float)
        self.centres, self.radii, self.exposed = np.zeros((0, 2)), np.zeros(0), np.zeros(0, bool)

    def __getstate__(self):
        """Checkpoint state: the settings and the discs, not the last step's contact lines and
        dynamic angles (each step computes them before it uses them)."""
        return {k: v for k, v in self.__dict__.items() if k not in ("dynamic_angles", "lines")}

    def set_discs(self, centres, radii, exposed=None) -> None:
        """The rigid discs' centres (B, 2) m and radii (B,) m (solid surface, half a spacing beyond
        the outer particle centres) and whether each is exposed to the gas (B,) bool (None: all
        are); a disc that is not (covered by liquid all round) has no contact line."""
        self.centres, self.radii = np.asarray(centres, float).reshape(-1, 2), np.asarray(radii, float)
        self.exposed = np.ones(len(self.radii), bool) if exposed is None else np.asarray(exposed, bool)

    def height(self, x, surface=None) -> np.ndarray:
        """Distance (N,) [m] of the positions ``x`` from their solid surface: ``surface`` (N,) -1 the
        wall plane (the default), ``b >= 0`` disc ``b``; inf for other values."""
        x = np.asarray(x, float)
        surface = np.full(len(x), -1) if surface is None else np.asarray(surface)
        out = np.full(len(x), np.inf)
        wall = surface == -1
        if self.point is not None and np.any(wall):
            out[wall] = (x[wall] - self.point) @ self.normal
        disc = surface >= 0
        if np.any(disc):
            out[disc] = np.linalg.norm(x[disc] - self.centres[surface[disc]], axis=1) - self.radii[surface[disc]]
        return out

    def nearest(self, x) -> tuple[np.ndarray, np.ndarray]:
        """The nearest solid surface of each position (N,) (-1 the wall, ``b`` disc ``b``) and the
        distance from it (N,) [m] (negative inside the solid)."""
        x = np.asarray(x, float)
        best = np.full(len(x), -1)
        dist = self.height(x, best) if self.point is not None else np.full(len(x), np.inf)
        for b in range(len(self.radii)):
            d = np.linalg.norm(x - self.centres[b], axis=1) - self.radii[b]
            closer = d < dist
            best[closer], dist[closer] = b, d[closer]
        return best, dist

    def contact_line(self, x, liquid, free, kappa, normal, spacing: float, pairs: PairList):
        """The free-surface curvature ``kappa`` (N,) [1/m] with the contact-line kink (steps 1-3 of
        the module docstring) and the band (N,) bool; ``normal`` (N, 2) the outward normals."""
        kappa = np.array(kappa, float)
        n = len(kappa)
        band = np.zeros(n, bool)
        count = np.bincount(pairs.i, weights=liquid[pairs.j].astype(float), minlength=pairs.n)
        cand = np.flatnonzero(free & liquid & (count >= self.min_neighbours))
        if cand.size < 4:
            return kappa, band
        xc, nc, step = x[cand], normal[cand], self.line_step_spacings * spacing
        surface, h = self.nearest(xc)
        tree = cKDTree(xc)
        radius = np.where(surface >= 0, np.minimum(self.fit_spacings * spacing, 1.5 * self.radii[np.maximum(surface, 0)]
                                                   if self.radii.size else np.inf), self.fit_spacings * spacing)
        near = [np.asarray(tree.query_ball_point(xc[a], r)) for a, r in enumerate(radius)]
        near = [hood[surface[hood] == surface[a]] for a, hood in enumerate(near)]
        width = self.band_width_spacings * spacing
        # the wall always has its contact lines, a disc only while exposed (set_discs runs first)
        lined = (surface < 0) | self.exposed[np.maximum(surface, 0)] if self.radii.size else surface < 0
        for a in np.flatnonzero((h < self.band_spacings * spacing) & lined):
            if h[a] < h[near[a]].min() + width:
                band[cand[a]] = True
        inband = np.flatnonzero(band[cand])
        line_size = _line_sizes(xc[inband], surface[inband], step)
        for k in np.flatnonzero(surface[inband] < 0):  # the wall: the window's band
            line_size[k] = np.count_nonzero(band[cand[near[inband[k]]]])
        theta_s = math.radians(self.contact_angle_deg)
        out = kappa.copy()
        self.dynamic_angles = {}  # band particle: its dynamic angle [deg] (diagnostics)
        self.lines = []  # on discs: (disc, contact point, the surface's tangent away from the disc, weight)
        for a, n_band in zip(inband, line_size):
            hood = near[a] if surface[a] < 0 else _own_side(a, near[a], xc, nc, step)
            far = hood[h[hood] > self.far_spacings * spacing]
            k_local = float(np.median(kappa[cand[far]])) if far.size else float(np.mean(kappa[cand[hood]]))
            sign = 1.0 if k_local >= 0 else -1.0
            rho = max(1.0 / max(abs(k_local), 1e-3 / spacing), 2.0 * spacing)  # the surface's circle, at most 1e3 spacings
            pts = xc[hood]
            start = pts.mean(axis=0) - sign * rho * _unit(nc[hood].sum(axis=0))
            c = _centre_of_radius(pts, rho - sign * 0.5 * spacing, start)
            theta_d = self._angle(c, rho, sign, int(surface[a]))
            self.dynamic_angles[int(cand[a])] = math.degrees(theta_d)
            if surface[a] >= 0:
                line = self._disc_line(c, rho, sign, int(surface[a]), xc[a])
                if line is not None:
                    self.lines.append((int(surface[a]), line[0], line[1], 1.0 / n_band))
            out[cand[a]] = sign / rho + (theta_s - theta_d) / (n_band * spacing)
        return out, band

    def _angle(self, centre, rho: float, sign: float, surface: int) -> float:
        """Angle [rad] in the liquid between the liquid's circle (centre, radius ``rho``, the liquid
        inside for ``sign`` +1 and outside for -1) and the solid surface where they meet."""
        if surface < 0:
            cos = -sign * float((centre - self.point) @ self.normal) / rho
        else:
            r2 = float(self.radii[surface])
            d2 = float(np.sum((centre - self.centres[surface]) ** 2))
            cos = sign * (rho * rho + r2 * r2 - d2) / (2.0 * rho * r2)
        return math.acos(float(np.clip(cos, -1.0, 1.0)))

    def _disc_line(self, centre, rho: float, sign: float, disc: int, near):
        """Where the liquid's circle meets disc ``disc`` (the intersection nearer ``near``) and the
        unit tangent of the liquid surface there pointing away from the disc; None if they do not meet."""
        c2, r2 = self.centres[disc], float(self.radii[disc])
        d = c2 - centre
        dist = float(np.linalg.norm(d))
        if not abs(rho - r2) < dist < rho + r2:
            return None
        along = (dist * dist + rho * rho - r2 * r2) / (2.0 * dist)
        e = d / dist
        perp = np.array([-e[1], e[0]]) * math.sqrt(max(rho * rho - along * along, 0.0))
        points = (centre + along * e + perp, centre + along * e - perp)
        point = min(points, key=lambda q: float(np.sum((q - near) ** 2)))
        n1 = sign * (point - centre) / rho
        t = np.array([-n1[1], n1[0]])
        if t @ (point - c2) < 0:
            t = -t
        return point, t

    def disc_forces(self, sigma: float) -> tuple[np.ndarray, np.ndarray]:
        """The pull of the liquid surface on each disc at its contact lines, ``sigma t`` per contact
        line (``t`` the surface's tangent there, away from the disc): forces (B, 2) [N/m] and
        torques about the centres (B,) [N]."""
        force = np.zeros((len(self.radii), 2))
        torque = np.zeros(len(self.radii))
        for disc, point, t, weight in self.lines:
            f = sigma * weight * t
            force[disc] += f
            r = point - self.centres[disc]
            torque[disc] += r[0] * f[1] - r[1] * f[0]
        return force, torque

    @staticmethod
    def wall_curvature(kappa, liquid, wall, pairs: PairList, layers: int = 4) -> np.ndarray:
        """Step 4: ``kappa`` (N,) with the solid (``wall``) particles given the kernel average of the
        values next to them, ``layers`` passes deep; the rest of the solids the liquid's mean."""
        out = np.array(kappa, float)
        out[wall] = float(np.mean(kappa[liquid])) if np.any(liquid) else 0.0
        known = np.asarray(liquid, bool).copy()
        for _ in range(layers):
            nb = known[pairs.j] & wall[pairs.i]
            num = np.bincount(pairs.i, weights=np.where(nb, pairs.w * out[pairs.j], 0.0), minlength=pairs.n)
            den = np.bincount(pairs.i, weights=np.where(nb, pairs.w, 0.0), minlength=pairs.n)
            new = wall & ~known & (den > 0)
            out[new] = num[new] / den[new]
            known |= new
        return out

    @staticmethod
    def slip(pairs: PairList, band, wall) -> np.ndarray:
        """Step 5: the pairs (nnz,) bool that keep their viscous coupling: all but those joining a
        solid (``wall``) particle to a band particle or to a liquid particle with a band particle in
        its support."""
        near = within_reach(pairs, band) & ~wall
        return ~((near[pairs.i] & wall[pairs.j]) | (wall[pairs.i] & near[pairs.j]))

    def cap_angle(self, x, liquid_free, spacing: float, above_spacings: float = 2.0) -> float:
        """Contact angle [deg] of a drop on the wall: the circle fitted (algebraically) to the
        free-surface liquid particles more than ``above_spacings`` above the wall, widened by half a
        spacing, against the wall plane; nan with fewer than 3 such particles."""
        pts = np.asarray(x, float)[liquid_free]
        pts = pts[self.height(pts) > above_spacings * spacing]
        if len(pts) < 3:
            return math.nan
        A = np.c_[pts, np.ones(len(pts))]
        coef = np.linalg.lstsq(A, -(pts**2).sum(axis=1), rcond=None)[0]
        c = -0.5 * coef[:2]
        rho = math.sqrt(max(float(c @ c - coef[2]), 0.0))
        return math.degrees(self._angle(c, rho + 0.5 * spacing, 1.0, -1))


def _joined(x, step: float, keep) -> np.ndarray:
    """Labels (P,) of the connected sets of the points ``x`` (P, 2) m joined by steps under
    ``step`` m, over the pairs (K, 2) of point indices for which ``keep(pairs)`` (K,) is true."""
    pairs = cKDTree(x).query_pairs(step, output_type="ndarray")
    pairs = pairs[keep(pairs)]
    graph = sp.coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(len(x), len(x)))
    return connected_components(graph, directed=False)[1]


def _line_sizes(x, surface, step: float) -> np.ndarray:
    """The number of particles (B,) in each band particle's contact line: the band particles at
    ``x`` (B, 2) m on the same solid (``surface`` (B,)) joined by steps under ``step`` m."""
    if len(x) == 0:
        return np.zeros(0, int)
    label = _joined(x, step, lambda pairs: surface[pairs[:, 0]] == surface[pairs[:, 1]])
    return np.bincount(label)[label]


def _own_side(a: int, hood, x, normal, step: float) -> np.ndarray:
    """The particles of ``hood`` (indices into ``x``, ``normal``) on particle ``a``'s side of the
    surface: those whose outward normal makes less than 90 degrees with the mean normal of ``a``'s
    own stretch of surface (the particles of ``hood`` joined to it by steps under ``step`` m
    between particles whose normals make less than 90 degrees).  Both sides of a neck or a
    tongue of liquid at a disc lie in the fit window, facing apart, and a circle fitted to both
    spans the neck instead of following either side; a flat or a curved surface on both sides of
    a disc faces one way and keeps both (one circle, and the longer arc to fit it to)."""
    hood = np.asarray(hood)
    if hood.size < 2:
        return hood
    n = normal[hood]
    label = _joined(x[hood], step, lambda pairs: np.einsum("ij,ij->i", n[pairs[:, 0]], n[pairs[:, 1]]) > 0.0)
    facing = n[label == label[np.flatnonzero(hood == a)[0]]].sum(axis=0)
    return hood[n @ facing > 0.0]


def _unit(v) -> np.ndarray:
    n = np.linalg.norm(v)
    return v / n if n > 0 else np.zeros_like(v)


def _centre_of_radius(pts, rho: float, start, iterations: int = 30) -> np.ndarray:
    """Centre of the circle of radius ``rho`` nearest (least squares) to the points, Gauss-Newton."""
    c = np.asarray(start, float).copy()
    for _ in range(iterations):
        d = pts - c
        r = np.maximum(np.linalg.norm(d, axis=1), 1e-300)
        step = np.linalg.lstsq(-d / r[:, None], -(r - rho), rcond=None)[0]
        c += step
        if np.linalg.norm(step) < 1e-9 * rho:
            break
    return c
