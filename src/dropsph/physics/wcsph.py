"""Weakly compressible SPH for the gas phase (paper eq 19-21) with boundary particles after Adami,
Hu & Adams (2012), J. Comput. Phys. 231, 7057.

The paper moves its gas particles "using the weakly incompressible technique with liquids and
solids being solid boundaries".  Gas particles carry density by the continuity equation
``d rho_i/dt = sum_j m_j (v_i - v_j) . grad_i W_ij``, pressure from the Tait equation (eq 21 with
the stiffness ``rho0 c_s^2 / gamma``; the paper prints ``rho0 c_s / gamma``, DESIGN erratum 2)

    p = rho0 c_s^2 / gamma ((rho / rho0)^gamma - 1),

momentum from eq 19 (symmetric pressure gradient) and eq 20 (viscosity) plus a body force.
Boundary particles (liquid, solid or wall, held in place here) take the pressure extrapolated from
the gas around them (Adami et al. 2012, eq 27), ``p_w = (sum_f p_f W_wf + (g - a_w) . sum_f
rho_f r_wf W_wf) / sum_f W_wf`` with ``a_w = 0`` for boundaries at rest, and the density of that
pressure by the inverse equation of state; their velocity is zero.  Time stepping: kick-drift-kick
(velocity Verlet), ``dt <= 0.25 h / (c_s + |v|max)`` and the viscous limit.  SI units.
"""

from __future__ import annotations

import numpy as np

from ..kernels import smoothing_length
from ..neighbours import Boundaries, build_pairs
from .momentum import pressure_acceleration, viscous_acceleration
from .projection import divergence


def tait_pressure(rho, rho0: float, sound_speed: float, gamma: float = 7.0):
    """Eq 21 [Pa] for density ``rho`` [kg m^-dim]: ``rho0 c_s^2 / gamma ((rho/rho0)^gamma - 1)``."""
    return rho0 * sound_speed**2 / gamma * ((np.asarray(rho, float) / rho0) ** gamma - 1.0)


def tait_density(p, rho0: float, sound_speed: float, gamma: float = 7.0):
    """Inverse of :func:`tait_pressure` [kg m^-dim]."""
    return rho0 * (1.0 + gamma * np.asarray(p, float) / (rho0 * sound_speed**2)) ** (1.0 / gamma)


class GasSolver:
    """Gas particles (``gas`` mask) moving among fixed boundary particles (the rest).

    ``x`` (N, dim) m, ``mass`` (N,) kg, ``rho0`` kg m^-dim, ``sound_speed`` m/s (chosen so that
    ``|v|max / c_s`` stays near 0.1: density changes within 1 %), ``viscosity`` Pa s, ``body_force``
    m s^-2, ``spacing`` m.
    """

    def __init__(self, x, mass, gas, spacing: float, rho0: float, sound_speed: float, viscosity: float,
                 body_force=None, boundaries: Boundaries = Boundaries(), cutoff_spacings: float = 3.1,
                 gamma: float = 7.0):
        self.x = np.array(x, float)
        n, dim = self.x.shape
        self.m = np.broadcast_to(np.asarray(mass, float), (n,)).copy()
        self.gas = np.asarray(gas, bool).copy()
        self.v = np.zeros_like(self.x)
        self.rho = np.full(n, float(rho0))
        self.rho0, self.c, self.gamma = float(rho0), float(sound_speed), float(gamma)
        self.mu = float(viscosity)
        self.g = np.zeros(dim) if body_force is None else np.asarray(body_force, float)
        self.h = smoothing_length(spacing, cutoff_spacings)
        self.eta = 0.1 * self.h
        self.boundaries = boundaries
        self.t, self.steps = 0.0, 0
        self.p = np.zeros(n)
        self._pairs = None

    def __getstate__(self):
        state = self.__dict__.copy()
        state["_pairs"] = None  # rebuilt at the next step (deterministic search)
        return state

    def pairs_at(self, x):
        """Neighbour pairs at ``x``; the last list is kept, so the second half-kick of a step and
        the first of the next (same positions) share one search."""
        if self._pairs is None or not np.array_equal(self._pairs[0], x):
            self._pairs = (x.copy(), build_pairs(x, self.h, self.boundaries))
        return self._pairs[1]

    def _boundary_state(self, pairs):
        """Adami's extrapolated pressure and density on the boundary particles."""
        wall = ~self.gas
        keep = wall[pairs.i] & self.gas[pairs.j]
        i, j, w = pairs.i[keep], pairs.j[keep], pairs.w[keep]
        n = self.x.shape[0]
        total = np.bincount(i, w, minlength=n)
        num = np.bincount(i, w * self.p[j], minlength=n)
        # (g - a_w) . r_wf rho_f with r_wf = x_w - x_f = x_ij (boundaries at rest: a_w = 0)
        num += np.bincount(i, w * self.rho[j] * (pairs.xij[keep] @ self.g), minlength=n)
        pw = np.where(total > 0, num / np.where(total > 0, total, 1.0), 0.0)
        self.p = np.where(wall, pw, self.p)
        self.rho = np.where(wall, tait_density(np.maximum(self.p, -0.99 * self.rho0 * self.c**2 / self.gamma),
                                               self.rho0, self.c, self.gamma), self.rho)

    def _rates(self):
        pairs = self.pairs_at(self.x)
        self.p = np.where(self.gas, tait_pressure(self.rho, self.rho0, self.c, self.gamma), self.p)
        self._boundary_state(pairs)
        a = pressure_acceleration(self.p, self.m, self.rho, pairs)
        if self.mu > 0:
            a += viscous_acceleration(self.v, self.m, self.rho, self.mu, pairs, self.eta)
        a += self.g
        drho = -divergence(self.v, self.m, pairs)  # sum_j m_j (v_i - v_j) . grad_i W
        return np.where(self.gas[:, None], a, 0.0), np.where(self.gas, drho, 0.0)

    def stable_dt(self, cfl: float = 0.25, visc: float = 0.125) -> float:
        vmax = float(np.max(np.linalg.norm(self.v[self.gas], axis=1))) if np.any(self.gas) else 0.0
        dt = cfl * self.h / (self.c + vmax)
        nu = self.mu / self.rho0
        if nu > 0:
            dt = min(dt, visc * self.h**2 / nu)
        return dt

    def step(self, dt: float) -> None:
        """One kick-drift-kick step of ``dt`` [s]."""
        a, drho = self._rates()
        self.v += 0.5 * dt * a
        self.rho += 0.5 * dt * drho
        self.x = np.where(self.gas[:, None], self.x + dt * self.v, self.x)
        a, drho = self._rates()
        self.v += 0.5 * dt * a
        self.rho += 0.5 * dt * drho
        self.t += dt
        self.steps += 1
