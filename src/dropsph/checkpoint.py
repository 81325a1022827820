"""Checkpoints as plain data: the full state of a run in a versioned HDF5 layout of arrays and
scalars, which reading never executes.

A job is written as a tree: numpy arrays become datasets; ``None``, booleans, integers, floats,
complex numbers and strings become attributes; lists, tuples and dicts (string keys) become
groups of their items; the case becomes its ``config.toml`` text (validated again on reading);
any other object must be an instance of a class defined in ``dropsph`` (named by module and class
name in the file) and is written as the group of its attributes (``__getstate__`` where the class
has one).  Reading looks a class up only among the classes of ``dropsph``, makes the instance
without calling its constructor and gives it back its attributes (``__setstate__`` where the
class has one: the neighbour lists are rebuilt).  No pickle, no eval: a checkpoint from someone
else is read as data or refused.

The file's root attributes: ``format`` (:data:`FORMAT`), ``dropsph_version`` (a checkpoint of
another version is refused, naming both), ``t_s``, ``steps``, ``rows``, ``snapshots`` and
``config_sha256`` of the run folder's ``config.toml``.
"""

from __future__ import annotations

import enum
import hashlib
import importlib
import tomllib
from pathlib import Path

import h5py
import numpy as np

from .config import Case, CaseError
from .version import __version__

CHECKPOINT = "checkpoint.h5"
FORMAT = "dropsph-checkpoint-2"
_KIND = "kind"


class CheckpointError(CaseError):
    """A checkpoint that cannot be used (missing, truncated, foreign, of another version or case)."""


def config_hash(config_toml: str) -> str:
    return hashlib.sha256(config_toml.encode()).hexdigest()


# --- encoding --------------------------------------------------------------------------------
def _put(group: h5py.Group, key: str, value, toml_of) -> None:
    """Write ``value`` under ``key`` in ``group``: a dataset or a group (with a ``kind`` attribute)
    named ``.key``, or for scalars the attribute ``.key`` with its kind in ``.key:kind``."""
    name = "." + key
    if value is None:
        group.attrs[name] = "none"
        group.attrs[f"{name}:kind"] = "none"
    elif isinstance(value, enum.Enum):
        group.attrs[name] = value.value
        group.attrs[f"{name}:kind"] = f"enum:{_class_name(type(value))}"
    elif isinstance(value, (bool, np.bool_)):
        group.attrs[name] = bool(value)
        group.attrs[f"{name}:kind"] = "bool"
    elif isinstance(value, (int, np.integer)):
        group.attrs[name] = np.int64(value)
        group.attrs[f"{name}:kind"] = "int" if isinstance(value, int) else f"np:{np.asarray(value).dtype.str}"
    elif isinstance(value, (float, np.floating, complex, np.complexfloating)):
        group.attrs[name] = value
        group.attrs[f"{name}:kind"] = ("float" if type(value) is float else "complex" if type(value) is complex
                                       else f"np:{np.asarray(value).dtype.str}")
    elif isinstance(value, str):
        group.attrs[name] = value
        group.attrs[f"{name}:kind"] = "str"
    elif isinstance(value, np.ndarray):
        if value.dtype.kind not in "biufc":
            raise TypeError(f"checkpoint: cannot store an array of {value.dtype}")
        group.create_dataset(name, data=value)
    elif isinstance(value, Case):
        sub = group.create_group(name)
        sub.attrs[_KIND] = "case"
        sub.attrs["toml"] = toml_of(value)
    elif isinstance(value, (list, tuple)):
        sub = group.create_group(name)
        sub.attrs[_KIND] = type(value).__name__
        sub.attrs["length"] = len(value)
        for k, item in enumerate(value):
            _put(sub, str(k), item, toml_of)
    elif isinstance(value, dict):
        if not all(isinstance(k, str) and k and "/" not in k and not k.endswith(":kind") for k in value):
            raise TypeError("checkpoint: dict keys must be plain strings")
        sub = group.create_group(name)
        sub.attrs[_KIND] = "dict"
        sub.attrs["keys"] = np.array(list(value), dtype=h5py.string_dtype()) if value else np.array([], dtype="S1")
        for k, item in value.items():
            _put(sub, k, item, toml_of)
    else:
        cls = type(value)
        if not cls.__module__.startswith("dropsph."):
            raise TypeError(f"checkpoint: cannot store a {cls.__module__}.{cls.__qualname__}")
        state = value.__getstate__() if hasattr(cls, "__getstate__") and cls.__getstate__ is not object.__getstate__ \
            else dict(vars(value))
        sub = group.create_group(name)
        sub.attrs[_KIND] = f"object:{_class_name(cls)}"
        _put(sub, "state", state, toml_of)


def _class_name(cls) -> str:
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


def _get(group: h5py.Group, key: str, case_of):
    """The value written by :func:`_put` under ``key``."""
    name = "." + key
    if name in group.attrs:
        kind = group.attrs.get(f"{name}:kind", "")
        raw = group.attrs[name]
        if kind == "none":
            return None
        if kind == "bool":
            return bool(raw)
        if kind == "int":
            return int(raw)
        if kind == "float":
            return float(raw)
        if kind == "complex":
            return complex(raw)
        if kind == "str":
            return str(raw)
        if kind.startswith("np:"):
            return np.asarray(raw).astype(np.dtype(kind[3:]))[()]
        if kind.startswith("enum:"):
            return _dropsph_class(kind[5:])(int(raw))
        raise CheckpointError(f"checkpoint: unknown value kind {kind!r}")
    item = group[name]
    if isinstance(item, h5py.Dataset):
        return item[()]
    kind = str(item.attrs.get(_KIND, ""))
    if kind == "case":
        return case_of(str(item.attrs["toml"]))
    if kind in ("list", "tuple"):
        values = [_get(item, str(k), case_of) for k in range(int(item.attrs["length"]))]
        return values if kind == "list" else tuple(values)
    if kind == "dict":
        keys = [k.decode() if isinstance(k, bytes) else str(k) for k in item.attrs["keys"]]
        return {k: _get(item, k, case_of) for k in keys}
    if kind.startswith("object:"):
        cls = _dropsph_class(kind[7:])
        state = _get(item, "state", case_of)
        obj = cls.__new__(cls)
        if hasattr(cls, "__setstate__") and cls.__setstate__ is not getattr(object, "__setstate__", None):
            obj.__setstate__(state)
        else:
            for k, v in state.items():
                object.__setattr__(obj, k, v)  # frozen dataclasses too
        return obj
    raise CheckpointError(f"checkpoint: unknown group kind {kind!r}")


# --- files -----------------------------------------------------------------------------------
def fill_checkpoint(f: h5py.File, job, config_toml: str, toml_of) -> None:
    """Write ``job`` into the open HDF5 file ``f`` (``toml_of(case)`` gives a case's TOML text)."""
    f.attrs.update({"format": FORMAT, "dropsph_version": __version__, "t_s": job.t, "steps": job.steps,
                    "rows": len(job.rows), "snapshots": job.snapshots, "config_sha256": config_hash(config_toml)})
    _put(f, "job", job, toml_of)


def load_checkpoint(folder: Path, expected: type, case_of) -> object:
    """The job saved in ``folder/checkpoint.h5``; :class:`CheckpointError` (one line) if it is not
    a readable dropsph checkpoint of this version holding an ``expected``, written for the case in
    ``folder/config.toml``.  ``case_of(toml_text)`` validates a case."""
    path = Path(folder) / CHECKPOINT
    try:
        with h5py.File(path, "r") as f:
            fmt = f.attrs.get("format")
            if fmt != FORMAT or ".job" not in f:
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
                job = _get(f, "job", case_of)
            except CheckpointError:
                raise
            except (KeyError, TypeError, ValueError, AttributeError, OSError, tomllib.TOMLDecodeError) as err:
                raise CheckpointError(f"{path}: damaged checkpoint ({type(err).__name__})") from None
    except FileNotFoundError:
        raise CheckpointError(f"no checkpoint in {folder}") from None
    except OSError as err:
        raise CheckpointError(f"{path}: not a readable HDF5 file ({str(err).splitlines()[0]})") from None
    if not isinstance(job, expected):
        raise CheckpointError(f"{path}: not a dropsph checkpoint")
    return job
