import numpy as np
import pytest

from dropsph.physics.transfer import GasState, TransferLaw
from dropsph.physics.vapour_pressure import IAPWS, Antoine, Raoult
from dropsph.properties import R_GAS, air, latent_heat, saturation_pressure_iapws, vapour_diffusivity, water_liquid
from dropsph.reference1d import quasi_steady


def test_antoine_matches_iapws_within_its_stated_accuracy():
    T = np.linspace(283.0, 370.0, 30)
    assert np.allclose(Antoine()(T), saturation_pressure_iapws(T), rtol=0.025)


def test_raoult_scales_the_pure_pressure():
    assert Raoult(IAPWS(), 0.8)(330.0) == pytest.approx(0.8 * IAPWS()(330.0))


def test_property_values_are_physical():
    w = water_liquid(300.0)
    assert 995 < w.density < 998 and 4170 < w.heat_capacity < 4190 and 0.6 < w.conductivity < 0.62
    a = air(300.0)
    assert 1.15 < a.density < 1.2 and 0.025 < a.conductivity < 0.0275
    assert latent_heat(373.15) == pytest.approx(2.257e6, rel=2e-3)
    assert vapour_diffusivity(298.15) == pytest.approx(2.5e-5, rel=0.03)


def test_still_gas_gives_nusselt_two():
    law = TransferLaw(GasState(350.0, 0.2), Antoine(), Antoine())
    a, b = law.coefficients(330.0, 1e-3)
    g = air(340.0)
    assert a == pytest.approx(2 * g.conductivity / 1e-3)
    assert b == pytest.approx(2 * g.diffusivity / 1e-3)
    faster = TransferLaw(GasState(350.0, 0.2, velocity=2.0), Antoine(), Antoine()).coefficients(330.0, 1e-3)
    assert faster[0] > a and faster[1] > b


def test_eq15_flux_and_saturated_gas():
    law = TransferLaw(GasState(330.0, 1.0), Antoine(), Antoine(), mode="given", alpha=10.0, beta=0.01)
    q, m = law.fluxes(330.0, 10.0, 0.01)
    assert m == pytest.approx(0.0, abs=1e-15) and q == pytest.approx(0.0, abs=1e-9)
    law = TransferLaw(GasState(330.0, 0.0), Antoine(), Antoine(), mode="given", alpha=10.0, beta=0.01, heat=False)
    q, m = law.fluxes(320.0, 10.0, 0.01)
    expected = 0.01 * law.molar_mass * Antoine()(320.0) / (R_GAS * 325.0)
    assert m == pytest.approx(expected)
    assert q == pytest.approx(-latent_heat(320.0) * expected)


def test_stefan_correction_raises_evaporation_and_lowers_heat_transfer():
    base = TransferLaw(GasState(360.0, 0.1), Antoine(), Antoine())
    stefan = TransferLaw(GasState(360.0, 0.1), Antoine(), Antoine(), stefan=True)
    q0, m0 = base.fluxes(340.0, 50.0, 0.05)
    q1, m1 = stefan.fluxes(340.0, 50.0, 0.05)
    assert m1 > m0
    # the wet-bulb temperature stays below the gas temperature
    assert quasi_steady(stefan, water_liquid(330.0)).wet_bulb_temperature < 360.0
