"""Benchmark: one ``dropsph rve`` sample — a random packing of discs (2-D) or spheres (3-D) at
solid fraction 0.3, steady vapour diffusion across it.  Prints one JSON line per case with
``wall_s`` (median of ``--repeat``), ``particles`` and ``D_eff_over_D``.

    python benchmarks/rve.py [--repeat 3]

2-D: box 80 x 80 spacings, disc radius 5 spacings; 3-D: box 24^3 spacings, sphere radius 4.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from dropsph.rve import effective_diffusivity, random_packing

L0 = 0.25e-3
CASES = {"rve-2d": (2, 80, 5), "rve-3d": (3, 24, 4)}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    for name, (dim, edge, radius) in CASES.items():
        walls, res = [], None
        for k in range(args.repeat):
            s = random_packing(0.3, radius * L0, [edge * L0] * dim, np.random.default_rng(k))
            t0 = time.perf_counter()
            res = effective_diffusivity(s, L0)
            walls.append(time.perf_counter() - t0)
        print(json.dumps({"benchmark": name, "wall_s": float(np.median(walls)), "wall_s_all": walls,
                          "particles": res.particles, "D_eff_over_D": res.D_eff_over_D,
                          "porosity": res.porosity}))


if __name__ == "__main__":
    main()
