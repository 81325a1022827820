"""The checkpoint's plain-data layout (dropsph.checkpoint): every kind of value reads back to the
bit; the tree is one JSON text beside its arrays."""

import enum
import math

import h5py
import numpy as np
import pytest

from dropsph import checkpoint
from dropsph.checkpoint import CheckpointError


class _Colour(enum.Enum):  # an enum outside dropsph: the reader refuses to look its class up
    RED = 1


VALUES = {"none": None, "true": True, "np_bool": np.bool_(True), "int": 3, "big_int": 2 ** 70, "np_int32": np.int32(-4),
          "float": 0.1, "tiny": 5e-324, "np_float32": np.float32(1 / 3), "negative_zero": np.float64(-0.0),
          "nan": float("nan"), "minus_inf": float("-inf"), "complex": 1 + 2j, "np_complex64": np.complex64(1 - 1j),
          "text": "x\u00e9\x00y", "nested": [1, (2.5, "q", [None])], "array": np.arange(3.0), "empty_dict": {},
          "empty_list": [], "keys": {"a.b": 1.5, ".dot": 2, "x:kind": "y"}}


def _round_trip(path, value):
    with h5py.File(path, "w") as f:
        checkpoint.write_tree(f, value, None)
    with h5py.File(path, "r") as f:
        return checkpoint.read_tree(f, None), f


def _same(a, b) -> bool:
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and a.dtype == b.dtype and np.array_equal(a, b)
    if isinstance(a, (list, tuple)):
        return type(a) is type(b) and len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, dict):
        return type(b) is dict and list(a) == list(b) and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, np.bool_):
        return b is True or b is False and bool(a) == b
    if isinstance(a, (float, np.floating)) and math.isnan(a):
        return math.isnan(b) and type(a) is type(b)
    if isinstance(a, (float, np.floating)):
        return type(a) is type(b) and np.asarray(a).tobytes() == np.asarray(b).tobytes()
    return type(a) is type(b) and a == b


def test_every_kind_of_value_reads_back_to_the_bit(tmp_path):
    back, _ = _round_trip(tmp_path / "c.h5", VALUES)
    for key, value in VALUES.items():
        assert _same(value, back[key]), key


def test_history_rows_are_text_and_only_arrays_are_datasets(tmp_path):
    rows = [{f"column_{k}": float(k) * 0.1 for k in range(40)} for _ in range(300)]
    path = tmp_path / "rows.h5"
    back, _ = _round_trip(path, {"rows": rows, "x": np.ones((5, 2)), "v": [np.zeros(3)]})
    assert back["rows"] == rows
    with h5py.File(path, "r") as f:
        assert sorted(f) == ["arrays", "tree"] and sorted(f["arrays"]) == ["0", "1"]
        names = []
        f.visit(names.append)
        assert len(names) == 4 and not f.attrs


def test_a_value_of_no_known_kind_is_refused(tmp_path):
    with h5py.File(tmp_path / "c.h5", "w") as f, pytest.raises(TypeError, match="cannot store"):
        checkpoint.write_tree(f, {"colour": _Colour.RED}, None)
    with h5py.File(tmp_path / "c.h5", "w") as f, pytest.raises(TypeError, match="cannot store"):
        checkpoint.write_tree(f, {"set": {1, 2}}, None)


def test_an_unknown_scalar_kind_is_refused(tmp_path):
    path = tmp_path / "c.h5"
    _round_trip(path, {"x": 1.0})
    with h5py.File(path, "r+") as f:
        del f["tree"]
        f["tree"] = np.frombuffer(b'["dict", [["x", ["pickle", "cos\\nsystem"]]]]', np.uint8)
    with h5py.File(path, "r") as f, pytest.raises(CheckpointError, match="unknown node kind"):
        checkpoint.read_tree(f, None)
