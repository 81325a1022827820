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
