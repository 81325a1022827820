"""Short versions of built-in cases and of the continuum-capillarity example (docs/examples),
for the reference-output test (tests/test_reference_outputs.py).

Each entry is a case with overrides that keep a few output intervals; the reference
files in ``tests/data/reference/<label>/`` (``history.csv`` and ``final.npz``, the fields of the
last snapshot) were written by ``python tests/make_references.py``.  A change that must not move
results is checked against them.
"""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np

REFERENCE = Path(__file__).parent / "data" / "reference"
#: the weak continuum-capillarity example case file (docs/examples)
WEAK_CONTINUUM = str(Path(__file__).resolve().parents[1] / "docs" / "examples" / "suspension-large-weak-continuum.toml")

_SUSPENSION = {"run.t_end_s": 0.05, "run.output_interval_s": 0.025}
SHORT: dict[str, tuple[str, dict]] = {
    "fig1-heatup": ("fig1-heatup", {"run.t_end_s": 0.2, "run.output_interval_s": 0.05}),
    "fig1-heatup-explicit": ("fig1-heatup", {"run.t_end_s": 0.1, "run.output_interval_s": 0.05,
                                             "conduction.scheme": "explicit"}),
    "fig1-heatup-ref1d": ("fig1-heatup", {"run.t_end_s": 0.2, "run.output_interval_s": 0.05, "model": "reference1d"}),
    "fig1-d2law": ("fig1-d2law", {"run.t_end_s": 15.0, "run.output_interval_s": 5.0}),
    "fig1-d2law-ref1d": ("fig1-d2law", {"run.t_end_s": 15.0, "run.output_interval_s": 5.0, "model": "reference1d"}),
    "fig1-basin": ("fig1-basin", {"run.t_end_s": 3.0, "run.output_interval_s": 1.0}),
    "fig1-basin-ref1d": ("fig1-basin", {"run.t_end_s": 3.0, "run.output_interval_s": 1.0, "model": "reference1d"}),
    "crust-two-period": ("crust-two-period", {"run.output_interval_s": 10.0}),
    "porous-layer": ("porous-layer", {"run.t_end_s": 1.0, "run.output_interval_s": 0.25}),
    "porous-layer-moving-gas": ("porous-layer", {"run.t_end_s": 0.1, "run.output_interval_s": 0.05,
                                                 "porous.move_gas": True, "porous.width_spacings": 16,
                                                 "porous.depth_spacings": 8, "porous.gas_spacings": 4,
                                                 "porous.radii_spacings": [1.5], "porous.pitch_large_spacings": 5.0,
                                                 "porous.pitch_small_spacings": 4.0}),
    "suspension-large-strong": ("suspension-large-strong", _SUSPENSION),
    "suspension-large-weak": ("suspension-large-weak", _SUSPENSION),
    "suspension-small-strong": ("suspension-small-strong", _SUSPENSION),
    "suspension-small-weak": ("suspension-small-weak", _SUSPENSION),
    "suspension-large-weak-continuum": (WEAK_CONTINUUM,
                                        {"geometry.radius_m": 3e-3, "run.t_end_s": 0.01, "run.output_interval_s": 0.005}),
}


def run_short(label: str, out: Path) -> Path:
    """Run the short version ``label`` into ``out`` (no figures); returns the run folder."""
    import dropsph

    name, overrides = SHORT[label]
    return dropsph.run(name, out, overrides=overrides, figures=False).folder


def final_fields(folder: Path) -> dict[str, np.ndarray]:
    """The datasets of the last snapshot of a run folder (empty for runs without snapshots)."""
    path = Path(folder) / "snapshots.h5"
    if not path.exists():
        return {}
    with h5py.File(path, "r") as f:
        last = sorted(f["snapshots"])[-1]
        g = f["snapshots"][last]
        out = {k: g[k][()] for k in g}
        out["t_s"] = np.array(g.attrs["t_s"])
    return out
