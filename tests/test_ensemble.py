"""Ensembles: seeded random inputs of a suspension, the statistics of the members, ``dropsph ensemble``."""

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from processes import dask_workers
from scipy.spatial.distance import pdist

from dropsph.scenarios.suspension import solid_centres, suspension_particles
from dropsph.statistics import describe, excludes_zero, welch

# a small suspension (10 spacings radius, 9 solids) for a few steps: members of a few seconds
SMALL = ["--set", "geometry.radius_m=2.5e-3", "--set", "run.t_end_s=0.03", "--set", "run.output_interval_s=0.01",
         "--set", "random.jitter_spacings=0.05"]


def test_describe_is_the_t_interval_of_the_mean():
    y = [1.0, 2.0, 4.0, 7.0, 11.0, 16.0, 22.0, 29.0]
    d = describe(y + [float("nan"), None])  # undefined values are left out
    mean, sd = np.mean(y), np.std(y, ddof=1)
    assert d["n"] == 8 and math.isclose(d["mean"], mean) and math.isclose(d["std"], sd)
    assert math.isclose(d["sem"], sd / math.sqrt(8))
    t = 2.364624251592785  # Student's t, 97.5 % quantile, 7 degrees of freedom
    assert np.allclose(d["ci95"], [mean - t * sd / math.sqrt(8), mean + t * sd / math.sqrt(8)], rtol=1e-12)
    assert describe([3.0])["n"] == 1 and math.isnan(describe([3.0])["ci95"][0])
    assert describe([])["n"] == 0


def test_welch_interval_follows_the_welch_satterthwaite_formula():
    rng = np.random.default_rng(0)
    a, b = rng.normal(1.0, 1.0, 8), rng.normal(0.0, 3.0, 6)
    w = welch(a, b)
    va, vb = a.var(ddof=1) / 8, b.var(ddof=1) / 6
    nu = (va + vb) ** 2 / (va**2 / 7 + vb**2 / 5)
    from scipy.stats import t

    half = t.ppf(0.975, nu) * math.sqrt(va + vb)
    d = a.mean() - b.mean()
    assert math.isclose(w["dof"], nu, rel_tol=1e-10) and math.isclose(w["difference"], d)
    assert np.allclose(w["ci95"], [d - half, d + half], rtol=1e-10)
    assert welch([2.0, 2.0, 2.0], [1.0, 1.0])["ci95"] == [1.0, 1.0]  # no spread: the exact difference
    assert excludes_zero([0.1, 0.5], ">") and not excludes_zero([0.1, 0.5], "<")
    assert excludes_zero([-0.5, -0.1], "<") and not excludes_zero([-0.1, 0.2], ">")
    assert not excludes_zero([float("nan"), 1.0], ">")


@pytest.mark.parametrize("diameter,pitch", [(4, 7), (2, 4)])
def test_random_placement_keeps_the_lattice_count_size_and_spacing(diameter, pitch):
    lattice = suspension_particles(20, 0.25e-3, diameter, pitch)
    centres = solid_centres(20, diameter, pitch, "random", np.random.default_rng(5))
    assert len(centres) == len(solid_centres(20, diameter, pitch))
    assert pdist(centres).min() >= diameter + 1.0 - 1e-12  # no two closer than a diameter plus a spacing
    assert np.hypot(centres[:, 0], centres[:, 1]).max() < 20 - 2.0 - 0.5 * diameter
    p = suspension_particles(20, 0.25e-3, diameter, pitch, placement="random", seed=5)
    assert p.n == lattice.n and np.array_equal(p.x, lattice.x)  # the particles stay on the lattice
    sizes = np.bincount(p.body[p.body >= 0])
    assert np.all(sizes == np.bincount(lattice.body[lattice.body >= 0])[0])  # every disc the lattice's disc
    assert np.count_nonzero(p.body >= 0) == np.count_nonzero(lattice.body >= 0)  # same solid fraction
    again = suspension_particles(20, 0.25e-3, diameter, pitch, placement="random", seed=5)
    other = suspension_particles(20, 0.25e-3, diameter, pitch, placement="random", seed=6)
    assert np.array_equal(again.body, p.body) and not np.array_equal(other.body, p.body)


def test_a_random_packing_that_cannot_fit_is_refused_with_the_key():
    with pytest.raises(ValueError, match="random.solid_placement: .* do not fit a random packing"):
        solid_centres(20, 4, 4.5, "random", np.random.default_rng(0))


def test_jitter_moves_liquid_particles_and_whole_solids_within_the_bound():
    base = suspension_particles(20, 0.25e-3, 4, 7)
    p = suspension_particles(20, 0.25e-3, 4, 7, jitter_spacings=0.1, seed=3)
    d = p.x - base.x
    assert np.abs(d).max() <= 0.1 * 0.25e-3 and np.abs(d).max() > 0.09 * 0.25e-3
    for b in range(p.body.max() + 1):
        members = p.body == b
        assert np.allclose(d[members], d[members][0], atol=1e-18)  # the disc moves as a whole
    liquid = p.body < 0
    assert np.std(d[liquid, 0]) > 0.05 * 0.25e-3  # each liquid particle its own displacement
    assert np.array_equal(p.x, suspension_particles(20, 0.25e-3, 4, 7, jitter_spacings=0.1, seed=3).x)


def test_a_solids_free_suspension_is_the_liquid_disc():
    p = suspension_particles(20, 0.25e-3, 4, 7, solids=False)
    assert p.n == suspension_particles(20, 0.25e-3, 4, 7).n and np.all(p.body < 0)


def test_stage_statistics_use_the_members_that_reached_each_stage():
    from dropsph.ensemble import statistics

    def rows(fractions, start):
        return [{"t_s": 0.1 * i, "liquid_mass_fraction": f, "porosity": start + i} for i, f in enumerate(fractions)]

    histories = [rows([1.0, 0.85, 0.75, 0.6], 0.0), rows([1.0, 0.92, 0.8, 0.7], 10.0), rows([1.0, 0.95], 20.0)]
    st = statistics([{"porosity": 1.0, "name": "x"}, {"porosity": 2.0}, {"porosity": 4.0}], histories)
    assert st["summary"]["porosity"]["n"] == 3 and "name" not in st["summary"]
    s9 = st["stages"]["0.9"]  # first rows at or below 0.9: 0.85 (porosity 1) and 0.8 (12); the third never got there
    assert s9["reached"] == 2 and s9["values"]["porosity"]["mean"] == 6.5
    assert st["stages"]["0.7"]["reached"] == 2 and st["stages"]["0.7"]["values"]["porosity"]["mean"] == (3 + 13) / 2
    assert st["stages"]["0.5"]["reached"] == 0
    assert st["history"]["t_s"] == [0.0, 0.1, 0.2, 0.30000000000000004]
    assert st["history"]["porosity"]["n"] == [3, 3, 2, 2]
    assert st["history"]["porosity"]["mean"][1] == (1 + 11 + 21) / 3


def _listing(root: Path) -> dict:
    return {str(p): p.stat().st_mtime_ns for p in root.rglob("*")} if root.exists() else {}


@pytest.mark.parametrize("args,message", [
    (["--members", "0"], "--members: an ensemble needs 2 to 1000 members (an interval needs two), got 0"),
    (["--members", "1"], "--members: an ensemble needs 2 to 1000 members"),
    (["--members", "two"], "--members: must be a whole number, got 'two'"),
    (["--members", "3", "--set", "random.seed=1.5"], "random.seed: Input should be a valid integer"),
    (["--members", "3", "--set", "random.seed=-1"], "random.seed: Input should be greater than or equal to 0"),
    (["--members", "3", "--set", "random.jitter_spacings=0"], "no random inputs, so every member would be the same run"),
    (["--members", "3", "--set", "random.jitter_spacings=0.6"], "random.jitter_spacings: Input should be less than or equal to 0.25"),
    (["--members", "3", "--workers", "0"], "--workers: must be >= 1, got 0"),
])
def test_bad_ensemble_input_is_one_line_exit_2_and_writes_nothing(tmp_path, run_cli, args, message):
    before = _listing(tmp_path)
    r = run_cli("ensemble", "suspension-small-weak", "--out", str(tmp_path / "e"), "--set", "random.jitter_spacings=0.05",
                *args)
    assert r.returncode == 2, r.stderr
    assert r.stderr.count("\n") == 1 and message in r.stderr, r.stderr
    assert _listing(tmp_path) == before


@pytest.mark.parametrize("out,message", [("bad\0name", "not a usable path"), (".", "name the ensemble folder itself"),
                                         ("FILE/e", "is not a folder")])
def test_an_unusable_ensemble_folder_is_one_line_exit_2(tmp_path, run_cli, out, message):
    from dropsph.config import CaseError
    from dropsph.ensemble import ensemble_folder
    from dropsph.scenarios import load_case

    if out.startswith("FILE"):
        (tmp_path / "FILE").write_text("a file, not a folder")
        out = str(tmp_path / out)

    with pytest.raises(CaseError, match=message):
        ensemble_folder(load_case("suspension-small-weak"), out)
    if "\0" not in out:
        r = run_cli("ensemble", "suspension-small-weak", "--members", "2", "--set", "random.jitter_spacings=0.05", "--out", out)
        assert r.returncode == 2 and r.stderr.count("\n") == 1 and message in r.stderr, r.stderr


def test_a_case_without_random_inputs_names_what_would_give_some(tmp_path, run_cli):
    r = run_cli("ensemble", "fig1-d2law", "--members", "3", "--out", str(tmp_path / "e"))
    assert r.returncode == 2 and "a 'droplet' case has none" in r.stderr
    r = run_cli("ensemble", "suspension-small-weak", "--members", "3", "--out", str(tmp_path / "e"))
    assert r.returncode == 2 and 'random.solid_placement = "random"' in r.stderr
    assert not (tmp_path / "e").exists()


def test_an_ensemble_folder_of_another_case_is_refused(tmp_path, run_cli):
    (tmp_path / "e").mkdir()
    (tmp_path / "e" / "case.toml").write_text("name = 'other'\n")
    r = run_cli("ensemble", "suspension-small-weak", "--members", "2", "--out", str(tmp_path / "e"), *SMALL)
    assert r.returncode == 2 and "holds an ensemble of another case" in r.stderr
    (tmp_path / "f").mkdir()
    (tmp_path / "f" / "notes.txt").write_text("mine")
    r = run_cli("ensemble", "suspension-small-weak", "--members", "2", "--out", str(tmp_path / "f"), *SMALL)
    assert r.returncode == 2 and "not an ensemble's" in r.stderr
    assert sorted(p.name for p in (tmp_path / "f").iterdir()) == ["notes.txt"]


def test_ensemble_writes_members_table_statistics_and_figure_and_skips_finished_members(tmp_path, run_cli):
    out = tmp_path / "e"
    r = run_cli("ensemble", "suspension-small-weak", "--members", "3", "--out", str(out), *SMALL)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "3 of 3 members finished" in r.stdout and "95 % CI" in r.stdout
    rows = (out / "ensemble.csv").read_text().splitlines()
    assert len(rows) == 4 and rows[0].startswith("member,seed,status,error,")
    assert [row.split(",")[:3] for row in rows[1:]] == [["000", "0", "ok"], ["001", "1", "ok"], ["002", "2", "ok"]]
    rec = json.loads((out / "ensemble.json").read_text())
    assert rec["members"] == 3 and rec["finished"] == 3 and rec["seeds"] == [0, 1, 2] and not rec["failed"]
    assert rec["random_inputs"] == ["random.jitter_spacings"]
    porosity = [json.loads((out / "members" / f"{k:03d}" / "summary.json").read_text())["porosity"] for k in range(3)]
    assert len(set(porosity)) == 3  # the seeds make different runs
    d = rec["summary"]["porosity"]
    assert d["n"] == 3 and math.isclose(d["mean"], np.mean(porosity), rel_tol=1e-12)
    assert d["ci95"][0] < d["mean"] < d["ci95"][1]
    assert rec["stages"]["0.9"]["reached"] == 0  # 0.03 s dry about 4 % of the liquid: no stage reached
    assert len(rec["history"]["t_s"]) == 4 and len(rec["history"]["porosity"]["mean"]) == 4
    assert (out / "ensemble.png").stat().st_size > 10_000
    stamps = {k: (out / "members" / f"{k:03d}" / "summary.json").stat().st_mtime_ns for k in range(3)}
    again = run_cli("ensemble", "suspension-small-weak", "--members", "4", "--out", str(out), *SMALL)
    assert again.returncode == 0, again.stdout + again.stderr
    assert again.stdout.count("skipped (finished)") == 3 and "member 003 ok" in again.stdout
    assert all((out / "members" / f"{k:03d}" / "summary.json").stat().st_mtime_ns == v for k, v in stamps.items())
    assert json.loads((out / "ensemble.json").read_text())["finished"] == 4


def test_an_ensemble_finishes_when_a_worker_dies(tmp_path):
    out = tmp_path / "e"
    sets = [s.replace("run.t_end_s=0.03", "run.t_end_s=0.06") for s in SMALL] + ["--set", "run.checkpoint_wall_s=0.2"]
    cmd = [sys.executable, "-m", "dropsph.cli", "ensemble", "suspension-small-weak", "--members", "4", "--out", str(out),
           "--workers", "2", *sets]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, start_new_session=True)
    deadline = time.monotonic() + 240
    while not list(out.glob("members/*.partial/history.csv")) and time.monotonic() < deadline:
        time.sleep(0.05)
    workers = dask_workers(proc.pid)
    assert len(workers) >= 2, "expected two worker processes"
    os.kill(workers[0], signal.SIGKILL)
    log = proc.communicate(timeout=300)[0].decode()
    assert proc.returncode == 0, log
    rec = json.loads((out / "ensemble.json").read_text())
    assert rec["finished"] == 4 and not rec["failed"]
    assert all((out / "members" / f"{k:03d}" / "summary.json").exists() for k in range(4))
    assert not list(out.glob("members/*.partial"))
