"""1-D reference drying model: a spherically symmetric droplet or a flat basin (slab).

Finite volumes on a grid that moves with the surface (``xi = r / R(t)``, cells refined towards the
surface).  Inside, heat conduction ``rho c dT/dt = div(lambda grad T)`` (paper eq 10); at the
surface the same law as the SPH model, :class:`~dropsph.physics.transfer.TransferLaw` (eq 14 with
latent heat, eq 15).  The surface recedes (or grows by condensation) as ``dR/dt = -m''/rho``; cell
faces move with ``xi dR/dt`` through a liquid at rest, which carries sensible heat upwind.  The
surface temperature ``T_s`` follows from the half-cell balance ``lambda (T_N - T_s)/(dr/2) + q''(T_s) = 0``.

Geometry ``"sphere"``: ``R`` is the droplet radius, the centre is symmetric.  Geometry ``"slab"``:
``R`` is the depth of the basin, its bottom adiabatic (deep enough to be semi-infinite).
Time integration with scipy's BDF.  SI units throughout.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from .physics.transfer import TransferLaw
from .properties import LiquidProperties


@dataclass
class Reference1DResult:
    """Time series of a 1-D run: ``t`` s, ``radius`` m (depth for a slab), ``T_surface``, ``T_mean``,
    ``T_min``, ``T_max`` K, ``evaporated_mass`` kg (per m^2 for a slab), ``evaporation_rate`` kg/s
    (kg m^-2 s^-1 for a slab), ``liquid_mass`` kg (kg m^-2), ``profiles`` (n_t, n_cells) K, ``xi`` cell centres."""

    t: np.ndarray
    radius: np.ndarray
    T_surface: np.ndarray
    T_mean: np.ndarray
    T_min: np.ndarray
    T_max: np.ndarray
    evaporated_mass: np.ndarray
    evaporation_rate: np.ndarray
    liquid_mass: np.ndarray
    profiles: np.ndarray
    xi: np.ndarray
    geometry: str


class Reference1D:
    """Spherically symmetric (``geometry="sphere"``) or slab 1-D drying model.

    ``size``: initial radius or basin depth [m]; ``T0``: initial temperature [K]; ``cells``: number
    of finite volumes; ``stretch``: ratio of the innermost to the outermost cell width (> 1 refines
    the surface).
    """

    def __init__(self, liquid: LiquidProperties, law: TransferLaw, size: float, T0: float,
                 geometry: str = "sphere", cells: int = 60, stretch: float = 8.0, conduction: bool = True):
        if geometry not in ("sphere", "slab"):
            raise ValueError(f"geometry must be 'sphere' or 'slab', got {geometry!r}")
        self.liquid, self.law, self.size0, self.T0 = liquid, law, float(size), float(T0)
        self.geometry, self.conduction = geometry, conduction
        self.p = 2 if geometry == "sphere" else 0
        widths = np.geomspace(stretch, 1.0, cells)
        self.faces = np.concatenate([[0.0], np.cumsum(widths)]) / widths.sum()
        self.xi = 0.5 * (self.faces[1:] + self.faces[:-1])
        p = self.p
        self._vshape = (self.faces[1:] ** (p + 1) - self.faces[:-1] ** (p + 1)) / (p + 1)  # volume / (c R^(p+1))
        self._ashape = self.faces ** p  # face area / (c R^p)
        self.c_geo = 4.0 * np.pi if geometry == "sphere" else 1.0

    def _surface_temperature(self, T_last, R, dr_half, alpha, beta):
        lam = self.liquid.conductivity
        Ts = T_last
        for _ in range(4):
            f0 = lam * (T_last - Ts) / dr_half + self.law.fluxes(Ts, alpha, beta)[0]
            e = 1e-4
            f1 = lam * (T_last - Ts - e) / dr_half + self.law.fluxes(Ts + e, alpha, beta)[0]
            d = (f1 - f0) / e
            if d == 0:
                break
            Ts = Ts - f0 / d
        return float(Ts)

    def _state_fluxes(self, T, R):
        """Surface temperature, coefficients and fluxes for cell temperatures ``T`` and size ``R``."""
        dr_half = R * (1.0 - self.faces[-2]) / 2.0
        diameter = 2.0 * R if self.geometry == "sphere" else None
        Ts = float(T[-1])
        for _ in range(2):
            alpha, beta = self.law.coefficients(Ts, diameter)
            Ts = self._surface_temperature(float(T[-1]), R, dr_half, alpha, beta)
        q, mdot = self.law.fluxes(Ts, alpha, beta)
        return Ts, float(q), float(mdot)

    def rhs(self, t, y):
        T, R = y[:-1], y[-1]
        liq = self.liquid
        rc = liq.density * liq.heat_capacity
        Ts, q, mdot = self._state_fluxes(T, R)
        dR = -mdot / liq.density
        p = self.p
        area = self.c_geo * R**p * self._ashape  # at faces
        vol = self.c_geo * R ** (p + 1) * self._vshape
        r_c = self.xi * R
        flux = np.zeros(self.faces.size)  # heat flow outwards through each face [W]
        if self.conduction:
            flux[1:-1] = -liq.conductivity * area[1:-1] * (T[1:] - T[:-1]) / (r_c[1:] - r_c[:-1])
        flux[-1] = -q * area[-1]
        u = self.faces * dR  # face velocities
        adv = np.zeros(self.faces.size)  # energy carried with the moving faces [W], upwind
        up = np.where(u[1:-1] < 0, T[:-1], T[1:])
        adv[1:-1] = rc * up * area[1:-1] * u[1:-1]
        adv[-1] = rc * Ts * area[-1] * u[-1]
        dE = -(flux[1:] - flux[:-1]) + (adv[1:] - adv[:-1])
        dvol = (p + 1) * vol * dR / R
        dT = (dE - rc * T * dvol) / (rc * vol)
        return np.concatenate([dT, [dR]])

    def run(self, t_end: float, n_out: int = 200, t_eval=None, min_size_fraction: float = 0.05,
            rtol: float = 1e-7) -> Reference1DResult:
        """Integrate to ``t_end`` [s] (or until the size falls below ``min_size_fraction``)."""
        y0 = np.concatenate([np.full(self.xi.size, self.T0), [self.size0]])
        if t_eval is None:
            t_eval = np.linspace(0.0, t_end, n_out + 1)
        stop = lambda t, y: y[-1] - min_size_fraction * self.size0  # noqa: E731
        stop.terminal = True
        sol = solve_ivp(self.rhs, (0.0, t_end), y0, method="BDF", t_eval=t_eval, rtol=rtol,
                        atol=np.concatenate([np.full(self.xi.size, 1e-6), [1e-12 * self.size0]]), events=stop)
        if sol.status < 0:
            raise RuntimeError(f"1-D reference model failed: {sol.message}")
        return self._result(sol.t, sol.y)

    def _result(self, t, y):
        liq, p = self.liquid, self.p
        n = t.size
        out = {k: np.empty(n) for k in ("Ts", "Tm", "mdot")}
        R = y[-1]
        for k in range(n):
            T = y[:-1, k]
            Ts, q, mdot = self._state_fluxes(T, R[k])
            out["Ts"][k] = Ts
            out["Tm"][k] = np.sum(T * self._vshape) / self._vshape.sum()
            out["mdot"][k] = mdot * self.c_geo * R[k] ** p
        mass = liq.density * self.c_geo * R ** (p + 1) / (p + 1)
        return Reference1DResult(
            t=t, radius=R, T_surface=out["Ts"], T_mean=out["Tm"], T_min=y[:-1].min(axis=0),
            T_max=y[:-1].max(axis=0), evaporated_mass=mass[0] - mass, evaporation_rate=out["mdot"],
            liquid_mass=mass, profiles=y[:-1].T.copy(), xi=self.xi, geometry=self.geometry)


@dataclass(frozen=True)
class QuasiSteady:
    """Quasi-steady droplet theory: wet-bulb temperature K and evaporation constant ``K = -d(d^2)/dt`` m^2/s."""

    wet_bulb_temperature: float
    evaporation_constant: float


def quasi_steady(law: TransferLaw, liquid: LiquidProperties, diameter: float = 1e-3) -> QuasiSteady:
    """Wet-bulb temperature (``q''(T) = 0``) and d^2-law constant ``K = 8 R m''/rho`` of a droplet.

    Exact for the surface law in still gas (Nu = Sh = 2, where ``K`` does not depend on the size);
    with a relative velocity it holds at the given ``diameter`` [m].
    """
    def q_of(T):
        a, b = law.coefficients(T, diameter)
        return float(law.fluxes(T, a, b)[0])

    T_inf = law.gas.temperature
    T_wb = brentq(q_of, 250.0, T_inf + 1e-9 if q_of(T_inf) < 0 else T_inf + 50.0, xtol=1e-10)
    a, b = law.coefficients(T_wb, diameter)
    mdot = float(law.fluxes(T_wb, a, b)[1])
    return QuasiSteady(wet_bulb_temperature=T_wb, evaporation_constant=8.0 * 0.5 * diameter * mdot / liquid.density)
