"""Run-folder files: history.csv, snapshots.h5, summary.json, config.toml.

A run writes into ``OUT.partial`` beside its result folder and moves it into place when it has
finished (:mod:`dropsph.driver`), so ``OUT`` is always a complete result.
"""

from __future__ import annotations

import csv
import json
import math
import os
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import h5py
import numpy as np

HISTORY_COLUMNS = ["t_s", "liquid_mass_kg", "equivalent_radius_m", "T_min_K", "T_mean_K", "T_max_K",
                   "T_surface_K", "evaporation_rate_kg_s", "evaporated_mass_kg"]


def write_history(path: Path, rows: list[dict]) -> None:
    """One row per output time; the standard columns first, then any extra ones."""
    extra = [k for k in rows[0] if k not in HISTORY_COLUMNS] if rows else []
    cols = HISTORY_COLUMNS + extra
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(cols)
        for r in rows:
            w.writerow([_fmt(r.get(c, float("nan"))) for c in cols])


def read_history(path: Path) -> dict[str, np.ndarray]:
    """``history.csv`` as a dict of float arrays, one per column."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    head, body = rows[0], rows[1:]
    return {c: np.array([float(r[k]) for r in body]) for k, c in enumerate(head)}


def _fmt(v) -> str:
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    return repr(float(v))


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
    """JSON with NaN and infinities written as null."""
    with open(path, "w") as f:
        json.dump(_clean(data), f, indent=2)
        f.write("\n")


class SnapshotWriter:
    """HDF5 snapshots: ``/snapshots/NNNNNN/<field>`` datasets with attribute ``t_s``; the resolved
    configuration (TOML text) and the version as root attributes."""

    def __init__(self, path: Path, config_toml: str, version: str):
        self.f = h5py.File(path, "w")
        self.f.attrs["config"] = config_toml
        self.f.attrs["dropsph_version"] = version
        self.group = self.f.create_group("snapshots")
        self.count = 0

    def write(self, t: float, fields: dict[str, np.ndarray]) -> None:
        g = self.group.create_group(f"{self.count:06d}")
        g.attrs["t_s"] = float(t)
        for k, v in fields.items():
            g.create_dataset(k, data=np.asarray(v))
        self.count += 1

    def close(self) -> None:
        self.f.close()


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
