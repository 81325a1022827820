"""The robustness checks of ``dropsph validate suspension``: a run passes only when it reached its
end time with no condensed particle ever outside the droplet, and a run that stopped fails with
its reason."""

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
