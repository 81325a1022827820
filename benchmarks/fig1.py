"""Benchmark: particle-steps per second of the 3-D heat-and-mass step, and wall time of
``dropsph validate fig1``.  Prints one JSON line per measurement; medians over repeats.

    python benchmarks/fig1.py [--repeats 5] [--skip-validate]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

from dropsph.scenarios import DROPLET, builtin_case


def step_rate(ppr: float, scheme: str, steps: int, repeats: int) -> dict:
    case = builtin_case("fig1-heatup", (f"geometry.particles_per_radius={ppr}", f"conduction.scheme='{scheme}'"))
    sim = DROPLET.simulation(case)
    for _ in range(3):  # compile and warm up
        sim.step(min(case.numerics.dt_max_s, sim.stable_dt()))
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(steps):
            sim.step(min(case.numerics.dt_max_s, sim.stable_dt()))
        times.append(time.perf_counter() - t0)
    med = statistics.median(times)
    return {"benchmark": "heat_mass_step_3d", "scheme": scheme, "particles_per_radius": ppr,
            "particles": sim.p.n, "neighbours_per_particle": sim.pairs.j.size / sim.p.n,
            "median_step_s": med / steps, "particle_steps_per_s": sim.p.n * steps / med}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--skip-validate", action="store_true")
    args = ap.parse_args()
    info = {"cpus": os.cpu_count(), "python": sys.version.split()[0]}
    for ppr in (10, 20):
        for scheme in ("explicit", "implicit"):
            print(json.dumps({**step_rate(ppr, scheme, 20, args.repeats), **info}), flush=True)
    if not args.skip_validate:
        with tempfile.TemporaryDirectory() as d:
            t0 = time.perf_counter()
            r = subprocess.run([sys.executable, "-m", "dropsph.cli", "validate", "fig1", "--out", d, "--quiet"],
                               capture_output=True, text=True)
            wall = time.perf_counter() - t0
        print(json.dumps({"benchmark": "validate_fig1", "wall_s": wall, "exit_code": r.returncode,
                          "target_s": 600, **info}), flush=True)


if __name__ == "__main__":
    main()
