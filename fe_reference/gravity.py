"""The exudyn arm's modes about its sagged state under its own weight (the FE witness of the gravity shifts): ``solve_fe_gravity_modes``.

The model is :func:`fe_reference.model.build_arm_model` (joint 1 about exudyn's Y, the vertical; the arm
in the X-Y plane; the horizontal direction Z) with the in-plane joints of
:func:`fe_reference.vertical.build_vertical_model` (joints 2 and 3 clamped or spring hinges) and any
joint 1 (clamped or the pinned servo spring). Gravity is a set of dead loads ``-g`` along Y on every
beam node (half-element masses at a link's ends, whole elements inside), the elbow body and the tip
body. The static equilibrium is solved by exudyn's Newton in equal load steps, the static state
(coordinates, multipliers, zero velocities) is copied into the initial state, and
``ComputeLinearizedSystem`` is taken about it: its stiffness is the tangent stiffness of the loaded
arm, the elements' geometric stiffness and the constraints' multiplier terms included (checked
against the finite difference of the nonlinear static response in ``tests/test_fe_gravity.py``).
Without the copy the linearization is taken about the undeformed arm and silently returns the
gravity-free frequencies.

The planes. The arm, its sag and gravity lie in one vertical plane, and the parametrization of the
``NodeRigidBodyRxyz`` nodes is equivariant under the mirror image in that plane
(``Rx(-a) Ry(-b) Rz(c)``), so the linearization about the sagged state still splits exactly into the
out-of-plane coordinates (uZ, rotX, rotY of every node: the "horizontal" subspace, as
:func:`fe_reference.modes.horizontal_system` takes it) and the in-plane ones (uX, uY, rotZ); the sag
turns the links and the elbow inside the plane but does not couple the two sets. The coupling blocks
are measured and returned (:attr:`FEGravityModes.coupling`); they are zero to the last bit.

``preload_only=True`` replaces the weights by loads along the links that produce exactly the axial
force of :mod:`modal.vertical`'s gravity preload (docs/model.md 10.9),
``N2(x) = -g cos(theta2) [rho2 (L2 - x) + Mc + rho3 L3 + Mtip]`` and
``N3(x) = -g cos(theta2 - theta3) [rho3 (L3 - x) + Mtip]``, and no bending: the axial components of the
weights on each link, and at the elbow node the force that turns link 3's axial load into link 2's
direction. That is the preload without the sag's geometry (no bending moment, no joint deflection, the
links only shortened by N / EA), the model ``modal.vertical`` solves.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import time

import numpy as np
import scipy.linalg

from modal import ArmParameters, Clamped, PinnedSpring, SpringHinge

from ._exudyn import eu, exu
from .compare import richardson
from .model import ArmFEModel, FEOptions, build_arm_model
from .modes import MAX_FE_MODES, FEModes, _eigen, _fix_signs, horizontal_system
from .vertical import IN_PLANE, INPLANE_SHEAR_PENALTY, FEVerticalModes, _inplane_modes

__all__ = [
    "PLANES",
    "STATIC_LOAD_STEPS",
    "GRAVITY",
    "gravity_options",
    "build_gravity_model",
    "solve_static_sag",
    "static_response",
    "GravityState",
    "FEGravityModes",
    "solve_fe_gravity_modes",
    "HorizontalShiftTable",
    "horizontal_shift_table",
    "format_shift_table",
    "TABLE_JOINTS",
    "ORIENTATIONS",
    "plot_shift_table",
    "main",
]

#: The two subspaces :func:`solve_fe_gravity_modes` solves.
PLANES = ("horizontal", "vertical")
#: Equal load increments of the static gravity solve (as :mod:`fe_reference.arm3d`).
STATIC_LOAD_STEPS = 10
#: Standard gravity [m/s^2].
GRAVITY = 9.81


def _check_real(name, value, *, nonnegative=False):
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {value!r} ({type(value).__name__})")
    x = float(value)
    if not math.isfinite(x) or (nonnegative and x < 0.0):
        rule = "finite and >= 0" if nonnegative else "finite"
        raise ValueError(f"{name} = {x!r} is not allowed: it must be {rule}")
    return x


def _check_plane(plane):
    if plane not in PLANES:
        raise ValueError(f"plane = {plane!r} is not allowed: it must be one of {PLANES}")
    return plane


def gravity_options(params: ArmParameters, *, plane: str = "horizontal") -> FEOptions:
    """Section data of the gravity witness: the arm's own in-plane data, each plane's shear penalty.

    The sag is an in-plane static solution, so the in-plane data are the arm's (EA2, EA3 from
    ``params``; in-plane EI = ``params.in_plane_rigidities()``; the elbow's and tip's in-plane
    inertias Icv, Itipv) for both planes. The shear penalty is each witness's own: 1e8 N for the
    horizontal modes (:class:`FEOptions`' default, as :func:`fe_reference.modes.solve_fe_modes`), 3e8 N
    for the vertical ones (:func:`fe_reference.vertical.build_vertical_model`). None of the in-plane
    data enters the out-of-plane block of the unloaded arm, so at g = 0 the horizontal frequencies
    are those of ``solve_fe_modes`` and the vertical ones those of ``solve_fe_vertical_modes``.

    Parameters
    ----------
    params : ArmParameters
    plane : {"horizontal", "vertical"}, optional

    Returns
    -------
    FEOptions

    Raises
    ------
    ValueError
        For an unknown plane or in-plane rigidities scaled differently on the two links.

    Examples
    --------
    >>> o = gravity_options(ArmParameters.preset(), plane="horizontal")
    >>> o.GA2, o.EA2
    (100000000.0, 11210000.0)
    >>> gravity_options(ArmParameters.preset(), plane="vertical").GA2
    300000000.0
    """
    _check_plane(plane)
    p = params
    EI2v, EI3v = p.in_plane_rigidities()
    if not math.isclose(EI2v / p.EI2, EI3v / p.EI3, rel_tol=1e-12):
        raise ValueError(f"EI2v / EI2 = {EI2v / p.EI2!r} and EI3v / EI3 = {EI3v / p.EI3!r} must be equal: the FE "
                         "model scales both links' in-plane rigidity by one factor")
    GA = FEOptions().GA2 if plane == "horizontal" else INPLANE_SHEAR_PENALTY
    return FEOptions(EA2=p.EA2, EA3=p.EA3, elbow_inplane_inertia=p.Icv, tip_inplane_inertia=p.Itipv,
                     inplane_bending_factor=EI2v / p.EI2, GA2=GA, GA3=GA)


def _node_masses(p: ArmParameters, n: int):
    """(link, node index, lumped mass [kg]) of every node: half elements at a link's ends, the bodies."""
    out = []
    for link, L, rho, body in ((2, p.L2, p.rho2, p.Mc), (3, p.L3, p.rho3, p.Mtip)):
        h = L / n
        for k in range(n + 1):
            m = rho * h * (0.5 if k in (0, n) else 1.0) + (body if k == n else 0.0)
            out.append((link, k, m))
    return out


def build_gravity_model(params: ArmParameters, *, theta2: float, theta3: float, joint=None, shoulder=None,
                        elbow=None, g: float = GRAVITY, preload_only: bool = False, elements_per_link: int = 32,
                        options: FEOptions | None = None, plane: str = "horizontal") -> ArmFEModel:
    """The exudyn arm with gravity's dead loads (not yet solved), all three joints' models.

    Parameters
    ----------
    params : ArmParameters
    theta2 : float
        Link 2's angle from the upward vertical [rad], in [0, pi] (0 standing, pi hanging).
    theta3 : float
        Elbow angle [rad], in [-pi, pi] (positive: link 3 turned up from link 2's line).
    joint : Clamped or PinnedSpring, optional
        Joint 1 (about the vertical); default ``Clamped()``.
    shoulder, elbow : Clamped or SpringHinge, optional
        Joints 2 and 3 (in-plane); default ``Clamped()``. A spring hinge is released exactly as in
        :func:`fe_reference.vertical.build_vertical_model` (spring K on the rotation about the
        plane's normal, hub J2 on link 2's root node, J3 on link 3's first node).
    g : float, optional
        [m/s^2], >= 0. 0: no loads at all.
    preload_only : bool, optional
        Loads along the links giving ``modal.vertical``'s axial preload and no bending (see the
        module docstring) instead of the weights.
    elements_per_link : int, optional
    options : FEOptions, optional
        Default :func:`gravity_options` of ``plane``.
    plane : {"horizontal", "vertical"}, optional
        Only selects the default options.

    Returns
    -------
    ArmFEModel
        Assembled, with the extra attributes ``inplane`` (in-plane coordinate indices),
        ``shoulder``, ``elbow``, ``g``, ``preload_only``, ``test_load`` (a zero tip force, used by
        :func:`static_response`) and ``static_state`` (None until :func:`solve_static_sag`).

    Raises
    ------
    TypeError, ValueError
        For a bad argument, naming it.

    Examples
    --------
    >>> m = build_gravity_model(ArmParameters.preset(), theta2=math.pi / 2, theta3=0.0, elements_per_link=4)
    >>> m.n_coordinates, m.inplane.size
    (60, 30)
    """
    _check_plane(plane)
    joint = Clamped() if joint is None else joint
    shoulder = Clamped() if shoulder is None else shoulder
    elbow = Clamped() if elbow is None else elbow
    if not isinstance(joint, (Clamped, PinnedSpring)):
        raise TypeError(f"joint must be Clamped() or PinnedSpring(...), got {joint!r}")
    for name, j in (("shoulder", shoulder), ("elbow", elbow)):
        if not isinstance(j, (Clamped, SpringHinge)):
            raise TypeError(f"{name} must be Clamped() or SpringHinge(K=...), got {j!r}")
    if not isinstance(preload_only, bool):
        raise TypeError(f"preload_only must be True or False, got {preload_only!r}")
    g = _check_real("g", g, nonnegative=True)
    p = params
    if not isinstance(p, ArmParameters):
        raise TypeError(f"params must be an ArmParameters, got {type(p).__name__}")
    opts = gravity_options(p, plane=plane) if options is None else options
    model = build_arm_model(p, theta2=theta2, theta3=theta3, joint=joint, elements_per_link=elements_per_link,
                            options=opts)
    mbs = model.mbs
    # the in-plane joints: as fe_reference.vertical.build_vertical_model
    generic = [i for i in range(mbs.systemData.NumberOfObjects())
               if mbs.GetObject(i)["objectType"] == "JointGeneric" and i != int(model.elbow_joint)]
    assert len(generic) == 1, generic
    root_joint = generic[0]
    if isinstance(shoulder, SpringHinge):
        axes = list(mbs.GetObject(root_joint)["constrainedAxes"])
        axes[5] = 0
        mbs.SetObjectParameter(root_joint, "constrainedAxes", axes)
        nG = mbs.AddNode(eu.NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
        m_g = mbs.AddMarker(eu.MarkerNodeCoordinate(nodeNumber=nG, coordinate=0))
        m_r = mbs.AddMarker(eu.MarkerNodeCoordinate(nodeNumber=model.nodes2[0], coordinate=5))
        mbs.AddObject(eu.ObjectConnectorCoordinateSpringDamper(markerNumbers=[m_g, m_r], stiffness=shoulder.K,
                                                                damping=0.0))
        if p.J2 > 0.0:
            mbs.AddObject(eu.ObjectRigidBody(mass=0.0, nodeNumber=model.nodes2[0], inertia=[0.0, 0.0, p.J2, 0, 0, 0]))
    if isinstance(elbow, SpringHinge):
        mbs.SetObjectParameter(model.elbow_joint, "constrainedAxes", [1, 1, 1, 1, 1, 0])
        m_a = mbs.AddMarker(eu.MarkerNodeCoordinate(nodeNumber=model.nodes2[-1], coordinate=5))
        m_b = mbs.AddMarker(eu.MarkerNodeCoordinate(nodeNumber=model.nodes3[0], coordinate=5))
        mbs.AddObject(eu.ObjectConnectorCoordinateSpringDamper(markerNumbers=[m_a, m_b], stiffness=elbow.K,
                                                                damping=0.0))
    if p.J3 > 0.0:
        mbs.AddObject(eu.ObjectRigidBody(mass=0.0, nodeNumber=model.nodes3[0], inertia=[0.0, 0.0, p.J3, 0, 0, 0]))
    # gravity: dead loads -g along Y (the upward vertical h = +Y)
    n = model.elements_per_link
    h = np.array([0.0, 1.0, 0.0])
    if g > 0.0:
        for link, k, m in _node_masses(p, n):
            node = (model.nodes2 if link == 2 else model.nodes3)[k]
            if preload_only:
                e = model.e2 if link == 2 else model.e3
                f = -g * m * float(h @ e) * e
            else:
                f = -g * m * h
            if m > 0.0:
                mk = mbs.AddMarker(eu.MarkerNodePosition(nodeNumber=node))
                mbs.AddLoad(eu.LoadForceVector(markerNumber=mk, loadVector=[float(c) for c in f]))
        if preload_only:
            # link 3 delivers -g W3 (h.e3) e3 to the elbow; this turns it into link 2's direction
            W3 = p.rho3 * p.L3 + p.Mtip
            f = -g * W3 * (float(h @ model.e2) * model.e2 - float(h @ model.e3) * model.e3)
            mk = mbs.AddMarker(eu.MarkerNodePosition(nodeNumber=model.nodes2[-1]))
            mbs.AddLoad(eu.LoadForceVector(markerNumber=mk, loadVector=[float(c) for c in f]))
    mk = mbs.AddMarker(eu.MarkerNodePosition(nodeNumber=model.nodes3[-1]))
    model.test_load = mbs.AddLoad(eu.LoadForceVector(markerNumber=mk, loadVector=[0.0, 0.0, 0.0]))
    mbs.Assemble()
    model.inplane = np.sort(np.concatenate([model.node_coordinates(k)[list(IN_PLANE)]
                                            for k in list(model.nodes2) + list(model.nodes3)]))
    model.shoulder, model.elbow, model.g, model.preload_only = shoulder, elbow, g, preload_only
    model.static_state = None
    return model


def _static_settings(load_steps: int):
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
    return ss


def _solve_static(model: ArmFEModel, load_steps: int, label: str) -> None:
    try:
        ok = model.mbs.SolveStatic(_static_settings(load_steps))
    except Exception as exc:  # exudyn raises its SolverError (and prints) when Newton fails
        raise RuntimeError(f"exudyn's static solver failed on {label} (an unstable joint, or too few load "
                           f"steps): {exc}") from exc
    if ok is False:
        raise RuntimeError(f"exudyn's static solver failed on {label}")


def _state(model: ArmFEModel, configuration) -> tuple[np.ndarray, np.ndarray]:
    sd = model.mbs.systemData
    return (np.array(sd.GetODE2Coordinates(configuration=configuration)),
            np.array(sd.GetAECoordinates(configuration=configuration)))


def _set_initial(model: ArmFEModel, q: np.ndarray, lam: np.ndarray) -> None:
    sd = model.mbs.systemData
    Ini = exu.ConfigurationType.Initial
    sd.SetODE2Coordinates(list(q), configuration=Ini)
    sd.SetODE2Coordinates_t(np.zeros(sd.ODE2Size()), configuration=Ini)
    sd.SetAECoordinates(list(lam), configuration=Ini)


def solve_static_sag(model: ArmFEModel, *, load_steps: int = STATIC_LOAD_STEPS, copy: bool = True) -> None:
    """Solve the static equilibrium of a :func:`build_gravity_model` model and make it the initial state.

    Parameters
    ----------
    model : ArmFEModel
    load_steps : int, optional
        Equal load increments, >= 1.
    copy : bool, optional
        Copy the static state (coordinates, multipliers; velocities zero) into the initial state, about
        which ``ComputeLinearizedSystem`` linearizes. ``False`` leaves the undeformed initial state: the
        linearization then returns the gravity-free matrices (a trap).

    Raises
    ------
    RuntimeError
        If exudyn's Newton fails.

    Examples
    --------
    >>> m = build_gravity_model(ArmParameters.preset(), theta2=math.pi / 2, theta3=0.0, elements_per_link=4)
    >>> solve_static_sag(m)
    >>> bool(m.static_state[0][m.node_coordinates(m.nodes3[-1])[1]] < -0.1)    # the tip drops > 10 cm
    True
    """
    if isinstance(load_steps, bool) or not isinstance(load_steps, numbers.Integral) or load_steps < 1:
        raise ValueError(f"load_steps = {load_steps!r} is out of range: it must be an integer >= 1")
    _solve_static(model, int(load_steps), "the gravity sag")
    q, lam = _state(model, exu.ConfigurationType.Current)
    model.static_state = (q, lam)
    if copy:
        _set_initial(model, q, lam)


def static_response(model: ArmFEModel, tip_force) -> np.ndarray:
    """The static coordinates under gravity plus an extra tip force, solved from the sagged state.

    One Newton solve (all loads at once) from the static state of :func:`solve_static_sag`; the
    model's initial state and its test load are restored afterwards.

    Parameters
    ----------
    model : ArmFEModel
        From :func:`build_gravity_model`, with :func:`solve_static_sag` done.
    tip_force : array_like, shape (3,)
        Extra dead force on the tip node [N], exudyn frame (X horizontal in the plane, Y up, Z out of
        the plane).

    Returns
    -------
    numpy.ndarray, shape (n_coordinates,)
        ODE2 coordinates of the new equilibrium.

    Raises
    ------
    ValueError
        If the sag has not been solved.
    RuntimeError
        If exudyn's Newton fails.

    Examples
    --------
    >>> m = build_gravity_model(ArmParameters.preset(), theta2=math.pi / 2, theta3=0.0, elements_per_link=4)
    >>> solve_static_sag(m)
    >>> q = static_response(m, [0.0, 0.0, 0.01])
    >>> bool(q[m.node_coordinates(m.nodes3[-1])[2]] > 0)       # the tip moves along the force
    True
    """
    if model.static_state is None:
        raise ValueError("static_response needs the sag: call solve_static_sag(model) first")
    f = np.asarray(tip_force, dtype=float)
    if f.shape != (3,) or not np.all(np.isfinite(f)):
        raise ValueError(f"tip_force = {tip_force!r} is not allowed: it must be three finite numbers [N]")
    q0, lam0 = model.static_state
    ini = _state(model, exu.ConfigurationType.Initial)
    mbs = model.mbs
    try:
        _set_initial(model, q0, lam0)
        mbs.SetLoadParameter(model.test_load, "loadVector", [float(c) for c in f])
        _solve_static(model, 1, "the tip-loaded sag")
        q, _ = _state(model, exu.ConfigurationType.Current)
    finally:
        mbs.SetLoadParameter(model.test_load, "loadVector", [0.0, 0.0, 0.0])
        _set_initial(model, *ini)
    return q


@dataclasses.dataclass(frozen=True)
class GravityState:
    """The static sag about which the modes are taken (base frame of :mod:`modal.geometry`: x out, y, z up).

    Attributes
    ----------
    elbow_displacement, tip_displacement : numpy.ndarray, shape (3,)
        [m] (y = 0: the sag stays in the arm's plane).
    elbow_rotation, tip_rotation : float
        Rotation of link 2's end section and of the tip section about the plane's normal e_z of
        :mod:`modal.vertical` [rad] (at theta2 = 90 deg a drooping arm turns negative).
    link3_rotation : float
        Rotation of link 3's first section about e_z [rad] (= the elbow's for a clamped elbow; the
        difference is a spring elbow's static deflection).
    shoulder_rotation : float
        Rotation of link 2's root section about e_z [rad] (a spring shoulder's static deflection).
    g : float
    preload_only : bool
    load_steps : int
    """

    elbow_displacement: np.ndarray
    tip_displacement: np.ndarray
    elbow_rotation: float
    tip_rotation: float
    link3_rotation: float
    shoulder_rotation: float
    g: float
    preload_only: bool
    load_steps: int


def _to_base(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return np.array([v[0], -v[2], v[1]])


def _gravity_state(model: ArmFEModel, load_steps: int) -> GravityState:
    q = model.static_state[0]

    def node(k):
        return q[model.node_coordinates(k)]

    e2, t3, s2, r3 = node(model.nodes2[-1]), node(model.nodes3[-1]), node(model.nodes2[0]), node(model.nodes3[0])
    return GravityState(elbow_displacement=_to_base(e2[:3]), tip_displacement=_to_base(t3[:3]),
                        elbow_rotation=float(e2[5]), tip_rotation=float(t3[5]), link3_rotation=float(r3[5]),
                        shoulder_rotation=float(s2[5]), g=model.g, preload_only=model.preload_only,
                        load_steps=int(load_steps))


class FEGravityModes:
    """One plane's modes of the exudyn arm linearized about its static sag (:func:`solve_fe_gravity_modes`).

    Attributes
    ----------
    plane : str
        ``"horizontal"`` or ``"vertical"``.
    modes : FEModes or FEVerticalModes
        The mode set (shapes at the nodes, as :func:`fe_reference.modes.solve_fe_modes` /
        :func:`fe_reference.vertical.solve_fe_vertical_modes` return them).
    sag : GravityState
        The static state the modes are taken about.
    coupling : dict
        Sizes of the blocks coupling the out-of-plane and in-plane coordinates about the sag:
        ``"K"``, ``"M"``: ``|A_oi|_F / sqrt(|A_oo|_F |A_ii|_F)``; ``"K_max"``, ``"M_max"``:
        ``max |A_oi| / max |A|``; ``"C"``: ``max |C_i,c|`` over the constraints c acting on
        out-of-plane coordinates, relative to ``max |C|``.
    M, K, C : numpy.ndarray
        The full linearized mass and tangent stiffness matrices and the constraint Jacobian (exudyn's
        layout, coordinates x constraints), about the sag.
    model : ArmFEModel
    seconds : float
        Wall time of the build, the static solve, the linearization and the eigen-solve [s].
    """

    def __init__(self, plane, modes, sag, coupling, M, K, C, model, seconds):
        self.plane, self.modes, self.sag, self.coupling = plane, modes, sag, coupling
        self.M, self.K, self.C, self.model, self.seconds = M, K, C, model, seconds

    @property
    def omega(self) -> np.ndarray:
        """Natural frequencies [rad/s], ascending."""
        return self.modes.omega

    @property
    def frequencies_hz(self) -> np.ndarray:
        """Natural frequencies [Hz], ascending."""
        return self.modes.frequencies_hz

    @property
    def g(self) -> float:
        """Gravity used [m/s^2]."""
        return self.sag.g


def _coupling(M, K, C, oop) -> dict:
    ip = np.setdiff1d(np.arange(M.shape[0]), oop)
    out = {}
    for name, A in (("M", M), ("K", K)):
        Aoi = A[np.ix_(oop, ip)]
        out[name] = float(np.linalg.norm(Aoi) / math.sqrt(np.linalg.norm(A[np.ix_(oop, oop)])
                                                          * np.linalg.norm(A[np.ix_(ip, ip)])))
        out[name + "_max"] = float(np.abs(Aoi).max(initial=0.0) / np.abs(A).max())
    cols = np.abs(C[oop]).max(axis=0) > 0.0 if C.size else np.zeros(0, dtype=bool)
    out["C"] = float(np.abs(C[np.ix_(ip, np.flatnonzero(cols))]).max(initial=0.0) / np.abs(C).max(initial=1.0)) \
        if cols.any() else 0.0
    return out


def _check_stable(Kr: np.ndarray, Mr: np.ndarray, label: str) -> None:
    """Refuse a statically unstable equilibrium: a negative eigenvalue of K x = lambda M x."""
    sigma = 1.0
    try:
        mu = scipy.linalg.eigh(Kr, Kr + sigma * Mr, eigvals_only=True, subset_by_index=[0, 0], driver="gvx")[0]
    except np.linalg.LinAlgError:
        mu = -1.0  # K + sigma M indefinite: an eigenvalue below -sigma
    if mu < -1e-9:
        raise ValueError(f"the sagged arm is statically unstable in the {label} plane (a negative tangent "
                         "stiffness: a spring joint too soft for the weight it holds up)")


def _vertical_modes(model, M, K, C, n_modes) -> FEVerticalModes:
    """The in-plane eigen-solve of :func:`fe_reference.vertical.solve_fe_vertical_modes`, on given matrices, with the
    sag's stability check."""
    def check(Mr, Kr):
        _check_stable(Kr, Mr, "vertical")
        if n_modes > Mr.shape[0]:
            raise ValueError(f"n_modes = {n_modes!r} is out of range: this mesh has {Mr.shape[0]} in-plane degrees of "
                             "freedom")

    return _inplane_modes(model, M, K, C, n_modes, check=check)


def solve_fe_gravity_modes(params: ArmParameters, *, theta2: float, theta3: float, joint=None, n_modes: int,
                           plane: str = "horizontal", g: float = GRAVITY, shoulder=None, elbow=None,
                           elements_per_link: int = 32, preload_only: bool = False, copy_static_state: bool = True,
                           load_steps: int = STATIC_LOAD_STEPS, options: FEOptions | None = None) -> FEGravityModes:
    """One plane's modes of the exudyn arm about its static equilibrium under its own weight.

    Builds :func:`build_gravity_model`, solves the sag in ``load_steps`` equal load steps
    (:func:`solve_static_sag`), copies it into the initial state, linearizes
    (``ComputeLinearizedSystem``: mass matrix and tangent stiffness, geometric stiffness and the
    constraints' multiplier terms included) and solves the chosen subspace on the null space of its
    constraints: the out-of-plane coordinates as :func:`fe_reference.modes.horizontal_system` takes
    them (``"horizontal"``), or the in-plane ones as
    :func:`fe_reference.vertical.solve_fe_vertical_modes` (``"vertical"``). At ``g = 0`` the
    frequencies are those two functions' (same options; tested).

    Parameters
    ----------
    params : ArmParameters
    theta2 : float
        Link 2's angle from the upward vertical [rad], in [0, pi]; with gravity it matters for both
        planes.
    theta3 : float
        Elbow angle [rad], in [-pi, pi]; positive turns link 3 up.
    joint : Clamped or PinnedSpring, optional
        Joint 1; default ``Clamped()``. The FE model has the complete root kinematics (compare with
        ``PinnedSpring(K1, root_twist=True)`` at theta2 != 90 deg).
    n_modes : int
        Number of modes, 1..60.
    plane : {"horizontal", "vertical"}, optional
    g : float, optional
        Gravity [m/s^2], >= 0.
    shoulder, elbow : Clamped or SpringHinge, optional
        Joints 2 and 3; default ``Clamped()``. A spring joint deflects statically by about its
        weight moment / K (no gravity compensation).
    elements_per_link : int, optional
        2..512 (default 32).
    preload_only : bool, optional
        The axial preload of ``modal.vertical`` without the sag's geometry (module docstring).
    copy_static_state : bool, optional
        ``False`` linearizes about the undeformed arm although the sag was solved: the gravity-free
        matrices (for demonstrating the trap; default True).
    load_steps : int, optional
        Equal load steps of the static solve, >= 1.
    options : FEOptions, optional
        Default :func:`gravity_options` of ``plane``.

    Returns
    -------
    FEGravityModes

    Raises
    ------
    TypeError, ValueError
        For a bad argument, naming it; for a statically unstable equilibrium.
    RuntimeError
        If exudyn's static solver fails or a self-check fails.

    Examples
    --------
    >>> fe = solve_fe_gravity_modes(ArmParameters.preset(), theta2=math.pi / 2, theta3=0.0, n_modes=2,
    ...                             elements_per_link=8)
    >>> f0 = solve_fe_gravity_modes(ArmParameters.preset(), theta2=math.pi / 2, theta3=0.0, n_modes=2,
    ...                             elements_per_link=8, g=0.0)
    >>> round(100 * float(fe.frequencies_hz[0] / f0.frequencies_hz[0] - 1), 1)    # +0.76 %
    0.8
    >>> fe.coupling["K"], fe.coupling["M"]
    (0.0, 0.0)
    """
    t0 = time.perf_counter()
    _check_plane(plane)
    if isinstance(n_modes, bool) or not isinstance(n_modes, numbers.Integral):
        raise TypeError(f"n_modes must be an integer, got {n_modes!r} ({type(n_modes).__name__})")
    if not 1 <= n_modes <= MAX_FE_MODES:
        raise ValueError(f"n_modes = {n_modes!r} is out of range: it must be an integer in [1, {MAX_FE_MODES}]")
    if not isinstance(copy_static_state, bool):
        raise TypeError(f"copy_static_state must be True or False, got {copy_static_state!r}")
    model = build_gravity_model(params, theta2=theta2, theta3=theta3, joint=joint, shoulder=shoulder, elbow=elbow,
                                g=g, preload_only=preload_only, elements_per_link=elements_per_link,
                                options=options, plane=plane)
    solve_static_sag(model, load_steps=load_steps, copy=copy_static_state)
    sag = _gravity_state(model, load_steps)
    if plane == "horizontal":
        system = horizontal_system(model)
        M, K, C = system.M, system.K, system.C
        _check_stable(system.stiffness_matrix, system.mass_matrix, "horizontal")
        omega, X = _eigen(system, int(n_modes))
        modes = FEModes(model, system, omega, X)
        _fix_signs(modes)
        modes.check_out_of_plane()
    else:
        M, K, _D, C = model.mbs.ComputeLinearizedSystem(returnConstraintJacobian=True)[:4]
        M, K, C = np.asarray(M, dtype=float), np.asarray(K, dtype=float), np.asarray(C, dtype=float)
        modes = _vertical_modes(model, M, K, C, int(n_modes))
    coupling = _coupling(M, K, C, model.out_of_plane_indices)
    return FEGravityModes(plane, modes, sag, coupling, M, K, C, model, time.perf_counter() - t0)


# --- the horizontal shift table ------------------------------------------------------------------

#: Joint-1 models of the table: label -> joint.
TABLE_JOINTS = (("clamped", Clamped()), ("K1=50", PinnedSpring(50.0)), ("K1=100", PinnedSpring(100.0)),
                ("K1=300", PinnedSpring(300.0)))
ORIENTATIONS = ("up", "down")


@dataclasses.dataclass(frozen=True)
class HorizontalShiftTable:
    """The horizontal gravity frequency shifts (clamped joints 2 and 3), see :func:`horizontal_shift_table`.

    Index order of the arrays: (joint, orientation, theta3, mode); orientation 0 is link 3 turned up
    (theta3 = +value), 1 turned down (theta3 = -value).

    Attributes
    ----------
    theta2 : float
    theta3_deg : numpy.ndarray, shape (n_theta3,)
        The magnitudes of theta3 [deg].
    joints : tuple of str
        Joint-1 labels.
    meshes : tuple of int
        Elements per link (coarse, fine: Richardson with ratio fine / coarse, order 2).
    f_off, f_on : dict
        Per mesh: frequencies without and with gravity [Hz], shape (n_joint, 2, n_theta3, n_modes).
    shift : dict
        Per mesh: ``100 (f_on / f_off - 1)`` [%].
    f_off_richardson, f_on_richardson : numpy.ndarray
        Richardson-extrapolated frequencies [Hz].
    shift_richardson : numpy.ndarray
        ``100 (f_on_R / f_off_R - 1)`` [%].
    elbow_drop, tip_drop, elbow_turn : numpy.ndarray, shape (2, n_theta3)
        The sag at the fine mesh (the same for every joint 1): the elbow's and tip's vertical
        displacement [m] (negative down) and the elbow's rotation about e_z [rad].
    g : float
    seconds : float
        Wall time [s].
    """

    theta2: float
    theta3_deg: np.ndarray
    joints: tuple
    meshes: tuple
    f_off: dict
    f_on: dict
    shift: dict
    f_off_richardson: np.ndarray
    f_on_richardson: np.ndarray
    shift_richardson: np.ndarray
    elbow_drop: np.ndarray
    tip_drop: np.ndarray
    elbow_turn: np.ndarray
    g: float
    seconds: float


def horizontal_shift_table(params: ArmParameters | None = None, *, theta2: float = math.pi / 2,
                           theta3_deg=tuple(range(0, 91, 10)), joints=TABLE_JOINTS, meshes=(32, 64),
                           n_modes: int = 4, g: float = GRAVITY) -> HorizontalShiftTable:
    """The horizontal modes' shift under gravity over theta3, link 3 up and down, several joints 1.

    Joints 2 and 3 clamped. For every joint 1, orientation, theta3 and mesh: the gravity-loaded
    modes (:func:`solve_fe_gravity_modes`) against the same model at g = 0; the shift per mesh and
    from the Richardson-extrapolated frequencies.

    Parameters
    ----------
    params : ArmParameters, optional
        Default ``ArmParameters.preset()``.
    theta2 : float, optional
        [rad]; default 90 deg (link 2 horizontal).
    theta3_deg : sequence of float, optional
        Magnitudes of theta3 [deg], each in [0, 180].
    joints : sequence of (str, Clamped or PinnedSpring), optional
        Labelled joint-1 models; default clamped and pinned K1 = 50, 100, 300 N m/rad.
    meshes : (int, int), optional
        Coarse and fine elements per link.
    n_modes : int, optional
    g : float, optional

    Returns
    -------
    HorizontalShiftTable

    Examples
    --------
    >>> t = horizontal_shift_table(theta3_deg=(90,), joints=(("clamped", Clamped()),), meshes=(4, 8), n_modes=1)
    >>> t.shift_richardson.shape, bool(t.shift_richardson[0, 0, 0, 0] < 0 < t.shift_richardson[0, 1, 0, 0])
    ((1, 2, 1, 1), True)
    """
    t0 = time.perf_counter()
    p = ArmParameters.preset() if params is None else params
    th = np.array([float(v) for v in theta3_deg])
    if th.ndim != 1 or th.size == 0 or np.any(th < 0.0) or np.any(th > 180.0):
        raise ValueError(f"theta3_deg = {theta3_deg!r} is not allowed: it must be magnitudes in [0, 180] deg")
    meshes = tuple(int(m) for m in meshes)
    if len(meshes) != 2 or meshes[1] <= meshes[0]:
        raise ValueError(f"meshes = {meshes!r} is not allowed: it must be (coarse, fine) elements per link")
    joints = tuple((str(a), b) for a, b in joints)
    shape = (len(joints), 2, th.size, int(n_modes))
    f_on = {m: np.zeros(shape) for m in meshes}
    f_off = {m: np.zeros(shape) for m in meshes}
    elbow_drop, tip_drop, elbow_turn = (np.zeros((2, th.size)) for _ in range(3))
    for m in meshes:
        for j, (_, joint) in enumerate(joints):
            for o, sgn in enumerate((1.0, -1.0)):
                for k, deg in enumerate(th):
                    kw = dict(theta2=theta2, theta3=sgn * math.radians(deg), joint=joint, n_modes=int(n_modes),
                              elements_per_link=m)
                    on = solve_fe_gravity_modes(p, g=g, **kw)
                    f_on[m][j, o, k] = on.frequencies_hz
                    f_off[m][j, o, k] = solve_fe_gravity_modes(p, g=0.0, **kw).frequencies_hz
                    if m == meshes[1] and j == 0:
                        elbow_drop[o, k] = on.sag.elbow_displacement[2]
                        tip_drop[o, k] = on.sag.tip_displacement[2]
                        elbow_turn[o, k] = on.sag.elbow_rotation
    ratio = meshes[1] / meshes[0]
    fR_on = richardson(f_on[meshes[0]], f_on[meshes[1]], ratio=ratio)
    fR_off = richardson(f_off[meshes[0]], f_off[meshes[1]], ratio=ratio)
    shift = {m: 100.0 * (f_on[m] / f_off[m] - 1.0) for m in meshes}
    return HorizontalShiftTable(theta2=float(theta2), theta3_deg=th, joints=tuple(a for a, _ in joints), meshes=meshes,
                                f_off=f_off, f_on=f_on, shift=shift, f_off_richardson=fR_off, f_on_richardson=fR_on,
                                shift_richardson=100.0 * (fR_on / fR_off - 1.0), elbow_drop=elbow_drop,
                                tip_drop=tip_drop, elbow_turn=elbow_turn, g=float(g),
                                seconds=time.perf_counter() - t0)


def format_shift_table(t: HorizontalShiftTable) -> str:
    """The table as text: per joint 1, one row per theta3 and orientation, f1..fn shifts [%].

    Columns: the Richardson shift of each mode, then the fine-mesh shift's difference from the
    coarse one's (the discretization of the shift, percentage points), and the gravity-off
    Richardson frequencies.

    >>> t = horizontal_shift_table(theta3_deg=(0,), joints=(("clamped", Clamped()),), meshes=(4, 8), n_modes=1)
    >>> format_shift_table(t).splitlines()[0].startswith("horizontal modes under gravity")
    True
    """
    m1, m2 = t.meshes
    nm = t.shift_richardson.shape[-1]
    lines = [f"horizontal modes under gravity g = {t.g:g} m/s^2, theta2 = {math.degrees(t.theta2):g} deg, joints 2 "
             f"and 3 clamped; shift of f [%], Richardson ({m1}, {m2} elements per link)"]
    head = ("theta3".rjust(7) + "".join(f"  f{i + 1} shift".rjust(11) for i in range(nm))
            + f"  max|d{m2}-d{m1}| [pp]" + "".join(f"  f{i + 1} off [Hz]".rjust(13) for i in range(nm)))
    for j, name in enumerate(t.joints):
        lines += ["", f"joint 1: {name}", head]
        for o, sgn in ((0, 1), (1, -1)):
            for k, deg in enumerate(t.theta3_deg):
                if o == 1 and deg == 0.0:
                    continue
                s = t.shift_richardson[j, o, k]
                dd = np.abs(t.shift[m2][j, o, k] - t.shift[m1][j, o, k]).max()
                lines.append(f"{sgn * deg:7.0f}" + "".join(f"{v:+11.3f}" for v in s) + f"{dd:21.1e}"
                             + "".join(f"{v:13.4f}" for v in t.f_off_richardson[j, o, k]))
    lines += ["", "sag (fine mesh): theta3 [deg], elbow drop [mm], tip drop [mm], elbow turn [deg]"]
    for o, sgn in ((0, 1), (1, -1)):
        for k, deg in enumerate(t.theta3_deg):
            if o == 1 and deg == 0.0:
                continue
            lines.append(f"{sgn * deg:7.0f} {1e3 * t.elbow_drop[o, k]:9.1f} {1e3 * t.tip_drop[o, k]:9.1f} "
                         f"{math.degrees(t.elbow_turn[o, k]):8.2f}")
    lines.append(f"({t.seconds:.0f} s)")
    return "\n".join(lines)


def plot_shift_table(t: HorizontalShiftTable, path, *, joint_labels=None) -> None:
    """f1..f4 against theta3, gravity off and on, link 3 up and down: one column per joint 1 (PNG).

    Parameters
    ----------
    t : HorizontalShiftTable
    path : str or os.PathLike
        Output file.
    joint_labels : sequence of str, optional
        Joints to draw (default: the first and ``"K1=100"`` if present).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if joint_labels is None:
        joint_labels = [t.joints[0]] + [x for x in t.joints if x == "K1=100"]
    cols = [t.joints.index(x) for x in joint_labels]
    nm = min(4, t.f_on_richardson.shape[-1])
    fig, axes = plt.subplots(nm, len(cols), figsize=(5.2 * len(cols), 2.3 * nm), sharex=True, squeeze=False)
    for c, j in enumerate(cols):
        for i in range(nm):
            ax = axes[i, c]
            ax.plot(t.theta3_deg, t.f_off_richardson[j, 0, :, i], "k-", lw=1.2, label="gravity off")
            ax.plot(t.theta3_deg, t.f_on_richardson[j, 0, :, i], "C3o-", ms=3, lw=1.2,
                    label="gravity on, link 3 up (+theta3)")
            ax.plot(t.theta3_deg, t.f_on_richardson[j, 1, :, i], "C0s--", ms=3, lw=1.2,
                    label="gravity on, link 3 down (-theta3)")
            ax.set_ylabel(f"f{i + 1} [Hz]")
            ax.grid(alpha=0.3)
            if i == 0:
                ax.set_title(f"joint 1 {t.joints[j]}, theta2 = {math.degrees(t.theta2):g} deg")
                ax.legend(fontsize=7)
        axes[-1, c].set_xlabel("|theta3| [deg]")
    fig.suptitle(f"horizontal modes of the exudyn arm about its sag (g = {t.g:g}), Richardson {t.meshes}",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    """``python -m fe_reference.gravity [--meshes 32 64] [--out DIR] [--json]``: the gravity shift table and figure."""
    import argparse
    import json
    import os

    ap = argparse.ArgumentParser(prog="python -m fe_reference.gravity", description=__doc__.splitlines()[0])
    ap.add_argument("--meshes", type=int, nargs=2, default=(32, 64), metavar=("COARSE", "FINE"),
                    help="elements per link of the two meshes (Richardson); default 32 64")
    ap.add_argument("--modes", type=int, default=4, help="modes per case (default 4)")
    ap.add_argument("--out", default="out", help="directory for fe_gravity_shifts.{txt,json,png} (default out)")
    ap.add_argument("--json", action="store_true", help="also write the arrays as JSON")
    a = ap.parse_args(argv)
    t = horizontal_shift_table(meshes=tuple(a.meshes), n_modes=a.modes)
    text = format_shift_table(t)
    print(text)
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "fe_gravity_shifts.txt"), "w") as fh:
        fh.write(text + "\n")
    plot_shift_table(t, os.path.join(a.out, "fe_gravity_shifts.png"))
    if a.json:
        d = {"theta2": t.theta2, "theta3_deg": t.theta3_deg.tolist(), "joints": list(t.joints), "meshes": list(t.meshes),
             "orientations": list(ORIENTATIONS), "g": t.g, "seconds": t.seconds,
             "shift_richardson_percent": t.shift_richardson.tolist(),
             "f_on_richardson_hz": t.f_on_richardson.tolist(), "f_off_richardson_hz": t.f_off_richardson.tolist(),
             "shift_percent": {str(m): t.shift[m].tolist() for m in t.meshes},
             "elbow_drop_m": t.elbow_drop.tolist(), "tip_drop_m": t.tip_drop.tolist(),
             "elbow_turn_rad": t.elbow_turn.tolist()}
        with open(os.path.join(a.out, "fe_gravity_shifts.json"), "w") as fh:
            json.dump(d, fh, indent=1)
    print(f"wrote {os.path.join(a.out, 'fe_gravity_shifts.png')}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
