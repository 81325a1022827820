"""Builder for the paper's 2-D suspension droplet (Figures 2 and 3), for the flow solver.

A disc of liquid particles on a square lattice (spacing ``l0``) with solid discs of a given
diameter placed on a coarser lattice inside it; each solid disc is one rigid body of the same
density as the liquid.  Cohesion (eq 22) with ``s = s_factor * l0`` per s^2 and the phase-pair
factors; drying with the paper's scaling (five layers per second on a flat surface).
"""

from __future__ import annotations

import numpy as np

from .flow import FlowModels, FlowSolver
from .lattice import ball
from .particles import Particles, Phase
from .physics.evaporation import ScaledEvaporation, scaled_flux
from .physics.pairwise import strength_table


def suspension_droplet(radius_spacings: float = 20.0, spacing: float = 0.25e-3, solid_diameter_spacings: float = 4.0,
                       solid_pitch_spacings: float = 7.0, liquid_solid: float = 1.2, s_factor: float = 50.0,
                       density: float = 998.0, viscosity: float = 1e-3, drying: bool = True) -> FlowSolver:
    """A ready-to-run :class:`~dropsph.flow.FlowSolver` of a 2-D suspension droplet.

    Lengths in spacings except ``spacing`` [m]; ``solid_pitch_spacings`` is the distance between
    solid centres (sets the solid fraction); ``liquid_solid`` the liquid-solid cohesion factor
    (1 for liquid-liquid and solid-solid); ``s_factor`` [1/s^2] so that ``s = s_factor * l0``.
    """
    x = ball(radius_spacings * spacing, spacing, 2)
    body = np.full(len(x), -1, dtype=np.int64)
    pitch = solid_pitch_spacings * spacing
    r_solid = 0.5 * solid_diameter_spacings * spacing
    n = int(radius_spacings // solid_pitch_spacings) + 1
    centres = [(i * pitch, j * pitch) for i in range(-n, n + 1) for j in range(-n, n + 1)]
    centres = [c for c in centres if np.hypot(*c) + r_solid < (radius_spacings - 2.0) * spacing]
    for b, c in enumerate(centres):
        inside = (np.linalg.norm(x - np.asarray(c) - 0.5 * spacing, axis=1) < r_solid) & (body < 0)
        body[inside] = b
    phase = np.where(body >= 0, Phase.SOLID, Phase.LIQUID).astype(np.int8)
    p = Particles.from_arrays(x, phase, spacing, 300.0, density, body=body)
    models = FlowModels(density=density, viscosity=viscosity,
                        cohesion=strength_table(s_factor * spacing, liquid_solid=liquid_solid),
                        evaporation=ScaledEvaporation(flux=scaled_flux(spacing, density)) if drying else None)
    return FlowSolver(p, models)
