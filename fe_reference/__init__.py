"""The exudyn finite-element reference model of the arm: the analytic model's independent witness."""

from ._exudyn import exu as _exu  # noqa: F401  (sets OMP_NUM_THREADS=1 and suppresses windows first)
from .compare import (
    BOUNDS,
    Case,
    CaseResult,
    analytic_joint,
    compare_case,
    frequency_errors,
    mac_matrix,
    observed_order,
    orthogonality_matrix,
    richardson,
    standard_cases,
)
from .model import ArmFEModel, FEOptions, build_arm_model
from .modes import FEModes, HorizontalSystem, horizontal_system, solve_fe_modes
from .transient import Pulse, PulseResponse, compare_pulse, simulate_fe_pulse, simulate_modal_pulse, standard_pulses

__all__ = [
    "solve_fe_modes",
    "FEModes",
    "FEOptions",
    "build_arm_model",
    "ArmFEModel",
    "horizontal_system",
    "HorizontalSystem",
    "BOUNDS",
    "Case",
    "CaseResult",
    "standard_cases",
    "analytic_joint",
    "compare_case",
    "frequency_errors",
    "mac_matrix",
    "orthogonality_matrix",
    "richardson",
    "observed_order",
    "Pulse",
    "PulseResponse",
    "standard_pulses",
    "simulate_fe_pulse",
    "simulate_modal_pulse",
    "compare_pulse",
]
