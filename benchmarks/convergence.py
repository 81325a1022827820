"""Measured convergence orders: SPH heat conduction (eq 11) against the erf solution of a slab,
in 1-D and in a periodic 3-D column, with and without the lattice renormalisation.

    python benchmarks/convergence.py        # one JSON line per series
"""

from __future__ import annotations

import json

import numpy as np
from scipy.special import erf

from dropsph import Boundaries, Models, Particles, Phase, Simulation, lattice, water_liquid

LIQ = water_liquid(320.0)
KAPPA = LIQ.conductivity / (LIQ.density * LIQ.heat_capacity)  # m^2/s
T0, T1, LENGTH = 5.0, 15.0, 16e-3  # s, s, m


def exact(z, t):
    return 300.0 + 10.0 * erf(z / (2.0 * np.sqrt(KAPPA * t)))


def slab_error(dim: int, spacing: float, renormalise: bool) -> float:
    if dim == 1:
        x = (np.arange(-LENGTH / 2, LENGTH / 2, spacing) + 0.5 * spacing)[:, None]
        bnd = Boundaries()
    else:
        w = 4 * spacing
        x = lattice.box([0, 0, -LENGTH / 2], [w, w, LENGTH / 2], spacing)
        bnd = Boundaries(periodic=((0, 0.0, w), (1, 0.0, w)))
    p = Particles.from_arrays(x, Phase.LIQUID, spacing, exact(x[:, -1], T0), LIQ.density)
    sim = Simulation(p, Models(liquid=LIQ, scheme="explicit", renormalise=renormalise), bnd, geometry="basin")
    sim.t = T0
    sim.run(T1)
    inner = np.abs(x[:, -1]) < LENGTH / 4
    return float(np.sqrt(np.mean((sim.p.T[inner] - exact(x[inner, -1], T1)) ** 2)))


def main() -> None:
    spacings = [1e-4, 7e-5, 5e-5]
    for dim in (1, 3):
        for renormalise in (True, False):
            errors = [slab_error(dim, s, renormalise) for s in spacings]
            order = float(np.polyfit(np.log(spacings), np.log(errors), 1)[0])
            print(json.dumps({"benchmark": "erf_slab_conduction", "dim": dim, "renormalise": renormalise,
                              "spacings_m": spacings, "rms_error_K": errors, "order": order}), flush=True)


if __name__ == "__main__":
    main()
