"""dropsph: single-droplet drying with Smoothed Particle Hydrodynamics.

Implements Säckel, Keller & Nieken, *Modelling of Single Droplet Drying and Morphology
Evolution using Meshfree Simulation Methods*; equation numbers in docstrings refer to it.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("dropsph")
except PackageNotFoundError:  # running from a source tree
    __version__ = "0.1.0"
