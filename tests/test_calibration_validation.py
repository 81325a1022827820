"""Surface-tension calibration at full length (make validate): the relaxed-slab tension of the
pair force converges as the slab grows and as the step shrinks; the stored calibrations of
dropsph.calibrate are what their measurements give."""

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


def test_the_stored_tension_is_the_relaxed_slabs():
    from dropsph.calibrate import PAIR_TENSION_PER_S

    assert relaxed_surface_tension(1.0, 16, 24).sigma_N_m == pytest.approx(PAIR_TENSION_PER_S[2], rel=1e-3)
    assert relaxed_surface_tension(1.0, 8, 12, dim=3).sigma_N_m == pytest.approx(PAIR_TENSION_PER_S[3], rel=2e-2)


@pytest.mark.parametrize("factor", [0.9, 1.2])
def test_the_stored_contact_angles_are_reproduced_by_other_drops(factor):
    """Four more seeded drops (seeds 5-8, by the stored table's protocol) agree with the stored
    mean within three combined standard errors."""
    import numpy as np

    from dropsph.calibrate import contact_angle, pair_contact_angle

    angles = [contact_angle(factor, radius_spacings=20.0, average_s=1.2, seed=k).angle_deg for k in range(5, 9)]
    error = np.std(angles, ddof=1) / 2.0
    stored = pair_contact_angle(factor)
    print(f"factor {factor}: drops {np.round(angles, 1)}, mean {np.mean(angles):.1f} +- {error:.1f} deg, stored {stored}")
    assert abs(np.mean(angles) - stored) < 3.0 * np.hypot(error, 2.3)
