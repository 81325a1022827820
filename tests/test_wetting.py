"""Contact angle of the balanced surface force on a fixed flat wall (dropsph.physics.wetting)."""

import math

import numpy as np
import pytest

from dropsph.capillarity_validation import SPACING, sessile_drop, settled_contact_angle
from dropsph.isph import FlowModels, FlowSolver
from dropsph.particles import Particles, Phase
from dropsph.physics.projection import free_surface
from dropsph.physics.wetting import Wetting


@pytest.mark.parametrize("radius", [10, 16])
@pytest.mark.parametrize("angle", [60.0, 90.0, 120.0])
def test_the_cap_angle_of_a_lattice_cap_is_its_construction(radius, angle):
    s = sessile_drop(radius, angle, angle)
    pairs = s.pairs()
    free = free_surface(s.flow_mass / s.p.rho, pairs) & (s.p.phase == Phase.LIQUID)
    assert abs(s.models.wetting.cap_angle(s.p.x, free, SPACING) - angle) < 2.0


def test_the_contact_line_kink_vanishes_on_a_cap_at_the_prescribed_angle_and_has_its_sign_otherwise():
    from dropsph.physics.capillarity import free_surface_curvature
    for start, prescribed, sign in ((90.0, 90.0, 0), (90.0, 60.0, -1), (90.0, 120.0, 1)):
        s = sessile_drop(16, start, prescribed)
        pairs = s.pairs()
        liquid = s.p.phase == Phase.LIQUID
        free = free_surface(s.flow_mass / s.p.rho, pairs) & liquid
        vol = np.where(liquid, s.flow_mass / s.p.rho, 0.0)
        kappa, normal = free_surface_curvature(s.p.x, vol, free, pairs)
        kinked, band = s.models.wetting.contact_line(s.p.x, liquid, free, kappa, normal, SPACING, pairs)
        assert band.sum() >= 2 and np.all(band <= free)
        # the kink's angle theta_s - theta_d from each band particle's curvature over the circle's
        # (the lattice cap's circle of radius about R; n_b band particles share each contact line)
        n_b = band.sum() / 2
        turn = np.degrees((kinked[band] - 1.0 / (16 * SPACING)) * n_b * SPACING)
        if sign == 0:
            assert np.all(np.abs(turn) < 10.0)  # the local angle of the lattice staircase
        else:
            assert np.all(np.sign(turn) == sign) and np.all(np.abs(turn) > 20.0)  # 30 degrees prescribed away


def test_the_contact_line_slips_and_the_rest_of_the_wall_does_not():
    s = sessile_drop(10, 90.0, 90.0)
    pairs = s.pairs()
    wall = s.p.phase == Phase.SOLID
    band = np.zeros(s.p.n, bool)
    band[np.argmax(np.where(wall, -np.inf, s.p.x[:, 0] - 10 * np.abs(s.p.x[:, 1])))] = True  # the right corner
    keep = Wetting.slip(pairs, band, wall)
    cut = ~keep
    assert np.any(cut)
    ends = np.unique(np.r_[pairs.i[cut], pairs.j[cut]])
    assert np.all(np.linalg.norm(s.p.x[ends] - s.p.x[band][0], axis=1) < 4 * pairs.h)  # only near the contact line
    assert np.all(wall[pairs.i[cut]] ^ wall[pairs.j[cut]])  # only liquid-wall pairs


@pytest.mark.parametrize("start, prescribed", [(90.0, 120.0), (70.0, 90.0)])
def test_a_sessile_drop_settles_at_the_prescribed_angle(start, prescribed):
    r = settled_contact_angle(10, start, prescribed, capillary_times=10.0)
    assert abs(r["angle_deg"] - prescribed) < 5.0
    assert r["rms_speed_over_capillary"] < 0.01


def test_contact_angles_outside_0_to_180_degrees_are_refused():
    for bad in (0.0, 180.0, -5.0, 200.0, math.nan):
        with pytest.raises(ValueError, match="contact angle"):
            Wetting(bad)


def test_surface_tension_with_solids_needs_a_contact_angle_on_a_fixed_wall():
    x = np.array([[0.0, 0.0], [SPACING, 0.0], [0.0, -SPACING]])
    phase = np.array([Phase.LIQUID, Phase.LIQUID, Phase.SOLID], np.int8)
    p = Particles.from_arrays(x, phase, SPACING, 300.0, 998.0)
    with pytest.raises(ValueError, match="contact angle"):
        FlowSolver(p, FlowModels(surface_tension=0.072))
    with pytest.raises(ValueError, match="contact angle"):  # a wetting model but a solid that moves
        FlowSolver(p, FlowModels(surface_tension=0.072, wetting=Wetting(60.0)))
    FlowSolver(p, FlowModels(surface_tension=0.072, wetting=Wetting(60.0)), fixed=phase == Phase.SOLID)


def test_the_angle_and_the_pull_where_a_flat_surface_meets_a_disc():
    w = Wetting(60.0, wall_point=None)
    r = 6 * SPACING
    for depth in (-3.0, 0.0, 2.0):  # disc centre below (+), at and above the flat surface y = 0
        w.set_discs([[0.0, depth * SPACING]], [r])
        big = 1e5 * SPACING  # the flat surface as a huge circle, the liquid below
        centre = np.array([0.0, -big])
        expected = math.degrees(math.acos(-depth * SPACING / r))
        assert abs(math.degrees(w._angle(centre, big, 1.0, 0)) - expected) < 0.1
        point, t = w._disc_line(centre, big, 1.0, 0, np.array([r, 0.0]))
        assert abs(point[1]) < 1e-3 * SPACING and point[0] > 0
        assert abs(t[1]) < 1e-3 and t[0] > 0.999  # along the surface, away from the disc
    w.set_discs([[0.0, 0.0]], [r])
    w.lines = [(0, np.array([5 * SPACING, 0.0]), np.array([1.0, 0.0]), 0.5),
               (0, np.array([-5 * SPACING, 0.0]), np.array([-0.6, 0.8]), 0.5)]
    force, torque = w.disc_forces(0.072)
    assert np.allclose(force[0], 0.072 * 0.5 * np.array([0.4, 0.8]))
    assert np.isclose(torque[0], 0.072 * 0.5 * (-5 * SPACING * 0.8 - 0.0), rtol=1e-12)
    # a concave surface (liquid outside its circle) meeting a disc
    c1, rho = np.array([0.0, 2 * r]), 1.5 * r
    point, t = w._disc_line(c1, rho, -1.0, 0, np.array([r, r]))
    assert abs(np.linalg.norm(point - c1) - rho) < 1e-12 and abs(np.linalg.norm(point) - r) < 1e-12
    n_liquid = -(point - c1) / rho  # the liquid lies outside this circle: its outward normal points to the centre
    expected = math.degrees(math.acos(n_liquid @ point / r))
    assert abs(math.degrees(w._angle(c1, rho, -1.0, 0)) - expected) < 1e-9 and 0 < expected < 90
    assert abs(t @ n_liquid) < 1e-12 and t @ point > 0


def test_a_floating_disc_is_pulled_by_its_contact_lines_and_momentum_is_kept():
    from dropsph.capillarity_validation import floating_disc_solver
    s = floating_disc_solver(45.0)
    y0 = s.bodies.X[0, 1]
    pulls = []
    for _ in range(20):
        s.step(s.stable_dt())
        force, _ = s.models.wetting.disc_forces(s.models.surface_tension)
        pulls.append(force[0])
        momentum = (s.flow_mass[:, None] * s.p.v).sum(axis=0)
        assert np.abs(momentum).max() < 1e-9 * (s.flow_mass * np.linalg.norm(s.p.v, axis=1)).sum()
    pulls = np.array(pulls)
    assert len(s.models.wetting.lines) >= 2  # a contact line on each side of the disc
    assert np.abs(pulls[:4, 1]).max() < 0.05 * 0.072  # the flat surface pulls sideways, the two sides cancel
    # at 45 deg the liquid climbs the disc: the meniscus pulls it down and it sinks from the start
    # (it rose by 0.18 spacings in these 20 steps while the surface force on its own particles moved it)
    assert pulls[-1, 1] < -0.02 * 0.072 and s.bodies.X[0, 1] < y0 - 0.02 * SPACING


def test_the_sessile_drop_case_runs_from_the_command_line_and_reports_its_angle(tmp_path, run_cli):
    import csv
    import json

    out = tmp_path / "run"
    r = run_cli("run", "sessile-drop", "--quiet", "--set", "run.t_end_s=0.01", "--set", "run.output_interval_s=0.005",
                "--set", "solids.contact_angle_deg=120", "--out", out)
    assert r.returncode == 0, r.stderr
    for name in ("config.toml", "history.csv", "summary.json", "snapshots.h5", "snapshots.xdmf", "history.png"):
        assert (out / name).is_file(), name
    rows = list(csv.DictReader((out / "history.csv").open()))
    assert len(rows) == 3 and abs(float(rows[0]["contact_angle_deg"]) - 90.0) < 2.0  # starts as the half-disc
    summary = json.loads((out / "summary.json").read_text())
    assert summary["contact_angle_deg"] == 120.0 and summary["measured_contact_angle_deg"] > float(rows[0]["contact_angle_deg"])
    assert "contact_angle_deg = 120.0" in (out / "config.toml").read_text()


def test_a_disc_under_a_liquid_film_has_no_contact_line_and_one_in_the_surface_has():
    """A contact line is where liquid, solid and gas meet: a disc covered by a film (none of its
    particles at the free surface) gets no band, however thin the film; the same disc put in the
    surface gets its two contact lines."""
    from dropsph.capillarity_validation import floating_disc_solver
    from dropsph.physics.capillarity import free_surface_curvature

    def band_of(solver):
        s = solver
        pairs = s.pairs()
        active = s.active()
        free = free_surface(s.flow_mass / s.p.rho, pairs) & active
        liquid = s.p.phase == Phase.LIQUID
        body = s.p.body
        exposed = np.bincount(body[(body >= 0) & free], minlength=1) > 0
        s.models.wetting.set_discs([s.bodies.X[0]], s.disc_radii, exposed)
        kappa, normal = free_surface_curvature(s.p.x, np.where(liquid, s.flow_mass / s.p.rho, 0.0), free & liquid, pairs)
        kinked, band = s.models.wetting.contact_line(s.p.x, liquid, free & liquid, kappa, normal, SPACING, pairs)
        return exposed[0], band, kinked, kappa

    exposed, band, _, _ = band_of(floating_disc_solver(45.0, radius_spacings=4.0))
    assert exposed and band.sum() >= 2
    lines = np.sign(floating_disc_solver(45.0, radius_spacings=4.0).p.x[band, 0])
    assert set(lines) == {-1.0, 1.0}  # one each side
    s = floating_disc_solver(45.0, radius_spacings=4.0, centre_spacings=-6.5)  # under a film of 2.5 spacings
    exposed, band, kinked, kappa = band_of(s)
    assert not exposed and not band.any() and np.array_equal(kinked, kappa)


def _disc_at_the_end_of_a_neck(half_width: float, length: int):
    """A disc of 4 spacings at 90 deg at the top of a neck of liquid ``2 half_width`` spacings wide
    and ``length`` long on a layer 12 deep (30 wide), after half a stable step."""
    from dropsph.capillarity_validation import _disc_in_liquid
    from dropsph.lattice import box
    g = box((-15 * SPACING, -(length + 12) * SPACING), (15 * SPACING, 5 * SPACING), SPACING) / SPACING
    disc = g[np.linalg.norm(g, axis=1) < 4.0]
    neck = (np.abs(g[:, 0]) < half_width) & (g[:, 1] >= -length) & (g[:, 1] < 0) & (np.linalg.norm(g, axis=1) >= 4.0)
    s = _disc_in_liquid(g[(g[:, 1] < -length) | neck] * SPACING, disc * SPACING, 90.0, 0.1)
    s.step(0.5 * s.stable_dt())
    return s


def test_a_disc_held_by_a_narrow_neck_gets_the_pull_of_both_its_contact_lines():
    """Each contact line's band counts its own particles: a disc held by a neck of liquid four
    spacings wide has its two contact lines within one fit window, and counting the band of both
    in each gave each line half its weight (the pulls summed to one line's, 1.0 instead of 2.0)
    and half its kink.  Each band particle's weight is one over its own line's particles."""
    s = _disc_at_the_end_of_a_neck(2.0, 8)
    lines = [(point, weight) for body, point, _, weight in s.models.wetting.lines if body == 0]
    sides = np.sign([point[0] for point, _ in lines])
    assert set(sides) == {-1.0, 1.0}
    for side in (-1.0, 1.0):  # each line's weights sum to one: one over its own band count
        weights = [w for (point, w), sd in zip(lines, sides) if sd == side]
        assert sum(weights) == pytest.approx(1.0, rel=1e-12)
    force, _ = s.models.wetting.disc_forces(1.0)
    assert force[0, 1] < -1.5  # both lines pull the disc down the neck, each by sigma (here 1 N/m)


@pytest.mark.parametrize("half_width", [2.0, 3.0])
def test_the_dynamic_angle_at_a_disc_on_a_tongue_of_liquid_follows_each_side_of_the_tongue(half_width):
    """A disc at the end of a straight tongue of liquid (``2 half_width`` spacings wide): both sides
    lie within the fit window, and the circle fitted to both spanned the tongue (98-110 deg at a
    width of 4 spacings, 180 deg and no contact point at 6, where the sides meet the disc at 62.3 and
    45.9 deg).  Fitted to its own side, each line's angle is where the side meets the disc,
    ``cos theta = a / R`` (``a`` the side's distance from the axis, ``R`` the disc's surface radius)."""
    s = _disc_at_the_end_of_a_neck(half_width, 16)
    w = s.models.wetting
    side = half_width  # the free surface half a spacing beyond the outer particle centres
    expected = math.degrees(math.acos(side * SPACING / w.radii[0]))
    angles = list(w.dynamic_angles.values())
    assert len(angles) >= 4 and max(abs(a - expected) for a in angles) < 3.0
    points = np.array([point for body, point, _, _ in w.lines if body == 0]) / SPACING
    assert len(points) == len(angles) and np.abs(np.abs(points[:, 0]) - side).max() < 0.1
    assert set(np.sign(points[:, 0])) == {-1.0, 1.0}


def test_the_lens_and_the_equilibrium_distance_of_a_disc_at_a_drop():
    from dropsph.capillarity_validation import disc_at_drop_distance, disc_at_drop_solver, lens_area

    r1, r2, d = 1.0, 0.6, 1.1
    g = np.linspace(-1.2, 1.8, 1501)
    X, Y = np.meshgrid(g, g)
    inside = (X**2 + Y**2 < r1**2) & ((X - d) ** 2 + Y**2 < r2**2)
    assert lens_area(r1, r2, d) == pytest.approx(inside.sum() * (g[1] - g[0]) ** 2, rel=2e-3)
    assert lens_area(r1, r2, 2.0) == 0.0 and lens_area(r1, r2, 0.1) == pytest.approx(math.pi * 0.36)
    area, r = 1000.0, 4.0
    for angle in (45.0, 90.0, 135.0):
        dist = disc_at_drop_distance(area, r, angle)
        c = math.cos(math.radians(angle))
        # the drop's circle meeting the disc at the angle, holding the liquid's area
        rho = c * r + math.sqrt((c * r) ** 2 - r * r + dist * dist)
        assert rho * rho + r * r - 2 * rho * r * c == pytest.approx(dist * dist, rel=1e-9)
        assert math.pi * rho**2 - lens_area(rho, r, dist) == pytest.approx(area, rel=1e-9)
    assert disc_at_drop_distance(area, r, 45.0) < disc_at_drop_distance(area, r, 90.0) < disc_at_drop_distance(area, r, 135.0)
    s = disc_at_drop_solver(90.0)
    disc = s.p.body == 0
    assert disc.sum() > 40 and abs(s.bodies.X[0, 1] / SPACING - 20.0) < 0.5 and abs(s.bodies.X[0, 0]) < 1e-9
    assert np.all(np.linalg.norm(s.p.x[~disc] - s.bodies.X[0], axis=1) >= 4.0 * SPACING - 1e-12)


def test_a_disc_at_a_drop_is_moved_by_the_liquid_s_pressure_and_its_pull_only():
    """A disc of 4 spacings centred on the surface of a drop of 20, at 135 deg, belongs further out
    (23.1 spacings from the drop's centre, where the circles meet at 135 deg): over 0.02 s it moves
    out from the liquid's centroid by more than 2 spacings and momentum is kept.  With the surface
    force on the disc's own particles and the pressure between them in its rigid motion, it went
    in (20.4 to 17.4 spacings)."""
    from dropsph.capillarity_validation import disc_at_drop_distance, disc_at_drop_solver

    s = disc_at_drop_solver(135.0)
    liquid = s.p.phase == Phase.LIQUID
    expected = disc_at_drop_distance(np.count_nonzero(liquid) * SPACING**2, float(s.disc_radii[0]), 135.0) / SPACING
    assert 22.5 < expected < 23.5
    start = np.linalg.norm(s.bodies.X[0] - s.p.x[liquid].mean(axis=0)) / SPACING
    while s.t < 0.02:
        s.step(s.stable_dt())
    momentum = (s.flow_mass[:, None] * s.p.v).sum(axis=0)
    assert np.abs(momentum).max() < 1e-9 * (s.flow_mass * np.linalg.norm(s.p.v, axis=1)).sum()
    centre = s.p.x[liquid].mean(axis=0)
    assert np.linalg.norm(s.bodies.X[0] - centre) / SPACING > start + 2.0
