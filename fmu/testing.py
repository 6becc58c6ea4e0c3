"""Deprecated name of :mod:`fmu.driver` (kept for one release): import ``fmu.driver`` instead."""

import warnings as _warnings

from .driver import *  # noqa: F401,F403
from .driver import __all__  # noqa: F401

_warnings.warn("fmu.testing is deprecated and will be removed: import fmu.driver (the same names)",
               DeprecationWarning, stacklevel=2)
