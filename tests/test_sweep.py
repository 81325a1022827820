"""dropsph sweep: parameter studies on a Dask LocalCluster."""

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from processes import dask_workers

SWEEP = """
base = "suspension-small-weak"
[set]
"run.t_end_s" = 0.06
"run.output_interval_s" = 0.01
"run.checkpoint_wall_s" = 0.2
"geometry.radius_m" = 2.5e-3
[grid]
"solids.contact_angle_deg" = [110.0, 80.0]
"geometry.solid_pitch_spacings" = [6.0, 7.0, 8.0]
[figure]
x = "solids.contact_angle_deg"
y = ["porosity", "liquid_mass_fraction"]
"""


# a small porous layer (16 x 8 spacings): runs of a few seconds
SMALL_LAYER = """"porous.width_spacings" = 16
"porous.depth_spacings" = 8
"porous.gas_spacings" = 4
"porous.radii_spacings" = [1.5]
"porous.pitch_large_spacings" = 5
"porous.pitch_small_spacings" = 4
"""


def _table(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _finished(out: Path) -> list[Path]:
    return sorted(p for p in out.glob("runs/*/summary.json") if not p.parent.name.endswith(".partial"))


def _sweep_with_a_killed_worker(tmp_path):
    """Start the 6-run sweep on 2 workers and SIGKILL one worker once runs are under way;
    returns the command, the sweep folder, the process and the runs that were under way."""
    sweep = tmp_path / "wetting.toml"
    sweep.write_text(SWEEP)
    out = tmp_path / "sweep"
    cmd = [sys.executable, "-m", "dropsph.cli", "sweep", str(sweep), "--out", str(out), "--workers", "2"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, start_new_session=True)
    deadline = time.monotonic() + 240
    while not list(out.glob("runs/*.partial/history.csv")) and time.monotonic() < deadline:
        time.sleep(0.05)
    busy = [p.parent.name.removesuffix(".partial") for p in out.glob("runs/*.partial/history.csv")]
    workers = dask_workers(proc.pid)
    assert len(workers) >= 2, "expected two worker processes"
    os.kill(workers[0], signal.SIGKILL)
    return cmd, out, proc, busy


def test_sweep_survives_a_killed_worker_and_restarts_only_the_missing_runs(tmp_path):
    cmd, out, proc, _ = _sweep_with_a_killed_worker(tmp_path)
    deadline = time.monotonic() + 240
    # then lose the whole sweep (client, scheduler and workers) once some runs are done
    while len(_finished(out)) < 2 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert proc.poll() is None, proc.stdout.read().decode()
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    done = {p.parent.name: p.stat().st_mtime_ns for p in _finished(out)}
    assert 2 <= len(done) < 6
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    rows = _table(out / "sweep.csv")
    assert len(rows) == 6 and all(row["status"] == "ok" for row in rows)
    assert sorted({(row["solids.contact_angle_deg"], row["geometry.solid_pitch_spacings"]) for row in rows}) == sorted(
        (a, b) for a in ("110.0", "80.0") for b in ("6.0", "7.0", "8.0"))
    # the runs finished before the kill were not run again; the others were
    for name, mtime in done.items():
        assert (out / "runs" / name / "summary.json").stat().st_mtime_ns == mtime
        assert f"run {name} skipped (finished)" in r.stdout
    assert sum("skipped (finished)" in line for line in r.stdout.splitlines()) == len(done)
    assert not list(out.glob("runs/*.partial"))
    assert (out / "sweep.png").stat().st_size > 0


def test_failing_run_is_recorded_and_the_others_go_on(tmp_path, run_cli):
    sweep = tmp_path / "s.toml"
    sweep.write_text("""
base = "porous-layer"
[set]
""" + SMALL_LAYER + """"run.t_end_s" = 1.0
[[runs]]
"porous.speedup" = 500.0
[[runs]]
"porous.speedup" = 500.0
"numerics.dt_fixed_s" = 0.05
"run.t_end_s" = 100.0
"run.output_interval_s" = 10.0
[[runs]]
"porous.speedup" = 1000.0
""")
    r = run_cli("sweep", sweep, "--out", tmp_path / "out", "--workers", "2")
    assert r.returncode == 1
    rows = _table(tmp_path / "out" / "sweep.csv")
    assert [row["status"] for row in rows] == ["ok", "failed", "ok"]
    assert "numerical failure at step" in rows[1]["error"]
    # half the water in the pores: the front goes deeper in the same time
    assert float(rows[2]["front_depth_large_pores_m"]) > 1.5 * float(rows[0]["front_depth_large_pores_m"])


@pytest.mark.parametrize("text, message", [
    ('base = "porous-layer"\n[grid]\n"porous.speedup" = [1.0]\n[grids]\n', "grids: unknown key"),
    ('base = "porous-layer"\n', "give either [grid] or [[runs]]"),
    ('base = "porous-layer"\n[grid]\n"porous.speedup" = 3\n', "grid.porous.speedup"),
    ('base = "porous-layer"\n[grid]\n"porous.speedup" = [10.0, -1.0]\n', "run 1 (porous.speedup=-1.0): porous.speedup"),
    ('base = "porous-layer"\n[grid]\n"porous.no_such" = [1]\n', "unknown key 'porous.no_such'"),
    ('base = "no-such-case"\n[grid]\n"porous.speedup" = [1.0]\n', "unknown case 'no-such-case'"),
    ('base = "porous-layer"\n[set]\n"run.t_end_s" = "long"\n[grid]\n"porous.speedup" = [1.0]\n', "run.t_end_s"),
    ("base = [", "not valid TOML"),
])
def test_bad_sweep_file_is_one_line_exit_2_and_writes_nothing(tmp_path, run_cli, text, message):
    sweep = tmp_path / "bad.toml"
    sweep.write_text(text)
    r = run_cli("sweep", sweep, "--out", tmp_path / "out")
    assert r.returncode == 2
    assert len(r.stderr.strip().splitlines()) == 1 and message in r.stderr, r.stderr
    assert not (tmp_path / "out").exists()


def test_missing_sweep_file(tmp_path, run_cli):
    r = run_cli("sweep", tmp_path / "none.toml", "--out", tmp_path / "out")
    assert r.returncode == 2 and "sweep file not found" in r.stderr
    assert not (tmp_path / "out").exists()


def test_sweep_on_a_given_scheduler(tmp_path):
    from dask.distributed import LocalCluster

    from dropsph.sweep import run_sweep

    sweep = tmp_path / "s.toml"
    sweep.write_text("""
base = "porous-layer"
[set]
""" + SMALL_LAYER + """"run.t_end_s" = 0.5
"run.output_interval_s" = 0.1
[grid]
"porous.speedup" = [500.0, 1000.0]
""")
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        lines = []
        rows = run_sweep(sweep, tmp_path / "out", scheduler=cluster.scheduler_address, log=lines.append)
    assert [r["status"] for r in rows] == ["ok", "ok"] and len(lines) == 2
    assert [float(r["porous.speedup"]) for r in rows] == [500.0, 1000.0]
    assert all((tmp_path / "out" / "runs" / name / "summary.json").exists() for name in ("000", "001"))


def test_sweep_finishes_when_a_worker_dies(tmp_path):
    cmd, out, proc, busy = _sweep_with_a_killed_worker(tmp_path)
    log = proc.communicate(timeout=300)[0].decode()
    assert proc.returncode == 0, log
    rows = _table(out / "sweep.csv")
    assert len(rows) == 6 and all(row["status"] == "ok" for row in rows)
    assert busy and all((out / "runs" / name / "summary.json").exists() for name in busy)
    again = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0 and again.stdout.count("skipped (finished)") == 6


WORKER_THREADS = """
import json, sys
import dropsph.cli  # like the console script: numba is imported before the cluster's workers start
from dropsph.scenarios import load_case
from dropsph.sweep import _threads, run_cases

if __name__ == "__main__":
    case = load_case("suspension-small-weak", {"geometry.radius_m": 2.5e-3, "run.t_end_s": 0.01,
                                               "run.output_interval_s": 0.01})
    res = run_cases([(case, sys.argv[1] + "/a"), (case, sys.argv[1] + "/b")], workers=2, log=lambda line: None)
    print(json.dumps({"threads": [r["threads"] for r in res.values()], "share": _threads(2)}))
"""


def test_each_worker_runs_with_its_share_of_the_cores(tmp_path):
    """A worker process started by multiprocessing imports the parent's main module, and with it
    numba, before the cluster's NUMBA_NUM_THREADS reaches it; each run sets its share itself
    (otherwise every worker used all the cores: 4 busy threads on 2 cores, runs 3-4x slower)."""
    script = tmp_path / "threads.py"
    script.write_text(WORKER_THREADS)
    r = subprocess.run([sys.executable, str(script), str(tmp_path)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    out = __import__("json").loads(r.stdout.strip().splitlines()[-1])
    assert out["threads"] == [out["share"], out["share"]]
