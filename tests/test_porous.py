import numpy as np
import pytest

from dropsph.lattice import box
from dropsph.neighbours import Boundaries
from dropsph.particles import Phase
from dropsph.porous import VapourDrying
from dropsph.rve import reservoir_offset

L0 = 0.25e-3


def channel(width=4, liquid=40, gap=4, top=3, rho=2.0, T=293.15):
    x = box((0, 0), (width * L0, (liquid + gap + top) * L0), L0)
    y = x[:, 1]
    ph = np.where(y < liquid * L0, Phase.LIQUID, np.where(y < (liquid + gap) * L0, Phase.GAS, Phase.FIXED_GAS))
    return VapourDrying(x, ph, L0, T, 0.0, rho, Boundaries(periodic=((0, 0.0, width * L0),)))


def _step(s):
    """One step of the model's own limit (the loop's policy without a fixed step)."""
    s.step(min(s.stable_dt(), s.event_dt()))


def test_receding_front_in_a_channel_follows_the_quasi_steady_stefan_solution():
    s = channel()
    b0 = s.balance()
    t, depth = [], []
    while s.t < 30.0:
        _step(s)
        if s.steps % 1000 == 0:
            t.append(s.t)
            depth.append((b0.liquid - s.balance().liquid) / (2.0 * 4 * L0))  # front depth from the water lost
    b = s.balance()
    assert abs(b.total - b0.total) < 1e-10 * b0.total  # liquid + vapour + vapour that left
    t, depth = np.array(t), np.array(depth)
    assert depth[-1] > 8 * L0
    # layers empty one after another, from the top
    y = np.round(s.x[:, 1] / L0 - 0.5).astype(int)
    layers = np.unique(y[np.isfinite(s.converted_at)])[::-1]
    t_n = np.array([np.nanmax(s.converted_at[y == k]) for k in layers])
    assert np.all(np.diff(t_n) > 0) and layers[0] == 39
    # quasi-steady diffusion through the gas above the front: (L' + d)^2 - L'^2 = 2 D drho t / rho',
    # L' = gap + 2 delta (reservoir faces) - l0/2 (a draining layer holds saturation at its particles'
    # centres), rho' = rho_l - (rho_sat + rho_inf)/2 (the vapour the growing gap stores)
    Lp = (4 + 2 * reservoir_offset(2) - 0.5) * L0
    rs = s.p_sat * s.c
    theory = 2 * s.D * rs / (2.0 - 0.5 * rs)
    ratio = ((Lp + depth) ** 2 - Lp**2) / t / theory
    assert np.max(np.abs(ratio - 1.0)) < 0.05
    # the front depth^2 grows linearly in time
    fit = np.polyfit(t, (Lp + depth) ** 2, 1)
    assert np.max(np.abs((Lp + depth) ** 2 - np.polyval(fit, t))) < 0.01 * (Lp + depth[-1]) ** 2


def test_conversion_to_gas_conserves_water():
    s = channel(liquid=3, gap=3, rho=0.05)
    b0 = s.balance()
    while np.any(s.phase == Phase.LIQUID) and s.steps < 200000:
        _step(s)
    assert not np.any(s.phase == Phase.LIQUID)
    b = s.balance()
    assert b.liquid == 0.0 and b.left > 0.0
    assert abs(b.total - b0.total) < 1e-10 * b0.total
    assert np.all(s.p[s.phase == Phase.GAS] <= s.p_sat * (1 + 1e-12))


def test_bad_input():
    x = box((0, 0), (4 * L0, 4 * L0), L0)
    with pytest.raises(ValueError, match="saturation pressure"):
        VapourDrying(x, Phase.GAS, L0, 293.15, 1e5, 2.0)
    with pytest.raises(ValueError, match="phases"):
        VapourDrying(x, 7, L0, 293.15, 0.0, 2.0)


SMALL = ("--set", "porous.width_spacings=16", "--set", "porous.depth_spacings=12", "--set", "porous.gas_spacings=4",
         "--set", "porous.radii_spacings=[1.0,1.5]", "--set", "porous.pitch_large_spacings=5.0",
         "--set", "porous.pitch_small_spacings=3.5", "--set", "run.t_end_s=5", "--set", "run.output_interval_s=0.5")


def test_porous_layer_run_writes_its_numbers(run_cli, tmp_path):
    import json

    from dropsph.run_folder import read_history

    out = tmp_path / "run"
    r = run_cli("run", "porous-layer", "--out", str(out), "--quiet", *SMALL)
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    for key in ("drying_rate_early_kg_s", "drying_rate_late_kg_s", "front_depth_large_pores_m",
                "front_depth_small_pores_m"):
        assert np.isfinite(s[key]) and s[key] > 0
    assert s["water_balance_error"] < 1e-10
    assert s["drying_rate_late_kg_s"] < s["drying_rate_early_kg_s"]
    h = read_history(out / "history.csv")
    assert np.all(np.diff(h["liquid_mass_kg"]) < 0) and np.all(np.diff(h["gas_particles"]) >= 0)
    assert np.max(np.abs(h["water_balance_error"])) < 1e-10
    assert (out / "snapshots.png").exists() and (out / "history.png").exists()


@pytest.mark.parametrize("override, message", [
    ("porous.pitch_small_spacings=3.0", "porous.pitch_small_spacings"),
    ("porous.radii_spacings=[]", "porous.radii_spacings"),
    ("initial.temperature_K=380", "initial.temperature_K"),
    ("model='reference1d'", "model"),
])
def test_porous_layer_bad_input(run_cli, tmp_path, override, message):
    out = tmp_path / "run"
    r = run_cli("run", "porous-layer", "--out", str(out), "--quiet", "--set", override)
    assert r.returncode == 2
    assert message in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not out.exists()


def test_gas_moved_with_wcsph_stays_at_rest_and_dries_the_same():
    from dropsph.porous import porous_layer

    layer = porous_layer(L0, width_spacings=12, depth_spacings=8, gas_spacings=3, radii_spacings=(1.0, 1.5),
                         pitch_large_spacings=5.0, pitch_small_spacings=3.5)
    runs = []
    for move in (False, True):
        d = VapourDrying(layer.x, layer.phase, L0, 293.15, 0.0, 0.05, move_gas=move)
        while d.t < 0.5:
            _step(d)
        runs.append(d)
    fixed, moving = runs
    assert np.sum(moving.phase == Phase.GAS) > np.sum(layer.phase == Phase.GAS)  # liquid has turned into gas
    g = moving.gas_flow
    assert g.steps == moving.steps and np.max(np.abs(g.v)) < 1e-12 * g.c
    assert np.array_equal(moving.x, layer.x)
    assert np.allclose(moving.m, fixed.m, rtol=1e-12, atol=0) and np.allclose(moving.p, fixed.p, rtol=1e-12, atol=1e-9)
