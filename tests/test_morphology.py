"""Morphology analysis of suspension structures, the calibration of eq 22 and the suspension run path."""

import json

import numpy as np
import pytest

from dropsph.calibrate import flat_surface_tension
from dropsph.kernels import smoothing_length
from dropsph.lattice import ball
from dropsph.morphology import detached_particles, pore_structure, solid_clusters, surface_solid_fraction
from dropsph.neighbours import build_pairs
from dropsph.particles import Phase
from dropsph.scenarios.suspension import first_period_end

L0 = 0.25e-3


def _two_discs(gap_spacings):
    a = ball(2.0 * L0, L0, 2)
    b = a + np.array([4.0 * L0 + gap_spacings * L0, 0.0])
    x = np.vstack([a, b])
    body = np.concatenate([np.zeros(len(a), int), np.ones(len(b), int)])
    return x, body, np.full(len(x), Phase.SOLID, np.int8)


def test_clusters_join_touching_bodies_only():
    x, body, phase = _two_discs(0.0)
    assert list(solid_clusters(x, body, phase, L0)) == [2]
    x, body, phase = _two_discs(2.0)  # room for a liquid particle between them
    assert list(solid_clusters(x, body, phase, L0)) == [1, 1]
    # liquid particles and removed solids do not count
    phase[body == 1] = Phase.REMOVED
    assert list(solid_clusters(x, body, phase, L0)) == [1]


def test_surface_solid_fraction():
    area = np.array([1.0, 1.0, 2.0, 0.0])
    phase = np.array([Phase.LIQUID, Phase.LIQUID, Phase.SOLID, Phase.SOLID], np.int8)
    assert surface_solid_fraction(area, phase) == pytest.approx(0.5)
    assert np.isnan(surface_solid_fraction(np.zeros(4), phase))


def test_porosity_of_known_structures():
    x = ball(20 * L0, L0, 2)
    r = np.linalg.norm(x, axis=1)
    liquid = pore_structure(x, np.zeros(len(x), np.int8), L0)
    assert liquid.porosity == pytest.approx(1.0)
    assert liquid.envelope_volume == pytest.approx(np.pi * (20 * L0) ** 2, rel=0.03)
    solid = pore_structure(x, np.ones(len(x), np.int8), L0)
    assert solid.porosity < 0.03
    # a solid ring around a round pore of radius 8 spacings: porosity (8/20)^2, filled or empty alike
    ring = np.where(r < 8 * L0, Phase.LIQUID, Phase.SOLID).astype(np.int8)
    filled = pore_structure(x, ring, L0)
    assert filled.porosity == pytest.approx(0.16, abs=0.03)
    assert 8 * L0 < filled.mean_pore_size_m < 16 * L0
    empty = pore_structure(x, np.where(r < 8 * L0, Phase.REMOVED, Phase.SOLID).astype(np.int8), L0)
    assert empty.porosity == pytest.approx(filled.porosity)
    # a smaller pore has a smaller mean pore size
    small = pore_structure(x, np.where(r < 4 * L0, Phase.LIQUID, Phase.SOLID).astype(np.int8), L0)
    assert small.mean_pore_size_m < 0.6 * filled.mean_pore_size_m
    assert np.sum(filled.pore_volume_fraction) == pytest.approx(1.0)


def test_first_period_end():
    t = np.array([0.0, 0.1, 0.2, 0.3])
    assert first_period_end(t, [1.0, 0.9, 0.4, 0.1], 0.5) == pytest.approx(0.2)
    assert np.isnan(first_period_end(t, [1.0, 0.9, 0.8, 0.7], 0.5))


def test_flat_surface_tension_is_linear_in_s_and_independent_of_the_slab():
    a = flat_surface_tension(1.0)
    assert a > 0
    assert flat_surface_tension(3.0) == pytest.approx(3.0 * a, rel=1e-12)
    assert flat_surface_tension(1.0, thickness_spacings=12) == pytest.approx(a, rel=1e-10)
    assert flat_surface_tension(1.0, width_spacings=12) == pytest.approx(a, rel=1e-10)


def test_relaxed_slab_surface_tension_converges_as_the_slab_grows():
    from dropsph.calibrate import relaxed_surface_tension

    small = relaxed_surface_tension(1.0, 8, 12, settle_s=0.2, average_s=0.1)
    large = relaxed_surface_tension(1.0, 12, 18, settle_s=0.2, average_s=0.1)
    assert small.sigma_N_m == pytest.approx(large.sigma_N_m, rel=5e-3)
    assert large.sigma_error_N_m < 5e-3 * large.sigma_N_m
    # the surface layers relax away from the lattice: a tension well above the lattice value
    assert large.sigma_N_m > 1.1 * large.lattice_N_m
    # s sets the time scale sqrt(l0 / s): with the steps, the times and the viscosity scaled by it
    # the dynamics are the same in units of the model, and sigma is linear in s
    strong = relaxed_surface_tension(4.0, 8, 12, settle_s=0.1, average_s=0.05, viscosity=2e-3)
    assert strong.dt_s == pytest.approx(0.5 * small.dt_s)
    assert strong.sigma_N_m == pytest.approx(4.0 * small.sigma_N_m, rel=1e-6)


def test_fixed_particles_stay_in_place():
    from dropsph.isph import FlowModels, FlowSolver
    from dropsph.lattice import box
    from dropsph.particles import Particles
    from dropsph.physics.pairwise import strength_table

    wall = box((-10 * L0, -3 * L0), (10 * L0, 0.0), L0)
    drop = ball(5 * L0, L0, 2)
    drop = drop[drop[:, 1] > 0]
    x = np.vstack([wall, drop])
    phase = np.concatenate([np.full(len(wall), Phase.SOLID), np.zeros(len(drop))]).astype(np.int8)
    p = Particles.from_arrays(x, phase, L0, 300.0, 998.0)
    solver = FlowSolver(p, FlowModels(cohesion=strength_table(1.0, liquid_solid=0.9)), fixed=phase == Phase.SOLID)
    for _ in range(20):
        solver.step(min(2e-3, solver.stable_dt()))
    assert np.array_equal(solver.p.x[: len(wall)], wall)
    assert np.all(solver.p.v[: len(wall)] == 0.0)
    assert np.max(np.abs(solver.p.x[len(wall):] - drop)) > 0  # the liquid moves


def test_suspension_run_writes_morphology(short_run):
    from dropsph.run_folder import read_history

    s = json.loads((short_run / "summary.json").read_text())
    for key in ("porosity", "mean_pore_size_m", "solid_cluster_count", "mean_cluster_size", "surface_solid_fraction",
                "first_period_end_s", "liquid_mass_fraction"):
        assert key in s
    assert 0 < s["liquid_mass_fraction"] < 1
    assert s["solid_cluster_count"] >= 1
    h = read_history(short_run / "history.csv")
    for key in ("liquid_mass_fraction", "normalised_drying_rate", "surface_solid_fraction", "solid_cluster_count",
                "porosity", "mean_pore_size_m"):
        assert key in h and np.all(np.isfinite(h[key]))
    # liquid lost equals mass evaporated, to round-off
    lost = h["liquid_mass_kg"][0] - h["liquid_mass_kg"]
    assert np.max(np.abs(lost - h["evaporated_mass_kg"])) < 1e-12 * h["liquid_mass_kg"][0]
    assert np.all(np.diff(h["liquid_mass_kg"]) < 0)
    assert (short_run / "snapshots.png").exists() and (short_run / "history.png").exists()


def test_figure_and_compare(short_run, tmp_path, run_cli):
    fig = tmp_path / "fig.png"
    r = run_cli("figure", str(short_run), str(short_run), "--out", str(fig))
    assert r.returncode == 0, r.stderr
    assert fig.exists() and (tmp_path / "fig-drying.png").exists()
    r = run_cli("compare", str(short_run), str(short_run))
    assert r.returncode == 0, r.stderr
    rows = {line.split()[0]: line.split()[1:] for line in r.stdout.splitlines()[1:]}
    assert rows["porosity"][0] == rows["porosity"][1]
    for bad in (tmp_path / "missing", fig):
        r = run_cli("compare", str(bad))
        assert r.returncode == 2 and "no summary.json" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    (tmp_path / "broken").mkdir()
    (tmp_path / "broken" / "summary.json").write_text("{")
    r = run_cli("figure", str(tmp_path / "broken"), "--out", str(tmp_path / "f2.png"))
    assert r.returncode == 2 and "not valid JSON" in r.stderr and not (tmp_path / "f2.png").exists()


def test_calibrate_cli(run_cli):
    r = run_cli("calibrate", "--s", "2")
    assert r.returncode == 0, r.stderr
    sigma = float(r.stdout.split("Kirkwood-Buff, lattice)")[1].split()[0])
    assert sigma == pytest.approx(2 * flat_surface_tension(1.0), rel=1e-5)
    assert run_cli("calibrate", "--s", "-1").returncode == 2
    r = run_cli("calibrate", "--slab", "3")
    assert r.returncode == 2 and "--slab" in r.stderr


def test_liquid_droplet_dries_at_a_constant_normalised_rate(tmp_path):
    """With liquid all over its surface the drying rate follows the droplet's perimeter: the
    normalised rate stays constant (the falling rate with solids is checked in ``make validate``)."""
    from dropsph.runner import run_case
    from dropsph.scenarios import builtin_case

    case = builtin_case("suspension-large-strong", ("geometry.radius_m=2.5e-3", "geometry.solid_pitch_spacings=40",
                                                    "run.t_end_s=0.5", "run.output_interval_s=0.05"))
    res = run_case(case, tmp_path / "liquid", figures=False)
    rate = np.array([r["normalised_drying_rate"] for r in res.history if r["t_s"] >= 0.1])
    assert res.history[-1]["liquid_mass_fraction"] < 0.8
    assert np.all(rate > 0.9)
    assert np.max(np.abs(rate / rate.mean() - 1)) < 0.05


def test_virial_pressure_is_negative_for_attraction_and_positive_for_repulsion():
    from dropsph.calibrate import virial_pressure
    from dropsph.isph import FlowModels, FlowSolver
    from dropsph.particles import Particles
    from dropsph.physics.pairwise import strength_table

    for gap, sign in ((2.0, -1.0), (0.6, 1.0)):
        x = np.array([[0.0, 0.0], [gap * L0, 0.0]])
        p = Particles.from_arrays(x, Phase.LIQUID, L0, 300.0, 998.0)
        pv = virial_pressure(FlowSolver(p, FlowModels(cohesion=strength_table(1.0))))
        assert np.all(np.sign(pv) == sign) and pv[0] == pytest.approx(pv[1])


def test_contact_angle_falls_as_the_liquid_solid_attraction_grows():
    from dropsph.calibrate import contact_angle
    weak = contact_angle(0.5, radius_spacings=8, settle_s=0.3, average_s=0.3)
    strong = contact_angle(1.3, radius_spacings=8, settle_s=0.3, average_s=0.3)
    assert weak.samples > 10 and strong.samples > 10
    assert weak.angle_deg > 110.0  # non-wetting: the drop beads up
    assert strong.angle_deg < 75.0  # wetting: the drop spreads


@pytest.mark.parametrize("start", [45.0, 90.0, 135.0])
def test_a_sessile_cap_has_the_half_discs_area_and_its_starting_angle(start):
    from dropsph.calibrate import _angle_on_slab, sessile_cap
    from dropsph.isph import FlowModels, FlowSolver
    from dropsph.lattice import box
    from dropsph.particles import Particles
    from dropsph.physics.pairwise import strength_table
    R, l0 = 12.0, 0.25e-3
    half_disc = ball(R * l0, l0, 2)
    half_disc = half_disc[half_disc[:, 1] > 0]
    cap = sessile_cap(R, l0, start)
    assert abs(len(cap) - len(half_disc)) <= 0.03 * len(half_disc)  # the same area to the lattice's rounding
    if start == 90.0:
        assert np.array_equal(cap, half_disc)
    slab = box((-4 * R * l0, -4 * l0), (4 * R * l0, 0.0), l0)
    x = np.vstack([slab, cap])
    phase = np.r_[np.full(len(slab), Phase.SOLID), np.full(len(cap), Phase.LIQUID)].astype(np.int8)
    p = Particles.from_arrays(x, phase, L0, 300.0, 998.0, body=np.where(phase == Phase.SOLID, 0, -1))
    s = FlowSolver(p, FlowModels(cohesion=strength_table(1.0)))
    s.step(1e-5)
    assert _angle_on_slab(s, l0)[0] == pytest.approx(start, abs=4.0)
    with pytest.raises(ValueError, match="start_deg"):
        sessile_cap(R, l0, 180.0)


def test_kirkwood_buff_kinetic_and_virial_terms_enter_with_one_sign():
    """p_N - p_T from the agitation (normal velocities) and from a repulsive normal pair both raise
    the tension; the Laplace estimate adds its kinetic pressure the same way."""
    from dropsph.calibrate import _slab_tension
    from dropsph.kernels import smoothing_length
    from dropsph.neighbours import Boundaries, build_pairs

    l0, L, rho = 0.25e-3, 8 * 0.25e-3, 998.0
    x = np.array([[0.5 * L, 1e-3], [0.5 * L + 1e-3, 5e-3]])  # farther apart than the cut-off: no pair force
    pairs = build_pairs(x, smoothing_length(l0), Boundaries(periodic=((0, 0.0, L),)))
    v = np.array([[0.0, 0.01], [0.0, -0.01]])
    m = rho * l0**2
    kinetic = _slab_tension(x, v, pairs, l0, 3.1 * l0, 0.0, rho, L)
    assert kinetic == pytest.approx(m * 2 * 0.01**2 / (2 * L), rel=1e-12)
    close = np.array([[0.5 * L, 1e-3], [0.5 * L, 1e-3 + 0.5 * l0]])  # closer than l0 along y: repelled
    pairs = build_pairs(close, smoothing_length(l0), Boundaries(periodic=((0, 0.0, L),)))
    assert _slab_tension(close, np.zeros_like(close), pairs, l0, 3.1 * l0, 1.0, rho, L) > 0


def test_detached_particles_are_those_outside_the_largest_body():
    l0 = 1e-4
    drop = ball(10 * l0, l0, 2)
    flung = np.array([[30 * l0, 0.0], [0.0, -40 * l0], [0.0, -40 * l0 - l0]])  # one alone, one pair
    near = np.array([[10.5 * l0 + 2.0 * l0, 0.0]])  # 2 l0 off the outline: within the support, attached
    x = np.vstack([drop, flung, near])
    pairs = build_pairs(x, smoothing_length(l0))
    cond = np.ones(len(x), bool)
    assert detached_particles(pairs, cond) == 3
    assert detached_particles(build_pairs(drop, smoothing_length(l0)), np.ones(len(drop), bool)) == 0
    # particles that are not condensed (evaporated, gas) do not count and do not join bodies
    cond[-4] = False
    assert detached_particles(pairs, cond) == 2
    assert detached_particles(pairs, np.zeros(len(x), bool)) == 0


def _owned_radius(count, dim):
    """Radius of the disc/ball that ``count`` particles of volume l0^dim fill."""
    from dropsph.morphology import equivalent_radius

    return equivalent_radius(count * L0 ** dim, dim)


@pytest.mark.parametrize("dim, radius", [(2, 20), (3, 10)])
def test_radial_structure_of_a_uniform_solid_disc_and_a_liquid_one(dim, radius):
    from dropsph.morphology import radial_structure

    x = ball(radius * L0, L0, dim)
    solid = radial_structure(x, np.full(len(x), Phase.SOLID), L0)
    assert abs(solid.radius_m / _owned_radius(len(x), dim) - 1) < 0.02
    assert np.all(np.abs(solid.solid_fraction - 1) < 0.02) and solid.outer_shell_solid_fraction > 0.98
    assert abs(solid.shell_thickness_m - solid.radius_m) < L0  # solid to the centre
    assert solid.hollowness < 0.02 and solid.core_void_fraction < 0.02
    liquid = radial_structure(x, np.full(len(x), Phase.LIQUID), L0)
    assert np.all(liquid.solid_fraction == 0) and np.all(np.abs(liquid.liquid_fraction - 1) < 0.02)
    assert liquid.shell_thickness_m == 0.0
    assert liquid.hollowness > 0.98 and liquid.core_liquid_fraction > 0.98 and liquid.core_void_fraction < 0.02


@pytest.mark.parametrize("dim, radius, shell", [(2, 20, 5), (2, 20, 8), (3, 10, 4)])
def test_radial_structure_finds_a_solid_shell_of_known_thickness(dim, radius, shell):
    """A liquid core inside a solid shell: the thickness is the owned shell's (outer minus inner
    owned radius) within one spacing; the shell is solid and the core liquid."""
    from dropsph.morphology import radial_structure

    x = ball(radius * L0, L0, dim)
    r = np.linalg.norm(x, axis=1)
    phase = np.where(r > (radius - shell) * L0, Phase.SOLID, Phase.LIQUID).astype(np.int8)
    got = radial_structure(x, phase, L0)
    expected = _owned_radius(len(x), dim) - _owned_radius(int(np.sum(phase == Phase.LIQUID)), dim)
    assert abs(got.shell_thickness_m - expected) < L0
    assert got.outer_shell_solid_fraction > 0.98
    assert got.core_liquid_fraction > 0.98 and got.hollowness > 0.98


@pytest.mark.parametrize("dim, radius", [(2, 20), (3, 10)])
def test_radial_structure_of_a_hollow_ring(dim, radius):
    """Solid ring with an empty core (its particles gone): the core is void, the shell is the ring."""
    from dropsph.morphology import radial_structure

    x = ball(radius * L0, L0, dim)
    r = np.linalg.norm(x, axis=1)
    phase = np.where(r > 0.5 * radius * L0, Phase.SOLID, Phase.GAS).astype(np.int8)
    got = radial_structure(x, phase, L0, core_fraction=0.4)
    assert got.core_void_fraction > 0.98 and got.hollowness > 0.98
    kept = int(np.sum(phase == Phase.SOLID))
    inner = _owned_radius(len(x) - kept, dim)  # the hole the missing particles owned
    assert abs(got.shell_thickness_m - (got.radius_m - inner)) < L0
    assert abs(got.radius_m / _owned_radius(len(x), dim) - 1) < 0.02  # the envelope fills the hole
    assert radial_structure(x, np.full(len(x), Phase.GAS), L0) is None


def test_coordination_numbers_count_touching_bodies():
    from dropsph.morphology import coordination_numbers

    disc = ball(2.0 * L0, L0, 2)
    chain = [disc + np.array([k * 4.0 * L0, 0.0]) for k in range(5)]  # touching neighbours (as in _two_discs)
    lone = disc + np.array([0.0, 20.0 * L0])
    x = np.vstack(chain + [lone])
    body = np.concatenate([np.full(len(disc), k) for k in range(6)])
    phase = np.full(len(x), Phase.SOLID, np.int8)
    assert list(coordination_numbers(x, body, phase, L0)) == [1, 2, 2, 2, 1, 0]
    assert list(solid_clusters(x, body, phase, L0)) == [5, 1]
    assert coordination_numbers(x, np.full(len(x), -1), phase, L0).size == 0


@pytest.mark.parametrize("dim, shape, radius", [(2, (90, 80), 8), (3, (40, 44, 36), 5), (3, (30, 30, 30), 3)])
def test_the_closing_by_distance_maps_equals_the_structuring_element_closing(dim, shape, radius):
    """Blobs of random balls with a margin (the distance-map path) and touching the image's edge
    (the structuring-element path): the closing is the same voxel for voxel."""
    from scipy import ndimage

    from dropsph.morphology import _ball, ball_closing

    rng = np.random.default_rng(dim * 100 + radius)
    for margin in (radius + 2, 0):
        img = np.zeros(shape, bool)
        grids = np.indices(shape)
        for _ in range(12):
            c = [rng.uniform(margin + 3, n - margin - 4) for n in shape]
            rr = rng.uniform(1.5, 4.0)
            img |= sum((g - ci) ** 2 for g, ci in zip(grids, c)) <= rr * rr
        expected = ndimage.binary_closing(img, structure=_ball(radius, dim))
        got = ball_closing(img, radius)
        assert np.array_equal(got, expected)
        assert (got & ~img).any()  # it closed something
    assert not ball_closing(np.zeros(shape, bool), radius).any()


def test_the_pore_granulometry_on_grown_boxes_equals_it_on_the_whole_image():
    """Each radius's distance map is taken on the centres' bounding box grown by the radius: the
    same covered shares as on the whole image (the granulometry written out on whole images)."""
    from scipy import ndimage

    from dropsph.morphology import _grown_box, structure_images

    rng = np.random.default_rng(5)
    x = ball(8 * L0, L0, 3)
    phase = np.where(rng.random(len(x)) < 0.4, Phase.SOLID, Phase.LIQUID)
    phase[np.linalg.norm(x - [2 * L0, 0, 0], axis=1) < 3.5 * L0] = Phase.GAS  # a large pore off centre
    img = structure_images(x, phase, L0, cells=True)
    pores = img.envelope & ~img.solid
    depth = ndimage.distance_transform_edt(pores)
    whole = []
    for r in range(1, int(depth.max()) + 1):
        reach = ndimage.distance_transform_edt(~(depth >= r))
        whole.append(np.count_nonzero(pores & (reach < r)) / pores.sum())
    got = pore_structure(x, phase, L0)
    shares = -np.diff(np.concatenate([[1.0], whole, [0.0]]))
    assert np.allclose(got.pore_volume_fraction, shares[:len(got.pore_volume_fraction)], rtol=0, atol=1e-15)
    assert len(whole) > 5
    box = _grown_box(depth >= 3, 3)
    assert all(s.start >= 0 and s.stop <= n for s, n in zip(box, depth.shape))
