"""Every built-in case, in a short version, gives the results of the reference files
(tests/reference_runs.py; written by tests/make_references.py).

A column or field matches when every value is within 1e-9 of that column's largest magnitude
(NaN where the reference has NaN; integers exactly).  ``DROPSPH_REFERENCE_EXACT=1`` asks for
bit-identical values: on the machine that wrote the references an unchanged arithmetic order
gives exactly the same numbers, while another CPU may round a vectorised ``exp`` or a BLAS sum
differently.  The two-period crust droplet is the one exception: its 1-D model is integrated by
LSODA at a relative tolerance of 1e-8 (:meth:`dropsph.crust1d.CrustDroplet.run`), whose
adaptive steps and event location follow the last bits of the vapour pressure, so on another
CPU its outputs move within that tolerance (1.4e-9 of the evaporation rate's scale, 6e-11 of the
crust time, on an AVX2 CPU against references written on another); it is compared to 1e-8.
"""

import csv
import os

import numpy as np
import pytest

from reference_runs import REFERENCE, SHORT, final_fields, run_short

EXACT = os.environ.get("DROPSPH_REFERENCE_EXACT") == "1"
RTOL = 0.0 if EXACT else 1e-9
#: cases whose outputs are set to a solver tolerance coarser than RTOL (see the module docstring)
SOLVER_RTOL = {"crust-two-period": 1e-8}


def _table(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array([[float(v) for v in r] for r in rows[1:]])


def _close(name, got, ref, rtol=RTOL):
    got, ref = np.asarray(got), np.asarray(ref)
    assert got.shape == ref.shape, f"{name}: shape {got.shape} != {ref.shape}"
    assert got.dtype.kind == ref.dtype.kind, f"{name}: dtype {got.dtype} != {ref.dtype}"
    if ref.dtype.kind in "iub":
        assert np.array_equal(got, ref), f"{name}: integers differ"
        return
    nan = np.isnan(ref)
    assert np.array_equal(np.isnan(got), nan), f"{name}: NaN at other places"
    if np.all(nan):
        return
    scale = float(np.max(np.abs(ref[~nan])))
    err = float(np.max(np.abs(got[~nan] - ref[~nan])))
    assert err <= rtol * scale, f"{name}: differs by {err:.3g} (scale {scale:.3g}, tolerance {rtol:g} of it)"


@pytest.mark.parametrize("label", list(SHORT))
def test_short_case_matches_reference(label, tmp_path):
    folder = run_short(label, tmp_path / label)
    head, rows = _table(folder / "history.csv")
    ref_head, ref_rows = _table(REFERENCE / label / "history.csv")
    assert head == ref_head
    assert rows.shape == ref_rows.shape
    rtol = RTOL if EXACT else SOLVER_RTOL.get(label, RTOL)
    for k, column in enumerate(head):
        _close(f"history {column}", rows[:, k], ref_rows[:, k], rtol)
    fields = final_fields(folder)
    ref_file = REFERENCE / label / "final.npz"
    if not ref_file.exists():
        assert not fields
        return
    with np.load(ref_file) as ref:
        assert sorted(fields) == sorted(ref.files)
        for key in ref.files:
            _close(f"final snapshot {key}", fields[key], ref[key], rtol)
