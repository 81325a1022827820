"""Benchmark: how long ``dropsph --help`` and ``dropsph cases`` take to start and finish (target
under 1.5 s).  Prints one JSON line per command with the median and range of ``--repeats`` runs.

    python benchmarks/startup.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    for command in (["--help"], ["cases"]):
        walls = []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "dropsph.cli", *command], check=True, capture_output=True)
            walls.append(time.perf_counter() - t0)
        print(json.dumps({"benchmark": "startup", "command": "dropsph " + " ".join(command),
                          "median_s": statistics.median(walls), "range_s": [min(walls), max(walls)], "target_s": 1.5}))


if __name__ == "__main__":
    main()
