"""The pair force's capillary step limit (``flow.capillary_step``, ``FlowModels.pair_tension``):
Brackbill et al.'s capillary-wave limit at the pair force's relaxed-slab surface tension."""

import math

import numpy as np
import pytest

from dropsph.calibrate import pair_tension
from dropsph.isph import FlowModels
from dropsph.physics.capillarity import capillary_time_step
from dropsph.scenarios import builtin_case
from dropsph.scenarios.suspension import build_suspension, suspension_droplet

L0 = 0.25e-3
SIGMA = pair_tension(1.0, L0, 998.0, 3.1)  # s = 1 m/s^2: 2.884e-4 N/m


@pytest.mark.parametrize("value", [-1e-4, math.nan, math.inf])
def test_a_bad_pair_tension_is_refused(value):
    with pytest.raises(ValueError, match="pair_tension"):
        FlowModels(pair_tension=value)


def test_the_pair_tension_limits_the_step_by_its_capillary_waves():
    s = suspension_droplet(10, L0, relax=0.05, layers_per_s=0.0, solids=False)
    free = s.stable_dt()
    s.models.pair_tension = SIGMA
    limit = capillary_time_step(998.0, s.h, SIGMA)
    assert s.stable_dt() == min(free, limit)
    assert limit < 0.8 * free  # at rest the force limit (2.0 ms) is the longer: 1.42 ms


def test_a_suspension_case_takes_the_capillary_step_with_its_surface_tension():
    radius = ["geometry.radius_m=2e-3"]
    assert build_suspension(builtin_case("suspension-large-strong", radius)).models.pair_tension == 0.0
    case = builtin_case("suspension-large-strong", [*radius, "flow.capillary_step=true"])
    assert build_suspension(case).models.pair_tension == pytest.approx(SIGMA, rel=1e-12)
    case = builtin_case("suspension-large-strong", [*radius, "flow.capillary_step=true", "liquid.surface_tension_N_m=1.2e-3"])
    assert build_suspension(case).models.pair_tension == pytest.approx(1.2e-3, rel=1e-12)


def _late_rms(fraction: float, t_end: float = 4.0) -> float:
    """rms speed [m/s] over the last 0.5 s to ``t_end`` of the pair-force droplet of 10 spacings
    at rest (the suspension liquid, s = 1 m/s^2, no solids, no drying) with the capillary step
    limit, at ``fraction`` of the stable step."""
    s = suspension_droplet(10, L0, relax=0.05, layers_per_s=0.0, solids=False)
    s.models.position_update, s.models.pair_tension = "symplectic", SIGMA
    rms = []
    while s.t < t_end:
        s.step(fraction * min(5e-3, s.stable_dt()))
        if s.t > t_end - 0.5:
            rms.append(math.sqrt(float(np.mean(np.sum(s.p.v ** 2, axis=1)))))
    return float(np.mean(rms))


@pytest.mark.validation
def test_with_the_capillary_step_a_pair_force_droplet_comes_to_rest_at_both_steps():
    """After its lattice start has rung down (the shape mode's viscous time R^2/(5 nu) = 1.25 s;
    4 s), the rms speed is below 1 % of the capillary speed sqrt(sigma/(rho R)) at the capillary
    step and at half of it.  (At the force limit alone, 2.0 ms, it stays at 0.17-0.23 mm/s, 2 %,
    from 1.5 s to 6 s; at 1.0 ms it falls to 0.001 mm/s: a step-dependent pump, docs/method.md.)"""
    speed = math.sqrt(SIGMA / (998.0 * 10 * L0))
    for fraction in (1.0, 0.5):
        assert _late_rms(fraction) < 0.01 * speed, fraction
