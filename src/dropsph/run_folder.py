"""The run folder: every file a run writes, and how it writes them safely.

A run works in ``OUT.partial/`` beside its result folder ``OUT`` and moves it into place when it
has finished, so ``OUT`` is always a complete result.  While it runs, the partial folder holds

* ``config.toml`` — the resolved case;
* ``history.csv`` — one row per output time, appended (one write per row, so a killed run never
  leaves half a row); rewritten atomically at the end;
* ``snapshots.parts/NNNNNN.h5`` — one HDF5 file per snapshot, each written to a temporary name,
  synced and renamed, so every file present is complete;
* ``checkpoint.h5`` — the full state of the run, written the same way (:func:`write_checkpoint`);
* ``failure.txt`` — the message of a numerical failure.

When the run has finished, the parts are gathered into ``snapshots.h5`` (``/snapshots/NNNNNN/<field>``
with attribute ``t_s``; the resolved case and the version as root attributes), ``snapshots.xdmf``
is written beside it for ParaView, ``summary.json`` and the figures are written, the checkpoint
and the parts are removed and the folder is renamed to ``OUT``.  The 1-D models write their
profiles through the same snapshot parts.

The checkpoint is plain data (:mod:`dropsph.checkpoint`): reading one from someone else runs no
code, and one of another version is refused.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import shutil
import sys
import time
import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

import h5py
import numpy as np

from .checkpoint import CHECKPOINT, fill_checkpoint, load_checkpoint
from .config import CaseError
from .scenarios import case_toml, validate
from .version import __version__

PARTS = "snapshots.parts"
FAILURE = "failure.txt"
HISTORY_COLUMNS = ["t_s", "liquid_mass_kg", "equivalent_radius_m", "T_min_K", "T_mean_K", "T_max_K",
                   "T_surface_K", "evaporation_rate_kg_s", "evaporated_mass_kg"]


def partial_folder(out: str | Path) -> Path:
    """The folder a run works in until it has finished: ``OUT.partial`` beside ``OUT``."""
    out = Path(out)
    return out.with_name(out.name + ".partial")


# --- atomic files ----------------------------------------------------------------------------
def fsync_dir(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _tmp(path: Path) -> Path:
    return path.with_name(f".{path.name}.tmp")


def atomic_h5(path: Path, fill) -> None:
    """Write the HDF5 file ``path`` with ``fill(h5file)``: to a temporary name, synced, renamed."""
    path = Path(path)
    tmp = _tmp(path)
    with h5py.File(tmp, "w") as f:
        fill(f)
    with open(tmp, "rb+") as f:
        os.fsync(f.fileno())
    os.replace(tmp, path)
    fsync_dir(path.parent)


def atomic_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary name (a kill leaves the old file or the new one)."""
    path = Path(path)
    tmp = _tmp(path)
    tmp.write_text(text)
    os.replace(tmp, path)


# --- history.csv -----------------------------------------------------------------------------
def _fmt(v) -> str:
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    return repr(float(v))


def history_columns(rows: list[dict]) -> list[str]:
    """The standard columns first, then the extra ones of the first row."""
    return HISTORY_COLUMNS + ([k for k in rows[0] if k not in HISTORY_COLUMNS] if rows else [])


def _history_line(row: dict, cols: list[str]) -> str:
    return ",".join(_fmt(row.get(c, float("nan"))) for c in cols) + "\n"


def write_history(path: Path, rows: list[dict]) -> None:
    """``history.csv`` with one row per output time (missing values NaN), written atomically."""
    cols = history_columns(rows)
    atomic_text(path, ",".join(cols) + "\n" + "".join(_history_line(r, cols) for r in rows))


def read_history(path: Path) -> dict[str, np.ndarray]:
    """``history.csv`` as a dict of float arrays, one per column; :class:`~dropsph.config.CaseError`
    naming the file when it is missing or damaged."""
    try:
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
        head, body = rows[0], rows[1:]
        if not head or any(len(r) != len(head) for r in body):
            raise ValueError("rows of another length than the header")
        return {c: np.array([float(r[k]) for r in body]) for k, c in enumerate(head)}
    except FileNotFoundError:
        raise CaseError(f"not a run folder (no history.csv): {Path(path).parent}") from None
    except (OSError, IndexError, ValueError, UnicodeDecodeError, csv.Error) as err:
        raise CaseError(f"{path}: damaged history ({err})") from None


def read_history_rows(path: Path) -> list[dict]:
    """``history.csv`` as rows (one dict of floats per output time), as a run holds them."""
    h = read_history(path)
    return [{k: float(v[i]) for k, v in h.items()} for i in range(len(h["t_s"]))]


def write_table(path: Path, rows: list[dict]) -> None:
    """A CSV of ``rows`` with columns in order of first appearance (None and missing as empty;
    text quoted where it needs it), written atomically (``sweep.csv``)."""
    cols: list[str] = []
    for r in rows:
        cols += [k for k in r if k not in cols]
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(cols)
    for r in rows:
        w.writerow(["" if r.get(c) is None else r.get(c, "") for c in cols])
    atomic_text(path, out.getvalue())


class HistoryLog:
    """``history.csv`` written as the run goes: the header with the first row, then one line per row."""

    def __init__(self, path: Path):
        self.path = Path(path)

    def rewrite(self, rows: list[dict]) -> None:
        write_history(self.path, rows)

    def add(self, row: dict, previous: list[dict]) -> None:
        """Add ``row`` after the ``previous`` rows (the first row writes the header)."""
        if not previous:
            self.rewrite([row])
            return
        with open(self.path, "a") as f:
            f.write(_history_line(row, history_columns(previous)))


# --- summary.json ----------------------------------------------------------------------------
def _clean(obj):
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, (np.floating, float)):
        return None if not math.isfinite(float(obj)) else float(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def write_json(path: Path, data: dict) -> None:
    """JSON with NaN and infinities written as null, atomically."""
    atomic_text(path, json.dumps(_clean(data), indent=2) + "\n")


# --- snapshots -------------------------------------------------------------------------------
class SnapshotParts:
    """One complete HDF5 file per snapshot in ``folder/snapshots.parts`` (see the module docstring)."""

    def __init__(self, folder: Path):
        self.dir = Path(folder) / PARTS
        self.dir.mkdir(exist_ok=True)

    def write(self, index: int, t: float, fields: dict) -> None:
        def fill(f):
            g = f.create_group(f"{index:06d}")
            g.attrs["t_s"] = float(t)
            for k, v in fields.items():
                g.create_dataset(k, data=np.asarray(v))

        atomic_h5(self.dir / f"{index:06d}.h5", fill)

    def truncate(self, count: int) -> None:
        """Remove the snapshots from number ``count`` on (written after the checkpoint)."""
        for p in self.dir.glob("*.h5"):
            if int(p.stem) >= count:
                p.unlink()
        for p in self.dir.glob(".*.tmp"):
            p.unlink()

    def gather(self, out: Path, config_toml: str) -> None:
        """All snapshots into one ``snapshots.h5`` (``/snapshots/NNNNNN``)."""
        def fill(f):
            f.attrs["config"] = config_toml
            f.attrs["dropsph_version"] = __version__
            group = f.create_group("snapshots")
            for p in sorted(self.dir.glob("*.h5")):
                with h5py.File(p, "r") as part:
                    part.copy(part[p.stem], group, name=p.stem)

        atomic_h5(out, fill)


def write_xdmf(h5_path: Path) -> Path | None:
    """An XDMF file beside ``snapshots.h5`` (``snapshots.xdmf``) so that ParaView opens the time
    series: one grid of points (polyvertex) per snapshot with positions ``x`` and every dataset of
    as many rows as attributes (scalars, vectors, tensors by their shape).  Snapshots without
    positions (the 1-D model's profiles) give no file (returns None)."""
    h5_path = Path(h5_path)
    root = ET.Element("Xdmf", Version="3.0")
    domain = ET.SubElement(root, "Domain")
    series = ET.SubElement(domain, "Grid", Name="snapshots", GridType="Collection", CollectionType="Temporal")
    count = 0
    with h5py.File(h5_path, "r") as f:
        for key in sorted(f.get("snapshots", {})):
            g = f["snapshots"][key]
            if "x" not in g:
                continue
            x = g["x"]
            n, dim = x.shape
            grid = ET.SubElement(series, "Grid", Name=f"snapshot {key}", GridType="Uniform")
            ET.SubElement(grid, "Time", Value=repr(float(g.attrs["t_s"])))
            ET.SubElement(grid, "Topology", TopologyType="Polyvertex", NumberOfElements=str(n), NodesPerElement="1")
            geo = ET.SubElement(grid, "Geometry", GeometryType="XYZ" if dim == 3 else "XY")
            _data_item(geo, h5_path.name, f"/snapshots/{key}/x", x)
            for name in sorted(g):
                d = g[name]
                if name == "x" or d.ndim == 0 or d.shape[0] != n or d.ndim > 2:
                    continue
                kind = "Scalar" if d.ndim == 1 else ("Vector" if d.shape[1] in (2, 3) else "Matrix")
                att = ET.SubElement(grid, "Attribute", Name=name, AttributeType=kind, Center="Node")
                _data_item(att, h5_path.name, f"/snapshots/{key}/{name}", d)
            count += 1
    if count == 0:
        return None
    out = h5_path.with_suffix(".xdmf")
    ET.ElementTree(root).write(out, xml_declaration=True, encoding="utf-8")
    return out


def _data_item(parent, file_name, path, dataset):
    kinds = {"f": "Float", "i": "Int", "u": "UInt"}
    item = ET.SubElement(parent, "DataItem", Format="HDF", Dimensions=" ".join(str(s) for s in dataset.shape),
                         NumberType=kinds.get(dataset.dtype.kind, "Float"), Precision=str(dataset.dtype.itemsize))
    item.text = f"{file_name}:{path}"


# --- checkpoints ---------------------------------------------------------------------------
def write_checkpoint(folder: Path, job, config_toml: str) -> None:
    """The job's full state as ``folder/checkpoint.h5`` (plain data, :mod:`dropsph.checkpoint`;
    atomically), with ``t``, ``steps``, the rows and snapshots written so far and the hash of
    ``config_toml`` as attributes."""
    atomic_h5(Path(folder) / CHECKPOINT, lambda f: fill_checkpoint(f, job, config_toml, case_toml))


def read_checkpoint(folder: Path, expected: type = object):
    """The job saved in ``folder/checkpoint.h5``; :class:`CheckpointError` (one line) if it is not
    a readable dropsph checkpoint of this version (holding an ``expected``) of the case in
    ``folder/config.toml``.  Reading it runs no code from the file."""
    return load_checkpoint(folder, expected, lambda text: validate(tomllib.loads(text)))


# --- the folder ------------------------------------------------------------------------------
def replace_folder(src: Path, target: Path) -> None:
    """Move the finished folder ``src`` to ``target``, replacing an older ``target`` (renames only)."""
    src, target = Path(src), Path(target)
    if target.exists():
        old = target.with_name(f".{target.name}.old")
        shutil.rmtree(old, ignore_errors=True)
        os.replace(target, old)
        os.replace(src, target)
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.replace(src, target)


class RunFolder:
    """The partial folder ``work`` of a run as the time loop's recorder (:mod:`dropsph.loop`):
    history rows, snapshot parts, checkpoints every ``wall_s`` of wall time and every
    ``interval_s`` of simulated time (0: none), and the failure record."""

    keeps_checkpoints = True
    keeps_snapshots = True

    def __init__(self, work: Path, config_toml: str, wall_s: float = 300.0, interval_s: float = 0.0):
        self.work = Path(work)
        self.config_toml = config_toml
        self.history = HistoryLog(self.work / "history.csv")
        self.parts = SnapshotParts(self.work)
        self.wall_s, self.interval_s = wall_s, interval_s
        self._wall_last, self._sim_last = time.monotonic(), 0.0

    @classmethod
    def create(cls, work: Path, config_toml: str, **kwargs) -> "RunFolder":
        """A new, empty partial folder with its ``config.toml`` (an older one is removed)."""
        work = Path(work)
        if work.exists():
            shutil.rmtree(work)
        work.mkdir(parents=True)
        (work / "config.toml").write_text(config_toml)
        return cls(work, config_toml, **kwargs)

    def start(self, job) -> None:
        """A fresh job (no rows) starts with no snapshots; a loaded one cuts the history and the
        snapshots back to what its checkpoint had written."""
        if job.rows:
            self.history.rewrite(job.rows)
        self.parts.truncate(job.snapshots)
        (self.work / FAILURE).unlink(missing_ok=True)
        self._wall_last, self._sim_last = time.monotonic(), job.t

    def start_solved(self) -> None:
        """A model solved at once (the 1-D models) writes its snapshots from the first."""
        self.parts.truncate(0)
        (self.work / FAILURE).unlink(missing_ok=True)

    def row(self, row: dict, previous: list[dict]) -> None:
        self.history.add(row, previous)

    def snapshot(self, index: int, t: float, fields: dict) -> None:
        self.parts.write(index, t, fields)

    def checkpoint_due(self, t: float) -> bool:
        now = time.monotonic()
        if now - self._wall_last >= self.wall_s or (
                self.interval_s > 0 and t - self._sim_last >= self.interval_s * (1 - 1e-9)):
            self._wall_last, self._sim_last = now, t
            return True
        return False

    def checkpoint(self, job) -> None:
        write_checkpoint(self.work, job, self.config_toml)

    def failed(self, good_job, text: str) -> Path:
        """The last good state as the checkpoint and the message as ``failure.txt``; returns the folder."""
        self.checkpoint(good_job)
        (self.work / FAILURE).write_text(text + "\n")
        return self.work

    def finish(self, out: Path, rows: list[dict], summary: dict, figures=None) -> None:
        """Gathered snapshots, ParaView file, history, summary and ``figures(work)``; then the
        folder becomes ``out``.  A kill before the rename leaves every file whole, and a resume
        only renames."""
        if any(self.parts.dir.glob("*.h5")):
            self.parts.gather(self.work / "snapshots.h5", self.config_toml)
        write_history(self.work / "history.csv", rows)
        write_json(self.work / "summary.json", summary)
        if (self.work / "snapshots.h5").exists():
            write_xdmf(self.work / "snapshots.h5")
        if figures is not None:
            try:
                figures(self.work)
            except Exception as err:  # noqa: BLE001 - a figure never costs the results written above
                print(f"dropsph: warning: the figures failed ({type(err).__name__}: {err}); the results are "
                      f"complete; draw them again with: dropsph figure {out}", file=sys.stderr)
        (self.work / CHECKPOINT).unlink(missing_ok=True)
        shutil.rmtree(self.work / PARTS, ignore_errors=True)
        replace_folder(self.work, out)
