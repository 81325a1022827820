"""The step policy of the one time loop (dropsph.loop.StepPolicy)."""

import numpy as np
import pytest

from dropsph.loop import Job, MemoryRecorder, StepPolicy, drive


class Clock:
    """A model that only keeps time; its stability limit is ``limit`` [s]."""

    def __init__(self, limit):
        self.t, self.steps, self.limit, self.taken = 0.0, 0, limit, []

    def stable_dt(self):
        return self.limit

    def step(self, dt):
        self.taken.append(dt)
        self.t += dt
        self.steps += 1


def run_clock(limit, times, policy):
    model = Clock(limit)
    job = Job(model, np.asarray(times, float), policy)
    job.observe = lambda: {"t_s": model.t}
    drive(job, MemoryRecorder())
    return np.array(model.taken)


def test_the_time_to_an_output_is_split_into_equal_steps_without_a_sliver():
    # a limit of 0.3 s and outputs every 1 s: four steps of 0.25 s each, not 0.3, 0.3, 0.3, 0.1
    taken = run_clock(0.3, [0.0, 1.0, 2.0], StepPolicy())
    assert len(taken) == 8
    assert np.allclose(taken, 0.25, rtol=1e-12)


@pytest.mark.parametrize("limit", [0.07, 0.1, 0.13, 0.33, 0.49, 0.51, 0.999])
def test_every_step_is_more_than_half_the_limit(limit):
    taken = run_clock(limit, np.linspace(0.0, 3.0, 7), StepPolicy(dt_max=limit))
    assert np.all(taken <= limit * (1 + 1e-12))
    assert np.all(taken > 0.5 * limit)
    assert sum(taken) == pytest.approx(3.0, rel=1e-12)


def test_a_fixed_step_that_divides_the_interval_is_kept_exactly():
    # 0.1 s does not divide 1 s in binary floating point; the rounding must not add an 11th step
    taken = run_clock(np.inf, [0.0, 1.0, 2.0, 3.0], StepPolicy(dt_fixed=0.1))
    assert len(taken) == 30
    assert np.allclose(taken, 0.1, rtol=1e-9)


def test_an_output_interval_shorter_than_the_limit_is_one_step():
    taken = run_clock(1.0, [0.0, 0.01, 0.02], StepPolicy())
    assert np.allclose(taken, 0.01, rtol=1e-9)
