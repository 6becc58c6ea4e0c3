"""The FlexArm3D FMI 2.0 co-simulation slave (pythonfmu): both vibration planes, three joints, gravity.

:class:`FlexArm3DBase` is FlexArmHorizontal's slave (:class:`fmu.slave.FlexArmHorizontalBase`) with the
3-D variable table (:mod:`fmu.variables3d`) and the 3-D arm stepped by :class:`fmu.engine3d.Arm3DStepper`.
It keeps the horizontal FMU's status discipline by inheriting its FMI layer (variable access, the
refusal of bad parameters when set, Initialization-Mode outputs, the discard of a step after a bad
input, no exception out of an FMI call, no NaN output) and adds only what the 3-D model needs: the
checks of its parameters and inputs, the model build, the step and the FMU state.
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

from . import variables as _vars
from . import variables3d as _v3
from ._modal import MAX_DAMPING_RATIO, ArmParameters, Clamped, PinnedSpring, SpringHinge
from .engine import THETA3_LIMITS, theta2_limits
from .engine3d import Arm3DStepper, Spec3D
from .slave import _BIG, _KIND, _TYPES, ANNOUNCE, ENVELOPE_RATIO, FlexArmHorizontalBase, _unit

__all__ = ["FlexArm3DBase", "load_table"]

_TABLE: list = []


def load_table() -> tuple:
    """The FlexArm3D variable table: the one a build resolved into ``variables.json`` next to this module
    (inside an FMU), else :func:`fmu.variables3d.variable_table` with the "paper" preset. Read once per process."""
    if not _TABLE:
        resolved = Path(__file__).with_name("variables.json")
        if resolved.is_file():
            _TABLE.append(_vars.table_from_dicts(json.loads(resolved.read_text(encoding="utf-8"))))
        elif (__package__ or "").startswith("flexarm_fmu_"):  # inside an FMU: never fall back on the host's modal
            raise RuntimeError(f"{resolved} is missing: the FMU is incomplete")
        else:
            _TABLE.append(_v3.variable_table())
    return _TABLE[0]


_JOINTS = {"joint1": "0 (clamped) or 1 (pinned-spring)", "joint2": "0 (clamped) or 1 (servo spring K2)",
           "joint3": "0 (clamped) or 1 (servo spring K3)"}


class FlexArm3DBase(FlexArmHorizontalBase):
    """FMI 2.0 co-simulation slave of the 3-D flexible arm (horizontal and vertical planes, coupled by joint 1).

    Variables are those of :func:`fmu.variables3d.variable_table`, value references in table order.
    Parameters are read at ``fmi2ExitInitializationMode`` (``damping_ratio`` is tunable); the
    configuration then (theta2, theta3) is the origin of the configuration grid. The arm starts at
    rest (with gravity: at rest in its sag); the inputs act from the first step.
    """

    author = "flexarm"
    description = ("3-D vibration of a two-link flexible arm: horizontal (bending-torsion) and vertical (in-plane) "
                   "exact system modes, coupled by joint 1's rotation; three joints, joint motion, gravity")
    version = "0.1.0"
    license = "MIT"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=2.0, step_size=1e-3)

    def __init__(self, **kwargs):
        Fmi2Slave.__init__(self, **kwargs)  # not FlexArmHorizontalBase's: it registers the horizontal table
        self.modelName = _v3.MODEL_NAME
        table = load_table()
        self._table = table
        self._index = {v.name: k for k, v in enumerate(table)}
        self._kind = [_KIND[v.causality] for v in table]
        self._type = [v.type for v in table]
        self._v = [self._default(v) for v in table]
        for k, var in enumerate(table):
            self.register_variable(_TYPES[var.type](
                var.name,
                causality=Fmi2Causality[var.causality],
                variability=Fmi2Variability[var.variability],
                initial=Fmi2Initial[var.initial] if var.initial else None,
                description=var.description,
                getter=partial(self._value, k),
                setter=partial(self._set_value, k),
            ))
        ix = self._index
        self._in = tuple(ix[n] for n in _v3.INPUTS)
        self._out0 = ix[_v3.OUTPUTS[0]]
        self._out1 = ix[_v3.OUTPUTS[-1]] + 1
        if [ix[n] for n in _v3.OUTPUTS] != list(range(self._out0, self._out1)):
            raise RuntimeError("outputs must have consecutive value references")  # table invariant
        self._energy_vr = ix.get("energy")
        self._real_vrs = frozenset(k for k, t in enumerate(self._type) if t == "Real")
        self._tunable = frozenset(k for k, v in enumerate(table) if v.variability == "tunable")
        self._tuned = False
        self._preview_key = None
        self._initialized = False
        self._error: str | None = None
        self._pending: list[str] = []
        self._engine = None  # the stepper's Engine3D (energy, grid messages)
        self._stepper: Arm3DStepper | None = None
        self._motion_mode = 0
        self._g = 0.0
        self._envelope_warned = False
        self._spec = None
        self._time = 0.0
        self._freqs = [0.0] * (2 * _v3.MAX_MODES)
        self._lim2 = (0.0, math.pi)
        self._set_input_limits()

    def _set_input_limits(self) -> None:
        lim = {vr: (-_BIG, _BIG) for vr in self._in}
        lim[self._in[1]] = self._lim2
        lim[self._in[2]] = THETA3_LIMITS
        self._input_limits = lim

    # --- validation ------------------------------------------------------------------------
    def _static_problem(self, name: str, x) -> str | None:
        """A message if parameter ``name`` = ``x`` is outside its static range, else None."""
        var = self._table[self._index[name]]
        u = _unit(var)
        if name in _JOINTS:
            return None if x in (0, 1) else f"{name} = {x!r} is out of range: it must be {_JOINTS[name]}"
        if name == "joint_motion":
            return None if x in _v3.JOINT_MOTION else (f"joint_motion = {x!r} is out of range: it must be 0 "
                                                        "(joint-angle samples) or 1 (inputs omega1..alpha3)")
        if name == "n_modes_vertical":
            return None if var.min <= x <= var.max else (f"n_modes_vertical = {x!r} is out of range: it must be an "
                                                          f"integer in [{var.min}, {var.max}]")
        if var.type != "Real":
            return super()._static_problem(name, x)  # n_modes; Booleans have no range
        if name in ("K2", "K3"):
            return None if (math.isfinite(x) and 0.0 <= x <= _v3.MAX_HINGE_STIFFNESS) else (
                f"{name} = {x!r} N.m/rad is not allowed: it must be finite and in [0, {_v3.MAX_HINGE_STIFFNESS:g}] "
                "(0: a free hinge; a negative stiffness has no equilibrium; stiffer: use the clamped joint)")
        if name == "g":
            return None if (math.isfinite(x) and x >= 0.0) else (
                f"g = {x!r} m/s2 is not allowed: it must be finite and >= 0")
        if name in _v3.VERTICAL_PARAMETER_FIELDS:
            if not math.isfinite(x):
                return f"{name} = {x!r}{u} is not allowed: it must be a finite number"
            if name in _v3.POSITIVE_FIELDS and not x > 0.0:
                return f"{name} = {x!r}{u} is not allowed: it must be > 0"
            if x < 0.0:
                zero = " (0: equal to " + name[:3] + ")" if name in ("EI2v", "EI3v") else ""
                return f"{name} = {x!r}{u} is not allowed: it must be >= 0{zero}"
            return None
        return super()._static_problem(name, x)

    _JOINT1 = ("joint1", "the pinned-spring joint 1 (joint1 = 1)")

    def _build_spec(self):
        """Validate the parameters; return (spec, damping_ratio, grid_step, joint_motion) or raise ValueError.

        Also sets ``self._g`` (the gravitational acceleration in use, 0 without gravity).
        """
        g = self._param
        for name in ("joint1", "joint2", "joint3", "joint_motion", "n_modes", "n_modes_vertical", "K1", "K2", "K3",
                     "g", "damping_ratio", "config_grid_step", *_v3.ARM_PARAMETER_FIELDS):
            msg = self._static_problem(name, g(name))
            if msg is not None:
                raise ValueError(msg)
        vals = {name: float(g(name)) for name in _v3.ARM_PARAMETER_FIELDS}
        for name in ("EI2v", "EI3v"):
            if vals[name] == 0.0:
                vals[name] = None  # equal to EI2 / EI3
        params = ArmParameters(**vals)  # final authority (e.g. Jc0 + Jc_sin2 >= 0); its message names the field
        gauges = self._gauges(params)
        j1, j2, j3 = g("joint1"), g("joint2"), g("joint3")
        K1, K2, K3 = float(g("K1")), float(g("K2")), float(g("K3"))
        free = [f"{k} = 0 (joint{k[1]} = 1)" for k, j, K in (("K1", j1, K1), ("K2", j2, K2), ("K3", j3, K3))
                if j == 1 and K == 0.0]
        gravity = bool(g("gravity"))
        if gravity and free:
            raise ValueError(f"gravity = true is not allowed with a free joint ({', '.join(free)}): a free joint has "
                             "no static equilibrium under the weights (the arm would fall); give it a servo stiffness "
                             "> 0, clamp it, or set gravity = false")
        static = bool(g("static_correction"))
        if static and free:
            self.log(f"static_correction is not available in a plane with a free joint ({', '.join(free)}): that "
                     "plane runs without it", Fmi2Status.warning)
        spec = Spec3D(params, PinnedSpring(K1=K1) if j1 == 1 else Clamped(),
                      SpringHinge(K=K2) if j2 == 1 else Clamped(), SpringHinge(K=K3) if j3 == 1 else Clamped(),
                      n_horizontal=int(g("n_modes")), n_vertical=int(g("n_modes_vertical")),
                      torsion=bool(g("torsion")), gauges=gauges, static_correction=static)
        self._g = float(g("g")) if gravity else 0.0
        if gravity and bool(g("gravity_stiffness")) and self._g > 0.0:  # the modes about the weights' static state
            spec = dataclasses.replace(spec, gravity=self._g)
        self._second_order = bool(g("tip_second_order"))
        return spec, float(g("damping_ratio")), float(g("config_grid_step")), int(g("joint_motion"))

    # --- the model -------------------------------------------------------------------------
    def _start_engine(self) -> bool:
        v = self._v
        i = self._in
        t1, t2, t3 = v[i[0]], v[i[1]], v[i[2]]
        try:
            st = Arm3DStepper(self._spec, t1, t2, t3, damping_ratio=self._zeta, grid_step=self._grid_step,
                              g=self._g, joint_motion=self._motion_mode, second_order=self._second_order)
        except Exception as exc:  # e.g. a configuration or joint set the solver cannot handle
            self.log(f"the model cannot be built at theta2 = {t2!r}, theta3 = {t3!r} rad: {exc}", Fmi2Status.error,
                     ANNOUNCE)
            self._stepper = self._engine = None
            return False
        if self._motion_mode == 1:  # the host's start rates: the arm moves rigidly at them, elastically at rest
            st.motion1.rate = st.motion1.rate_end = v[i[9]]
            st.motion23.rate2, st.motion23.rate3 = v[i[11]], v[i[13]]
        self._stepper, self._engine = st, st.engine
        self._envelope_warned = False
        self._config_changed()
        self._write_outputs(st.outputs())
        self._drain()
        return True

    def _config_changed(self) -> None:
        p = self._spec.params
        self._envelope_limit = ENVELOPE_RATIO * (p.L2 + p.L3)
        f = self._engine.frequencies_hz.tolist()
        nh, m = self._spec.n_horizontal, _v3.MAX_MODES
        fh, fv = f[:nh], f[nh:]
        self._freqs = fh + [0.0] * (m - len(fh)) + fv + [0.0] * (m - len(fv))  # 0 beyond the mode counts

    def _write_outputs(self, y: dict) -> None:
        vals = list(y.values())
        self._v[self._out0:self._out1] = vals + self._freqs
        if not self._envelope_warned:
            d = math.sqrt(vals[0] * vals[0] + vals[1] * vals[1] + vals[2] * vals[2])
            if d > self._envelope_limit:
                self._envelope_warned = True
                p = self._spec.params
                ratio = d / (p.L2 + p.L3)
                self.log(f"the elastic tip displacement reached {d:.4g} m, {100 * ratio:.3g} percent of the arm's "
                         f"length L2 + L3: beyond about {100 * ENVELOPE_RATIO:g} percent the linear model deviates "
                         "from the geometrically exact arm by more than 1 percent; the results are qualitative from "
                         "here on", Fmi2Status.warning)

    def do_step(self, current_time, step_size):
        st = self._stepper
        v = self._v
        i = self._in
        x = [v[k] for k in i]
        t2 = x[1]
        lo2, hi2 = self._lim2
        if st is None or self._pending or self._tuned or not (
                lo2 <= t2 <= hi2 and -math.pi <= x[2] <= math.pi and 0.0 < step_size < 1e300
                and all(-_BIG <= a <= _BIG for a in x)):
            if not self._step_allowed(step_size):
                return False
            st = self._stepper
        try:
            eng = self._engine
            c2, c3 = eng.t2, eng.t3
            y = st.step(step_size, theta1=x[0], theta2=t2, theta3=x[2], tau1=x[3], tau2=x[4], tau3=x[5],
                        force=(x[6], x[7], x[8]), omega1=x[9], alpha1=x[10], omega2=x[11], alpha2=x[12],
                        omega3=x[13], alpha3=x[14])
            if eng.t2 != c2 or eng.t3 != c3:
                self._config_changed()
                if eng.grid.messages:
                    self._drain()
            self._write_outputs(y)
        except Exception as exc:  # never let an exception become fmi2Fatal
            self.log(f"internal error in the step from t = {current_time!r} s: {exc!r}", Fmi2Status.error)
            return False
        self._time = current_time + step_size
        return True

    # --- FMU state -------------------------------------------------------------------------
    def _get_fmu_state(self):
        st = self._stepper
        return {
            "values": list(self._v),
            "initialized": self._initialized,
            "error": self._error,
            "pending": list(self._pending),
            "time": self._time,
            "tuned": self._tuned,
            "stepper": None if st is None else {
                "origin": list(st.engine.origin), "state": st.get_state(), "envelope_warned": self._envelope_warned},
        }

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
        ss = state["stepper"]
        if not self._initialized or self._error is not None:
            self._stepper = self._engine = None
            return
        self._spec, self._zeta, self._grid_step, self._motion_mode = self._build_spec()
        self._lim2 = theta2_limits(self._spec.joint)
        self._set_input_limits()
        if ss is None:
            self._stepper = self._engine = None
            return
        origin = (float(ss["origin"][0]), float(ss["origin"][1]))
        st = self._stepper
        if (st is None or st.spec != self._spec or st.engine.origin != origin or st.g != self._g
                or st.engine.grid_step != self._grid_step or st.joint_motion != self._motion_mode
                or st.second_order != self._second_order):
            st = Arm3DStepper(self._spec, 0.0, *origin, damping_ratio=self._zeta, grid_step=self._grid_step,
                              g=self._g, joint_motion=self._motion_mode, second_order=self._second_order)
        eng = st.engine
        eng.zeta = self._zeta
        st.set_state(ss["state"])
        self._stepper, self._engine = st, eng
        self._envelope_warned = bool(ss["envelope_warned"])
        self._config_changed()


load_table()  # at import, while the FMU's resources are certainly on disk
