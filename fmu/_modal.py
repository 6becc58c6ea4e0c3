"""Where the FMU's run-time code finds the analytic model: here the installed ``modal`` package.

:func:`fmu.build.build_fmu` replaces this module, inside the FMU, by one that imports the copy of
``modal`` bundled under the build's unique package name, so that an FMU never picks up another
``modal`` (an older FMU's, or an unrelated package of that name in the host).
"""

from modal import ArmParameters, Clamped, PinnedSpring, SIN_THETA2_MIN, SpringHinge, solve_modes, solve_vertical_modes
from modal.gravity import SaggedState
from modal.arm3d import VERTICAL_INPUTS, VerticalLoadModel, foreshortening_matrices, tip_in_base_frame, tip_in_plane, vertical_input_values, vertical_inputs
from modal.interplane import centrifugal_stiffness, inplane_gyroscopic, interplane_coupling, interplane_frame_coupling
from modal.modes import MAX_MODES
from modal.response import MAX_DAMPING_RATIO, Gauges, ModalModel, step_matrices

__all__ = [
    "ArmParameters",
    "Clamped",
    "PinnedSpring",
    "SIN_THETA2_MIN",
    "solve_modes",
    "MAX_MODES",
    "MAX_DAMPING_RATIO",
    "Gauges",
    "ModalModel",
    "step_matrices",
    "SpringHinge",
    "solve_vertical_modes",
    "VERTICAL_INPUTS",
    "VerticalLoadModel",
    "interplane_coupling",
    "interplane_frame_coupling",
    "centrifugal_stiffness",
    "foreshortening_matrices",
    "inplane_gyroscopic",
    "tip_in_base_frame",
    "tip_in_plane",
    "vertical_inputs",
    "vertical_input_values",
    "SaggedState",
]
