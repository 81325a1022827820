"""Long validations (``make validate``): SPH against the 1-D model on the paper's Figure 1 cases.

``make validate`` first runs ``dropsph validate fig1 --resolutions 7,10,14`` and passes its record
through ``DROPSPH_VALIDATION_RECORD``; run alone, the test makes its own.
"""

import json
import os
from pathlib import Path

import pytest

from dropsph.validation import validate_fig1

pytestmark = pytest.mark.validation


def test_figure1_sph_matches_1d_and_converges(tmp_path):
    path = os.environ.get("DROPSPH_VALIDATION_RECORD")
    record = json.loads(Path(path).read_text()) if path else validate_fig1(tmp_path, resolutions=[7, 10, 14])
    failed = [c for c in record["checks"] if not c["passed"]]
    assert not failed, failed
    study = record["resolution_study"]
    assert [r["resolution"] for r in study["fig1-heatup"]] == [7, 10, 14]
    heat = [r["heatup_time_rel"] for r in study["fig1-heatup"]]
    d2 = [r["evaporation_constant_rel"] for r in study["fig1-d2law"]]
    basin_t0 = [r["surface_temperature_t0_abs_K"] for r in study["fig1-basin"]]
    basin_m = [r["evaporated_mass_rel"] for r in study["fig1-basin"]]
    for series in (d2, basin_t0, basin_m):
        assert series[0] > series[1] > series[2], series
    # the heat-up time is within 0.7 % of the 1-D model's at every resolution (0.05, 0.42, 0.65 %
    # at 7, 10, 14 measured) and no longer falls with resolution: what is left is the models'
    # difference in surface temperature while vapour condenses (0.1 K, 0.2-0.8 s), not a
    # resolution error (the 1-D value moves by 0.04 % from 30 to 240 cells)
    assert max(heat) < 0.01, heat
    # from 1 s on the basin's surface temperature is within 0.04 K of the 1-D model from 10 spacings
    # per 2.5 mm on (0.074, 0.037, 0.037 K at 7, 10, 14 measured): converged to the models' difference
    basin_T = [r["surface_temperature_max_abs_K"] for r in study["fig1-basin"]]
    assert basin_T[0] > basin_T[1] and max(basin_T) < 0.1 and abs(basin_T[2] / basin_T[1] - 1) < 0.05, basin_T
    # the SPH evaporation constant converges to the quasi-steady theory, the 1-D model is on it
    sph_theory = [r["evaporation_constant_sph_vs_theory_rel"] for r in study["fig1-d2law"]]
    assert sph_theory[0] > sph_theory[1] > sph_theory[2], sph_theory
    assert all(r["evaporation_constant_1d_vs_theory_rel"] < 1e-4 for r in study["fig1-d2law"])
    assert Path(record["figure"]).stat().st_size > 10_000
