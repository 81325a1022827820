"""``dropsph validate suspension``: the paper's claims on Figures 2 and 3 as significant differences
between ensembles.

Each of the four suspension cases and a solids-free control droplet (``suspension-large-strong``
with ``geometry.solids = false``: same radius, liquid and drying) runs as an ensemble of
``members`` members (:mod:`dropsph.ensemble`) whose initial lattice is jittered by
:data:`JITTER_SPACINGS` spacings (``random.jitter_spacings``; member ``k`` seed ``k``), all on one
Dask cluster.  A claim "a > b" holds when Welch's 95 % interval of ``mean(a) - mean(b)`` lies
wholly above zero (:func:`dropsph.statistics.welch`); a claim at a stage of the liquid fraction
uses each member's first output row at or below it, and fails, with that reason, if a member never
got there.  The claims, all distinct (none implied by another):

- large and small solids: strong liquid-solid attraction keeps more solid clusters at the end
  (weak attraction agglomerates them);
- large solids: strong attraction gives the denser product (lower final porosity), weak attraction
  the larger pores (mean pore size);
- each suspension: the drying rate falls once solids cover the surface: its normalised drying rate
  at liquid fraction :data:`FALLING_STAGE` is below the solids-free droplet's at the same stage;
- small solids, weak attraction: a partial crust (surface solid fraction at liquid fraction
  :data:`CRUST_STAGE` above the strong case's).

Robustness: every member of every ensemble, and ``suspension-small-weak`` on its lattice with
``solids.contact_angle_deg`` changed by 0.1 % (:data:`PERTURBED`), finishes its 2 s without a numerical
failure or a condensed particle leaving the droplet.
"""

from __future__ import annotations

import math
from pathlib import Path

from .calibrate import pair_tension
from .config import overrides_of, resolve
from .ensemble import member_cases, prepare, run_ensembles, stage_rows
from .run_folder import write_json
from .scenarios import builtin_case, case_toml, with_overrides
from .scenarios.suspension_capillarity import capillarity_summary
from .statistics import describe, excludes_zero, welch

SUSPENSION = ("suspension-large-strong", "suspension-large-weak", "suspension-small-strong", "suspension-small-weak")
CONTROL = ("suspension-control", "suspension-large-strong", ('name="suspension-control"', "geometry.solids=false"))
PERTURBED = ("suspension-small-weak", "solids.contact_angle_deg", 85.7 * 1.001)  # a 0.1 % change of one input
JITTER_SPACINGS = 0.05
FALLING_STAGE = 0.4  # every run reaches it within its 2 s (the four end at 28-37 % of their liquid)
CRUST_STAGE = 0.5


def _values(ensemble: dict, key: str, stage: float | None) -> tuple[list[float], str | None]:
    """Each finished member's ``key``: its summary value (``stage`` None) or its history value at
    the first row at or below liquid fraction ``stage``; a reason when a member never got there."""
    if stage is None:
        return [float(s[key]) for s in ensemble["summaries"]], None
    values, short = [], []
    for k, rows in enumerate(ensemble["histories"]):
        row = stage_rows(rows, (stage,))[stage]
        if row is None:
            short.append(f"member {k} (lowest {min(r['liquid_mass_fraction'] for r in rows):.3g})")
        else:
            values.append(float(row[key]))
    reason = f"{ensemble['case']}: {', '.join(short)} never reached liquid fraction {stage:g}" if short else None
    return values, reason


def claim(name: str, a: dict, b: dict, key: str, relation: str, stage: float | None = None) -> dict:
    """The claim ``key(a) relation key(b)`` between ensembles ``a`` and ``b`` (records of
    :func:`dropsph.ensemble.collect`): both means with their 95 % intervals, the difference with
    Welch's interval and ``passed`` when that interval excludes zero in the claimed direction."""
    va, ra = _values(a, key, stage)
    vb, rb = _values(b, key, stage)
    da, db = describe(va), describe(vb)
    w = welch(va, vb)
    reasons = [r for r in (ra, rb) if r]
    if not reasons and (da["n"] < 2 or db["n"] < 2):
        reasons.append(f"fewer than two finished members ({a['case']}: {da['n']}, {b['case']}: {db['n']})")
    significant = not reasons and excludes_zero(w["ci95"], relation)
    out = {"name": name, "key": key, "stage": stage, "relation": relation, "a": a["case"], "b": b["case"],
           "measured": da["mean"], "against": db["mean"], "ci95_a": da["ci95"], "ci95_b": db["ci95"], "n_a": da["n"],
           "n_b": db["n"], "difference": w["difference"], "difference_ci95": w["ci95"], "passed": bool(significant)}
    if reasons:
        out["reason"] = "; ".join(reasons)
    elif not significant:
        out["reason"] = "not significant: the interval of the difference includes zero or has the other sign"
    return out


def suspension_claims(ensembles: dict) -> list[dict]:
    """The paper's claims (module docstring) on the ensembles ``ensembles[label]`` of the four
    cases and :data:`CONTROL`."""
    ls, lw, ss, sw = (ensembles[c] for c in SUSPENSION)
    control = ensembles[CONTROL[0]]
    checks = [claim(f"{size} solids: strong attraction keeps more clusters (weak agglomerates; count at the end)",
                    strong, weak, "solid_cluster_count", ">") for size, strong, weak in (("large", ls, lw), ("small", ss, sw))]
    checks.append(claim("large solids: strong attraction gives the denser product (final porosity)", ls, lw, "porosity", "<"))
    checks.append(claim("large solids: weak attraction gives the larger pores (final mean pore size)", lw, ls,
                        "mean_pore_size_m", ">"))
    for case in SUSPENSION:
        checks.append(claim(f"{case}: the drying rate falls below the solids-free droplet's (normalised rate, "
                            f"liquid at {FALLING_STAGE:g})", ensembles[case], control, "normalised_drying_rate", "<",
                            FALLING_STAGE))
    checks.append(claim(f"small solids, weak attraction: a partial crust (surface solid fraction, liquid at {CRUST_STAGE:g})",
                        sw, ss, "surface_solid_fraction", ">", CRUST_STAGE))
    return checks


def robustness_check(name: str, summary: dict | None, t_end: float, failure: str | None = None) -> dict:
    """A run finished its ``run.t_end_s`` without a numerical failure and no condensed particle ever
    left the droplet (``detached_particles_max`` 0); ``failure``: the message of a run that stopped."""
    label = f"{name}: finishes without a numerical failure or a detached particle (most detached)"
    if failure is not None:
        return {"name": label, "measured": None, "relation": "==", "against": 0, "passed": False, "reason": failure}
    detached = int(summary["detached_particles_max"])
    finished = float(summary["t_end_s"]) >= t_end * (1.0 - 1e-9)
    check = {"name": label, "measured": detached, "relation": "==", "against": 0, "t_end_s": float(summary["t_end_s"]),
             "passed": bool(finished and detached == 0)}
    if not finished:
        check["reason"] = f"stopped at t = {summary['t_end_s']:g} s of {t_end:g} s"
    return check


def ensemble_robustness(label: str, ensemble: dict, t_end: float) -> dict:
    """Every member of ``ensemble`` finished its ``t_end`` with no detached particle: the worst
    member's :func:`robustness_check`, the members that failed named."""
    checks = [robustness_check(label, s, t_end) for s in ensemble["summaries"]]
    checks += [robustness_check(label, None, t_end, f"member {f['member']}: {f['error']}") for f in ensemble["failed"]]
    bad = [c for c in checks if not c["passed"]]
    worst = max((c["measured"] for c in checks if c["measured"] is not None), default=None)
    name = f"{label}: all {ensemble['members']} members finish without a numerical failure or a detached particle (most detached)"
    out = {"name": name, "measured": worst, "relation": "==", "against": 0, "passed": not bad}
    if bad:
        out["reason"] = "; ".join(c.get("reason", f"{c['measured']} detached") for c in bad)[:500]
    return out


def check_line(c: dict) -> str:
    """One line of a suspension check: PASS/FAIL, name, the means (or the measured number), the
    interval of the difference where there is one, and the reason of a failure."""
    head = f"{'PASS' if c['passed'] else 'FAIL'}  {c['name']:75s}"
    if c.get("measured") is None or (isinstance(c["measured"], float) and math.isnan(c["measured"])):
        return f"{head} {c.get('reason', 'not measured')}"
    text = f"{head} {c['measured']:.4g} {c['relation']} {c['against']:.4g}"
    if "difference_ci95" in c:
        lo, hi = c["difference_ci95"]
        text += f"  (difference {c['difference']:.3g}, 95 % CI [{lo:.3g}, {hi:.3g}], n = {c['n_a']}/{c['n_b']})"
    return f"{text}  ({c['reason']})" if c.get("reason") else text


def validate_suspension(out: str | Path, members: int = 8, workers: int = 2, scheduler: str | None = None,
                        progress: bool = False, overrides=(), log=print) -> dict:
    """Run the ensembles and the perturbed run, check the claims and the robustness (module
    docstring); write ``validation.json`` (removed at the start, written when every run has
    ended), ``suspension.png`` (the Figure 2/3 rows of member 0 of each case) and
    ``suspension-drying.png`` (the ensembles' mean curves with their bands) into ``out``."""
    from .plotting import ensemble_figure, suspension_snapshots_figure
    from .scenarios import case_data

    flat = overrides_of([f"random.jitter_spacings={JITTER_SPACINGS!r}", *overrides])
    specs = {label: (base, {**flat, **overrides_of(extra)}) for label, base, extra in [(c, c, ()) for c in SUSPENSION] + [CONTROL]}
    name, key, value = PERTURBED
    perturbed = builtin_case(name, [*overrides, f"{key}={value!r}"])
    built = {label: member_cases(base, members, sets) for label, (base, sets) in specs.items()}  # all valid first
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "validation.json").unlink(missing_ok=True)
    plans = {label: (base, *prepare(base, cases, out / label)) for label, (base, cases) in built.items()}
    ensembles, (last,) = run_ensembles(plans, [(perturbed, out / f"{name}-perturbed")], scheduler, workers, log)
    t_end = perturbed.run.t_end_s
    robustness = [ensemble_robustness(label, ensembles[label], plans[label][0].run.t_end_s) for label in plans]
    robustness.append(robustness_check(f"{name}-perturbed (lattice, {key} = {value:g})", last["summary"] or None, t_end,
                                       None if last["status"] == "ok" else last["error"]))
    snapshots = {c: plans[c][2][0][1] / "snapshots.h5" for c in SUSPENSION}
    if all(p.exists() for p in snapshots.values()):
        suspension_snapshots_figure(snapshots, out / "suspension.png")
    ensemble_figure(ensembles, out / "suspension-drying.png")
    checks = suspension_claims(ensembles) + robustness
    record = {"checks": checks, "passed": all(c["passed"] for c in checks), "members": members,
              "jitter_spacings": flat["random.jitter_spacings"], "figure": str(out / "suspension.png"),
              "drying_figure": str(out / "suspension-drying.png"),
              "ensembles": {label: {"summary": e["summary"], "finished": e["finished"], "record": str(plans[label][1] /
                                                                                                       "ensemble.json")}
                            for label, e in ensembles.items()},
              "cases": {label: case_data(plans[label][0]) for label in plans}}
    write_json(out / "validation.json", record)
    return record


REGIME_CASES = ("suspension-large-strong", "suspension-large-weak")
# (pair strength s [m s^-2], scaled drying [spacings per second]): the paper's pair force at the
# paper's drying rate, a half and a quarter of it; the drying time grows as 1/rate, the capillary
# time stays, so their ratio falls 1 : 1/2 : 1/4 (each run dries for 2 s x 5 / rate)
REGIMES = ((1.0, 5.0), (1.0, 2.5), (1.0, 1.25))


def regime_claims(strong: dict, weak: dict, label: str) -> list[dict]:
    """The large-solid claims (:func:`suspension_claims`) between the ensembles ``strong`` and
    ``weak`` of one regime, named with ``label``."""
    return [claim(f"{label}: strong attraction keeps more clusters (count, at the end)", strong, weak,
                  "solid_cluster_count", ">"),
            claim(f"{label}: strong attraction gives the denser product (final porosity)", strong, weak, "porosity", "<"),
            claim(f"{label}: weak attraction gives the larger pores (final mean pore size)", weak, strong,
                  "mean_pore_size_m", ">")]


def regime_cases(case: str, regime: tuple[float, float], overrides: dict):
    """The overrides (dotted keys) of ``case`` (with ``overrides``) in ``regime`` = (pair strength
    s [m s^-2], drying rate [spacings per second]): ``liquid.surface_tension_N_m`` (the tension of
    ``s``, :func:`~dropsph.calibrate.pair_tension`) and ``drying.layers_per_s`` set, and the run's end and output interval stretched by the case's
    rate over the regime's, so that every regime dries the same amount of liquid through the same
    number of output rows."""
    s, layers = regime
    base = with_overrides(resolve(case), overrides)
    stretch = base.drying.layers_per_s / float(layers)
    g = base.geometry
    sigma = pair_tension(float(s), g.spacing_m, base.flow.density_kg_m3, base.numerics.cutoff_spacings, g.dim)
    sets = {**overrides, "liquid.surface_tension_N_m": sigma * base.flow.liquid_liquid, "drying.layers_per_s": float(layers)}
    if stretch != 1.0:
        sets["run.t_end_s"] = base.run.t_end_s * stretch
        sets["run.output_interval_s"] = base.run.output_interval_s * stretch
    return sets


def validate_regime(out: str | Path, members: int = 8, workers: int = 2, scheduler: str | None = None, overrides=(),
                    regimes=REGIMES, reuse: str | Path | None = None, log=print) -> dict:
    """The strong/weak comparison of the large solids at several ratios of the capillary time to
    the drying time.  Each regime is (pair strength ``s``, drying rate
    ``drying.layers_per_s``) (:func:`regime_cases`): a slower drying at the paper's pair force
    lowers the ratio as 1/rate; a larger strength (all the phase factors scale with it, so the
    wetting stays and the surface tension grows with it) lowers it as s^-1/2.  Each case is an
    ensemble as in :func:`validate_suspension`.  Writes ``validation.json`` into ``out``: per regime
    the strength, the rate, the run's end, the ratio (``capillary_over_drying_time`` and water's,
    of the case) and the three claims with their intervals; ``checks`` holds only the robustness
    of every member (the claims are what the study reports, held or not), ``passed`` whether they
    all finished.  ``reuse``: a :func:`validate_suspension` folder whose members of a case are
    taken where its case (and so every member) is the same: its finished members are not run
    again and its files are left as they are (this study's ensemble files are written in ``out``)."""
    flat = overrides_of([f"random.jitter_spacings={JITTER_SPACINGS!r}", *overrides])
    regimes = [(float(s), float(layers)) for s, layers in regimes]
    specs = {(r, c): (c, regime_cases(c, r, flat)) for r in regimes for c in REGIME_CASES}
    built = {key: member_cases(base, members, sets) for key, (base, sets) in specs.items()}  # all valid first
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "validation.json").unlink(missing_ok=True)
    plans = {}
    for ((s, layers), c), (case, cases) in built.items():
        folder, runs = prepare(case, cases, out / f"s-{s:g}_layers-{layers:g}" / c)
        other = Path(reuse) / c if reuse is not None else None
        if other is not None and (other / "case.toml").is_file() and (other / "case.toml").read_text() == case_toml(case):
            # the same members: run (or skip) them in the suspension validation's folders; the
            # ensemble's own files stay here
            runs = [(m, other / "members" / Path(f).name) for m, f in runs]
        plans[((s, layers), c)] = (case, folder, runs)
    ensembles, _ = run_ensembles(plans, [], scheduler, workers, log)
    results, robustness = [], []
    for r in regimes:
        s, layers = r
        strong, weak = (ensembles[(r, c)] for c in REGIME_CASES)
        case = plans[(r, REGIME_CASES[0])][0]
        numbers = capillarity_summary(case)  # the case's, whether or not its members finish
        ratio, water = numbers["capillary_over_drying_time"], numbers["water_capillary_over_drying_time"]
        label = f"capillary/drying time {ratio:.3g} ({layers:g} layers/s, s = {s:g} m/s^2)"
        results.append({"cohesion_m_s2": s, "layers_per_s": layers, "t_end_s": case.run.t_end_s,
                        "capillary_over_drying_time": ratio, "water_capillary_over_drying_time": water,
                        "claims": regime_claims(strong, weak, label)})
        for c in REGIME_CASES:
            robustness.append(ensemble_robustness(f"{c} at {layers:g} layers/s, s = {s:g} m/s^2", ensembles[(r, c)],
                                                  plans[(r, c)][0].run.t_end_s))
    record = {"regimes": results, "checks": robustness, "passed": all(c["passed"] for c in robustness),
              "members": members, "jitter_spacings": flat["random.jitter_spacings"]}
    write_json(out / "validation.json", record)
    return record


SUSPENSION3D = ("suspension3d-small-strong", "suspension3d-small-weak")
CONTROL3D = ("suspension3d-control", "suspension3d-small-strong", ('name="suspension3d-control"', "geometry.solids=false"))


def suspension3d_claims(ensembles: dict) -> list[dict]:
    """The small-solid claims of :func:`suspension_claims` between the 3-D ensembles (the large
    solids need a sphere of 14 spacings or more, about 11,500 particles)."""
    strong, weak = (ensembles[c] for c in SUSPENSION3D)
    control = ensembles[CONTROL3D[0]]
    out = [claim("3-D small solids: strong attraction keeps more clusters (weak agglomerates; count at the end)",
                 strong, weak, "solid_cluster_count", ">")]
    out += [claim(f"{case}: the drying rate falls below the solids-free sphere's (normalised rate, liquid at "
                  f"{FALLING_STAGE:g})", ensembles[case], control, "normalised_drying_rate", "<", FALLING_STAGE)
            for case in SUSPENSION3D]
    out.append(claim(f"3-D small solids, weak attraction: a partial crust (surface solid fraction, liquid at {CRUST_STAGE:g})",
                     weak, strong, "surface_solid_fraction", ">", CRUST_STAGE))
    return out


def validate_suspension3d(out: str | Path, members: int = 4, workers: int = 2, scheduler: str | None = None, overrides=(),
                          log=print) -> dict:
    """The 2-D claims that the small-solid cases decide, checked in 3-D: ensembles of the two 3-D
    cases and a solids-free sphere (:data:`CONTROL3D`), jittered as in :func:`validate_suspension`.
    Writes ``validation.json`` into ``out``: the ``claims`` (held or not: what the study reports),
    ``checks`` the robustness of every member, ``passed`` whether they all finished."""
    flat = overrides_of([f"random.jitter_spacings={JITTER_SPACINGS!r}", *overrides])
    specs = {label: (base, {**flat, **overrides_of(extra)}) for label, base, extra in [(c, c, ()) for c in SUSPENSION3D] + [CONTROL3D]}
    built = {label: member_cases(base, members, sets) for label, (base, sets) in specs.items()}  # all valid first
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "validation.json").unlink(missing_ok=True)
    plans = {label: (base, *prepare(base, cases, out / label)) for label, (base, cases) in built.items()}
    ensembles, _ = run_ensembles(plans, [], scheduler, workers, log)
    robustness = [ensemble_robustness(label, ensembles[label], plans[label][0].run.t_end_s) for label in plans]
    record = {"claims": suspension3d_claims(ensembles), "checks": robustness, "passed": all(c["passed"] for c in robustness),
              "members": members, "jitter_spacings": flat["random.jitter_spacings"],
              "ensembles": {label: {"summary": e["summary"], "finished": e["finished"]} for label, e in ensembles.items()}}
    write_json(out / "validation.json", record)
    return record
