"""Benchmark: 1 s of drying of the 2-D suspension droplet (about 1257 particles, 20 spacings
radius at l0 = 0.25 mm), the case the paper reports at 16 hours on one core.  Prints one JSON
line with ``wall_s``, ``steps``, ``particles`` and ``poisson_share`` (share of the time in the
pressure solve).  Target: at most 15 s on 2 cores with the default thread count, and never
slower with two threads than with one (benchmarks/README.md; it was 60 s before the scalable
solver).

    python benchmarks/suspension_1s.py [--case suspension-large-strong] [--t-end 1.0] [--set KEY=VALUE]
                                       [--method auto|direct|sgs|amg]

The droplet is the built-in case's (its time-step cap ``numerics.dt_max_s``; the stability
limits of ``FlowSolver.stable_dt`` decide below it).
"""

from __future__ import annotations

import argparse
import json
import time

from dropsph.physics import projection
from dropsph.scenarios import builtin_case
from dropsph.scenarios.suspension import build_suspension


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--t-end", type=float, default=1.0)
    ap.add_argument("--case", default="suspension-large-strong")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a case key")
    ap.add_argument("--method", default="auto", choices=("auto", "direct", "sgs", "amg"), help="the pressure solver's path")
    args = ap.parse_args()
    case = builtin_case(args.case, args.set)
    solver = build_suspension(case)
    solver.models.solver.method = args.method
    dt_max = case.numerics.dt_max_s
    n = solver.p.n
    solve_time = [0.0]
    original = projection.PressureSolver.solve

    def timed(self, *a, **k):
        t0 = time.perf_counter()
        try:
            return original(self, *a, **k)
        finally:
            solve_time[0] += time.perf_counter() - t0

    projection.PressureSolver.solve = timed
    t0 = time.perf_counter()
    while solver.t < args.t_end - 1e-12:
        solver.step(min(dt_max, solver.stable_dt(), args.t_end - solver.t))
    wall = time.perf_counter() - t0
    liquid = int((solver.p.phase == 0).sum())
    print(json.dumps({"benchmark": "suspension_1s", "case": args.case, "t_end_s": solver.t, "wall_s": wall, "steps": solver.steps,
                      "particles": n, "liquid_particles_left": liquid, "method": args.method, "poisson_share": solve_time[0] / wall,
                      "particle_steps_per_s": n * solver.steps / wall,
                      "target_wall_s": 15}))


if __name__ == "__main__":
    main()
