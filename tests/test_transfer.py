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
    # the heat conducted from the gas falls by the Ackermann factor phi / (e^phi - 1), phi = m'' c_p,v / alpha
    sensible = [TransferLaw(GasState(360.0, 0.1), Antoine(), Antoine(), stefan=s, latent_heat=False).fluxes(340.0, 50.0, 0.05)[0]
                for s in (False, True)]
    phi = m1 * air(350.0).vapour_heat_capacity / 50.0
    assert sensible[1] < sensible[0]
    assert sensible[1] / sensible[0] == pytest.approx(phi / np.expm1(phi), rel=1e-12)
    assert q1 == pytest.approx(sensible[1] - latent_heat(340.0) * m1, rel=1e-12)
    # the wet-bulb temperature stays below the gas temperature
    assert quasi_steady(stefan, water_liquid(330.0)).wet_bulb_temperature < 360.0


def test_a_droplet_in_a_221_C_gas_with_the_stefan_correction_runs_and_writes_its_summary(tmp_path, run_cli):
    import json

    out = tmp_path / "hot"
    r = run_cli("run", "fig1-heatup", "--quiet", "--out", out, "--set", "model='reference1d'", "--set",
                "gas.temperature_K=494.15", "--set", "gas.relative_humidity=0.01", "--set", "transfer.stefan=true",
                "--set", "liquid.reference_temperature_K=350")
    assert r.returncode == 0, r.stderr
    text = (out / "summary.json").read_text()
    assert "NaN" not in text and "Infinity" not in text
    s = json.loads(text)
    assert 320.0 < s["wet_bulb_temperature_K"] < 373.15  # below boiling, above the start
    assert (out / "history.csv").exists()
    # the surface law stays finite at and above the boiling point (trial states of the solver)
    law = TransferLaw(GasState(494.15, 0.01), IAPWS(), IAPWS(), stefan=True)
    q, m = law.fluxes(np.array([360.0, 373.2, 380.0, 450.0]), 50.0, 0.05)
    assert np.all(np.isfinite(q)) and np.all(np.isfinite(m)) and np.all(np.diff(m) > 0)
