import numpy as np
import pytest

from dropsph import Boundaries, Particles, Phase, lattice
from dropsph.isph import FlowModels, FlowSolver
from dropsph.kernels import smoothing_length
from dropsph.neighbours import build_pairs
from dropsph.physics.evaporation import ScaledEvaporation, scaled_flux

L0 = 0.25e-3
RHO = 998.0


def layer(width=8, depth=12, solid_rows=0):
    x = lattice.box([0.0, 0.0], [width * L0, depth * L0], L0)
    top = x[:, 1] > (depth - solid_rows) * L0
    phase = np.where(top, Phase.SOLID, Phase.LIQUID)
    p = Particles.from_arrays(x, phase, L0, 300.0, RHO)
    bnd = Boundaries(mirror=((1, 0.0),), periodic=((0, 0.0, width * L0),))
    return p, bnd


def test_scaled_drying_removes_five_layers_per_second_on_a_flat_surface():
    p, bnd = layer()
    evap = ScaledEvaporation(flux=scaled_flux(L0, RHO))
    solver = FlowSolver(p, FlowModels(viscosity=1e-3, evaporation=evap), bnd)
    m0 = p.m.sum()
    flat_rate = scaled_flux(L0, RHO) * 8 * L0
    for _ in range(40):
        before, removed = evap.evaporated, np.count_nonzero(p.phase == Phase.REMOVED)
        solver.step(0.01)
        if np.count_nonzero(p.phase == Phase.REMOVED) == removed:
            # a step in which no particle empties evaporates exactly the flat-surface rate
            assert (evap.evaporated - before) / 0.01 == pytest.approx(flat_rate, rel=1e-3)
    lost = m0 - p.m[p.phase == Phase.LIQUID].sum()
    assert lost == pytest.approx(evap.evaporated, rel=1e-12)  # liquid lost = evaporated
    expected = 5 * L0 * RHO * 0.4 * 8 * L0  # five layers per second over 0.4 s, per unit depth
    assert lost == pytest.approx(expected, rel=0.03)
    assert np.count_nonzero(p.phase == Phase.REMOVED) >= 8  # the top layer is gone


def test_liquid_under_a_solid_crust_does_not_evaporate():
    p, bnd = layer(solid_rows=4)
    evap = ScaledEvaporation(flux=scaled_flux(L0, RHO))
    area = evap.areas(p, build_pairs(p.x, smoothing_length(L0), bnd))
    assert np.all(area[p.phase == Phase.LIQUID] < 1e-9 * 8 * L0)


def test_suspension_droplet_dries_with_rigid_solids():
    from dropsph.scenarios.suspension import suspension_droplet

    solver = suspension_droplet(radius_spacings=10.0, solid_diameter_spacings=3.0, solid_pitch_spacings=5.0)
    p = solver.p
    solid = p.phase == Phase.SOLID
    assert solid.any() and p.body.max() >= 1
    m_liquid0 = p.m[p.phase == Phase.LIQUID].sum()
    b0 = p.body == 0
    d0 = np.linalg.norm(p.x[b0][:, None] - p.x[b0][None], axis=-1)
    for _ in range(40):
        solver.step(5e-3)
    evap = solver.models.evaporation
    assert m_liquid0 - p.m[p.phase == Phase.LIQUID].sum() == pytest.approx(evap.evaporated, rel=1e-12)
    assert evap.evaporated > 0 and np.count_nonzero(p.phase == Phase.SOLID) == np.count_nonzero(solid)
    d1 = np.linalg.norm(p.x[b0][:, None] - p.x[b0][None], axis=-1)
    assert np.max(np.abs(d1 - d0)) < 1e-10 * d0.max()
