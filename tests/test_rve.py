import json

import numpy as np
import pytest

from dropsph.rve import (Structure, effective_diffusivity, maxwell, random_packing, rayleigh_square_array,
                         reservoir_offset, square_array, structure_from_csv, structure_from_run)

L0 = 0.25e-3


@pytest.mark.parametrize("size", [(10, 10), (4, 40), (8, 80), (6, 6, 12)])
def test_empty_box_returns_the_free_diffusivity(size):
    r = effective_diffusivity(Structure(np.empty((0, len(size))), np.empty(0), np.asarray(size) * L0), L0)
    assert r.porosity == 1.0 and r.closed_porosity == 0.0
    assert abs(r.D_eff_over_D - 1.0) < 1e-9  # the face offset is a lattice constant, the same for every L
    assert abs(r.tortuosity - 1.0) < 1e-9


def test_reservoir_offset_is_under_one_spacing():
    assert 0.5 < reservoir_offset(2) < 0.7 and 0.5 < reservoir_offset(3) < 0.7


@pytest.mark.parametrize("phi", [0.1, 0.2, 0.3, 0.4])
def test_square_array_of_cylinders_matches_rayleigh(phi):
    r = effective_diffusivity(square_array(phi, 40 * L0, (1, 2)), L0)
    solid = 1.0 - r.porosity
    assert abs(solid - phi) < 0.01
    expected = float(rayleigh_square_array(solid))
    assert abs(r.D_eff_over_D / expected - 1.0) < 0.05
    # Maxwell's dilute result is within 1 % of Rayleigh's up to phi = 0.4
    assert abs(float(maxwell(phi)) / float(rayleigh_square_array(phi)) - 1.0) < 0.01


def test_square_array_converges_under_refinement():
    err = []
    for n in (20, 40, 80):
        r = effective_diffusivity(square_array(0.4, n * L0, (1, 2)), L0)
        err.append(abs(r.D_eff_over_D / float(rayleigh_square_array(1.0 - r.porosity)) - 1.0))
    assert err[0] > err[1] > err[2] and err[2] < 0.03


@pytest.mark.parametrize("phi", [0.1, 0.2])
def test_cubic_array_of_spheres_matches_maxwell(phi):
    r = effective_diffusivity(square_array(phi, 20 * L0, (1, 1, 2), dim=3), L0)
    assert abs(r.D_eff_over_D / float(maxwell(1.0 - r.porosity, 3)) - 1.0) < 0.05


def test_blocking_layer_and_closed_pores():
    W = 20 * L0
    # a row of overlapping discs across the box stops all diffusion
    wall = Structure(np.column_stack([np.arange(0, 20, 2) * L0, np.full(10, 10 * L0)]), 1.5 * L0, (W, W))
    r = effective_diffusivity(wall, L0)
    assert r.D_eff_over_D == 0.0 and r.tortuosity == np.inf
    # a ring of overlapping discs encloses a pore that carries no flux but counts as porosity
    a = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    ring = Structure(np.column_stack([10 + 5 * np.cos(a), 20 + 5 * np.sin(a)]) * L0, 1.2 * L0, (W, 2 * W))
    r = effective_diffusivity(ring, L0)
    assert 0.0 < r.closed_porosity < 0.15
    assert 0.0 < r.D_eff_over_D < 1.0


def test_random_packing_has_no_overlaps_and_its_fraction(rng):
    s = random_packing(0.3, 5 * L0, (60 * L0, 60 * L0), rng)
    d = s.centres[:, None, :] - s.centres[None, :, :]
    d -= s.size * np.round(d / s.size)
    dist = np.sqrt((d**2).sum(-1))[~np.eye(len(s.centres), dtype=bool)]
    assert dist.min() >= 2 * 5 * L0
    frac = len(s.centres) * np.pi * (5 * L0) ** 2 / np.prod(s.size)
    assert abs(frac - 0.3) < 0.01
    r = effective_diffusivity(s, L0)
    assert abs((1.0 - r.porosity) - 0.3) < 0.02
    # random cylinders obstruct more than the square array (Maxwell is a bound for dilute ones)
    assert 0.4 < r.D_eff_over_D < float(maxwell(0.3))


def test_bad_structures():
    with pytest.raises(ValueError, match="whole number"):
        effective_diffusivity(Structure(np.empty((0, 2)), np.empty(0), (10.3 * L0, 10 * L0)), L0)
    with pytest.raises(ValueError, match="radii"):
        Structure([[0.0, 0.0]], [-1.0], (1.0, 1.0))
    with pytest.raises(ValueError, match="solid fraction"):
        square_array(0.9, 1.0, (1, 1))


def test_structure_csv(tmp_path):
    f = tmp_path / "balls.csv"
    f.write_text("x,y,radius\n0.0025,0.0025,0.001\n")
    s = structure_from_csv(f, (0.005, 0.005))
    assert s.centres.shape == (1, 2) and s.radii[0] == 0.001
    f.write_text("x,radius\n1,2\n")
    with pytest.raises(ValueError, match="missing column"):
        structure_from_csv(f, (0.005, 0.005))


def test_rve_from_a_suspension_run(short_run):
    s = structure_from_run(short_run / "snapshots.h5", L0, window=1.0)
    assert s.centres.shape[0] >= 2 and np.all(s.radii > 0.5 * L0)
    r = effective_diffusivity(s, L0)
    assert 0.0 < r.porosity < 1.0 and 0.0 <= r.D_eff_over_D <= 1.0


def test_rve_cli(run_cli, tmp_path):
    out = tmp_path / "rve.json"
    r = run_cli("rve", "--random", "0.2", "--samples", "3", "--cell", "5e-3", "--radius", "1e-3", "--out", str(out))
    assert r.returncode == 0, r.stderr
    data = json.loads(out.read_text())
    for key in ("porosity", "D_eff_over_D", "tortuosity"):
        assert key in data and key in data["std"]
    assert len(data["samples"]) == 3
    assert data["std"]["porosity"] >= 0.0 and 0.0 < data["D_eff_over_D"] < 1.0


@pytest.mark.parametrize("args, message", [
    ((), "exactly one of"),
    (("--array", "0.2", "--random", "0.2"), "exactly one of"),
    (("--array", "0.2", "--dim", "4"), "--dim"),
    (("--array", "0.9"), "solid fraction"),
    (("--random", "0.2", "--samples", "0"), "--samples"),
    (("--structure", "nope.csv", "--box", "1e-3,1e-3"), "no such file"),
    (("--structure", "nope.csv"), "needs --box"),
    (("--run", "nowhere"), "no snapshots.h5"),
    (("--array", "0.2", "--box", "1e-3"), "--box"),
])
def test_rve_cli_bad_input(run_cli, tmp_path, args, message):
    out = tmp_path / "rve.json"
    r = run_cli("rve", *args, "--out", str(out))
    assert r.returncode == 2
    assert message in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not out.exists()
