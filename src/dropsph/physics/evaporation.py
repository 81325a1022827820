"""Free-surface evaporation of moving liquid particles through CSF surface weights (paper eq 15).

With the gas omitted, each liquid particle loses ``dm_i/dt = -A_i m''`` with its surface area
``A_i = V_i s_i`` (:func:`~dropsph.physics.surface.surface_areas`, colour 1 on liquid and solid
particles, so liquid shielded by solids does not evaporate).  ``m''`` [kg m^-2 s^-1] comes from
the surface law of eq 15 or, as in the paper's suspension runs, from the drying-rate scaling
"five layers of liquid particles would evaporate on a flat surface within a second":
``m'' = layers * l0 * rho / period``.  A liquid particle whose mass reaches zero is removed; the
mass it lost is booked as evaporated (liquid lost = mass evaporated, to round-off).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..neighbours import PairList
from ..particles import Phase
from .surface import surface_areas


def scaled_flux(spacing: float, density: float, layers: float = 5.0, period: float = 1.0) -> float:
    """Evaporation flux [kg m^-2 s^-1] that removes ``layers`` particle layers of a flat surface in
    ``period`` [s] (the paper's drying-rate scaling); ``density`` kg m^-3, ``spacing`` m."""
    return layers * spacing * density / period


@dataclass
class ScaledEvaporation:
    """Constant flux ``m''`` [kg m^-2 s^-1] on every liquid surface (isothermal, scaled drying)."""

    flux: float
    cutoff_spacings: float = 3.1
    evaporated: float = 0.0  # kg (per unit depth in 2-D)

    initial_mass: np.ndarray | None = None

    def areas(self, particles, pairs: PairList) -> np.ndarray:
        """Surface area of each liquid particle [m^(dim-1)] from the condensed colour.

        A particle counts with its initial volume until it is empty (the flow keeps that volume,
        :mod:`dropsph.isph`), so the area is the outline of the particle set.  Unlike fixed
        particles (:meth:`dropsph.fixed_particles.Simulation.surface`) the surface is not moved in by
        the missing depth of partly evaporated particles: the outer layer of a moving droplet
        empties unevenly, and counting the exposed particles beneath as well doubled the drying
        rate of a suspension droplet."""
        p = particles
        if self.initial_mass is None:
            self.initial_mass = p.m.copy()
        vol0 = self.initial_mass / p.rho
        area, _ = surface_areas(p.x, vol0, p.condensed & (p.m > 0), pairs, p.spacing, self.cutoff_spacings)
        return np.where(p.liquid, area, 0.0)

    def loss(self, particles, pairs: PairList, dt: float) -> np.ndarray:
        """Mass [kg] each liquid particle loses in a step of ``dt`` [s], ``dt A_i m''`` (N,)."""
        return dt * self.areas(particles, pairs) * self.flux


def remove_mass(particles, loss: np.ndarray) -> float:
    """Take ``loss`` [kg] (N,) from the particles' masses: a liquid particle whose mass reaches zero
    is removed (phase REMOVED, mass 0) and only the mass it had is booked.  Returns the mass
    evaporated [kg], so that the liquid lost equals the mass evaporated to round-off.  The one
    mass update of the fixed-particle model and the moving particles."""
    p = particles
    m_new = p.m - loss
    gone = p.liquid & (m_new <= 0.0)
    m_new = np.where(gone, 0.0, m_new)
    evaporated = float(np.sum(p.m - m_new))
    p.m = m_new
    p.phase = np.where(gone, np.int8(Phase.REMOVED), p.phase).astype(np.int8)
    return evaporated
