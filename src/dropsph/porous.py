"""Diffusion-limited drying: vapour transport through gas particles, liquid particles turning into
gas (paper eq 16-17, Figure 4).

Particles stay on their lattice sites: solids (impermeable), liquid (water in pores, at the
saturation pressure of its temperature), gas (carrying the vapour partial pressure ``p_v``) and
fixed gas (``Phase.FIXED_GAS``, a layer held at ``p_inf``, through which vapour leaves).  The
drying is isothermal at ``T``.  Vapour diffuses by eq 16 among gas and liquid particles (harmonic mean of ``D``, zero on
solids; times the lattice factor of :func:`dropsph.operators.lattice_laplacian_factor`):

    dp_i/dt = 2 k sum_j V_j D_ij (p_i - p_j) / r_ij dW_ij/dr

and each liquid particle loses what its gas neighbours receive (eq 17), ``dm_i/dt = V_i
(dp_i/dt) MW / (R T)`` with ``p_i = p_sat(T)``; a fixed-gas particle's gain is counted as vapour
that left the domain.  The pair terms are antisymmetric, so water (liquid + vapour
``V p MW/(R T)`` in the gas + vapour that left) is conserved to round-off.  A liquid particle
whose water falls to the vapour its volume holds at saturation becomes a gas particle in place,
with ``p = m R T / (V MW)``: the conversion conserves water exactly.  The paper's drying-rate
scaling (its Figure 4 "was scaled again") is the ``liquid_density`` given to the liquid's water
(kg m^-dim; water's 998 is unscaled): a smaller value empties a particle faster.

Gas particles converted in place keep the lattice and the gas density uniform, which is a rest
state of the weakly compressible gas (:mod:`dropsph.physics.wcsph`); ``move_gas = True`` moves
them with it (liquid, solids and fixed gas as Adami boundaries; sound speed ``gas_sound_speed``,
viscosity ``0.1 c_s h``) and rebuilds the pairs when they move (tested: they stay at rest and the
drying is the same).  Time stepping is explicit: :meth:`VapourDrying.stable_dt` is ``0.1 h^2 / D``
(and the gas's limit), :meth:`VapourDrying.event_dt` the step in which the next liquid particle
would lose all its water.  SI units; 2-D quantities per unit depth.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .kernels import smoothing_length
from .lattice import box
from .neighbours import Boundaries, build_pairs
from .operators import diffusion_coefficients, lattice_laplacian_factor, pair_rate
from .particles import Phase
from .physics.wcsph import GasSolver
from .physics.vapour_pressure import IAPWS
from .properties import MW_AIR, MW_WATER, R_GAS, vapour_diffusivity

@dataclass
class WaterBalance:
    """Water [kg, per m of depth in 2-D]: ``liquid``, ``vapour`` (in the gas particles), ``left``
    (through the fixed gas), their ``total``."""

    liquid: float
    vapour: float
    left: float

    @property
    def total(self) -> float:
        return self.liquid + self.vapour + self.left


class VapourDrying:
    """Isothermal diffusion-limited drying of the particles ``x`` with ``phase`` (liquid, solid,
    gas, fixed gas) on a lattice of ``spacing`` [m] (see the module docstring).

    ``T`` K; ``p_inf`` Pa, the vapour pressure of the fixed gas and the initial one of the gas;
    ``liquid_density`` kg m^-dim of the liquid's water (the drying-rate scaling); ``boundaries``
    (periodic sides, mirrors) as for the neighbour search; ``pressure`` Pa (total, for ``D``);
    ``saturation``: the vapour-pressure model of the liquid (``saturation(T)`` Pa; IAPWS-95 by default).
    """

    def __init__(self, x, phase, spacing: float, T: float, p_inf: float, liquid_density: float,
                 boundaries: Boundaries = Boundaries(), pressure: float = 101325.0, cutoff_spacings: float = 3.1,
                 move_gas: bool = False, gas_sound_speed: float = 0.05, saturation=IAPWS()):
        self.x = np.asarray(x, float)
        n, dim = self.x.shape
        self.phase = np.broadcast_to(np.asarray(phase, np.int64), (n,)).copy()
        known = (Phase.LIQUID, Phase.SOLID, Phase.GAS, Phase.FIXED_GAS)
        if not np.all(np.isin(self.phase, known)):
            raise ValueError("phases must be liquid, solid, gas or fixed gas")
        if not (T > 0 and p_inf >= 0 and liquid_density > 0 and spacing > 0):
            raise ValueError("T, liquid density and spacing must be > 0 and p_inf >= 0")
        self.T, self.spacing = float(T), float(spacing)
        self.p_sat = float(saturation(self.T))
        if p_inf >= self.p_sat:
            raise ValueError(f"p_inf {p_inf} Pa must be below the saturation pressure {self.p_sat:.6g} Pa at {T} K")
        self.D = float(vapour_diffusivity(self.T, pressure))
        self.vol = spacing**dim
        self.c = MW_WATER / (R_GAS * self.T)  # vapour density per partial pressure, kg m^-3 Pa^-1
        self.p = np.where(self.phase == Phase.LIQUID, self.p_sat, float(p_inf))
        self.p = np.where(self.phase == Phase.SOLID, 0.0, self.p)
        self.m = np.where(self.phase == Phase.LIQUID, liquid_density * self.vol, 0.0)
        self.m_convert = self.vol * self.p_sat * self.c
        if liquid_density * self.vol <= self.m_convert:
            raise ValueError("liquid_density must exceed the saturated vapour density")
        self.h = smoothing_length(spacing, cutoff_spacings)
        self.pairs = build_pairs(self.x, self.h, boundaries)  # positions are fixed: one list
        self.k = lattice_laplacian_factor(dim, cutoff_spacings)
        self.left = 0.0
        self.t, self.steps = 0.0, 0
        self.dt_max = 0.1 * self.h**2 / self.D
        self.converted_at = np.full(n, np.nan)
        self.boundaries = boundaries
        self._coef = np.where(self.phase == Phase.SOLID, 0.0, self.D)  # solids never change phase
        self._c = None  # pair coefficients of eq 16 on the current pairs
        self._rate = None  # dp/dt of the current state
        self.gas_flow = None
        if move_gas:
            # the gas density of its total pressure; viscosity 0.1 c_s h (the role of an artificial viscosity)
            rho_g = pressure * MW_AIR / (R_GAS * self.T)
            self.gas_flow = GasSolver(self.x, rho_g * self.vol, self.phase == Phase.GAS, spacing, rho_g,
                                      gas_sound_speed, 0.1 * gas_sound_speed * self.h * rho_g,
                                      boundaries=boundaries, cutoff_spacings=cutoff_spacings)

    def __getstate__(self):
        """Checkpoint state: everything but the neighbour list and what follows from it, rebuilt
        from ``x`` on load."""
        state = self.__dict__.copy()
        state["pairs"] = state["_c"] = None
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)
        self.pairs = build_pairs(self.x, self.h, self.boundaries)

    def rates(self) -> np.ndarray:
        """``dp_i/dt`` [Pa/s] of eq 16 for every particle (liquid at saturation, solids none)."""
        if self._rate is None:
            if self._c is None:  # the coefficients change only when the pairs do
                n = len(self.x)
                ones = np.ones(n)
                self._c, _ = diffusion_coefficients(self._coef, ones, np.full(n, self.vol), ones, self.pairs,
                                                    scale=self.k)
            f = np.where(self.phase == Phase.LIQUID, self.p_sat, self.p)
            self._rate = pair_rate(f, self._c, self.pairs)
        return self._rate

    def balance(self) -> WaterBalance:
        gas = self.phase == Phase.GAS
        return WaterBalance(float(self.m[self.phase == Phase.LIQUID].sum()), float(self.vol * self.c * self.p[gas].sum()),
                            float(self.left))

    def stable_dt(self) -> float:
        """Explicit diffusion limit ``0.1 h^2 / D`` and, with moving gas, the gas's limit [s]."""
        return self.dt_max if self.gas_flow is None else min(self.dt_max, self.gas_flow.stable_dt())

    def event_dt(self) -> float:
        """The step [s] in which the first evaporating liquid particle would lose all its water."""
        dm = self.vol * self.c * self.rates()
        losing = (self.phase == Phase.LIQUID) & (dm < 0)
        return float(np.min(self.m[losing] / -dm[losing])) if np.any(losing) else np.inf

    def step(self, dt: float) -> None:
        """One explicit step of ``dt`` [s] (at most :meth:`event_dt`; see the module docstring)."""
        rate = self.rates()
        liquid = self.phase == Phase.LIQUID
        dm = self.vol * self.c * rate  # kg/s; negative on evaporating liquid
        gas = self.phase == Phase.GAS
        fixed = self.phase == Phase.FIXED_GAS
        self.p = np.where(gas, self.p + dt * rate, self.p)
        self.m = np.where(liquid, self.m + dt * dm, self.m)
        self.left += dt * float(dm[fixed].sum())
        self.t += dt
        self.steps += 1
        self._rate = None
        empty = liquid & (self.m <= self.m_convert * (1.0 + 1e-12))
        if np.any(empty):
            self.phase[empty] = Phase.GAS
            self.p[empty] = self.m[empty] / (self.vol * self.c)
            self.m[empty] = 0.0
            self.converted_at[empty] = self.t
        if self.gas_flow is not None:
            g = self.gas_flow
            if np.any(empty):  # new gas at the gas's reference density, at rest
                g.rho[empty], g.v[empty] = g.rho0, 0.0
            g.gas = self.phase == Phase.GAS
            g.step(dt)
            if not np.array_equal(g.x, self.x):
                self.x = g.x.copy()
                self.pairs = g.pairs_at(self.x)
                self._c = None


@dataclass
class PorousLayer:
    """Figure 4's layer: ``x`` (N, 2) m, ``phase``, ``side`` (N,) 0 = large pores (left half), 1 =
    small pores (right half), -1 outside the porous region; ``width`` and ``depth`` of the porous
    region (its upper face at y = depth) and the lattice ``spacing``, m."""

    x: np.ndarray
    phase: np.ndarray
    side: np.ndarray
    width: float
    depth: float
    spacing: float


def porous_layer(spacing: float, width_spacings: int = 48, depth_spacings: int = 32, gas_spacings: int = 8,
                 radii_spacings=(2.0, 3.0), pitch_large_spacings: float = 10.0, pitch_small_spacings: float = 6.0,
                 wall_spacings: int = 3) -> PorousLayer:
    """The porous layer of the paper's Figure 4 on a lattice of ``spacing`` [m]: fixed solid discs
    (radii cycling through ``radii_spacings`` in a checkerboard) on square lattices of two pitches,
    larger pores on the left half, liquid in every pore, solid walls of ``wall_spacings`` layers at
    the bottom, left and right, gas above the layer and three layers of fixed gas at the top."""
    l0 = spacing
    W, H, G, wl = width_spacings * l0, depth_spacings * l0, gas_spacings * l0, wall_spacings * l0
    x = box((-wl, -wl), (W + wl, H + G + 3 * l0), l0)
    px, py = x[:, 0], x[:, 1]
    phase = np.full(len(x), Phase.LIQUID, np.int64)
    side = np.where(px < 0.5 * W, 0, 1)
    porous = (px > 0) & (px < W) & (py > 0) & (py < H)
    for s, pitch in ((0, pitch_large_spacings * l0), (1, pitch_small_spacings * l0)):
        x0 = 0.0 if s == 0 else 0.5 * W
        nx = int(np.floor(0.5 * W / pitch))
        ny = int(np.floor(H / pitch))
        off_x = x0 + 0.5 * (0.5 * W - nx * pitch) + 0.5 * pitch
        off_y = 0.5 * (H - ny * pitch) + 0.5 * pitch
        for a in range(nx):
            for b in range(ny):
                c = np.array([off_x + a * pitch, off_y + b * pitch])
                r = radii_spacings[(a + b) % len(radii_spacings)] * l0
                phase[(np.sum((x - c) ** 2, axis=1) <= r * r) & porous] = Phase.SOLID
    phase[(py < 0) | (px < 0) | (px > W)] = Phase.SOLID  # walls
    phase[(py > H) & (px > 0) & (px < W)] = Phase.GAS
    phase[(py > H + G) & (px > 0) & (px < W)] = Phase.FIXED_GAS
    side = np.where(porous, side, -1)
    return PorousLayer(x, phase, side, float(W), float(H), float(l0))
