"""The analytic horizontal system-mode model of the two-link flexible arm (numpy and scipy only)."""

from importlib import metadata as _metadata

from .frequency import FrequencyEquation, SIN_THETA2_MIN
from .joints import Clamped, PinnedSpring
from .modes import FieldSet, ModeSet, solve_modes
from .parameters import ArmParameters, load_paper_tables

try:
    __version__ = _metadata.version("flexarm")
except _metadata.PackageNotFoundError:  # a source tree that was never installed
    __version__ = "0+unknown"

__all__ = [
    "ArmParameters",
    "Clamped",
    "PinnedSpring",
    "solve_modes",
    "ModeSet",
    "FieldSet",
    "FrequencyEquation",
    "SIN_THETA2_MIN",
    "load_paper_tables",
]
