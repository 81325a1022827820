"""Benchmark: the built-in ``porous-layer`` case (the paper's Figure 4; 2484 particles, 60 s of
scaled drying).  Prints one JSON line with ``wall_s`` (median of ``--repeat``), ``steps``,
``particles`` and ``particle_steps_per_s``.

    python benchmarks/porous_layer.py [--repeat 1] [--t-end 60]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from dropsph.loop import drive
from dropsph.scenarios import POROUS_LAYER, builtin_case


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--t-end", type=float, default=None)
    args = ap.parse_args()
    t_end = args.t_end or builtin_case("porous-layer").run.t_end_s
    case = builtin_case("porous-layer", (f"run.t_end_s={t_end!r}",))
    walls, steps, n = [], 0, 0
    for _ in range(args.repeat):
        job = POROUS_LAYER.job(case)  # stepped in memory by the loop, with its history rows
        t0 = time.perf_counter()
        drive(job)
        walls.append(time.perf_counter() - t0)
        steps, n = job.steps, len(job.layer.x)
    wall = float(np.median(walls))
    print(json.dumps({"benchmark": "porous_layer", "t_end_s": t_end, "wall_s": wall, "wall_s_all": walls,
                      "steps": steps, "particles": n, "particle_steps_per_s": n * steps / wall}))


if __name__ == "__main__":
    main()
