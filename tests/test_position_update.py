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
    case = builtin_case("suspension-large-strong", ["flow.position_update='trapezoid'", "geometry.radius_m=2e-3"])
    assert build_suspension(case).models.position_update == "trapezoid"
    assert build_suspension(builtin_case("suspension-large-strong", ["geometry.radius_m=2e-3"])).models.position_update == "symplectic"


@pytest.mark.parametrize("dim", [2, 3])
def test_the_torque_removal_leaves_each_body_without_torque_and_its_force_alone(dim, rng):
    from dropsph.physics.momentum import without_net_torque

    x = rng.normal(size=(40, dim))
    a = rng.normal(size=(40, dim))
    m = rng.uniform(0.5, 2.0, size=40)
    body = np.repeat([0, 1], 20)
    out = without_net_torque(a, x, m, (2, body))
    for b in (0, 1):
        sel = body == b
        centre = np.sum(m[sel, None] * x[sel], axis=0) / m[sel].sum()
        r = x[sel] - centre
        torque = r[:, 0] * out[sel, 1] - r[:, 1] * out[sel, 0] if dim == 2 else np.cross(r, out[sel])
        assert np.allclose(np.sum(m[sel].reshape(20, *([1] * (dim == 3))) * torque, axis=0), 0.0, atol=1e-12)
        assert np.allclose(np.sum(m[sel, None] * out[sel], axis=0), np.sum(m[sel, None] * a[sel], axis=0), atol=1e-12)
        # what was taken out is one rigid rotation of the body: zero on its centre, linear in x
        d = a[sel] - out[sel]
        fit, *_ = np.linalg.lstsq(np.c_[x[sel] - centre], d, rcond=None)
        assert np.allclose((x[sel] - centre) @ fit, d, atol=1e-12) and np.allclose(fit, -fit.T, atol=1e-12)


def test_a_spinning_pair_force_droplet_keeps_its_angular_momentum_with_the_symplectic_update(monkeypatch):
    """Without viscosity every force but the pressure is central about ``x^n``; the symplectic
    update keeps ``sum m x x v`` exactly for such forces, and the pressure force (central about
    ``x*``) is kept from adding its torque: the angular momentum after five steps to 1e-12;
    without the torque removal it changes by far more (the spin-up of the 3-D sphere)."""
    from dropsph import isph

    def spin(remove=True):
        s = suspension_droplet(10, L0, 4, 7, relax=0.05, layers_per_s=0.0, dim=2, solids=False)
        s.models.viscosity, s.models.position_update = 0.0, "symplectic"
        c = s.p.x.mean(axis=0)
        s.p.v = 0.02 * np.c_[-(s.p.x[:, 1] - c[1]), s.p.x[:, 0] - c[0]] / (10 * L0)
        if not remove:
            monkeypatch.setattr(isph, "without_net_torque", lambda a, *args: a)
        m = s.flow_mass

        def L():
            r = s.p.x - s.p.x.mean(axis=0)
            return float(np.sum(m * (r[:, 0] * s.p.v[:, 1] - r[:, 1] * s.p.v[:, 0])))

        before = L()
        for _ in range(5):
            s.step(min(5e-3, s.stable_dt()))
        return abs(L() / before - 1.0)

    kept, lost = spin(), spin(remove=False)
    print(f"angular momentum after 5 steps: {kept:.2e} with the torque removal, {lost:.2e} without")
    assert kept < 1e-12
    assert lost > 1e-9
