"""The analytic horizontal system-mode model of the two-link flexible arm (numpy and scipy only)."""

from .frequency import FrequencyEquation, SIN_THETA2_MIN
from .joints import Clamped, PinnedSpring
from .modes import FieldSet, ModeSet, solve_modes
from .parameters import ArmParameters, load_paper_tables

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
