"""Write the reference outputs of tests/reference_runs.py (run from the project root:
``python tests/make_references.py``); only a change that is meant to move results rewrites them."""

from __future__ import annotations

import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from reference_runs import REFERENCE, SHORT, final_fields, run_short  # noqa: E402


def main(labels: list[str]) -> None:
    for label in labels or list(SHORT):
        with tempfile.TemporaryDirectory() as tmp:
            folder = run_short(label, Path(tmp) / label)
            target = REFERENCE / label
            target.mkdir(parents=True, exist_ok=True)
            shutil.copy(folder / "history.csv", target / "history.csv")
            fields = final_fields(folder)
            if fields:
                np.savez_compressed(target / "final.npz", **fields)
            print(f"{label}: {sum(1 for _ in open(target / 'history.csv')) - 1} rows, {len(fields)} fields")


if __name__ == "__main__":
    main(sys.argv[1:])
