"""What the validations record: the robustness checks of ``dropsph validate suspension`` (a run
passes only when it reached its end time with no condensed particle ever outside the droplet; a
run that stopped fails with its reason), the claims as Welch intervals between ensembles, and no
stale record after a validation that stopped."""

import json

import pytest

from dropsph.suspension_validation import PERTURBED, robustness_check


def test_a_finished_run_without_detached_particles_passes():
    check = robustness_check("case", {"t_end_s": 2.0, "detached_particles_max": 0}, 2.0)
    assert check["passed"] and check["measured"] == 0


def test_a_detached_particle_fails():
    check = robustness_check("case", {"t_end_s": 2.0, "detached_particles_max": 1}, 2.0)
    assert not check["passed"] and check["measured"] == 1


def test_a_run_short_of_its_end_fails():
    assert not robustness_check("case", {"t_end_s": 1.81, "detached_particles_max": 0}, 2.0)["passed"]


def test_a_numerical_failure_fails_with_its_reason():
    check = robustness_check("case", None, 2.0, "t = 1.81 s: a liquid particle left the droplet")
    assert not check["passed"] and check["reason"].startswith("t = 1.81 s")


def test_the_perturbation_is_a_tenth_of_a_percent_of_the_weak_contact_angle():
    from dropsph.scenarios import load_case

    case, key, value = PERTURBED
    assert (case, key) == ("suspension-small-weak", "solids.contact_angle_deg")
    assert abs(value / load_case(case).solids.contact_angle_deg - 1.001) < 1e-12


def test_check_lines_show_the_number_or_the_reason():
    from dropsph.suspension_validation import check_line

    ok = check_line(robustness_check("case", {"t_end_s": 2.0, "detached_particles_max": 0}, 2.0))
    assert ok.startswith("PASS") and ok.rstrip().endswith("0 == 0")
    stopped = check_line(robustness_check("case", None, 2.0, "a liquid particle left the droplet"))
    assert stopped.startswith("FAIL") and stopped.endswith("a liquid particle left the droplet")
    short = check_line(robustness_check("case", {"t_end_s": 1.5, "detached_particles_max": 0}, 2.0))
    assert short.startswith("FAIL") and "stopped at t = 1.5 s of 2 s" in short


@pytest.mark.parametrize("which", ["fig1", "suspension", "capillarity"])
def test_a_validation_that_fails_leaves_no_old_record(which, tmp_path, monkeypatch):
    """Each validation removes its old ``validation.json`` when it starts, so a re-run that stops
    cannot leave an earlier passing record for ``make validate``'s test step to read."""
    import dropsph.capillarity_validation as capillarity
    import dropsph.suspension_validation as suspension
    import dropsph.sweep as sweep
    import dropsph.validation as validation

    def broken(*args, **kwargs):
        raise RuntimeError("stopped")

    record = tmp_path / "validation.json"
    record.write_text('{"checks": [], "passed": true}')
    if which == "capillarity":
        monkeypatch.setattr(capillarity, "capillarity_checks", broken)
        run = capillarity.validate_capillarity
    elif which == "suspension":
        monkeypatch.setattr(sweep, "run_cases", broken)
        run = suspension.validate_suspension
    else:
        monkeypatch.setattr(validation, "run_case", broken)
        run = validation.validate_fig1
    with pytest.raises(RuntimeError, match="stopped"):
        run(tmp_path)
    assert not record.exists()


def _ensemble(case, values: dict, lowest: float = 0.3, members: int = 8, stage_values: dict | None = None):
    """A hand-made ensemble record of ``case``: member k's summary value of each key is
    ``values[key] (1 + 0.01 k)``, its history falls to liquid fraction ``lowest`` and holds
    ``stage_values`` (with the same spread) on every row."""
    summaries, histories = [], []
    for k in range(members):
        summaries.append({key: v * (1 + 0.01 * k) for key, v in values.items()})
        fractions = [1.0, 0.8, 0.6, 0.5, 0.4, lowest] if lowest <= 0.4 else [1.0, 0.8, lowest]
        histories.append([{"t_s": 0.5 * i, "liquid_mass_fraction": f,
                           **{key: v * (1 + 0.01 * k) for key, v in (stage_values or {}).items()}}
                          for i, f in enumerate(fractions)])
    return {"case": case, "members": members, "summaries": summaries, "histories": histories, "failed": []}


def _fake_ensembles(lowest_small_strong: float = 0.3, weak_porosity: float = 0.59):
    from dropsph.suspension_validation import CONTROL, SUSPENSION

    ls, lw, ss, sw = SUSPENSION
    rate = {"normalised_drying_rate": 0.3, "surface_solid_fraction": 0.3}
    return {ls: _ensemble(ls, {"solid_cluster_count": 18, "porosity": 0.56, "mean_pore_size_m": 8e-4}, stage_values=rate),
            lw: _ensemble(lw, {"solid_cluster_count": 9, "porosity": weak_porosity, "mean_pore_size_m": 9e-4},
                          stage_values=rate),
            ss: _ensemble(ss, {"solid_cluster_count": 31}, lowest_small_strong,
                          stage_values={"normalised_drying_rate": 0.3, "surface_solid_fraction": 0.45}),
            sw: _ensemble(sw, {"solid_cluster_count": 3}, 0.37,
                          stage_values={"normalised_drying_rate": 0.3, "surface_solid_fraction": 0.55}),
            CONTROL[0]: _ensemble(CONTROL[0], {}, 0.3, stage_values={"normalised_drying_rate": 1.0})}


def test_the_claims_compare_the_ensembles_with_welch_intervals():
    from dropsph.suspension_validation import suspension_claims

    checks = suspension_claims(_fake_ensembles())
    assert len(checks) == 9 and all(c["passed"] for c in checks), [c for c in checks if not c["passed"]]
    assert not any("mean size" in c["name"] for c in checks)  # implied by the cluster count
    count = checks[0]
    assert abs(count["measured"] - 18 * 1.035) < 1e-12 and abs(count["against"] - 9 * 1.035) < 1e-12  # the means
    assert count["n_a"] == count["n_b"] == 8 and abs(count["difference"] - 9 * 1.035) < 1e-12
    assert 0 < count["difference_ci95"][0] < count["difference"] < count["difference_ci95"][1]
    lo, hi = count["ci95_a"]
    assert lo < count["measured"] < hi


def test_a_claim_whose_interval_includes_zero_is_reported_not_significant():
    from dropsph.suspension_validation import suspension_claims

    dense = suspension_claims(_fake_ensembles(weak_porosity=0.5605))[2]  # weak's porosity barely above strong's
    assert "denser product" in dense["name"] and dense["measured"] < dense["against"]
    assert dense["difference_ci95"][0] < 0 < dense["difference_ci95"][1]
    assert not dense["passed"] and dense["reason"].startswith("not significant")
    wrong = suspension_claims(_fake_ensembles(weak_porosity=0.50))[2]  # the other sign, significantly
    assert not wrong["passed"] and wrong["difference_ci95"][0] > 0


def test_a_stage_that_a_member_never_reached_fails_the_claim_with_that_reason():
    from dropsph.ensemble import stage_rows
    from dropsph.suspension_validation import suspension_claims

    rows = [{"liquid_mass_fraction": f, "x": k} for k, f in enumerate((1.0, 0.7, 0.55))]
    assert stage_rows(rows, (0.6,))[0.6]["x"] == 2
    assert stage_rows(rows, (0.5,))[0.5] is None  # not the last row
    crust = [c for c in suspension_claims(_fake_ensembles(0.62)) if "partial crust" in c["name"]][0]
    assert not crust["passed"]
    assert crust["reason"].startswith("suspension-small-strong: member 0 (lowest 0.62), member 1 (lowest 0.62)")
    assert crust["reason"].endswith("never reached liquid fraction 0.5")


def test_an_ensemble_with_a_failed_member_fails_its_robustness_check():
    from dropsph.suspension_validation import ensemble_robustness

    e = _ensemble("c", {"t_end_s": 2.0, "detached_particles_max": 0}, members=3)
    assert ensemble_robustness("c", e, 2.0)["passed"]
    e["failed"] = [{"member": "003", "error": "NumericalFailure: a liquid particle left the droplet"}]
    check = ensemble_robustness("c", e, 2.0)
    assert not check["passed"] and "member 003: NumericalFailure" in check["reason"]
    e = _ensemble("c", {"t_end_s": 2.0, "detached_particles_max": 0}, members=3)
    e["summaries"][1]["detached_particles_max"] = 2
    check = ensemble_robustness("c", e, 2.0)
    assert not check["passed"] and check["measured"] == 2


TINY = ["geometry.radius_m=2.5e-3", "run.t_end_s=0.03", "run.output_interval_s=0.01"]


def test_validate_suspension_records_every_claim_with_its_intervals(tmp_path, run_cli):
    """The whole validation on tiny droplets (10 spacings, 0.03 s, two members per ensemble): the
    claims are not expected to hold here; the record is."""
    sets = [a for s in TINY for a in ("--set", s)]
    r = run_cli("validate", "suspension", "--members", "2", "--out", str(tmp_path / "v"), *sets)
    assert r.returncode in (0, 1), r.stderr
    rec = json.loads((tmp_path / "v" / "validation.json").read_text())
    assert rec["members"] == 2 and rec["jitter_spacings"] == 0.05 and len(rec["checks"]) == 15
    claims = [c for c in rec["checks"] if "difference_ci95" in c]
    assert len(claims) == 9 and all(c["n_a"] == c["n_b"] == 2 or "reason" in c for c in claims)
    assert r.returncode == (0 if rec["passed"] else 1)
    falling = [c for c in claims if "solids-free" in c["name"]]
    assert len(falling) == 4 and all("never reached liquid fraction 0.4" in c["reason"] for c in falling)
    assert rec["cases"]["suspension-control"]["geometry"]["solids"] is False
    for label in ("suspension-large-strong", "suspension-control"):
        e = json.loads((tmp_path / "v" / label / "ensemble.json").read_text())
        assert e["finished"] == 2 and e["seeds"] == [0, 1]
    assert (tmp_path / "v" / "suspension-drying.png").stat().st_size > 10_000
    assert all(line.startswith(("PASS", "FAIL", "figure:", "drying:", "record:")) for line in r.stdout.splitlines()
               if not line.startswith("run "))


def test_validate_regime_reports_the_claims_per_capillary_to_drying_ratio(tmp_path):
    from dropsph.suspension_validation import validate_regime

    lines = []
    rec = validate_regime(tmp_path / "r", members=2, overrides=TINY, regimes=((1.0, 5.0), (1.0, 2.5), (4.0, 5.0)),
                          log=lines.append)
    assert [(g["cohesion_m_s2"], g["layers_per_s"]) for g in rec["regimes"]] == [(1.0, 5.0), (1.0, 2.5), (4.0, 5.0)]
    first, slower, stronger = (g["capillary_over_drying_time"] for g in rec["regimes"])
    # half the drying rate doubles the drying time; four times the strength halves the capillary time
    assert abs(slower / first - 0.5) < 1e-9 and abs(stronger / first - 0.5) < 1e-9
    assert [g["t_end_s"] for g in rec["regimes"]] == [0.03, 0.06, 0.03]  # the same liquid dried in each
    slow = json.loads((tmp_path / "r" / "s-1_layers-2.5" / "suspension-large-weak" / "members" / "000" / "summary.json")
                      .read_text())
    assert slow["t_end_s"] == pytest.approx(0.06) and slow["capillary_over_drying_time"] == pytest.approx(slower)
    assert all(len(g["claims"]) == 3 for g in rec["regimes"]) and rec["passed"] and len(rec["checks"]) == 6
    assert "2.5 layers/s, s = 1 m/s^2" in rec["regimes"][1]["claims"][0]["name"]
    assert "s = 4 m/s^2" in rec["regimes"][2]["claims"][0]["name"]
    assert json.loads((tmp_path / "r" / "validation.json").read_text())["members"] == 2
    assert sum(line.startswith("run ") for line in lines) == 12
    # another study reusing the first one's members of the same cases: none run again, none of its files rewritten
    first = tmp_path / "r" / "s-1_layers-5"
    stamps = {p: p.stat().st_mtime_ns for p in first.rglob("*") if p.is_file()}
    again = []
    rec2 = validate_regime(tmp_path / "r2", members=2, overrides=TINY, regimes=((1.0, 5.0),), reuse=first,
                           log=again.append)
    assert len(again) == 4 and all("skipped (finished)" in line for line in again)
    assert {p: p.stat().st_mtime_ns for p in first.rglob("*") if p.is_file()} == stamps
    assert rec2["regimes"][0]["claims"] == rec["regimes"][0]["claims"]
    assert (tmp_path / "r2" / "s-1_layers-5" / "suspension-large-strong" / "ensemble.json").exists()


def test_validate_suspension3d_reports_the_small_solid_claims_in_3d(tmp_path, run_cli):
    """Tiny 3-D spheres (6 spacings, one output interval, two members): four claims reported with
    their intervals, the robustness of the three ensembles as the checks."""
    sets = [a for s in ("geometry.radius_m=1.5e-3", "run.t_end_s=0.0125") for a in ("--set", s)]
    r = run_cli("validate", "suspension3d", "--members", "2", "--out", str(tmp_path / "v"), *sets)
    assert r.returncode in (0, 1), r.stderr
    rec = json.loads((tmp_path / "v" / "validation.json").read_text())
    assert rec["members"] == 2 and len(rec["claims"]) == 4 and len(rec["checks"]) == 3
    assert r.returncode == (0 if rec["passed"] else 1)
    assert all(c["n_a"] == c["n_b"] == 2 or "reason" in c for c in rec["claims"])
    assert set(rec["ensembles"]) == {"suspension3d-small-strong", "suspension3d-small-weak", "suspension3d-control"}
    control = (tmp_path / "v" / "suspension3d-control" / "case.toml").read_text()
    assert "solids = false" in control and "dim = 3" in control
    assert sum(line.startswith(("HOLDS", "NOT")) for line in r.stdout.splitlines()) == 4


def test_the_3d_claims_compare_the_right_ensembles_in_the_claimed_direction():
    from dropsph.suspension_validation import CONTROL3D, SUSPENSION3D, suspension3d_claims

    strong, weak = SUSPENSION3D
    ensembles = {strong: _ensemble(strong, {"solid_cluster_count": 26}, stage_values={"normalised_drying_rate": 0.5,
                                                                                    "surface_solid_fraction": 0.02}),
                 weak: _ensemble(weak, {"solid_cluster_count": 10}, stage_values={"normalised_drying_rate": 0.6,
                                                                                "surface_solid_fraction": 0.05}),
                 CONTROL3D[0]: _ensemble(CONTROL3D[0], {"solid_cluster_count": 0}, stage_values={"normalised_drying_rate": 0.9,
                                                                                                 "surface_solid_fraction": 0.0})}
    claims = suspension3d_claims(ensembles)
    assert [(c["a"], c["b"], c["key"], c["relation"]) for c in claims] == [
        (strong, weak, "solid_cluster_count", ">"), (strong, CONTROL3D[0], "normalised_drying_rate", "<"),
        (weak, CONTROL3D[0], "normalised_drying_rate", "<"), (weak, strong, "surface_solid_fraction", ">")]
    assert all(c["passed"] for c in claims)
    ensembles[weak] = _ensemble(weak, {"solid_cluster_count": 30}, stage_values={"normalised_drying_rate": 0.6,
                                                                                "surface_solid_fraction": 0.05})
    assert not suspension3d_claims(ensembles)[0]["passed"]  # weak keeping more clusters refutes the claim
