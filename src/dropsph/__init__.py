"""dropsph: single-droplet drying with Smoothed Particle Hydrodynamics.

Implements Säckel, Keller & Nieken, *Modelling of Single Droplet Drying and Morphology
Evolution using Meshfree Simulation Methods*; equation numbers in docstrings refer to it.
The public API: build :class:`Particles` from numpy arrays, choose :class:`Models`, run a
:class:`Simulation`; or run a case as the command line does with :func:`run` (a built-in name,
a case file or a :class:`Case`, with overrides; bad input raises :class:`CaseError` naming the key).
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("dropsph")
except PackageNotFoundError:  # running from a source tree
    __version__ = "0.1.0"

from . import lattice  # noqa: E402
from .config import Case, CaseError  # noqa: E402
from .neighbours import Boundaries  # noqa: E402
from .particles import Particles, Phase  # noqa: E402
from .physics.transfer import GasState, TransferLaw  # noqa: E402
from .physics.vapour_pressure import IAPWS, Antoine, Raoult  # noqa: E402
from .properties import water_liquid  # noqa: E402
from .reference1d import Reference1D, quasi_steady  # noqa: E402
from .runner import load_case, resume_case, run, run_case  # noqa: E402
from .simulation import Models, Simulation  # noqa: E402

__all__ = ["Antoine", "Boundaries", "Case", "CaseError", "GasState", "IAPWS", "Models", "Particles", "Phase", "Raoult",
           "Reference1D", "Simulation", "TransferLaw", "lattice", "load_case", "quasi_steady", "resume_case", "run",
           "run_case", "water_liquid", "__version__"]
