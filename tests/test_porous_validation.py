"""The paper's Figure 4 claims on the built-in porous-layer case (60 s of drying, about a minute)."""

import json

import pytest

pytestmark = pytest.mark.validation


def test_porous_layer_dries_slower_and_large_pores_empty_first(run_cli, tmp_path):
    out = tmp_path / "porous-layer"
    r = run_cli("run", "porous-layer", "--out", str(out), "--quiet")
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["drying_rate_late_kg_s"] < 0.6 * s["drying_rate_early_kg_s"]  # diffusion through the dry pores
    assert s["front_depth_large_pores_m"] > 1.1 * s["front_depth_small_pores_m"]
    assert s["water_balance_error"] < 1e-10
