import subprocess
import sys

import numpy as np
import pytest


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


def _run_cli(*args):
    return subprocess.run([sys.executable, "-m", "dropsph.cli", *args], capture_output=True, text=True)


@pytest.fixture(scope="session")
def run_cli():
    """``dropsph`` in a subprocess: ``run_cli("run", ...)`` returns the CompletedProcess."""
    return _run_cli


@pytest.fixture(scope="session")
def short_run(tmp_path_factory, run_cli):
    """A 50 ms suspension run (small solids, weak wetting, 2.5 mm droplet); its folder."""
    out = tmp_path_factory.mktemp("susp") / "run"
    r = run_cli("run", "suspension-small-weak", "--out", str(out), "--quiet", "--set", "run.t_end_s=0.05",
                "--set", "geometry.radius_m=2.5e-3")
    assert r.returncode == 0, r.stderr
    return out
