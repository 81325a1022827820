import json

import numpy as np
import pytest

from dropsph.crust1d import CrustDroplet
from dropsph.physics.transfer import GasState, TransferLaw
from dropsph.physics.vapour_pressure import IAPWS
from dropsph.properties import water_liquid

LAW = TransferLaw(gas=GasState(373.15, 0.05), vapour_pressure=IAPWS(), saturation_pressure=IAPWS())
LIQ = water_liquid(330.0)


def droplet(ratio, **kw):
    return CrustDroplet(LIQ, LAW, 0.5e-3, 293.15, 0.1, 0.5, ratio, **kw)


@pytest.mark.parametrize("T", [300.0, 320.0, 340.0])
def test_zero_thickness_crust_with_the_gas_diffusivity_is_the_first_period(T):
    d = droplet(1.0)
    # at the hand-over the wet core fills the crust: same radius, same rate
    assert d.radii(d.m_wc, True) == pytest.approx(d.radii(d.m_wc, False), rel=1e-12)
    assert d.rates(d.m_wc, T, True)[0] == pytest.approx(d.rates(d.m_wc, T, False)[0], rel=1e-12)


def test_an_open_crust_evaporates_like_a_free_surface_of_its_radius():
    d = droplet(1e9)
    m, T = 0.3 * d.m_wc, 330.0
    R_o = d.radii(m, True)[0]
    alpha, beta = LAW.coefficients(T, 2 * R_o)
    free = 4 * np.pi * R_o**2 * float(LAW.fluxes(T, alpha, beta)[1])
    assert d.rates(m, T, True)[0] == pytest.approx(free, rel=1e-6)
    # a tight crust (D_eff/D = 0.01) throttles it
    assert droplet(0.01).rates(m, T, True)[0] < 0.5 * free


def test_two_period_curve_and_mass_balance():
    r = droplet(0.03).run(300.0, n_out=3000)
    assert np.isfinite(r.crust_time) and r.crust_time < r.drying_time
    first, second = r.t < r.crust_time, r.t > r.crust_time
    k = np.searchsorted(r.t, r.crust_time)
    # the rate is continuous at the hand-over and falls in the second period
    assert r.rate[k - 1] == pytest.approx(r.rate[k], rel=2e-3)
    assert r.rate[second][-1] < 0.5 * r.rate[k]
    # at the wet-bulb plateau the temperature is steady; with the crust it rises
    assert r.T[second].max() > r.T[first].max() + 10.0
    # water lost equals the time integral of the evaporation rate
    lost = r.water_mass[0] - r.water_mass
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (r.rate[1:] + r.rate[:-1]) * np.diff(r.t))])
    assert np.max(np.abs(lost - integral)) < 1e-4 * r.water_mass[0]


def test_drying_time_grows_as_the_crust_diffusivity_falls():
    times = [droplet(ratio).run(400.0).drying_time for ratio in (1e3, 1.0, 0.3, 0.1, 0.03, 0.01)]
    assert np.all(np.isfinite(times))
    assert np.all(np.diff(times) > 0)
    # before the crust the ratio plays no part: the same first period
    crust = [droplet(ratio).run(400.0).crust_time for ratio in (1.0, 0.01)]
    assert crust[0] == pytest.approx(crust[1], rel=1e-12)


def test_bad_crust_parameters():
    with pytest.raises(ValueError, match="crust_threshold"):
        CrustDroplet(LIQ, LAW, 0.5e-3, 293.15, 0.5, 0.4, 1.0)
    with pytest.raises(ValueError, match="D_eff_over_D"):
        droplet(0.0)


def test_crust_case_runs_and_takes_an_rve_record(run_cli, tmp_path):
    out = tmp_path / "run"
    r = run_cli("run", "crust-two-period", "--out", str(out), "--quiet")
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["crust_time_s"] < s["drying_time_s"] and s["D_eff_over_D"] == 0.3
    from dropsph.run_folder import read_history

    h = read_history(out / "history.csv")
    assert set(np.unique(h["period"])) == {1.0, 2.0}
    assert (out / "history.png").exists()
    rec = tmp_path / "rve.json"
    rec.write_text(json.dumps({"porosity": 0.6, "D_eff_over_D": 0.1, "tortuosity": 6.0}))
    out2 = tmp_path / "run2"
    r = run_cli("run", "crust-two-period", "--out", str(out2), "--quiet", "--set", f"crust.rve='{rec}'")
    assert r.returncode == 0, r.stderr
    s2 = json.loads((out2 / "summary.json").read_text())
    assert s2["D_eff_over_D"] == 0.1 and s2["drying_time_s"] > s["drying_time_s"]


@pytest.mark.parametrize("overrides, message", [
    (("model='sph'",), "model: a 'crust-droplet' case runs with 'reference1d' only"),
    (("crust.threshold=0.05",), "crust.threshold"),
    (("crust.D_eff_over_D=0",), "crust.D_eff_over_D"),
    (("crust.rve='missing.json'",), "crust.rve: no such file"),
])
def test_crust_case_bad_input(run_cli, tmp_path, overrides, message):
    out = tmp_path / "run"
    args = [a for o in overrides for a in ("--set", o)]
    r = run_cli("run", "crust-two-period", "--out", str(out), "--quiet", *args)
    assert r.returncode == 2
    assert message in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not out.exists()
