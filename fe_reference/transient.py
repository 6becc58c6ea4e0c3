"""Time-domain check: exudyn's dynamic solver on half-sine pulses against the analytic modal response."""

from __future__ import annotations

import dataclasses
import math
import numbers

import numpy as np

from modal import ArmParameters, Clamped, PinnedSpring, solve_modes
from modal.response import ModalModel

from ._exudyn import exu, eu
from .compare import analytic_joint
from .model import FEOptions, build_arm_model

__all__ = [
    "Pulse",
    "PulseResponse",
    "half_sine",
    "simulate_fe_pulse",
    "solve_dynamic",
    "simulate_modal_pulse",
    "compare_pulse",
    "standard_pulses",
    "DEFAULT_STEP",
]

#: Default time step of the FE integration [s] (see :func:`compare_pulse` and the README).
DEFAULT_STEP = 5.0e-4
#: Newton stops when its increment is below this [m or rad] (exudyn residualMode 1).
NEWTON_INCREMENT_TOLERANCE = 1e-10
_LOADS = ("tau1", "tip_force")


def half_sine(t, amplitude: float, duration: float) -> np.ndarray:
    """Half-sine pulse ``amplitude sin(pi t / duration)`` for ``0 <= t <= duration``, else 0.

    Parameters
    ----------
    t : array_like
        Times [s].
    amplitude : float
        Peak value.
    duration : float
        Pulse length [s].

    Returns
    -------
    numpy.ndarray

    Examples
    --------
    >>> half_sine(np.array([0.0, 0.05, 0.1, 0.2]), 2.0, 0.1).round(12).tolist()
    [0.0, 2.0, 0.0, 0.0]
    """
    t = np.asarray(t, dtype=float)
    return np.where((t >= 0.0) & (t <= duration), amplitude * np.sin(math.pi * np.clip(t, 0.0, duration) / duration),
                    0.0)


@dataclasses.dataclass(frozen=True)
class Pulse:
    """A half-sine input pulse on one configuration.

    Parameters
    ----------
    load : {"tau1", "tip_force"}
        Joint-1 torque [N m] (pinned-spring joint) or horizontal tip force [N] along +y.
    amplitude : float
        Peak of the pulse [N m] or [N]; small, so that the geometrically exact FE model
        stays linear (peak deflections of a few mm).
    duration : float
        Pulse length [s], > 0.
    theta2, theta3 : float
        Configuration [rad].
    joint : Clamped or PinnedSpring
    t_end : float, optional
        Simulated time [s].
    preset : str, optional

    Examples
    --------
    >>> Pulse("tip_force", 0.1, 0.02, math.pi / 2, 0.0, Clamped()).t_end
    2.0
    """

    load: str
    amplitude: float
    duration: float
    theta2: float
    theta3: float
    joint: object
    t_end: float = 2.0
    preset: str = "paper"

    def __post_init__(self) -> None:
        if self.load not in _LOADS:
            raise ValueError(f"load = {self.load!r} is not allowed: it must be one of {_LOADS}")
        if self.load == "tau1" and not isinstance(self.joint, PinnedSpring):
            raise ValueError("load = 'tau1' needs a PinnedSpring joint: a clamp absorbs the joint torque")
        for name in ("amplitude", "duration", "t_end"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(v):
                raise ValueError(f"{name} = {v!r} is not allowed: it must be a finite number")
        if self.duration <= 0.0:
            raise ValueError(f"duration = {self.duration!r} s is out of range: it must be > 0")
        if not self.t_end > self.duration:
            raise ValueError(f"t_end = {self.t_end!r} s is out of range: it must exceed duration = {self.duration!r} s")

    @property
    def label(self) -> str:
        """Short description."""
        j = "clamped" if isinstance(self.joint, Clamped) else f"pinned K1={self.joint.K1:g}"
        return (f"{self.load} half-sine {self.duration * 1e3:g} ms, {j}, th2={math.degrees(self.theta2):.0f} "
                f"th3={math.degrees(self.theta3):.0f}")


def standard_pulses() -> tuple[Pulse, Pulse]:
    """The two acceptance pulses: (a) tau1 at a pinned-spring joint, (b) tip force at a clamped joint.

    (a) 1 N m peak, 20 ms, K1 = 100 N m/rad, theta2 = 90 deg, theta3 = 30 deg;
    (b) 1 N peak, 20 ms, clamped, theta2 = 90 deg, theta3 = 45 deg. A 20 ms half-sine
    has its spectrum's first zero at 150 Hz, so it excites every mode up to the fourth.

    Returns
    -------
    tuple of Pulse

    Examples
    --------
    >>> [p.load for p in standard_pulses()]
    ['tau1', 'tip_force']
    """
    r = math.radians
    return (Pulse("tau1", 1.0, 0.02, r(90), r(30), PinnedSpring(100.0)),
            Pulse("tip_force", 1.0, 0.02, r(90), r(45), Clamped()))


def _check_step(step: float, t_end: float) -> int:
    if isinstance(step, bool) or not isinstance(step, numbers.Real) or not math.isfinite(step) or step <= 0.0:
        raise ValueError(f"step = {step!r} s is out of range: it must be finite and > 0")
    n = int(round(t_end / step))
    if n < 10 or abs(n * step - t_end) > 1e-9 * t_end:
        raise ValueError(f"step = {step!r} s is not allowed: t_end = {t_end!r} s must be a whole number (>= 10) "
                         "of steps")
    return n


def solve_dynamic(mbs, *, n_steps: int, t_end: float, step: float, spectral_radius: float, label: str) -> None:
    """Run exudyn's generalized-alpha solver on an assembled system from rest, sensors every step.

    Newton tests its increment (``residualMode`` 1, :data:`NEWTON_INCREMENT_TOLERANCE`): the
    shear-stiffness penalty of the beams puts a round-off floor of 1e-6..1e-5 N under the
    residual that grows with the mesh, so a residual test would stall. The model has massless
    coordinates (Euler-Bernoulli sections), so it starts with zero accelerations instead of
    solving M a = f (every load is zero at t = 0).

    Parameters
    ----------
    mbs : exudyn MainSystem
        Assembled.
    n_steps : int
    t_end : float
        End time [s].
    step : float
        Time step [s] (also the sensors' write period).
    spectral_radius : float
        Generalized-alpha's rho_inf.
    label : str
        What is simulated, for the error message.

    Raises
    ------
    RuntimeError
        If the solver fails.
    """
    ss = exu.SimulationSettings()
    ti = ss.timeIntegration
    ti.numberOfSteps = n_steps
    ti.endTime = t_end
    ti.verboseMode = 0
    ti.newton.residualMode = 1
    ti.newton.relativeTolerance = NEWTON_INCREMENT_TOLERANCE
    ti.newton.absoluteTolerance = NEWTON_INCREMENT_TOLERANCE
    ti.generalizedAlpha.spectralRadius = float(spectral_radius)
    ti.generalizedAlpha.computeInitialAccelerations = False
    ss.solution.file.write = False
    ss.solution.sensors.writePeriod = step
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    if mbs.SolveDynamic(ss, solverType=exu.DynamicSolverType.GeneralizedAlpha) is False:
        raise RuntimeError(f"exudyn's dynamic solver failed on {label} at step {step!r} s")


def simulate_fe_pulse(pulse: Pulse, *, step: float = DEFAULT_STEP, elements_per_link: int = 32,
                      spectral_radius: float = 0.9, options: FEOptions | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Tip deflection of the exudyn model under a half-sine pulse (generalized-alpha, no damping).

    Parameters
    ----------
    pulse : Pulse
    step : float, optional
        Constant time step [s]; ``pulse.t_end`` must be a whole number of steps.
    elements_per_link : int, optional
    spectral_radius : float, optional
        Generalized-alpha rho_infinity in (0, 1]; < 1 damps only the unresolved
        (high-frequency, e.g. massless-rotation) dynamics.
    options : FEOptions, optional

    Raises
    ------
    ValueError
        For a bad step or spectral radius.
    RuntimeError
        If exudyn's solver fails.

    Returns
    -------
    t : numpy.ndarray, shape (N + 1,)
        Times [s], ``0, step, ..., t_end``.
    tip_deflection : numpy.ndarray, shape (N + 1,)
        Horizontal tip deflection y3(L3) [m] (along the paper's +y, i.e. -Z in exudyn).

    Examples
    --------
    >>> p = Pulse("tip_force", 0.05, 0.02, math.pi / 2, 0.0, Clamped(), t_end=0.05)
    >>> t, y = simulate_fe_pulse(p, step=1e-3, elements_per_link=4)
    >>> t.shape, bool(y.max() > 0)
    ((51,), True)
    """
    n_steps = _check_step(step, pulse.t_end)
    if not (isinstance(spectral_radius, numbers.Real) and 0.0 < spectral_radius <= 1.0):
        raise ValueError(f"spectral_radius = {spectral_radius!r} is out of range: it must lie in (0, 1]")
    params = ArmParameters.preset(pulse.preset)
    model = build_arm_model(params, theta2=pulse.theta2, theta3=pulse.theta3, joint=pulse.joint,
                            elements_per_link=elements_per_link, options=options)
    mbs = model.mbs
    A, T = float(pulse.amplitude), float(pulse.duration)

    def value(t: float) -> float:
        return A * math.sin(math.pi * t / T) if 0.0 <= t <= T else 0.0

    if pulse.load == "tau1":
        # joint-1 torque about the vertical axis (exudyn Y = the paper's z)
        mbs.AddLoad(eu.LoadTorqueVector(markerNumber=model.root_marker, loadVector=[0.0, 1.0, 0.0],
                                        loadVectorUserFunction=lambda mbs_, t, v: [0.0, value(t), 0.0]))
    else:
        # horizontal tip force along the paper's +y = exudyn -Z
        mbs.AddLoad(eu.LoadForceVector(markerNumber=model.tip_marker, loadVector=[0.0, 0.0, -1.0],
                                       loadVectorUserFunction=lambda mbs_, t, v: [0.0, 0.0, -value(t)]))
    sensor = mbs.AddSensor(eu.SensorNode(nodeNumber=model.nodes3[-1], storeInternal=True, writeToFile=False,
                                         outputVariableType=exu.OutputVariableType.Displacement))
    mbs.Assemble()
    solve_dynamic(mbs, n_steps=n_steps, t_end=pulse.t_end, step=step, spectral_radius=spectral_radius,
                  label=pulse.label)
    data = np.asarray(mbs.GetSensorStoredData(sensor))
    t, y = data[:, 0], -data[:, 3]
    grid = np.arange(n_steps + 1) * step
    if t.size != grid.size or np.abs(t - grid).max() > 1e-9:
        y = np.interp(grid, t, y)
    return grid, y


def simulate_modal_pulse(pulse: Pulse, times: np.ndarray, *, n_modes: int = 20, substeps: int = 10,
                         torsion: bool = True) -> np.ndarray:
    """The analytic modal response (``modal.response.ModalModel``, zero damping) at ``times``.

    The model's exact per-step update holds the input over each substep; the pulse is sampled
    at the substeps' midpoints (second-order accurate in the substep), with the static
    correction on, so the quasi-static part of the truncated modes is exact.

    Parameters
    ----------
    pulse : Pulse
    times : array_like
        Uniform output grid starting at 0 [s].
    n_modes : int, optional
    substeps : int, optional
        Modal steps per output interval.

    torsion : bool, optional

    Returns
    -------
    numpy.ndarray
        Tip deflection y3(L3) [m] at ``times``.

    Examples
    --------
    >>> p = Pulse("tip_force", 1.0, 0.02, math.pi / 2, 0.0, Clamped(), t_end=0.1)
    >>> y = simulate_modal_pulse(p, np.linspace(0.0, 0.1, 101), n_modes=6)
    >>> y.shape, bool(y[0] == 0.0), bool(y.max() > 0)
    ((101,), True, True)
    """
    times = np.asarray(times, dtype=float)
    params = ArmParameters.preset(pulse.preset)
    modes = solve_modes(params, theta2=pulse.theta2, theta3=pulse.theta3,
                        joint=analytic_joint(pulse.joint, pulse.theta2, torsion), n_modes=n_modes, torsion=torsion)
    model = ModalModel(modes, damping_ratio=0.0, static_correction=True)
    dt = (times[1] - times[0]) / substeps
    t = np.arange((times.size - 1) * substeps + 1) * dt
    u = np.zeros((t.size, 2))
    u[:, _LOADS.index(pulse.load)] = half_sine(t + 0.5 * dt, pulse.amplitude, pulse.duration)
    y, _ = model.simulate(t, u)
    # the feedthrough term uses u[k] at t[k]; evaluate it with the pulse's value at t[k] instead
    u_now = np.zeros_like(u)
    u_now[:, _LOADS.index(pulse.load)] = half_sine(t, pulse.amplitude, pulse.duration)
    y_tip = y[:, 0] + (u_now - u) @ model.D[0, :2]  # inputs tau1, tip_force
    return y_tip[::substeps]


@dataclasses.dataclass(frozen=True)
class PulseResponse:
    """FE and analytic tip deflections of one pulse, and their difference.

    Attributes
    ----------
    pulse : Pulse
    step : float
        FE time step [s].
    t, fe, analytic : numpy.ndarray
        Times [s] and tip deflections [m].
    peak : float
        Largest |analytic tip deflection| over the run [m].
    error : float
        ``max |fe - analytic| / peak``.
    seconds : float
        Wall time of the FE simulation.
    """

    pulse: Pulse
    step: float
    t: np.ndarray
    fe: np.ndarray
    analytic: np.ndarray
    peak: float
    error: float
    seconds: float


def compare_pulse(pulse: Pulse, *, step: float = DEFAULT_STEP, elements_per_link: int = 32, n_modes: int = 20,
                  options: FEOptions | None = None) -> PulseResponse:
    """Run the FE simulation of ``pulse`` and compare it with the analytic modal response.

    Parameters
    ----------
    pulse : Pulse
    step : float, optional
        FE time step [s].
    elements_per_link : int, optional
    n_modes : int, optional
        Modes of the analytic model.
    options : FEOptions, optional

    Returns
    -------
    PulseResponse
        ``error`` is the largest deviation over the whole run relative to the peak tip
        deflection (the acceptance bound is <= 1 %).

    Examples
    --------
    >>> p = Pulse("tip_force", 0.05, 0.02, math.pi / 2, 0.0, Clamped(), t_end=0.1)
    >>> r = compare_pulse(p, step=5e-4, elements_per_link=8, n_modes=8)
    >>> bool(r.error < 0.01)
    True
    """
    import time

    t0 = time.perf_counter()
    t, y_fe = simulate_fe_pulse(pulse, step=step, elements_per_link=elements_per_link, options=options)
    seconds = time.perf_counter() - t0
    y_an = simulate_modal_pulse(pulse, t, n_modes=n_modes)
    peak = float(np.abs(y_an).max())
    return PulseResponse(pulse=pulse, step=step, t=t, fe=y_fe, analytic=y_an, peak=peak,
                         error=float(np.abs(y_fe - y_an).max() / peak), seconds=seconds)
