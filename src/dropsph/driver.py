"""The crash-safe time loop of a particle run: output rows, snapshots, checkpoints, restart and
numerical health checks.

A run works in ``OUT.partial/`` beside its result folder ``OUT`` and moves it into place when it
has finished.  While it runs, the partial folder holds

* ``config.toml`` — the resolved case;
* ``history.csv`` — one row per output time, appended (one write per row, so a killed run never
  leaves half a row);
* ``snapshots.parts/NNNNNN.h5`` — one HDF5 file per snapshot, each written to a temporary name,
  synced and renamed, so every file present is complete;
* ``checkpoint.h5`` — the full state of the run (written the same way) after
  ``run.checkpoint_wall_s`` of wall time and every ``run.checkpoint_interval_s`` of simulated time.

``dropsph run --resume OUT`` loads the checkpoint, cuts ``history.csv`` and the snapshot files back
to what the checkpoint had written and steps on: every later step repeats the uninterrupted run's
operations on the same numbers, so the final state and ``history.csv`` are the same bit for bit
(tested by killing runs with SIGKILL).  At the end the snapshot files are gathered into
``snapshots.h5``, the checkpoint is removed and the folder becomes ``OUT``.

After every step the state is checked: a NaN or infinity in a particle field, a particle outside
the run's domain, a pressure or conduction solve that does not converge, or a step shorter than
``numerics.dt_min_s`` stops the run with :class:`NumericalFailure`, naming the step, the time and
the particles involved; the checkpoint then holds the last good state (the one before the failed
step, rebuilt by replaying the deterministic steps from the state kept at the start of the output
interval, so that no copy is made per step) and ``failure.txt`` the message.

The checkpoint's state is a Python pickle inside HDF5 (with the format, the version, the time, the
step and a hash of ``config.toml`` as attributes): resume only run folders you made.
"""

from __future__ import annotations

import hashlib
import os
import pickle
import time
from pathlib import Path

import h5py
import numpy as np

from . import __version__
from .config import Case, CaseError, to_toml
from .particles import Phase

CHECKPOINT = "checkpoint.h5"
PARTS = "snapshots.parts"
FAILURE = "failure.txt"
FORMAT = "dropsph-checkpoint-1"


class NumericalFailure(RuntimeError):
    """A run stopped by a numerical failure; the message names the step, the time and the particles."""


class CheckpointError(CaseError):
    """A checkpoint that cannot be used (missing, truncated, foreign, of another case)."""


# --- files -----------------------------------------------------------------------------------
def fsync_dir(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def atomic_h5(path: Path, fill) -> None:
    """Write the HDF5 file ``path`` with ``fill(h5file)``: to a temporary name, synced, renamed."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    with h5py.File(tmp, "w") as f:
        fill(f)
    with open(tmp, "rb+") as f:
        os.fsync(f.fileno())
    os.replace(tmp, path)
    fsync_dir(path.parent)


def config_hash(config_toml: str) -> str:
    return hashlib.sha256(config_toml.encode()).hexdigest()


def write_checkpoint(folder: Path, job: "Job") -> None:
    """The job's full state as ``folder/checkpoint.h5`` (atomically)."""
    blob = np.frombuffer(pickle.dumps(job, protocol=pickle.HIGHEST_PROTOCOL), dtype=np.uint8)
    config = to_toml(job.case)

    def fill(f):
        f.attrs.update({"format": FORMAT, "dropsph_version": __version__, "t_s": job.t, "steps": job.steps,
                        "rows": len(job.rows), "snapshots": job.snapshots, "config_sha256": config_hash(config)})
        f.create_dataset("state", data=blob)

    atomic_h5(Path(folder) / CHECKPOINT, fill)


def read_checkpoint(folder: Path) -> "Job":
    """The job saved in ``folder/checkpoint.h5``; :class:`CheckpointError` (one line) if it is not
    a readable dropsph checkpoint of the case in ``folder/config.toml``."""
    path = Path(folder) / CHECKPOINT
    try:
        with h5py.File(path, "r") as f:
            if f.attrs.get("format") != FORMAT or "state" not in f:
                raise CheckpointError(f"{path}: not a dropsph checkpoint")
            digest = f.attrs.get("config_sha256")
            blob = f["state"][()].tobytes()
    except FileNotFoundError:
        raise CheckpointError(f"no checkpoint in {folder}") from None
    except OSError as err:
        raise CheckpointError(f"{path}: not a readable HDF5 file ({str(err).splitlines()[0]})") from None
    try:
        job = pickle.loads(blob)
    except Exception as err:  # noqa: BLE001 - any unpickling error means a damaged checkpoint
        raise CheckpointError(f"{path}: damaged checkpoint state ({type(err).__name__})") from None
    if not isinstance(job, Job):
        raise CheckpointError(f"{path}: not a dropsph checkpoint")
    config = Path(folder) / "config.toml"
    if config.exists() and config_hash(config.read_text()) != digest:
        raise CheckpointError(f"{path}: written for another case than {config}")
    return job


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
        """All snapshots into one ``snapshots.h5`` (``/snapshots/NNNNNN``, as :class:`~dropsph.io.SnapshotWriter`)."""
        def fill(f):
            f.attrs["config"] = config_toml
            f.attrs["dropsph_version"] = __version__
            group = f.create_group("snapshots")
            for p in sorted(self.dir.glob("*.h5")):
                with h5py.File(p, "r") as part:
                    part.copy(part[p.stem], group, name=p.stem)

        atomic_h5(out, fill)


class HistoryLog:
    """``history.csv`` written as the run goes: the header with the first row, then one line per row."""

    def __init__(self, path: Path):
        self.path = Path(path)

    def rewrite(self, rows: list[dict]) -> None:
        from .io import write_history

        tmp = self.path.with_name(f".{self.path.name}.tmp")
        write_history(tmp, rows)
        os.replace(tmp, self.path)

    def add(self, row: dict, previous: list[dict]) -> None:
        """Add ``row`` after the ``previous`` rows (the first row writes the header)."""
        from .io import HISTORY_COLUMNS, _fmt

        if not previous:
            self.rewrite([row])
            return
        cols = HISTORY_COLUMNS + [k for k in previous[0] if k not in HISTORY_COLUMNS]
        line = ",".join(_fmt(row.get(c, float("nan"))) for c in cols) + "\n"
        with open(self.path, "a") as f:
            f.write(line)


# --- jobs ------------------------------------------------------------------------------------
class Job:
    """A resumable run: the stepping ``model`` (with ``t`` and ``steps``), the output times, the
    history rows so far and the snapshot count.  Subclasses say how to step, observe and check."""

    model_kind = ""

    def __init__(self, case: Case):
        from .runner import output_times

        self.case = case
        self.times = output_times(case)
        self.k = 1  # index of the next output time
        self.rows: list[dict] = []
        self.snapshots = 0
        self.done = False
        self.domain = None  # (lo, hi) (dim,) m: particles outside stop the run

    @property
    def t(self) -> float:
        return self.model.t

    @property
    def steps(self) -> int:
        return self.model.steps

    def advance(self, t_out: float) -> tuple[float, float]:
        """One step towards ``t_out`` [s]; returns (step taken, step requested) [s]."""
        raise NotImplementedError

    def observe(self) -> dict:
        raise NotImplementedError

    def fields(self) -> dict:
        raise NotImplementedError

    def stop(self, row: dict) -> bool:
        return False

    def summary(self) -> dict:
        raise NotImplementedError

    def arrays(self) -> dict:
        """Per-particle fields that must stay finite."""
        raise NotImplementedError

    def positions(self):
        return None

    def _step_towards(self, limit: float, t_out: float) -> tuple[float, float]:
        """One step of the stability ``limit`` [s] (or ``numerics.dt_fixed_s``), cut at ``t_out``."""
        wanted = t_out - self.t
        fixed = self.case.numerics.dt_fixed_s
        dt = min(fixed if fixed > 0 else limit, wanted)
        self.model.step(dt)
        return dt, wanted


def _grown_box(x: np.ndarray, factor: float) -> tuple[np.ndarray, np.ndarray]:
    lo, hi = x.min(axis=0), x.max(axis=0)
    pad = factor * np.max(hi - lo)
    return lo - pad, hi + pad


class SphJob(Job):
    """Fixed-particle droplet or basin (:class:`~dropsph.simulation.Simulation`)."""

    model_kind = "sph"

    def __init__(self, case: Case):
        from .scenarios import build_sph

        super().__init__(case)
        self.model = build_sph(case)

    def advance(self, t_out):
        return self._step_towards(self.model.stable_dt(), t_out)

    def observe(self):
        return self.model.observe()

    def fields(self):
        p = self.model.p
        return {"x": p.x, "T": p.T, "m": p.m, "phase": p.phase, "surface_area": self.model.surface()}

    def stop(self, row):
        if not np.any(self.model.p.liquid):
            return True
        r_stop = self.case.run.stop_radius_fraction * self.case.geometry.radius_m
        return self.case.geometry.kind == "droplet" and row["equivalent_radius_m"] < r_stop

    def arrays(self):
        return {"temperature": self.model.p.T, "mass": self.model.p.m}

    def summary(self):
        from .runner import summarise

        sim = self.model
        out = summarise(self.case, self.rows)
        out.update({"steps": sim.steps, "particles": sim.p.n, "particles_represented": sim.p.n * sim.multiplicity})
        return out


class SuspensionJob(Job):
    """2-D suspension droplet with moving particles (:mod:`dropsph.suspension_run`)."""

    model_kind = "sph-suspension"

    def __init__(self, case: Case):
        from .suspension_run import SuspensionObserver, build_suspension

        super().__init__(case)
        self.model = build_suspension(case)
        self.obs = SuspensionObserver(case, self.model)
        self.domain = _grown_box(self.model.p.x, 20.0)  # no walls: only a particle flung far out

    def advance(self, t_out):
        return self._step_towards(min(self.case.numerics.dt_max_s, self.model.stable_dt()), t_out)

    def observe(self):
        return self.obs.observe()

    def fields(self):
        return self.obs.fields()

    def arrays(self):
        s = self.model
        return {"position": s.p.x, "velocity": s.p.v, "mass": s.p.m, "pressure": s.pressure}

    def positions(self):
        return self.model.p.x

    def summary(self):
        from .suspension_run import summarise_suspension

        out = summarise_suspension(self.case, self.rows, self.obs)
        out.update({"steps": self.model.steps, "particles": self.model.p.n})
        return out


class PorousJob(Job):
    """Diffusion-limited drying of the porous layer (:mod:`dropsph.porous`), isothermal at the
    initial temperature; the fixed gas holds ``gas.relative_humidity`` times the saturation pressure."""

    model_kind = "sph-porous-layer"

    def __init__(self, case: Case):
        from .porous import VapourDrying
        from .properties import saturation_pressure_iapws, water_liquid
        from .runner import porous_layer_of

        super().__init__(case)
        po, T = case.porous, case.initial.temperature_K
        self.layer = porous_layer_of(case)
        self.p_inf = case.gas.relative_humidity * float(saturation_pressure_iapws(T))
        self.rho_l = water_liquid(T, case.gas.pressure_Pa).density / po.speedup
        self.model = VapourDrying(self.layer.x, self.layer.phase, self.layer.spacing, T, self.p_inf, self.rho_l,
                                  move_gas=po.move_gas)
        if case.numerics.dt_fixed_s > 0:
            self.model.dt_max = case.numerics.dt_fixed_s
        self.initial_liquid = self.model.phase == Phase.LIQUID
        self.start = self.model.balance()
        self.domain = _grown_box(self.layer.x, 0.1)

    def advance(self, t_out):
        want = t_out - self.model.t
        return self.model.step(want), want

    def observe(self):
        from .porous import porous_row

        return porous_row(self.model, self.layer, self.initial_liquid, self.rho_l, self.start,
                          self.rows[-1] if self.rows else None)

    def fields(self):
        d = self.model
        return {"x": d.x, "phase": d.phase, "vapour_pressure": d.p, "m": d.m}

    def arrays(self):
        return {"vapour pressure": self.model.p, "mass": self.model.m}

    def positions(self):
        return self.model.x if self.model.gas_flow is not None else None  # fixed unless the gas moves

    def summary(self):
        from .porous import summarise_porous

        d, layer = self.model, self.layer
        out = {"case": self.case.name, "model": self.model_kind, **summarise_porous(self.rows), "steps": d.steps,
               "particles": int(len(layer.x)), "liquid_density_kg_m3": self.rho_l, "p_inf_Pa": self.p_inf,
               "p_sat_Pa": d.p_sat, "vapour_diffusivity_m2_s": d.D}
        for name, side in (("large", 0), ("small", 1)):
            out[f"porosity_{name}_pores"] = float(np.mean(layer.phase[layer.side == side] == 0))
        return out


def make_job(case: Case) -> Job | None:
    """The resumable job of ``case``, or None for the 1-D models (one solve, no time loop here)."""
    if case.geometry.kind == "suspension":
        return SuspensionJob(case)
    if case.geometry.kind == "porous-layer":
        return PorousJob(case)
    if case.model == "sph" and case.crust.solid_fraction == 0:
        return SphJob(case)
    return None


# --- the loop --------------------------------------------------------------------------------
def _health(job: Job) -> str | None:
    """What is wrong with the state after a step, or None.  A sum is finite only when every term
    is, so the common case costs one pass per field."""
    arrays = job.arrays()
    with np.errstate(invalid="ignore", over="ignore"):
        finite = [np.isfinite(np.sum(a)) for a in arrays.values()]
    for ok, (name, a) in zip(finite, arrays.items()):
        if ok:
            continue
        a = np.asarray(a)
        bad = ~np.isfinite(a).reshape(a.shape[0], -1).all(axis=1)
        if np.any(bad):
            return f"{name} is not finite at {_particles(bad)}"
    x = job.positions()
    if x is not None and job.domain is not None:
        lo, hi = job.domain
        if np.all(x.min(axis=0) >= lo) and np.all(x.max(axis=0) <= hi):
            return None
        out = np.any((x < lo) | (x > hi), axis=1) & np.all(np.isfinite(x), axis=1)
        if np.any(out):
            return f"{_particles(out)} left the domain [{_vec(lo)}, {_vec(hi)}] m"
    return None


def _particles(mask: np.ndarray) -> str:
    idx = np.flatnonzero(mask)
    shown = ", ".join(str(i) for i in idx[:8]) + (", ..." if idx.size > 8 else "")
    return f"{idx.size} particle{'s' if idx.size != 1 else ''} ({shown})"


def _vec(v) -> str:
    return "(" + ", ".join(f"{c:.3g}" for c in v) + ")"


def _record(job: Job, history: HistoryLog, parts: SnapshotParts, last: bool) -> None:
    row = job.observe()
    history.add(row, job.rows)
    index = len(job.rows)
    stop = index > 0 and job.stop(row)
    if index % job.case.run.snapshot_every == 0 or last or stop:
        parts.write(job.snapshots, job.t, job.fields())
        job.snapshots += 1
    job.rows.append(row)
    if stop:
        job.done = True


def _fail(job: Job, folder: Path, anchor: bytes, t_out: float, message: str):
    """Stop the run: rebuild the last good state (the one before the failing step) by replaying
    the steps from ``anchor``, the job pickled at the start of this output interval (the steps are
    deterministic), write it as the checkpoint and ``failure.txt``, raise :class:`NumericalFailure`."""
    failed = job.steps + 1
    text = f"numerical failure at step {failed} (t = {job.t:.6g} s): {message}"
    good = pickle.loads(anchor)
    while good.steps < failed - 1:
        good.advance(t_out)
    write_checkpoint(folder, good)
    (Path(folder) / FAILURE).write_text(text + "\n")
    err = NumericalFailure(text)
    err.folder = Path(folder)
    raise err


def drive(job: Job, folder: Path, progress=None) -> Job:
    """Step ``job`` to its end in the partial run folder ``folder`` (see the module docstring).
    A fresh job (no rows) records the start first; a loaded one continues where its checkpoint was."""
    folder = Path(folder)
    history, parts = HistoryLog(folder / "history.csv"), SnapshotParts(folder)
    if not job.rows:
        parts.truncate(0)  # a run started again from the beginning
        _record(job, history, parts, last=False)
    else:
        history.rewrite(job.rows)
        parts.truncate(job.snapshots)
    run = job.case.run
    dt_min = job.case.numerics.dt_min_s
    wall_last, sim_last = time.monotonic(), job.t
    while not job.done and job.k < len(job.times):
        t_out = job.times[job.k]
        anchor = pickle.dumps(job, protocol=pickle.HIGHEST_PROTOCOL)
        while job.t < t_out - 1e-12 * max(1.0, t_out):
            t0, steps = job.t, job.steps
            try:
                taken, wanted = job.advance(t_out)
            except (RuntimeError, FloatingPointError, ZeroDivisionError, ValueError) as err:
                job.model.t, job.model.steps = t0, steps  # the message names the step that failed
                _fail(job, folder, anchor, t_out, str(err))
            problem = _health(job)
            if problem is None and not taken >= dt_min and taken < wanted * (1 - 1e-9):
                problem = f"time step collapsed to {taken:.3g} s (numerics.dt_min_s = {dt_min:.3g} s)"
            if problem is not None:
                job.model.steps = steps
                job.model.t = t0
                _fail(job, folder, anchor, t_out, problem)
            if progress is not None:
                progress.update(job.t - t0)
            now = time.monotonic()
            if now - wall_last >= run.checkpoint_wall_s or (
                    run.checkpoint_interval_s > 0 and job.t - sim_last >= run.checkpoint_interval_s * (1 - 1e-9)):
                write_checkpoint(folder, job)
                wall_last, sim_last = now, job.t
        _record(job, history, parts, last=job.k == len(job.times) - 1)
        job.k += 1
    job.done = True
    return job
