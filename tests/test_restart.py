"""Checkpoints, restart after SIGKILL, and numerical failures (dropsph.loop, dropsph.run_folder)."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from dropsph.checkpoint import FORMAT
from dropsph.run_folder import read_checkpoint
from reference_runs import WEAK_CONTINUUM

# a 0.3 s suspension run (316 particles, about 200 steps) with a checkpoint every 0.05 s of wall time
SUSPENSION = ["suspension-small-weak", "--quiet", "--set", "run.t_end_s=0.3", "--set", "geometry.radius_m=2.5e-3",
              "--set", "run.output_interval_s=0.01", "--set", "run.snapshot_every=2",
              "--set", "run.checkpoint_wall_s=0.05"]
# a small porous layer, 4 s of drying (about 6000 steps), checkpoints every 0.25 s of simulated time
POROUS = ["porous-layer", "--quiet", "--set", "porous.width_spacings=16", "--set", "porous.depth_spacings=8",
          "--set", "porous.gas_spacings=4", "--set", "porous.radii_spacings=[1.5]", "--set", "porous.pitch_large_spacings=5",
          "--set", "porous.pitch_small_spacings=4", "--set", "run.t_end_s=4", "--set", "run.output_interval_s=0.1",
          "--set", "run.checkpoint_interval_s=0.25", "--set", "run.checkpoint_wall_s=1e9"]


def _rows(path: Path) -> int:
    try:
        return max(0, len(path.read_text().splitlines()) - 1)
    except FileNotFoundError:
        return 0


def _kill_at(args, out: Path, rows: int, extra_s: float) -> int:
    """Start ``dropsph run`` in a subprocess, SIGKILL it ``extra_s`` after its history reached
    ``rows`` rows; returns the rows there were when it died."""
    history = Path(str(out) + ".partial") / "history.csv"
    proc = subprocess.Popen([sys.executable, "-m", "dropsph.cli", "run", *args, "--out", str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    while _rows(history) < rows and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    time.sleep(extra_s)
    assert proc.poll() is None, f"the run ended before it was killed: {proc.stderr.read().decode()}"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    return _rows(history)


def _final_fields(folder: Path) -> dict:
    with h5py.File(folder / "snapshots.h5", "r") as f:
        keys = sorted(f["snapshots"])
        last = f["snapshots"][keys[-1]]
        return {"count": len(keys), "t": last.attrs["t_s"], **{k: last[k][()] for k in last}}


@pytest.mark.parametrize("args", [SUSPENSION, POROUS], ids=["suspension", "porous-layer"])
def test_killed_runs_resume_to_the_same_result_bit_for_bit(tmp_path, run_cli, args, request):
    if args is SUSPENSION:
        ref = request.getfixturevalue("suspension_reference")
    else:
        ref = tmp_path / "uninterrupted"
        r = run_cli("run", *args, "--out", ref)
        assert r.returncode == 0, r.stderr
    history = (ref / "history.csv").read_text()
    total = len(history.splitlines()) - 1
    final = _final_fields(ref)
    rng = np.random.default_rng(7)
    # killed early (maybe before any checkpoint), in the middle, late, and while it writes its
    # results (after the last row), at random moments within
    for share in (0.1, 0.45, 0.8, 1.0):
        out = tmp_path / f"killed-{share}"
        at = _kill_at(args, out, max(1, int(share * total)), float(rng.uniform(0.0, 0.3)))
        partial = Path(str(out) + ".partial")
        assert partial.is_dir() and not out.exists()
        assert 1 <= at <= total
        # what the killed run wrote is readable: whole history rows, complete snapshot files
        lines = (partial / "history.csv").read_text().splitlines()
        assert all(line.count(",") == lines[0].count(",") for line in lines)
        for part in (partial / "snapshots.parts").glob("*.h5"):
            with h5py.File(part, "r") as f:
                assert "x" in f[part.stem]
        r = run_cli("run", "--resume", out)
        assert r.returncode == 0, r.stderr
        assert (out / "history.csv").read_text() == history, f"history differs after a kill at row {at}"
        resumed = _final_fields(out)
        assert resumed.keys() == final.keys()
        for k in final:
            assert np.array_equal(resumed[k], final[k]), f"{k} differs after a kill at row {at}"
        assert not partial.exists() and not (out / "checkpoint.h5").exists()


def test_blow_up_stops_with_the_step_time_and_particles_and_a_good_checkpoint(tmp_path, run_cli):
    out = tmp_path / "blown"
    r = run_cli("run", *SUSPENSION, "--out", out, "--set", "numerics.dt_fixed_s=0.05", "--set", "run.output_interval_s=0.3")
    assert r.returncode == 3
    err = r.stderr.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert "numerical failure at step" in err and "(t = " in err and "particle" in err
    partial = Path(str(out) + ".partial")
    assert not out.exists()
    assert "numerical failure" in (partial / "failure.txt").read_text()
    job = read_checkpoint(partial)  # the last good state: readable, finite
    step = int(err.split("step ")[1].split()[0])
    assert job.steps == step - 1
    assert np.isclose(job.t, 0.05 * (step - 1))
    for name, a in job.arrays().items():
        assert np.all(np.isfinite(a)), name
    assert np.all(np.abs(job.model.p.x) < 1.0)


def test_porous_blow_up_names_the_field(tmp_path, run_cli):
    out = tmp_path / "blown"
    r = run_cli("run", *POROUS, "--out", out, "--set", "numerics.dt_fixed_s=0.05", "--set", "run.t_end_s=100",
                "--set", "run.output_interval_s=10")
    assert r.returncode == 3, r.stderr
    assert "vapour pressure is not finite" in r.stderr or "mass is not finite" in r.stderr
    assert read_checkpoint(Path(str(out) + ".partial")).steps > 0


@pytest.mark.parametrize("damage", ["truncate", "foreign", "garbage", "class", "tree", "version"])
def test_damaged_checkpoint_gives_one_line(tmp_path, run_cli, damage):
    out = tmp_path / "run"
    r = run_cli("run", *POROUS, "--out", out, "--set", "numerics.dt_fixed_s=0.05", "--set", "run.t_end_s=100",
                "--set", "run.output_interval_s=10")
    assert r.returncode == 3
    ck = Path(str(out) + ".partial") / "checkpoint.h5"
    if damage == "truncate":
        ck.write_bytes(ck.read_bytes()[:2000])
    elif damage == "foreign":
        with h5py.File(ck, "w") as f:
            f["data"] = np.arange(3)
    elif damage == "garbage":  # an array missing
        with h5py.File(ck, "r+") as f:
            del f["arrays/0"]
    elif damage in ("class", "tree"):
        with h5py.File(ck, "r+") as f:
            text = f["tree"][()].tobytes().decode()
            del f["tree"]
            if damage == "class":  # a class outside dropsph is never looked up
                tree = json.loads(text)
                tree[0] = "object:os:system"
                text = json.dumps(tree)
            else:  # the JSON text cut short
                text = text[: len(text) // 2]
            f["tree"] = np.frombuffer(text.encode(), np.uint8)
    else:
        with h5py.File(ck, "r+") as f:
            f.attrs["dropsph_version"] = "0.0.1"
    r = run_cli("run", "--resume", out)
    assert r.returncode == 2
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
    assert "checkpoint" in r.stderr
    if damage == "version":
        assert "written by dropsph 0.0.1" in r.stderr


class _Payload:
    """Unpickling this writes a file: the harmless stand-in for code planted in a checkpoint."""

    def __init__(self, path):
        self.path = str(path)

    def __reduce__(self):
        return (Path.write_text, (Path(self.path), "payload ran"))


def _plant_pickle(partial: Path, marker: Path) -> None:
    """A checkpoint in the pickle layout of dropsph 0.1.0's first format, carrying the payload."""
    import pickle

    blob = np.frombuffer(pickle.dumps(_Payload(marker)), np.uint8)
    with h5py.File(partial / "checkpoint.h5", "w") as f:
        f.attrs.update({"format": "dropsph-checkpoint-1", "dropsph_version": "0.1.0", "t_s": 0.1, "steps": 1,
                        "rows": 1, "snapshots": 1})
        f.create_dataset("state", data=blob)


def test_a_planted_pickle_checkpoint_is_refused_and_never_runs(tmp_path, run_cli):
    out = tmp_path / "run"
    r = run_cli("run", *POROUS, "--out", out, "--set", "numerics.dt_fixed_s=0.05", "--set", "run.t_end_s=100",
                "--set", "run.output_interval_s=10")
    assert r.returncode == 3
    marker = tmp_path / "payload.txt"
    _plant_pickle(Path(str(out) + ".partial"), marker)
    r = run_cli("run", "--resume", out)
    assert r.returncode == 2 and f"not a dropsph checkpoint of format {FORMAT}" in r.stderr
    assert not marker.exists()


def test_a_planted_pickle_in_a_sweep_folder_is_ignored_and_never_runs(tmp_path):
    from dropsph.scenarios import builtin_case, case_data, case_toml
    from dropsph.sweep import run_one

    case = builtin_case("porous-layer", POROUS[3::2] + ["run.t_end_s=0.2"])
    folder = tmp_path / "sweep" / "runs" / "000"
    partial = Path(str(folder) + ".partial")
    partial.mkdir(parents=True)
    (partial / "config.toml").write_text(case_toml(case))  # as a broken run of this case would leave it
    marker = tmp_path / "payload.txt"
    _plant_pickle(partial, marker)
    result = run_one(case_data(case), str(folder))
    assert result["status"] == "ok" and not result["skipped"]  # run again from the start
    assert not marker.exists()
    assert (folder / "summary.json").exists()


def test_resume_needs_a_broken_run(tmp_path, run_cli, short_run):
    r = run_cli("run", "--resume", tmp_path / "nothing")
    assert r.returncode == 2 and "nothing to resume" in r.stderr
    r = run_cli("run", "--resume", short_run)
    assert r.returncode == 2 and "finished run" in r.stderr
    r = run_cli("run", "porous-layer", "--resume", short_run)
    assert r.returncode == 2 and "--resume" in r.stderr


def test_collapsed_time_step_stops_the_run(tmp_path, run_cli):
    out = tmp_path / "collapse"
    r = run_cli("run", *SUSPENSION, "--out", out, "--set", "numerics.dt_min_s=0.5")
    assert r.returncode == 3
    assert "step 1 " in r.stderr and "time step collapsed" in r.stderr and "numerics.dt_min_s" in r.stderr
    assert read_checkpoint(Path(str(out) + ".partial")).steps == 0


def test_failed_pressure_solve_stops_the_run(tmp_path, run_cli, monkeypatch):
    from dropsph.physics.projection import PressureSolver

    calls = {"n": 0}
    solve = PressureSolver.solve

    def failing(self, A, b, x0=None, **kwargs):
        calls["n"] += 1
        if calls["n"] == 5:
            raise RuntimeError("pressure Poisson solve did not converge (relative residual 0.5)")
        return solve(self, A, b, x0, **kwargs)

    monkeypatch.setattr(PressureSolver, "solve", failing)
    out = tmp_path / "ppe"
    r = run_cli("run", *SUSPENSION, "--out", out)
    assert r.returncode == 3
    assert "step 5 " in r.stderr and "Poisson solve did not converge" in r.stderr
    assert read_checkpoint(Path(str(out) + ".partial")).steps == 4


@pytest.mark.parametrize("case, overrides", [
    ("fig1-heatup", {"run.t_end_s": 1.0, "conduction.scheme": "explicit"}),
    ("fig1-basin", {"run.t_end_s": 10.0}),
    ("fig1-d2law", {"run.t_end_s": 20.0}),
])
def test_fixed_particle_runs_resume_bit_for_bit(tmp_path, monkeypatch, case, overrides):
    """A run stopped between two steps (an exception after the n-th step, with checkpoints every
    few steps) and resumed equals the run never stopped."""
    import dropsph as ds
    from dropsph.scenarios.fixed_particles import FixedParticleJob as SphJob

    overrides = {**overrides, "run.checkpoint_interval_s": overrides["run.t_end_s"] / 7, "run.snapshot_every": 3}
    ref = ds.run(case, tmp_path / "ref", overrides, figures=False)
    total = ref.summary["steps"]
    advance = SphJob.advance
    for stop_at in (total // 3, (2 * total) // 3):
        def stopping(self, t_out):
            if self.steps == stop_at:
                raise KeyboardInterrupt  # like a kill: no cleanup, the partial folder stays
            return advance(self, t_out)

        out = tmp_path / f"stopped-{stop_at}"
        monkeypatch.setattr(SphJob, "advance", stopping)
        with pytest.raises(KeyboardInterrupt):
            ds.run(case, out, overrides, figures=False)
        monkeypatch.setattr(SphJob, "advance", advance)
        assert 0 < read_checkpoint(Path(str(out) + ".partial")).steps <= stop_at
        res = ds.resume_case(out, figures=False)
        assert (out / "history.csv").read_text() == (tmp_path / "ref" / "history.csv").read_text()
        assert res.summary["steps"] == total
        a, b = _final_fields(out), _final_fields(tmp_path / "ref")
        assert a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)


def test_results_do_not_depend_on_the_thread_count(tmp_path):
    histories = []
    for threads in ("1", "2"):
        out = tmp_path / f"threads-{threads}"
        env = {**os.environ, "NUMBA_NUM_THREADS": threads}
        subprocess.run([sys.executable, "-m", "dropsph.cli", "run", *SUSPENSION, "--set", "run.t_end_s=0.1",
                        "--out", str(out)], check=True, env=env, capture_output=True)
        histories.append(((out / "history.csv").read_text(), _final_fields(out)))
    (h1, f1), (h2, f2) = histories
    assert h1 == h2
    assert all(np.array_equal(f1[k], f2[k]) for k in f1)


@pytest.fixture(scope="module")
def suspension_reference(tmp_path_factory, run_cli):
    """The uninterrupted run of SUSPENSION."""
    ref = tmp_path_factory.mktemp("reference") / "uninterrupted"
    r = run_cli("run", *SUSPENSION, "--out", ref)
    assert r.returncode == 0, r.stderr
    return ref


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_a_signal_checkpoints_the_last_step_and_resume_continues_bit_for_bit(tmp_path, run_cli, sig,
                                                                              suspension_reference):
    ref = suspension_reference
    out = tmp_path / "stopped"
    history = Path(str(out) + ".partial") / "history.csv"
    proc = subprocess.Popen([sys.executable, "-m", "dropsph.cli", "run", *SUSPENSION, "--out", str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while _rows(history) < 10 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    assert proc.poll() is None
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 4, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and f"stopped by {sig.name}" in lines[0] and f"dropsph run --resume {out}" in lines[0]
    assert read_checkpoint(Path(str(out) + ".partial")).steps > 0
    r = run_cli("run", "--resume", out)
    assert r.returncode == 0, r.stderr
    assert (out / "history.csv").read_text() == (ref / "history.csv").read_text()
    a, b = _final_fields(out), _final_fields(ref)
    assert a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)


def _resumes_bit_for_bit(tmp_path, run_cli, args):
    """Kill a run of ``args`` half way, resume it, and compare with an uninterrupted one."""
    ref = tmp_path / "uninterrupted"
    r = run_cli("run", *args, "--out", ref)
    assert r.returncode == 0, r.stderr
    history = (ref / "history.csv").read_text()
    out = tmp_path / "killed"
    at = _kill_at(args, out, (len(history.splitlines()) - 1) // 2, 0.1)
    assert at >= 1
    r = run_cli("run", "--resume", out)
    assert r.returncode == 0, r.stderr
    assert (out / "history.csv").read_text() == history
    final, resumed = _final_fields(ref), _final_fields(out)
    for k in final:
        assert np.array_equal(resumed[k], final[k]), k


def test_a_killed_sessile_drop_resumes_bit_for_bit(tmp_path, run_cli):
    """The contact-line band of the wetting model is part of the checkpoint (the next step's slip)."""
    _resumes_bit_for_bit(tmp_path, run_cli, [
        "sessile-drop", "--quiet", "--set", "run.t_end_s=0.04", "--set", "run.output_interval_s=0.002",
        "--set", "run.snapshot_every=5", "--set", "run.checkpoint_wall_s=0.05", "--set", "solids.contact_angle_deg=120"])


def test_a_sessile_drop_checkpointed_at_an_output_time_still_measures_its_angle():
    """A checkpoint can fall after the step that reaches an output time and before its row; the
    row after the resume measures the angle from the last step's free surface, as without it."""
    import pickle

    from dropsph.scenarios import builtin_case
    from dropsph.scenarios.capillary_drop import SessileDropJob

    job = SessileDropJob(builtin_case("sessile-drop", ["run.t_end_s=0.004", "run.output_interval_s=0.002",
                                                       "solids.contact_angle_deg=120"]))
    while job.model.t < 0.002 * (1 - 1e-12):
        job.advance(0.002)
        job.after_step()
    resumed = pickle.loads(pickle.dumps(job, protocol=pickle.HIGHEST_PROTOCOL))
    row = job.observe()
    assert row["contact_angle_deg"] != 90.0 and row["contact_angle_deg"] == row["contact_angle_deg"]
    assert resumed.observe() == row


def test_a_killed_continuum_suspension_resumes_bit_for_bit(tmp_path, run_cli):
    """The continuum capillarity of a suspension (surface force, contact-line model on five discs) resumes
    from its checkpoint to the same result as an uninterrupted run."""
    _resumes_bit_for_bit(tmp_path, run_cli, [
        WEAK_CONTINUUM, "--quiet", "--set", "geometry.radius_m=3e-3", "--set", "run.t_end_s=0.03",
        "--set", "run.output_interval_s=0.0025", "--set", "run.snapshot_every=4", "--set", "run.checkpoint_wall_s=0.05"])
