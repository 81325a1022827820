"""Benchmark: the cost of one incompressible step against the number of particles, by phase.

2-D: the suspension droplet of ``suspension-large-strong`` (solid discs of 4 spacings on a pitch
of 7, pair force, scaled drying) with its radius set for about 1k, 4k, 16k, 64k and 256k
particles; ``--continuum``: the droplet of ``docs/examples/suspension-large-weak-continuum.toml``
(the continuum surface force and contact-line model, solids of 8 spacings on a pitch of 14 at
0.125 mm) with its radius set for the size, whose PPE has renormalised free-surface rows and is
solved directly up to 30k unknowns.  3-D (``--dim 3``): the 3-D suspension droplet of ``suspension3d-small-strong``
(solid balls of 2 spacings on a pitch of 4) of about 10k, 30k and 100k particles; ``--ball``: a
liquid ball instead, started with a random velocity field so that its pressure solve has a
right-hand side (the table's earlier 3-D rows).  Each size runs in a fresh interpreter (its own peak
memory) for ``--warm`` steps that are not timed (compilation) and ``--steps`` that are (each with its
``stable_dt``); one JSON line per size: ``particles``, ``bodies``, ``s_per_step``,
``dt_s`` (the median step), ``wall_s_per_simulated_s`` (seconds per step over it),
``us_per_particle_step`` by phase (``neighbours``: the pair lists (Verlet list); ``forces``: viscosity, body
force and pair forces; ``ppe_assembly``: the exact operator ``V D G``; ``ppe_solve`` (with the
matrix-free solve, in 3-D, its products with the operator); ``rigid``:
the rigid-body projection, motion and contacts; ``rest``: everything else), the solver's
``method`` (the path of :class:`~dropsph.physics.projection.PressureSolver` the solves took),
its ``tol`` and ``iterations`` (median over the timed steps; 0 for the direct solve) and
``peak_rss_MB``.

    python benchmarks/scaling.py [--dim 2|3] [--ball] [--continuum] [--method auto|direct|amg|sgs|matrix-free]
                                 [--sizes 1000,4000,16000] [--steps 3] [--warm 1]

The default sizes stop at 64k (a 2-D step there takes about 1.8 s); pass
``--sizes 1000,4000,16000,64000,256000`` for the whole table (the 256k size needs about 3.2 GB).
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import statistics
import subprocess
import sys
import time

SPACING = 0.25e-3  # m, the suspension cases' spacing (the 3-D ball's)


def _timed(owner, name, bucket, spent):
    original = getattr(owner, name)

    def wrapper(*args, **kwargs):
        t0 = time.perf_counter()
        try:
            return original(*args, **kwargs)
        finally:
            spent[bucket] += time.perf_counter() - t0

    setattr(owner, name, wrapper)


CONTINUUM_EXAMPLE = "docs/examples/suspension-large-weak-continuum.toml"


def _solver(dim: int, particles: int, ball_only: bool = False, continuum: bool = False):
    import numpy as np

    if continuum:
        from pathlib import Path

        from dropsph.scenarios import load_case
        from dropsph.scenarios.suspension import build_suspension

        example = Path(__file__).resolve().parents[1] / CONTINUUM_EXAMPLE
        spacing = load_case(example).geometry.spacing_m
        radius = math.sqrt(particles / math.pi) * spacing
        return build_suspension(load_case(example, {"geometry.radius_m": radius}))
    if dim == 2:
        from dropsph.scenarios import builtin_case
        from dropsph.scenarios.suspension import suspension_droplet

        # the case's settings at any radius (the case file itself allows up to 100 spacings)
        case = builtin_case("suspension-large-strong")
        g, f = case.geometry, case.flow
        return suspension_droplet(
            radius_spacings=math.sqrt(particles / math.pi), spacing=g.spacing_m,
            solid_diameter_spacings=g.solid_diameter_spacings, solid_pitch_spacings=g.solid_pitch_spacings,
            cohesion=f.cohesion_m_s2, liquid_solid=f.liquid_solid, solid_solid=f.solid_solid, liquid_liquid=f.liquid_liquid,
            density=f.density_kg_m3, viscosity=f.viscosity_Pa_s, layers_per_s=case.drying.layers_per_s,
            shifting=f.shifting, relax=f.relax, cutoff_spacings=case.numerics.cutoff_spacings)
    if not ball_only:
        from dropsph.scenarios import builtin_case
        from dropsph.scenarios.suspension import build_suspension

        radius = (3.0 * particles / (4.0 * math.pi)) ** (1.0 / 3.0) * SPACING
        return build_suspension(builtin_case("suspension3d-small-strong", [f"geometry.radius_m={radius!r}"]))
    from dropsph.lattice import ball
    from dropsph.scenarios.capillary_drop import liquid_drop

    radius = (3.0 * particles / (4.0 * math.pi)) ** (1.0 / 3.0) * SPACING
    solver = liquid_drop(ball(radius, SPACING, 3), sigma=0.0, viscosity=1e-3, spacing=SPACING)
    solver.p.v = np.random.default_rng(1).normal(scale=1e-3, size=solver.p.v.shape)
    return solver


def measure(dim: int, particles: int, steps: int, warm: int, ball_only: bool = False, method: str = "auto",
            continuum: bool = False) -> dict:
    """One size in this interpreter (see the module docstring); ``method`` of the pressure solver."""
    from dropsph import isph, verlet
    from dropsph.physics import projection, rigid

    solver = _solver(dim, particles, ball_only, continuum)
    solver.models.solver.method = method
    dt_max = 5e-3
    for _ in range(warm):
        solver.step(min(dt_max, solver.stable_dt()))
    spent = dict.fromkeys(("neighbours", "forces", "ppe_assembly", "ppe_solve", "rigid"), 0.0)
    _timed(verlet.VerletList, "pairs", "neighbours", spent)
    _timed(isph.FlowSolver, "accelerations", "forces", spent)
    _timed(isph, "exact_projection_operator", "ppe_assembly", spent)
    _timed(projection.PressureSolver, "solve", "ppe_solve", spent)
    _timed(projection.PressureSolver, "solve_operator", "ppe_solve", spent)  # the matrix-free path (3-D)
    for name in ("rigid_velocities", "advance", "resolve_contacts"):
        _timed(rigid.RigidBodies, name, "rigid", spent)
    iterations, used, dts = [], set(), []
    total = 0.0
    for _ in range(steps):
        t0 = time.perf_counter()  # a step with its time-step limit (whose forces and search count)
        dts.append(min(dt_max, solver.stable_dt()))
        solver.step(dts[-1])
        total += time.perf_counter() - t0
        iterations.append(solver.models.solver.iterations)
        used.add(solver.models.solver.used)
    n = solver.p.n
    scale = 1e6 / (n * steps)
    out = {k: v * scale for k, v in spent.items()}
    out["rest"] = (total - sum(spent.values())) * scale
    case = ("liquid ball" if dim == 3 and ball_only else "continuum suspension droplet" if continuum
            else "suspension droplet")
    return {"benchmark": "scaling", "dim": dim, "case": case,
            "particles": n, "bodies": 0 if solver.bodies is None else solver.bodies.count,
            "steps": steps, "s_per_step": total / steps, "dt_s": statistics.median(dts),
            "wall_s_per_simulated_s": total / steps / statistics.median(dts), "us_per_particle_step": out,
            "method": "+".join(sorted(used)), "tol": solver.models.tol, "iterations": statistics.median(iterations),
            "peak_rss_MB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--dim", type=int, choices=(2, 3), default=2)
    ap.add_argument("--sizes", default=None, help="comma-separated particle counts")
    ap.add_argument("--steps", type=int, default=3)
    ap.add_argument("--warm", type=int, default=1)
    ap.add_argument("--ball", action="store_true", help="3-D: a liquid ball instead of the suspension droplet")
    ap.add_argument("--continuum", action="store_true",
                    help="2-D: the continuum example droplet (surface force and contact angles) instead")
    ap.add_argument("--method", default="auto", choices=("auto", "direct", "amg", "sgs", "matrix-free"),
                    help="the pressure solver's path (default: its automatic choice)")
    ap.add_argument("--one", type=int, default=None, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.continuum and args.dim != 2:
        ap.error("--continuum: the continuum surface force with solids is 2-D only")
    if args.one is not None:
        print(json.dumps(measure(args.dim, args.one, args.steps, args.warm, args.ball, args.method, args.continuum)),
              flush=True)
        return
    sizes = args.sizes or ("1000,4000,16000,64000" if args.dim == 2 else "10000,30000")
    for size in (int(s) for s in sizes.split(",")):
        cmd = [sys.executable, __file__, "--dim", str(args.dim), "--one", str(size), "--steps", str(args.steps),
               "--warm", str(args.warm), "--method", args.method] + (["--ball"] if args.ball else []) \
            + (["--continuum"] if args.continuum else [])
        done = subprocess.run(cmd, capture_output=True, text=True)
        if done.returncode != 0:
            print(json.dumps({"benchmark": "scaling", "dim": args.dim, "particles_asked": size,
                              "error": (done.stderr.strip().splitlines() or ["failed"])[-1]}), flush=True)
            continue
        print(done.stdout.strip(), flush=True)


if __name__ == "__main__":
    main()
