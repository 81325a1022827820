"""Builder for the paper's 2-D suspension droplet (Figures 2 and 3), for the flow solver.

A disc of liquid particles on a square lattice (spacing ``l0``) with solid discs of a given
diameter placed on a coarser square lattice (pitch) inside it; each solid disc is one rigid
body of the same density as the liquid.  Cohesion and wetting by the pair force of eq 22 with
strength ``s`` [m s^-2] and the phase-pair factors; drying with the paper's scaling (``layers``
particle layers per second from a flat surface).
"""

from __future__ import annotations

import numpy as np

from .flow import FlowModels, FlowSolver
from .lattice import ball
from .particles import Particles, Phase
from .physics.evaporation import ScaledEvaporation, scaled_flux
from .physics.pairwise import strength_table


def suspension_particles(radius_spacings: float = 20.0, spacing: float = 0.25e-3, solid_diameter_spacings: float = 4.0,
                         solid_pitch_spacings: float = 7.0, density: float = 998.0) -> Particles:
    """Liquid disc of ``radius_spacings`` with solid discs (rigid bodies, ``body`` index) on a
    square lattice of ``solid_pitch_spacings``, all at least two spacings inside the surface."""
    x = ball(radius_spacings * spacing, spacing, 2)
    body = np.full(len(x), -1, dtype=np.int64)
    pitch = solid_pitch_spacings * spacing
    r_solid = 0.5 * solid_diameter_spacings * spacing
    n = int(radius_spacings // solid_pitch_spacings) + 1
    centres = [(i * pitch, j * pitch) for i in range(-n, n + 1) for j in range(-n, n + 1)]
    centres = [c for c in centres if np.hypot(*c) + r_solid < (radius_spacings - 2.0) * spacing]
    # odd diameters centre the disc on a particle, even ones between four particles
    shift = 0.0 if int(round(solid_diameter_spacings)) % 2 else 0.5 * spacing
    b = 0
    for c in centres:
        inside = (np.linalg.norm(x - np.asarray(c) - shift, axis=1) < r_solid + 1e-9 * spacing) & (body < 0)
        if np.any(inside):
            body[inside] = b
            b += 1
    phase = np.where(body >= 0, Phase.SOLID, Phase.LIQUID).astype(np.int8)
    return Particles.from_arrays(x, phase, spacing, 300.0, density, body=body)


def suspension_droplet(radius_spacings: float = 20.0, spacing: float = 0.25e-3, solid_diameter_spacings: float = 4.0,
                       solid_pitch_spacings: float = 7.0, cohesion: float = 1.0, liquid_solid: float = 1.2,
                       solid_solid: float = 1.0, liquid_liquid: float = 1.0, density: float = 998.0,
                       viscosity: float = 1e-3, layers_per_s: float = 5.0, shifting: float = 0.0,
                       relax: float = 0.0) -> FlowSolver:
    """A ready-to-run :class:`~dropsph.flow.FlowSolver` of a 2-D suspension droplet.

    Lengths in spacings except ``spacing`` [m]; ``cohesion`` is ``s`` [m s^-2]; ``liquid_solid``,
    ``solid_solid``, ``liquid_liquid`` its phase-pair factors; ``density`` kg m^-3, ``viscosity``
    Pa s; ``layers_per_s`` the drying-rate scaling (0: no drying)."""
    p = suspension_particles(radius_spacings, spacing, solid_diameter_spacings, solid_pitch_spacings, density)
    evaporation = ScaledEvaporation(flux=scaled_flux(spacing, density, layers=layers_per_s)) if layers_per_s > 0 else None
    models = FlowModels(density=density, viscosity=viscosity, shifting=shifting, relax=relax,
                        cohesion=strength_table(cohesion, liquid_liquid=liquid_liquid, solid_solid=solid_solid,
                                                liquid_solid=liquid_solid),
                        evaporation=evaporation)
    return FlowSolver(p, models)
