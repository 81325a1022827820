"""dropsph: single-droplet drying with Smoothed Particle Hydrodynamics.

Implements Säckel, Keller & Nieken, *Modelling of Single Droplet Drying and Morphology
Evolution using Meshfree Simulation Methods*; equation numbers in docstrings refer to it.
The public API: build :class:`Particles` from numpy arrays, choose :class:`Models`, run a
:class:`Simulation` (the fixed-particle model); or run a case as the command line does with
:func:`run` (a built-in name, a case file or a :class:`Case`, with overrides; bad input raises
:class:`CaseError` naming the key).
"""

import importlib

from .version import __version__

#: The public names and the modules that define them, imported when first used (PEP 562), so
#: that ``import dropsph.cli`` does not load the numerical modules a command may not need.
_EXPORTS = {"Antoine": "physics.vapour_pressure", "Boundaries": "neighbours", "Case": "config", "CaseError": "config",
            "GasState": "physics.transfer", "IAPWS": "physics.vapour_pressure", "Models": "fixed_particles",
            "Particles": "particles", "Phase": "particles", "Raoult": "physics.vapour_pressure",
            "Reference1D": "reference1d", "Simulation": "fixed_particles", "TransferLaw": "physics.transfer",
            "lattice": None, "load_case": "scenarios", "quasi_steady": "reference1d", "resume_case": "runner",
            "run": "runner", "run_case": "runner", "water_liquid": "properties"}

__all__ = sorted([*_EXPORTS, "__version__"], key=str.lower)


def __getattr__(name: str):
    if name not in _EXPORTS:
        raise AttributeError(f"module 'dropsph' has no attribute {name!r}")
    module = _EXPORTS[name]
    value = (importlib.import_module(f".{name}", __name__) if module is None
             else getattr(importlib.import_module(f".{module}", __name__), name))
    globals()[name] = value
    return value


def __dir__():
    return sorted({*globals(), *_EXPORTS})
