import numpy as np
import pytest

from dropsph.analysis import evaporation_constant
from dropsph.physics.transfer import GasState, TransferLaw
from dropsph.physics.vapour_pressure import Antoine
from dropsph.properties import water_liquid
from dropsph.reference1d import Reference1D, quasi_steady


@pytest.mark.parametrize("stefan", [False, True])
def test_d2_law_and_wet_bulb_match_quasi_steady_theory(stefan):
    law = TransferLaw(GasState(333.15, 0.5), Antoine(), Antoine(), stefan=stefan)
    liq = water_liquid(325.0)
    theory = quasi_steady(law, liq)
    res = Reference1D(liq, law, 0.5e-3, 333.15, cells=30).run(1200.0, n_out=240, min_size_fraction=0.3)
    K = evaporation_constant(res.t, res.radius)
    assert abs(K / theory.evaporation_constant - 1) < 1e-4  # 7.6e-6 / 8.6e-6 measured
    late = (2 * res.radius) ** 2 < 0.6 * (2 * res.radius[0]) ** 2
    # 5e-9 / 8e-9 of the span measured
    assert np.max(np.abs(res.T_surface[late] - theory.wet_bulb_temperature)) < 1e-7 * (333.15 - theory.wet_bulb_temperature)


def test_mass_and_energy_balance_of_the_droplet():
    """The evaporated mass is the integral of the evaporation rate, and the droplet's heat content
    changes by the integral of the surface heat flux (eq 14 with latent heat) plus the enthalpy of
    the liquid that leaves at the surface temperature; both to the trapezoid rule's accuracy on
    300 outputs (2.7e-5 measured)."""
    law = TransferLaw(GasState(373.15, 0.5), Antoine(), Antoine())
    liq = water_liquid(340.0)
    model = Reference1D(liq, law, 0.7e-3, 313.15, cells=40)
    res = model.run(3.0, n_out=300)
    evaporated = np.trapezoid(res.evaporation_rate, res.t)
    assert evaporated == pytest.approx(res.evaporated_mass[-1], rel=3e-4)
    rc = liq.density * liq.heat_capacity
    heat = [rc * np.sum(model.c_geo * R ** (model.p + 1) * model._vshape * T) for R, T in zip(res.radius, res.profiles)]
    rate = []
    for R, T in zip(res.radius, res.profiles):
        Ts, q, mdot = model._state_fluxes(T, R)
        area = model.c_geo * R**model.p * model._ashape[-1]
        rate.append(area * (q - rc * Ts * mdot / liq.density))
    assert heat[-1] - heat[0] == pytest.approx(np.trapezoid(rate, res.t), rel=3e-4)
    assert heat[-1] > heat[0]  # it warmed up


def test_slab_without_evaporation_is_the_erfc_solution():
    # constant heat flux into a semi-infinite slab: T_s - T0 = 2 q sqrt(t / (pi k rho c)) / ... (Carslaw & Jaeger)
    liq = water_liquid(300.0)
    q = 1000.0
    law = TransferLaw(GasState(1e6, 0.0), Antoine(), Antoine(), mode="given", alpha=q / (1e6 - 300.0), beta=0.0, mass=False)
    res = Reference1D(liq, law, 0.02, 300.0, geometry="slab", cells=200, stretch=30.0).run(20.0, n_out=20)
    diffusivity = liq.conductivity / (liq.density * liq.heat_capacity)
    exact = 300.0 + 2 * q / liq.conductivity * np.sqrt(diffusivity * res.t / np.pi)
    assert np.allclose(res.T_surface[1:], exact[1:], rtol=2e-4)
