"""Imports exudyn once, single-threaded and without windows, for the rest of the package."""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

import exudyn as exu  # noqa: E402
import exudyn.utilities as eu  # noqa: E402

exu.special.userInterface.SuppressAll(True)

__all__ = ["exu", "eu"]
