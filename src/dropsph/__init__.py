"""dropsph: single-droplet drying with Smoothed Particle Hydrodynamics.

Implements Säckel, Keller & Nieken, *Modelling of Single Droplet Drying and Morphology
Evolution using Meshfree Simulation Methods*; equation numbers in docstrings refer to it.
The public API: build :class:`Particles` from numpy arrays, choose :class:`Models`, run a
:class:`Simulation`; or run a validated :class:`~dropsph.config.Case` with :func:`run_case`.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("dropsph")
except PackageNotFoundError:  # running from a source tree
    __version__ = "0.1.0"

from . import lattice  # noqa: E402
from .neighbours import Boundaries  # noqa: E402
from .particles import Particles, Phase  # noqa: E402
from .physics.transfer import GasState, TransferLaw  # noqa: E402
from .physics.vapour_pressure import IAPWS, Antoine, Raoult  # noqa: E402
from .properties import water_liquid  # noqa: E402
from .reference1d import Reference1D, quasi_steady  # noqa: E402
from .simulation import Models, Simulation  # noqa: E402

__all__ = ["Antoine", "Boundaries", "GasState", "IAPWS", "Models", "Particles", "Phase", "Raoult",
           "Reference1D", "Simulation", "TransferLaw", "lattice", "quasi_steady", "water_liquid", "__version__"]
