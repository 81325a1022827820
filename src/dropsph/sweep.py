"""Parameter studies on Dask: ``dropsph sweep SWEEP.toml``.

A sweep file names a base case, fixed overrides and either a grid (every combination) or a list
of runs::

    base = "suspension-small-weak"        # built-in case or case file (relative to this file)
    [set]                                  # applied to every run
    "run.t_end_s" = 0.5
    [grid]                                 # every combination, in this order
    "solids.contact_angle_deg" = [120.0, 70.0]
    "geometry.solid_pitch_spacings" = [6.0, 7.0, 8.0]
    # or, instead of [grid]:  [[runs]] tables of key = value
    [figure]                               # optional
    x = "solids.contact_angle_deg"
    y = ["porosity", "mean_cluster_size"]

Every run's case is validated before anything is written (a bad value names the run and the
key).  Run ``i`` goes to ``OUT/runs/NNN``; each is one Dask task, on a ``LocalCluster`` of
``--workers`` processes (one thread each) or on the scheduler at ``--scheduler ADDRESS``.  A run
whose folder is finished with the same ``config.toml`` is skipped; one left as ``NNN.partial``
(killed, or its worker lost) continues from its checkpoint; a failing run is recorded with its
error and the others go on.  ``OUT/sweep.csv`` has one row per run: ``run``, ``status``
(``ok``/``failed``), ``error``, the swept keys, then the scalar outputs of ``summary.json``;
``OUT/sweep.png`` plots the chosen outputs against the chosen input.
"""

from __future__ import annotations

import itertools
import json
import math
import os
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from .checkpoint import CheckpointError
from .config import CaseError, load, resolve
from .run_folder import partial_folder, write_table
from .runner import resume_case, run_case
from .scenarios import case_data, case_toml, validate, with_overrides

PREFERRED_OUTPUTS = ("porosity", "mean_cluster_size", "liquid_mass_fraction", "first_period_end_s",
                     "drying_rate_early_kg_s", "front_depth_large_pores_m", "evaporation_constant_m2_s",
                     "heatup_time_s", "drying_time_s", "crust_time_s")


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class Figure(_Strict):
    x: str | None = Field(None, description="input key on the x axis (default: the first swept key)")
    y: list[str] = Field([], description="summary outputs to plot (default: up to three headline outputs)")


class SweepSpec(_Strict):
    """A sweep file (see the module docstring)."""

    base: str = Field(description="built-in case name or case file")
    set: dict[str, Any] = Field({}, description="overrides applied to every run")
    grid: dict[str, list[Any]] = Field({}, description="key -> values; every combination is run")
    runs: list[dict[str, Any]] = Field([], description="explicit runs, each a table of overrides")
    figure: Figure = Figure()


def load_sweep(path: str | Path) -> tuple[SweepSpec, Path]:
    """The validated sweep file and its folder; :class:`CaseError` with a one-line message."""
    path = Path(path)
    if path.exists() and not path.is_file():
        raise CaseError(f"{path}: not a sweep file (a folder or special file)")
    if not path.exists():
        raise CaseError(f"sweep file not found: {path}")
    data = load(path)
    try:
        spec = SweepSpec.model_validate(data)
    except ValidationError as err:
        e = err.errors()[0]
        loc = ".".join(str(p) for p in e["loc"])
        msg = "unknown key" if e["type"] == "extra_forbidden" else e["msg"]
        raise CaseError(f"{path}: {loc}: {msg}") from None
    if bool(spec.grid) == bool(spec.runs):
        raise CaseError(f"{path}: give either [grid] or [[runs]] (exactly one)")
    for key, values in spec.grid.items():
        if not values:
            raise CaseError(f"{path}: grid.{key}: needs at least one value")
    return spec, path.parent


def expand(spec: SweepSpec) -> list[dict[str, Any]]:
    """The overrides of every run, in order (grid: the last key varies fastest)."""
    if spec.runs:
        return [dict(r) for r in spec.runs]
    keys = list(spec.grid)
    return [dict(zip(keys, combo)) for combo in itertools.product(*(spec.grid[k] for k in keys))]


def resolve_cases(spec: SweepSpec, folder: Path) -> list[tuple[dict, Any]]:
    """(overrides, validated case) of every run; any bad run stops the sweep before it starts."""
    base = spec.base
    if base.endswith(".toml") and not Path(base).is_absolute():
        base = str(folder / base)
    data = resolve(base)
    out = []
    for i, params in enumerate(expand(spec)):
        try:
            case = with_overrides(data, {**spec.set, **params})
        except CaseError as err:
            desc = ", ".join(f"{k}={v!r}" for k, v in params.items())
            raise CaseError(f"run {i} ({desc}): {err}") from None
        out.append((params, case))
    if len(out) > 10000:
        raise CaseError(f"the sweep has {len(out)} runs; at most 10000")
    return out


def run_one(data: dict, folder: str, threads: int | None = None) -> dict:
    """One sweep run in ``folder`` (a Dask task): skipped when finished with the same case,
    continued from its checkpoint when broken, else run.  ``threads``: the numba threads of the
    run (a worker process started by multiprocessing may have imported numba before the
    cluster's environment reached it, and would then use every core in each worker).  Returns
    ``status``, ``summary``, ``error``, ``threads`` (numba's threads during the run); never
    raises for a failing run."""
    import numba

    if threads:
        numba.set_num_threads(max(1, min(int(threads), numba.config.NUMBA_NUM_THREADS)))
    return {**_run_one(data, folder), "threads": numba.get_num_threads()}


def _run_one(data: dict, folder: str) -> dict:
    case = validate(data)
    out = Path(folder)
    try:
        if (out / "summary.json").exists() and (out / "config.toml").read_text() == case_toml(case):
            return {"status": "ok", "summary": json.loads((out / "summary.json").read_text()), "error": "", "skipped": True}
        partial = partial_folder(out)
        res = None
        if (partial / "checkpoint.h5").exists() and (partial / "config.toml").read_text() == case_toml(case):
            try:
                res = resume_case(out, figures=False)
            except CheckpointError:
                res = None
        if res is None:
            res = run_case(case, out, figures=False, force=True)  # the sweep's own folder
        return {"status": "ok", "summary": res.summary, "error": "", "skipped": False}
    except Exception as err:  # noqa: BLE001 - a failing run is recorded, the sweep goes on
        message = " ".join(str(err).split()) or type(err).__name__
        return {"status": "failed", "summary": {}, "error": f"{type(err).__name__}: {message}", "skipped": False}


def sweep_folder(path: str | Path, out: str | Path | None = None) -> Path:
    """Where the sweep of file ``path`` writes: ``out``, or ``sweeps/<file stem>``."""
    return Path(out) if out else Path("sweeps") / Path(path).stem


def _threads(workers: int) -> int:
    """Threads of each of ``workers`` worker processes on this machine: an equal share of the cores."""
    return max(1, (os.cpu_count() or 1) // workers)


def _cluster(scheduler: str | None, workers: int):
    from dask.distributed import Client, LocalCluster

    if scheduler:
        return Client(scheduler), None
    threads = _threads(workers)
    env = {"NUMBA_NUM_THREADS": str(threads), "OMP_NUM_THREADS": str(threads), "OPENBLAS_NUM_THREADS": str(threads)}
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                           env=env, silence_logs=40,
                           # the scheduler's HTTP routes on a free local port (not 8787, taken by a second cluster)
                           scheduler_kwargs={"dashboard_address": "127.0.0.1:0"})
    return Client(cluster), cluster


def run_cases(cases: list, scheduler: str | None = None, workers: int = 2, log=print, label: str = "run") -> dict[int, dict]:
    """Run every ``(case, folder)`` of ``cases`` as one Dask task (:func:`run_one`: finished
    folders skipped, broken ones continued) on the scheduler at ``scheduler`` or a LocalCluster of
    ``workers`` processes; returns ``{index: result}``, a lost worker's task recorded as failed."""
    from dask.distributed import as_completed

    results: dict[int, dict] = {}
    client, cluster = _cluster(scheduler, workers)
    threads = _threads(workers) if cluster is not None else None  # a given scheduler's workers keep theirs
    try:
        futures = {client.submit(run_one, case_data(case), str(Path(folder).resolve()), threads, pure=False,
                                 key=f"dropsph-{label}-{i:03d}-{os.getpid()}"): i for i, (case, folder) in enumerate(cases)}
        for fut in as_completed(futures):
            i = futures[fut]
            try:
                results[i] = fut.result()
            except Exception as err:  # noqa: BLE001 - e.g. KilledWorker: recorded, the others go on
                results[i] = {"status": "failed", "summary": {}, "error": f"{type(err).__name__}: {err}", "skipped": False}
            r = results[i]
            note = "skipped (finished)" if r.get("skipped") else r["status"]
            log(f"{label} {i:03d} {note}{': ' + r['error'] if r['error'] else ''}")
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return results


def run_sweep(path: str | Path, out: str | Path | None = None, scheduler: str | None = None, workers: int = 2,
              log=print) -> list[dict]:
    """Run the sweep file ``path`` into ``out`` (default ``sweeps/<file stem>``); returns the rows of
    ``sweep.csv``.  See the module docstring."""
    spec, folder = load_sweep(path)
    if workers < 1:
        raise CaseError(f"--workers: must be >= 1, got {workers}")
    runs = resolve_cases(spec, folder)
    from .runner import check_writable

    out = check_writable(sweep_folder(path, out), "sweep folder")
    if out.exists() and not out.is_dir():
        raise CaseError(f"--out {out}: is a file, not a sweep folder")
    (out / "runs").mkdir(parents=True, exist_ok=True)
    (out / "sweep.toml").write_text(Path(path).read_text())
    results = run_cases([(case, out / "runs" / f"{i:03d}") for i, (_, case) in enumerate(runs)], scheduler, workers, log)
    rows = _table(runs, results)
    write_table(out / "sweep.csv", rows)
    _figure(spec, runs, rows, out / "sweep.png")
    return rows


def _table(runs, results) -> list[dict]:
    rows = []
    for i, (params, _) in enumerate(runs):
        r = results[i]
        row = {"run": f"{i:03d}", "status": r["status"], "error": r["error"], **params}
        for k, v in r["summary"].items():
            if isinstance(v, (int, float)) and not isinstance(v, bool) and k not in row:
                row[k] = v
        rows.append(row)
    return rows


def _figure(spec: SweepSpec, runs, rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    keys = list(runs[0][0]) if runs else []
    x = spec.figure.x or (keys[0] if keys else None)
    ok = [r for r in rows if r["status"] == "ok"]
    ys = spec.figure.y or [k for k in PREFERRED_OUTPUTS if any(_finite(r.get(k)) for r in ok)][:3]
    if x is None or not ys or not ok:
        return
    others = [k for k in keys if k != x]
    fig, axes = plt.subplots(1, len(ys), figsize=(4.2 * len(ys), 3.4), squeeze=False)
    for ax, y in zip(axes[0], ys):
        series: dict[tuple, list] = {}
        for r in ok:
            xv, yv = r.get(x), r.get(y)
            if _finite(xv) and _finite(yv):
                series.setdefault(tuple(r.get(k) for k in others), []).append((xv, yv))
        styles = ("-", "--", ":", "-.")
        markers = ("o", "s", "^", "D", "v", "P", "X")
        for n, (label, pts) in enumerate(series.items()):
            pts.sort()
            name = ", ".join(f"{axis_label(k)} = {v}" for k, v in zip(others, label)) or None
            ax.plot([p[0] for p in pts], [p[1] for p in pts], ls=styles[n % len(styles)],
                    marker=markers[n % len(markers)], alpha=0.85, label=name)
        ax.set_xlabel(axis_label(x))
        ax.set_ylabel(axis_label(y))
        if len(series) > 1:
            ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


_UNITS = (("_m2_s", "m²/s"), ("_kg_m2", "kg/m²"), ("_kg_s", "kg/s"), ("_kg_m3", "kg/m³"), ("_m_s2", "m/s²"),
          ("_m_s", "m/s"), ("_W_m2K", "W/(m² K)"), ("_Pa_s", "Pa s"), ("_Pa", "Pa"), ("_K", "K"), ("_m", "m"),
          ("_s", "s"), ("_spacings", "spacings"))


def axis_label(key: str) -> str:
    """A readable axis label of a case key or summary output: ``geometry.solid_pitch_spacings`` ->
    ``solid pitch [spacings]``, ``gas.temperature_K`` -> ``gas temperature [K]``,
    ``mean_pore_size_m`` -> ``mean pore size [m]``."""
    section, _, name = key.rpartition(".")
    prefix = f"{section.replace('_', ' ')} " if section and section != "geometry" else ""
    for suffix, unit in _UNITS:
        if name.endswith(suffix) and len(name) > len(suffix):
            return f"{prefix}{name[:-len(suffix)].replace('_', ' ')} [{unit}]"
    return prefix + name.replace("_", " ")


def _finite(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
