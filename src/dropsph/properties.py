"""Thermophysical properties of water and air (SI units), from CoolProp.

Liquid properties are evaluated once at a reference temperature (the paper's model keeps
``c_p`` constant, eq 11); the saturation pressure and latent heat of water are tabulated from
CoolProp (IAPWS-95) once and interpolated, so they are cheap on particle arrays.  The vapour
diffusivity in air follows Marrero & Mason (1972), J. Phys. Chem. Ref. Data 1, 3:
``D = 1.87e-10 T^2.072 / (p / 1 atm)`` m^2 s^-1 (280-450 K).

CoolProp's answers are kept in ``$DROPSPH_CACHE_DIR`` (default ``~/.cache/dropsph``; empty: not
kept), one file per CoolProp version, so that a process whose tables were made before does not
load CoolProp (3 s).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from functools import lru_cache, wraps
from importlib import metadata
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

R_GAS = 8.314462618  # J mol^-1 K^-1
MW_WATER = 0.018015268  # kg mol^-1
MW_AIR = 0.02896546  # kg mol^-1
P_ATM = 101325.0  # Pa
T_TABLE_MIN, T_TABLE_MAX = 273.16, 420.0  # K, range of the saturation tables


CACHE_ENV = "DROPSPH_CACHE_DIR"  # where CoolProp's answers are kept (default ~/.cache/dropsph; "" for none)


def _cache_file() -> Path | None:
    """The file of CoolProp's answers for the installed CoolProp version (None: not kept)."""
    root = os.environ.get(CACHE_ENV)
    if root is None:
        root = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "dropsph"
    if not str(root):
        return None
    try:
        version = metadata.version("CoolProp")
    except metadata.PackageNotFoundError:
        return None
    return Path(root) / f"coolprop-{version}.json"


class _Answers:
    """CoolProp's ``PropsSI`` answers, kept in a JSON file between processes: loading CoolProp
    takes about 3 s (it reads every fluid), its answers for the tables here take milliseconds.
    Floats are written by their shortest exact repr, so a kept answer is CoolProp's to the bit;
    a missing, unreadable or unwritable file only means CoolProp is asked again."""

    def __init__(self):
        self.path, self.known, self.new = None, None, {}

    def _load(self) -> None:
        self.path, self.known = _cache_file(), {}
        if self.path is not None:
            try:
                known = json.loads(self.path.read_text())
                self.known = {k: float(v) for k, v in known.items()} if isinstance(known, dict) else {}
            except (OSError, ValueError, TypeError, AttributeError):
                self.known = {}

    def __call__(self, *args) -> float:
        if self.known is None:
            self._load()
        key = json.dumps([a if isinstance(a, str) else float(a) for a in args])
        value = self.known.get(key)
        if value is None:
            from CoolProp.CoolProp import PropsSI as props

            value = self.known[key] = self.new[key] = float(props(*args))
        return value

    def keep(self) -> None:
        """Add the new answers to the file (merged with what other processes kept; atomic)."""
        if not self.new or self.path is None:
            self.new.clear()
            return
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            try:
                on_disk = json.loads(self.path.read_text())
            except (OSError, ValueError):
                on_disk = {}
            merged = {**(on_disk if isinstance(on_disk, dict) else {}), **self.new}
            tmp = self.path.with_name(f".{self.path.name}.{os.getpid()}")
            tmp.write_text(json.dumps(merged))
            os.replace(tmp, self.path)
        except OSError:
            pass
        self.new.clear()


PropsSI = _Answers()  # noqa: N816 - CoolProp's name; PropsSI(output, name1, value1, name2, value2, fluid)


def _kept(function):
    """``function``, keeping the answers CoolProp gave it (:meth:`_Answers.keep`) when it returns."""
    @wraps(function)
    def kept(*args, **kwargs):
        try:
            return function(*args, **kwargs)
        finally:
            PropsSI.keep()

    return kept


@dataclass(frozen=True)
class LiquidProperties:
    """Constant liquid properties: density kg/m^3, heat capacity J/(kg K), conductivity W/(m K), molar mass kg/mol."""

    density: float
    heat_capacity: float
    conductivity: float
    molar_mass: float = MW_WATER


@dataclass(frozen=True)
class GasProperties:
    """Gas properties at one state: density kg/m^3, c_p J/(kg K), conductivity W/(m K),
    viscosity Pa s, vapour diffusivity m^2/s, vapour heat capacity J/(kg K)."""

    density: float
    heat_capacity: float
    conductivity: float
    viscosity: float
    diffusivity: float
    vapour_heat_capacity: float


@lru_cache(maxsize=256)
@_kept
def water_liquid(T_K: float, p_Pa: float = P_ATM) -> LiquidProperties:
    """Liquid water at ``T_K`` [K] (kept below the boiling point at ``p_Pa``) from CoolProp."""
    T = min(float(T_K), PropsSI("T", "P", p_Pa, "Q", 0, "Water") - 0.01)
    return LiquidProperties(
        density=PropsSI("D", "T", T, "P", p_Pa, "Water"),
        heat_capacity=PropsSI("C", "T", T, "P", p_Pa, "Water"),
        conductivity=PropsSI("L", "T", T, "P", p_Pa, "Water"),
    )


AIR_T_MIN, AIR_T_MAX = 200.0, 600.0  # K, range of the air tables


@lru_cache(maxsize=16)
@_kept
def _air_tables(p_Pa: float):
    T = np.linspace(AIR_T_MIN, AIR_T_MAX, 161)
    cols = [[PropsSI(k, "T", t, "P", p_Pa, "Air") for t in T] for k in ("D", "C", "L", "V")]
    p_v = max(p_Pa * 0.02, 700.0)  # a low vapour partial pressure: superheated vapour c_p
    t_sat = PropsSI("T", "P", p_v, "Q", 1, "Water")
    cols.append([PropsSI("C", "T", max(t, t_sat + 0.5), "P", p_v, "Water") for t in T])
    return [CubicSpline(T, np.array(c)) for c in cols]


def air(T_K: float, p_Pa: float = P_ATM) -> GasProperties:
    """Dry-air properties (CoolProp pseudo-pure air, tabulated 200-600 K per pressure) at ``T_K`` [K], ``p_Pa`` [Pa]."""
    T = float(np.clip(T_K, AIR_T_MIN, AIR_T_MAX))
    rho, cp, lam, mu, cpv = (float(f(T)) for f in _air_tables(round(float(p_Pa), 0)))
    return GasProperties(density=rho, heat_capacity=cp, conductivity=lam, viscosity=mu,
                         diffusivity=float(vapour_diffusivity(T, p_Pa)), vapour_heat_capacity=cpv)


def vapour_diffusivity(T_K, p_Pa=P_ATM):
    """Binary diffusivity of water vapour in air [m^2/s], Marrero & Mason (1972)."""
    return 1.87e-10 * np.asarray(T_K, float) ** 2.072 / (np.asarray(p_Pa, float) / P_ATM)


@lru_cache(maxsize=1)
@_kept
def _saturation_tables():
    T = np.linspace(T_TABLE_MIN, T_TABLE_MAX, 300)
    p = np.array([PropsSI("P", "T", t, "Q", 0, "Water") for t in T])
    hv = np.array([PropsSI("H", "T", t, "Q", 1, "Water") - PropsSI("H", "T", t, "Q", 0, "Water") for t in T])
    return CubicSpline(T, np.log(p)), CubicSpline(T, hv)


def saturation_pressure_iapws(T_K):
    """Saturation pressure of water [Pa] (IAPWS-95 via CoolProp, spline in log p; 273.16-420 K)."""
    T = np.clip(np.asarray(T_K, float), T_TABLE_MIN, T_TABLE_MAX)
    return np.exp(_saturation_tables()[0](T))


def latent_heat(T_K):
    """Latent heat of vaporisation of water [J/kg] at ``T_K`` [K] (IAPWS-95 via CoolProp)."""
    T = np.clip(np.asarray(T_K, float), T_TABLE_MIN, T_TABLE_MAX)
    return _saturation_tables()[1](T)


@_kept
def boiling_point(p_Pa: float = P_ATM) -> float:
    """Saturation temperature of water at ``p_Pa`` [K]."""
    return PropsSI("T", "P", float(p_Pa), "Q", 0, "Water")


@lru_cache(maxsize=None)
@_kept
def water_surface_tension(T: float) -> float:
    """Surface tension of liquid water against its vapour [N/m] at ``T`` K (CoolProp, IAPWS 1994
    correlation; 0.07206 N/m at 298.15 K)."""
    return PropsSI("I", "T", float(T), "Q", 0, "Water")

