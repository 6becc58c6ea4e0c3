"""Joint-1 motion in the time domain: exudyn slews of the geometrically exact arm against the linear modal model.

Three drives of joint 1 (the vertical axis), all on the same exudyn model of the arm
(:func:`fe_reference.model.build_arm_model` with a revolute root and no joint inertia), to
which this module adds the joint:

- ``"clamped"``: the root's rotation about the vertical is *prescribed*, ``theta1(t)``, by an
  ``ObjectConnectorCoordinate`` with an offset user function; its Lagrange multiplier is the
  torque the clamp applies to the arm.
- ``"pinned"``: the servo. A 1-D rotational body of inertia J1 (``ObjectRotationalMass1D``) is
  tied to the root's rotation by a coordinate constraint (whose multiplier is then the torque
  transmitted between the joint body and link 2: the section moment at link 2's root), and a
  torsional spring K1 to the base whose reference angle follows the slew: the spring torque is
  ``K1 (theta_ref(t) - theta)``, written as the fixed spring ``-K1 theta`` plus the torque
  ``K1 theta_ref(t)`` on the joint body (the same force, exactly).
- ``"free"``: the same joint body without the spring, under a half-sine joint torque.

Frames: exudyn's global Y is joint 1's axis and the arm lies in the X-Y plane; the base frame of
:mod:`modal.geometry` is ``x = X, y = -Z, z = Y``, so a rotation theta about +Y is the rotation
theta1 about +z, and the horizontal deflection direction is ``n(theta) = (-sin theta, cos theta, 0)``.
A tip at ``p`` (base frame) is deflected from the rigid arm turned by theta by
``(p - R(theta) p0) . n(theta) = p . n(theta)`` (the rigid tip ``R(theta) p0`` is normal to n).
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import time

import numpy as np

from modal import ArmParameters, PinnedSpring

from ._exudyn import exu, eu
from .model import FEOptions, build_arm_model
from .transient import DEFAULT_STEP, NEWTON_INCREMENT_TOLERANCE, half_sine

__all__ = [
    "Slew",
    "AccelerationRamp",
    "TorquePulse",
    "SlewCase",
    "FESlewResponse",
    "DRIVES",
    "simulate_fe_slew",
    "rigid_inertia_fe",
]

#: The joint-1 drives: prescribed rotation, servo spring with a moving reference, free joint under a torque.
DRIVES = ("clamped", "pinned", "free")


def _check_number(name: str, value: object, *, positive: bool = False, nonnegative: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {value!r} ({type(value).__name__})")
    x = float(value)
    if not math.isfinite(x):
        raise ValueError(f"{name} = {x!r} is not allowed: it must be finite")
    if positive and not x > 0.0:
        raise ValueError(f"{name} = {x!r} is out of range: it must be > 0")
    if nonnegative and not x >= 0.0:
        raise ValueError(f"{name} = {x!r} is out of range: it must be >= 0")
    return x


@dataclasses.dataclass(frozen=True)
class Slew:
    """A cycloidal joint-1 slew: ``theta1 = A (s - sin(2 pi s) / (2 pi))``, ``s = (t - start) / T``.

    Rest to rest: zero rate and acceleration at both ends, the acceleration a full sine
    ``2 pi A / T^2 sin(2 pi s)``; ``theta1 = 0`` before ``start`` and ``A`` after ``start + T``.

    Parameters
    ----------
    amplitude : float
        Slew angle A [rad] (any sign).
    duration : float
        Slew time T [s], > 0.
    start : float, optional
        Start time [s], >= 0.

    Examples
    --------
    >>> s = Slew(0.05, 0.4)
    >>> float(s.theta1(0.2)), float(s.omega1(0.2)), float(s.theta1(1.0))
    (0.025, 0.25, 0.05)
    >>> round(float(s.alpha1(0.1)), 9) == round(2 * math.pi * 0.05 / 0.4**2, 9)
    True
    """

    amplitude: float
    duration: float
    start: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "amplitude", _check_number("amplitude", self.amplitude))
        object.__setattr__(self, "duration", _check_number("duration", self.duration, positive=True))
        object.__setattr__(self, "start", _check_number("start", self.start, nonnegative=True))

    @property
    def end(self) -> float:
        """Time the slew ends [s]."""
        return self.start + self.duration

    def _s(self, t) -> np.ndarray:
        return np.clip((np.asarray(t, dtype=float) - self.start) / self.duration, 0.0, 1.0)

    def theta1(self, t) -> np.ndarray:
        """Joint angle [rad] at times ``t`` [s]."""
        s = self._s(t)
        return self.amplitude * (s - np.sin(2.0 * math.pi * s) / (2.0 * math.pi))

    def omega1(self, t) -> np.ndarray:
        """Joint rate [rad/s] at times ``t`` [s]."""
        s = self._s(t)
        return self.amplitude / self.duration * (1.0 - np.cos(2.0 * math.pi * s))

    def alpha1(self, t) -> np.ndarray:
        """Joint acceleration [rad/s^2] at times ``t`` [s]."""
        s = self._s(t)
        return 2.0 * math.pi * self.amplitude / self.duration**2 * np.sin(2.0 * math.pi * s)

    @property
    def peak_acceleration(self) -> float:
        """Largest |alpha1| [rad/s^2]: ``2 pi |A| / T^2``."""
        return 2.0 * math.pi * abs(self.amplitude) / self.duration**2


@dataclasses.dataclass(frozen=True)
class AccelerationRamp:
    """Joint-1 motion whose acceleration rises smoothly to a constant: the quasi-static load case.

    ``alpha1 = alpha (s - sin(2 pi s) / (2 pi))`` with ``s = (t - start) / rise`` clipped to
    [0, 1]: the acceleration has a continuous rate, zero at both ends of the rise, and stays at
    ``alpha`` after it; rate and angle are its exact integrals from rest.

    Parameters
    ----------
    alpha : float
        Final joint acceleration [rad/s^2].
    rise : float
        Rise time [s], > 0.
    start : float, optional
        Start time [s], >= 0.

    Examples
    --------
    >>> r = AccelerationRamp(0.1, 1.0)
    >>> float(r.alpha1(2.0)), round(float(r.omega1(1.0)), 12), round(float(r.omega1(2.0)), 12)
    (0.1, 0.05, 0.15)
    """

    alpha: float
    rise: float
    start: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "alpha", _check_number("alpha", self.alpha))
        object.__setattr__(self, "rise", _check_number("rise", self.rise, positive=True))
        object.__setattr__(self, "start", _check_number("start", self.start, nonnegative=True))

    def alpha1(self, t) -> np.ndarray:
        """Joint acceleration [rad/s^2] at times ``t`` [s]."""
        s = np.clip((np.asarray(t, dtype=float) - self.start) / self.rise, 0.0, 1.0)
        return self.alpha * (s - np.sin(2.0 * math.pi * s) / (2.0 * math.pi))

    def omega1(self, t) -> np.ndarray:
        """Joint rate [rad/s] at times ``t`` [s]."""
        tau = np.maximum(np.asarray(t, dtype=float) - self.start, 0.0)
        s = np.minimum(tau / self.rise, 1.0)
        during = self.alpha * self.rise * (0.5 * s**2 + (np.cos(2.0 * math.pi * s) - 1.0) / (4.0 * math.pi**2))
        return during + self.alpha * np.maximum(tau - self.rise, 0.0)

    def theta1(self, t) -> np.ndarray:
        """Joint angle [rad] at times ``t`` [s]."""
        tau = np.maximum(np.asarray(t, dtype=float) - self.start, 0.0)
        s = np.minimum(tau / self.rise, 1.0)
        during = self.alpha * self.rise**2 * (s**3 / 6.0 + np.sin(2.0 * math.pi * s) / (8.0 * math.pi**3)
                                              - s / (4.0 * math.pi**2))
        after = np.maximum(tau - self.rise, 0.0)
        return during + 0.5 * self.alpha * self.rise * after + 0.5 * self.alpha * after**2


@dataclasses.dataclass(frozen=True)
class TorquePulse:
    """A half-sine joint-1 torque ``amplitude sin(pi (t - start) / duration)`` (:func:`transient.half_sine`).

    Parameters
    ----------
    amplitude : float
        Peak torque [N m], about the vertical in the theta1 sense.
    duration : float
        Pulse length [s], > 0.
    start : float, optional
        Start time [s], >= 0.

    Examples
    --------
    >>> p = TorquePulse(1.0, 0.1)
    >>> float(p.torque(0.05)), round(p.impulse, 12) == round(0.2 / math.pi, 12)
    (1.0, True)
    """

    amplitude: float
    duration: float
    start: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "amplitude", _check_number("amplitude", self.amplitude))
        object.__setattr__(self, "duration", _check_number("duration", self.duration, positive=True))
        object.__setattr__(self, "start", _check_number("start", self.start, nonnegative=True))

    @property
    def end(self) -> float:
        """Time the pulse ends [s]."""
        return self.start + self.duration

    @property
    def impulse(self) -> float:
        """Torque impulse ``2 amplitude duration / pi`` [N m s]."""
        return 2.0 * self.amplitude * self.duration / math.pi

    def torque(self, t) -> np.ndarray:
        """Torque [N m] at times ``t`` [s]."""
        return half_sine(np.asarray(t, dtype=float) - self.start, self.amplitude, self.duration)


@dataclasses.dataclass(frozen=True)
class SlewCase:
    """One joint-1 motion of one arm configuration.

    Parameters
    ----------
    drive : {"clamped", "pinned", "free"}
        Prescribed rotation, servo spring K1 following a reference, or free joint under a torque.
    motion : Slew or AccelerationRamp or TorquePulse
        The prescribed angle (clamped), the servo reference (pinned), or the joint torque (free).
    K1 : float, optional
        Servo stiffness [N m/rad] of the pinned drive (> 0); ignored otherwise.
    theta2, theta3 : float, optional
        Configuration [rad]; default the standard arm, 90 deg and 30 deg.
    t_end : float, optional
        Simulated time [s].
    preset : str, optional
        ``ArmParameters.preset`` name, unless ``params`` is given.
    params : ArmParameters, optional
        The arm's parameters (overrides ``preset``). The clamp ignores J1 (prescribed motion).

    Examples
    --------
    >>> c = SlewCase("clamped", Slew(0.05, 0.4))
    >>> c.label
    'clamped, cycloidal slew 0.05 rad in 0.4 s, th2=90 th3=30'
    >>> SlewCase("free", Slew(0.05, 0.4))
    Traceback (most recent call last):
    ...
    ValueError: motion = Slew(amplitude=0.05, duration=0.4, start=0.0) is not allowed with drive 'free': it needs a TorquePulse
    """

    drive: str
    motion: object
    K1: float = 100.0
    theta2: float = math.pi / 2
    theta3: float = math.radians(30.0)
    t_end: float = 2.0
    preset: str = "paper"
    params: ArmParameters | None = None

    def __post_init__(self) -> None:
        if self.drive not in DRIVES:
            raise ValueError(f"drive = {self.drive!r} is not allowed: it must be one of {DRIVES}")
        angle_motion = isinstance(self.motion, (Slew, AccelerationRamp))
        if self.drive == "free" and not isinstance(self.motion, TorquePulse):
            raise ValueError(f"motion = {self.motion!r} is not allowed with drive 'free': it needs a TorquePulse")
        if self.drive != "free" and not angle_motion:
            raise ValueError(f"motion = {self.motion!r} is not allowed with drive {self.drive!r}: it needs a Slew or "
                             "an AccelerationRamp (the prescribed or reference angle)")
        object.__setattr__(self, "K1", _check_number("K1", self.K1, nonnegative=True))
        if self.drive == "pinned" and not self.K1 > 0.0:
            raise ValueError(f"K1 = {self.K1!r} is out of range for the pinned drive: it must be > 0 "
                             "(K1 = 0 is the free drive)")
        object.__setattr__(self, "t_end", _check_number("t_end", self.t_end, positive=True))
        if self.params is not None and not isinstance(self.params, ArmParameters):
            raise TypeError(f"params must be an ArmParameters or None, got {type(self.params).__name__}")

    @property
    def arm(self) -> ArmParameters:
        """The arm's parameters."""
        return self.params if self.params is not None else ArmParameters.preset(self.preset)

    @property
    def label(self) -> str:
        """Short description."""
        m = self.motion
        if isinstance(m, Slew):
            what = f"cycloidal slew {m.amplitude:g} rad in {m.duration:g} s"
        elif isinstance(m, AccelerationRamp):
            what = f"acceleration ramp to {m.alpha:g} rad/s^2 in {m.rise:g} s"
        else:
            what = f"half-sine torque {m.amplitude:g} N m, {m.duration * 1e3:g} ms"
        drive = f"pinned K1={self.K1:g}" if self.drive == "pinned" else self.drive
        return f"{drive}, {what}, th2={math.degrees(self.theta2):.0f} th3={math.degrees(self.theta3):.0f}"

    def reference(self, t) -> np.ndarray:
        """The prescribed (clamped) or reference (pinned) angle [rad]; 0 for the free drive."""
        if self.drive == "free":
            return np.zeros_like(np.asarray(t, dtype=float))
        return self.motion.theta1(t)

    def reference_acceleration(self, t) -> np.ndarray:
        """``alpha1`` of the prescribed or reference angle [rad/s^2]; 0 for the free drive."""
        if self.drive == "free":
            return np.zeros_like(np.asarray(t, dtype=float))
        return self.motion.alpha1(t)

    def joint_torque_input(self, t) -> np.ndarray:
        """The applied joint torque [N m] of the free drive; 0 otherwise."""
        if self.drive != "free":
            return np.zeros_like(np.asarray(t, dtype=float))
        return self.motion.torque(t)


@dataclasses.dataclass(frozen=True)
class FESlewResponse:
    """The exudyn response of one :class:`SlewCase`, per time sample (SI units, modal base frame).

    Attributes
    ----------
    case : SlewCase
    step : float
        Time step [s].
    elements_per_link : int
    t : numpy.ndarray
        Times ``0, step, ..., t_end`` [s].
    theta1_ref : numpy.ndarray
        Prescribed / reference angle [rad] (0 for the free drive).
    theta1, omega1 : numpy.ndarray
        Actual joint angle [rad] and rate [rad/s] (the root's rotation about the vertical).
    tip_deflection_elastic : numpy.ndarray
        Tip deflection from the rigid arm at the actual joint angle, along n(theta1) [m].
    tip_deflection : numpy.ndarray
        Tip deflection from the rigid arm at the reference angle, along n(theta1_ref) [m].
    joint_torque : numpy.ndarray
        Torque the drive exerts about the vertical [N m]: clamp (constraint torque of the
        prescribed rotation, on the arm), servo spring ``K1 (theta1_ref - theta1)`` (on the joint
        body), applied torque (free).
    joint1_reaction_torque : numpy.ndarray
        Section moment at link 2's root about the vertical, in the sense of the modal model's
        ``joint1_reaction_torque`` (the torque link 2 exerts on joint 1; with the clamp, minus the
        clamp's torque), from the equilibrium of the root node (a constraint multiplier) [N m].
    angular_momentum : numpy.ndarray or None
        Angular momentum about the vertical of arm plus joint body [N m s] (if requested).
    seconds : float
        Wall time of the exudyn simulation [s].
    """

    case: SlewCase
    step: float
    elements_per_link: int
    t: np.ndarray
    theta1_ref: np.ndarray
    theta1: np.ndarray
    omega1: np.ndarray
    tip_deflection_elastic: np.ndarray
    tip_deflection: np.ndarray
    joint_torque: np.ndarray
    joint1_reaction_torque: np.ndarray
    angular_momentum: np.ndarray | None
    seconds: float


def _check_step(step: float, t_end: float) -> int:
    if isinstance(step, bool) or not isinstance(step, numbers.Real) or not math.isfinite(step) or step <= 0.0:
        raise ValueError(f"step = {step!r} s is out of range: it must be finite and > 0")
    n = int(round(t_end / step))
    if n < 10 or abs(n * step - t_end) > 1e-9 * t_end:
        raise ValueError(f"step = {step!r} s is not allowed: t_end = {t_end!r} s must be a whole number (>= 10) "
                         "of steps")
    return n


def _rot_y(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _build(case: SlewCase, elements_per_link: int, options: FEOptions | None, torsion: bool):
    """The arm with a revolute root and no joint inertia, plus the drive. Returns (model, items)."""
    params = dataclasses.replace(case.arm, J1=0.0)
    model = build_arm_model(params, theta2=case.theta2, theta3=case.theta3, joint=PinnedSpring(0.0),
                            torsion=torsion, elements_per_link=elements_per_link, options=options)
    mbs = model.mbs
    ground = mbs.AddNode(eu.NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
    m_ground = mbs.AddMarker(eu.MarkerNodeCoordinate(nodeNumber=ground, coordinate=0))
    # rotation of link 2's root about the vertical (exudyn Y): Rxyz coordinate 4 (exactly the
    # rotation angle about global Y while the revolute joint holds the other two at rest)
    m_root = mbs.AddMarker(eu.MarkerNodeCoordinate(nodeNumber=model.nodes2[0], coordinate=4))
    items = {}
    if case.drive == "clamped":
        motion = case.motion
        items["constraint"] = mbs.AddObject(eu.ObjectConnectorCoordinate(
            markerNumbers=[m_ground, m_root],
            offsetUserFunction=lambda mbs_, t, i, offset: float(motion.theta1(t)),
            offsetUserFunction_t=lambda mbs_, t, i, offset: float(motion.omega1(t))))
    else:
        J1 = case.arm.J1
        joint = mbs.AddNode(eu.Node1D(referenceCoordinates=[0.0]))
        items["joint_node"] = joint
        m_joint = mbs.AddMarker(eu.MarkerNodeCoordinate(nodeNumber=joint, coordinate=0))
        # J1 = 0 would leave the joint coordinate massless: a tiny inertia keeps M regular there
        mbs.AddObject(eu.ObjectRotationalMass1D(nodeNumber=joint, physicsInertia=J1 if J1 > 0.0 else 1e-12))
        # the joint body turns with link 2's root: the multiplier is the torque between them
        items["constraint"] = mbs.AddObject(eu.ObjectConnectorCoordinate(markerNumbers=[m_joint, m_root]))
        if case.drive == "pinned":
            K1, motion = case.K1, case.motion
            mbs.AddObject(eu.ObjectConnectorCoordinateSpringDamper(markerNumbers=[m_ground, m_joint], stiffness=K1,
                                                                    damping=0.0))
            # K1 (theta_ref - theta) = -K1 theta (the spring) + K1 theta_ref(t) (this load)
            mbs.AddLoad(eu.LoadCoordinate(markerNumber=m_joint, load=0.0,
                                          loadUserFunction=lambda mbs_, t, load: K1 * float(motion.theta1(t))))
        else:
            pulse = case.motion
            mbs.AddLoad(eu.LoadCoordinate(markerNumber=m_joint, load=0.0,
                                          loadUserFunction=lambda mbs_, t, load: float(pulse.torque(t))))
    return model, items


def rigid_inertia_fe(model, joint_node: int | None = None) -> tuple[float, np.ndarray, np.ndarray]:
    """Rigid inertia about the vertical of an exudyn arm model: ``r^T M r`` with its linearized mass.

    ``r`` is the rigid rotation about the vertical (exudyn Y) per unit angle: every beam node
    moves by ``-X`` along Z and turns by 1 about Y (and the joint coordinate, if any, by 1).

    Parameters
    ----------
    model : ArmFEModel
        Assembled, at its reference configuration.
    joint_node : int, optional
        A ``Node1D`` joint coordinate turning with the root.

    Returns
    -------
    J : float
        Rigid inertia [kg m^2].
    M : numpy.ndarray
        The full linearized ODE2 mass matrix.
    r : numpy.ndarray
        The rigid rotation vector.

    Examples
    --------
    >>> import math
    >>> from modal import ArmParameters, PinnedSpring
    >>> p = ArmParameters.preset()
    >>> m = build_arm_model(p, theta2=math.pi / 2, theta3=0.0, joint=PinnedSpring(1.0), elements_per_link=4)
    >>> J, _, _ = rigid_inertia_fe(m)   # J1 + rods + elbow and tip bodies, straight arm
    >>> L = p.L2 + p.L3
    >>> exact = (p.J1 + p.rho2 * p.L2**3 / 3 + p.rho3 * (L**3 - p.L2**3) / 3 + p.Mc * p.L2**2 + p.Ic
    ...          + p.Mtip * L**2 + p.Itip)
    >>> abs(J / exact - 1) < 1e-12
    True
    """
    M = np.asarray(model.mbs.ComputeLinearizedSystem()[0])
    r = np.zeros(M.shape[0])
    for node in list(model.nodes2) + list(model.nodes3):
        idx = model.node_coordinates(node)
        X = model.mbs.GetNodeOutput(node, exu.OutputVariableType.Position, configuration=exu.ConfigurationType.Reference)[0]
        r[idx[2]] = -X
        r[idx[4]] = 1.0
    if joint_node is not None:
        r[model.mbs.GetNodeODE2Index(joint_node)] = 1.0
    return float(r @ M @ r), M, r


def simulate_fe_slew(case: SlewCase, *, step: float = DEFAULT_STEP, elements_per_link: int = 32,
                     spectral_radius: float = 0.9, options: FEOptions | None = None, torsion: bool = True,
                     angular_momentum: bool = False) -> FESlewResponse:
    """Simulate one joint-1 motion on the geometrically exact exudyn model (generalized-alpha, no damping).

    Same integration as :func:`fe_reference.transient.simulate_fe_pulse`: generalized-alpha
    with rho_inf = 0.9, sparse solver, Newton on its increment (1e-10), starting from rest
    without an initial acceleration solve (every motion starts from rest with zero load).

    Parameters
    ----------
    case : SlewCase
    step : float, optional
        Constant time step [s]; ``case.t_end`` must be a whole number of steps.
    elements_per_link : int, optional
    spectral_radius : float, optional
        Generalized-alpha rho_infinity in (0, 1].
    options : FEOptions, optional
    torsion : bool, optional
    angular_momentum : bool, optional
        Also record the angular momentum about the vertical (linearized mass matrix applied to
        the nodal velocities turned back by the joint angle; costs a Python call per step).

    Returns
    -------
    FESlewResponse

    Raises
    ------
    ValueError
        For a bad step or spectral radius.
    RuntimeError
        If exudyn's solver fails.

    Examples
    --------
    >>> c = SlewCase("clamped", Slew(0.01, 0.1), t_end=0.05)
    >>> r = simulate_fe_slew(c, step=1e-3, elements_per_link=4)
    >>> r.t.shape, bool(r.tip_deflection_elastic[20] < 0)   # the tip lags while the joint accelerates
    ((51,), True)
    """
    n_steps = _check_step(step, case.t_end)
    if isinstance(spectral_radius, bool) or not isinstance(spectral_radius, numbers.Real) \
            or not 0.0 < spectral_radius <= 1.0:
        raise ValueError(f"spectral_radius = {spectral_radius!r} is out of range: it must lie in (0, 1]")
    model, items = _build(case, elements_per_link, options, torsion)
    mbs = model.mbs
    OV = exu.OutputVariableType
    s_tip = mbs.AddSensor(eu.SensorNode(nodeNumber=model.nodes3[-1], storeInternal=True, writeToFile=False,
                                        outputVariableType=OV.Position))
    s_q = mbs.AddSensor(eu.SensorNode(nodeNumber=model.nodes2[0], storeInternal=True, writeToFile=False,
                                      outputVariableType=OV.Coordinates))
    s_v = mbs.AddSensor(eu.SensorNode(nodeNumber=model.nodes2[0], storeInternal=True, writeToFile=False,
                                      outputVariableType=OV.Coordinates_t))
    s_f = mbs.AddSensor(eu.SensorObject(objectNumber=items["constraint"], storeInternal=True, writeToFile=False,
                                        outputVariableType=OV.Force))
    mbs.Assemble()
    H = None
    if angular_momentum:
        _, M, r = rigid_inertia_fe(model, items.get("joint_node"))
        Mr = M @ r
        nodes = list(model.nodes2) + list(model.nodes3)
        idx = np.array([model.node_coordinates(k) for k in nodes])
        joint_index = mbs.GetNodeODE2Index(items["joint_node"]) if "joint_node" in items else None
        root4 = model.node_coordinates(model.nodes2[0])[4]
        H_list = []

        def record(mbs_, t):
            th = float(mbs_.systemData.GetODE2Coordinates()[root4])
            R = _rot_y(-th)
            v = np.zeros(M.shape[0])
            for k, node in enumerate(nodes):
                v[idx[k, :3]] = R @ np.asarray(mbs_.GetNodeOutput(node, OV.Velocity))
                v[idx[k, 3:]] = R @ np.asarray(mbs_.GetNodeOutput(node, OV.AngularVelocity))
            if joint_index is not None:
                v[joint_index] = mbs_.systemData.GetODE2Coordinates_t()[joint_index]
            H_list.append((t, float(Mr @ v)))
            return True

        mbs.SetPostStepUserFunction(record)
    ss = exu.SimulationSettings()
    ti = ss.timeIntegration
    ti.numberOfSteps = n_steps
    ti.endTime = case.t_end
    ti.verboseMode = 0
    ti.newton.residualMode = 1
    ti.newton.relativeTolerance = NEWTON_INCREMENT_TOLERANCE
    ti.newton.absoluteTolerance = NEWTON_INCREMENT_TOLERANCE
    ti.generalizedAlpha.spectralRadius = float(spectral_radius)
    ti.generalizedAlpha.computeInitialAccelerations = False
    ss.solution.file.write = False
    ss.solution.sensors.writePeriod = step
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    t0 = time.perf_counter()
    ok = mbs.SolveDynamic(ss, solverType=exu.DynamicSolverType.GeneralizedAlpha)
    seconds = time.perf_counter() - t0
    if ok is False:
        raise RuntimeError(f"exudyn's dynamic solver failed on {case.label} at step {step!r} s")
    grid = np.arange(n_steps + 1) * step

    def series(sensor, column):
        d = np.asarray(mbs.GetSensorStoredData(sensor))
        if d.shape[0] != grid.size or np.abs(d[:, 0] - grid).max() > 1e-9:
            return np.interp(grid, d[:, 0], d[:, column])
        return d[:, column]

    X, Z = series(s_tip, 1), series(s_tip, 3)
    x, y = X, -Z  # modal base frame
    theta = series(s_q, 1 + 4)
    omega = series(s_v, 1 + 4)
    lam = series(s_f, 1)
    ref = case.reference(grid)
    d_el = -x * np.sin(theta) + y * np.cos(theta)
    d_ref = -x * np.sin(ref) + y * np.cos(ref)
    if case.drive == "clamped":
        # the multiplier of  theta_root - theta1(t) = 0  acts on the root as -lambda
        joint_torque = -lam
        reaction = lam
    else:
        joint_torque = case.K1 * (ref - theta) if case.drive == "pinned" else case.motion.torque(grid)
        # the multiplier of  theta_root - theta_joint = 0: +lambda on the joint body, -lambda on link 2
        reaction = lam
    if H is None and angular_momentum:
        h = np.array(H_list)
        H = np.interp(grid, np.concatenate([[0.0], h[:, 0]]), np.concatenate([[0.0], h[:, 1]]))
    return FESlewResponse(case=case, step=float(step), elements_per_link=int(elements_per_link), t=grid,
                          theta1_ref=ref, theta1=theta, omega1=omega, tip_deflection_elastic=d_el,
                          tip_deflection=d_ref, joint_torque=joint_torque, joint1_reaction_torque=reaction,
                          angular_momentum=H, seconds=seconds)
