"""Ensembles: the same experiment run ``N`` times with different seeds, ``dropsph ensemble CASE
--members N``.

Member ``k`` is the case with ``random.seed`` = the case's seed + ``k``; what the seed changes
is the case's random inputs (:meth:`~dropsph.scenarios.base.Scenario.random_inputs`: for a
suspension the random solid placement and the jitter of the initial lattice), so a case without
any is refused.  The members run as the runs of a sweep do (:func:`dropsph.sweep.run_cases`: one
Dask task each, on a LocalCluster of ``--workers`` processes or the scheduler at ``--scheduler``;
a finished member with the same case is skipped, a broken one continues from its checkpoint, a
lost worker's member runs again).  The folder ``OUT`` (default ``ensembles/<case name>``) holds:

- ``case.toml``: the case of member 0 without its seed's offset (an existing folder of another
  case is refused); ``members/NNN``: each member's run folder;
- ``ensemble.csv``: one row per member (``member``, ``seed``, ``status``, ``error``, then the
  scalar outputs of its ``summary.json``);
- ``ensemble.json``: ``summary`` (every scalar output: :func:`dropsph.statistics.describe`, i.e.
  ``n``, ``mean``, ``std``, ``sem``, ``ci95``), ``stages`` (every history column at the first
  output row at or below each liquid mass fraction of :data:`STAGES`, over the members that
  reached it: ``reached``), ``history`` (mean and 95 % interval of the drawn columns at every
  output time) and ``failed`` (members that stopped, with their errors);
- ``ensemble.png``: the mean curves of the history with their 95 % bands.
"""

from __future__ import annotations

import math
from pathlib import Path

from .config import CaseError, resolve
from .run_folder import read_history_rows, write_json, write_table
from .scenarios import case_data, case_toml, scenario_of, with_overrides
from .statistics import describe

STAGES = (0.9, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3, 0.2, 0.1)  # liquid mass fractions of the stage statistics
DRAWN = ("liquid_mass_fraction", "normalised_drying_rate", "surface_solid_fraction", "solid_cluster_count", "porosity",
         "mean_pore_size_m")
MAX_MEMBERS = 1000


def member_cases(spec: str, members: int, overrides: dict | None = None):
    """The validated base case (``spec`` with ``overrides``) and its ``members`` member cases;
    :class:`CaseError` for fewer than two members, a case without random inputs, or seeds past
    the generator's range."""
    if isinstance(members, bool) or not isinstance(members, int) or not 2 <= members <= MAX_MEMBERS:
        raise CaseError(f"--members: an ensemble needs 2 to {MAX_MEMBERS} members (an interval needs two), got {members}")
    data = resolve(spec)
    base = with_overrides(data, overrides or {})
    random = scenario_of(base).random_inputs(base)
    if not random:
        sc = scenario_of(base)
        how = ("set random.jitter_spacings > 0 or random.solid_placement = \"random\"" if "random" in sc.sections()
               else f"a '{sc.kind}' case has none")
        raise CaseError(f"{base.name}: no random inputs, so every member would be the same run ({how})")
    seed = base.random.seed
    if seed + members - 1 > 2**63 - 1:
        raise CaseError(f"random.seed: {seed} + {members - 1} members exceeds 2**63 - 1")
    cases = [with_overrides(data, {**(overrides or {}), "random.seed": seed + k}) for k in range(members)]
    return base, cases


def ensemble_folder(base, out: str | Path | None) -> Path:
    """``out``, or ``ensembles/<case name>``; refuses an unusable path or parent
    (:func:`~dropsph.runner.check_writable`), a file and a non-empty folder that is not an
    ensemble of this case."""
    from .runner import check_writable

    folder = check_writable(out if out else Path("ensembles") / base.name, "ensemble folder")
    if folder.exists() and not folder.is_dir():
        raise CaseError(f"--out {folder}: is a file, not an ensemble folder")
    if folder.is_dir() and any(folder.iterdir()):
        marker = folder / "case.toml"
        if not marker.is_file():
            raise CaseError(f"--out {folder}: a folder that is not an ensemble's (no case.toml); choose another")
        if marker.read_text() != case_toml(base):
            raise CaseError(f"--out {folder}: holds an ensemble of another case (its case.toml differs); choose another")
    return folder


def stage_rows(rows: list[dict], stages=STAGES) -> dict[float, dict | None]:
    """The first history row at or below each liquid mass fraction of ``stages`` (None if the run
    never got there)."""
    out = {}
    for s in stages:
        out[s] = next((r for r in rows if r.get("liquid_mass_fraction", math.inf) <= s), None)
    return out


def _numbers(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if isinstance(v, (int, float)) and not isinstance(v, bool)}


def statistics(summaries: list[dict], histories: list[list[dict]], stages=STAGES, drawn=DRAWN) -> dict:
    """``summary``, ``stages`` and ``history`` of ``ensemble.json`` (module docstring) from the
    finished members' summaries and history rows."""
    keys = list(dict.fromkeys(k for s in summaries for k in _numbers(s)))
    out = {"summary": {k: describe([_numbers(s).get(k) for s in summaries]) for k in keys}}
    at = [stage_rows(rows, stages) for rows in histories]
    columns = list(dict.fromkeys(k for rows in histories for r in rows[:1] for k in r))
    out["stages"] = {}
    for s in stages:
        reached = [a[s] for a in at if a[s] is not None]
        out["stages"][f"{s:g}"] = {"reached": len(reached),
                                   "values": {k: describe([r.get(k) for r in reached]) for k in columns}}
    n = min((len(rows) for rows in histories), default=0)
    longest = max(histories, key=len, default=[])
    history = {"t_s": [r["t_s"] for r in longest]}
    for k in (c for c in drawn if c in columns):
        cols = [describe([rows[i][k] for rows in histories if i < len(rows)]) for i in range(len(longest))]
        history[k] = {"mean": [c["mean"] for c in cols], "ci95_low": [c["ci95"][0] for c in cols],
                      "ci95_high": [c["ci95"][1] for c in cols], "n": [c["n"] for c in cols]}
    out["history"] = history
    out["common_rows"] = n
    return out


def prepare(base, cases: list, out: str | Path | None = None):
    """The folder and the ``(case, member folder)`` of every member of the ensemble of ``base``
    and its member ``cases`` (:func:`member_cases`): folders made, ``case.toml`` written."""
    folder = ensemble_folder(base, out)
    (folder / "members").mkdir(parents=True, exist_ok=True)
    (folder / "case.toml").write_text(case_toml(base))
    return folder, [(case, folder / "members" / f"{k:03d}") for k, case in enumerate(cases)]


def run_ensembles(plans: dict, extra: list, scheduler: str | None, workers: int, log=print) -> tuple[dict, list]:
    """Every member of every ensemble of ``plans[key] = (base, folder, runs)`` and the ``extra``
    ``(case, folder)`` runs on one Dask cluster; returns the :func:`collect` record of each
    ensemble by key and the results of the extra runs."""
    from .sweep import run_cases

    tasks = [run for _, _, runs in plans.values() for run in runs] + list(extra)
    results = run_cases(tasks, scheduler, workers, log, label="run")
    ensembles, start = {}, 0
    for key, (base, folder, runs) in plans.items():
        ensembles[key] = collect(base, folder, runs, {k: results[start + k] for k in range(len(runs))})
        start += len(runs)
    return ensembles, [results[start + k] for k in range(len(extra))]


def collect(base, folder: Path, runs: list, results: dict) -> dict:
    """Write ``ensemble.csv``, ``ensemble.png`` and (last, atomically) ``ensemble.json`` of the
    finished ``runs`` (``results[k]`` of :func:`dropsph.sweep.run_cases`); returns the record,
    with each finished member's history rows under ``histories`` (not written)."""
    from .plotting import ensemble_figure

    rows, summaries, histories, failed = [], [], [], []
    for k, (case, path) in enumerate(runs):
        r = results[k]
        row = {"member": f"{k:03d}", "seed": case.random.seed, "status": r["status"], "error": r["error"]}
        rows.append({**row, **{key: v for key, v in _numbers(r["summary"]).items() if key not in row}})
        if r["status"] == "ok":
            summaries.append(r["summary"])
            histories.append(read_history_rows(Path(path) / "history.csv"))
        else:
            failed.append({"member": f"{k:03d}", "seed": case.random.seed, "error": r["error"]})
    write_table(folder / "ensemble.csv", rows)
    record = {"case": base.name, "members": len(runs), "finished": len(summaries),
              "seeds": [c.random.seed for c, _ in runs], "random_inputs": scenario_of(base).random_inputs(base),
              "case_data": case_data(base), **statistics(summaries, histories), "failed": failed,
              "figure": str(folder / "ensemble.png")}
    ensemble_figure({base.name: record}, folder / "ensemble.png")
    write_json(folder / "ensemble.json", record)
    return {**record, "summaries": summaries, "histories": histories}


def run_ensemble(spec: str, members: int, out: str | Path | None = None, overrides: dict | None = None,
                 scheduler: str | None = None, workers: int = 2, log=print) -> dict:
    """Run the ensemble of ``members`` members of the case ``spec`` (built-in name or case file,
    with dotted-key ``overrides``) into ``out``; returns the ``ensemble.json`` record (with the
    members' ``summaries`` and ``histories``)."""
    from .sweep import run_cases

    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise CaseError(f"--workers: must be >= 1, got {workers}")
    base, cases = member_cases(spec, members, overrides)
    folder, runs = prepare(base, cases, out)
    return collect(base, folder, runs, run_cases(runs, scheduler, workers, log, label="member"))
