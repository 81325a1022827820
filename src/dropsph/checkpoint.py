"""Checkpoints as plain data: the full state of a run as a JSON tree and its numpy arrays in a
versioned HDF5 layout, which reading never executes.

The tree is written as nodes ``[tag, payload]``: scalars as their kind and value (``none``,
``bool``, ``int``, ``float``, ``complex`` as ``[re, im]``, ``str``, ``np:<dtype>`` for numpy
scalars, ``enum:<class>``; floats by their shortest exact repr, so they read back to the bit);
``list`` and ``tuple`` with their nodes; ``dict`` (string keys) as ``[key, node]`` pairs; ``array``
with the index of its dataset in the group ``arrays``; ``case`` as its ``config.toml`` text
(validated again on reading); any other object must be an instance of a class defined in
``dropsph`` and is written as ``object:<module>:<class>`` with the node of its attributes
(``__getstate__`` where the class has one).  Reading looks a class up only among the classes of
``dropsph``, makes the instance without calling its constructor and gives it back its attributes
(``__setstate__`` where the class has one: the neighbour lists are rebuilt).  No pickle, no
eval: a checkpoint from someone else is read as data or refused.  (One JSON text and one dataset
per array: a checkpoint of a run with thousands of history rows is written in milliseconds,
where an HDF5 attribute per scalar took seconds.)

The file's root attributes: ``format`` (:data:`FORMAT`), ``dropsph_version`` (a checkpoint of
another version is refused, naming both), ``t_s``, ``steps``, ``rows``, ``snapshots`` and
``config_sha256`` of the run folder's ``config.toml``; the datasets ``tree`` (the job's JSON,
UTF-8 bytes) and ``arrays/<k>``.
"""

from __future__ import annotations

import enum
import hashlib
import importlib
import json
import tomllib
from pathlib import Path

import h5py
import numpy as np

from .config import Case, CaseError
from .version import __version__

CHECKPOINT = "checkpoint.h5"
FORMAT = "dropsph-checkpoint-3"
_TREE, _ARRAYS = "tree", "arrays"


class CheckpointError(CaseError):
    """A checkpoint that cannot be used (missing, truncated, foreign, of another version or case)."""


def config_hash(config_toml: str) -> str:
    return hashlib.sha256(config_toml.encode()).hexdigest()


# --- encoding --------------------------------------------------------------------------------
def _scalar(value):
    """The node of a scalar, or ``None`` when ``value`` is not one."""
    if value is None:
        return ["none", None]
    if isinstance(value, enum.Enum):
        return [f"enum:{_class_name(type(value))}", int(value.value)]
    if isinstance(value, (bool, np.bool_)):
        return ["bool", bool(value)]
    if isinstance(value, (int, np.integer)):
        return ["int" if isinstance(value, int) else f"np:{np.asarray(value).dtype.str}", int(value)]
    if isinstance(value, (float, np.floating)):
        return ["float" if type(value) is float else f"np:{np.asarray(value).dtype.str}", float(value)]
    if isinstance(value, (complex, np.complexfloating)):
        return ["complex" if type(value) is complex else f"np:{np.asarray(value).dtype.str}",
                [float(value.real), float(value.imag)]]
    if isinstance(value, str):
        return ["str", value]
    return None


def _node(value, arrays: list, toml_of):
    """The JSON node of ``value``; its arrays are appended to ``arrays``."""
    plain = _scalar(value)
    if plain is not None:
        return plain
    if isinstance(value, np.ndarray):
        if value.dtype.kind not in "biufc":
            raise TypeError(f"checkpoint: cannot store an array of {value.dtype}")
        arrays.append(value)
        return ["array", len(arrays) - 1]
    if isinstance(value, Case):
        return ["case", toml_of(value)]
    if isinstance(value, (list, tuple)):
        return [type(value).__name__, [_node(item, arrays, toml_of) for item in value]]
    if isinstance(value, dict):
        if not all(isinstance(k, str) for k in value):
            raise TypeError("checkpoint: dict keys must be strings")
        return ["dict", [[k, _node(item, arrays, toml_of)] for k, item in value.items()]]
    cls = type(value)
    tag = f"object:{_class_name(cls)}"  # refuses a class outside dropsph
    state = value.__getstate__() if hasattr(cls, "__getstate__") and cls.__getstate__ is not object.__getstate__ \
        else dict(vars(value))
    return [tag, _node(state, arrays, toml_of)]


def _class_name(cls) -> str:
    """``module:qualname`` of a class defined in dropsph; TypeError for any other (reading would refuse it)."""
    if not cls.__module__.startswith("dropsph."):
        raise TypeError(f"checkpoint: cannot store a {cls.__module__}.{cls.__qualname__}")
    return f"{cls.__module__}:{cls.__qualname__}"


def _dropsph_class(name: str):
    """The class ``module:qualname`` if it is a class defined in dropsph; else CheckpointError."""
    module, _, qualname = name.partition(":")
    if not (module == "dropsph" or module.startswith("dropsph.")) or not qualname.isidentifier():
        raise CheckpointError(f"checkpoint names a class outside dropsph: {name!r}")
    try:
        cls = getattr(importlib.import_module(module), qualname)
    except (ImportError, AttributeError):
        raise CheckpointError(f"checkpoint names a class this version does not have: {name!r}") from None
    if not isinstance(cls, type) or not cls.__module__.startswith("dropsph"):
        raise CheckpointError(f"checkpoint names something that is not a dropsph class: {name!r}")
    return cls


def _value(node, arrays: h5py.Group, case_of):
    """The value of a node written by :func:`_node` (``arrays``: the file's group of arrays)."""
    tag, raw = node
    if tag == "none":
        return None
    if tag == "bool":
        return bool(raw)
    if tag == "int":
        return int(raw)
    if tag == "float":
        return float(raw)
    if tag == "complex":
        return complex(*raw)
    if tag == "str":
        return str(raw)
    if tag.startswith("np:"):
        dtype = np.dtype(tag[3:])
        return np.asarray(complex(*raw) if dtype.kind == "c" else raw).astype(dtype)[()]
    if tag.startswith("enum:"):
        return _dropsph_class(tag[5:])(int(raw))
    if tag == "array":
        return arrays[str(int(raw))][()]
    if tag == "case":
        return case_of(str(raw))
    if tag in ("list", "tuple"):
        values = [_value(item, arrays, case_of) for item in raw]
        return values if tag == "list" else tuple(values)
    if tag == "dict":
        return {str(k): _value(item, arrays, case_of) for k, item in raw}
    if tag.startswith("object:"):
        cls = _dropsph_class(tag[7:])
        state = _value(raw, arrays, case_of)
        obj = cls.__new__(cls)
        if hasattr(cls, "__setstate__") and cls.__setstate__ is not getattr(object, "__setstate__", None):
            obj.__setstate__(state)
        else:
            for k, v in state.items():
                object.__setattr__(obj, k, v)  # frozen dataclasses too
        return obj
    raise CheckpointError(f"checkpoint: unknown node kind {tag!r}")


def write_tree(f: h5py.Group, value, toml_of) -> None:
    """``value`` into the open HDF5 group ``f``: its JSON tree and its arrays."""
    arrays: list = []
    text = json.dumps(_node(value, arrays, toml_of), allow_nan=True)
    f.create_dataset(_TREE, data=np.frombuffer(text.encode(), np.uint8))
    group = f.create_group(_ARRAYS)
    for k, a in enumerate(arrays):
        group.create_dataset(str(k), data=a)


def read_tree(f: h5py.Group, case_of):
    """The value written by :func:`write_tree` into ``f``."""
    return _value(json.loads(f[_TREE][()].tobytes().decode()), f[_ARRAYS], case_of)


# --- files -----------------------------------------------------------------------------------
def fill_checkpoint(f: h5py.File, job, config_toml: str, toml_of) -> None:
    """Write ``job`` into the open HDF5 file ``f`` (``toml_of(case)`` gives a case's TOML text)."""
    f.attrs.update({"format": FORMAT, "dropsph_version": __version__, "t_s": job.t, "steps": job.steps,
                    "rows": len(job.rows), "snapshots": job.snapshots, "config_sha256": config_hash(config_toml)})
    write_tree(f, job, toml_of)


def load_checkpoint(folder: Path, expected: type, case_of) -> object:
    """The job saved in ``folder/checkpoint.h5``; :class:`CheckpointError` (one line) if it is not
    a readable dropsph checkpoint of this version holding an ``expected``, written for the case in
    ``folder/config.toml``.  ``case_of(toml_text)`` validates a case."""
    path = Path(folder) / CHECKPOINT
    try:
        with h5py.File(path, "r") as f:
            fmt = f.attrs.get("format")
            if fmt != FORMAT or _TREE not in f:
                raise CheckpointError(f"{path}: not a dropsph checkpoint of format {FORMAT}"
                                      + (f" (it is {fmt!r}: start the run again)" if fmt else ""))
            version = f.attrs.get("dropsph_version")
            if version != __version__:
                raise CheckpointError(f"{path}: written by dropsph {version}, this is {__version__}; start the run again")
            digest = f.attrs.get("config_sha256")
            config = Path(folder) / "config.toml"
            if config.exists() and config_hash(config.read_text()) != digest:
                raise CheckpointError(f"{path}: written for another case than {config}")
            try:
                job = read_tree(f, case_of)
            except CheckpointError:
                raise
            except (KeyError, TypeError, ValueError, AttributeError, OSError, RecursionError, tomllib.TOMLDecodeError) as err:
                raise CheckpointError(f"{path}: damaged checkpoint ({type(err).__name__})") from None
    except FileNotFoundError:
        raise CheckpointError(f"no checkpoint in {folder}") from None
    except OSError as err:
        raise CheckpointError(f"{path}: not a readable HDF5 file ({str(err).splitlines()[0]})") from None
    if not isinstance(job, expected):
        raise CheckpointError(f"{path}: not a dropsph checkpoint")
    return job
