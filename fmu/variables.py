"""The FlexArmHorizontal FMU's variables as data: one table shared by every build of the FMU.

Each row gives name, type, causality, variability, initial, unit, min, max, start and description;
:func:`variable_table` resolves the parameter start values from a parameter set (the "paper"
preset by default), :func:`unit_definitions` gives the SI base-unit exponents of every unit used,
and :func:`annotate_model_description` writes units, bounds, unit definitions and the initial
unknowns into a model description produced by a generator that lacks them (pythonfmu). A native
build can generate its own model description from the same rows.

This module imports nothing outside the standard library at module level, so that it can be
bundled inside an FMU.
"""

from __future__ import annotations

import dataclasses
import math
from xml.etree.ElementTree import Element, SubElement

__all__ = [
    "MODEL_NAME",
    "Variable",
    "INPUTS",
    "OUTPUTS",
    "MAX_MODES",
    "ARM_PARAMETER_FIELDS",
    "POSITIVE_FIELDS",
    "JOINT1_MOTION",
    "TINY",
    "MAX_GRAVITY",
    "variable_table",
    "unit_definitions",
    "annotate_model_description",
    "table_to_dicts",
    "table_from_dicts",
    "markdown_table",
]

#: The FMU's model name and model identifier.
MODEL_NAME = "FlexArmHorizontal"

#: Input names, in value-reference order.
INPUTS = ("theta1", "theta2", "theta3", "tau1", "tip_force", "omega1", "alpha1")
#: Output names, in value-reference order (the first seven are ``modal.response.OUTPUT_NAMES``).
OUTPUTS = ("tip_deflection", "theta1_elastic", "strain_link2", "strain_link3", "shear_strain_link2",
           "joint1_reaction_torque", "tip_deflection_elastic", "theta1_joint", "omega1_joint",
           "tip_x", "tip_y", "tip_z", "tip_velocity", "tip_acceleration") + tuple(f"f{k}" for k in range(1, 31))
#: Largest n_modes: one frequency output f1..f30 per possible mode (those beyond n_modes report 0).
MAX_MODES = 30
#: Values of the ``joint1_motion`` parameter.
JOINT1_MOTION = {0: "samples", 1: "rates"}
#: Largest gravitational acceleration ``g`` accepted [m/s^2] (``modal.gravity.MAX_GRAVITY``).
MAX_GRAVITY = 100.0
#: Smallest positive double: the declared ``min`` of quantities that must be > 0 (FMI bounds are inclusive).
TINY = 2.2250738585072014e-308
#: ``ArmParameters`` fields, each an FMU parameter of the same name (declaration order).
ARM_PARAMETER_FIELDS = ("L2", "L3", "rho2", "rho3", "Mc", "Mtip", "Ic", "Itip", "J1", "EI2", "EI3", "GJ2",
                        "b2", "Jc0", "Jc_sin2")

_TWO_PI = 2.0 * math.pi

#: SI base-unit exponents of every unit the FMU declares.
_UNITS = {
    "1": {},
    "rad": {"rad": 1},
    "m": {"m": 1},
    "N": {"kg": 1, "m": 1, "s": -2},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "N.m/rad": {"kg": 1, "m": 2, "s": -2, "rad": -1},
    "rad/s": {"rad": 1, "s": -1},
    "rad/s2": {"rad": 1, "s": -2},
    "m/s": {"m": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2},
    "N.m2": {"kg": 1, "m": 3, "s": -2},
    "Hz": {"s": -1},
    "J": {"kg": 1, "m": 2, "s": -2},
    "kg": {"kg": 1},
    "kg/m": {"kg": 1, "m": -1},
    "kg.m": {"kg": 1, "m": 1},
    "kg.m2": {"kg": 1, "m": 2},
}
_DISPLAY_UNITS = {"rad": (("deg", math.pi / 180.0),)}


@dataclasses.dataclass(frozen=True)
class Variable:
    """One FMU variable.

    Parameters
    ----------
    name : str
    type : {"Real", "Integer", "Boolean"}
    causality : {"input", "output", "parameter", "local"}
    variability : {"continuous", "fixed", "tunable"}
    initial : {"exact", "calculated"} or None
    unit : str or None
        A key of :func:`unit_definitions` (Real only).
    min, max : float or int or None
        Declared bounds (inclusive). Some rules are stricter than a bound can say (a length
        must be > 0, a gauge must lie on its link): the FMU checks those at run time.
    start : float or int or bool or None
    description : str
    """

    name: str
    type: str
    causality: str
    variability: str
    initial: str | None
    unit: str | None
    min: float | int | None
    max: float | int | None
    start: float | int | bool | None
    description: str


def _real(name, causality, unit, start, description, lo=None, hi=None, variability="fixed"):
    if causality == "output":
        return Variable(name, "Real", "output", "continuous", "calculated", unit, lo, hi, None, description)
    if causality == "local":
        return Variable(name, "Real", "local", "continuous", "calculated", unit, lo, hi, None, description)
    if causality == "input":  # FMI 2.0: no initial attribute on inputs (it is "exact" by definition)
        return Variable(name, "Real", "input", "continuous", None, unit, lo, hi, start, description)
    return Variable(name, "Real", causality, variability, "exact", unit, lo, hi, start, description)


_ARM_FIELDS = {
    # name: (unit, lower bound, strictly positive?, description)
    "L2": ("m", 0.0, True, "Length of link 2 (> 0)"),
    "L3": ("m", 0.0, True, "Length of link 3 (> 0)"),
    "rho2": ("kg/m", 0.0, True, "Mass per length of link 2 (> 0)"),
    "rho3": ("kg/m", 0.0, True, "Mass per length of link 3 (> 0)"),
    "Mc": ("kg", 0.0, False, "Elbow (centre) mass"),
    "Mtip": ("kg", 0.0, False, "Tip mass"),
    "Ic": ("kg.m2", 0.0, False, "Rotary inertia of the elbow mass about link 2's in-plane normal (bending rotation)"),
    "Itip": ("kg.m2", 0.0, False, "Rotary inertia of the tip mass about link 3's in-plane normal (bending rotation)"),
    "J1": ("kg.m2", 0.0, False, "Inertia of joint 1 about the vertical axis (pinned-spring joint only)"),
    "EI2": ("N.m2", 0.0, True, "Flexural rigidity of link 2 (> 0)"),
    "EI3": ("N.m2", 0.0, True, "Flexural rigidity of link 3 (> 0)"),
    "GJ2": ("N.m2", 0.0, True, "Torsional rigidity of link 2 (> 0)"),
    "b2": ("kg.m", 0.0, False, "Polar mass moment of inertia per length of link 2"),
    "Jc0": ("kg.m2", 0.0, False, "Elbow inertia about link 2's axis at theta3 = 0: Jc(theta3) = Jc0 + Jc_sin2 sin^2(theta3)"),
    "Jc_sin2": ("kg.m2", None, False, "sin^2(theta3) coefficient of the elbow inertia Jc(theta3) (Jc0 + Jc_sin2 >= 0)"),
}

#: Which fields must be strictly positive (the others are >= 0, except Jc_sin2).
POSITIVE_FIELDS = tuple(k for k, v in _ARM_FIELDS.items() if v[2])


def variable_table(params=None) -> tuple[Variable, ...]:
    """The FMU's variables in value-reference order: inputs, outputs, parameters, locals.

    Parameters
    ----------
    params : ArmParameters or dict, optional
        Start values of the arm parameters; ``modal``'s "paper" preset when omitted.

    Returns
    -------
    tuple of Variable

    Examples
    --------
    >>> t = variable_table()
    >>> [v.name for v in t[:5]]
    ['theta1', 'theta2', 'theta3', 'tau1', 'tip_force']
    >>> next(v for v in t if v.name == "joint").type
    'Integer'
    """
    if params is None:
        from modal import ArmParameters  # repository use only; a built FMU reads its resolved table

        params = ArmParameters.preset("paper")
    values = dict(params) if isinstance(params, dict) else {k: getattr(params, k) for k in ARM_PARAMETER_FIELDS}
    missing = [k for k in ARM_PARAMETER_FIELDS if k not in values]
    if missing:
        raise ValueError(f"params lacks {missing}: it must give every ArmParameters field")

    n_dir = "n = (-sin theta1, cos theta1, 0)"
    rows = [
        _real("theta1", "input", "rad", 0.0,
              "Joint-1 angle about the vertical axis z (positive counter-clockwise seen from above; 0: arm in "
              "the x-z plane, leaning towards +x): the prescribed angle (clamped joint) or the servo's reference "
              "angle (pinned-spring joint). Its motion loads the arm: with joint1_motion = 0 its rate and "
              "acceleration are taken from the samples (piecewise linear between communication points); unbounded "
              "(a turntable turns many times)"),
        _real("theta2", "input", "rad", math.pi / 2,
              "Shoulder angle of link 2 from the vertical axis (pi/2: link 2 horizontal); sets the modes. "
              "Pinned-spring joint: sin(theta2) >= 1e-3", 0.0, math.pi),
        _real("theta3", "input", "rad", math.pi / 6,
              "Relative elbow angle (0: links collinear; positive turns link 3 up, towards the vertical); "
              "sets the modes", -math.pi, math.pi),
        _real("tau1", "input", "N.m", 0.0,
              "Joint-1 torque about the vertical axis on top of the servo spring, positive in the theta1 sense; "
              "acts with the pinned-spring joint (the clamp absorbs it)"),
        _real("tip_force", "input", "N", 0.0,
              f"Horizontal force at the tip, positive along the deflection direction {n_dir}"),
        _real("omega1", "input", "rad/s", 0.0,
              "Rate of theta1 (used only with joint1_motion = 1, e.g. from a multibody host); held over the step"),
        _real("alpha1", "input", "rad/s2", 0.0,
              "Angular acceleration of theta1 (used only with joint1_motion = 1); held over the step"),
        _real("tip_deflection", "output", "m", None,
              f"Horizontal tip deflection along {n_dir} (the way the tip moves when theta1 grows), relative to "
              "the rigid arm at theta1 (the prescribed or reference angle): includes the servo's lag"),
        _real("theta1_elastic", "output", "rad", None,
              "Joint-1 angle minus theta1: the rotation against the servo spring, y2'(0)/sin(theta2), positive in "
              "the theta1 sense (pinned-spring; 0 when clamped)"),
        _real("strain_link2", "output", "1", None,
              "Bending surface strain -r2 y2''(x2) at the link-2 gauge (tension positive on the +n side)"),
        _real("strain_link3", "output", "1", None,
              "Bending surface strain -r3 y3''(x3) at the link-3 gauge (tension positive on the +n side)"),
        _real("shear_strain_link2", "output", "1", None,
              "Torsional shear strain r T2'(x) at the link-2 shear gauge (T2 right-handed about link 2's outward axis)"),
        _real("joint1_reaction_torque", "output", "N.m", None,
              "Torque link 2 exerts on joint 1 about the vertical axis, sin(theta2) EI2 y2''(0) + cos(theta2) "
              "GJ2 T2'(0), positive in the theta1 sense; with the clamped joint the clamp reacts with the "
              "opposite torque; includes the inertial reaction of the arm's motion"),
        _real("tip_deflection_elastic", "output", "m", None,
              "Horizontal tip deflection relative to the rigid arm at the actual joint-1 angle: the elastic "
              "part (equal to tip_deflection when clamped; bounded for the free joint)"),
        _real("theta1_joint", "output", "rad", None, "Actual joint-1 angle, theta1 + theta1_elastic"),
        _real("omega1_joint", "output", "rad/s", None, "Actual joint-1 rate"),
        _real("tip_x", "output", "m", None,
              "Tip position x in the base frame (z up along joint 1's axis): rigid kinematics plus tip_deflection along n"),
        _real("tip_y", "output", "m", None, "Tip position y in the base frame (see tip_x)"),
        _real("tip_z", "output", "m", None, "Tip position z in the base frame, height above joint 1 (see tip_x)"),
        _real("tip_velocity", "output", "m/s", None,
              f"Horizontal tip velocity along {n_dir}, relative to the rigidly moving arm at theta1 like "
              "tip_deflection: c_tip q' (c_tip the kept modes' tip deflections, q' the modal velocities at the end "
              "of the step), the rate of tip_deflection while the inputs are held and theta2, theta3 stand still; "
              "the static correction adds nothing (its part D u is constant over a step with the inputs held: its "
              "jumps at communication points are not in it)"),
        _real("tip_acceleration", "output", "m/s2", None,
              f"Horizontal tip acceleration along {n_dir}, relative to the rigidly moving arm at theta1 (the elastic "
              "part of what a tip accelerometer along n measures): c_tip q'' with q'' = "
              "B u - 2 zeta w q' - w^2 q from the modal equation at the end of the step, u the inputs held over "
              "the step (the joint-1 acceleration that loads the modes over it); like tip_velocity without the "
              "static correction, as modal.linear's state-space output tip_acceleration"),
    ]
    ordinal = ("First", "Second", "Third")
    for k in range(1, MAX_MODES + 1):
        desc = (f"{ordinal[k - 1]} natural frequency at the current configuration" if k <= 3 else
                f"Natural frequency of mode {k} (ascending order) at the current configuration; 0 when n_modes < {k} "
                "(the mode is not kept)")
        rows.append(_real(f"f{k}", "output", "Hz", None, desc, 0.0))
    rows += [
        Variable("joint", "Integer", "parameter", "fixed", "exact", None, 0, 1, 1,
                 "Joint-1 model: 0 = clamped, 1 = pinned with a servo spring K1"),
        _real("K1", "parameter", "N.m/rad", 100.0,
              "Servo proportional gain (joint-1 spring stiffness), pinned-spring joint; 0 = free joint; tunable "
              "between positive values: a change during the run takes effect at the next step (new modes at the "
              "current configuration, the modal state projected onto them)", 0.0, variability="tunable"),
        Variable("joint1_motion", "Integer", "parameter", "fixed", "exact", None, 0, 1, 0,
                 "How the joint-1 motion reaches the model: 0 = from the theta1 samples (linear between "
                 "communication points; each change of slope is applied exactly as a rate jump once the next "
                 "sample shows it; input derivatives are used where the host sets them), 1 = from the inputs "
                 "omega1 and alpha1 (theta1 then only places the arm)"),
    ]
    for name in ARM_PARAMETER_FIELDS:
        unit, lo, positive, desc = _ARM_FIELDS[name]
        rows.append(_real(name, "parameter", unit, float(values[name]), desc, TINY if positive else lo))
    rows += [
        Variable("n_modes", "Integer", "parameter", "fixed", "exact", None, 3, MAX_MODES, 4,
                 "Number of system modes in the model"),
        _real("damping_ratio", "parameter", "1", 0.0,
              "Modal damping ratio of every mode; tunable: a change during the run takes effect at the next step, "
              "the modal state carried", 0.0, 10.0, variability="tunable"),
        _real("gauge_x2", "parameter", "m", 0.05, "Position of the link-2 bending gauge from link 2's root (<= L2)", 0.0),
        _real("gauge_r2", "parameter", "m", 0.0035, "Distance of the link-2 bending gauge from the neutral axis", 0.0),
        _real("gauge_x3", "parameter", "m", 0.05, "Position of the link-3 bending gauge from link 3's root (<= L3)", 0.0),
        _real("gauge_r3", "parameter", "m", 0.0025, "Distance of the link-3 bending gauge from the neutral axis", 0.0),
        _real("gauge_x2_shear", "parameter", "m", 0.05,
              "Position of the link-2 shear gauge from link 2's root (<= L2)", 0.0),
        _real("gauge_r2_shear", "parameter", "m", 0.0035, "Radius of the link-2 shear gauge", 0.0),
        Variable("static_correction", "Boolean", "parameter", "fixed", "exact", None, None, None, True,
                 "Add the exact quasi-static (mode-acceleration) part of the response, so that static "
                 "outputs are exact however few modes are kept"),
        Variable("torsion", "Boolean", "parameter", "fixed", "exact", None, None, None, True,
                 "Model link-2 torsion (false: the paper's Table 3 variant)"),
        Variable("root_twist", "Boolean", "parameter", "fixed", "exact", None, None, None, False,
                 "Complete joint kinematics: joint 1's rotation also twists link 2, T2(0) = cot(theta2) y2'(0) "
                 "(pinned-spring with torsion only; false is the paper's T2(0) = 0)"),
        _real("config_grid_step", "parameter", "rad", math.radians(1.0),
              "Spacing of the configuration grid on which modes are solved when theta2/theta3 move "
              "(bilinear in between; the initial configuration is a node)", 1e-4, 0.1),
        _real("energy", "local", "J", None,
              "Mechanical energy of the modal state, sum(q'^2 + w^2 q^2)/2 (kinetic + strain of the kept modes)"),
        Variable("gravity", "Boolean", "parameter", "fixed", "exact", None, None, None, False,
                 "Linearize about the arm's sag under its own weight (gravity g along -z): the modes and the exact "
                 "static correction include the weights' axial preload, the bending-torsion coupling under their "
                 "in-plane moment and the sag's geometry; the outputs are measured from that sagged equilibrium "
                 "(the sag itself is in the vertical plane, not an output here). Needs torsion = true, and K1 > 0 "
                 "with the pinned-spring joint. Default false: the paper's gravity-free model, whose tables it "
                 "reproduces"),
        _real("g", "parameter", "m/s2", 9.81,
              f"Gravitational acceleration, used with gravity = true (> 0, <= {MAX_GRAVITY:g})", TINY, MAX_GRAVITY),
    ]
    return tuple(rows)


def unit_definitions() -> dict[str, dict[str, int]]:
    """SI base-unit exponents of each declared unit (``{}`` for dimensionless "1").

    >>> unit_definitions()["N.m"]
    {'kg': 1, 'm': 2, 's': -2}
    """
    return {k: dict(v) for k, v in _UNITS.items()}


def _fmt(x) -> str:
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, int):
        return str(x)
    return repr(float(x))  # shortest string that reads back as the same double


def annotate_model_description(root: Element, table: tuple[Variable, ...]) -> Element:
    """Add unit definitions, each variable's unit/min/max/description and the initial unknowns.

    Parameters
    ----------
    root : xml.etree.ElementTree.Element
        An ``fmiModelDescription`` whose ``ModelVariables`` are the table's variables in order.
    table : tuple of Variable

    Returns
    -------
    xml.etree.ElementTree.Element
        ``root``, modified in place.
    """
    used = sorted({v.unit for v in table if v.unit is not None})
    units = Element("UnitDefinitions")
    for name in used:
        u = SubElement(units, "Unit", name=name)
        SubElement(u, "BaseUnit", {k: str(e) for k, e in _UNITS[name].items()})
        for dname, factor in _DISPLAY_UNITS.get(name, ()):
            SubElement(u, "DisplayUnit", name=dname, factor=_fmt(factor))
    children = list(root)
    pos = next(k for k, c in enumerate(children) if c.tag in ("CoSimulation", "ModelExchange")) + 1
    root.insert(pos, units)

    svs = root.find("ModelVariables").findall("ScalarVariable")
    if [sv.get("name") for sv in svs] != [v.name for v in table]:
        raise ValueError("the model description's variables are not the table's, in order")
    for sv, var in zip(svs, table):
        sv.set("description", var.description)
        typed = sv.find(var.type)
        if typed is None:
            raise ValueError(f"variable {var.name!r} is not of type {var.type} in the model description")
        if var.start is not None and var.type == "Real":
            typed.set("start", _fmt(var.start))  # pythonfmu writes 16 digits, which may not round-trip
        if var.unit is not None:
            typed.set("unit", var.unit)
        if var.min is not None:
            typed.set("min", _fmt(var.min))
        if var.max is not None:
            typed.set("max", _fmt(var.max))

    structure = root.find("ModelStructure")
    outputs = structure.find("Outputs")
    init = structure.find("InitialUnknowns")
    if init is None:
        init = Element("InitialUnknowns")
        kids = list(structure)
        where = kids.index(outputs) + 1 if outputs is not None else 0
        structure.insert(where, init)
    for k, var in enumerate(table):
        if var.causality == "output":
            SubElement(init, "Unknown", index=str(k + 1))
    return root


def table_to_dicts(table: tuple[Variable, ...]) -> list[dict]:
    """The table as JSON-able dicts (what a build writes into the FMU)."""
    return [dataclasses.asdict(v) for v in table]


def table_from_dicts(rows: list[dict]) -> tuple[Variable, ...]:
    """Inverse of :func:`table_to_dicts`."""
    return tuple(Variable(**r) for r in rows)


def _md_num(x) -> str:
    if x is None:
        return ""
    if x == TINY:
        return "> 0"
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, int):
        return str(x)
    for k, name in ((1, "pi"), (2, "2 pi"), (0.5, "pi/2"), (1 / 6, "pi/6")):
        if abs(abs(x) - k * math.pi) < 1e-15:
            return ("-" if x < 0 else "") + name
    return f"{x:.6g}"


def markdown_table(table: tuple[Variable, ...]) -> str:
    """The variables as a Markdown table (the README's, generated so it cannot drift).

    >>> markdown_table(variable_table()).splitlines()[0]
    '| name | causality | type | unit | min | max | start | meaning |'
    """
    lines = ["| name | causality | type | unit | min | max | start | meaning |",
             "|---|---|---|---|---|---|---|---|"]
    for v in table:
        start = "" if v.causality in ("output", "local") else _md_num(v.start)
        if v.name in ARM_PARAMETER_FIELDS:
            start = "preset"  # the "paper" preset's value at build time
        lines.append(f"| `{v.name}` | {v.causality} | {v.type} | {v.unit or ''} | {_md_num(v.min)} | "
                     f"{_md_num(v.max)} | {start} | {v.description.replace('|', '/')} |")
    return "\n".join(lines)
