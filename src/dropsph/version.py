"""The installed version of dropsph (the source tree's when not installed)."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("dropsph")
except PackageNotFoundError:  # running from a source tree
    __version__ = "0.1.0"
