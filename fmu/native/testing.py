"""Helpers for tests and benchmarks of the native FMU: one build per process, ctypes access to the
solver inside its binary, and the plain C host program (compiled on demand) that runs it without Python."""

from __future__ import annotations

import atexit
import ctypes
import math
import shutil
import subprocess
import tempfile
import zipfile
from pathlib import Path

import numpy as np

from .build import MODEL_NAME, build_native_fmu

__all__ = ["native_fmu", "native_fmu3", "native_fmu3d", "native_fmu3d3", "Slave3", "native_unzipdir", "native_library", "NativeSolver", "NativeEngine", "NativeMotion",
           "NativeVerticalSolver", "vertical_config_struct", "VERTICAL_FIELDS", "N_VERTICAL_INPUTS", "N_VERTICAL_OUTPUTS",
           "VERTICAL_LOAD_FIELDS", "vertical_load_vector",
           "c_host",
           "run_c_host", "host_script", "wine_available", "win64_host", "run_wine_host", "windows_path", "config_struct", "gauges_vector", "load_vector", "HOST_SOURCE", "LOAD_FIELDS",
           "N_INPUTS", "N_OUTPUTS"]

#: Source of the plain C host program.
HOST_SOURCE = Path(__file__).resolve().parent / "host" / "fmu_host.c"

_CACHE: dict[str, object] = {}


def _tmp() -> Path:
    d = _CACHE.get("tmp")
    if d is None:
        d = Path(tempfile.mkdtemp(prefix="flexarm_native_test_"))
        atexit.register(shutil.rmtree, str(d), True)
        _CACHE["tmp"] = d
    return d


def native_fmu() -> Path:
    """Path of a ``FlexArmHorizontalNative.fmu`` built once per process (removed at exit)."""
    path = _CACHE.get("fmu")
    if path is None:
        path = _CACHE["fmu"] = build_native_fmu(_tmp() / "fmu")
    return path


def native_fmu3() -> Path:
    """Path of a ``FlexArmHorizontalNative3.fmu`` (FMI 3.0) built once per process (removed at exit)."""
    path = _CACHE.get("fmu3")
    if path is None:
        path = _CACHE["fmu3"] = build_native_fmu(_tmp() / "fmu3", fmi_version=3)
    return path


def native_fmu3d() -> Path:
    """Path of a ``FlexArm3DNative.fmu`` (the native 3-D FMU, FMI 2.0) built once per process (removed at exit)."""
    path = _CACHE.get("fmu3d")
    if path is None:
        path = _CACHE["fmu3d"] = build_native_fmu(_tmp() / "fmu3d", model="3d")
    return path


def native_fmu3d3() -> Path:
    """Path of a ``FlexArm3DNative3.fmu`` (the native 3-D FMU, FMI 3.0) built once per process (removed at exit)."""
    path = _CACHE.get("fmu3d3")
    if path is None:
        path = _CACHE["fmu3d3"] = build_native_fmu(_tmp() / "fmu3d3", model="3d", fmi_version=3)
    return path


class Slave3:
    """Drive one instance of an FMI 3.0 co-simulation FMU through fmpy's ``FMU3Slave``, with the interface of
    :class:`fmu.driver.Slave` (``set``/``get`` by name, ``step``, ``messages``, ``init_statuses``).

    ``step`` records fmi3DoStep's flags in ``last_flags`` = (eventHandlingNeeded, terminateSimulation,
    earlyReturn, lastSuccessfulTime) and raises fmpy's FMICallException on a status other than OK.
    """

    def __init__(self, fmu, start_values=None, *, instance_name: str = "arm", unzipdir=None,
                 initialize: bool = True):
        from fmpy import extract, read_model_description
        from fmpy.fmi3 import FMU3Slave

        self.model_description = md = read_model_description(str(fmu))
        self.variables = {v.name: v for v in md.modelVariables}
        self._own_dir = unzipdir is None
        self.unzipdir = extract(str(fmu)) if unzipdir is None else str(unzipdir)
        self.messages: list[tuple[int, str, str]] = []

        def _log(env, status, category, message):
            self.messages.append((int(status), category.decode(errors="replace"), message.decode(errors="replace")))

        self._log = _log
        self.fmu = FMU3Slave(guid=md.guid, unzipDirectory=self.unzipdir,
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=instance_name)
        self.fmu.instantiate(loggingOn=True, logMessage=_log)
        self.time = 0.0
        self.last_flags = None
        self._closed = False
        if initialize:
            self.initialize(start_values)

    def initialize(self, start_values=None, start_time: float = 0.0) -> None:
        """fmi3EnterInitializationMode, start values, fmi3ExitInitializationMode (statuses in ``init_statuses``)."""
        from fmpy.fmi1 import FMICallException

        self.fmu.enterInitializationMode(startTime=start_time)
        self.time = start_time
        self.init_statuses = []
        for name, value in (start_values or {}).items():
            try:
                self.set(**{name: value})
                self.init_statuses.append((f"set {name}", 0))
            except FMICallException as exc:
                self.init_statuses.append((f"set {name}", exc.status))
        try:
            self.fmu.exitInitializationMode()
            self.init_statuses.append(("exitInitializationMode", 0))
        except FMICallException as exc:
            self.init_statuses.append(("exitInitializationMode", exc.status))

    def vr(self, name: str) -> int:
        return self.variables[name].valueReference

    def set(self, **values) -> None:
        for name, value in values.items():
            var = self.variables[name]
            if var.type == "Float64":
                self.fmu.setFloat64([var.valueReference], [float(value)])
            elif var.type == "Int32":
                self.fmu.setInt32([var.valueReference], [int(value)])
            else:
                self.fmu.setBoolean([var.valueReference], [bool(value)])

    def get(self, *names):
        out = []
        for name in names:
            var = self.variables[name]
            if var.type == "Float64":
                out.append(self.fmu.getFloat64([var.valueReference])[0])
            elif var.type == "Int32":
                out.append(self.fmu.getInt32([var.valueReference])[0])
            else:
                out.append(self.fmu.getBoolean([var.valueReference])[0])
        return out[0] if len(out) == 1 else out

    def step(self, dt: float) -> None:
        """One ``fmi3DoStep`` of ``dt`` from the current time (the time advances to lastSuccessfulTime)."""
        from fmpy.fmi3 import fmi3Boolean, fmi3Float64

        flags = [fmi3Boolean(), fmi3Boolean(), fmi3Boolean(), fmi3Float64()]
        try:
            self.fmu.fmi3DoStep(self.fmu.component, self.time, dt, fmi3Boolean(True), *map(ctypes.byref, flags))
        finally:
            self.last_flags = tuple(f.value for f in flags)
        self.time = self.last_flags[3]

    def errors(self) -> list[str]:
        return [m for s, _, m in self.messages if s >= 2]

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        try:
            self.fmu.terminate()
        except Exception:
            pass
        self.fmu.freeInstance()
        if self._own_dir:
            shutil.rmtree(self.unzipdir, ignore_errors=True)

    def __enter__(self) -> "Slave3":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def native_unzipdir() -> Path:
    """The built FMU, extracted once per process (for ctypes and the C host)."""
    d = _CACHE.get("unzip")
    if d is None:
        d = _tmp() / "unzipped"
        with zipfile.ZipFile(native_fmu()) as zf:
            zf.extractall(d)
        _CACHE["unzip"] = d
    return d


def native_library() -> Path:
    """The FMU's shared library (linux64)."""
    import fmpy

    suffix = {"linux": ".so", "darwin": ".dylib", "windows": ".dll"}[fmpy.system]
    return native_unzipdir() / "binaries" / fmpy.platform / f"{MODEL_NAME}{suffix}"


class _Config(ctypes.Structure):
    _fields_ = [("params", ctypes.c_double * 15), ("theta2", ctypes.c_double), ("theta3", ctypes.c_double),
                ("K1", ctypes.c_double), ("pinned", ctypes.c_int), ("root_twist", ctypes.c_int),
                ("torsion", ctypes.c_int), ("n_modes", ctypes.c_int)]


def config_struct(params, theta2: float, theta3: float, joint, n_modes: int = 4, torsion: bool = True) -> _Config:
    """The C API's configuration struct from ``modal`` objects."""
    from modal import ArmParameters, PinnedSpring

    c = _Config()
    c.params[:] = [float(getattr(params, f)) for f in ArmParameters.field_names()]
    c.theta2, c.theta3 = float(theta2), float(theta3)
    c.pinned = int(isinstance(joint, PinnedSpring))
    c.K1 = float(joint.K1) if c.pinned else 0.0
    c.root_twist = int(bool(getattr(joint, "root_twist", False)))
    c.torsion = int(bool(torsion))
    c.n_modes = int(n_modes)
    return c


def gauges_vector(g=None) -> np.ndarray:
    """``modal.response.Gauges`` as the C API's array ``[x2, r2, x3, r3, x2_shear, r2_shear]``."""
    from modal.response import Gauges

    g = Gauges() if g is None else g
    return np.array([g.x2, g.r2, g.x3, g.r3, g.x2_shear, g.r2_shear], dtype=float)


#: Inputs and outputs of the C modal model (``modal.response.INPUT_NAMES``, ``OUTPUT_NAMES``).
N_INPUTS, N_OUTPUTS = 5, 7
#: The C API's flat load vector (``fa_load``): ``modal.loads.Load``'s fields, q2 and q3 split.
LOAD_FIELDS = ("q2[0]", "q2[1]", "q3[0]", "q3[1]", "m2", "elbow_force", "elbow_moment", "elbow_torque", "tip_force",
               "tip_moment", "tau1")


def load_vector(load) -> np.ndarray:
    """A ``modal.loads.Load`` as the C API's flat vector (:data:`LOAD_FIELDS`); arrays pass through."""
    from modal.loads import Load

    if isinstance(load, Load):
        return np.array([load.q2[0], load.q2[1], load.q3[0], load.q3[1], load.m2, load.elbow_force,
                         load.elbow_moment, load.elbow_torque, load.tip_force, load.tip_moment, load.tau1])
    v = np.asarray(load, dtype=float)
    if v.shape != (len(LOAD_FIELDS),):
        raise ValueError(f"a load vector has shape ({len(LOAD_FIELDS)},), got {v.shape}")
    return v


def _ptr(a: np.ndarray):
    return a.ctypes.data_as(ctypes.c_void_p)


class NativeError(ValueError):
    """A configuration the C solver rejected; the message is the C side's."""


class NativeSolver:
    """ctypes access to the flat C API (``flexarm_api.h``) exported by a native FMU binary."""

    def __init__(self, library: str | Path | None = None):
        self.lib = lib = ctypes.CDLL(str(native_library() if library is None else library))
        vp, d, i = ctypes.c_void_p, ctypes.c_double, ctypes.c_int
        lib.flexarm_api_version.restype = i
        for name, args in (("flexarm_count", [vp, i, vp, vp, vp]), ("flexarm_det_h", [vp, i, vp, vp, vp]),
                           ("flexarm_solve", [vp, vp, i, vp, vp, vp, vp, vp, vp]),
                           ("flexarm_fields", [vp, i, i, i, vp, vp, vp]), ("flexarm_products", [vp, vp, vp, vp]),
                           ("flexarm_cross_product", [vp, vp, vp, vp]),
                           ("flexarm_static_outputs", [vp, vp, d, d, vp, vp]),
                           ("flexarm_static_load_outputs", [vp, vp, i, vp, vp, vp]),
                           ("flexarm_input_loads", [vp, vp, vp, vp]), ("flexarm_generalized_force", [vp, vp, vp, vp]),
                           ("flexarm_engine_move", [vp, d, d, vp])):
            f = getattr(lib, name)
            f.argtypes, f.restype = args, i
        lib.flexarm_step_coefficients.argtypes = [i, vp, d, d, vp]
        lib.flexarm_step_coefficients.restype = None
        lib.flexarm_gauss_legendre.argtypes = [i, vp, vp]
        lib.flexarm_gauss_legendre.restype = None
        lib.flexarm_engine_create.argtypes = [vp, vp, i, d, d, vp]
        lib.flexarm_engine_create.restype = vp
        lib.flexarm_engine_step.argtypes = [vp, d, vp, i, d, vp]
        lib.flexarm_engine_step.restype = None
        lib.flexarm_engine_impulse.argtypes = [vp, d, d]
        lib.flexarm_engine_impulse.restype = None
        lib.flexarm_engine_joint_rate.argtypes = [vp]
        lib.flexarm_engine_joint_rate.restype = d
        lib.flexarm_engine_outputs.argtypes = [vp, vp, vp]
        lib.flexarm_engine_outputs.restype = None
        lib.flexarm_motion_init.argtypes = [vp, d, d, d]
        lib.flexarm_motion_init.restype = None
        lib.flexarm_motion_step.argtypes = [vp, i, d, d, d, d, d, d, vp]
        lib.flexarm_motion_step.restype = None
        lib.flexarm_engine_info.argtypes = [vp] * 7
        lib.flexarm_engine_info.restype = None
        lib.flexarm_engine_destroy.argtypes = [vp]
        lib.flexarm_engine_destroy.restype = None

    @staticmethod
    def _check(rc: int, err) -> None:
        if rc != 0:
            raise NativeError(err.value.decode())

    def count(self, cfg: _Config, omega) -> np.ndarray:
        """Wittrick-Williams counts J(omega)."""
        w = np.ascontiguousarray(omega, dtype=float)
        J = np.zeros(w.size, dtype=np.intc)
        err = ctypes.create_string_buffer(512)
        self._check(self.lib.flexarm_count(ctypes.byref(cfg), w.size, _ptr(w), _ptr(J), err), err)
        return J.astype(int)

    def det_h(self, cfg: _Config, omega) -> np.ndarray:
        """Row-equilibrated det H(omega), basis chosen by lambda L."""
        w = np.ascontiguousarray(omega, dtype=float)
        out = np.zeros(w.size)
        err = ctypes.create_string_buffer(512)
        self._check(self.lib.flexarm_det_h(ctypes.byref(cfg), w.size, _ptr(w), _ptr(out), err), err)
        return out

    def solve(self, cfg: _Config, gauges=None, static_correction: bool = True) -> dict:
        """``omega``, ``B`` (n, 5), ``C`` (7, n), ``D`` (7, 5), ``eta`` (n,): the modal model of one configuration
        (inputs ``modal.response.INPUT_NAMES``, outputs ``OUTPUT_NAMES``)."""
        n = cfg.n_modes
        out = {"omega": np.zeros(n), "B": np.zeros((n, N_INPUTS)), "C": np.zeros((N_OUTPUTS, n)),
               "D": np.zeros((N_OUTPUTS, N_INPUTS)), "eta": np.zeros(n)}
        g = gauges_vector(gauges)
        err = ctypes.create_string_buffer(512)
        rc = self.lib.flexarm_solve(ctypes.byref(cfg), _ptr(g), int(static_correction), _ptr(out["omega"]),
                                    _ptr(out["B"]), _ptr(out["C"]), _ptr(out["D"]), _ptr(out["eta"]), err)
        self._check(rc, err)
        return out

    def fields(self, cfg: _Config, which: int, x, derivative: int = 0) -> np.ndarray:
        """Mode shapes at points: which 0 = y2 (phi), 1 = y3 (psi), 2 = T2 (eta); shape (n, len(x))."""
        x = np.ascontiguousarray(x, dtype=float)
        out = np.zeros((cfg.n_modes, x.size))
        err = ctypes.create_string_buffer(512)
        self._check(self.lib.flexarm_fields(ctypes.byref(cfg), which, derivative, x.size, _ptr(x), _ptr(out), err),
                    err)
        return out

    def products(self, cfg: _Config) -> tuple[np.ndarray, np.ndarray]:
        """The C side's own modal mass (Eq. (37)) and stiffness matrices."""
        n = cfg.n_modes
        M, K = np.zeros((n, n)), np.zeros((n, n))
        err = ctypes.create_string_buffer(512)
        self._check(self.lib.flexarm_products(ctypes.byref(cfg), _ptr(M), _ptr(K), err), err)
        return M, K

    def cross_product(self, old: _Config, new: _Config) -> np.ndarray:
        """``<new_i, old_j>`` with the new configuration's weights (the state-transfer projection)."""
        P = np.zeros((new.n_modes, old.n_modes))
        err = ctypes.create_string_buffer(512)
        self._check(self.lib.flexarm_cross_product(ctypes.byref(old), ctypes.byref(new), _ptr(P), err), err)
        return P

    def static_outputs(self, cfg: _Config, tau1: float, tip_force: float, gauges=None) -> np.ndarray:
        """The seven outputs of the exact static deflection under tau1 and a tip force (solved at omega = 0)."""
        y = np.zeros(N_OUTPUTS)
        g = gauges_vector(gauges)
        err = ctypes.create_string_buffer(512)
        self._check(self.lib.flexarm_static_outputs(ctypes.byref(cfg), _ptr(g), tau1, tip_force, _ptr(y), err), err)
        return y

    def static_load_outputs(self, cfg: _Config, loads, gauges=None) -> np.ndarray:
        """Outputs (7, len(loads)) of the exact static solutions under ``modal.loads.Load`` objects (or rows of
        :data:`LOAD_FIELDS` values)."""
        L = np.ascontiguousarray(np.atleast_2d([load_vector(ld) for ld in loads]), dtype=float)
        y = np.zeros((N_OUTPUTS, L.shape[0]))
        g = gauges_vector(gauges)
        err = ctypes.create_string_buffer(512)
        self._check(self.lib.flexarm_static_load_outputs(ctypes.byref(cfg), _ptr(g), L.shape[0], _ptr(L), _ptr(y),
                                                         err), err)
        return y

    def input_loads(self, cfg: _Config) -> tuple[np.ndarray, np.ndarray]:
        """The C side's unit load of each input, (5, 11) in :data:`LOAD_FIELDS` order, and its rigid-rotation
        field ``[slope2, twist2, y3_root, slope3, tip]``."""
        loads, r = np.zeros((N_INPUTS, len(LOAD_FIELDS))), np.zeros(5)
        err = ctypes.create_string_buffer(512)
        self._check(self.lib.flexarm_input_loads(ctypes.byref(cfg), _ptr(loads), _ptr(r), err), err)
        return loads, r

    def generalized_force(self, cfg: _Config, load) -> np.ndarray:
        """Virtual work of a load (``modal.loads.Load`` or a :data:`LOAD_FIELDS` row) on each of cfg's modes."""
        v = np.ascontiguousarray(load_vector(load), dtype=float)
        Q = np.zeros(cfg.n_modes)
        err = ctypes.create_string_buffer(512)
        self._check(self.lib.flexarm_generalized_force(ctypes.byref(cfg), _ptr(v), _ptr(Q), err), err)
        return Q

    def step_coefficients(self, omega, zeta: float, dt: float) -> tuple[np.ndarray, ...]:
        """``(p00, p01, p10, p11, g0, g1)`` as ``fmu.engine.step_coefficients``."""
        w = np.ascontiguousarray(omega, dtype=float)
        out = np.zeros(6 * w.size)
        self.lib.flexarm_step_coefficients(w.size, _ptr(w), zeta, dt, _ptr(out))
        return tuple(out.reshape(6, w.size))

    def gauss_legendre(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """Gauss-Legendre nodes and weights on [-1, 1]."""
        t, w = np.zeros(n), np.zeros(n)
        self.lib.flexarm_gauss_legendre(n, _ptr(t), _ptr(w))
        return t, w

    def engine(self, cfg: _Config, *, gauges=None, static_correction: bool = True, damping_ratio: float = 0.0,
               grid_step: float = math.radians(1.0)) -> "NativeEngine":
        """The C port of ``fmu.engine.ModalEngine`` at ``cfg``'s configuration."""
        return NativeEngine(self, cfg, gauges_vector(gauges), static_correction, damping_ratio, grid_step)

    def motion(self, theta1: float, theta2: float, theta3: float) -> "NativeMotion":
        """The C port of ``fmu.engine.Joint1Motion``."""
        return NativeMotion(self, theta1, theta2, theta3)


class _VConfig(ctypes.Structure):
    _fields_ = [("params", ctypes.c_double * 23), ("theta3", ctypes.c_double), ("K2", ctypes.c_double),
                ("K3", ctypes.c_double), ("spring2", ctypes.c_int), ("spring3", ctypes.c_int), ("n_modes", ctypes.c_int)]


def vertical_config_struct(params, theta3: float, shoulder, elbow, n_modes: int = 4) -> _VConfig:
    """The vertical C API's configuration struct (``fv_api_config``) from ``modal`` objects.

    The 23 parameters in ``ArmParameters.field_names(vertical=True)`` order, EI2v and EI3v resolved
    (``in_plane_rigidities``); a joint is ``SpringHinge`` (spring flag 1, its K) or ``Clamped`` (0).
    """
    from modal import ArmParameters, SpringHinge

    c = _VConfig()
    vals = [getattr(params, f) for f in ArmParameters.field_names(vertical=True)]
    vals[15], vals[16] = params.in_plane_rigidities()
    c.params[:] = [float(v) for v in vals]
    c.theta3 = float(theta3)
    c.spring2, c.spring3 = int(isinstance(shoulder, SpringHinge)), int(isinstance(elbow, SpringHinge))
    c.K2 = float(shoulder.K) if c.spring2 else 0.0
    c.K3 = float(elbow.K) if c.spring3 else 0.0
    c.n_modes = int(n_modes)
    return c


#: Inputs and outputs of the C in-plane modal model (``modal.vertical.VERTICAL_INPUT_NAMES``, ``..._OUTPUT_NAMES``).
N_VERTICAL_INPUTS, N_VERTICAL_OUTPUTS = 4, 8
#: The fields of :meth:`NativeVerticalSolver.fields`, by index.
VERTICAL_FIELDS = ("w2", "u2", "w3", "u3")


#: The vertical C API's flat load vector (``fv_load``): ``modal.vertical_loads.VerticalLoad``'s fields, pairs split.
VERTICAL_LOAD_FIELDS = ("p2[0]", "p2[1]", "p3[0]", "p3[1]", "a2[0]", "a2[1]", "a3[0]", "a3[1]", "elbow_force[0]",
                        "elbow_force[1]", "elbow_moment", "rotor3_moment", "hub2_moment", "tip_force[0]", "tip_force[1]",
                        "tip_moment", "tau2", "tau3")


def vertical_load_vector(load) -> np.ndarray:
    """A ``modal.vertical_loads.VerticalLoad`` as the C API's flat vector (:data:`VERTICAL_LOAD_FIELDS`); arrays
    pass through."""
    from modal.vertical_loads import VerticalLoad

    if isinstance(load, VerticalLoad):
        return np.array([*load.p2, *load.p3, *load.a2, *load.a3, *load.elbow_force, load.elbow_moment,
                         load.rotor3_moment, load.hub2_moment, *load.tip_force, load.tip_moment, load.tau2, load.tau3])
    v = np.asarray(load, dtype=float)
    if v.shape != (len(VERTICAL_LOAD_FIELDS),):
        raise ValueError(f"a vertical load vector has shape ({len(VERTICAL_LOAD_FIELDS)},), got {v.shape}")
    return v


class NativeVerticalSolver:
    """ctypes access to the vertical (in-plane) solver's flat C API (``flexarm_vertical.h``) in a native FMU binary."""

    def __init__(self, library: str | Path | None = None):
        self.lib = lib = ctypes.CDLL(str(native_library() if library is None else library))
        vp, i = ctypes.c_void_p, ctypes.c_int
        lib.flexarm_vertical_api_version.restype = i
        for name, args in (("flexarm_vertical_count", [vp, i, vp, vp, vp]),
                           ("flexarm_vertical_det_h", [vp, i, vp, vp, vp]),
                           ("flexarm_vertical_solve", [vp, vp, i, vp, vp, vp, vp, vp]),
                           ("flexarm_vertical_fields", [vp, i, i, i, vp, vp, vp]),
                           ("flexarm_vertical_products", [vp, vp, vp, vp]),
                           ("flexarm_vertical_cross_products", [vp, vp, vp, vp, vp]),
                           ("flexarm_vertical_static_outputs", [vp, vp, i, vp, vp, vp]),
                           ("flexarm_vertical_unit_loads", [vp, vp, vp]),
                           ("flexarm_vertical_load_outputs", [vp, vp, ctypes.c_double, i, vp, vp, vp]),
                           ("flexarm_vertical_load_fields", [vp, ctypes.c_double, i, vp, i, i, i, vp, vp, vp]),
                           ("flexarm_vertical_generalized_force", [vp, vp, vp, vp])):
            f = getattr(lib, name)
            f.argtypes, f.restype = args, i

    _check = staticmethod(NativeSolver._check)

    def count(self, cfg: _VConfig, omega) -> np.ndarray:
        """Wittrick-Williams counts J(omega) of the planar frame."""
        w = np.ascontiguousarray(omega, dtype=float)
        J = np.zeros(w.size, dtype=np.intc)
        err = ctypes.create_string_buffer(512)
        self._check(self.lib.flexarm_vertical_count(ctypes.byref(cfg), w.size, _ptr(w), _ptr(J), err), err)
        return J.astype(int)

    def det_h(self, cfg: _VConfig, omega) -> np.ndarray:
        """Row- and column-equilibrated det H(omega), basis chosen by lambda L."""
        w = np.ascontiguousarray(omega, dtype=float)
        out = np.zeros(w.size)
        err = ctypes.create_string_buffer(512)
        self._check(self.lib.flexarm_vertical_det_h(ctypes.byref(cfg), w.size, _ptr(w), _ptr(out), err), err)
        return out

    def solve(self, cfg: _VConfig, gauges=None, static_correction: bool = True) -> dict:
        """``omega`` (n,), ``B`` (n, 4), ``C`` (8, n), ``D`` (8, 4): ``VerticalModalModel`` of one configuration."""
        n = cfg.n_modes
        out = {"omega": np.zeros(n), "B": np.zeros((n, N_VERTICAL_INPUTS)), "C": np.zeros((N_VERTICAL_OUTPUTS, n)),
               "D": np.zeros((N_VERTICAL_OUTPUTS, N_VERTICAL_INPUTS))}
        g = gauges_vector(gauges)
        err = ctypes.create_string_buffer(512)
        rc = self.lib.flexarm_vertical_solve(ctypes.byref(cfg), _ptr(g), int(static_correction), _ptr(out["omega"]),
                                             _ptr(out["B"]), _ptr(out["C"]), _ptr(out["D"]), err)
        self._check(rc, err)
        return out

    def fields(self, cfg: _VConfig, which: str, x, derivative: int = 0) -> np.ndarray:
        """Mode shapes at points: ``which`` in :data:`VERTICAL_FIELDS` (w2, u2, w3, u3); shape (n, len(x))."""
        x = np.ascontiguousarray(np.atleast_1d(x), dtype=float)
        out = np.zeros((cfg.n_modes, x.size))
        err = ctypes.create_string_buffer(512)
        rc = self.lib.flexarm_vertical_fields(ctypes.byref(cfg), VERTICAL_FIELDS.index(which), int(derivative), x.size,
                                              _ptr(x), _ptr(out), err)
        self._check(rc, err)
        return out

    def products(self, cfg: _VConfig) -> tuple[np.ndarray, np.ndarray]:
        """The C side's own modal mass and stiffness matrices (docs/model.md 10.4)."""
        n = cfg.n_modes
        M, K = np.zeros((n, n)), np.zeros((n, n))
        err = ctypes.create_string_buffer(512)
        self._check(self.lib.flexarm_vertical_products(ctypes.byref(cfg), _ptr(M), _ptr(K), err), err)
        return M, K

    def cross_products(self, old: _VConfig, new: _VConfig) -> tuple[np.ndarray, np.ndarray]:
        """``<new_i, old_j>`` and ``[new_i, old_j]`` with the new configuration's weights (the state transfer)."""
        M, K = np.zeros((new.n_modes, old.n_modes)), np.zeros((new.n_modes, old.n_modes))
        err = ctypes.create_string_buffer(512)
        rc = self.lib.flexarm_vertical_cross_products(ctypes.byref(old), ctypes.byref(new), _ptr(M), _ptr(K), err)
        self._check(rc, err)
        return M, K

    def static_outputs(self, cfg: _VConfig, u, gauges=None) -> np.ndarray:
        """Outputs (8, len(u)) of the exact static deflection under each row of ``u`` (tau2, tau3, F_axial,
        F_normal)."""
        U = np.ascontiguousarray(np.atleast_2d(u), dtype=float)
        if U.shape[1] != N_VERTICAL_INPUTS:
            raise ValueError(f"u has shape {U.shape}: each row holds the {N_VERTICAL_INPUTS} inputs")
        y = np.zeros((N_VERTICAL_OUTPUTS, U.shape[0]))
        g = gauges_vector(gauges)
        err = ctypes.create_string_buffer(512)
        rc = self.lib.flexarm_vertical_static_outputs(ctypes.byref(cfg), _ptr(g), U.shape[0], _ptr(U), _ptr(y), err)
        self._check(rc, err)
        return y

    def unit_loads(self, cfg: _VConfig) -> np.ndarray:
        """The C side's ``inplane_unit_loads``, (9, 18): rows in ``UNIT_LOAD_NAMES`` order, columns
        :data:`VERTICAL_LOAD_FIELDS`."""
        out = np.zeros((9, len(VERTICAL_LOAD_FIELDS)))
        err = ctypes.create_string_buffer(512)
        self._check(self.lib.flexarm_vertical_unit_loads(ctypes.byref(cfg), _ptr(out), err), err)
        return out

    @staticmethod
    def _loads(loads) -> np.ndarray:
        return np.ascontiguousarray(np.atleast_2d([vertical_load_vector(ld) for ld in loads]), dtype=float)

    def load_outputs(self, cfg: _VConfig, loads, *, omega: float = 0.0, gauges=None) -> np.ndarray:
        """Outputs (8, len(loads)) of the exact solutions at ``omega`` (0: statics) under ``VerticalLoad`` objects
        (or rows of :data:`VERTICAL_LOAD_FIELDS` values)."""
        L = self._loads(loads)
        y = np.zeros((N_VERTICAL_OUTPUTS, L.shape[0]))
        g = gauges_vector(gauges)
        err = ctypes.create_string_buffer(512)
        rc = self.lib.flexarm_vertical_load_outputs(ctypes.byref(cfg), _ptr(g), float(omega), L.shape[0], _ptr(L),
                                                    _ptr(y), err)
        self._check(rc, err)
        return y

    def load_fields(self, cfg: _VConfig, loads, which: str, x, derivative: int = 0, *, omega: float = 0.0) -> np.ndarray:
        """Those solutions' field ``which`` (w2, u2, w3, u3) or a derivative at points, shape (len(loads), len(x))."""
        L = self._loads(loads)
        x = np.ascontiguousarray(np.atleast_1d(x), dtype=float)
        out = np.zeros((L.shape[0], x.size))
        err = ctypes.create_string_buffer(512)
        rc = self.lib.flexarm_vertical_load_fields(ctypes.byref(cfg), float(omega), L.shape[0], _ptr(L),
                                                   VERTICAL_FIELDS.index(which), int(derivative), x.size, _ptr(x),
                                                   _ptr(out), err)
        self._check(rc, err)
        return out

    def generalized_force(self, cfg: _VConfig, load) -> np.ndarray:
        """Virtual work of a load on each of cfg's modes."""
        v = np.ascontiguousarray(vertical_load_vector(load), dtype=float)
        Q = np.zeros(cfg.n_modes)
        err = ctypes.create_string_buffer(512)
        self._check(self.lib.flexarm_vertical_generalized_force(ctypes.byref(cfg), _ptr(v), _ptr(Q), err), err)
        return Q


class NativeMotion:
    """The C joint-1 motion bookkeeping (``fa_motion``), stepped like ``fmu.engine.Joint1Motion``."""

    FIELDS = ("impulse", "elapsed", "alpha1", "alpha1_feedthrough", "coriolis2", "coriolis3")

    def __init__(self, solver: NativeSolver, theta1: float, theta2: float, theta3: float):
        self._lib = solver.lib
        self.state = np.zeros(7)
        self._lib.flexarm_motion_init(_ptr(self.state), theta1, theta2, theta3)

    def _step(self, kind, theta1, theta2, theta3, dt, rate=0.0, alpha=0.0) -> dict:
        out = np.zeros(6)
        self._lib.flexarm_motion_step(_ptr(self.state), kind, theta1, theta2, theta3, dt, rate, alpha, _ptr(out))
        return dict(zip(self.FIELDS, out.tolist()))

    def samples(self, theta1, theta2, theta3, dt) -> dict:
        return self._step(0, theta1, theta2, theta3, dt)

    def derivatives(self, theta1, theta2, theta3, dt, rate, alpha=0.0) -> dict:
        return self._step(1, theta1, theta2, theta3, dt, rate, alpha)

    def get_state(self) -> list:
        """As ``Joint1Motion.get_state``: theta, rate, h, t2, t3, theta_end, rate_end."""
        return self.state.tolist()


class NativeEngine:
    """One C engine (see :meth:`NativeSolver.engine`); freed with :meth:`close` or on garbage collection."""

    def __init__(self, solver: NativeSolver, cfg: _Config, gauges: np.ndarray, static_correction: bool,
                 damping_ratio: float, grid_step: float):
        self._lib = solver.lib
        self.n = cfg.n_modes
        err = ctypes.create_string_buffer(512)
        self._h = self._lib.flexarm_engine_create(ctypes.byref(cfg), _ptr(gauges), int(static_correction),
                                                  damping_ratio, grid_step, err)
        if not self._h:
            raise NativeError(err.value.decode())
        self._y = np.zeros(N_OUTPUTS)
        self._u = np.zeros(N_INPUTS)

    def set_configuration(self, theta2: float, theta3: float) -> None:
        err = ctypes.create_string_buffer(512)
        NativeSolver._check(self._lib.flexarm_engine_move(self._h, theta2, theta3, err), err)

    def _inputs(self, u) -> np.ndarray:
        self._u[:] = 0.0
        self._u[:len(u)] = u
        return self._u

    def advance(self, dt: float, u, alpha1_feedthrough: float | None = None) -> np.ndarray:
        """As ``ModalEngine.advance``: inputs u (up to 5, ``modal.response.INPUT_NAMES``) held over dt."""
        uu = self._inputs(u)
        ft = alpha1_feedthrough is not None
        self._lib.flexarm_engine_step(self._h, dt, _ptr(uu), int(ft), float(alpha1_feedthrough) if ft else 0.0,
                                      _ptr(self._y))
        return self._y.copy()

    def impulse(self, delta_omega1: float, elapsed: float = 0.0) -> None:
        self._lib.flexarm_engine_impulse(self._h, delta_omega1, elapsed)

    def joint_rate(self) -> float:
        return self._lib.flexarm_engine_joint_rate(self._h)

    def outputs(self, u) -> np.ndarray:
        y = np.zeros(N_OUTPUTS)
        self._lib.flexarm_engine_outputs(self._h, _ptr(self._inputs(u)), _ptr(y))
        return y

    def info(self) -> dict:
        """``x`` (2n), ``omega`` (n), ``cell``, ``energy``, ``solves``, ``messages`` (queued warnings)."""
        x, w = np.zeros(2 * self.n), np.zeros(self.n)
        cell = np.zeros(2, dtype=np.intc)
        e = ctypes.c_double()
        s, m = ctypes.c_int(), ctypes.c_int()
        self._lib.flexarm_engine_info(self._h, _ptr(x), _ptr(w), _ptr(cell), ctypes.byref(e), ctypes.byref(s),
                                      ctypes.byref(m))
        return {"x": x, "omega": w, "cell": (int(cell[0]), int(cell[1])), "energy": e.value, "solves": s.value,
                "messages": m.value}

    def close(self) -> None:
        if self._h:
            self._lib.flexarm_engine_destroy(self._h)
            self._h = None

    def __del__(self):
        self.close()


def c_host() -> Path:
    """The plain C host program, compiled once per process with gcc (no Python, links only libdl)."""
    exe = _CACHE.get("host")
    if exe is None:
        exe = _tmp() / "fmu_host"
        inc = native_unzipdir() / "sources"
        cmd = ["gcc", "-O2", "-std=c99", "-Wall", "-I", str(inc), str(HOST_SOURCE), "-o", str(exe), "-ldl"]
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
        if proc.returncode != 0:
            raise RuntimeError(f"compiling the C host failed:\n{proc.stderr}")
        _CACHE["host"] = exe
    return exe


def wine_available() -> bool:
    """Whether the win64 test can run here: the mingw-w64 cross compiler and wine are installed."""
    from .build import cross_compiler

    return cross_compiler() is not None and shutil.which("wine") is not None


def win64_host() -> Path:
    """The plain C host cross-compiled for Windows (``fmu_host.exe``: LoadLibrary/GetProcAddress), once."""
    from .build import cross_compiler

    exe = _CACHE.get("winhost")
    if exe is None:
        exe = _tmp() / "fmu_host.exe"
        inc = native_unzipdir() / "sources"
        cmd = [cross_compiler(), "-O2", "-std=c99", "-Wall", "-D__USE_MINGW_ANSI_STDIO=1", "-static-libgcc", "-I",
               str(inc), str(HOST_SOURCE), "-o", str(exe)]
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
        if proc.returncode != 0:
            raise RuntimeError(f"cross-compiling the C host failed:\n{proc.stderr}")
        _CACHE["winhost"] = exe
    return exe


def windows_path(path: str | Path) -> str:
    """A POSIX path as wine's drive Z: sees it."""
    return "Z:" + str(Path(path).resolve()).replace("/", "\\")


def _wine_env() -> dict:
    import os

    prefix = _CACHE.get("wineprefix")
    if prefix is None:
        prefix = _tmp() / "wineprefix"  # a fresh prefix, removed with the test folder
        _CACHE["wineprefix"] = prefix
    return {"PATH": os.environ.get("PATH", "/usr/bin:/bin"), "HOME": str(_tmp()), "WINEPREFIX": str(prefix),
            "WINEDEBUG": "-all", "WINEDLLOVERRIDES": "mscoree,mshtml=", "DISPLAY": ""}


def run_wine_host(commands: list[str], *, library: str | Path | None = None, timeout: float = 300.0,
                  unzipdir: str | Path | None = None) -> dict:
    """:func:`run_c_host` with the Windows host and the FMU's win64 DLL, under wine (headless).

    ``unzipdir``: another extracted FMU (its GUID and resources; ``library`` then names its DLL).
    Returns the same dict (``libpython`` False means no python DLL in the Windows process).
    """
    tmp = Path(tempfile.mkdtemp(dir=_tmp()))
    script, out = tmp / "script.txt", tmp / "out.txt"
    script.write_text("\n".join(commands) + "\n", encoding="utf-8")
    udir = native_unzipdir() if unzipdir is None else Path(unzipdir)
    lib = udir / "binaries" / "win64" / f"{MODEL_NAME}.dll" if library is None else Path(library)
    uri = (udir / "resources").as_uri()
    proc = subprocess.run(["wine", str(win64_host()), windows_path(lib), _guid(udir), uri,
                           windows_path(script), windows_path(out)], capture_output=True, text=True,
                          timeout=timeout, env=_wine_env())
    res = _parse_host_output(out)
    shutil.rmtree(tmp, ignore_errors=True)
    res.update(stderr=proc.stderr, returncode=proc.returncode)
    return res


def _parse_host_output(out: Path) -> dict:
    rows, status, bench, libpython = [], [], [], None
    if out.is_file():
        for line in out.read_text(encoding="utf-8").splitlines():
            parts = line.split()
            if parts[0] == "status":
                status.append(line)
            elif parts[0] == "bench":
                bench.append(float(parts[1]))
            elif parts[0] == "libpython":
                libpython = parts[1] == "yes"
            else:
                rows.append([float(p) for p in parts])
    return {"rows": np.array(rows), "status": status, "bench": bench, "libpython": libpython}


def _guid(unzipdir: Path) -> str:
    from fmpy import read_model_description

    return read_model_description(str(unzipdir)).guid


def run_c_host(commands: list[str], *, library: str | Path | None = None, guid: str | None = None,
               timeout: float = 120.0, unzipdir: str | Path | None = None) -> dict:
    """Run the C host on a command script (see ``host/fmu_host.c``).

    Returns
    -------
    dict
        ``rows`` (numpy array: t and outputs after INIT and each step), ``status`` (lines of
        non-OK steps), ``bench`` (ns per step of each BENCH), ``libpython`` (bool), ``stderr``
        (the FMU's log), ``returncode``.
    """
    tmp = Path(tempfile.mkdtemp(dir=_tmp()))
    script, out = tmp / "script.txt", tmp / "out.txt"
    script.write_text("\n".join(commands) + "\n", encoding="utf-8")
    udir = native_unzipdir() if unzipdir is None else Path(unzipdir)
    lib = native_library() if library is None else Path(library)
    guid = _guid(udir) if guid is None else guid
    uri = (udir / "resources").as_uri()
    proc = subprocess.run([str(c_host()), str(lib), guid, uri, str(script), str(out)], capture_output=True,
                          text=True, timeout=timeout, env={"PATH": "/usr/bin:/bin"})
    rows, status, bench, libpython = [], [], [], None
    if out.is_file():
        for line in out.read_text(encoding="utf-8").splitlines():
            parts = line.split()
            if parts[0] == "status":
                status.append(line)
            elif parts[0] == "bench":
                bench.append(float(parts[1]))
            elif parts[0] == "libpython":
                libpython = parts[1] == "yes"
            else:
                rows.append([float(p) for p in parts])
    shutil.rmtree(tmp, ignore_errors=True)
    return {"rows": np.array(rows), "status": status, "bench": bench, "libpython": libpython,
            "stderr": proc.stderr, "returncode": proc.returncode}


def host_script(variables: dict, *, start_values: dict, inputs: list[str], outputs: list[str],
                steps: np.ndarray | None = None, dt=1e-3) -> list[str]:
    """Commands for :func:`run_c_host`: start values, INIT, then the steps with the rows of ``steps``.

    ``variables`` is ``{name: fmpy ModelVariable}``; ``steps`` has one row of input values per
    step; ``dt`` is one step size or one per step.
    """
    kinds = {"Real": "r", "Integer": "i", "Boolean": "b"}
    cmds = []
    for name, value in start_values.items():
        var = variables[name]
        cmds.append(f"P {kinds[var.type]} {var.valueReference} {float(value)!r}")
    cmds.append(f"I {len(inputs)} " + " ".join(str(variables[n].valueReference) for n in inputs))
    cmds.append(f"O {len(outputs)} " + " ".join(str(variables[n].valueReference) for n in outputs))
    cmds.append("INIT")
    if steps is not None and len(steps):
        rows = np.atleast_2d(steps)
        if np.ndim(dt) == 0:
            cmds.append(f"S {len(rows)} {float(dt)!r}")
            cmds += [" ".join(repr(float(v)) for v in row) for row in rows]
        else:
            cmds.append(f"T {len(rows)}")
            cmds += [" ".join(repr(float(v)) for v in (h, *row)) for h, row in zip(dt, rows)]
    return cmds
