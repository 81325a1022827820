"""dropsph: single-droplet drying with Smoothed Particle Hydrodynamics.

Implements Säckel, Keller & Nieken, *Modelling of Single Droplet Drying and Morphology
Evolution using Meshfree Simulation Methods*; equation numbers in docstrings refer to it.
The public API: build :class:`Particles` from numpy arrays, choose :class:`Models`, run a
:class:`Simulation` (the fixed-particle model); or run a case as the command line does with
:func:`run` (a built-in name, a case file or a :class:`Case`, with overrides; bad input raises
:class:`CaseError` naming the key).
"""

from . import lattice
from .config import Case, CaseError
from .fixed_particles import Models, Simulation
from .neighbours import Boundaries
from .particles import Particles, Phase
from .physics.transfer import GasState, TransferLaw
from .physics.vapour_pressure import IAPWS, Antoine, Raoult
from .properties import water_liquid
from .reference1d import Reference1D, quasi_steady
from .runner import resume_case, run, run_case
from .scenarios import load_case
from .version import __version__

__all__ = ["Antoine", "Boundaries", "Case", "CaseError", "GasState", "IAPWS", "Models", "Particles", "Phase", "Raoult",
           "Reference1D", "Simulation", "TransferLaw", "lattice", "load_case", "quasi_steady", "resume_case", "run",
           "run_case", "water_liquid", "__version__"]
