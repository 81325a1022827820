"""Run a case and write its run folder: ``run_case`` is what ``dropsph run`` calls and
``resume_case`` what ``dropsph run --resume`` calls.

The case's scenario (:mod:`dropsph.scenarios`) builds a job that the loop (:mod:`dropsph.loop`)
steps, or solves a 1-D model at once; :mod:`dropsph.run_folder` writes the files.  A run works in
``OUT.partial`` with checkpoints and becomes ``OUT`` when it has finished.  The same files come
out of every kind: ``config.toml``, ``history.csv``, ``snapshots.h5`` with ``snapshots.xdmf``
beside it (ParaView; particle runs), ``summary.json`` and ``history.png`` (the two-period crust
model, lumped in temperature, writes no ``snapshots.h5``).
"""

from __future__ import annotations

import json
import os
import shutil
import time
from dataclasses import dataclass
from pathlib import Path

from .checkpoint import CHECKPOINT
from .config import Case, CaseError
from .folder_lock import FolderLock
from .loop import Interrupted, Job, drive
from .run_folder import PARTS, RunFolder, partial_folder, read_checkpoint, read_history_rows, replace_folder
from .scenarios import case_data, case_toml, load_case, read_case_file, scenario_of, with_overrides


@dataclass
class RunResult:
    """What a run produced: the folder, its history rows and its summary."""

    folder: Path
    history: list[dict]
    summary: dict


def _progress(total: float, enabled: bool):
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="s", desc="simulated", bar_format="{l_bar}{bar}| {n:.3g}/{total:.3g} s [{elapsed}<{remaining}]")


def run(spec: str | Path | Case, out: str | Path | None = None, overrides: dict | None = None,
        progress: bool = False, figures: bool = True, force: bool = False) -> RunResult:
    """Run a built-in case, a case file or a :class:`~dropsph.config.Case` (with ``overrides``)
    into ``out`` (default ``runs/<name>-<model>``), as ``dropsph run`` does; ``force`` replaces a
    finished run or starts a broken one again (see :func:`run_case`).  A given Case is validated
    again as a whole (a section changed on its own is checked alone; the checks across sections
    run here)."""
    if isinstance(spec, Case):
        case = with_overrides(case_data(spec), overrides or {})
    else:
        case = load_case(spec, overrides)
    out = Path(out) if out is not None else Path("runs") / f"{case.name}-{case.model}"
    return run_case(case, out, progress=progress, figures=figures, force=force)


def is_run_folder(path: Path) -> bool:
    """A folder that dropsph wrote (it has a ``config.toml`` or a ``summary.json``)."""
    return path.is_dir() and ((path / "config.toml").is_file() or (path / "summary.json").is_file())


def check_writable(out: str | Path, what: str = "run folder") -> Path:
    """``out`` as a path that names a folder of its own (not ``.``, ``..`` or ``/``, no NUL) whose
    nearest existing parent is a folder this process may write in; one-line CaseError otherwise."""
    text = str(out)
    if "\0" in text or not text.strip():
        raise CaseError(f"--out: not a usable path ({text!r})")
    out = Path(out)
    if out.name in ("", ".", "..") or out.resolve() == Path(out.resolve().anchor):
        raise CaseError(f"--out {text}: name the {what} itself (e.g. runs/my-run), not {text}")
    parent = out.resolve().parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise CaseError(f"--out {text}: {parent} is not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise CaseError(f"--out {text}: cannot write in {parent}")
    return out


def check_out(out: str | Path, force: bool = False, locked: bool = False) -> Path:
    """The run folder ``out``, checked before anything is written: a name of its own (not ``.``,
    ``..`` or ``/``), not a file, not a folder dropsph did not write, a parent that is a folder
    this process may write in, no other process writing it (unless this one holds its lock,
    ``locked``), and a finished or broken run there only with ``force``.
    :class:`~dropsph.config.CaseError` with one line otherwise."""
    text = str(out)
    out = check_writable(out)
    work = partial_folder(out)
    for path in (out, work):
        if path.exists() and not path.is_dir():
            raise CaseError(f"--out {text}: {path} is a file; a run writes a folder (nothing was changed)")
    if out.exists() and not is_run_folder(out) and any(out.iterdir()):
        raise CaseError(f"--out {text}: exists and is not a dropsph run folder (nothing was changed)")
    lock = FolderLock(out)
    holder = None if locked else lock.holder()
    if holder is not None:
        raise lock.busy(holder)
    if not force:
        if is_run_folder(out):
            raise CaseError(f"--out {text}: is a finished run; give --force to replace it")
        if work.exists():
            raise CaseError(f"--out {text}: {work} holds a broken run; continue it with --resume {text}, "
                            f"or give --force to start again")
    return out


def _folder(case: Case, work: Path, create: bool) -> RunFolder:
    kind = RunFolder.create if create else RunFolder
    return kind(work, case_toml(case), wall_s=case.run.checkpoint_wall_s, interval_s=case.run.checkpoint_interval_s)


def run_case(case: Case, out: str | Path, progress: bool = False, figures: bool = True,
             force: bool = False) -> RunResult:
    """Run ``case`` and write its run folder ``out``.

    The run works in ``OUT.partial`` (checkpoints, history and snapshots as it goes; see
    :mod:`dropsph.run_folder`) and becomes ``out`` when it has finished, so ``out`` is always a
    complete result.  ``out`` must not exist, or be an empty folder; ``force`` lets the run
    replace a finished run there (when the new one has finished) or start a broken one again;
    anything else is refused (:func:`check_out`).  One process at a time writes a folder
    (:class:`~dropsph.folder_lock.FolderLock`).  A killed run can be continued with
    :func:`resume_case`; a numerical failure raises :class:`~dropsph.loop.NumericalFailure` and
    leaves the partial folder with the last good state."""
    out = check_out(out, force)
    start = time.perf_counter()
    out.resolve().parent.mkdir(parents=True, exist_ok=True)
    with FolderLock(out):
        check_out(out, force, locked=True)  # what is there, now that no other run can start on it
        folder = _folder(case, partial_folder(out), create=True)
        return _complete(case, scenario_of(case).job(case), folder, out, start, progress, figures)


def resume_case(folder: str | Path, progress: bool = False, figures: bool = True) -> RunResult:
    """Continue the run of ``folder`` (``OUT`` or ``OUT.partial``) from its last checkpoint, or
    from the start where it wrote none (the 1-D models are one solve and always start again).
    The resumed run ends in the same state as one never interrupted (see :mod:`dropsph.loop`).
    :class:`~dropsph.config.CaseError` when there is nothing to resume."""
    folder = Path(folder)
    work = folder if folder.name.endswith(".partial") else partial_folder(folder)
    out = work.with_name(work.name.removesuffix(".partial"))
    if not work.is_dir():
        if (out / "summary.json").exists():
            raise CaseError(f"{out} is a finished run; nothing to resume")
        raise CaseError(f"nothing to resume: no run folder {work}")
    config = work / "config.toml"
    if not config.exists():
        raise CaseError(f"{work}: not a run folder (no config.toml)")
    with FolderLock(out):
        return _resume(work, out, read_case_file(config), progress, figures)


def _resume(work: Path, out: Path, case: Case, progress: bool, figures: bool) -> RunResult:
    if not (work / CHECKPOINT).exists() and (work / "summary.json").exists():
        # killed after every file was written, before the rename: finish that
        shutil.rmtree(work / PARTS, ignore_errors=True)
        replace_folder(work, out)
        rows = read_history_rows(out / "history.csv")
        return RunResult(folder=out, history=rows, summary=json.loads((out / "summary.json").read_text()))
    start = time.perf_counter()
    job = read_checkpoint(work, Job) if (work / CHECKPOINT).exists() else scenario_of(case).job(case)
    return _complete(case, job, _folder(case, work, create=False), out, start, progress, figures)


def _complete(case: Case, job, folder: RunFolder, out: Path, start: float, progress: bool, figures: bool) -> RunResult:
    """Step ``job`` to its end (None: solve the 1-D model), then write the results and rename."""
    sc = scenario_of(case)
    if job is not None:
        bar = _progress(case.run.t_end_s, progress)
        if bar is not None:
            bar.update(job.t)
        try:
            drive(job, folder, bar)
        except Interrupted as err:
            err.folder = out
            raise
        finally:
            if bar is not None:
                bar.close()
        rows, summary = job.rows, job.summary()
    else:
        solved = sc.solve(case)
        folder.start_solved()
        for k, (t, fields) in enumerate(solved.snapshots):
            folder.snapshot(k, t, fields)
        rows, summary = solved.rows, solved.summary
    summary["wall_s"] = time.perf_counter() - start
    draw = (lambda work: sc.figures(case, rows, work)) if figures else None
    folder.finish(out, rows, summary, draw)
    return RunResult(folder=out, history=rows, summary=summary)
