"""Benchmark: the cost of the crash-safe time loop (:mod:`dropsph.loop`).

For two built-in cases, the same steps are taken twice: by calling the job's step alone, and
through ``drive`` into a run folder (the state pickled at the start of every output interval,
health checks after every step, history rows, snapshot files, checkpoints every
``run.checkpoint_wall_s``).  Prints one JSON line per case with the medians of the repeats:
``bare_s``, ``driven_s``, ``ratio`` (median of the ratios of the back-to-back pairs, with their
range), ``loop_ratio`` (within each driven run: its wall time over the time spent in the steps
themselves, which no other load on the machine between two runs disturbs), ``overhead_us_per_step``,
``steps`` and the size and write time of one checkpoint, and of one whose history has
``LONG_ROWS`` rows (a long run's: the job's rows repeated).

    python benchmarks/driver_overhead.py [--repeats 3]
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from dropsph.loop import StepPolicy, drive
from dropsph.checkpoint import CHECKPOINT
from dropsph.run_folder import RunFolder, write_checkpoint
from dropsph.scenarios import builtin_case, case_toml, scenario_of

CASES = {"porous-layer": ("run.t_end_s=10.0",), "suspension-large-strong": ("run.t_end_s=0.2",)}
LONG_ROWS = 2000


@dataclass(frozen=True)
class Timed(StepPolicy):
    """The case's step policy, adding the time of every step to ``Timed.spent`` [s]."""

    spent = 0.0  # class attribute: not part of the pickled job

    def step(self, model, t_out):
        t0 = time.perf_counter()
        try:
            return super().step(model, t_out)
        finally:
            Timed.spent += time.perf_counter() - t0


def make_job(case):
    return scenario_of(case).job(case)


def bare(case) -> tuple[float, int]:
    job = make_job(case)
    t0 = time.perf_counter()
    for t_out in job.times[1:]:
        while job.t < t_out - 1e-12 * max(1.0, t_out):
            job.advance(t_out)
    return time.perf_counter() - t0, job.steps


def driven(case) -> tuple[float, int, float, int, float, float, int]:
    """Wall time through the loop, steps, checkpoint write time and size, the time spent in the
    steps themselves (``job.advance``) during that run, and the write time and size of the
    checkpoint with ``LONG_ROWS`` history rows."""
    job = make_job(case)
    policy = job.policy
    job.policy = Timed(policy.dt_max, policy.dt_fixed, policy.dt_min)
    Timed.spent = 0.0
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        folder = RunFolder.create(Path(tmp) / "run", case_toml(case), wall_s=case.run.checkpoint_wall_s)
        drive(job, folder)
        wall = time.perf_counter() - t0
        job.policy = policy  # a checkpoint holds dropsph's classes only
        t1 = time.perf_counter()
        write_checkpoint(Path(tmp), job, case_toml(case))
        ck = time.perf_counter() - t1
        size = (Path(tmp) / CHECKPOINT).stat().st_size
        job.rows = (job.rows * (LONG_ROWS // len(job.rows) + 1))[:LONG_ROWS]
        t1 = time.perf_counter()
        write_checkpoint(Path(tmp), job, case_toml(case))
        ck_long = time.perf_counter() - t1
        size_long = (Path(tmp) / CHECKPOINT).stat().st_size
    return wall, job.steps, ck, size, Timed.spent, ck_long, size_long


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    for name, overrides in CASES.items():
        case = builtin_case(name, overrides)
        bare(case.model_copy(update={}))  # compile and warm
        b, d, ck, ck_long, split, size, size_long, steps = [], [], [], [], [], 0, 0, 0
        for _ in range(args.repeats):
            w, steps = bare(case)
            b.append(w)
            w, steps2, c, size, inside, c_long, size_long = driven(case)
            assert steps2 == steps
            d.append(w)
            ck.append(c)
            ck_long.append(c_long)
            split.append(w / inside)
        pairs = [dv / bv for bv, dv in zip(b, d)]  # bare and driven alternate: each pair shares the machine's load
        print(json.dumps({"benchmark": "driver_overhead", "case": name, "t_end_s": case.run.t_end_s, "steps": steps,
                          "bare_s": statistics.median(b), "driven_s": statistics.median(d),
                          "ratio": statistics.median(pairs), "ratio_range": [min(pairs), max(pairs)],
                          "loop_ratio": statistics.median(split), "loop_ratio_range": [min(split), max(split)],
                          "overhead_us_per_step": 1e6 * (statistics.median(d) - statistics.median(b)) / steps,
                          "checkpoint_write_s": statistics.median(ck), "checkpoint_bytes": size,
                          f"checkpoint_{LONG_ROWS}_rows_write_s": statistics.median(ck_long),
                          f"checkpoint_{LONG_ROWS}_rows_bytes": size_long}))


if __name__ == "__main__":
    main()
