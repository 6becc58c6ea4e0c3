"""The analytic system-mode model of the two-link flexible arm (numpy and scipy only): the horizontal
(out-of-plane) subsystem (:func:`solve_modes`) and the vertical (in-plane) one (:func:`solve_vertical_modes`)."""

from importlib import metadata as _metadata

from .frequency import FrequencyEquation, SIN_THETA2_MIN
from .joints import Clamped, PinnedSpring, SpringHinge
from .modes import FieldSet, ModeSet
from .parameters import ArmParameters, load_paper_tables
from .solvers import solve_modes, solve_vertical_modes
from .vertical import VerticalModeSet
from .vertical_loads import (VerticalLoad, gravity_load, inplane_rigid_inertia, inplane_unit_loads,
                             vertical_forced_fields, vertical_generalized_force)

try:
    __version__ = _metadata.version("flexarm")
except _metadata.PackageNotFoundError:  # a source tree that was never installed
    __version__ = "0+unknown"

__all__ = [
    "ArmParameters",
    "Clamped",
    "PinnedSpring",
    "SpringHinge",
    "solve_modes",
    "solve_vertical_modes",
    "VerticalModeSet",
    "VerticalLoad",
    "vertical_generalized_force",
    "vertical_forced_fields",
    "inplane_unit_loads",
    "gravity_load",
    "inplane_rigid_inertia",
    "ModeSet",
    "FieldSet",
    "FrequencyEquation",
    "SIN_THETA2_MIN",
    "load_paper_tables",
]
