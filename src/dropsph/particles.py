"""Particle state: one struct of arrays for every particle of a run."""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import numpy as np


class Phase(IntEnum):
    """Particle classes (small ints in ``Particles.phase`` and in the snapshots' ``phase``): liquid,
    solid, gas, gas held at the far-field vapour pressure (the porous layer's top), and liquid that
    has evaporated completely (no longer part of the model)."""

    LIQUID = 0
    SOLID = 1
    GAS = 2
    FIXED_GAS = 4
    REMOVED = 9


@dataclass
class Particles:
    """Struct of arrays: ``x`` (N, dim) m, ``m`` kg, ``rho`` kg m^-dim, ``T`` K, ``phase`` int8;
    ``spacing`` m; ``v`` (N, dim) m/s; ``body`` (N,) rigid-body index (-1: none).

    ``rho`` is the material density of fixed particles; the particle volume is ``V = m / rho``.
    """

    x: np.ndarray
    m: np.ndarray
    rho: np.ndarray
    T: np.ndarray
    phase: np.ndarray
    spacing: float
    v: np.ndarray | None = None
    body: np.ndarray | None = None

    def __post_init__(self):
        if self.v is None:
            self.v = np.zeros_like(self.x)
        if self.body is None:
            self.body = np.full(self.x.shape[0], -1, dtype=np.int64)

    @classmethod
    def from_arrays(cls, x, phase, spacing: float, T, density, mass=None, velocity=None, body=None) -> "Particles":
        """Build particles from positions (N, dim) m, phases (N,) or one phase, spacing m,
        temperature K and density kg/m^3 (scalars or (N,)); the mass defaults to ``rho l0^dim``."""
        x = np.array(x, dtype=float, ndmin=2)
        n, dim = x.shape
        if dim not in (1, 2, 3):
            raise ValueError(f"positions must have 1, 2 or 3 columns, got {dim}")
        if not spacing > 0:
            raise ValueError(f"spacing must be > 0 m, got {spacing}")
        phase = np.broadcast_to(np.asarray(phase, dtype=np.int8), (n,)).copy()
        rho = np.broadcast_to(np.asarray(density, float), (n,)).copy()
        T = np.broadcast_to(np.asarray(T, float), (n,)).copy()
        if np.any(rho <= 0) or np.any(T <= 0):
            raise ValueError("density and temperature must be > 0")
        m = rho * spacing**dim if mass is None else np.broadcast_to(np.asarray(mass, float), (n,)).copy()
        v = np.zeros_like(x) if velocity is None else np.broadcast_to(np.asarray(velocity, float), x.shape).copy()
        b = None if body is None else np.broadcast_to(np.asarray(body, np.int64), (n,)).copy()
        return cls(x=x, m=m, rho=rho, T=T, phase=phase, spacing=float(spacing), v=v, body=b)

    @property
    def n(self) -> int:
        return self.x.shape[0]

    @property
    def dim(self) -> int:
        return self.x.shape[1]

    @property
    def volume(self) -> np.ndarray:
        """Particle volumes ``m / rho`` [m^dim]."""
        return self.m / self.rho

    @property
    def liquid(self) -> np.ndarray:
        return self.phase == Phase.LIQUID

    @property
    def condensed(self) -> np.ndarray:
        """Liquid or solid (colour 1 of the CSF colour function)."""
        return (self.phase == Phase.LIQUID) | (self.phase == Phase.SOLID)

    def copy(self) -> "Particles":
        return Particles(self.x.copy(), self.m.copy(), self.rho.copy(), self.T.copy(), self.phase.copy(), self.spacing,
                         self.v.copy(), self.body.copy())
