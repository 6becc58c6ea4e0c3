"""The FlexArmHorizontal FMI 2.0 co-simulation slave (pythonfmu): variables, validation, state.

:class:`FlexArmHorizontalBase` holds everything; the script a build generates only names a
subclass of it (see :mod:`fmu.build`). The numerics are in :mod:`fmu.engine`.

Errors never raise out of an FMI call (pythonfmu turns any exception into fmi2Fatal, destroys the
Python object and releases it a second time in fmi2FreeInstance, which crashes the host). A bad
input is stored, logged at once with status fmi2Error naming the variable, its value and the
accepted range, and the next ``fmi2DoStep`` returns fmi2Discard (the state is not advanced) until
the input is corrected. A parameter value outside its static range is refused when it is set (not
stored; the instance is refused: every step discards until it is reset); a combination known to be
wrong only at ``fmi2ExitInitializationMode`` refuses the instance there. Those set and
exit-initialization calls return fmi2Error, as in the native FMU: pythonfmu 0.7 itself can return
only fmi2OK or fmi2Fatal from them, so the FMU's linux64 binary is :mod:`fmu.guard`, which returns
fmi2Error from a call that logged an error (except one of category :data:`ANNOUNCE`) and passes
errors to the host whatever ``loggingOn`` says. Without the guard (pythonfmu's win64 binary, or
``build_fmu(guard=False)``) the first ``fmi2DoStep`` reports it (fmi2Discard).
Outputs are never NaN: an instance without a model reports 0.0.
"""

from __future__ import annotations

import dataclasses
import json
import math
from functools import partial
from pathlib import Path

from pythonfmu import Fmi2Slave
from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.enums import Fmi2Causality, Fmi2Initial, Fmi2Status, Fmi2Variability
from pythonfmu.variables import Boolean, Integer, Real

from . import variables as _vars
from ._modal import MAX_DAMPING_RATIO, ArmParameters, Clamped, Gauges, PinnedSpring, SIN_THETA2_MIN
from .engine import Joint1Motion, ModalEngine, ModelSpec, THETA3_LIMITS, theta2_limits

__all__ = ["ANNOUNCE", "FlexArmHorizontalBase", "load_table"]

_TYPES = {"Real": Real, "Integer": Integer, "Boolean": Boolean}
_BIG = 1e300  #: inputs beyond this magnitude are refused (finite check with margin)
#: Category of an error that announces a discarded step to come (a bad input stored, a model to be built at the
#: first step with valid inputs): the call that logs it succeeds, as in the native FMUs. Every other error makes
#: the call that logs it return fmi2Error (fmu/guard/fmi2_guard.c).
ANNOUNCE = "logStatusDiscard"
_INPUT, _OUTPUT, _PARAM, _LOCAL = range(4)
_KIND = {"input": _INPUT, "output": _OUTPUT, "parameter": _PARAM, "local": _LOCAL}
#: Elastic tip deflection, as a fraction of the arm's length L2 + L3, beyond which the FMU warns
#: that the linear model leaves its envelope (deviation from the geometrically exact arm about
#: 0.5 (d/L)^2, measured against the exudyn FE in fe_reference/README.md: 1 % at 14 %).
ENVELOPE_RATIO = 0.14


_TABLE: list = []


def load_table() -> tuple:
    """The variable table: the one a build resolved into ``variables.json`` next to this module
    (inside an FMU), else :func:`fmu.variables.variable_table` with the "paper" preset.

    Read once per process: hosts such as ``fmpy.simulate_fmu`` delete the extracted FMU after a
    run while this module stays imported for the next instance.
    """
    if not _TABLE:
        _TABLE.append(_read_table())
    return _TABLE[0]


def _read_table() -> tuple:
    resolved = Path(__file__).with_name("variables.json")
    if resolved.is_file():
        return _vars.table_from_dicts(json.loads(resolved.read_text(encoding="utf-8")))
    if (__package__ or "").startswith("flexarm_fmu_"):  # inside an FMU: never fall back on the host's modal
        raise RuntimeError(f"{resolved} is missing: the FMU is incomplete")
    return _vars.variable_table()


def _unit(var) -> str:
    return f" {var.unit}" if var.unit and var.unit != "1" else ""


class FlexArmHorizontalBase(Fmi2Slave):
    """FMI 2.0 co-simulation slave of the horizontal flexible-arm modal model.

    Variables are those of :func:`fmu.variables.variable_table`, value references in table
    order. Parameters are read at ``fmi2ExitInitializationMode``; the configuration at that
    moment (theta2, theta3) is the origin of the configuration grid and modelled exactly.
    """

    author = "flexarm"
    description = ("Horizontal (out-of-plane) bending-torsion vibration of a two-link flexible arm: exact "
                   "system modes, exact modal steps, static correction, modes following theta2/theta3")
    version = "0.1.0"
    license = "MIT"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=2.0, step_size=1e-3)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.modelName = _vars.MODEL_NAME
        table = load_table()
        self._table = table
        self._index = {v.name: k for k, v in enumerate(table)}
        self._kind = [_KIND[v.causality] for v in table]
        self._type = [v.type for v in table]
        self._v = [self._default(v) for v in table]
        for k, var in enumerate(table):
            sv = _TYPES[var.type](
                var.name,
                causality=Fmi2Causality[var.causality],
                variability=Fmi2Variability[var.variability],
                initial=Fmi2Initial[var.initial] if var.initial else None,
                description=var.description,
                getter=partial(self._value, k),
                setter=partial(self._set_value, k),
            )
            self.register_variable(sv)
        ix = self._index
        self._in = tuple(ix[n] for n in _vars.INPUTS)
        self._out0 = ix[_vars.OUTPUTS[0]]
        self._out1 = ix[_vars.OUTPUTS[-1]] + 1
        if [ix[n] for n in _vars.OUTPUTS] != list(range(self._out0, self._out1)):
            raise RuntimeError("outputs must have consecutive value references")  # table invariant
        self._energy_vr = ix.get("energy")
        self._real_vrs = frozenset(k for k, t in enumerate(self._type) if t == "Real")
        self._tunable = frozenset(k for k, v in enumerate(table) if v.variability == "tunable")
        self._tuned = False  # a tunable parameter changed after initialization: applied at the next step
        self._preview_key = None  # the values the initialization-mode outputs were computed from
        self._initialized = False
        self._error: str | None = None  # bad parameters: every step discards
        self._pending: list[str] = []  # rejected sets: the next step discards once
        self._engine: ModalEngine | None = None
        self._motion: Joint1Motion | None = None
        self._motion_mode = 0
        self._envelope_warned = False
        self._spec = None
        self._time = 0.0
        self._geom = None
        self._fcache = [0.0] * _vars.MAX_MODES
        self._t1cache = (None, 1.0, 0.0)
        self._lim2 = (0.0, math.pi)
        self._set_input_limits()

    def _set_input_limits(self) -> None:
        """Quick accept ranges of the inputs (a value outside gets the detailed check)."""
        big = 1e300
        self._input_limits = dict(zip(self._in, ((-big, big), self._lim2, THETA3_LIMITS,
                                                 (-big, big), (-big, big), (-big, big), (-big, big))))

    @staticmethod
    def _default(var):
        if var.start is not None:
            return var.start
        return 0.0 if var.type == "Real" else (0 if var.type == "Integer" else False)

    # --- variable access -------------------------------------------------------------------
    def _value(self, vr: int):
        if not self._initialized and self._out0 <= vr < self._out1:
            self._preview()
        if vr == self._energy_vr:
            return self._engine.energy() if self._engine is not None else 0.0
        return self._v[vr]

    def _set_value(self, vr: int, value) -> None:
        kind = self._kind[vr]
        name = self._table[vr].name
        if kind == _INPUT:
            self._v[vr] = value
            self._check_input_now(vr)
        elif kind == _PARAM:
            if self._initialized and vr not in self._tunable:
                self._reject(f"{name} is a fixed parameter: it can only be set before "
                             f"fmi2ExitInitializationMode (value {value!r} ignored; reset the instance to change it)")
                return
            msg = self._static_problem(name, value)
            if msg is not None:
                if self._initialized:  # a tunable parameter: the model keeps its value, the next step discards once
                    self._reject(f"{msg} (value refused: the model keeps {name} = {self._v[vr]!r})")
                elif self._error is None:
                    self._error = f"bad parameter: {msg}"
                    self.log(f"{self._error} (value refused: the instance cannot run until it is reset)",
                             Fmi2Status.error)
                else:
                    self.log(f"bad parameter: {msg} (value refused)", Fmi2Status.error)
                return
            if self._initialized and name == "K1" and (float(value) > 0.0) != (float(self._v[vr]) > 0.0):
                self._reject(f"K1 = {value!r} N.m/rad is not allowed during a run here: K1 = 0 is the free joint, "
                             f"another model (its rigid mode, no static correction); K1 can change between "
                             f"positive values (the model keeps K1 = {self._v[vr]!r}; reset the instance to change it)")
                return
            self._v[vr] = value
            if self._initialized:
                self._tuned = True
        else:
            self._reject(f"{name} is an {self._table[vr].causality}: it cannot be set (value {value!r} ignored)")

    def _reject(self, msg: str) -> None:
        self._pending.append(msg)
        self.log(msg, Fmi2Status.error)

    def _check_input_now(self, vr: int) -> None:
        msg = self._input_problem(vr)
        if msg is not None:
            self.log(msg + " (the next step will be discarded unless it is corrected)", Fmi2Status.error, ANNOUNCE)

    def _bad_vr(self, vr, expected: str) -> bool:
        if not (isinstance(vr, int) and 0 <= vr < len(self._type)):
            self.log(f"value reference {vr!r} does not exist (0..{len(self._type) - 1})", Fmi2Status.error)
            return True
        if self._type[vr] != expected:
            self.log(f"value reference {vr} ({self._table[vr].name}) is a {self._type[vr]}, not a {expected}",
                     Fmi2Status.error)
            return True
        return False

    def get_real(self, vrs):
        if not self._real_vrs.issuperset(vrs):
            return [float("nan") if self._bad_vr(vr, "Real") else float(self._value(vr)) for vr in vrs]
        v = self._v
        if self._energy_vr in vrs or not self._initialized:
            return [self._value(vr) for vr in vrs]
        return [v[vr] for vr in vrs]

    def set_real(self, vrs, values):
        lim = self._input_limits
        v = self._v
        for vr, x in zip(vrs, values):
            b = lim.get(vr)
            if b is not None:  # an input: store it, and log at once if it is out of range or not finite
                v[vr] = x
                if not b[0] <= x <= b[1]:
                    self._check_input_now(vr)
            elif not self._bad_vr(vr, "Real"):
                self._set_value(vr, x)

    def get_integer(self, vrs):
        return [0 if self._bad_vr(vr, "Integer") else int(self._v[vr]) for vr in vrs]

    def set_integer(self, vrs, values):
        for vr, x in zip(vrs, values):
            if not self._bad_vr(vr, "Integer"):
                self._set_value(vr, int(x))

    def get_boolean(self, vrs):
        return [False if self._bad_vr(vr, "Boolean") else bool(self._v[vr]) for vr in vrs]

    def set_boolean(self, vrs, values):
        for vr, x in zip(vrs, values):
            if not self._bad_vr(vr, "Boolean"):
                self._set_value(vr, bool(x))

    def get_string(self, vrs):
        for vr in vrs:
            self.log(f"value reference {vr!r} is not a String (this FMU has none)", Fmi2Status.error)
        return ["" for _ in vrs]

    def set_string(self, vrs, values):
        for vr in vrs:
            self.log(f"value reference {vr!r} is not a String (this FMU has none)", Fmi2Status.error)

    # --- model description -----------------------------------------------------------------
    def to_xml(self, model_options=None):
        """pythonfmu's model description plus units, bounds, unit definitions and initial unknowns."""
        root = super().to_xml({} if model_options is None else model_options)
        return _vars.annotate_model_description(root, self._table)

    # --- validation ------------------------------------------------------------------------
    def _param(self, name: str):
        return self._v[self._index[name]]

    def _range_msg(self, name: str, value, lo, hi, extra: str = "") -> str:
        var = self._table[self._index[name]]
        u = _unit(var)
        return f"{name} = {value!r}{u} is out of range: it must lie in [{lo:.6g}, {hi:.6g}]{u}{extra}"

    def _static_problem(self, name: str, x) -> str | None:
        """A message if parameter ``name`` = ``x`` is outside its static range (known without the other
        parameters), else None. The same texts as :meth:`_build_spec`'s."""
        var = self._table[self._index[name]]
        u = _unit(var)
        if name == "joint":
            return None if x in (0, 1) else (f"joint = {x!r} is out of range: it must be 0 (clamped) or 1 "
                                              "(pinned-spring)")
        if name == "joint1_motion":
            return None if x in _vars.JOINT1_MOTION else (f"joint1_motion = {x!r} is out of range: it must be 0 "
                                                           "(theta1 samples) or 1 (inputs omega1 and alpha1)")
        if name == "n_modes":
            return None if var.min <= x <= var.max else (f"n_modes = {x!r} is out of range: it must be an integer "
                                                          f"in [{var.min}, {var.max}]")
        if var.type != "Real":
            return None
        if name == "K1":
            return None if (math.isfinite(x) and x >= 0.0) else (
                f"K1 = {x!r} N.m/rad is not allowed: it must be finite and >= 0 (a negative stiffness has no "
                "equilibrium)")
        if name in _vars.ARM_PARAMETER_FIELDS:
            if not math.isfinite(x):
                return f"{name} = {x!r}{u} is not allowed: it must be a finite number"
            if name in _vars.POSITIVE_FIELDS and not x > 0.0:
                return f"{name} = {x!r}{u} is not allowed: it must be > 0"
            if var.min is not None and x < var.min:
                return f"{name} = {x!r}{u} is not allowed: it must be >= {var.min:g}"
            return None
        if name == "damping_ratio":
            return None if 0.0 <= x <= MAX_DAMPING_RATIO else self._range_msg(name, x, 0.0, MAX_DAMPING_RATIO)
        if name in ("gauge_x2", "gauge_x3", "gauge_x2_shear"):  # the upper bound (L2 or L3) is checked at exit
            Lname = "L3" if name == "gauge_x3" else "L2"
            return None if (math.isfinite(x) and x >= 0.0) else self._range_msg(
                name, x, 0.0, self._param(Lname), f" (0..{Lname})")
        if name in ("gauge_r2", "gauge_r3", "gauge_r2_shear"):
            return None if (math.isfinite(x) and x >= 0.0) else (
                f"{name} = {x!r} m is not allowed: it must be finite and >= 0")
        if name == "config_grid_step":
            return None if var.min <= x <= var.max else self._range_msg(name, x, var.min, var.max)
        if name == "g":
            return None if (math.isfinite(x) and 0.0 < x <= _vars.MAX_GRAVITY) else (
                f"g = {x!r} m/s2 is not allowed: it must be > 0 and <= {_vars.MAX_GRAVITY:g} m/s2 (gravity = false "
                "switches gravity off)")
        return None

    #: The joint-1 type parameter and how the theta2 message names the pinned joint 1.
    _JOINT1 = ("joint", "the pinned-spring joint (joint = 1)")

    def _gauges(self, params) -> Gauges:
        """The gauge parameters, checked against the links' lengths (raises ValueError naming the parameter)."""
        g = self._param
        gx = {}
        for name, L, Lname in (("gauge_x2", params.L2, "L2"), ("gauge_x3", params.L3, "L3"),
                               ("gauge_x2_shear", params.L2, "L2")):
            x = g(name)
            if not (0.0 <= x <= L):
                raise ValueError(self._range_msg(name, x, 0.0, L, f" (0..{Lname})"))
            gx[name] = float(x)
        for name in ("gauge_r2", "gauge_r3", "gauge_r2_shear"):
            x = g(name)
            if not (math.isfinite(x) and x >= 0.0):
                raise ValueError(f"{name} = {x!r} m is not allowed: it must be finite and >= 0")
            gx[name] = float(x)
        return Gauges(x2=gx["gauge_x2"], r2=gx["gauge_r2"], x3=gx["gauge_x3"], r3=gx["gauge_r3"],
                      x2_shear=gx["gauge_x2_shear"], r2_shear=gx["gauge_r2_shear"])

    def _build_spec(self):
        """Validate the parameters; return (spec, damping_ratio, grid_step, joint1_motion) or raise ValueError."""
        g = self._param
        joint = g("joint")
        if joint not in (0, 1):
            raise ValueError(f"joint = {joint!r} is out of range: it must be 0 (clamped) or 1 (pinned-spring)")
        motion = g("joint1_motion")
        if motion not in _vars.JOINT1_MOTION:
            raise ValueError(f"joint1_motion = {motion!r} is out of range: it must be 0 (theta1 samples) or 1 "
                             "(inputs omega1 and alpha1)")
        K1 = g("K1")
        if not (math.isfinite(K1) and K1 >= 0.0):
            raise ValueError(f"K1 = {K1!r} N.m/rad is not allowed: it must be finite and >= 0 (a negative "
                             "stiffness has no equilibrium)")
        vals = {}
        for name in _vars.ARM_PARAMETER_FIELDS:
            x = g(name)
            var = self._table[self._index[name]]
            if not math.isfinite(x):
                raise ValueError(f"{name} = {x!r}{_unit(var)} is not allowed: it must be a finite number")
            if name in _vars.POSITIVE_FIELDS and not x > 0.0:
                raise ValueError(f"{name} = {x!r}{_unit(var)} is not allowed: it must be > 0")
            if var.min is not None and x < var.min:
                raise ValueError(f"{name} = {x!r}{_unit(var)} is not allowed: it must be >= {var.min:g}")
            vals[name] = float(x)
        params = ArmParameters(**vals)  # final authority (e.g. Jc0 + Jc_sin2 >= 0); its message names the field
        n_modes = g("n_modes")
        nv = self._table[self._index["n_modes"]]
        if not nv.min <= n_modes <= nv.max:
            raise ValueError(f"n_modes = {n_modes!r} is out of range: it must be an integer in [{nv.min}, {nv.max}]")
        zeta = g("damping_ratio")
        if not (0.0 <= zeta <= MAX_DAMPING_RATIO):
            raise ValueError(self._range_msg("damping_ratio", zeta, 0.0, MAX_DAMPING_RATIO))
        gauges = self._gauges(params)
        torsion, root_twist, static = bool(g("torsion")), bool(g("root_twist")), bool(g("static_correction"))
        if root_twist and (joint != 1 or not torsion):
            raise ValueError("root_twist = true is not allowed here: it needs the pinned-spring joint (joint = 1) "
                             "and torsion = true")
        step = g("config_grid_step")
        sv = self._table[self._index["config_grid_step"]]
        if not (sv.min <= step <= sv.max):
            raise ValueError(self._range_msg("config_grid_step", step, sv.min, sv.max))
        jt = PinnedSpring(K1=float(K1), root_twist=root_twist) if joint == 1 else Clamped()
        gravity = self._gravity(joint, K1, torsion)
        if static and joint == 1 and K1 == 0.0:
            self.log("static_correction is not available with a free joint (K1 = 0): the model runs without it",
                     Fmi2Status.warning)
        spec = ModelSpec(params, jt, int(n_modes), torsion, gauges, static, gravity=gravity)
        return spec, float(zeta), float(step), int(motion)

    def _gravity(self, joint: int, K1: float, torsion: bool) -> float:
        """The gravitational acceleration of the model (0.0 with gravity = false), checked against the
        other parameters (raises ValueError naming them)."""
        if not bool(self._param("gravity")):
            return 0.0
        g = self._param("g")
        msg = self._static_problem("g", g)
        if msg is not None:
            raise ValueError(msg)
        if not torsion:
            raise ValueError("gravity = true is not allowed with torsion = false: the weights' in-plane moment couples "
                             "link 2's bending with its twist, so the gravity model needs torsion = true")
        if joint == 1 and K1 == 0.0:
            raise ValueError("gravity = true is not allowed with a free joint (joint = 1, K1 = 0): a free joint has no "
                             "static equilibrium under load, and the gravity model's static correction needs one; "
                             "give the servo a stiffness K1 > 0, clamp the joint (joint = 0), or set gravity = false")
        return float(g)

    def _input_problem(self, vr: int) -> str | None:
        """A message if input ``vr``'s current value is not accepted, else None."""
        var = self._table[vr]
        x = self._v[vr]
        name = var.name
        if not isinstance(x, float) or not math.isfinite(x):
            return f"{name} = {x!r}{_unit(var)} is not allowed: it must be a finite number"
        if not -_BIG <= x <= _BIG:
            return self._range_msg(name, x, -_BIG, _BIG)
        if name == "theta3" and not (THETA3_LIMITS[0] <= x <= THETA3_LIMITS[1]):
            return self._range_msg(name, x, *THETA3_LIMITS)
        if name == "theta2":
            if not (0.0 <= x <= math.pi):
                return self._range_msg(name, x, 0.0, math.pi)
            param, words = self._JOINT1
            if self._param(param) == 1 and math.sin(x) < SIN_THETA2_MIN:
                lo, hi = theta2_limits(PinnedSpring(K1=1.0))
                return (f"theta2 = {x!r} rad is not allowed with {words}: sin(theta2) = "
                        f"{math.sin(x):.3g} must be >= {SIN_THETA2_MIN:g}, i.e. theta2 in [{lo:.6g}, {hi:.6g}] rad "
                        "(the joint moment is EI2 sin(theta2) y2''(0))")
        return None

    # --- FMI life cycle --------------------------------------------------------------------
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._time = float(start_time)

    def exit_initialization_mode(self):
        key = self._key()
        if self._error is None and self._engine is not None and key == self._preview_key:
            self._initialized = True  # the model of the initialization-mode outputs is this one
            self._preview_key = None
            return
        self._initialized = True
        self._preview_key = None
        self._engine = None
        self._prepare()

    def _key(self) -> tuple:
        return tuple(self._v[:self._out0]) + tuple(self._v[self._out1:])

    def _preview(self) -> None:
        """Initialization Mode: compute the initial outputs from the current values (once per change)."""
        key = self._key()
        if key == self._preview_key:
            return
        self._preview_key = key
        self._engine = None
        self._prepare()

    def _prepare(self) -> None:
        """Validate the parameters and inputs, build the model and write the initial outputs."""
        if self._error is not None:
            if self._initialized:
                self.log(self._error + " (every step will be discarded; reset the instance)", Fmi2Status.error)
            self._no_outputs()
            return
        try:
            self._spec, self._zeta, self._grid_step, self._motion_mode = self._build_spec()
        except (ValueError, TypeError) as exc:
            if not self._initialized:  # Initialization Mode: reported at fmi2ExitInitializationMode
                self._no_outputs()
                return
            self._error = f"bad parameter: {exc}"
            self.log(self._error + " (every step will be discarded; reset the instance)", Fmi2Status.error)
            self._no_outputs()
            return
        except Exception as exc:  # never let an exception become fmi2Fatal
            if not self._initialized:
                self._no_outputs()
                return
            self._error = f"internal error while reading the parameters: {exc!r}"
            self.log(self._error, Fmi2Status.error)
            self._no_outputs()
            return
        self._lim2 = theta2_limits(self._spec.joint)
        self._set_input_limits()
        problems = [m for m in (self._input_problem(vr) for vr in self._in) if m]
        if problems:
            if self._initialized:
                for m in problems:
                    self.log(m + " (the model is built at the first step with valid inputs)", Fmi2Status.error,
                             ANNOUNCE)
            self._no_outputs()
            return
        self._start_engine()

    def _no_outputs(self) -> None:
        """Outputs of an instance without a model: 0.0 (never NaN; no step runs without a model)."""
        self._v[self._out0:self._out1] = [0.0] * (self._out1 - self._out0)

    def _start_engine(self) -> bool:
        v = self._v
        t2, t3 = v[self._in[1]], v[self._in[2]]
        try:
            self._engine = ModalEngine(self._spec, t2, t3, damping_ratio=self._zeta, grid_step=self._grid_step)
        except Exception as exc:  # e.g. a configuration the solver cannot handle
            self.log(f"the model cannot be built at theta2 = {t2!r}, theta3 = {t3!r} rad: {exc}", Fmi2Status.error,
                     ANNOUNCE)
            self._engine = None
            return False
        i = self._in
        self._motion = Joint1Motion(v[i[0]], t2, t3)
        self._envelope_warned = False
        self._config_changed()
        alpha = v[i[6]] if self._motion_mode == 1 else 0.0
        if self._motion_mode == 1:
            self._motion.rate_end = self._motion.rate = v[i[5]]
        u = [v[i[3]], v[i[4]], alpha, 0.0, 0.0]
        self._write_outputs(self._engine.outputs(u), u)
        self._drain()
        return True

    def _config_changed(self) -> None:
        eng = self._engine
        p = self._spec.params
        self._envelope_limit = ENVELOPE_RATIO * (p.L2 + p.L3)
        a3 = eng.t2 - eng.t3
        self._geom = (p.L2 * math.sin(eng.t2) + p.L3 * math.sin(a3), p.L2 * math.cos(eng.t2) + p.L3 * math.cos(a3))
        f = eng.frequencies_hz.tolist()
        self._fcache = f + [0.0] * (_vars.MAX_MODES - len(f))  # f1..f30: 0 beyond n_modes

    def _write_outputs(self, y, u) -> None:
        m = self._motion
        t1 = m.theta_end  # the reference angle at the outputs' time
        tc = self._t1cache
        if tc[0] != t1:
            tc = self._t1cache = (t1, math.cos(t1), math.sin(t1))
        r, z = self._geom
        ys = y.tolist()
        d = ys[0]
        vel, acc = self._engine.tip_rates(u)
        self._v[self._out0:self._out1] = ys + [t1 + ys[1], m.rate_end + self._engine.joint_rate(),
                                               r * tc[1] - d * tc[2], r * tc[2] + d * tc[1], z, vel, acc] + self._fcache
        if not self._envelope_warned and abs(ys[6]) > self._envelope_limit:
            self._envelope_warned = True
            p = self._spec.params
            ratio = abs(ys[6]) / (p.L2 + p.L3)
            self.log(f"the elastic tip deflection reached {abs(ys[6]):.4g} m, {100 * ratio:.3g} percent of the arm's length "
                     f"L2 + L3: beyond about {100 * ENVELOPE_RATIO:g} percent the linear model deviates from the geometrically "
                     f"exact arm by more than 1 percent (about 0.5 (d/L)^2 = {50 * ratio * ratio:.2g} percent here); the results "
                     "are qualitative from here on", Fmi2Status.warning)

    def _drain(self) -> None:
        msgs = self._engine.grid.messages
        while msgs:
            self.log(msgs.pop(0), Fmi2Status.warning)

    def do_step(self, current_time, step_size):
        eng = self._engine
        v = self._v
        i = self._in
        t1, t2, t3, tau, F, w1, a1 = v[i[0]], v[i[1]], v[i[2]], v[i[3]], v[i[4]], v[i[5]], v[i[6]]
        lo2, hi2 = self._lim2
        if (eng is None or self._pending or self._tuned or not (
                -_BIG <= t1 <= _BIG and lo2 <= t2 <= hi2 and -math.pi <= t3 <= math.pi
                and -1e300 < tau < 1e300 and -1e300 < F < 1e300 and -1e300 < w1 < 1e300 and -1e300 < a1 < 1e300
                and 0.0 < step_size < 1e300)):
            if not self._step_allowed(step_size):
                return False
            eng = self._engine
        try:
            m = self._motion
            before = None
            if self._spec.gravity and (t2 != eng.t2 or t3 != eng.t3):  # a move may meet an unstable node
                before = (m.get_state(), eng.get_state())
            if self._motion_mode == 0:
                ld = m.samples(t1, t2, t3, step_size)
            else:
                ld = m.rates(t1, t2, t3, step_size, w1, a1)
            if ld.impulse != 0.0:  # the jump happened in the model of the last step: before moving
                eng.impulse(ld.impulse, ld.elapsed)
            if t2 != eng.t2 or t3 != eng.t3:
                if before is not None:
                    if not self._move_with_gravity(eng, m, t2, t3, before, current_time):
                        return False
                else:
                    eng.set_configuration(t2, t3)
                self._config_changed()
                if eng.grid.messages:
                    self._drain()
            u = (tau, F, ld.alpha1, ld.coriolis2, ld.coriolis3)
            self._write_outputs(eng.advance(step_size, u, ld.alpha1_feedthrough), u)
        except Exception as exc:  # never let an exception become fmi2Fatal
            self.log(f"internal error in the step from t = {current_time!r} s: {exc!r}", Fmi2Status.error)
            return False
        self._time = current_time + step_size
        return True

    def _move_with_gravity(self, eng, motion, t2, t3, before, current_time) -> bool:
        """Move the configuration of a gravity model; where the weights' preload makes a node on the way
        statically unstable (or too large for a link), restore the step's start (``before``: the joint
        motion's and the engine's states) and discard the step."""
        try:
            eng.set_configuration(t2, t3)
            return True
        except ValueError as exc:  # solve_modes' own message: the preload, the angles, the joint
            reason = str(exc)
        motion.set_state(before[0])
        eng.set_state(before[1])
        self.log(f"step discarded: with gravity = true the model cannot move from theta2 = {eng.t2!r}, theta3 = "
                 f"{eng.t3!r} rad to theta2 = {t2!r}, theta3 = {t3!r} rad at t = {current_time!r} s: {reason} "
                 "(the state is kept at the step's start)", Fmi2Status.discard)
        return False

    def _step_allowed(self, step_size) -> bool:
        """Slow path of :meth:`do_step`: log why the step is discarded, or build a missing model."""
        if self._pending:
            for m in self._pending:
                self.log(f"step discarded: {m}", Fmi2Status.discard)
            self._pending.clear()
            return False
        if self._error is not None:
            self.log(f"step discarded: {self._error}", Fmi2Status.discard)
            return False
        if not self._initialized:
            self.log("step discarded: fmi2DoStep before fmi2ExitInitializationMode", Fmi2Status.discard)
            return False
        problems = [m for m in (self._input_problem(vr) for vr in self._in) if m]
        if not (isinstance(step_size, float) and math.isfinite(step_size) and step_size > 0.0):
            problems.append(f"communication step size = {step_size!r} s is not allowed: it must be finite and > 0")
        if problems:
            for m in problems:
                self.log(f"step discarded: {m}", Fmi2Status.discard)
            return False
        if self._engine is None:
            return self._start_engine()
        if self._tuned:  # damping_ratio changed: same modes, new step coefficients, the modal state carried
            self._tuned = False
            self._zeta = float(self._param("damping_ratio"))
            self._engine.zeta = self._zeta
            self._engine._M = None
            joint = self._spec.joint
            K1 = float(self._param("K1"))
            if isinstance(joint, PinnedSpring) and K1 != joint.K1:  # other modes: a new grid here, the state projected
                spec = dataclasses.replace(self._spec, joint=PinnedSpring(K1=K1, root_twist=joint.root_twist))
                try:
                    self._engine = self._engine.retuned(spec)
                except ValueError as exc:  # e.g. a preload the new K1 cannot hold: the model keeps the old K1
                    self._v[self._index["K1"]] = joint.K1
                    self.log(f"step discarded: the modes for K1 = {K1!r} N.m/rad cannot be built at theta2 = "
                             f"{self._engine.t2!r}, theta3 = {self._engine.t3!r} rad: {exc} (the model keeps "
                             f"K1 = {joint.K1!r})", Fmi2Status.discard)
                    return False
                self._spec = spec
                self._config_changed()
        return True

    # --- FMU state -------------------------------------------------------------------------
    def _get_fmu_state(self):
        eng = self._engine
        return {
            "values": list(self._v),
            "initialized": self._initialized,
            "error": self._error,
            "pending": list(self._pending),
            "time": self._time,
            "tuned": self._tuned,
            "engine": None if eng is None else {"origin": list(eng.origin), "state": eng.get_state(),
                                                "motion": self._motion.get_state(),
                                                "envelope_warned": self._envelope_warned},
        }

    def _set_fmu_state(self, state):
        try:
            self._restore(state)
        except Exception as exc:  # never let an exception become fmi2Fatal
            self._error = f"the FMU state could not be restored: {exc!r}"
            self.log(self._error, Fmi2Status.error)

    def _restore(self, state) -> None:
        values = list(state["values"])
        if len(values) != len(self._table):
            raise ValueError(f"the state has {len(values)} values, this FMU {len(self._table)} variables")
        self._v = values
        self._initialized = bool(state["initialized"])
        self._error = state["error"]
        self._pending = list(state["pending"])
        self._time = float(state["time"])
        self._tuned = False  # the restored damping_ratio is applied below
        self._preview_key = None
        es = state["engine"]
        if not self._initialized or self._error is not None:
            self._engine = None
            return
        self._spec, self._zeta, self._grid_step, self._motion_mode = self._build_spec()
        self._lim2 = theta2_limits(self._spec.joint)
        self._set_input_limits()
        if es is None:
            self._engine = None
            return
        origin = (float(es["origin"][0]), float(es["origin"][1]))
        eng = self._engine
        if eng is None or eng.spec != self._spec or eng.origin != origin or eng.grid_step != self._grid_step:
            eng = self._engine = ModalEngine(self._spec, *origin, damping_ratio=self._zeta, grid_step=self._grid_step)
        eng.zeta = self._zeta  # damping_ratio is tunable: the same modes, the step coefficients rebuilt below
        eng.set_state(es["state"])
        self._motion = Joint1Motion(0.0, 0.0, 0.0)
        self._motion.set_state(es["motion"])
        self._envelope_warned = bool(es["envelope_warned"])
        self._config_changed()
        self._t1cache = (None, 1.0, 0.0)


load_table()  # at import, while the FMU's resources are certainly on disk
