"""--out never moves, replaces or deletes what a run did not create; one writer per run folder."""

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

QUICK = ("fig1-d2law", "--quiet", "--set", "model='reference1d'", "--set", "run.t_end_s=10")


def _snapshot(root: Path) -> dict:
    """Every path under ``root`` with its size and modification time."""
    return {str(p.relative_to(root)): (p.is_dir(), p.stat().st_size if p.is_file() else 0, p.stat().st_mtime_ns)
            for p in root.rglob("*")}


@pytest.fixture
def place(tmp_path, monkeypatch):
    """A working folder with a file, a finished run, a foreign folder and a broken run in it."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "notes.txt").write_text("mine")
    (tmp_path / "photos").mkdir()
    (tmp_path / "photos" / "a.jpg").write_text("jpg")
    return tmp_path


@pytest.mark.parametrize("out", ["notes.txt", ".", "..", "/", "photos", "notes.txt/run"])
def test_out_that_is_not_a_new_run_folder_is_refused_and_nothing_changes(place, run_cli, out):
    before = _snapshot(place)
    for force in ((), ("--force",)):
        r = run_cli("run", *QUICK, "--out", out, *force)
        assert r.returncode == 2, r.stderr
        assert len(r.stderr.strip().splitlines()) == 1 and "--out" in r.stderr and "Traceback" not in r.stderr
        assert _snapshot(place) == before


def test_a_finished_run_is_replaced_only_with_force(place, run_cli):
    assert run_cli("run", *QUICK, "--out", "runs/a").returncode == 0
    before = _snapshot(place)
    r = run_cli("run", *QUICK, "--out", "runs/a", "--set", "run.t_end_s=20")
    assert r.returncode == 2 and "finished run; give --force" in r.stderr
    assert _snapshot(place) == before
    r = run_cli("run", *QUICK, "--out", "runs/a", "--set", "run.t_end_s=20", "--force")
    assert r.returncode == 0, r.stderr
    assert "t_end_s = 20" in (place / "runs" / "a" / "config.toml").read_text()
    assert sorted(p.name for p in (place / "runs").iterdir()) == ["a"]  # no lock, no .old, no partial left


def test_a_broken_run_is_kept_unless_force(place, run_cli):
    broken = place / "runs" / "b.partial"
    broken.mkdir(parents=True)
    (broken / "config.toml").write_text("name = 'b'\n")
    r = run_cli("run", *QUICK, "--out", "runs/b")
    assert r.returncode == 2 and "--resume runs/b" in r.stderr
    assert (broken / "config.toml").read_text() == "name = 'b'\n"
    assert run_cli("run", *QUICK, "--out", "runs/b", "--force").returncode == 0


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes in read-only folders")
def test_read_only_parent_is_refused(place, run_cli):
    ro = place / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        r = run_cli("run", *QUICK, "--out", "ro/run")
        assert r.returncode == 2 and "cannot write in" in r.stderr
        assert list(ro.iterdir()) == []
    finally:
        ro.chmod(0o755)


def test_read_only_parent_is_refused_even_for_root(place, run_cli, monkeypatch):
    """What a read-only parent looks like to the check (root may write anywhere)."""
    import dropsph.runner as runner

    real = os.access
    monkeypatch.setattr(runner.os, "access", lambda p, mode: False if Path(p) == place / "ro" else real(p, mode))
    (place / "ro").mkdir()
    r = run_cli("run", *QUICK, "--out", "ro/run")
    assert r.returncode == 2 and "cannot write in" in r.stderr
    assert list((place / "ro").iterdir()) == []


@pytest.mark.parametrize("name", ["../../escaped", "a/b", "a$b", "line\nbreak", ".hidden", ""])
def test_case_names_are_folder_names(place, run_cli, name):
    before = _snapshot(place)
    r = run_cli("run", *QUICK, "--set", f"name={name!r}".replace("\\n", "\\n"))
    assert r.returncode == 2 and "name" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert _snapshot(place) == before


def test_a_newline_in_the_description_is_refused(place, run_cli):
    r = run_cli("run", *QUICK, "--set", 'description="two\\nlines"')
    assert r.returncode == 2 and "description" in r.stderr


def test_two_runs_on_one_folder_the_second_is_refused_and_the_first_finishes(tmp_path):
    out = tmp_path / "run"
    # long enough (about 10 s here) to outlast the start of two more processes on a loaded machine
    args = [sys.executable, "-m", "dropsph.cli", "run", "suspension-small-weak", "--quiet", "--set", "run.t_end_s=1.5",
            "--set", "run.output_interval_s=0.1", "--set", "geometry.radius_m=2.5e-3", "--out", str(out)]
    first = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    lock = tmp_path / "run.lock"
    deadline = time.monotonic() + 60
    while not (lock.exists() and lock.read_text().strip()) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert first.poll() is None, first.communicate()
    second = subprocess.run(args, capture_output=True, text=True)
    assert second.returncode == 2
    assert f"being written by process {first.pid}" in second.stderr and len(second.stderr.strip().splitlines()) == 1
    resume = subprocess.run([sys.executable, "-m", "dropsph.cli", "run", "--resume", str(out)], capture_output=True,
                            text=True)
    assert first.poll() is None, "the first run ended before the resume was tried"
    assert resume.returncode == 2 and f"process {first.pid}" in resume.stderr
    stdout, stderr = first.communicate(timeout=300)
    assert first.returncode == 0, stderr
    assert (out / "summary.json").exists() and not lock.exists()
    assert "steps" in (out / "summary.json").read_text()


def test_a_lock_left_by_a_dead_process_is_taken_over(tmp_path, run_cli):
    (tmp_path / "run.lock").write_text("999999999\n")  # no process holds its flock
    r = run_cli("run", *QUICK, "--out", tmp_path / "run")
    assert r.returncode == 0, r.stderr
    assert not (tmp_path / "run.lock").exists()
