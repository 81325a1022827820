import contextlib
import io
import subprocess
import traceback

import numpy as np
import pytest


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


def _run_cli(*args):
    """``dropsph.cli.main`` in this process (the JIT-compiled kernels are shared between calls),
    with its output captured; an uncaught exception gives exit status 1 and its traceback."""
    from dropsph.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main([str(a) for a in args])
        except SystemExit as exc:  # argparse
            code = exc.code if isinstance(exc.code, int) else 1
        except Exception:  # noqa: BLE001 - reported like the interpreter would
            traceback.print_exc()
            code = 1
    return subprocess.CompletedProcess(["dropsph", *args], code, out.getvalue(), err.getvalue())


@pytest.fixture(scope="session")
def run_cli():
    """``dropsph``: ``run_cli("run", ...)`` returns a CompletedProcess (returncode, stdout, stderr)."""
    return _run_cli


@pytest.fixture(scope="session")
def short_run(tmp_path_factory, run_cli):
    """A 50 ms suspension run (small solids, weak wetting, 2.5 mm droplet); its folder."""
    out = tmp_path_factory.mktemp("susp") / "run"
    r = run_cli("run", "suspension-small-weak", "--out", str(out), "--quiet", "--set", "run.t_end_s=0.05",
                "--set", "geometry.radius_m=2.5e-3")
    assert r.returncode == 0, r.stderr
    return out
