import numpy as np

from dropsph.lattice import box
from dropsph.physics.wcsph import GasSolver, tait_density, tait_pressure

L0 = 0.25e-3


def test_tait_equation_of_state():
    rho0, c = 1.2, 10.0
    # stiffness rho0 c^2 / gamma (DESIGN erratum 2): dp/drho = c^2 at rho0
    eps = 1e-7
    slope = (tait_pressure(rho0 * (1 + eps), rho0, c) - tait_pressure(rho0 * (1 - eps), rho0, c)) / (2 * rho0 * eps)
    assert abs(slope / c**2 - 1) < 1e-6
    p = np.linspace(-0.05, 0.5, 7) * rho0 * c**2
    assert np.allclose(tait_pressure(tait_density(p, rho0, c), rho0, c), p, rtol=1e-12, atol=1e-12)


def test_gas_box_at_hydrostatic_rest_stays_at_rest():
    n, rho0, c, g = 12, 1.0, 5.0, 9.81
    x = box((-3 * L0, -3 * L0), ((n + 3) * L0, (n + 3) * L0), L0)
    gas = np.all((x > 0) & (x < n * L0), axis=1)
    rho = tait_density(rho0 * g * (n * L0 - x[:, 1]), rho0, c)
    s = GasSolver(x, rho * L0**2, gas, L0, rho0, c, viscosity=1e-3, body_force=(0.0, -g))
    s.rho = np.where(gas, rho, s.rho)
    x0 = s.x[gas].copy()
    for _ in range(10_000):
        s.step(s.stable_dt())
    assert np.max(np.linalg.norm(s.v[gas], axis=1)) < 1e-3 * c
    assert np.max(np.abs(s.rho[gas] / rho0 - 1.0)) < 0.01
    assert np.max(np.abs(s.rho[gas] / rho[gas] - 1.0)) < 1e-4  # the hydrostatic profile holds
    assert np.max(np.abs(s.x[gas] - x0)) < 0.01 * L0
    assert np.all(s.x[~gas] == x[~gas])  # boundaries stay
