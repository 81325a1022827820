"""The 3-D suspension droplet (``geometry.dim = 3``): its builder and the morphology metrics on
constructed 3-D structures with known answers."""

import json

import numpy as np
import pytest
from scipy.spatial.distance import pdist

from dropsph.lattice import ball
from dropsph.morphology import coordination_numbers, equivalent_radius, pore_structure, solid_clusters
from dropsph.particles import Phase
from dropsph.scenarios.suspension import solid_centres, suspension_particles

L0 = 0.25e-3


def test_the_3d_lattice_places_equal_solid_balls_inside_a_liquid_sphere():
    p = suspension_particles(10, L0, 4, 5, dim=3)
    assert p.x.shape[1] == 3 and np.array_equal(p.x, ball(10 * L0, L0, 3))
    centres = solid_centres(10, 4, 5, dim=3)
    # the cubic lattice of pitch 5 within 10 - 2 - 2 spacings: the centre and its six neighbours
    assert len(centres) == 7 and p.body.max() + 1 == 7
    sizes = np.bincount(p.body[p.body >= 0])
    # an even diameter centres each ball on a particle: the 33 lattice points within 2 spacings
    assert np.all(sizes == 33)
    for b in range(7):
        x = p.x[p.body == b]
        assert np.linalg.norm(x - x.mean(axis=0), axis=1).max() <= 2 * L0 + 1e-12
        assert np.linalg.norm(x, axis=1).max() <= (10 - 2) * L0  # two spacings inside the surface
    # the solid lattice, its balls centred on particles, sits half a spacing off the sphere's centre
    assert np.allclose(p.x[p.body >= 0].mean(axis=0), 0.5 * L0, atol=1e-12)
    assert np.all(p.phase[p.body >= 0] == Phase.SOLID) and np.all(p.phase[p.body < 0] == Phase.LIQUID)


def test_a_3d_random_packing_keeps_the_count_size_and_spacing():
    lattice = suspension_particles(12, L0, 2, 3, dim=3)
    centres = solid_centres(12, 2, 3, "random", np.random.default_rng(4), dim=3)
    assert centres.shape == solid_centres(12, 2, 3, dim=3).shape
    assert pdist(centres).min() >= 3.0 - 1e-12 and np.linalg.norm(centres, axis=1).max() < 12 - 2 - 1
    p = suspension_particles(12, L0, 2, 3, placement="random", seed=4, dim=3)
    assert np.array_equal(p.x, lattice.x)
    assert np.array_equal(np.bincount(p.body[p.body >= 0]), np.bincount(lattice.body[lattice.body >= 0]))
    assert not np.array_equal(p.body, lattice.body)
    with pytest.raises(ValueError, match="solid balls .* do not fit a random packing"):
        solid_centres(12, 4, 4.2, "random", np.random.default_rng(0), dim=3)


def test_a_3d_jitter_moves_liquid_particles_and_whole_solids():
    base = suspension_particles(10, L0, 4, 5, dim=3)
    p = suspension_particles(10, L0, 4, 5, jitter_spacings=0.1, seed=2, dim=3)
    d = p.x - base.x
    assert 0.09 * L0 < np.abs(d).max() <= 0.1 * L0
    for b in range(p.body.max() + 1):
        assert np.allclose(d[p.body == b], d[p.body == b][0], atol=1e-18)
    assert np.std(d[p.body < 0, 2]) > 0.05 * L0


def test_porosity_of_constructed_3d_structures():
    """Uniform balls, and a solid shell round a spherical pore of half the radius (filled with
    liquid or empty alike).  The particles' cubes tile the lattice, so the pores are exactly the
    pore particles' volume plus the envelope's rim (the closing's fill of the lattice staircase,
    the porosity of a wholly solid ball, falling with R); balls of the particles' volume left
    1/8 of every cell as false pores."""
    rims = [pore_structure(x, np.full(len(x), Phase.SOLID, np.int8), L0).porosity
            for x in (ball(radius * L0, L0, 3) for radius in (8, 16))]
    assert rims[0] < 0.075 and rims[1] < 0.6 * rims[0]  # 6.9 % and 3.8 % (1/8 + rim with balls)
    x = ball(12 * L0, L0, 3)
    r = np.linalg.norm(x, axis=1)
    liquid = pore_structure(x, np.full(len(x), Phase.LIQUID, np.int8), L0)
    assert liquid.porosity == pytest.approx(1.0)
    # the envelope's radius is the radius the particles own (their volume l0^3 each) within a
    # quarter spacing
    assert abs(equivalent_radius(liquid.envelope_volume, 3) - equivalent_radius(len(x) * L0**3, 3)) < 0.25 * L0
    solid = pore_structure(x, np.full(len(x), Phase.SOLID, np.int8), L0)
    assert solid.envelope_volume == liquid.envelope_volume and solid.porosity < 0.05
    rim = solid.porosity * solid.envelope_volume
    core = r < 6 * L0
    filled = pore_structure(x, np.where(core, Phase.LIQUID, Phase.SOLID).astype(np.int8), L0)
    assert filled.porosity * filled.envelope_volume == pytest.approx(rim + core.sum() * L0**3, rel=1e-12)
    assert 6 * L0 < filled.mean_pore_size_m < 12 * L0
    empty = pore_structure(x, np.where(core, Phase.REMOVED, Phase.SOLID).astype(np.int8), L0)
    assert empty.porosity == pytest.approx(filled.porosity)
    small = pore_structure(x, np.where(r < 3 * L0, Phase.LIQUID, Phase.SOLID).astype(np.int8), L0)
    assert small.mean_pore_size_m < 0.6 * filled.mean_pore_size_m


def test_3d_clusters_and_coordination_numbers():
    sphere = ball(2.0 * L0, L0, 3)
    chain = [sphere + np.array([k * 4.0 * L0, 0.0, 0.0]) for k in range(4)]  # neighbours one spacing apart
    lone = sphere + np.array([0.0, 0.0, 20.0 * L0])
    x = np.vstack(chain + [lone])
    body = np.concatenate([np.full(len(sphere), k) for k in range(5)])
    phase = np.full(len(x), Phase.SOLID, np.int8)
    assert list(coordination_numbers(x, body, phase, L0)) == [1, 2, 2, 1, 0]
    assert list(solid_clusters(x, body, phase, L0)) == [4, 1]


def test_the_3d_flat_surface_tension_is_linear_in_s_and_independent_of_the_slab():
    from dropsph.calibrate import flat_surface_tension

    a = flat_surface_tension(1.0, dim=3)
    assert 5e-4 < a < 1e-3  # 7.3e-4 N/m per m/s^2: about three times the 2-D value, more neighbours
    assert flat_surface_tension(1.0, dim=3) > 2.5 * flat_surface_tension(1.0)
    assert flat_surface_tension(2.0, dim=3) == pytest.approx(2.0 * a, rel=1e-12)
    assert flat_surface_tension(1.0, dim=3, width_spacings=12) == pytest.approx(a, rel=1e-10)
    assert flat_surface_tension(1.0, dim=3, thickness_spacings=12) == pytest.approx(a, rel=1e-10)


TINY3D = ["--set", "geometry.dim=3", "--set", "geometry.radius_m=1.75e-3", "--set", "geometry.solid_diameter_spacings=2",
          "--set", "geometry.solid_pitch_spacings=3", "--set", "run.t_end_s=0.01", "--set", "run.output_interval_s=0.005"]


def test_a_3d_suspension_runs_end_to_end_with_its_run_folder(tmp_path, run_cli):
    out = tmp_path / "s3"
    r = run_cli("run", "suspension-large-weak", "--quiet", *TINY3D, "--out", out)
    assert r.returncode == 0, r.stderr
    for name in ("config.toml", "history.csv", "summary.json", "snapshots.h5", "snapshots.xdmf", "history.png",
                 "snapshots.png"):
        assert (out / name).is_file(), name
    s = json.loads((out / "summary.json").read_text())
    assert s["solid_bodies"] == 7 and s["particles"] == len(ball(7 * L0, L0, 3))
    assert s["detached_particles_max"] == 0 and 0 < s["porosity"] < 1
    assert 0.9 < s["liquid_mass_fraction"] < 1.0 and s["shrinkage"] == pytest.approx(1.0, abs=0.05)


def test_a_killed_3d_run_resumes_bit_for_bit(tmp_path, run_cli):
    from test_restart import _final_fields, _kill_at

    args = ["suspension3d-small-strong", "--quiet", *TINY3D[:-4], "--set", "run.t_end_s=0.02", "--set",
            "run.output_interval_s=0.005", "--set", "run.checkpoint_wall_s=0.05"]
    ref = tmp_path / "uninterrupted"
    r = run_cli("run", *args, "--out", ref)
    assert r.returncode == 0, r.stderr
    history = (ref / "history.csv").read_text()
    out = tmp_path / "killed"
    at = _kill_at(args, out, 2, 0.1)
    assert 2 <= at < len(history.splitlines()) - 1
    r = run_cli("run", "--resume", out)
    assert r.returncode == 0, r.stderr
    assert (out / "history.csv").read_text() == history
    final, resumed = _final_fields(ref), _final_fields(out)
    assert resumed.keys() == final.keys() and all(np.array_equal(resumed[k], final[k]) for k in final)


def test_the_coupled_3d_solver_conserves_momentum():
    """Liquid and rigid balls, pair forces, the matrix-free projection and the rigid-body
    projection: the total momentum stays what it was to 1e-10 of the momentum scale ``sum m |v|``."""
    from dropsph.scenarios.suspension import suspension_droplet

    s = suspension_droplet(8, L0, 2, 3, relax=0.05, layers_per_s=0.0, dim=3)
    s.p.v = 1e-3 * np.random.default_rng(1).normal(size=s.p.v.shape)
    p0 = (s.flow_mass[:, None] * s.p.v).sum(axis=0)
    scale = float(np.sum(s.flow_mass * np.linalg.norm(s.p.v, axis=1)))
    used = set()
    for _ in range(10):
        s.step(min(5e-3, s.stable_dt()))
        used.add(s.models.solver.used)
        assert np.abs((s.flow_mass[:, None] * s.p.v).sum(axis=0) - p0).max() < 1e-10 * scale
    assert s.bodies.count == 19 and "matrix-free" in used


def _ball_volume(x: np.ndarray) -> float:
    """The volume [m^3] of the uniform ball with the particles' second moment about their centre,
    each particle a cube of ``L0`` (``<r^2> + L0^2/4 = 3 R^2/5``): exact for a lattice ball up to
    its rounding, and blind to how the surface's particles sit on it."""
    r2 = float(np.mean(np.sum((x - x.mean(axis=0)) ** 2, axis=1)))
    return 4 / 3 * np.pi * (5 / 3 * (r2 + L0 ** 2 / 4)) ** 1.5


@pytest.mark.validation
def test_a_3d_liquid_sphere_at_rest_keeps_its_volume_over_1e4_steps():
    """The suspension liquid (pair force, exact projection with the density-invariant source, the
    symplectic position update) as a sphere of 6 spacings, no solids, no drying.  From the lattice
    its surface layer compacts under its own cohesion (the ball volume falls by 6.5 % in the first
    0.1 s and is 4.8 % below the lattice's at 0.5 s), so the sphere is at rest from 0.5 s; over the
    next 1e4 steps its ball volume stays within 1 % of that at every hundredth step (measured: at
    most 0.90 %, to 12.2 s) and no particle leaves.  Before every connected liquid kept a free
    surface, the sphere burst at 2.0 s, when the ``div r`` test lost its last free particles."""
    from dropsph.scenarios.suspension import suspension_droplet

    s = suspension_droplet(6, L0, 2, 4, relax=0.05, layers_per_s=0.0, dim=3, solids=False)
    s.models.position_update = "symplectic"  # the suspension cases' default
    lattice_volume = _ball_volume(s.p.x)
    while s.t < 0.5:
        s.step(min(5e-3, s.stable_dt()))
    v0, worst = _ball_volume(s.p.x), 0.0
    for k in range(1, 10_001):
        s.step(min(5e-3, s.stable_dt()))
        reach = float(np.linalg.norm(s.p.x - s.p.x.mean(axis=0), axis=1).max())
        assert reach < 2 * 6 * L0, f"a particle left the sphere at step {k} (t = {s.t:.4g} s, {reach / L0:.3g} spacings out)"
        if k % 100 == 0:
            worst = max(worst, abs(_ball_volume(s.p.x) / v0 - 1))
    print(f"3-D sphere at rest: 1e4 steps from {s.t:.3f} s; ball volume at rest {v0 / lattice_volume - 1:+.3%} from "
          f"the lattice, then at most {worst:.3%} from it")
    assert worst < 0.01
