"""Diffusion-limited drying: vapour transport through gas particles, liquid particles turning into
gas (paper eq 16-17, Figure 4).

Particles stay on their lattice sites: solids (impermeable), liquid (water in pores, at the
saturation pressure of its temperature), gas (carrying the vapour partial pressure ``p_v``) and
fixed gas (a layer held at ``p_inf``, through which vapour leaves).  The drying is isothermal at
``T``.  Vapour diffuses by eq 16 among gas and liquid particles (harmonic mean of ``D``, zero on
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
state of the weakly compressible gas (:mod:`dropsph.physics.wcsph`, tested), so they are not moved
here.  Time stepping is explicit: ``dt <= 0.1 h^2 / D`` and no liquid particle may lose more
than its water in one step.  SI units; 2-D quantities per unit depth.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .kernels import smoothing_length
from .neighbours import Boundaries, build_pairs
from .operators import diffusion_rate, lattice_laplacian_factor
from .particles import Phase
from .properties import MW_WATER, R_GAS, saturation_pressure_iapws, vapour_diffusivity

FIXED_GAS = 4  # phase code of gas particles held at the far-field vapour pressure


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
    """Isothermal diffusion-limited drying of the particles ``x`` with ``phase`` (Phase values;
    ``FIXED_GAS`` for the fixed layer) on a lattice of ``spacing`` [m] (see the module docstring).

    ``T`` K; ``p_inf`` Pa, the vapour pressure of the fixed gas and the initial one of the gas;
    ``liquid_density`` kg m^-dim of the liquid's water (the drying-rate scaling); ``boundaries``
    (periodic sides, mirrors) as for the neighbour search; ``pressure`` Pa (total, for ``D``).
    """

    def __init__(self, x, phase, spacing: float, T: float, p_inf: float, liquid_density: float,
                 boundaries: Boundaries = Boundaries(), pressure: float = 101325.0, cutoff_spacings: float = 3.1):
        self.x = np.asarray(x, float)
        n, dim = self.x.shape
        self.phase = np.broadcast_to(np.asarray(phase, np.int64), (n,)).copy()
        known = (Phase.LIQUID, Phase.SOLID, Phase.GAS, FIXED_GAS)
        if not np.all(np.isin(self.phase, known)):
            raise ValueError("phases must be liquid, solid, gas or fixed gas")
        if not (T > 0 and p_inf >= 0 and liquid_density > 0 and spacing > 0):
            raise ValueError("T, liquid density and spacing must be > 0 and p_inf >= 0")
        self.T, self.spacing = float(T), float(spacing)
        self.p_sat = float(saturation_pressure_iapws(self.T))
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

    def rates(self) -> np.ndarray:
        """``dp_i/dt`` [Pa/s] of eq 16 for every particle (liquid at saturation, solids none)."""
        coef = np.where(self.phase == Phase.SOLID, 0.0, self.D)
        ones = np.ones(self.x.shape[0])
        f = np.where(self.phase == Phase.LIQUID, self.p_sat, self.p)
        return self.k * diffusion_rate(f, coef, ones, np.full(self.x.shape[0], self.vol), ones, self.pairs)

    def balance(self) -> WaterBalance:
        gas = self.phase == Phase.GAS
        return WaterBalance(float(self.m[self.phase == Phase.LIQUID].sum()), float(self.vol * self.c * self.p[gas].sum()),
                            float(self.left))

    def step(self, dt: float | None = None) -> float:
        """One explicit step (``dt`` capped as in the module docstring); returns the step taken [s]."""
        rate = self.rates()
        liquid = self.phase == Phase.LIQUID
        dm = self.vol * self.c * rate  # kg/s; negative on evaporating liquid
        dt = self.dt_max if dt is None else min(dt, self.dt_max)
        losing = liquid & (dm < 0)
        if np.any(losing):
            dt = min(dt, float(np.min(self.m[losing] / -dm[losing])))
        gas = self.phase == Phase.GAS
        fixed = self.phase == FIXED_GAS
        self.p = np.where(gas, self.p + dt * rate, self.p)
        self.m = np.where(liquid, self.m + dt * dm, self.m)
        self.left += dt * float(dm[fixed].sum())
        self.t += dt
        self.steps += 1
        empty = liquid & (self.m <= self.m_convert * (1.0 + 1e-12))
        if np.any(empty):
            self.phase[empty] = Phase.GAS
            self.p[empty] = self.m[empty] / (self.vol * self.c)
            self.m[empty] = 0.0
            self.converted_at[empty] = self.t
        return dt
