"""What several case kinds build alike from a case: liquid properties, the vapour-pressure models,
the surface law of eq 14-15 and the far-field vapour pressure."""

from __future__ import annotations

import numpy as np

from ..analysis import evaporation_constant, heatup_time
from ..config import Case
from ..physics.transfer import GasState, TransferLaw
from ..physics.vapour_pressure import IAPWS, Antoine, Raoult, partial_pressure
from ..properties import LiquidProperties, water_liquid, water_surface_tension


def surface_tension(case: Case) -> float:
    """The case's surface tension [N/m]: ``liquid.surface_tension_N_m``, or water's at the initial temperature."""
    sigma = case.liquid.surface_tension_N_m
    return float(sigma) if sigma is not None else water_surface_tension(case.initial.temperature_K)


def liquid_properties(case: Case) -> LiquidProperties:
    """Water properties at the case's reference temperature (default: mean of start and gas), CoolProp."""
    T_ref = case.liquid.reference_temperature_K
    if T_ref is None:
        T_ref = 0.5 * (case.initial.temperature_K + case.gas.temperature_K)
    return water_liquid(T_ref, case.gas.pressure_Pa)


def saturation_model(case: Case):
    """The pure liquid's vapour-pressure model of ``[vapour_pressure]`` (``p(T)`` Pa)."""
    vp = case.vapour_pressure
    return Antoine(vp.antoine_A, vp.antoine_B, vp.antoine_C) if vp.model == "antoine" else IAPWS()


def far_field_vapour_pressure(case: Case, T: float) -> float:
    """Vapour partial pressure [Pa] of the case's gas at ``T`` [K]: ``gas.relative_humidity`` times
    the saturation pressure of the configured model (:func:`~dropsph.physics.vapour_pressure.partial_pressure`)."""
    return partial_pressure(case.gas.relative_humidity, T, saturation_model(case))


def transfer_law(case: Case) -> TransferLaw | None:
    """The surface law of eq 14-15 set up from the case, or None when heat and mass transfer are off."""
    tr, vp = case.transfer, case.vapour_pressure
    if not (tr.heat or tr.mass):
        return None
    pure = saturation_model(case)
    surface_vp = pure if vp.mole_fraction == 1.0 else Raoult(pure, vp.mole_fraction)
    g = case.gas
    return TransferLaw(
        gas=GasState(g.temperature_K, g.relative_humidity, g.pressure_Pa, g.velocity_m_s),
        vapour_pressure=surface_vp, saturation_pressure=pure, mode=tr.mode, alpha=tr.alpha_W_m2K,
        beta=tr.beta_m_s, heat=tr.heat, mass=tr.mass, latent_heat=tr.latent_heat, stefan=tr.stefan)


def droplet_headline(case: Case, liquid: LiquidProperties, diameter: float, t, radius, T_mean) -> dict:
    """Heat-up time [s] (95 % of the way from the start to the wet bulb), d^2-law constant [m^2/s]
    of the ``radius`` history [m] at times ``t`` [s], and with heat and mass transfer on, the
    quasi-steady theory's wet bulb [K] and constant at ``diameter`` [m]."""
    from ..reference1d import quasi_steady

    out = {}
    law = transfer_law(case)
    if law is not None and law.mass and law.heat:
        qs = quasi_steady(law, liquid, diameter)
        out["wet_bulb_temperature_K"] = qs.wet_bulb_temperature
        out["theory_evaporation_constant_m2_s"] = qs.evaporation_constant
        out["heatup_time_s"] = heatup_time(t, T_mean, case.initial.temperature_K, qs.wet_bulb_temperature)
    else:
        out["heatup_time_s"] = float("nan")
    out["evaporation_constant_m2_s"] = evaporation_constant(np.asarray(t, float), np.asarray(radius, float))
    return out
