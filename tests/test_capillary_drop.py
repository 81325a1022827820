"""The capillary-drop case kind: a free liquid body under its surface tension, run end to end."""

import json
import math

import numpy as np
import pytest

import dropsph
from dropsph.config import CaseError
from dropsph.properties import water_surface_tension
from dropsph.scenarios import builtin_case
from dropsph.scenarios.capillary_drop import build_drop, surface_tension


def test_water_surface_tension_from_coolprop():
    assert water_surface_tension(298.15) == pytest.approx(0.07205, abs=5e-5)
    assert water_surface_tension(353.15) < water_surface_tension(298.15)


def test_default_surface_tension_is_waters_at_the_initial_temperature():
    case = builtin_case("capillary-square")
    assert case.liquid.surface_tension_N_m is None
    assert surface_tension(case) == water_surface_tension(case.initial.temperature_K)
    case = builtin_case("capillary-square", ["liquid.surface_tension_N_m=0.03"])
    assert build_drop(case).models.surface_tension == 0.03


def test_shapes_have_the_volume_they_are_given():
    for shape, extra, volume in (("square", [], 4e-6 ** 1), ("disc", [], math.pi * 1e-6), ("sphere", [], None)):
        case = builtin_case("capillary-square", [f"geometry.shape='{shape}'", "geometry.radius_m=1e-3", *extra])
        s = build_drop(case)
        mirrored = 2.0 ** len(s.boundaries.mirror)
        v = float(np.sum(s.flow_mass / s.p.rho)) * mirrored
        if volume is None:
            assert s.p.x.shape[1] == 3 and len(s.boundaries.mirror) == 3
            volume = 4.0 / 3.0 * math.pi * 1e-9
        assert v == pytest.approx(volume, rel=0.12)


def test_square_becomes_rounder_and_writes_the_run_folder(tmp_path):
    res = dropsph.run("capillary-square", tmp_path / "sq", overrides={"run.t_end_s": 0.02, "run.output_interval_s": 0.005})
    rows = res.history
    assert [round(r["t_s"], 6) for r in rows] == [0.0, 0.005, 0.01, 0.015, 0.02]
    # the corners are pulled in: the largest radius falls from the square's half diagonal
    assert rows[0]["max_radius_m"] > 1.35 * 2.5e-3
    assert rows[-1]["max_radius_m"] < 0.92 * rows[0]["max_radius_m"]
    s = json.loads((res.folder / "summary.json").read_text())
    assert s["surface_tension_N_m"] == pytest.approx(water_surface_tension(298.15))
    assert s["capillary_time_s"] == pytest.approx(math.sqrt(998.0 * s["equivalent_radius_m"] ** 3 / s["surface_tension_N_m"]))
    for name in ("config.toml", "history.csv", "snapshots.h5", "summary.json", "history.png"):
        assert (res.folder / name).stat().st_size > 0


def test_surface_tension_is_read_only_by_the_capillary_drop():
    with pytest.raises(CaseError, match="liquid.surface_tension_N_m"):
        builtin_case("fig1-d2law", ["liquid.surface_tension_N_m=0.05"])
    with pytest.raises(CaseError, match="geometry.radius_m"):
        builtin_case("capillary-square", ["geometry.radius_m=3e-2"])
