import math

import numpy as np
import pytest

from dropsph import Particles, Phase
from dropsph.isph import FlowModels, FlowSolver
from dropsph.scenarios import builtin_case
from dropsph.scenarios.suspension import build_suspension, suspension_droplet

L0 = 0.25e-3


@pytest.mark.parametrize("update", ["trapezoid", "symplectic"])
def test_a_lone_particle_under_a_body_force_moves_by_the_chosen_update(update):
    """No neighbours, so no pressure: ``v1 = v0 + dt g``; the trapezoid moves it by
    ``dt (v0 + v1)/2``, the symplectic update by ``dt v1``."""
    p = Particles.from_arrays(np.array([[1e-3, 2e-3]]), Phase.LIQUID, L0, 300.0, 998.0, velocity=np.array([[0.01, -0.02]]))
    g = np.array([0.0, -9.81])
    s = FlowSolver(p, FlowModels(viscosity=0.0, body_force=tuple(g), position_update=update))
    x0, v0, dt = p.x.copy(), p.v.copy(), 1e-3
    s.step(dt)
    v1 = v0 + dt * g
    assert np.allclose(p.v, v1, rtol=0, atol=1e-15)
    expected = x0 + dt * v1 if update == "symplectic" else x0 + 0.5 * dt * (v0 + v1)
    assert np.allclose(p.x, expected, rtol=0, atol=1e-18)


def test_an_unknown_position_update_is_refused():
    with pytest.raises(ValueError, match="position_update"):
        FlowModels(position_update="leapfrog")


def _rest_rms(update: str, fraction: float) -> float:
    """Mean rms speed [m/s] over 0.3-0.6 s of a pair-force droplet of 10 spacings at rest (the
    suspension liquid, s = 1 m/s^2, no solids, no drying) at ``fraction`` of the stable step."""
    s = suspension_droplet(10, L0, 4, 7, relax=0.05, layers_per_s=0.0, dim=2, solids=False)
    s.models.position_update = update
    rms = []
    while s.t < 0.6:
        s.step(fraction * min(5e-3, s.stable_dt()))
        if s.t > 0.3:
            rms.append(math.sqrt(float(np.mean(np.sum(s.p.v ** 2, axis=1)))))
    return float(np.mean(rms))


def test_the_trapezoid_stirs_a_pair_force_liquid_in_proportion_to_the_step_and_the_symplectic_update_does_not():
    """The trapezoid with the forces of ``x^n`` is not symplectic: for a pair force's oscillation
    of frequency ``w`` its amplitude grows by about ``(w dt)^2 / 4`` a step, so the liquid at rest
    is as agitated as the step is long (measured 13.7 and 7.6 mm/s at the stable step and half of
    it, above the capillary speed sqrt(sigma/(rho R)) = 10.8 mm/s); the symplectic update keeps it
    at 0.99 mm/s, as calm or calmer at every time to 2 s."""
    trapezoid, half = _rest_rms("trapezoid", 1.0), _rest_rms("trapezoid", 0.5)
    symplectic = _rest_rms("symplectic", 1.0)
    assert trapezoid > 1.4 * half  # proportional to the step
    assert symplectic < trapezoid / 5.0
    assert symplectic < 2e-3


def test_a_suspension_case_takes_its_position_update():
    case = builtin_case("suspension-large-strong", ["flow.position_update='symplectic'", "geometry.radius_m=2e-3"])
    assert build_suspension(case).models.position_update == "symplectic"
    assert build_suspension(builtin_case("suspension-large-strong", ["geometry.radius_m=2e-3"])).models.position_update == "trapezoid"
