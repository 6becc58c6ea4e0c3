"""The ``flexarm`` command line and figures (matplotlib); the physics lives in ``modal``."""

from importlib import metadata as _metadata

try:
    __version__ = _metadata.version("flexarm")
except _metadata.PackageNotFoundError:  # a source tree that was never installed
    __version__ = "0+unknown"

__all__ = ["__version__"]
