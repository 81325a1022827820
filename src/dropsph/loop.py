"""The one time loop of every time-stepped run, with its step policy and health checks.

A :class:`Job` holds a model (anything with ``t``, ``steps``, ``stable_dt()`` and ``step(dt)``,
optionally ``event_dt()``), its output times, its :class:`StepPolicy` and the history rows so
far; a recorder keeps what the loop reports: :class:`~dropsph.run_folder.RunFolder` (history,
snapshots and checkpoints on disk) or :class:`MemoryRecorder` (rows in memory; the API and the
calibrations).  :func:`drive` steps a job to its end::

    if the job is fresh: record(t = 0)
    for each output time t_out after the job's time:
        anchor = the job, pickled in memory       (only when the recorder keeps checkpoints)
        while t < t_out:
            dt = policy.step(model, t_out)        advance: the fixed step, or
                                                  min(dt_max, stable_dt, event_dt); the time
                                                  to t_out split into equal steps within it
            health check: finite fields, particles inside the domain, the solves converged,
                          the limit >= dt_min unless t_out imposed it
                on failure: replay from the anchor to the step before, checkpoint it, raise
            job.after_step()
            if a checkpoint is due: checkpoint
        record(t_out): a history row; a snapshot every n rows, at the end and when job.stop(row)
        if job.stop(row): end

Every step repeats the same operations on the same numbers, so a run resumed from a checkpoint
ends in the same state as one never interrupted (bit for bit; tested by killing runs), and the
failure replay rebuilds the last good state without a copy per step.
"""

from __future__ import annotations

import pickle
import signal
import threading
from dataclasses import dataclass

import numpy as np
from numba import njit

from .failures import Interrupted, NumericalFailure  # noqa: F401 - raised here, named by the runner and the CLI


class _Signals:
    """While a run that keeps checkpoints is driven in the main thread, SIGTERM and SIGINT only
    set ``caught``; the loop then checkpoints the last completed step and stops."""

    def __init__(self, active: bool):
        self.active = active and threading.current_thread() is threading.main_thread()
        self.caught = None
        self.old = {}

    def __enter__(self):
        if self.active:
            for sig in (signal.SIGTERM, signal.SIGINT):
                self.old[sig] = signal.signal(sig, self._catch)
        return self

    def _catch(self, signum, frame):
        self.caught = signal.Signals(signum).name

    def __exit__(self, *exc):
        for sig, handler in self.old.items():
            signal.signal(sig, handler)


def output_times(t_end: float, interval: float) -> np.ndarray:
    """``0, interval, 2 interval, ...`` up to ``t_end`` [s], which is always the last."""
    n = int(np.floor(t_end / interval + 1e-9))
    t = np.arange(n + 1) * interval
    return t if np.isclose(t[-1], t_end) else np.append(t, t_end)


@dataclass(frozen=True)
class StepPolicy:
    """How long each step is [s]: ``dt_fixed`` in place of the model's stability limit when > 0,
    else ``min(dt_max, model.stable_dt())``, and never past the model's next discrete event
    (``model.event_dt()``, where it has one: a particle that empties).  That is the step's limit.
    The time to the output time is split into the fewest equal steps within the limit, so no
    step is a sliver left over before an output time (a step far shorter than its neighbours
    lets a step-size-dependent term, such as the projection's density source, kick the
    particles): while the limit holds, every step is more than half of it (or the whole time to
    the output, where that is shorter).  A limit below ``dt_min`` that the output time did not
    impose is a collapsed step."""

    dt_max: float = np.inf
    dt_fixed: float = 0.0
    dt_min: float = 0.0

    @classmethod
    def of(cls, numerics) -> "StepPolicy":
        """The policy of a case's ``[numerics]`` section."""
        return cls(dt_max=numerics.dt_max_s, dt_fixed=numerics.dt_fixed_s, dt_min=numerics.dt_min_s)

    def step(self, model, t_out: float) -> tuple[float, float]:
        """One step of ``model`` towards ``t_out``; returns (step taken, the step's limit) [s]."""
        wanted = t_out - model.t
        limit = self.dt_fixed if self.dt_fixed > 0 else min(self.dt_max, model.stable_dt())
        event = getattr(model, "event_dt", None)
        if event is not None:
            limit = min(limit, event())
        dt = wanted / max(1.0, np.ceil(wanted / limit * (1.0 - 1e-9))) if limit > 0 else 0.0
        model.step(dt)
        return dt, limit


class Job:
    """A resumable run of ``model``: its output ``times`` [s], step ``policy``, the history rows
    so far and the snapshot count.  Scenario jobs say what a row holds (:meth:`observe`), what a
    snapshot holds (:meth:`fields`), when to stop and what must stay finite; ``domain`` (lo, hi)
    m: particles outside it stop the run; ``snapshot_every`` rows a snapshot is kept."""

    def __init__(self, model, times, policy: StepPolicy, domain=None, snapshot_every: int = 1):
        self.model = model
        self.times = np.asarray(times, float)
        self.policy = policy
        self.domain = domain
        self.snapshot_every = snapshot_every
        self.k = 1  # index of the next output time
        self.rows: list[dict] = []
        self.snapshots = 0
        self.done = False

    @property
    def t(self) -> float:
        return self.model.t

    @property
    def steps(self) -> int:
        return self.model.steps

    def advance(self, t_out: float) -> tuple[float, float]:
        """One step towards ``t_out`` [s]; returns (step taken, the step's limit) [s]."""
        return self.policy.step(self.model, t_out)

    def after_step(self) -> None:
        """Called after every accepted step (samplers of the calibrations)."""

    def observe(self) -> dict:
        return {"t_s": self.t}

    def fields(self) -> dict:
        return {}

    def stop(self, row: dict) -> bool:
        return False

    def summary(self) -> dict:
        return {}

    def arrays(self) -> dict:
        """Per-particle fields that must stay finite."""
        return {}

    def positions(self):
        return None


class MemoryRecorder:
    """Keeps nothing but the job's rows (which the job holds): no files, snapshots or checkpoints.
    A recorder offers ``keeps_checkpoints``, ``keeps_snapshots``, ``start(job)``, ``row(row,
    previous)``, ``snapshot(index, t, fields)``, ``checkpoint_due(t)``, ``checkpoint(job)`` and
    ``failed(good_job, text)`` (:class:`~dropsph.run_folder.RunFolder` writes them to a folder)."""

    keeps_checkpoints = False
    keeps_snapshots = False

    def start(self, job) -> None:
        pass

    def row(self, row, previous) -> None:
        pass

    def snapshot(self, index, t, fields) -> None:
        pass

    def checkpoint_due(self, t) -> bool:
        return False

    def checkpoint(self, job) -> None:
        pass

    def failed(self, good_job, text):
        return None


@njit(cache=True)
def _all_finite(a) -> bool:
    for v in a:
        if not np.isfinite(v):
            return False
    return True


def health(job: Job) -> str | None:
    """What is wrong with the state after a step, or None (one pass per field when all is well)."""
    for name, a in job.arrays().items():
        a = np.asarray(a, dtype=float)
        if not _all_finite(a.reshape(-1)):
            bad = ~np.isfinite(a).reshape(a.shape[0], -1).all(axis=1)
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


def grown_box(x: np.ndarray, factor: float) -> tuple[np.ndarray, np.ndarray]:
    """The bounding box of ``x`` grown on every side by ``factor`` times its largest edge [m]."""
    lo, hi = x.min(axis=0), x.max(axis=0)
    pad = factor * np.max(hi - lo)
    return lo - pad, hi + pad


def _record(job: Job, recorder) -> None:
    row = job.observe()
    recorder.row(row, job.rows)
    index = len(job.rows)
    last = job.k >= len(job.times) - 1 and index > 0
    stop = index > 0 and job.stop(row)
    if recorder.keeps_snapshots and (index % job.snapshot_every == 0 or last or stop):
        recorder.snapshot(job.snapshots, job.t, job.fields())
        job.snapshots += 1
    job.rows.append(row)
    if stop:
        job.done = True


def _fail(job: Job, recorder, anchor: bytes | None, t_out: float, message: str):
    """Stop the run: rebuild the last good state (the one before the failing step) by replaying
    the steps from ``anchor``, the job pickled at the start of this output interval (the steps are
    deterministic), hand it to the recorder, raise :class:`NumericalFailure`."""
    failed = job.steps + 1
    text = f"numerical failure at step {failed} (t = {job.t:.6g} s): {message}"
    folder = None
    if anchor is not None:
        good = pickle.loads(anchor)
        while good.steps < failed - 1:
            good.advance(t_out)
        folder = recorder.failed(good, text)
    err = NumericalFailure(text)
    err.folder = folder
    raise err


def drive(job: Job, recorder=None, progress=None) -> Job:
    """Step ``job`` to its end (see the module docstring), reporting to ``recorder`` (default: a
    :class:`MemoryRecorder`); ``progress.update(dt)`` after each step.  A fresh job (no rows)
    records the start first; a loaded one continues where its checkpoint was.  With a recorder
    that keeps checkpoints, SIGTERM and SIGINT stop the run after the step under way: its state
    is checkpointed and :class:`Interrupted` raised (``--resume`` continues bit for bit)."""
    recorder = MemoryRecorder() if recorder is None else recorder
    with _Signals(recorder.keeps_checkpoints) as signals:
        _drive(job, recorder, progress, signals)
    return job


def _drive(job: Job, recorder, progress, signals: _Signals) -> None:
    recorder.start(job)
    if not job.rows:
        _record(job, recorder)
    dt_min = job.policy.dt_min
    model = job.model
    while not job.done and job.k < len(job.times):
        t_out = float(job.times[job.k])
        t_stop = t_out - 1e-12 * max(1.0, t_out)
        anchor = pickle.dumps(job, protocol=pickle.HIGHEST_PROTOCOL) if recorder.keeps_checkpoints else None
        while model.t < t_stop:
            t0, steps = model.t, model.steps
            try:
                _, limit = job.advance(t_out)
            except (RuntimeError, FloatingPointError, ZeroDivisionError, ValueError) as err:
                model.t, model.steps = t0, steps  # the message names the step that failed
                _fail(job, recorder, anchor, t_out, str(err))
            problem = health(job)
            if problem is None and not limit >= dt_min and limit < (t_out - t0) * (1 - 1e-9):
                problem = f"time step collapsed to {limit:.3g} s (numerics.dt_min_s = {dt_min:.3g} s)"
            if problem is not None:
                model.t, model.steps = t0, steps
                _fail(job, recorder, anchor, t_out, problem)
            job.after_step()
            if progress is not None:
                progress.update(model.t - t0)
            if signals.caught is not None:
                recorder.checkpoint(job)
                raise Interrupted(f"stopped by {signals.caught} after step {model.steps} (t = {model.t:.6g} s)")
            if recorder.checkpoint_due(model.t):
                recorder.checkpoint(job)
        _record(job, recorder)
        job.k += 1
    job.done = True


class ObservedJob(Job):
    """A model stepped in memory with its own ``observe()`` as the history row (the API's runs)."""

    def observe(self) -> dict:
        return self.model.observe()


def integrate(model, t_end: float, every: float | None = None, policy: StepPolicy = StepPolicy()) -> list[dict]:
    """Step ``model`` from its time to ``t_end`` [s] through :func:`drive`; returns its
    ``observe()`` rows at the start and every ``every`` [s] after it (only the end when None)."""
    span = t_end - model.t
    every = span if every is None else every
    if not every > 0 or not span > 0:
        raise ValueError(f"output interval and time to run must be > 0 s, got {every} and {span}")
    job = ObservedJob(model, model.t + output_times(span, min(every, span)), policy)
    return drive(job).rows
