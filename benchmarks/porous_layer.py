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
import tomllib

from dropsph import cases
from dropsph.config import validate
from dropsph.porous import run_porous_layer
from dropsph.properties import water_liquid
from dropsph.runner import porous_layer_of


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--t-end", type=float, default=None)
    args = ap.parse_args()
    case = validate(tomllib.loads(cases.text("porous-layer")))
    po, T = case.porous, case.initial.temperature_K
    t_end = args.t_end or case.run.t_end_s
    walls, steps, n = [], 0, 0
    for _ in range(args.repeat):
        layer = porous_layer_of(case)
        t0 = time.perf_counter()
        _, d = run_porous_layer(layer, T, 0.0, water_liquid(T).density / po.speedup, t_end, case.run.output_interval_s)
        walls.append(time.perf_counter() - t0)
        steps, n = d.steps, len(layer.x)
    wall = float(np.median(walls))
    print(json.dumps({"benchmark": "porous_layer", "t_end_s": t_end, "wall_s": wall, "wall_s_all": walls,
                      "steps": steps, "particles": n, "particle_steps_per_s": n * steps / wall}))


if __name__ == "__main__":
    main()
