"""Driving a built Python FMU from Python: a cached build, a small FMU2Slave driver (Slave), input tables and the
fmpy / libcosim runners that tests, benchmarks, studies and validation share (was ``fmu.testing``).

Examples
--------
>>> import math
>>> with Slave(built_fmu(), start_values={"damping_ratio": 0.5}) as s:   # doctest: +SKIP
...     s.set(tau1=1.0)
...     for _ in range(1000):
...         s.step(0.01)
...     y = s.get("tip_deflection")
"""

from __future__ import annotations

import atexit
import math
import shutil
import tempfile
from ctypes import byref
from pathlib import Path

import numpy as np

__all__ = ["built_fmu", "Slave", "read_variables", "closed_form_static_tip", "input_table", "table_value",
           "run_fmpy_loop", "run_simulate_fmu", "run_libcosim", "RUNNERS"]

_BUILT: dict[str, Path] = {}


def built_fmu() -> Path:
    """Path of a ``FlexArmHorizontal.fmu`` built once per process into a temporary folder.

    The folder is removed when the process exits.
    """
    path = _BUILT.get("fmu")
    if path is None:
        from .build import build_fmu

        tmp = tempfile.mkdtemp(prefix="flexarm_fmu_test_")
        atexit.register(shutil.rmtree, tmp, True)
        path = _BUILT["fmu"] = build_fmu(tmp)
    return path


def read_variables(fmu) -> dict:
    """``{name: ModelVariable}`` of an FMU's model description (fmpy)."""
    from fmpy import read_model_description

    return {v.name: v for v in read_model_description(str(fmu)).modelVariables}


_KEEP_ALIVE: list = []


def _restore_fmpy_logger() -> None:
    """Point fmpy's logger proxy back at fmpy's own printer (what its default FMI 2 callbacks expect)."""
    from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, printLogMessage
    from fmpy.logging import addLoggerProxy

    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(printLogMessage)
    addLoggerProxy(byref(cb))
    _KEEP_ALIVE.append(cb)


class Slave:
    """Drive one FMU instance through fmpy's ``FMU2Slave`` (instantiate, initialise, step, get/set).

    Parameters
    ----------
    fmu : path-like
        The FMU file (or its extracted folder, with ``unzipdir``).
    start_values : dict, optional
        ``{name: value}`` set before ``fmi2ExitInitializationMode`` (parameters and inputs).
    instance_name : str, optional
    unzipdir : path-like, optional
        An already extracted FMU (several instances may share one).
    initialize : bool, optional
        Run setup/enter/exit initialisation now (default True).

    Attributes
    ----------
    messages : list of tuple
        ``(status, category, message)`` of every message the FMU logged.
    time : float
        Current communication point [s].
    """

    def __init__(self, fmu, start_values=None, *, instance_name: str = "arm", unzipdir=None,
                 initialize: bool = True):
        from fmpy import calloc, extract, free, read_model_description
        from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                               fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
        from fmpy.logging import addLoggerProxy

        self.model_description = md = read_model_description(str(fmu))
        self.variables = {v.name: v for v in md.modelVariables}
        self._own_dir = unzipdir is None
        self.unzipdir = extract(str(fmu)) if unzipdir is None else str(unzipdir)
        self.messages: list[tuple[int, str, str]] = []

        def _log(env, name, status, category, message):
            self.messages.append((int(status), category.decode(errors="replace"), message.decode(errors="replace")))

        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(_log)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(cb))
        self._callbacks = cb  # keep the ctypes callbacks alive
        # fmpy's logger proxy keeps ONE global target: the last addLoggerProxy's logger, also for FMUs that use
        # fmpy's default callbacks (simulate_fmu). Keep ours alive for the process and hand the proxy back to
        # fmpy's printer at close; otherwise a later FMU's log message calls a freed callback (a segfault).
        _KEEP_ALIVE.append(cb)
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=self.unzipdir,
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=instance_name)
        self.fmu.instantiate(loggingOn=True, callbacks=cb)
        self.time = 0.0
        self._closed = False
        if initialize:
            self.initialize(start_values)

    def initialize(self, start_values=None, start_time: float = 0.0) -> None:
        """setupExperiment, set start values, enter/exit initialisation mode.

        A refused start value or initialization does not raise: ``init_statuses`` lists
        ``(call, status)`` of every start-value set and of ``exitInitializationMode`` (the native
        FMU and the pythonfmu FMU, through :mod:`fmu.guard`, return fmi2Error from them for a refused parameter).
        """
        from fmpy.fmi1 import FMICallException
        from fmpy.fmi2 import fmi2OK

        self.fmu.setupExperiment(startTime=start_time)
        self.time = start_time
        self.fmu.enterInitializationMode()
        self.init_statuses = []
        for name, value in (start_values or {}).items():
            try:
                self.set(**{name: value})
                self.init_statuses.append((f"set {name}", fmi2OK))
            except FMICallException as exc:
                self.init_statuses.append((f"set {name}", exc.status))
        try:
            self.fmu.exitInitializationMode()
            self.init_statuses.append(("exitInitializationMode", fmi2OK))
        except FMICallException as exc:
            self.init_statuses.append(("exitInitializationMode", exc.status))

    def vr(self, name: str) -> int:
        """Value reference of a variable."""
        return self.variables[name].valueReference

    def set(self, **values) -> None:
        """Set variables by name (Real, Integer or Boolean, by their declared type)."""
        for name, value in values.items():
            var = self.variables[name]
            if var.type == "Real":
                self.fmu.setReal([var.valueReference], [float(value)])
            elif var.type == "Integer":
                self.fmu.setInteger([var.valueReference], [int(value)])
            else:
                self.fmu.setBoolean([var.valueReference], [bool(value)])

    def get(self, *names):
        """Values of variables by name (a scalar for one name, else a list)."""
        out = []
        for name in names:
            var = self.variables[name]
            if var.type == "Real":
                out.append(self.fmu.getReal([var.valueReference])[0])
            elif var.type == "Integer":
                out.append(self.fmu.getInteger([var.valueReference])[0])
            else:
                out.append(self.fmu.getBoolean([var.valueReference])[0])
        return out[0] if len(out) == 1 else out

    def step(self, dt: float) -> None:
        """One ``fmi2DoStep`` of ``dt`` [s] from the current time (raises fmpy's FMICallException
        on a non-OK status; the time then stays)."""
        self.fmu.doStep(currentCommunicationPoint=self.time, communicationStepSize=dt)
        self.time += dt

    def errors(self) -> list[str]:
        """Messages logged with status error or discard."""
        return [m for s, _, m in self.messages if s >= 2]

    def close(self) -> None:
        """Terminate and free the instance (and the extracted folder if this object made it)."""
        if self._closed:
            return
        self._closed = True
        try:
            self.fmu.terminate()
        except Exception:
            pass
        self.fmu.freeInstance()
        _restore_fmpy_logger()
        if self._own_dir:
            shutil.rmtree(self.unzipdir, ignore_errors=True)

    def __enter__(self) -> "Slave":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def closed_form_static_tip(tau1: float, K1: float, L2: float, L3: float, theta2: float, theta3: float) -> float:
    """docs/model.md's exact static tip deflection of the pinned-spring arm under tau1 (T2(0) = 0).

    >>> round(closed_form_static_tip(1.0, 100.0, 0.52, 0.52, math.pi / 2, 0.0), 12)
    0.0104
    """
    return tau1 * math.sin(theta2) * (L2 + L3 * math.cos(theta3)) / K1


def input_table(times, **columns) -> np.ndarray:
    """An fmpy input table (structured array, field ``time`` first).

    Repeat a time to make a step: the later row applies from that time on (fmpy's rule).

    >>> t = input_table([0.0, 0.1, 0.1, 1.0], tau1=[1.0, 1.0, 0.0, 0.0])
    >>> t.dtype.names
    ('time', 'tau1')
    """
    times = np.asarray(times, dtype=float)
    dtype = [("time", float)] + [(k, float) for k in columns]
    out = np.zeros(times.size, dtype=dtype)
    out["time"] = times
    for k, v in columns.items():
        out[k] = np.broadcast_to(np.asarray(v, dtype=float), times.shape)
    return out


def table_value(table: np.ndarray, name: str, t: float) -> float:
    """Value of column ``name`` at time ``t`` as fmpy applies it at a communication point:
    linear between rows, the later row at a repeated time, held before the first and after the last row."""
    times = table["time"]
    eps = 1e-9 * max(1.0, abs(t))
    i = int(np.searchsorted(times, t + eps, side="right")) - 1
    col = table[name]
    if i < 0:
        return float(col[0])
    if i >= times.size - 1:
        return float(col[-1])
    t0, t1 = times[i], times[i + 1]
    if t1 <= t0 or t <= t0:
        return float(col[i])
    w0 = (t1 - t) / (t1 - t0)  # fmpy's formula, so that all runners apply bit-identical inputs
    return float(w0 * col[i] + (1 - w0) * col[i + 1])


def _step_grid(dt: float, n_steps: int) -> np.ndarray:
    return np.arange(n_steps + 1) * dt


def run_fmpy_loop(fmu, *, start_values, dt: float, n_steps: int, outputs, table=None):
    """Simulate with an fmpy ``FMU2Slave`` loop: inputs from ``table`` at each step's start.

    Inputs and step sizes are computed exactly as ``fmpy.simulate_fmu`` computes them, so the
    two runners give bit-identical results.

    Returns
    -------
    t : numpy.ndarray, shape (n_steps + 1,)
    Y : numpy.ndarray, shape (n_steps + 1, len(outputs))
        Outputs after initialisation and after each step.
    """
    names = [] if table is None else [n for n in table.dtype.names if n != "time"]
    t = _step_grid(dt, n_steps)
    with Slave(fmu, start_values=_merge_start(start_values, table, names)) as s:
        ovr = [s.vr(n) for n in outputs]
        ivr = [s.vr(n) for n in names]
        Y = np.empty((n_steps + 1, len(outputs)))
        Y[0] = s.fmu.getReal(ovr)
        for k in range(n_steps):
            if ivr:
                s.fmu.setReal(ivr, [table_value(table, n, t[k]) for n in names])
            # the step size as fmpy's simulate_fmu computes it (it jitters by ~1e-16 relative)
            s.fmu.doStep(currentCommunicationPoint=t[k], communicationStepSize=t[k + 1] - t[k])
            Y[k + 1] = s.fmu.getReal(ovr)
    return t, Y


def _merge_start(start_values, table, names) -> dict:
    sv = dict(start_values or {})
    for n in names:
        sv.setdefault(n, table_value(table, n, 0.0))
    return sv


def run_simulate_fmu(fmu, *, start_values, dt: float, n_steps: int, outputs, table=None):
    """Simulate with ``fmpy.simulate_fmu`` (communication step = output interval = ``dt``)."""
    from fmpy import simulate_fmu

    res = simulate_fmu(str(fmu), start_time=0.0, stop_time=n_steps * dt, output_interval=dt,
                       start_values=dict(start_values or {}), input=table, output=list(outputs))
    t = _step_grid(dt, n_steps)
    # keep one row per communication point (fmpy may add rows at input events)
    idx = np.searchsorted(res["time"], t - 1e-9 * dt, side="left")
    if np.any(np.abs(res["time"][idx] - t) > 1e-6 * dt):
        raise RuntimeError("simulate_fmu did not return every communication point")
    rows = res[idx]
    return t, np.stack([rows[n] for n in outputs], axis=1)


def run_libcosim(fmu, *, start_values, dt: float, n_steps: int, outputs, table=None):
    """Simulate with libcosim (DNV's C++ co-simulation engine, via libcosimpy).

    The step size is integer nanoseconds, so ``dt`` must be a whole number of them.
    """
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.ERROR)
    ns = int(round(dt * 1e9))
    if abs(ns * 1e-9 - dt) > 1e-12 * dt:
        raise ValueError(f"dt = {dt!r} s is not a whole number of nanoseconds (libcosim's time unit)")
    variables = read_variables(fmu)
    names = [] if table is None else [n for n in table.dtype.names if n != "time"]
    ex = CosimExecution.from_step_size(ns)
    slave = CosimLocalSlave(fmu_path=str(fmu), instance_name="arm")
    i = ex.add_local_slave(slave)
    for name, value in _merge_start(start_values, table, names).items():
        var = variables[name]
        if var.type == "Real":
            ok = ex.real_initial_value(i, var.valueReference, float(value))
        elif var.type == "Integer":
            ok = ex.integer_initial_value(i, var.valueReference, int(value))
        else:
            ok = ex.boolean_initial_value(i, var.valueReference, bool(value))
        if not ok:
            raise RuntimeError(f"libcosim could not set the initial value of {name}")
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    man = CosimManipulator.create_override()
    ex.add_manipulator(man)
    ovr = [variables[n].valueReference for n in outputs]
    ivr = [variables[n].valueReference for n in names]
    t = _step_grid(dt, n_steps)
    Y = np.empty((n_steps + 1, len(outputs)))
    for k in range(n_steps):
        if ivr:
            man.slave_real_values(i, ivr, [table_value(table, n, t[k]) for n in names])
        if not ex.step(1):
            raise RuntimeError(f"libcosim step {k} failed: {ex.status()}")
        if k == 0:  # libcosim initialises the slave in its first step; outputs after init are not observable
            Y[0] = np.nan
        Y[k + 1] = obs.last_real_values(i, ovr)
    return t, Y


#: The three ways the tests drive the FMU.
RUNNERS = {"fmpy_loop": run_fmpy_loop, "simulate_fmu": run_simulate_fmu, "libcosim": run_libcosim}
