"""The FlexArm3D FMU's variables as data: one table (built from fmu.variables' rows, units and helpers).

Inputs, outputs, parameters and locals of the 3-D co-simulation FMU (both vibration planes of the
two-link arm, all three joints, gravity), in value-reference order. The rows are
:class:`fmu.variables.Variable`; units, bounds, unit definitions and initial unknowns go into the model
description with :func:`fmu.variables.annotate_model_description`, as for FlexArmHorizontal.

Like :mod:`fmu.variables`, this module imports nothing outside the standard library and its sibling at
module level, so that it can be bundled inside an FMU.
"""

from __future__ import annotations

import math

from . import variables as _vars
from .variables import TINY, Variable, _real

__all__ = [
    "MODEL_NAME",
    "INPUTS",
    "OUTPUTS",
    "OUTPUTS_3D",
    "MAX_MODES",
    "ARM_PARAMETER_FIELDS",
    "VERTICAL_PARAMETER_FIELDS",
    "POSITIVE_FIELDS",
    "JOINT_MOTION",
    "MAX_HINGE_STIFFNESS",
    "variable_table",
    "markdown_table",
]

#: The FMU's model name and model identifier.
MODEL_NAME = "FlexArm3D"
#: Input names, in value-reference order.
INPUTS = ("theta1", "theta2", "theta3", "tau1", "tau2", "tau3", "tip_force_x", "tip_force_y", "tip_force_z",
          "omega1", "alpha1", "omega2", "alpha2", "omega3", "alpha3")
#: ``fmu.engine3d.OUTPUTS_3D`` (repeated here so that this module needs no numpy; a test checks they agree).
OUTPUTS_3D = ("tip_x", "tip_y", "tip_z", "tip_horizontal", "tip_outward", "tip_vertical",
              "tip_velocity_x", "tip_velocity_y", "tip_velocity_z", "tip_acceleration_x", "tip_acceleration_y",
              "tip_acceleration_z", "strain_link2_h", "strain_link3_h", "shear_strain_link2", "strain_link2_v",
              "strain_link3_v", "joint1_reaction_torque", "joint2_reaction_torque", "joint3_reaction_torque",
              "theta1_joint", "theta2_joint", "theta3_joint", "sag_x", "sag_y", "sag_z")
#: Largest n_modes and n_modes_vertical: one frequency output per possible mode of each plane.
MAX_MODES = _vars.MAX_MODES
#: Output names, in value-reference order: OUTPUTS_3D, then f1..f30 (horizontal), fv1..fv30 (vertical).
OUTPUTS = OUTPUTS_3D + tuple(f"f{k}" for k in range(1, MAX_MODES + 1)) + tuple(
    f"fv{k}" for k in range(1, MAX_MODES + 1))
#: Values of the ``joint_motion`` parameter.
JOINT_MOTION = {0: "samples", 1: "rates"}
#: Largest K2, K3 [N m/rad] (``modal.joints.MAX_HINGE_STIFFNESS``; beyond it use the clamped joint).
MAX_HINGE_STIFFNESS = 1e12
#: The vertical subsystem's ``ArmParameters`` fields (``modal.parameters.VERTICAL_FIELDS``).
VERTICAL_PARAMETER_FIELDS = ("EI2v", "EI3v", "EA2", "EA3", "Icv", "Itipv", "J2", "J3")
#: Every ``ArmParameters`` field, each an FMU parameter of the same name (declaration order).
ARM_PARAMETER_FIELDS = _vars.ARM_PARAMETER_FIELDS + VERTICAL_PARAMETER_FIELDS

_VERTICAL_FIELDS = {
    # name: (unit, lower bound, strictly positive?, description)
    "EI2v": ("N.m2", 0.0, False, "In-plane flexural rigidity of link 2 (vertical subsystem); 0 = equal to EI2 "
             "(a round section, the default), else > 0"),
    "EI3v": ("N.m2", 0.0, False, "In-plane flexural rigidity of link 3 (vertical subsystem); 0 = equal to EI3 "
             "(a round section, the default), else > 0"),
    "EA2": ("N", 0.0, True, "Axial rigidity of link 2 (> 0)"),
    "EA3": ("N", 0.0, True, "Axial rigidity of link 3 (> 0)"),
    "Icv": ("kg.m2", 0.0, False, "Inertia of the elbow body about the normal to the arm's plane (in-plane rotation)"),
    "Itipv": ("kg.m2", 0.0, False, "Inertia of the tip mass about the normal to the arm's plane (in-plane rotation)"),
    "J2": ("kg.m2", 0.0, False, "Hub inertia of joint 2 (shoulder, on link 2's root) about the plane's normal "
           "(servo-spring joint 2 only)"),
    "J3": ("kg.m2", 0.0, False, "Rotor inertia of joint 3 (elbow, on link 3's root) about the plane's normal "
           "(servo-spring joint 3 only)"),
}

#: Fields that must be strictly positive (the others are >= 0, except Jc_sin2).
POSITIVE_FIELDS = _vars.POSITIVE_FIELDS + tuple(k for k, v in _VERTICAL_FIELDS.items() if v[2])

_N_DIR = "n = (-sin theta1, cos theta1, 0)"
_R_DIR = "r = (cos theta1, sin theta1, 0)"
_REL = ("relative to the rigid arm at the reference angles (the prescribed angles of clamped joints, the servo "
        "references of spring joints)")
_RATE = ("the elastic rate in the arm's turning frame, expressed in the base axes: C q' of both planes' modal "
         "velocities at the end of the step (the static correction adds nothing)")
_ACC = ("the elastic acceleration in the arm's turning frame, expressed in the base axes: C q'' with q'' from the "
        "modal equations at the end of the step (the step's held inputs and the inter-plane coupling forces)")

_OUTPUT_ROWS = {
    "tip_x": ("m", f"Tip displacement x in the base frame (z up along joint 1's axis), {_REL}: the elastic "
                   "deflection of both planes (horizontal along n, in-plane along r and z), not the tip's position"),
    "tip_y": ("m", "Tip displacement y in the base frame (see tip_x)"),
    "tip_z": ("m", "Tip displacement z (up) in the base frame (see tip_x); with gravity it includes the sag"),
    "tip_horizontal": ("m", f"Horizontal tip deflection along {_N_DIR}, {_REL} (FlexArmHorizontal's tip_deflection)"),
    "tip_outward": ("m", f"In-plane tip displacement along the outward horizontal {_R_DIR}, {_REL}"),
    "tip_vertical": ("m", f"In-plane tip displacement along z (up), {_REL}"),
    "tip_velocity_x": ("m/s", f"Tip velocity x: {_RATE}"),
    "tip_velocity_y": ("m/s", "Tip velocity y (see tip_velocity_x)"),
    "tip_velocity_z": ("m/s", "Tip velocity z (see tip_velocity_x)"),
    "tip_acceleration_x": ("m/s2", f"Tip acceleration x: {_ACC}"),
    "tip_acceleration_y": ("m/s2", "Tip acceleration y (see tip_acceleration_x)"),
    "tip_acceleration_z": ("m/s2", "Tip acceleration z (see tip_acceleration_x)"),
    "strain_link2_h": ("1", "Horizontal bending surface strain -r2 y2''(x2) at the link-2 gauge (tension positive "
                            "on the +n side)"),
    "strain_link3_h": ("1", "Horizontal bending surface strain -r3 y3''(x3) at the link-3 gauge (tension positive "
                            "on the +n side)"),
    "shear_strain_link2": ("1", "Torsional shear strain r T2'(x) at the link-2 shear gauge (T2 right-handed about "
                                "link 2's outward axis)"),
    "strain_link2_v": ("1", "In-plane surface strain u2'(x2) - r2 w2''(x2) at the link-2 gauge on the link's upper "
                            "side (the +n2 side; tension positive): axial plus in-plane bending"),
    "strain_link3_v": ("1", "In-plane surface strain u3'(x3) - r3 w3''(x3) at the link-3 gauge on the link's upper "
                            "side (the +n3 side; tension positive)"),
    "joint1_reaction_torque": ("N.m", "Torque link 2 exerts on joint 1 about the vertical axis, positive in the "
                                      "theta1 sense (as FlexArmHorizontal's)"),
    "joint2_reaction_torque": ("N.m", "Torque link 2 exerts on joint 2, positive in the theta2 sense (-EI2v w2''(0)); "
                                      "with gravity it includes the weights' moment"),
    "joint3_reaction_torque": ("N.m", "Torque link 3 exerts on joint 3, positive in the theta3 sense (EI3v w3''(0))"),
    "theta1_joint": ("rad", "Actual joint-1 angle: the reference theta1 plus the elastic rotation against the servo "
                            "spring (theta1 when clamped)"),
    "theta2_joint": ("rad", "Actual joint-2 angle: the reference theta2 plus the servo spring's deflection, in the "
                            "theta2 sense (theta2 when clamped)"),
    "theta3_joint": ("rad", "Actual joint-3 angle: the reference theta3 plus the servo spring's deflection, in the "
                            "theta3 sense (theta3 when clamped)"),
    "sag_x": ("m", "Static tip displacement x under the weights alone at the current configuration (the gravity sag; "
                   "0 with gravity off)"),
    "sag_y": ("m", "Static gravity sag of the tip, y (see sag_x)"),
    "sag_z": ("m", "Static gravity sag of the tip, z (see sag_x)"),
}


def variable_table(params=None) -> tuple[Variable, ...]:
    """The FlexArm3D variables in value-reference order: inputs, outputs, parameters, locals.

    Parameters
    ----------
    params : ArmParameters or dict, optional
        Start values of the arm parameters (all 23 fields; ``EI2v``/``EI3v`` None or 0 = "equal to
        EI2/EI3"); ``modal``'s "paper" preset when omitted.

    Returns
    -------
    tuple of fmu.variables.Variable

    Raises
    ------
    ValueError
        If ``params`` lacks a field.

    Examples
    --------
    >>> t = variable_table()
    >>> [v.name for v in t[:6]]
    ['theta1', 'theta2', 'theta3', 'tau1', 'tau2', 'tau3']
    >>> next(v for v in t if v.name == "gravity").start
    False
    """
    if params is None:
        from modal import ArmParameters  # repository use only; a built FMU reads its resolved table

        params = ArmParameters.preset("paper")
    values = dict(params) if isinstance(params, dict) else {k: getattr(params, k) for k in ARM_PARAMETER_FIELDS}
    missing = [k for k in _vars.ARM_PARAMETER_FIELDS if k not in values]
    if missing:
        raise ValueError(f"params lacks {missing}: it must give every ArmParameters field")
    defaults = {"EI2v": None, "EI3v": None, "EA2": 1.121e7, "EA3": 4.076e6, "Icv": 0.00365, "Itipv": 2.93e-5,
                "J2": 0.0531, "J3": 0.0}  # ArmParameters' defaults, for a dict without them
    for k, d in defaults.items():
        values.setdefault(k, d)
    for k in ("EI2v", "EI3v"):
        if values[k] is None:
            values[k] = 0.0

    rows = [
        _real("theta1", "input", "rad", 0.0,
              "Joint-1 angle about the vertical axis z (0: arm in the x-z plane, leaning towards +x): the prescribed "
              "angle (clamped joint 1) or the servo's reference (pinned-spring); with joint_motion = 0 its rate and "
              "acceleration come from the samples (linear between communication points); unbounded"),
        _real("theta2", "input", "rad", math.pi / 2,
              "Shoulder angle of link 2 from the upward vertical (pi/2: link 2 horizontal): the prescribed angle "
              "(clamped joint 2) or the servo's reference (spring joint 2); sets the horizontal modes and the "
              "gravity load. Pinned-spring joint 1: sin(theta2) >= 1e-3", 0.0, math.pi),
        _real("theta3", "input", "rad", math.pi / 6,
              "Relative elbow angle (0: links collinear; positive turns link 3 up): the prescribed angle (clamped "
              "joint 3) or the servo's reference (spring joint 3); sets the modes of both planes", -math.pi, math.pi),
        _real("tau1", "input", "N.m", 0.0,
              "Joint-1 torque about the vertical axis on top of the servo spring, in the theta1 sense (acts with "
              "the pinned-spring joint 1; the clamp absorbs it)"),
        _real("tau2", "input", "N.m", 0.0,
              "Joint-2 torque on link 2 on top of the servo spring, in the theta2 sense (acts with the spring "
              "joint 2; the clamp absorbs it)"),
        _real("tau3", "input", "N.m", 0.0,
              "Joint-3 torque on link 3 (reacting on link 2) on top of the servo spring, in the theta3 sense"),
        _real("tip_force_x", "input", "N", 0.0, "Tip force x in the base frame (z up along joint 1's axis)"),
        _real("tip_force_y", "input", "N", 0.0, "Tip force y in the base frame"),
        _real("tip_force_z", "input", "N", 0.0, "Tip force z (up) in the base frame"),
        _real("omega1", "input", "rad/s", 0.0, "Rate of theta1 (used only with joint_motion = 1); held over the step"),
        _real("alpha1", "input", "rad/s2", 0.0,
              "Angular acceleration of theta1 (used only with joint_motion = 1); held over the step"),
        _real("omega2", "input", "rad/s", 0.0, "Rate of theta2 (used only with joint_motion = 1)"),
        _real("alpha2", "input", "rad/s2", 0.0,
              "Angular acceleration of theta2 (used only with joint_motion = 1); held over the step"),
        _real("omega3", "input", "rad/s", 0.0, "Rate of theta3 (used only with joint_motion = 1)"),
        _real("alpha3", "input", "rad/s2", 0.0,
              "Angular acceleration of theta3 (used only with joint_motion = 1); held over the step"),
    ]
    for name in OUTPUTS_3D:
        unit, desc = _OUTPUT_ROWS[name]
        rows.append(_real(name, "output", unit, None, desc))
    for plane, prefix, count in (("horizontal", "f", "n_modes"), ("vertical (in-plane)", "fv", "n_modes_vertical")):
        for k in range(1, MAX_MODES + 1):
            rows.append(_real(f"{prefix}{k}", "output", "Hz", None,
                              f"Natural frequency of {plane} mode {k} (ascending order) at the current configuration; "
                              f"0 when {count} < {k} (the mode is not kept)", 0.0))
    rows += [
        Variable("joint1", "Integer", "parameter", "fixed", "exact", None, 0, 1, 1,
                 "Joint-1 model: 0 = clamped (theta1 prescribed), 1 = pinned with a servo spring K1"),
        _real("K1", "parameter", "N.m/rad", 100.0,
              "Joint-1 servo gain (spring stiffness), pinned-spring joint 1; 0 = free joint (then no gravity, no "
              "static correction of the horizontal plane); fixed during a run", 0.0),
        Variable("joint2", "Integer", "parameter", "fixed", "exact", None, 0, 1, 1,
                 "Joint-2 (shoulder) model: 0 = clamped (theta2 prescribed), 1 = servo spring K2 with hub inertia J2"),
        _real("K2", "parameter", "N.m/rad", 100.0,
              "Joint-2 servo gain (spring stiffness), spring joint 2; 0 = free hinge (then no gravity, no static "
              "correction of the vertical plane)", 0.0, MAX_HINGE_STIFFNESS),
        Variable("joint3", "Integer", "parameter", "fixed", "exact", None, 0, 1, 1,
                 "Joint-3 (elbow) model: 0 = clamped (theta3 prescribed), 1 = servo spring K3 with rotor inertia J3"),
        _real("K3", "parameter", "N.m/rad", 100.0,
              "Joint-3 servo gain (spring stiffness), spring joint 3; 0 = free hinge (then no gravity, no static "
              "correction of the vertical plane)", 0.0, MAX_HINGE_STIFFNESS),
        Variable("joint_motion", "Integer", "parameter", "fixed", "exact", None, 0, 1, 0,
                 "How the joints' motion reaches the model: 0 = from the theta1, theta2, theta3 samples (linear "
                 "between communication points; each change of slope applied exactly as a rate jump once the next "
                 "sample shows it), 1 = from the inputs omega1..alpha3 (the angles then only place the arm)"),
    ]
    for name in ARM_PARAMETER_FIELDS:
        unit, lo, positive, desc = (_vars._ARM_FIELDS.get(name) or _VERTICAL_FIELDS[name])
        rows.append(_real(name, "parameter", unit, float(values[name]), desc, TINY if positive else lo))
    rows += [
        Variable("gravity", "Boolean", "parameter", "fixed", "exact", None, None, None, False,
                 "Gravity g along -z: the weights load the vertical plane and the arm starts at rest in its sag; "
                 "with gravity_stiffness = true they also stiffen or soften both planes' modes (false: the paper's "
                 "tables)"),
        _real("g", "parameter", "m/s2", 9.81, "Gravitational acceleration (used with gravity = true)", 0.0),
        Variable("gravity_stiffness", "Boolean", "parameter", "fixed", "exact", None, None, None, True,
                 "With gravity = true: the modes are those about the weights' static state (true, the default: the "
                 "sag is the exact nonlinear one, the vertical plane with the links' axial preload, the horizontal "
                 "one with the preload, the bending-torsion coupling and the sag's geometry, both with their exact "
                 "static correction; the "
                 "weights shift f1 by several percent on servo joints, more than the linear model's other errors, "
                 "and the frequencies of a vertical plane then follow theta2 too) or about the unloaded arm with "
                 "the weights as a load only (false: the linear sag, cheaper, as FlexArm3DNative computes it; that "
                 "FMU accepts only false with gravity = true). No effect with gravity = false"),
        Variable("n_modes", "Integer", "parameter", "fixed", "exact", None, 1, MAX_MODES, 4,
                 "Number of horizontal system modes in the model"),
        Variable("n_modes_vertical", "Integer", "parameter", "fixed", "exact", None, 1, MAX_MODES, 4,
                 "Number of vertical (in-plane) system modes in the model"),
        _real("damping_ratio", "parameter", "1", 0.0,
              "Modal damping ratio of every mode of both planes; tunable: a change during the run takes effect at "
              "the next step, the modal state carried", 0.0, 10.0, variability="tunable"),
        _real("gauge_x2", "parameter", "m", 0.05, "Position of the link-2 bending gauges from link 2's root (<= L2)",
              0.0),
        _real("gauge_r2", "parameter", "m", 0.0035, "Distance of the link-2 bending gauges from the neutral axis", 0.0),
        _real("gauge_x3", "parameter", "m", 0.05, "Position of the link-3 bending gauges from link 3's root (<= L3)",
              0.0),
        _real("gauge_r3", "parameter", "m", 0.0025, "Distance of the link-3 bending gauges from the neutral axis", 0.0),
        _real("gauge_x2_shear", "parameter", "m", 0.05,
              "Position of the link-2 shear gauge from link 2's root (<= L2)", 0.0),
        _real("gauge_r2_shear", "parameter", "m", 0.0035, "Radius of the link-2 shear gauge", 0.0),
        Variable("static_correction", "Boolean", "parameter", "fixed", "exact", None, None, None, True,
                 "Add the exact quasi-static (mode-acceleration) part of the response of both planes, so that "
                 "static outputs are exact however few modes are kept (not available in a plane with a free joint)"),
        Variable("torsion", "Boolean", "parameter", "fixed", "exact", None, None, None, True,
                 "Model link-2 torsion (false: the paper's Table 3 variant)"),
        Variable("tip_second_order", "Boolean", "parameter", "fixed", "exact", None, None, None, True,
                 "Add the links' second-order shortening under bending to the tip displacement and the sag (the "
                 "leading difference from the geometrically exact arm in the plane, of relative size d/L); false: "
                 "the linear tip displacement"),
        _real("config_grid_step", "parameter", "rad", math.radians(1.0),
              "Spacing of the configuration grid on which modes are solved when theta2/theta3 move "
              "(bilinear in between; the initial configuration is a node)", 1e-4, 0.1),
        _real("energy", "local", "J", None,
              "Mechanical energy of the modal state of both planes, sum(q'^2 + w^2 q^2)/2 (kinetic + strain of the "
              "kept modes, relative to the rigid arm)"),
    ]
    return tuple(rows)


def markdown_table(table: tuple[Variable, ...]) -> str:
    """The variables as a Markdown table (:func:`fmu.variables.markdown_table`'s layout; the arm's fields "preset").

    >>> markdown_table(variable_table()).splitlines()[0]
    '| name | causality | type | unit | min | max | start | meaning |'
    """
    lines = _vars.markdown_table(table).splitlines()
    out = lines[:2]
    for v, line in zip(table, lines[2:]):
        if v.name in VERTICAL_PARAMETER_FIELDS:
            cells = line.split(" | ")
            cells[6] = "preset" if v.name not in ("EI2v", "EI3v") else "0"
            line = " | ".join(cells)
        out.append(line)
    return "\n".join(out)
