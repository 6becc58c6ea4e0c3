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

A case may also move the elbow while joint 1 moves (``SlewCase(elbow=Slew(...))``, the combined
slew): the kink joint between links 2 and 3 then turns link 3 by the prescribed change of theta3
about the normal to the arm's plane (``build_arm_model(elbow_offset=...)``). The FE arm is 3-D, so
this also sets off in-plane (vertical) vibration, which joint 1's rate couples back into the
horizontal plane (``FEOptions(inplane_bending_factor=...)`` stiffens it away). The linear
counterpart with a moving configuration is the FMU's (``flexarm/validation/combined_slew.py``), not
:func:`simulate_modal_slew`, which holds one configuration.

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
from .transient import DEFAULT_STEP, half_sine, solve_dynamic

__all__ = [
    "Slew",
    "AccelerationRamp",
    "TorquePulse",
    "SlewCase",
    "FESlewResponse",
    "DRIVES",
    "simulate_fe_slew",
    "rigid_inertia_fe",
    "simulate_modal_slew",
    "SlewComparison",
    "compare_slew",
    "standard_slews",
    "COMPARED",
    "EnvelopeRow",
    "envelope_table",
    "fit_rule_of_thumb",
    "envelope_figure",
    "format_envelope",
    "main",
]

#: Outputs compared between the FE and the modal model, each relative to its own peak.
COMPARED = ("tip_deflection_elastic", "tip_deflection", "theta1", "joint_torque", "joint1_reaction_torque")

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
    elbow : Slew, optional
        A prescribed elbow motion while joint 1 moves (the combined slew): ``theta3(t) = theta3 +
        elbow.theta1(t)``, the Slew's angle read as the change of theta3 [rad]. Default ``None``:
        the elbow is held at ``theta3``.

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
    elbow: Slew | None = None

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
        if self.elbow is not None:
            if not isinstance(self.elbow, Slew):
                raise TypeError(f"elbow must be a Slew (the change of theta3) or None, got {self.elbow!r}")
            final = self.theta3 + self.elbow.amplitude
            if not -math.pi <= final <= math.pi:
                raise ValueError(f"elbow = {self.elbow!r} is out of range: theta3 would reach {final!r} rad, "
                                 "outside [-pi, pi]")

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
        label = f"{drive}, {what}, th2={math.degrees(self.theta2):.0f} th3={math.degrees(self.theta3):.0f}"
        if self.elbow is not None:
            e = self.elbow
            label += (f", th3 {math.degrees(e.amplitude):+g} deg in {e.duration:g} s"
                      + (f" from {e.start:g} s" if e.start else ""))
        return label

    def elbow_angle(self, t) -> np.ndarray:
        """theta3 [rad] at times ``t`` [s] (constant unless :attr:`elbow` moves it)."""
        t = np.asarray(t, dtype=float)
        if self.elbow is None:
            return np.full(t.shape, float(self.theta3))
        return self.theta3 + self.elbow.theta1(t)

    def elbow_rate(self, t) -> np.ndarray:
        """theta3' [rad/s] at times ``t`` [s]."""
        t = np.asarray(t, dtype=float)
        if self.elbow is None:
            return np.zeros(t.shape)
        return self.elbow.omega1(t)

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
    tip_deflection_inplane : numpy.ndarray or None
        In-plane (vertical-plane) tip deflection from the rigid arm at theta3(t): the tip turned
        back by the actual joint angle, minus the rigid tip ``L2 e2 + L3 e3(theta3(t))``, along
        link 3's in-plane normal at theta3(t) (positive away from link 2's side) [m]. It is the
        vibration of the vertical subsystem, which the horizontal model does not have.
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
    tip_deflection_inplane: np.ndarray | None = None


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
    elbow_offset = None
    if case.elbow is not None:
        elbow = case.elbow
        elbow_offset = lambda t: float(elbow.theta1(t))  # noqa: E731
    model = build_arm_model(params, theta2=case.theta2, theta3=case.theta3, joint=PinnedSpring(0.0),
                            torsion=torsion, elements_per_link=elements_per_link, options=options,
                            elbow_offset=elbow_offset)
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
        mbs.AddObject(eu.ObjectRotationalMass1D(nodeNumber=joint, inertia=J1 if J1 > 0.0 else 1e-12))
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
    t0 = time.perf_counter()
    solve_dynamic(mbs, n_steps=n_steps, t_end=case.t_end, step=step, spectral_radius=spectral_radius,
                  label=case.label)
    seconds = time.perf_counter() - t0
    grid = np.arange(n_steps + 1) * step

    def series(sensor, column):
        d = np.asarray(mbs.GetSensorStoredData(sensor))
        if d.shape[0] != grid.size or np.abs(d[:, 0] - grid).max() > 1e-9:
            return np.interp(grid, d[:, 0], d[:, column])
        return d[:, column]

    X, Y, Z = series(s_tip, 1), series(s_tip, 2), series(s_tip, 3)
    x, y = X, -Z  # modal base frame
    theta = series(s_q, 1 + 4)
    omega = series(s_v, 1 + 4)
    lam = series(s_f, 1)
    ref = case.reference(grid)
    d_el = -x * np.sin(theta) + y * np.cos(theta)
    d_ref = -x * np.sin(ref) + y * np.cos(ref)
    # in the arm's plane: the tip turned back by the joint angle about the vertical, against the rigid arm
    p = case.arm
    a2 = 0.5 * math.pi - case.theta2
    a3 = a2 + case.elbow_angle(grid)
    X_back = x * np.cos(theta) + y * np.sin(theta)
    d_in = ((X_back - p.L2 * math.cos(a2) - p.L3 * np.cos(a3)) * -np.sin(a3)
            + (Y - p.L2 * math.sin(a2) - p.L3 * np.sin(a3)) * np.cos(a3))
    if case.drive == "clamped":
        # the multiplier of  theta_root - theta1(t) = 0  acts on the root as -lambda
        joint_torque = -lam
        reaction = lam
    else:
        joint_torque = case.K1 * (ref - theta) if case.drive == "pinned" else case.motion.torque(grid)
        # the multiplier of  theta_root - theta_joint = 0: +lambda on the joint body, -lambda on link 2
        reaction = lam
    if angular_momentum:
        h = np.array(H_list)
        H = np.interp(grid, np.concatenate([[0.0], h[:, 0]]), np.concatenate([[0.0], h[:, 1]]))
    return FESlewResponse(case=case, step=float(step), elements_per_link=int(elements_per_link), t=grid,
                          theta1_ref=ref, theta1=theta, omega1=omega, tip_deflection_elastic=d_el,
                          tip_deflection=d_ref, joint_torque=joint_torque, joint1_reaction_torque=reaction,
                          angular_momentum=H, seconds=seconds, tip_deflection_inplane=d_in)


def simulate_modal_slew(case: SlewCase, times, *, n_modes: int = 20, substeps: int = 10,
                        torsion: bool = True) -> dict[str, np.ndarray]:
    """The linear modal response (``modal.response.ModalModel``, zero damping) of ``case`` at ``times``.

    Inputs: ``alpha1`` = the prescribed (clamped) or reference (pinned) angle's acceleration,
    ``tau1`` = the free drive's torque. The model holds each input over its step, so the inputs
    are sampled at the midpoints of ``substeps`` substeps per output interval (second order), and
    the feedthrough (static correction) is re-evaluated with the inputs at the output times.
    The joint is the complete kinematics, ``PinnedSpring(K1, root_twist=True)`` (``K1 = 0`` for the
    free drive), as the 3-D FE model has; the clamp is ``Clamped()``.

    Parameters
    ----------
    case : SlewCase
    times : array_like
        Uniform output grid from 0 [s].
    n_modes : int, optional
    substeps : int, optional
    torsion : bool, optional

    Returns
    -------
    dict
        The :data:`COMPARED` outputs (the :class:`FESlewResponse` quantities) at ``times``:
        ``theta1 = theta1_ref + theta1_elastic``; ``joint_torque`` = ``-joint1_reaction_torque``
        (clamp, undamped), ``-K1 theta1_elastic`` (servo spring), the applied torque (free).

    Examples
    --------
    >>> c = SlewCase("clamped", Slew(0.01, 0.1), t_end=0.05)
    >>> y = simulate_modal_slew(c, np.linspace(0.0, 0.05, 51), n_modes=6)
    >>> bool(y["tip_deflection_elastic"][20] < 0)
    True
    """
    from modal import Clamped, solve_modes
    from modal.response import INPUT_NAMES, OUTPUT_NAMES, ModalModel

    if case.elbow is not None:
        raise ValueError(f"case {case.label!r} moves the elbow: the modal model here holds one configuration; "
                         "the FMU carries a moving one (flexarm/validation/combined_slew.py)")
    times = np.asarray(times, dtype=float)
    if case.drive == "clamped":
        joint = Clamped()
    else:
        joint = PinnedSpring(case.K1 if case.drive == "pinned" else 0.0, root_twist=True)
    modes = solve_modes(case.arm, theta2=case.theta2, theta3=case.theta3, joint=joint, n_modes=n_modes,
                        torsion=torsion)
    model = ModalModel(modes, damping_ratio=0.0, static_correction=True)
    dt = (times[1] - times[0]) / substeps
    t = np.arange((times.size - 1) * substeps + 1) * dt

    def inputs(tt):
        u = np.zeros((tt.size, len(INPUT_NAMES)))
        u[:, INPUT_NAMES.index("alpha1")] = case.reference_acceleration(tt)
        u[:, INPUT_NAMES.index("tau1")] = case.joint_torque_input(tt)
        return u

    u_mid = inputs(t + 0.5 * dt)
    y, _ = model.simulate(t, u_mid)
    y = (y + (inputs(t) - u_mid) @ model.D.T)[::substeps]
    out = {name: y[:, OUTPUT_NAMES.index(name)] for name in
           ("tip_deflection", "tip_deflection_elastic", "joint1_reaction_torque")}
    th_el = y[:, OUTPUT_NAMES.index("theta1_elastic")]
    out["theta1"] = case.reference(times) + th_el
    if case.drive == "clamped":
        out["joint_torque"] = -out["joint1_reaction_torque"]
    elif case.drive == "pinned":
        out["joint_torque"] = -case.K1 * th_el
    else:
        out["joint_torque"] = case.joint_torque_input(times)
    return out


@dataclasses.dataclass(frozen=True)
class SlewComparison:
    """FE and modal responses of one :class:`SlewCase` and their deviations.

    Attributes
    ----------
    fe : FESlewResponse
    modal : dict
        The modal :data:`COMPARED` outputs at ``fe.t``.
    peaks : dict
        Largest |modal output| over the run, per :data:`COMPARED` name.
    errors : dict
        ``max |fe - modal| / peak`` over the run, per name.
    """

    fe: FESlewResponse
    modal: dict
    peaks: dict
    errors: dict


def compare_slew(case: SlewCase, *, step: float = DEFAULT_STEP, elements_per_link: int = 32, n_modes: int = 20,
                 options: FEOptions | None = None, fe: FESlewResponse | None = None) -> SlewComparison:
    """Simulate ``case`` with exudyn (unless ``fe`` is given) and compare with the modal model.

    Parameters
    ----------
    case : SlewCase
    step : float, optional
        FE time step [s].
    elements_per_link : int, optional
    n_modes : int, optional
        Modes of the analytic model (with static correction).
    options : FEOptions, optional
    fe : FESlewResponse, optional
        An FE response of ``case`` already computed.

    Returns
    -------
    SlewComparison

    Examples
    --------
    >>> c = SlewCase("clamped", Slew(0.01, 0.1), t_end=0.1)
    >>> r = compare_slew(c, step=5e-4, elements_per_link=8, n_modes=8)
    >>> bool(r.errors["tip_deflection_elastic"] < 0.01)
    True
    """
    if fe is None:
        fe = simulate_fe_slew(case, step=step, elements_per_link=elements_per_link, options=options)
    an = simulate_modal_slew(case, fe.t, n_modes=n_modes)
    peaks = {k: float(np.abs(an[k]).max()) for k in COMPARED}
    errors = {k: float(np.abs(getattr(fe, k) - an[k]).max() / peaks[k]) if peaks[k] > 0.0 else float("nan")
              for k in COMPARED}
    return SlewComparison(fe=fe, modal=an, peaks=peaks, errors=errors)


def standard_slews(t_end: float = 2.0) -> tuple[SlewCase, SlewCase, SlewCase]:
    """The small-amplitude joint-motion cases on the default arm (paper preset, theta2 = 90, theta3 = 30 deg).

    A 0.05 rad cycloidal slew in 0.4 s with the clamp and with the servo K1 = 100 N m/rad,
    and the free joint under a 1 N m half-sine torque of 0.1 s (impulse 0.064 N m s: the arm
    turns at 0.077 rad/s after it). Peak elastic tip deflections 46, 27 and 17 mm, 1.6-4.4 % of the arm's
    length: inside the linear range.

    Parameters
    ----------
    t_end : float, optional
        Simulated time [s].

    Returns
    -------
    tuple of SlewCase

    Examples
    --------
    >>> [c.drive for c in standard_slews()]
    ['clamped', 'pinned', 'free']
    """
    slew = Slew(0.05, 0.4)
    return (SlewCase("clamped", slew, t_end=t_end), SlewCase("pinned", slew, K1=100.0, t_end=t_end),
            SlewCase("free", TorquePulse(1.0, 0.1), t_end=t_end))


@dataclasses.dataclass(frozen=True)
class EnvelopeRow:
    """One slew of the envelope study (clamped joint, prescribed cycloidal slew).

    Attributes
    ----------
    amplitude, duration : float
        Slew angle [rad] and time [s].
    peak_ratio : float
        Peak |tip deflection| of the linear (modal) model over the run / (L2 + L3).
    fe_peak_ratio : float
        The same for the geometrically exact FE.
    deviation : float
        ``max |FE - modal| / max |modal|`` of the tip deflection over the run.
    torque_deviation : float
        The same for the reaction torque (section moment at link 2's root).
    nonlinear_deviation : float
        ``max |FE - FE_lin| / max |FE_lin|`` of the tip deflection, ``FE_lin`` the FE response of a
        ``small_amplitude`` slew of the same duration scaled up: the geometric nonlinearity alone,
        without the FE's discretization error.
    seconds : float
        FE wall time [s].
    step : float
        FE time step used [s].
    """

    amplitude: float
    duration: float
    peak_ratio: float
    fe_peak_ratio: float
    deviation: float
    torque_deviation: float
    nonlinear_deviation: float
    seconds: float
    step: float


def _fe_with_retry(case: SlewCase, step: float, elements_per_link: int) -> FESlewResponse:
    """:func:`simulate_fe_slew`, halving the step (up to 3 times) if Newton fails on a large slew."""
    for _ in range(4):
        try:
            return simulate_fe_slew(case, step=step, elements_per_link=elements_per_link)
        except RuntimeError:
            step /= 2.0
    raise RuntimeError(f"exudyn failed on {case.label} down to step {2 * step!r} s")


def envelope_table(amplitudes=(0.5, 0.2, 0.1, 0.05), durations=(0.8, 0.4, 0.2, 0.1), *, t_end: float = 2.0,
                   step: float = DEFAULT_STEP, elements_per_link: int = 32, n_modes: int = 20,
                   small_amplitude: float = 0.005, theta2: float = math.pi / 2, theta3: float = math.radians(30.0),
                   preset: str = "paper", progress=None) -> list[EnvelopeRow]:
    """The linear model's deviation from the geometrically exact FE over a grid of clamped slews.

    Every (amplitude, duration) pair is one prescribed cycloidal slew from t = 0 with the clamp,
    simulated over ``t_end``; the linear model is :func:`simulate_modal_slew` (exactly linear in
    the amplitude, so solved once per duration). Takes minutes (one FE run per pair plus one
    small-amplitude run per duration).

    Parameters
    ----------
    amplitudes, durations : sequence of float
        Slew angles [rad] and times [s].
    t_end : float, optional
    step : float, optional
        FE time step [s] (halved automatically where Newton fails).
    elements_per_link, n_modes : int, optional
    small_amplitude : float, optional
        Amplitude [rad] of the FE run that stands for the linear FE.
    theta2, theta3 : float, optional
    preset : str, optional
    progress : callable, optional
        Called with each finished :class:`EnvelopeRow`.

    Returns
    -------
    list of EnvelopeRow
        Ordered by duration, then amplitude, as given.
    """
    L = ArmParameters.preset(preset).L2 + ArmParameters.preset(preset).L3
    rows = []
    for T in durations:
        base = SlewCase("clamped", Slew(1.0, T), theta2=theta2, theta3=theta3, t_end=t_end, preset=preset)
        small = _fe_with_retry(dataclasses.replace(base, motion=Slew(small_amplitude, T)), step, elements_per_link)
        unit = simulate_modal_slew(base, small.t, n_modes=n_modes)
        lin_fe_tip = small.tip_deflection_elastic / small_amplitude
        for A in amplitudes:
            case = dataclasses.replace(base, motion=Slew(A, T))
            fe = _fe_with_retry(case, step, elements_per_link)
            tip_lin = A * np.interp(fe.t, small.t, unit["tip_deflection_elastic"])
            tq_lin = A * np.interp(fe.t, small.t, unit["joint1_reaction_torque"])
            fe_lin = A * np.interp(fe.t, small.t, lin_fe_tip)
            peak = float(np.abs(tip_lin).max())
            row = EnvelopeRow(
                amplitude=float(A), duration=float(T), peak_ratio=peak / L,
                fe_peak_ratio=float(np.abs(fe.tip_deflection_elastic).max()) / L,
                deviation=float(np.abs(fe.tip_deflection_elastic - tip_lin).max()) / peak,
                torque_deviation=float(np.abs(fe.joint1_reaction_torque - tq_lin).max() / np.abs(tq_lin).max()),
                nonlinear_deviation=float(np.abs(fe.tip_deflection_elastic - fe_lin).max() / np.abs(fe_lin).max()),
                seconds=fe.seconds, step=fe.step)
            rows.append(row)
            if progress is not None:
                progress(row)
    return rows


def fit_rule_of_thumb(rows, *, floor: float = 0.005, attribute: str = "deviation") -> float:
    """Least-squares coefficient c of ``deviation = c (peak_ratio)^2`` in log space.

    Only rows whose deviation exceeds ``floor`` enter (below it the FE's own discretization
    error, ~0.15 % at 32 elements per link, is not negligible against the nonlinearity).

    Parameters
    ----------
    rows : sequence of EnvelopeRow
    floor : float, optional
    attribute : str, optional
        ``"deviation"`` (against the modal model) or ``"nonlinear_deviation"``.

    Returns
    -------
    float

    Raises
    ------
    ValueError
        If no row is above the floor.

    Examples
    --------
    >>> r = [EnvelopeRow(0.5, 0.4, 0.4, 0.4, 0.072, 0.0, 0.072, 0.0, 5e-4),
    ...      EnvelopeRow(0.2, 0.4, 0.2, 0.2, 0.018, 0.0, 0.018, 0.0, 5e-4)]
    >>> round(fit_rule_of_thumb(r), 6)
    0.45
    """
    pts = [(row.peak_ratio, getattr(row, attribute)) for row in rows if getattr(row, attribute) > floor]
    if not pts:
        raise ValueError(f"no row has {attribute} above floor = {floor!r}: nothing to fit")
    x, y = np.array(pts).T
    return float(np.exp(np.mean(np.log(y) - 2.0 * np.log(x))))


def format_envelope(rows, coefficient: float | None = None) -> str:
    """The envelope as a Markdown table (and the fitted rule of thumb).

    Parameters
    ----------
    rows : sequence of EnvelopeRow
    coefficient : float, optional
        The fitted c of ``deviation ~ c (peak / L)^2``, printed beside each row.

    Returns
    -------
    str
    """
    head = ("| A [rad] | T [s] | peak tip / L (linear) | peak tip / L (FE) | tip deviation | torque deviation | "
            "nonlinearity alone |" + (" c (peak/L)^2 |" if coefficient else ""))
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in rows:
        line = (f"| {r.amplitude:g} | {r.duration:g} | {r.peak_ratio:.3f} | {r.fe_peak_ratio:.3f} | "
                f"{100 * r.deviation:.2f} % | {100 * r.torque_deviation:.2f} % | {100 * r.nonlinear_deviation:.2f} % |")
        if coefficient:
            line += f" {100 * coefficient * r.peak_ratio**2:.2f} % |"
        lines.append(line)
    if coefficient:
        lines.append("")
        lines.append(f"rule of thumb: deviation ~ {coefficient:.2f} (peak tip deflection / (L2 + L3))^2")
    return "\n".join(lines)


def envelope_figure(rows, coefficient: float, path) -> None:
    """Log-log PNG of the deviation against the peak-deflection ratio, with the fitted rule.

    Parameters
    ----------
    rows : sequence of EnvelopeRow
    coefficient : float
        c of ``deviation = c (peak / L)^2``.
    path : str or path-like
        PNG file to write.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    durations = sorted({r.duration for r in rows}, reverse=True)
    markers = "osD^v<>"
    for k, T in enumerate(durations):
        sel = [r for r in rows if r.duration == T]
        x = [r.peak_ratio for r in sel]
        ax.loglog(x, [r.deviation for r in sel], markers[k % len(markers)], label=f"T = {T:g} s, vs modal")
        ax.loglog(x, [r.nonlinear_deviation for r in sel], markers[k % len(markers)], mfc="none", color=f"C{k}",
                  label=f"T = {T:g} s, vs scaled small-slew FE")
        for r in sel:
            ax.annotate(f"{r.amplitude:g}", (r.peak_ratio, r.deviation), textcoords="offset points", xytext=(4, -10),
                        fontsize=7)
    x = np.geomspace(min(r.peak_ratio for r in rows) / 1.5, max(r.peak_ratio for r in rows) * 1.5, 50)
    ax.loglog(x, coefficient * x**2, "k-", lw=1, label=f"{coefficient:.2f} (peak/L)$^2$")
    ax.axhline(0.01, color="0.6", lw=0.8, ls="--")
    ax.set_xlabel("peak tip deflection / (L2 + L3)  (linear model)")
    ax.set_ylabel("max |FE - linear| / peak  (tip, 2 s)")
    ax.set_title("Clamped cycloidal slews: where the linear model holds\n(labels: slew angle [rad])", fontsize=10)
    ax.grid(True, which="both", lw=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def _comparison_table(results) -> str:
    lines = ["| case | " + " | ".join(COMPARED) + " |", "|---|" + "---|" * len(COMPARED)]
    for r in results:
        lines.append(f"| {r.fe.case.label} | " + " | ".join(f"{100 * r.errors[k]:.3f} % (peak {r.peaks[k]:.4g})"
                                                          for k in COMPARED) + " |")
    return "\n".join(lines)


def main(argv=None) -> int:
    """``python -m fe_reference.slew [--compare] [--envelope] [--out DIR]``.

    ``--compare``: the three small-amplitude cases against the modal model (table on stdout);
    ``--envelope``: the envelope study, ``DIR/slew_envelope.{txt,json,png}`` (minutes).

    Parameters
    ----------
    argv : list of str, optional

    Returns
    -------
    int
        Exit status (0).
    """
    import argparse
    import json
    import pathlib

    ap = argparse.ArgumentParser(prog="python -m fe_reference.slew", description=__doc__.splitlines()[0])
    ap.add_argument("--compare", action="store_true", help="small-amplitude slews: FE vs modal")
    ap.add_argument("--envelope", action="store_true", help="deviation against slew size (takes minutes)")
    ap.add_argument("--out", default="out", help="output directory (default: out)")
    ap.add_argument("--elements", type=int, default=32, help="elements per link (default 32)")
    ap.add_argument("--step", type=float, default=DEFAULT_STEP, help="FE time step [s] (default 5e-4)")
    args = ap.parse_args(argv)
    if not (args.compare or args.envelope):
        ap.error("nothing to do: give --compare and/or --envelope")
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.compare:
        res = [compare_slew(c, step=args.step, elements_per_link=args.elements) for c in standard_slews()]
        print(_comparison_table(res))
    if args.envelope:
        rows = envelope_table(step=args.step, elements_per_link=args.elements,
                              progress=lambda r: print(f"A = {r.amplitude:g} rad, T = {r.duration:g} s: peak/L = "
                                                       f"{r.peak_ratio:.3f}, deviation {100 * r.deviation:.2f} %, "
                                                       f"({r.seconds:.0f} s)", flush=True))
        c = fit_rule_of_thumb(rows)
        text = format_envelope(rows, c)
        (out / "slew_envelope.txt").write_text(text + "\n")
        (out / "slew_envelope.json").write_text(json.dumps({"coefficient": c, "rows": [dataclasses.asdict(r) for r in rows]},
                                                           indent=1))
        envelope_figure(rows, c, out / "slew_envelope.png")
        print(text)
        print(f"wrote {out / 'slew_envelope.png'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
