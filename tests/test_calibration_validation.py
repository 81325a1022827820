"""Surface-tension calibration at full length (make validate): the relaxed-slab tension of the
pair force converges as the slab grows and as the step shrinks."""

import pytest

from dropsph.calibrate import relaxed_surface_tension

pytestmark = pytest.mark.validation


def test_relaxed_surface_tension_converges_with_size_and_step():
    sizes = [relaxed_surface_tension(1.0, w, int(1.5 * w)) for w in (8, 16, 32)]
    sigma = [r.sigma_N_m for r in sizes]
    for value in sigma:
        assert value == pytest.approx(sigma[-1], rel=3e-3)
    coarse = relaxed_surface_tension(1.0, 16, 24, dt_max=5e-4)
    assert coarse.sigma_N_m == pytest.approx(sigma[1], rel=1e-2)
    print(f"relaxed-slab surface tension at s = 1 m/s^2: {sigma} N/m (8, 16, 32 spacings wide); "
          f"steps of 0.5 ms: {coarse.sigma_N_m:.5g} N/m")
