"""Vapour pressure models of the evaporating liquid at the surface (paper eq 15).

Each model is a callable ``p_v(T)`` returning pascal for temperatures in kelvin (arrays work).
``Antoine`` is the default for water, ``IAPWS`` the reference equation through CoolProp, and
``Raoult`` scales a pure-component model by the liquid mole fraction of the solvent (ideal
mixture, the paper's suggestion for mixtures).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..properties import saturation_pressure_iapws


@dataclass(frozen=True)
class Antoine:
    """``log10(p / bar) = A - B / (T + C)``, T in K.

    Defaults: water, 255.9-373 K (Stull 1947, as tabulated in the NIST Chemistry WebBook);
    within 2.5 % of IAPWS-95 over 283-370 K (tested).
    """

    A: float = 4.6543
    B: float = 1435.264
    C: float = -64.848

    def __call__(self, T_K):
        return 1e5 * 10.0 ** (self.A - self.B / (np.asarray(T_K, float) + self.C))


@dataclass(frozen=True)
class IAPWS:
    """Saturation pressure of water from IAPWS-95 (CoolProp)."""

    def __call__(self, T_K):
        return saturation_pressure_iapws(T_K)


@dataclass(frozen=True)
class Raoult:
    """Ideal mixture (Raoult's law): ``p_v = x_solvent * p_sat(T)``."""

    pure: object
    mole_fraction: float = 1.0

    def __call__(self, T_K):
        return self.mole_fraction * self.pure(T_K)


def partial_pressure(relative_humidity: float, T_K: float, saturation) -> float:
    """Vapour partial pressure [Pa] of a gas at ``T_K`` [K] of ``relative_humidity`` (0-1), over the
    pure liquid's saturation-pressure model ``saturation(T)``: ``RH p_sat(T)``.  The one conversion
    of a relative humidity, used by the surface law (eq 15) and the porous layer's far field."""
    return relative_humidity * float(saturation(T_K))
