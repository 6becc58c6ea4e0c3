"""The 3-D arm in the time domain (exudyn): all three joints driven, gravity, tip loads; the 3-D FMU's witness.

One geometrically exact exudyn model of the whole arm (links 2 and 3 as
``ObjectBeamGeometricallyExact`` chains, the elbow and tip bodies, as
:func:`fe_reference.model.build_arm_model`) with the three joints of the real arm:

- joint 1 about the vertical at the shoulder,
- joint 2 about the shoulder's horizontal axis normal to the arm's plane (it turns with joint 1),
- joint 3 at the elbow about the same (moving, deflecting) normal.

Each joint is :class:`Prescribed` (its angle follows ``theta_i(t)`` exactly; the constraint's
Lagrange multiplier is the drive torque), :class:`Servo` (a torsional spring K_i to a moving reference
``theta_ref_i(t)`` plus the hub/rotor inertia J_i of ``ArmParameters``: J1, J2, J3) or :class:`Free`
(the hub under a joint torque only). Joint torques ``tau_i(t)`` and a tip force ``F(t)`` (3-D, base
frame) are inputs; gravity (dead loads -g along the base z on every beam node and body) is solved
statically in load steps first, copied into the initial state, and the dynamic run starts from that
sagged equilibrium.

Frame. Unlike the other witnesses (joint 1's axis along exudyn Y), joint 1's axis here is exudyn
**X**: the nodes are ``NodeRigidBodyRxyz`` with the rotation ``Rx(phi_x) Ry(phi_y) Rz(phi_z)``, so
the arm's configuration is ``Rx(theta1) Rz(beta)`` exactly, with ``phi_y`` (the only angle that can
make the parametrization singular) carrying only the small out-of-plane bending. Joint 1 can turn
by any angle (the Y-axis frame is singular at theta1 = +-90 deg). The base frame of
:mod:`modal.geometry` is the cyclic relabelling ``x = Y, y = Z, z = X`` (right-handed both), the arm
at theta1 = 0 lies in the exudyn X-Y plane, its plane's normal is Rx(theta1) Z = the base's
``n(theta1) = (-sin theta1, cos theta1, 0)``, and a link at angle theta from the upward vertical
sits at ``beta = theta`` from X about that normal (link 2: theta2, link 3: theta2 - theta3).

Joint coordinates. Link 2's root node is held at the origin with ``phi_y = 0`` (coordinate
constraints), so its ``phi_x`` is the joint-1 angle and its ``phi_z`` the joint-2 angle (both
exactly, at any size); the elbow's two nodes are tied by an ``ObjectJointGeneric`` leaving the
rotation about the plane's normal free, so they share ``phi_x, phi_y`` and ``phi_z3 - phi_z2`` is
the joint-3 rotation (theta3 = -(phi_z3 - phi_z2) + const: a positive theta3 turns link 3 up,
about -n). A drive acts on that coordinate: the generalized force conjugate to it is the torque
about the joint's axis, so the multipliers are the joint torques.

Signs. Every joint angle, torque and reaction is in its theta_i sense: theta1 about +z, theta2 about
+n (increasing theta2 lowers link 2 from the vertical), theta3 about -n (link 3 up). The vertical
subsystem's ``modal.vertical`` measures in-plane rotations about ``e_z = -n``: its joint-2
quantities (``w2'(0)``, tau2, the shoulder moment ``EI2 w2''(0)``) are minus the theta2-sense ones
here; its joint-3 quantities have the theta3 sense.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import time

import numpy as np

from modal import ArmParameters, Clamped, SpringHinge
from modal.geometry import tip_position

from ._exudyn import exu, eu
from .model import MAX_ELEMENTS_PER_LINK, MIN_ELEMENTS_PER_LINK, FEOptions
from .transient import DEFAULT_STEP, _check_step, solve_dynamic
from .vertical import INPLANE_SHEAR_PENALTY

__all__ = [
    "Prescribed",
    "Servo",
    "Free",
    "SpinUp",
    "Arm3DResponse",
    "GravitySag",
    "simulate_arm3d",
    "fe_gravity_sag",
    "default_options",
    "to_base",
    "to_exudyn",
    "STATIC_LOAD_STEPS",
]

#: Load steps of the static gravity solve (Newton from the unloaded arm in equal load increments).
STATIC_LOAD_STEPS = 10
_JOINTS = ("joint1", "joint2", "joint3")
# theta_i = theta_i(0) + sign_i * (q_link - q_base) for the joint's coordinate q (see the module docstring)
_SIGN = (1.0, 1.0, -1.0)


def to_base(P) -> np.ndarray:
    """Vectors from the exudyn frame of this module (joint 1 along X) to the base frame: ``(x, y, z) = (Y, Z, X)``.

    >>> to_base([1.0, 2.0, 3.0]).tolist()
    [2.0, 3.0, 1.0]
    """
    return np.asarray(P, dtype=float)[..., [1, 2, 0]]


def to_exudyn(p) -> np.ndarray:
    """Base-frame vectors in this module's exudyn frame: ``(X, Y, Z) = (z, x, y)``.

    >>> to_exudyn(to_base([1.0, 2.0, 3.0])).tolist()
    [1.0, 2.0, 3.0]
    """
    return np.asarray(p, dtype=float)[..., [2, 0, 1]]


def _check_real(name, value, *, positive=False, nonnegative=False):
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


def _check_motion(motion):
    if motion is not None and not (callable(getattr(motion, "theta1", None)) and callable(getattr(motion, "omega1", None))):
        raise TypeError(f"motion must be None or a profile with theta1(t) and omega1(t) (Slew, AccelerationRamp, "
                        f"SpinUp), got {motion!r}")


def _check_torque(torque):
    if torque is not None and not callable(torque):
        raise TypeError(f"torque must be None or a callable tau(t) -> N m, got {torque!r}")


@dataclasses.dataclass(frozen=True)
class Prescribed:
    """A joint whose angle follows ``theta_i(0) + motion.theta1(t)`` exactly (no hub inertia).

    Parameters
    ----------
    motion : Slew or AccelerationRamp or SpinUp, optional
        The change of the joint angle [rad] (``theta1(t)``, ``omega1(t)`` of the profile, read as
        this joint's angle change); ``None``: the joint holds its angle (a clamp).

    Examples
    --------
    >>> from fe_reference.slew import Slew
    >>> Prescribed(Slew(0.1, 0.5)).motion.duration
    0.5
    """

    motion: object | None = None

    def __post_init__(self) -> None:
        _check_motion(self.motion)


@dataclasses.dataclass(frozen=True)
class Servo:
    """A servo joint: spring K to the reference ``theta_i(0) + motion.theta1(t)``, the hub inertia, a joint torque.

    The spring torque is ``K (theta_ref - theta)``; the hub/rotor (J1, J2 or J3 of the parameters)
    turns with the distal side; ``torque(t)`` [N m] acts on the distal side in the theta_i sense (its
    reaction on the proximal side).

    Parameters
    ----------
    K : float
        Servo stiffness [N m/rad], > 0 (``K = 0`` is :class:`Free`).
    motion : Slew or AccelerationRamp or SpinUp, optional
        The reference's change [rad]; ``None``: a constant reference.
    torque : callable, optional
        ``tau(t)`` [N m].

    Examples
    --------
    >>> Servo(100.0).K
    100.0
    >>> Servo(0.0)
    Traceback (most recent call last):
    ...
    ValueError: K = 0.0 is out of range: it must be > 0
    """

    K: float
    motion: object | None = None
    torque: object | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "K", _check_real("K", self.K, positive=True))
        _check_motion(self.motion)
        _check_torque(self.torque)


@dataclasses.dataclass(frozen=True)
class Free:
    """A joint without servo: the hub inertia under the joint torque ``torque(t)`` [N m] (theta_i sense).

    >>> Free().torque is None
    True
    """

    torque: object | None = None

    def __post_init__(self) -> None:
        _check_torque(self.torque)


@dataclasses.dataclass(frozen=True)
class SpinUp:
    """A joint rate rising smoothly to a constant: ``omega = rate (s - sin(2 pi s) / (2 pi))``, ``s = (t - start) / rise``.

    The acceleration ``rate / rise (1 - cos(2 pi s))`` is zero at both ends of the rise; after it the
    joint turns at ``rate`` (``theta = rate rise / 2 + rate (t - start - rise)``).

    Parameters
    ----------
    rate : float
        Final rate [rad/s].
    rise : float
        Rise time [s], > 0.
    start : float, optional
        Start time [s], >= 0.

    Examples
    --------
    >>> s = SpinUp(1.0, 1.0)
    >>> float(s.omega1(0.5)), float(s.omega1(3.0)), float(s.theta1(3.0))
    (0.5, 1.0, 2.5)
    """

    rate: float
    rise: float
    start: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "rate", _check_real("rate", self.rate))
        object.__setattr__(self, "rise", _check_real("rise", self.rise, positive=True))
        object.__setattr__(self, "start", _check_real("start", self.start, nonnegative=True))

    def _tau(self, t):
        return np.maximum(np.asarray(t, dtype=float) - self.start, 0.0)

    def theta1(self, t) -> np.ndarray:
        """Angle change [rad] at times ``t`` [s]."""
        tau = self._tau(t)
        s = np.minimum(tau / self.rise, 1.0)
        during = self.rate * self.rise * (0.5 * s**2 + (np.cos(2.0 * math.pi * s) - 1.0) / (4.0 * math.pi**2))
        return during + self.rate * np.maximum(tau - self.rise, 0.0)

    def omega1(self, t) -> np.ndarray:
        """Rate [rad/s] at times ``t`` [s]."""
        s = np.minimum(self._tau(t) / self.rise, 1.0)
        return self.rate * (s - np.sin(2.0 * math.pi * s) / (2.0 * math.pi))

    def alpha1(self, t) -> np.ndarray:
        """Acceleration [rad/s^2] at times ``t`` [s]."""
        s = np.minimum(self._tau(t) / self.rise, 1.0)
        return self.rate / self.rise * (1.0 - np.cos(2.0 * math.pi * s))


def default_options(params: ArmParameters) -> FEOptions:
    """The section data of the 3-D witness: the in-plane data of :func:`fe_reference.vertical.build_vertical_model`.

    EA2, EA3, the elbow's and tip's in-plane inertias Icv, Itipv from ``params`` and the shear penalty
    GA = 3e8 N; the in-plane bending rigidities are ``params.in_plane_rigidities()`` (times
    ``inplane_bending_factor``, 1 here).

    >>> default_options(ArmParameters.preset()).GA2
    300000000.0
    """
    p = params
    return FEOptions(EA2=p.EA2, EA3=p.EA3, elbow_inplane_inertia=p.Icv, tip_inplane_inertia=p.Itipv,
                     GA2=INPLANE_SHEAR_PENALTY, GA3=INPLANE_SHEAR_PENALTY)


def _value(f, t) -> float:
    return 0.0 if f is None else float(f(t))


class _Arm3D:
    """The assembled exudyn system and its items (internal)."""

    def __init__(self, params, theta, joints, *, elements_per_link, options, torsion, g, tip_force, phase):
        p = params
        th1, th2, th3 = theta
        self.params, self.theta0, self.joints, self.phase = p, np.array(theta, dtype=float), joints, phase
        sec = options.resolved(p)
        EI2v, EI3v = p.in_plane_rigidities()
        f_in = sec["inplane_bending_factor"]
        n = int(elements_per_link)
        SC = exu.SystemContainer()
        mbs = SC.AddSystem()
        self.SC, self.mbs = SC, mbs

        def section(EA, GA, GJ, EIy, EIz, rho, polar, rotary):
            s = exu.BeamSection()
            # local x along the link, y the in-plane normal (out-of-plane bending), z the plane's normal
            s.stiffnessMatrix = np.diag([EA, GA, GA, GJ, EIy, EIz])
            s.inertia = np.diag([polar, rotary, rotary])
            s.massPerLength = rho
            return s

        GJ2 = p.GJ2 * (1.0 if torsion else sec["torsion_off_factor"])
        sec2 = section(sec["EA2"], sec["GA2"], GJ2, p.EI2, EI2v * f_in, p.rho2, p.b2, sec["rotary_inertia2"])
        sec3 = section(sec["EA3"], sec["GA3"], sec["GJ3"], p.EI3, EI3v * f_in, p.rho3, sec["polar_inertia3"],
                       sec["rotary_inertia3"])
        beta2, beta3 = th2, th2 - th3
        R1 = np.array([[1.0, 0.0, 0.0], [0.0, math.cos(th1), -math.sin(th1)], [0.0, math.sin(th1), math.cos(th1)]])
        e2 = R1 @ np.array([math.cos(beta2), math.sin(beta2), 0.0])
        e3 = R1 @ np.array([math.cos(beta3), math.sin(beta3), 0.0])
        x2 = np.linspace(0.0, p.L2, n + 1)
        x3 = np.linspace(0.0, p.L3, n + 1)
        elbow = p.L2 * e2
        self.nodes2 = [mbs.AddNode(eu.NodeRigidBodyRxyz(referenceCoordinates=list(x * e2) + [th1, 0.0, beta2]))
                       for x in x2]
        self.nodes3 = [mbs.AddNode(eu.NodeRigidBodyRxyz(referenceCoordinates=list(elbow + x * e3) + [th1, 0.0, beta3]))
                       for x in x3]
        for nodes, h, s in ((self.nodes2, p.L2 / n, sec2), (self.nodes3, p.L3 / n, sec3)):
            for a, b in zip(nodes[:-1], nodes[1:]):
                mbs.AddObject(eu.ObjectBeamGeometricallyExact(nodeNumbers=[a, b], length=h, sectionData=s))
        # elbow body on link 2's end node (Jc about e2, Ic about the in-plane normal, the in-plane inertia about
        # the plane's normal), tip body on link 3's end node
        mbs.AddObject(eu.ObjectRigidBody(mass=p.Mc, nodeNumber=self.nodes2[-1],
                                         inertia=[p.Jc(th3), p.Ic, sec["elbow_inplane_inertia"], 0.0, 0.0, 0.0]))
        mbs.AddObject(eu.ObjectRigidBody(mass=p.Mtip, nodeNumber=self.nodes3[-1],
                                         inertia=[sec["tip_axial_inertia"], p.Itip, sec["tip_inplane_inertia"],
                                                  0.0, 0.0, 0.0]))
        # the elbow: a revolute joint about the plane's normal (the joint frame is Rx(theta1), z = normal)
        def frame_marker(node, beta):
            c, s = math.cos(beta), math.sin(beta)
            return mbs.AddMarker(eu.MarkerNodeRigid(nodeNumber=node, localHT=exu.HT(
                rotation=np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]]), translation=[0.0, 0.0, 0.0])))

        mbs.AddObject(eu.ObjectJointGeneric(markerNumbers=[frame_marker(self.nodes2[-1], beta2),
                                                           frame_marker(self.nodes3[0], beta3)],
                                            constrainedAxes=[1, 1, 1, 1, 1, 0]))
        ground = mbs.AddNode(eu.NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
        m_ground = mbs.AddMarker(eu.MarkerNodeCoordinate(nodeNumber=ground, coordinate=0))

        def coord(node, k):
            return mbs.AddMarker(eu.MarkerNodeCoordinate(nodeNumber=node, coordinate=k))

        root = self.nodes2[0]
        for k in (0, 1, 2, 4):  # the shoulder's position and phi_y held: Rx(theta1) Rz(theta2) exactly
            mbs.AddObject(eu.ObjectConnectorCoordinate(markerNumbers=[m_ground, coord(root, k)]))
        # (base marker, link marker, base is ground) per joint
        ends = ((m_ground, coord(root, 3), True), (m_ground, coord(root, 5), True),
                (coord(self.nodes2[-1], 5), coord(self.nodes3[0], 5), False))
        J = (p.J1, p.J2, p.J3)
        self.kind, self.multiplier_object, self.spring_K = [], [None] * 3, [0.0] * 3
        self.static_multipliers = np.zeros(3)
        for i, (joint, (m_base, m_link, base_is_ground)) in enumerate(zip(joints, ends)):
            s = _SIGN[i]
            if isinstance(joint, Prescribed):
                self.kind.append("prescribed")
                motion = joint.motion
                kw = {}
                if motion is not None:
                    kw["offsetUserFunction"] = (lambda mbs_, t, item, off, m=motion, s=s:
                                                s * float(m.theta1(phase.time(t))))
                    kw["offsetUserFunction_t"] = (lambda mbs_, t, item, off, m=motion, s=s:
                                                  0.0 if phase.static else s * float(m.omega1(t)))
                self.multiplier_object[i] = mbs.AddObject(eu.ObjectConnectorCoordinate(
                    markerNumbers=[m_base, m_link], **kw))
                continue
            self.kind.append("servo" if isinstance(joint, Servo) else "free")
            m_hub = m_link
            if J[i] > 0.0:
                hub = mbs.AddNode(eu.Node1D(referenceCoordinates=[0.0]))
                m_hub = mbs.AddMarker(eu.MarkerNodeCoordinate(nodeNumber=hub, coordinate=0))
                mbs.AddObject(eu.ObjectRotationalMass1D(nodeNumber=hub, inertia=J[i]))
                # the hub turns with the distal side: the multiplier is the torque between hub and link
                self.multiplier_object[i] = mbs.AddObject(eu.ObjectConnectorCoordinate(markerNumbers=[m_hub, m_link]))
            K = joint.K if isinstance(joint, Servo) else 0.0
            self.spring_K[i] = K
            if K > 0.0:
                mbs.AddObject(eu.ObjectConnectorCoordinateSpringDamper(markerNumbers=[m_base, m_hub], stiffness=K,
                                                                        damping=0.0))
            motion = joint.motion if isinstance(joint, Servo) else None
            torque = joint.torque
            if motion is None and torque is None:
                continue

            def load(t, K=K, m=motion, f=torque, s=s):
                tt = phase.time(t)
                return s * ((K * float(m.theta1(tt)) if m is not None else 0.0) + _value(f, tt))

            # K (theta_ref - theta) + tau = -K theta (the spring) + [K theta_ref(t) + tau(t)] (this load)
            mbs.AddLoad(eu.LoadCoordinate(markerNumber=m_hub, load=0.0,
                                          loadUserFunction=lambda mbs_, t, l0, f=load: f(t)))
            if not base_is_ground:
                mbs.AddLoad(eu.LoadCoordinate(markerNumber=m_base, load=0.0,
                                              loadUserFunction=lambda mbs_, t, l0, f=load: -f(t)))
        # loads: gravity (dead, -g along the base z = exudyn -X), the tip force
        if g != 0.0:
            for nodes, h, rho, body in ((self.nodes2, p.L2 / n, p.rho2, p.Mc), (self.nodes3, p.L3 / n, p.rho3, p.Mtip)):
                for k, node in enumerate(nodes):
                    m = rho * h * (0.5 if k in (0, len(nodes) - 1) else 1.0) + (body if k == len(nodes) - 1 else 0.0)
                    if m > 0.0:
                        mk = mbs.AddMarker(eu.MarkerNodePosition(nodeNumber=node))
                        mbs.AddLoad(eu.LoadForceVector(markerNumber=mk, loadVector=[-g * m, 0.0, 0.0]))
        if tip_force is not None:
            mk = mbs.AddMarker(eu.MarkerNodePosition(nodeNumber=self.nodes3[-1]))
            mbs.AddLoad(eu.LoadForceVector(markerNumber=mk, loadVector=[0.0, 0.0, 0.0], loadVectorUserFunction=(
                lambda mbs_, t, v: [float(c) for c in to_exudyn(np.asarray(tip_force(phase.time(t)), dtype=float))])))
        OV = exu.OutputVariableType
        self.s_tip = mbs.AddSensor(eu.SensorNode(nodeNumber=self.nodes3[-1], storeInternal=True, writeToFile=False,
                                                 outputVariableType=OV.Position))
        self.s_coords = [mbs.AddSensor(eu.SensorNode(nodeNumber=nd, storeInternal=True, writeToFile=False,
                                                     outputVariableType=OV.Coordinates))
                         for nd in (root, self.nodes2[-1], self.nodes3[0])]
        self.s_mult = [None if o is None else mbs.AddSensor(eu.SensorObject(
            objectNumber=o, storeInternal=True, writeToFile=False, outputVariableType=OV.Force))
            for o in self.multiplier_object]
        mbs.Assemble()

    # --- reading the state -------------------------------------------------------------------------
    def joint_deflections_now(self) -> np.ndarray:
        """theta_i - theta_i(0) of the current state [rad]."""
        OV = exu.OutputVariableType
        q = [np.asarray(self.mbs.GetNodeOutput(nd, OV.Coordinates)) for nd in
             (self.nodes2[0], self.nodes2[-1], self.nodes3[0])]
        return np.array([q[0][3], q[0][5], -(q[2][5] - q[1][5])])

    def multipliers_now(self) -> np.ndarray:
        out = np.zeros(3)
        for i, o in enumerate(self.multiplier_object):
            if o is not None:
                out[i] = float(np.atleast_1d(self.mbs.GetObjectOutput(o, exu.OutputVariableType.Force))[0])
        return out

    def solve_static(self, load_steps: int) -> None:
        """Static equilibrium at t = 0 in ``load_steps`` equal load increments; copied into the initial state."""
        ss = exu.SimulationSettings()
        st = ss.staticSolver
        st.numberOfLoadSteps = int(load_steps)
        st.verboseMode = 0
        st.newton.residualMode = 1
        st.newton.relativeTolerance = 1e-10
        st.newton.absoluteTolerance = 1e-12
        st.newton.maxIterations = 50
        ss.solution.file.write = False
        ss.solution.sensors.writePeriod = 1e30
        ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
        self.phase.static = True
        try:
            ok = self.mbs.SolveStatic(ss)
        finally:
            self.phase.static = False
        if ok is False:
            raise RuntimeError("exudyn's static solver failed on the gravity sag")
        # exudyn's static solver returns the constraint multipliers with the opposite sign of its dynamic
        # solvers (checked: a clamp's static and first dynamic multipliers under the same gravity load)
        self.static_multipliers = -self.multipliers_now()
        sd = self.mbs.systemData
        Cur, Ini = exu.ConfigurationType.Current, exu.ConfigurationType.Initial
        sd.SetODE2Coordinates(sd.GetODE2Coordinates(configuration=Cur), configuration=Ini)
        sd.SetODE2Coordinates_t(np.zeros(sd.ODE2Size()), configuration=Ini)
        sd.SetAECoordinates(sd.GetAECoordinates(configuration=Cur), configuration=Ini)


class _Phase:
    """Static phase flag read by the user functions: the inputs are held at their t = 0 values while it is set."""

    def __init__(self):
        self.static = False

    def time(self, t: float) -> float:
        return 0.0 if self.static else t


def _check_common(params, theta1, theta2, theta3, elements_per_link, options, g):
    if not isinstance(params, ArmParameters):
        raise TypeError(f"params must be an ArmParameters, got {type(params).__name__}")
    th1 = _check_real("theta1", theta1)
    th2 = _check_real("theta2", theta2)
    th3 = _check_real("theta3", theta3)
    if not 0.0 <= th2 <= math.pi:
        raise ValueError(f"theta2 = {th2!r} rad is out of range: it must lie in [0, pi]")
    if not -math.pi <= th3 <= math.pi:
        raise ValueError(f"theta3 = {th3!r} rad is out of range: it must lie in [-pi, pi]")
    if isinstance(elements_per_link, bool) or not isinstance(elements_per_link, numbers.Integral) \
            or not MIN_ELEMENTS_PER_LINK <= elements_per_link <= MAX_ELEMENTS_PER_LINK:
        raise ValueError(f"elements_per_link = {elements_per_link!r} is out of range: it must be an integer in "
                         f"[{MIN_ELEMENTS_PER_LINK}, {MAX_ELEMENTS_PER_LINK}]")
    opts = default_options(params) if options is None else options
    if not isinstance(opts, FEOptions):
        raise TypeError(f"options must be an FEOptions or None, got {type(opts).__name__}")
    g = _check_real("g", g, nonnegative=True)
    return (th1, th2, th3), opts, g


@dataclasses.dataclass(frozen=True)
class Arm3DResponse:
    """The exudyn response of the 3-D arm (SI units, base frame of :mod:`modal.geometry`), one row per time.

    Attributes
    ----------
    t : numpy.ndarray, shape (N,)
        Times ``0, step, ..., t_end`` [s].
    theta, theta_ref : numpy.ndarray, shape (N, 3)
        Actual joint angles (theta1, theta2, theta3) [rad], and the commanded ones (prescribed: the
        prescribed angle, = theta; servo: the reference; free: the actual angle).
    tip_position : numpy.ndarray, shape (N, 3)
        Tip position [m].
    tip_rigid : numpy.ndarray, shape (N, 3)
        The rigid arm's tip at ``theta_ref`` (``modal.geometry.tip_position``) [m].
    tip_deflection : numpy.ndarray, shape (N, 3)
        ``tip_position - tip_rigid`` [m] (includes the gravity sag).
    tip_horizontal, tip_radial, tip_vertical : numpy.ndarray, shape (N,)
        ``tip_deflection`` along ``n(theta1_ref) = (-sin, cos, 0)``, along the outward radial
        ``(cos theta1_ref, sin theta1_ref, 0)`` and along z [m].
    drive_torque : numpy.ndarray, shape (N, 3)
        The drive's torque per joint in the theta_i sense [N m]: prescribed, the constraint torque
        (the multiplier) on the distal side; servo, ``K (theta_ref - theta) + tau``; free, ``tau``.
    reaction_torque : numpy.ndarray, shape (N, 3)
        Section moment at the joint: the torque the distal link exerts on the joint (hub) about the
        joint's axis, theta_i sense [N m] (joint 1: the sense of modal's ``joint1_reaction_torque``).
        Prescribed: minus the multiplier's torque; servo/free with a hub: the hub-link multiplier;
        without a hub (J_i = 0): ``-(K (theta_ref - theta) + tau)``.
    kinds : tuple of str
        ``"prescribed"``, ``"servo"`` or ``"free"`` per joint.
    g : float
        Gravity used [m/s^2] (0: off).
    step : float
    elements_per_link : int
    seconds : float
        Wall time of the static and dynamic solves [s].
    """

    t: np.ndarray
    theta: np.ndarray
    theta_ref: np.ndarray
    tip_position: np.ndarray
    tip_rigid: np.ndarray
    tip_deflection: np.ndarray
    tip_horizontal: np.ndarray
    tip_radial: np.ndarray
    tip_vertical: np.ndarray
    drive_torque: np.ndarray
    reaction_torque: np.ndarray
    kinds: tuple
    g: float
    step: float
    elements_per_link: int
    seconds: float


def _joint_list(joint1, joint2, joint3):
    out = []
    for name, j in zip(_JOINTS, (joint1, joint2, joint3)):
        if j is None:
            j = Prescribed()
        if not isinstance(j, (Prescribed, Servo, Free)):
            raise TypeError(f"{name} must be Prescribed(...), Servo(...) or Free(...), got {j!r}")
        out.append(j)
    return tuple(out)


def _rigid_tips(p, th):
    return np.array([tip_position(p.L2, p.L3, float(a), float(b), float(c)) for a, b, c in th])


def simulate_arm3d(params: ArmParameters, *, theta2: float, theta3: float, theta1: float = 0.0, joint1=None,
                   joint2=None, joint3=None, tip_force=None, gravity: bool = False, g: float = 9.81,
                   t_end: float = 2.0, step: float = DEFAULT_STEP, elements_per_link: int = 32,
                   options: FEOptions | None = None, torsion: bool = True, spectral_radius: float = 0.9,
                   load_steps: int = STATIC_LOAD_STEPS) -> Arm3DResponse:
    """Simulate the 3-D arm with all three joints on the geometrically exact exudyn model.

    Generalized-alpha (rho_inf = 0.9), Newton on its increment, zero damping
    (:func:`fe_reference.transient.solve_dynamic`). With gravity the static equilibrium at t = 0
    (gravity in ``load_steps`` increments, every other input at its t = 0 value) is solved first and
    the run starts from it at rest; without gravity it starts from rest in the initial configuration
    (the inputs should then start from zero).

    Parameters
    ----------
    params : ArmParameters
    theta2, theta3 : float
        Initial shoulder angle from the upward vertical [0, pi] and elbow angle [-pi, pi], in rad.
    theta1 : float, optional
        Initial joint-1 angle [rad].
    joint1, joint2, joint3 : Prescribed, Servo or Free, optional
        The drives; ``None``: ``Prescribed()`` (held).
    tip_force : callable, optional
        ``F(t)`` -> 3-vector [N] in the base frame, on the tip node.
    gravity : bool, optional
        Dead loads ``-g`` along the base z on every beam node (consistent half-element masses), the
        elbow and the tip (the hubs are massless).
    g : float, optional
        [m/s^2], >= 0.
    t_end, step : float, optional
        End time and constant step [s] (a whole number of steps).
    elements_per_link : int, optional
    options : FEOptions, optional
        Section data; default :func:`default_options` (the in-plane witness's). The in-plane EI is
        ``params.in_plane_rigidities()`` times ``options.inplane_bending_factor``.
    torsion : bool, optional
        ``False`` stiffens link-2 torsion (``options.torsion_off_factor``).
    spectral_radius : float, optional
        Generalized-alpha rho_inf in (0, 1].
    load_steps : int, optional
        Static load steps (gravity), >= 1.

    Returns
    -------
    Arm3DResponse

    Raises
    ------
    TypeError, ValueError
        For a bad argument, naming it.
    RuntimeError
        If exudyn's static or dynamic solver fails.

    Notes
    -----
    A prescribed joint carries no hub (J_i only changes its own drive torque). The elbow body keeps
    ``Jc(theta3)`` of the initial configuration. The joint-3 hub (J3, servo/free) spins with link 3's
    in-plane rotation coordinate; its share of joint 1's rate through the out-of-plane slope at the
    elbow is left out (J3 = 0 in the presets).

    Examples
    --------
    >>> import math
    >>> from fe_reference.slew import Slew
    >>> r = simulate_arm3d(ArmParameters.preset(), theta2=math.pi / 2, theta3=0.0,
    ...                    joint2=Prescribed(Slew(0.01, 0.02)), t_end=0.02, step=1e-3, elements_per_link=2)
    >>> r.t.shape, r.theta.shape, round(float(r.theta[-1, 1] - math.pi / 2), 12)
    ((21,), (21, 3), 0.01)
    """
    theta, opts, g = _check_common(params, theta1, theta2, theta3, elements_per_link, options, g)
    if not isinstance(gravity, bool):
        raise TypeError(f"gravity must be True or False, got {gravity!r}")
    if tip_force is not None and not callable(tip_force):
        raise TypeError(f"tip_force must be None or a callable F(t) -> 3-vector [N], got {tip_force!r}")
    if isinstance(load_steps, bool) or not isinstance(load_steps, numbers.Integral) or load_steps < 1:
        raise ValueError(f"load_steps = {load_steps!r} is out of range: it must be an integer >= 1")
    if isinstance(spectral_radius, bool) or not isinstance(spectral_radius, numbers.Real) \
            or not 0.0 < spectral_radius <= 1.0:
        raise ValueError(f"spectral_radius = {spectral_radius!r} is out of range: it must lie in (0, 1]")
    t_end = _check_real("t_end", t_end, positive=True)
    n_steps = _check_step(step, t_end)
    joints = _joint_list(joint1, joint2, joint3)
    phase = _Phase()
    arm = _Arm3D(params, theta, joints, elements_per_link=elements_per_link, options=opts, torsion=torsion,
                 g=g if gravity else 0.0, tip_force=tip_force, phase=phase)
    t0 = time.perf_counter()
    if gravity:
        arm.solve_static(load_steps)
    solve_dynamic(arm.mbs, n_steps=n_steps, t_end=t_end, step=step, spectral_radius=spectral_radius,
                  label="the 3-D arm")
    seconds = time.perf_counter() - t0
    grid = np.arange(n_steps + 1) * step
    mbs = arm.mbs

    def series(sensor):
        d = np.asarray(mbs.GetSensorStoredData(sensor))
        if d.shape[0] != grid.size or np.abs(d[:, 0] - grid).max() > 1e-9:
            return np.stack([np.interp(grid, d[:, 0], d[:, k]) for k in range(1, d.shape[1])], axis=1)
        return d[:, 1:]

    tip = to_base(series(arm.s_tip))
    q_root, q_e2, q_e3 = (series(s) for s in arm.s_coords)
    dtheta = np.stack([q_root[:, 3], q_root[:, 5], -(q_e3[:, 5] - q_e2[:, 5])], axis=1)
    theta_now = arm.theta0 + dtheta
    theta_ref = theta_now.copy()
    drive = np.zeros_like(theta_now)
    reaction = np.zeros_like(theta_now)
    for i, j in enumerate(joints):
        lam = None
        if arm.s_mult[i] is not None:
            lam = series(arm.s_mult[i])[:, 0].copy()
            lam[0] = arm.static_multipliers[i]  # the sensors record no multiplier at t = 0: the static one
        s = _SIGN[i]
        if isinstance(j, Prescribed):
            if j.motion is not None:
                theta_ref[:, i] = arm.theta0[i] + j.motion.theta1(grid)
            # the multiplier of  q_link - q_base - offset = 0  acts on the link's coordinate as -lambda
            drive[:, i] = -s * lam
            reaction[:, i] = s * lam
            continue
        tau = np.array([_value(j.torque, t) for t in grid]) if j.torque is not None else np.zeros(grid.size)
        if isinstance(j, Servo):
            ref = np.zeros(grid.size) if j.motion is None else j.motion.theta1(grid)
            theta_ref[:, i] = arm.theta0[i] + ref
            drive[:, i] = j.K * (ref - dtheta[:, i]) + tau
        else:
            drive[:, i] = tau
        # hub-link tie  q_link - q_hub = 0: -lambda on the link; without a hub the drive acts on the link
        reaction[:, i] = s * lam if lam is not None else -drive[:, i]
    rigid = _rigid_tips(params, theta_ref)
    d = tip - rigid
    c1, s1 = np.cos(theta_ref[:, 0]), np.sin(theta_ref[:, 0])
    return Arm3DResponse(
        t=grid, theta=theta_now, theta_ref=theta_ref, tip_position=tip, tip_rigid=rigid, tip_deflection=d,
        tip_horizontal=-s1 * d[:, 0] + c1 * d[:, 1], tip_radial=c1 * d[:, 0] + s1 * d[:, 1], tip_vertical=d[:, 2],
        drive_torque=drive, reaction_torque=reaction, kinds=tuple(arm.kind), g=g if gravity else 0.0,
        step=float(step), elements_per_link=int(elements_per_link), seconds=seconds)


@dataclasses.dataclass(frozen=True)
class GravitySag:
    """The static gravity sag of the arm (:func:`fe_gravity_sag`), base frame, theta_i senses.

    Attributes
    ----------
    tip_displacement : numpy.ndarray, shape (3,)
        Tip position minus the rigid arm's tip at the commanded angles [m].
    joint_deflection : numpy.ndarray, shape (2,)
        Static deflections of joints 2 and 3 from their commanded angles [rad] (0 for a clamp).
    reaction_torque : numpy.ndarray, shape (2,)
        Section moments at the shoulder and the elbow: the torque link 2 (link 3) exerts on joint 2
        (joint 3) about its axis, theta_2 (theta_3) sense [N m].
    g : float
        [m/s^2].
    load_steps : int
    elements_per_link : int
    """

    tip_displacement: np.ndarray
    joint_deflection: np.ndarray
    reaction_torque: np.ndarray
    g: float
    load_steps: int
    elements_per_link: int


def fe_gravity_sag(params: ArmParameters, *, theta2: float, theta3: float, shoulder, elbow, g: float = 9.81,
                   elements_per_link: int = 32, options: FEOptions | None = None,
                   load_steps: int = STATIC_LOAD_STEPS) -> GravitySag:
    """The arm's static sag under its own weight (geometrically exact, in load steps), joint 1 clamped.

    Parameters
    ----------
    params : ArmParameters
    theta2, theta3 : float
        Commanded shoulder and elbow angles [rad].
    shoulder, elbow : Clamped or SpringHinge
        Joints 2 and 3: a clamp (prescribed angle) or a servo spring K (no reference compensation
        of gravity: the joint deflects by about the gravity moment / K).
    g : float, optional
        [m/s^2], >= 0.
    elements_per_link : int, optional
    options : FEOptions, optional
        Default :func:`default_options`.
    load_steps : int, optional
        Equal load increments of the static solve, >= 1.

    Returns
    -------
    GravitySag

    Raises
    ------
    TypeError, ValueError
        For a bad argument.
    RuntimeError
        If exudyn's static solver fails.

    Examples
    --------
    >>> import math
    >>> s = fe_gravity_sag(ArmParameters.preset(), theta2=math.pi / 2, theta3=0.0, shoulder=Clamped(),
    ...                    elbow=Clamped(), g=0.981, elements_per_link=4)
    >>> bool(s.tip_displacement[2] < 0), round(float(s.reaction_torque[0]), 2)   # droops; ~ g * first moment
    (True, 1.22)
    """
    theta, opts, g = _check_common(params, 0.0, theta2, theta3, elements_per_link, options, g)
    if isinstance(load_steps, bool) or not isinstance(load_steps, numbers.Integral) or load_steps < 1:
        raise ValueError(f"load_steps = {load_steps!r} is out of range: it must be an integer >= 1")
    joints = [Prescribed()]
    for name, j in (("shoulder", shoulder), ("elbow", elbow)):
        if isinstance(j, Clamped):
            joints.append(Prescribed())
        elif isinstance(j, SpringHinge):
            if not j.K > 0.0:
                raise ValueError(f"{name} = {j!r}: a spring hinge under gravity needs K > 0")
            joints.append(Servo(j.K))
        else:
            raise TypeError(f"{name} must be Clamped() or SpringHinge(K=...), got {j!r}")
    arm = _Arm3D(params, theta, tuple(joints), elements_per_link=elements_per_link, options=opts, torsion=True,
                 g=g, tip_force=None, phase=_Phase())
    arm.solve_static(load_steps)
    tip = to_base(np.asarray(arm.mbs.GetNodeOutput(arm.nodes3[-1], exu.OutputVariableType.Position)))
    rigid = tip_position(params.L2, params.L3, *theta)
    dth = arm.joint_deflections_now()
    lam = arm.static_multipliers
    reaction = np.zeros(2)
    for k, i in enumerate((1, 2)):
        if isinstance(joints[i], Prescribed) or arm.multiplier_object[i] is not None:
            reaction[k] = _SIGN[i] * lam[i]
        else:
            reaction[k] = arm.spring_K[i] * dth[i]  # -(K (0 - dtheta))
    defl = np.array([dth[1] if isinstance(joints[1], Servo) else 0.0, dth[2] if isinstance(joints[2], Servo) else 0.0])
    return GravitySag(tip_displacement=tip - rigid, joint_deflection=defl, reaction_torque=reaction, g=g,
                      load_steps=int(load_steps), elements_per_link=int(elements_per_link))
