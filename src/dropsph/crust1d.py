"""Two-period drying of a suspension droplet: the 1-D droplet model with a crust (the paper's
Outlook: effective crust transport from small SPH volumes handed to a 1-D droplet model).

A sphere of water carrying solids (volume fraction ``phi0``, density ``rho_s``, heat capacity
``c_s``) dries in the gas of the surface law (paper eq 14-15, :class:`TransferLaw`).  The
temperature is lumped (one value for core and crust: the Biot number ``alpha R / lambda`` is
reported and is small for droplets); water mass ``m_w`` and temperature ``T`` are integrated:

    dm_w/dt = -mdot,     (m_w c_w + m_s c_s) dT/dt = alpha A_o (T_inf - T) - L(T) mdot

*First period* (free surface): the droplet shrinks with its water, ``R^3 = 3 (V_s + m_w/rho_w) /
4 pi``; ``mdot = A beta MW (p_v(T) - p_v,inf) / (R T_f)`` (eq 15).  It ends when the solid
volume fraction ``V_s / (V_s + m_w / rho_w)`` reaches the crust threshold ``phi_c`` (the surface
solid fraction of a uniform suspension).

*Second period* (crust): the outer radius ``R_o`` stays; the wet core of water-filled pores
(porosity ``1 - phi_c``) recedes, ``R_i^3 = 3 m_w / (4 pi rho_w (1 - phi_c))``; vapour leaves
the core's surface at saturation, crosses the crust by quasi-steady spherical diffusion with the
effective diffusivity ``D_eff`` and then the gas boundary layer, resistances in series:

    mdot = MW (p_v(T) - p_v,inf) / (R T_f) / (1 / (A_o beta) + (1/R_i - 1/R_o) / (4 pi D_eff))

``D_eff = (D_eff/D) D_v(T_f)`` with the ratio given or taken from ``dropsph rve``.  At the
hand-over the crust has zero thickness, so the rate is continuous; with ``D_eff/D`` large the
second period is the first at a fixed radius.  Drying ends when ``m_w`` falls to
``end_fraction`` of its initial value.  SI units: m, kg, s, K, W.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from .physics.transfer import TransferLaw
from .properties import MW_WATER, R_GAS, LiquidProperties, latent_heat, vapour_diffusivity


@dataclass
class CrustResult:
    """Time series: ``t`` s, ``water_mass`` kg, ``T`` K, ``rate`` kg/s (evaporation),
    ``radius`` m (outer), ``core_radius`` m (wet core; equals the radius in the first period),
    ``moisture`` (kg water per kg solid); ``crust_time`` s (NaN if no crust formed),
    ``drying_time`` s (NaN if not dry by the end time), ``biot`` (alpha R0 / lambda at the start)."""

    t: np.ndarray
    water_mass: np.ndarray
    T: np.ndarray
    rate: np.ndarray
    radius: np.ndarray
    core_radius: np.ndarray
    moisture: np.ndarray
    crust_time: float
    drying_time: float
    biot: float


class CrustDroplet:
    """Two-period droplet (see the module docstring).

    ``radius``: initial radius [m]; ``solid_fraction``: initial solid volume fraction;
    ``crust_threshold``: solid volume fraction at which the crust forms (> ``solid_fraction``,
    below 1); ``D_eff_over_D``: effective diffusivity ratio of the crust (> 0);
    ``solid_density`` kg/m^3, ``solid_heat_capacity`` J/(kg K).
    """

    def __init__(self, liquid: LiquidProperties, law: TransferLaw, radius: float, T0: float,
                 solid_fraction: float, crust_threshold: float, D_eff_over_D: float,
                 solid_density: float = 2000.0, solid_heat_capacity: float = 1000.0, end_fraction: float = 1e-3):
        if not 0.0 < solid_fraction < 1.0:
            raise ValueError(f"solid_fraction must be in (0, 1), got {solid_fraction}")
        if not solid_fraction < crust_threshold < 1.0:
            raise ValueError(f"crust_threshold must be in (solid_fraction = {solid_fraction}, 1), got {crust_threshold}")
        if not D_eff_over_D > 0:
            raise ValueError(f"D_eff_over_D must be > 0, got {D_eff_over_D}")
        if not (radius > 0 and T0 > 0 and solid_density > 0 and solid_heat_capacity > 0 and 0 < end_fraction < 1):
            raise ValueError("radius, T0, solid density and heat capacity must be > 0 and end_fraction in (0, 1)")
        self.liquid, self.law = liquid, law
        self.R0, self.T0 = float(radius), float(T0)
        self.phi0, self.phic, self.ratio = float(solid_fraction), float(crust_threshold), float(D_eff_over_D)
        self.rho_s, self.c_s, self.end_fraction = float(solid_density), float(solid_heat_capacity), float(end_fraction)
        V0 = 4.0 / 3.0 * np.pi * self.R0**3
        self.V_s = self.phi0 * V0
        self.m_s = self.rho_s * self.V_s
        self.m_w0 = liquid.density * (1.0 - self.phi0) * V0
        self.m_wc = liquid.density * self.V_s * (1.0 - self.phic) / self.phic  # water left when the crust forms
        self.R_o = (3.0 * self.V_s / self.phic / (4.0 * np.pi)) ** (1.0 / 3.0)

    def radii(self, m_w: float, crust: bool) -> tuple[float, float]:
        """Outer and wet-core radius [m] for water mass ``m_w`` [kg]."""
        rho = self.liquid.density
        if not crust:
            R = (3.0 * (self.V_s + max(m_w, 0.0) / rho) / (4.0 * np.pi)) ** (1.0 / 3.0)
            return R, R
        Ri = (3.0 * max(m_w, 0.0) / (4.0 * np.pi * rho * (1.0 - self.phic))) ** (1.0 / 3.0)
        return self.R_o, min(Ri, self.R_o)

    def rates(self, m_w: float, T: float, crust: bool) -> tuple[float, float]:
        """Evaporation rate [kg/s] and heat gained from the gas [W] at water mass ``m_w``, temperature ``T``."""
        R_o, R_i = self.radii(m_w, crust)
        law = self.law
        alpha, beta = law.coefficients(T, 2.0 * R_o)
        area = 4.0 * np.pi * R_o**2
        T_f = 0.5 * (T + law.gas.temperature)
        drive = MW_WATER * (float(law.vapour_pressure(T)) - law.vapour_pressure_far) / (R_GAS * T_f)
        resistance = 1.0 / (area * beta) if law.mass else np.inf
        if crust and law.mass:
            D_eff = self.ratio * float(vapour_diffusivity(T_f, law.gas.pressure))
            resistance += (1.0 / max(R_i, 1e-300) - 1.0 / R_o) / (4.0 * np.pi * D_eff)
        mdot = drive / resistance if np.isfinite(resistance) else 0.0
        heat = alpha * area * (law.gas.temperature - T) if law.heat else 0.0
        return float(mdot), float(heat)

    def _rhs(self, crust):
        def f(t, y):
            m_w, T = y
            mdot, heat = self.rates(m_w, T, crust)
            cap = max(m_w, 0.0) * self.liquid.heat_capacity + self.m_s * self.c_s
            L = float(latent_heat(T)) if self.law.latent_heat else 0.0
            return [-mdot, (heat - L * mdot) / cap]
        return f

    def run(self, t_end: float, n_out: int = 400, rtol: float = 1e-8) -> CrustResult:
        """Integrate to ``t_end`` [s] or until dry; outputs at ``n_out`` even times plus the events."""
        t_eval = np.linspace(0.0, t_end, n_out + 1)
        m_end = self.end_fraction * self.m_w0
        crust_event = lambda t, y: y[0] - self.m_wc  # noqa: E731
        crust_event.terminal, crust_event.direction = True, -1
        dry_event = lambda t, y: y[0] - m_end  # noqa: E731
        dry_event.terminal, dry_event.direction = True, -1
        atol = [1e-9 * self.m_w0, 1e-8]
        s1 = solve_ivp(self._rhs(False), (0.0, t_end), [self.m_w0, self.T0], method="LSODA", t_eval=t_eval,
                       rtol=rtol, atol=atol, events=crust_event)
        ts, ys, flags = [s1.t], [s1.y], [np.zeros(s1.t.size, bool)]
        crust_time, drying_time = float("nan"), float("nan")
        if s1.status == 1 and s1.t_events[0].size:
            crust_time = float(s1.t_events[0][0])
            y_c = s1.y_events[0][0]
            ts.append([crust_time]), ys.append(y_c[:, None]), flags.append(np.array([False]))
            rest = t_eval[t_eval > crust_time]
            s2 = solve_ivp(self._rhs(True), (crust_time, t_end), y_c, method="LSODA", t_eval=rest, rtol=rtol,
                           atol=atol, events=dry_event)
            ts.append(s2.t), ys.append(s2.y), flags.append(np.ones(s2.t.size, bool))
            if s2.t_events[0].size:
                drying_time = float(s2.t_events[0][0])
                ts.append([drying_time]), ys.append(s2.y_events[0][0][:, None]), flags.append(np.array([True]))
        t = np.concatenate(ts)
        y = np.concatenate(ys, axis=1)
        crust = np.concatenate(flags)
        rate, R_o, R_i = (np.empty(t.size) for _ in range(3))
        for k in range(t.size):
            rate[k] = self.rates(y[0, k], y[1, k], bool(crust[k]))[0]
            R_o[k], R_i[k] = self.radii(y[0, k], bool(crust[k]))
        alpha0 = self.law.coefficients(self.T0, 2.0 * self.R0)[0]
        return CrustResult(t=t, water_mass=y[0], T=y[1], rate=rate, radius=R_o, core_radius=R_i,
                           moisture=y[0] / self.m_s, crust_time=crust_time, drying_time=drying_time,
                           biot=alpha0 * self.R0 / self.liquid.conductivity)
