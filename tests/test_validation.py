"""Long validations (``make validate``): SPH against the 1-D model on the paper's Figure 1 cases."""

import pytest

from dropsph.validation import validate_fig1

pytestmark = pytest.mark.validation


def test_figure1_sph_matches_1d_and_converges(tmp_path):
    record = validate_fig1(tmp_path, resolutions=[7, 10, 14])
    failed = [c for c in record["checks"] if not c["passed"]]
    assert not failed, failed
    study = record["resolution_study"]
    heat = [r["heatup_time_rel"] for r in study["fig1-heatup"]]
    d2 = [r["evaporation_constant_rel"] for r in study["fig1-d2law"]]
    basin_T = [r["surface_temperature_max_abs_K"] for r in study["fig1-basin"]]
    assert heat[0] > heat[1] > heat[2]
    assert d2[0] > d2[1] > d2[2]
    assert basin_T[0] > basin_T[1] > basin_T[2]
    assert (tmp_path / "figure1.png").stat().st_size > 10_000
