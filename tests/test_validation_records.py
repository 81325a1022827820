"""What the validations record: the robustness checks of ``dropsph validate suspension`` (a run
passes only when it reached its end time with no condensed particle ever outside the droplet; a
run that stopped fails with its reason), and no stale record after a validation that stopped."""

import pytest

from dropsph.validation import PERTURBED, robustness_check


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


def test_the_perturbation_is_a_tenth_of_a_percent_of_the_weak_factor():
    case, key, value = PERTURBED
    assert (case, key) == ("suspension-small-weak", "flow.liquid_solid")
    assert abs(value / 0.9 - 1.001) < 1e-12


def test_check_lines_show_the_number_or_the_reason():
    from dropsph.validation import check_line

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
    import dropsph.validation as validation

    def broken(*args, **kwargs):
        raise RuntimeError("stopped")

    record = tmp_path / "validation.json"
    record.write_text('{"checks": [], "passed": true}')
    if which == "capillarity":
        monkeypatch.setattr(capillarity, "capillarity_checks", broken)
        run = capillarity.validate_capillarity
    else:
        monkeypatch.setattr(validation, "run_case", broken)
        run = validation.validate_fig1 if which == "fig1" else validation.validate_suspension
    with pytest.raises(RuntimeError, match="stopped"):
        run(tmp_path)
    assert not record.exists()


def _fake_results(lowest_small_strong: float):
    """Four suspension results with hand-made histories and summaries (the claims' inputs)."""
    from types import SimpleNamespace

    from dropsph.validation import SUSPENSION

    def run(clusters, size, porosity, pore, crust, lowest):
        fractions = [1.0, 0.8, 0.6, 0.5, lowest] if lowest <= 0.5 else [1.0, 0.8, lowest]
        rows = [{"t_s": 0.5 * k, "liquid_mass_fraction": f, "normalised_drying_rate": 1.0 if k < 2 else 0.3,
                 "surface_solid_fraction": crust} for k, f in enumerate(fractions)]
        summary = {"solid_cluster_count": clusters, "mean_cluster_size": size, "porosity": porosity,
                   "mean_pore_size_m": pore}
        return SimpleNamespace(history=rows, summary=summary)

    ls, lw, ss, sw = SUSPENSION
    return {ls: run(18, 1.2, 0.56, 8e-4, 0.3, 0.3), lw: run(9, 2.3, 0.59, 9e-4, 0.3, 0.3),
            ss: run(31, 2.0, 0.5, 5e-4, 0.45, lowest_small_strong), sw: run(3, 20.0, 0.5, 5e-4, 0.55, 0.37)}


def test_the_claims_compare_the_runs_as_recorded():
    from dropsph.validation import suspension_checks

    checks = suspension_checks(_fake_results(0.3))
    assert len(checks) == 9 and all(c["passed"] for c in checks), [c for c in checks if not c["passed"]]
    assert not any("mean size" in c["name"] for c in checks)  # implied by the cluster count


def test_a_stage_that_a_run_never_reached_fails_the_claim_with_that_reason():
    from dropsph.validation import _at_liquid_fraction, suspension_checks

    rows = [{"liquid_mass_fraction": f, "x": k} for k, f in enumerate((1.0, 0.7, 0.55))]
    assert _at_liquid_fraction(rows, "x", 0.6) == 2.0
    assert _at_liquid_fraction(rows, "x", 0.5) is None  # not the last row
    crust = [c for c in suspension_checks(_fake_results(0.62)) if "partial crust" in c["name"]][0]
    assert not crust["passed"]
    assert crust["reason"] == "suspension-small-strong never reached liquid fraction 0.5 (lowest 0.62)"
