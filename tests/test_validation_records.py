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
