"""The in-plane (vertical) witness: the same exudyn arm model's in-plane subsystem against ``modal.vertical``.

:func:`build_vertical_model` builds the 3-D model of :func:`fe_reference.model.build_arm_model` (joint 1
clamped: it does not enter the in-plane motion) with the vertical subsystem's data (EA2, EA3, Icv,
Itipv; in-plane EI = EI2, EI3) and then releases the in-plane joints that are spring hinges: the
shoulder clamp and/or the elbow kink (both ``ObjectJointGeneric``) get their rotation about the plane's
normal (global Z) freed, a coordinate spring K on that rotation (ground to link 2's root node, or link
2's end node to link 3's first node) and the hub/rotor inertia J2 (link 2's root node) or J3 (link 3's
first node) as a massless rigid body. J3 goes on link 3's first node also with the elbow locked,
where it simply adds to the elbow's inertia.

:func:`solve_fe_vertical_modes` linearizes the model and keeps the in-plane coordinates (uX, uY, rotZ of
every node) on the null space of their constraints, exactly as :func:`fe_reference.modes.horizontal_system`
does for the out-of-plane ones, after checking that the two sets decouple.
:func:`compare_vertical_case` compares frequencies (meshes, Richardson extrapolation, observed order),
MAC and orthogonality with the analytic modes.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import scipy.linalg

from modal import ArmParameters, Clamped, SpringHinge, solve_vertical_modes
from modal.vertical import VERTICAL_OUTPUT_NAMES, VerticalModeSet

from ._exudyn import eu
from .compare import BOUNDS, observed_order, richardson
from .model import ArmFEModel, FEOptions, build_arm_model

__all__ = ["build_vertical_model", "solve_fe_vertical_modes", "FEVerticalModes", "VerticalCaseResult",
           "compare_vertical_case", "vertical_cases", "simulate_fe_vertical_pulse", "simulate_modal_vertical_pulse",
           "IN_PLANE", "INPLANE_SHEAR_PENALTY", "VERTICAL_BOUNDS"]

#: In-plane coordinates of a NodeRigidBodyRxyz: uX, uY, rotation about Z.
IN_PLANE = (0, 1, 5)
#: Shear stiffness [N] of the links in the in-plane witness (see :func:`build_vertical_model`).
INPLANE_SHEAR_PENALTY = 3.0e8
_DECOUPLING_TOL = 1e-10
#: The in-plane witness's acceptance bounds: the Richardson (32, 64) bound on the first five
#: modes, and the horizontal witness's MAC and orthogonality bounds (:data:`fe_reference.compare.BOUNDS`).
VERTICAL_BOUNDS = {"richardson": 2e-5, "mac_diag": BOUNDS["mac_diag"], "mac_off": BOUNDS["mac_off"],
                   "orth_off": BOUNDS["orth_off"]}
_CONSTRAINT_RANK_TOL = 1e-10


def build_vertical_model(params: ArmParameters, *, theta2: float, theta3: float, shoulder, elbow,
                         elements_per_link: int = 32, options: FEOptions | None = None) -> ArmFEModel:
    """The exudyn arm model with the in-plane joints of the vertical subsystem.

    Parameters
    ----------
    params : ArmParameters
    theta2 : float
        Shoulder angle from the upward vertical [rad] (no gravity: the in-plane modes do not
        depend on it).
    theta3 : float
        Relative elbow angle [rad].
    shoulder, elbow : Clamped or SpringHinge
        Joints 2 and 3.
    elements_per_link : int, optional
    options : FEOptions, optional
        Defaults: :class:`FEOptions` with EA2, EA3 from ``params``, the elbow's and tip's in-plane
        inertias Icv, Itipv, and the shear penalty GA2 = GA3 = 3e8 N. The horizontal witness' 1e8 N
        lowers the in-plane f5 by 2.4e-5 through the Timoshenko shear term (the bias is
        proportional to 1/GA); 3e8 brings the Richardson-extrapolated first five modes within 1e-5,
        while 1e9 already lets the linearization's round-off, which grows like GA / h, reach 1e-5 on
        f1 at 64 elements. Given options are used as they are.

    Returns
    -------
    ArmFEModel
        With the extra attribute ``inplane`` (sorted global indices of the in-plane coordinates).

    Raises
    ------
    TypeError, ValueError
        For a bad joint or in-plane rigidities that differ from EI2, EI3 in different ratios.

    Examples
    --------
    >>> m = build_vertical_model(ArmParameters.preset(), theta2=math.pi / 2, theta3=0.3, shoulder=SpringHinge(K=50.0),
    ...                          elbow=Clamped(), elements_per_link=4)
    >>> m.inplane.size      # 10 nodes x (uX, uY, rotZ)
    30
    """
    for name, j in (("shoulder", shoulder), ("elbow", elbow)):
        if not isinstance(j, (Clamped, SpringHinge)):
            raise TypeError(f"{name} must be Clamped() or SpringHinge(K=...), got {j!r}")
    p = params
    EI2v, EI3v = p.in_plane_rigidities()
    if not math.isclose(EI2v / p.EI2, EI3v / p.EI3, rel_tol=1e-12):
        raise ValueError(f"EI2v / EI2 = {EI2v / p.EI2!r} and EI3v / EI3 = {EI3v / p.EI3!r} must be equal: the FE "
                         "model scales both links' in-plane rigidity by one factor")
    if options is None:
        options = FEOptions(EA2=p.EA2, EA3=p.EA3, elbow_inplane_inertia=p.Icv, tip_inplane_inertia=p.Itipv,
                            inplane_bending_factor=EI2v / p.EI2, GA2=INPLANE_SHEAR_PENALTY,
                            GA3=INPLANE_SHEAR_PENALTY)
    model = build_arm_model(p, theta2=theta2, theta3=theta3, joint=Clamped(), elements_per_link=elements_per_link,
                            options=options)
    mbs = model.mbs
    clamp = [i for i in range(mbs.systemData.NumberOfObjects())
             if mbs.GetObject(i)["objectType"] == "JointGeneric" and i != int(model.elbow_joint)]
    assert len(clamp) == 1, clamp
    free_z = [1, 1, 1, 1, 1, 0]
    if isinstance(shoulder, SpringHinge):
        mbs.SetObjectParameter(clamp[0], "constrainedAxes", free_z)
        nG = mbs.AddNode(eu.NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
        m_g = mbs.AddMarker(eu.MarkerNodeCoordinate(nodeNumber=nG, coordinate=0))
        m_r = mbs.AddMarker(eu.MarkerNodeCoordinate(nodeNumber=model.nodes2[0], coordinate=5))
        mbs.AddObject(eu.ObjectConnectorCoordinateSpringDamper(markerNumbers=[m_g, m_r], stiffness=shoulder.K,
                                                                damping=0.0))
        if p.J2 > 0.0:
            mbs.AddObject(eu.ObjectRigidBody(mass=0.0, nodeNumber=model.nodes2[0], inertia=[0.0, 0.0, p.J2, 0, 0, 0]))
    if isinstance(elbow, SpringHinge):
        mbs.SetObjectParameter(model.elbow_joint, "constrainedAxes", free_z)
        m_a = mbs.AddMarker(eu.MarkerNodeCoordinate(nodeNumber=model.nodes2[-1], coordinate=5))
        m_b = mbs.AddMarker(eu.MarkerNodeCoordinate(nodeNumber=model.nodes3[0], coordinate=5))
        mbs.AddObject(eu.ObjectConnectorCoordinateSpringDamper(markerNumbers=[m_a, m_b], stiffness=elbow.K,
                                                                damping=0.0))
    if p.J3 > 0.0:
        mbs.AddObject(eu.ObjectRigidBody(mass=0.0, nodeNumber=model.nodes3[0], inertia=[0.0, 0.0, p.J3, 0, 0, 0]))
    mbs.Assemble()
    model.inplane = np.sort(np.concatenate([model.node_coordinates(k)[list(IN_PLANE)]
                                            for k in list(model.nodes2) + list(model.nodes3)]))
    model.shoulder, model.elbow = shoulder, elbow
    return model


class FEVerticalModes:
    """The lowest in-plane modes of the exudyn model, mass-normalized with the FE mass matrix.

    Attributes
    ----------
    omega, frequencies_hz : numpy.ndarray
        Ascending.
    w2, u2, slope2 : numpy.ndarray, shape (n_modes, len(x2))
        Link 2's in-plane deflection along n2, axial displacement along e2, rotation about Z.
    w3, u3, slope3 : numpy.ndarray, shape (n_modes, len(x3))
    coordinates : numpy.ndarray, shape (n_modes, n_coordinates)
        Full ODE2 vectors (out-of-plane parts zero).
    mass_full, N : numpy.ndarray
        The full FE mass matrix and the in-plane null-space basis.
    model : ArmFEModel
    """

    def __init__(self, model, omega, coordinates, mass_full, N):
        self.model, self.omega, self.coordinates, self.mass_full, self.N = model, omega, coordinates, mass_full, N
        q = coordinates
        for name, nodes, e, n in (("2", model.nodes2, model.e2, model.n2), ("3", model.nodes3, model.e3, model.n3)):
            idx = np.array([model.node_coordinates(k) for k in nodes])
            u = q[:, idx]
            setattr(self, "w" + name, u[:, :, :3] @ n)
            setattr(self, "u" + name, u[:, :, :3] @ e)
            setattr(self, "slope" + name, u[:, :, 5])

    @property
    def frequencies_hz(self) -> np.ndarray:
        """Natural frequencies [Hz]."""
        return self.omega / (2.0 * math.pi)


def solve_fe_vertical_modes(params: ArmParameters, *, theta3: float, shoulder, elbow, n_modes: int,
                            theta2: float = math.pi / 2, elements_per_link: int = 32,
                            options: FEOptions | None = None) -> FEVerticalModes:
    """The ``n_modes`` lowest in-plane modes of the exudyn model (:func:`build_vertical_model`).

    The linearized M, K and constraint Jacobian are restricted to the in-plane coordinates after a
    check that they decouple from the out-of-plane ones; the constrained in-plane coordinates are
    eliminated on the constraints' null space; the dense symmetric eigenproblem is solved there.

    Parameters
    ----------
    params, theta3, shoulder, elbow, theta2, elements_per_link, options
        As in :func:`build_vertical_model`.
    n_modes : int
        Number of modes, >= 1.

    Returns
    -------
    FEVerticalModes
        Each mode's sign as in ``modal.vertical``: the tip's normal displacement positive.

    Raises
    ------
    RuntimeError
        If the in-plane coordinates do not decouple.
    ValueError
        For n_modes out of range.

    Examples
    --------
    >>> fe = solve_fe_vertical_modes(ArmParameters.preset(), theta3=0.0, shoulder=Clamped(), elbow=Clamped(),
    ...                              n_modes=2, elements_per_link=8)
    >>> [round(float(f), 1) for f in fe.frequencies_hz]      # analytic: 1.68394, 5.00051 Hz
    [1.7, 5.0]
    """
    if isinstance(n_modes, bool) or not isinstance(n_modes, int) or not 1 <= n_modes <= 60:
        raise ValueError(f"n_modes = {n_modes!r} is out of range: it must be an integer in [1, 60]")
    model = build_vertical_model(params, theta2=theta2, theta3=theta3, shoulder=shoulder, elbow=elbow,
                                 elements_per_link=elements_per_link, options=options)
    M, K, _D, C = model.mbs.ComputeLinearizedSystem(returnConstraintJacobian=True)[:4]
    M, K, C = np.asarray(M, dtype=float), np.asarray(K, dtype=float), np.asarray(C, dtype=float)
    return _inplane_modes(model, M, K, C, n_modes)


def _inplane_modes(model, M, K, C, n_modes: int, *, check=None) -> FEVerticalModes:
    """The in-plane eigen-solve on a model's linearized M, K and constraint Jacobian C: the decoupling checks,
    the constraints' null space, ``M x = mu (K + M) x`` and the sign rule (w3 at the tip positive).
    ``check(Mr, Kr)``, if given, sees the reduced matrices first (fe_reference.gravity's stability check)."""
    ip = model.inplane
    oop = np.setdiff1d(np.arange(M.shape[0]), ip)
    for name, A in (("mass", M), ("stiffness", K)):
        if np.abs(A[np.ix_(ip, oop)]).max(initial=0.0) > _DECOUPLING_TOL * np.abs(A).max():
            raise RuntimeError(f"the {name} matrix couples in-plane and out-of-plane coordinates")
    Cip = C[ip]
    cols = np.abs(Cip).max(axis=0) > 0.0
    if cols.any() and np.abs(C[np.ix_(oop, np.flatnonzero(cols))]).max(initial=0.0) > _DECOUPLING_TOL * np.abs(C).max():
        raise RuntimeError("a constraint couples in-plane and out-of-plane coordinates")
    A = Cip[:, cols].T
    _, s, vh = np.linalg.svd(A)
    rank = int(np.sum(s > _CONSTRAINT_RANK_TOL * s.max()))
    N = vh[rank:].T
    Mr = N.T @ M[np.ix_(ip, ip)] @ N
    Kr = N.T @ K[np.ix_(ip, ip)] @ N
    Mr, Kr = 0.5 * (Mr + Mr.T), 0.5 * (Kr + Kr.T)
    if check is not None:
        check(Mr, Kr)
    n = Mr.shape[0]
    sigma = 1.0  # as fe_reference.modes: M x = mu (K + sigma M) x, massless coordinates at mu = 0
    mu, X = scipy.linalg.eigh(Mr, Kr + sigma * Mr, subset_by_index=[n - n_modes, n - 1], driver="gvx")
    order = np.argsort(mu)[::-1]
    lam = 1.0 / mu[order] - sigma
    omega = np.sqrt(np.clip(np.where(np.abs(lam) < 1e-9 * sigma, 0.0, lam), 0.0, None))
    X = X[:, order].T
    X = X / np.sqrt(np.einsum("ij,jk,ik->i", X, Mr, X))[:, None]
    full = np.zeros((n_modes, M.shape[0]))
    full[:, ip] = X @ N.T
    fe = FEVerticalModes(model, omega, full, M, N)
    sign = np.sign(fe.w3[:, -1])
    sign[sign == 0] = 1.0
    for name in ("coordinates", "w2", "u2", "slope2", "w3", "u3", "slope3"):
        setattr(fe, name, getattr(fe, name) * sign[:, None])
    return fe


def _analytic_coordinates(analytic: VerticalModeSet, fe: FEVerticalModes) -> np.ndarray:
    """The analytic modes as full FE coordinate vectors (nodal displacements and rotations about Z)."""
    model = fe.model
    out = np.zeros((analytic.n_modes, fe.coordinates.shape[1]))
    for nodes, x, e, n, w, u in ((model.nodes2, model.x2, model.e2, model.n2, analytic.w2, analytic.u2),
                                 (model.nodes3, model.x3, model.e3, model.n3, analytic.w3, analytic.u3)):
        W, U, S = w(x), u(x), w(x, derivative=1)
        for k, node in enumerate(nodes):
            idx = model.node_coordinates(node)
            d = U[:, k, None] * e[None, :] + W[:, k, None] * n[None, :]
            out[:, idx[0]], out[:, idx[1]], out[:, idx[5]] = d[:, 0], d[:, 1], S[:, k]
    return out


@dataclasses.dataclass
class VerticalCaseResult:
    """One configuration's comparison (see :func:`compare_vertical_case`).

    Attributes
    ----------
    label : str
    analytic_hz : numpy.ndarray, shape (n_modes,)
    fe_hz, errors : dict
        Per mesh (elements per link): FE frequencies [Hz] and their relative errors.
    richardson_error : numpy.ndarray, shape (n_modes,)
        Richardson extrapolation (order 2) of the two finest meshes, relative to the analytic value.
    order : numpy.ndarray, shape (n_modes,)
        Observed order from the three meshes.
    mac, orthogonality : numpy.ndarray, shape (n_modes, n_modes)
        In the finest mesh's mass metric.
    """

    label: str
    analytic_hz: np.ndarray
    fe_hz: dict
    errors: dict
    richardson_error: np.ndarray
    order: np.ndarray
    mac: np.ndarray
    orthogonality: np.ndarray

    @property
    def mac_off_diagonal(self) -> float:
        """Largest off-diagonal MAC."""
        return float(np.max(np.abs(self.mac - np.diag(np.diag(self.mac)))))

    @property
    def orthogonality_off_diagonal(self) -> float:
        """Largest off-diagonal normalized orthogonality."""
        O = self.orthogonality
        return float(np.max(np.abs(O - np.diag(np.diag(O)))))

    def checks(self) -> dict[str, bool]:
        """Pass/fail of every :data:`VERTICAL_BOUNDS` criterion (Richardson on the first five modes)."""
        return {"richardson": bool(np.all(np.abs(self.richardson_error[:5]) <= VERTICAL_BOUNDS["richardson"])),
                "mac_diag": bool(np.all(np.diag(self.mac) >= VERTICAL_BOUNDS["mac_diag"])),
                "mac_off": self.mac_off_diagonal <= VERTICAL_BOUNDS["mac_off"],
                "orth_off": self.orthogonality_off_diagonal <= VERTICAL_BOUNDS["orth_off"]}


def compare_vertical_case(params: ArmParameters, *, theta3: float, shoulder, elbow, n_modes: int = 5,
                          meshes: tuple = (16, 32, 64), label: str = "") -> VerticalCaseResult:
    """FE in-plane modes on three meshes against the analytic ones.

    Returns the relative frequency errors per mesh, the Richardson extrapolation (order 2) of the two
    finest meshes against the analytic frequencies, the observed order, the MAC between the finest
    FE modes and the analytic modes (both in the FE mass metric), and the analytic modes'
    orthogonality in the finest FE mass matrix (off-diagonal, normalized).

    Parameters
    ----------
    params, theta3, shoulder, elbow
        The configuration.
    n_modes : int, optional
    meshes : tuple of int, optional
        Elements per link, each twice the previous.
    label : str, optional

    Returns
    -------
    VerticalCaseResult

    Examples
    --------
    >>> r = compare_vertical_case(ArmParameters.preset(), theta3=0.0, shoulder=Clamped(), elbow=Clamped(),
    ...                           n_modes=2, meshes=(4, 8, 16))
    >>> bool(abs(r.order[0] - 2.0) < 0.2)
    True
    """
    a = solve_vertical_modes(params, theta3=theta3, shoulder=shoulder, elbow=elbow, n_modes=n_modes)
    fes = {m: solve_fe_vertical_modes(params, theta3=theta3, shoulder=shoulder, elbow=elbow, n_modes=n_modes,
                                      elements_per_link=m) for m in meshes}
    f = {m: fes[m].frequencies_hz for m in meshes}
    errors = {m: f[m] / a.frequencies_hz - 1.0 for m in meshes}
    m1, m2, m3 = meshes
    rich = richardson(f[m2], f[m3]) / a.frequencies_hz - 1.0
    order = observed_order(f[m1], f[m2], f[m3])
    fine = fes[m3]
    X_a = _analytic_coordinates(a, fine)
    X_f = fine.coordinates
    M = fine.mass_full
    cross = X_a @ M @ X_f.T
    mac = cross**2 / np.outer(np.einsum("ij,jk,ik->i", X_a, M, X_a), np.einsum("ij,jk,ik->i", X_f, M, X_f))
    G = X_a @ M @ X_a.T
    d = np.sqrt(np.diag(G))
    orth = G / np.outer(d, d)
    return VerticalCaseResult(label, a.frequencies_hz, f, errors, rich, order, mac, orth)


def vertical_cases() -> list[tuple[str, dict]]:
    """The comparison set: every joint set at a few elbow angles (K = 100, and K2 = 2000 with K3 = 5).

    >>> len(vertical_cases())
    6
    """
    S, C = SpringHinge, Clamped()
    return [
        ("c/c th3=0", dict(theta3=0.0, shoulder=C, elbow=C)),
        ("c/c th3=90", dict(theta3=math.pi / 2, shoulder=C, elbow=C)),
        ("s/c th3=60", dict(theta3=math.radians(60), shoulder=S(K=100.0), elbow=C)),
        ("c/s th3=-120", dict(theta3=math.radians(-120), shoulder=C, elbow=S(K=100.0))),
        ("s/s th3=30", dict(theta3=math.radians(30), shoulder=S(K=100.0), elbow=S(K=100.0))),
        ("s/s th3=150 K2=2000 K3=5", dict(theta3=math.radians(150), shoulder=S(K=2000.0), elbow=S(K=5.0))),
    ]


_PULSE_LOADS = ("tau2", "tau3", "tip_force_normal")


def simulate_fe_vertical_pulse(params: ArmParameters, *, theta3: float, shoulder, elbow, load: str,
                               amplitude: float = 1.0, duration: float = 0.02, t_end: float = 0.6,
                               step: float = 5e-4, elements_per_link: int = 32,
                               spectral_radius: float = 0.9) -> tuple[np.ndarray, np.ndarray]:
    """The exudyn model's in-plane tip displacement along n3 under a half-sine pulse (no damping).

    Parameters
    ----------
    params, theta3, shoulder, elbow
        The configuration (:func:`build_vertical_model`, theta2 = 90 deg: no gravity).
    load : {"tau2", "tau3", "tip_force_normal"}
        Joint-2 torque about e_z on link 2's root (spring shoulder), joint-3 torque (+ on link 3's
        first node, - on link 2's end node; spring elbow), or a tip force along n3.
    amplitude, duration : float, optional
        Peak [N m or N] and length [s] of the half-sine.
    t_end, step : float, optional
        End time and constant step [s] of exudyn's generalized-alpha integration.
    elements_per_link : int, optional
    spectral_radius : float, optional
        Generalized-alpha rho_infinity (damps only the unresolved dynamics).

    Returns
    -------
    t, tip_normal : numpy.ndarray
        Times [s] and the tip's displacement along n3 [m].

    Raises
    ------
    ValueError
        For a load the joints cannot take, or a bad step.
    RuntimeError
        If exudyn's solver fails.

    Examples
    --------
    >>> t, y = simulate_fe_vertical_pulse(ArmParameters.preset(), theta3=0.0, shoulder=Clamped(), elbow=Clamped(),
    ...                                   load="tip_force_normal", amplitude=0.05, t_end=0.05, step=1e-3,
    ...                                   elements_per_link=4)
    >>> t.shape, bool(y.max() > 0)
    ((51,), True)
    """
    from ._exudyn import exu
    from .transient import solve_dynamic

    if load not in _PULSE_LOADS:
        raise ValueError(f"load = {load!r} is not allowed: it must be one of {_PULSE_LOADS}")
    if load == "tau2" and not isinstance(shoulder, SpringHinge) or load == "tau3" and not isinstance(elbow, SpringHinge):
        raise ValueError(f"load = {load!r} needs a SpringHinge at its joint: a clamp absorbs the torque")
    n_steps = int(round(t_end / step))
    if n_steps < 10 or abs(n_steps * step - t_end) > 1e-9 * t_end:
        raise ValueError(f"step = {step!r} s is not allowed: t_end = {t_end!r} s must be a whole number (>= 10) of steps")
    model = build_vertical_model(params, theta2=math.pi / 2, theta3=theta3, shoulder=shoulder, elbow=elbow,
                                 elements_per_link=elements_per_link)
    mbs = model.mbs
    A, T = float(amplitude), float(duration)

    def value(t: float) -> float:
        return A * math.sin(math.pi * t / T) if 0.0 <= t <= T else 0.0

    def torque(node, sign):
        mk = mbs.AddMarker(eu.MarkerNodeRigid(nodeNumber=node))
        mbs.AddLoad(eu.LoadTorqueVector(markerNumber=mk, loadVector=[0.0, 0.0, sign],
                                        loadVectorUserFunction=lambda mbs_, t, v: [0.0, 0.0, sign * value(t)]))

    if load == "tau2":
        torque(model.nodes2[0], 1.0)
    elif load == "tau3":
        torque(model.nodes3[0], 1.0)
        torque(model.nodes2[-1], -1.0)
    else:
        n3 = [float(v) for v in model.n3]
        mbs.AddLoad(eu.LoadForceVector(markerNumber=model.tip_marker, loadVector=n3,
                                       loadVectorUserFunction=lambda mbs_, t, v: [value(t) * c for c in n3]))
    sensor = mbs.AddSensor(eu.SensorNode(nodeNumber=model.nodes3[-1], storeInternal=True, writeToFile=False,
                                         outputVariableType=exu.OutputVariableType.Displacement))
    mbs.Assemble()
    solve_dynamic(mbs, n_steps=n_steps, t_end=t_end, step=step, spectral_radius=spectral_radius,
                  label=f"the {load} pulse")
    data = np.asarray(mbs.GetSensorStoredData(sensor))
    t, y = data[:, 0], data[:, 1:4] @ model.n3
    grid = np.arange(n_steps + 1) * step
    if t.size != grid.size or np.abs(t - grid).max() > 1e-9:
        y = np.interp(grid, t, y)
    return grid, y


def simulate_modal_vertical_pulse(params: ArmParameters, times: np.ndarray, *, theta3: float, shoulder, elbow,
                                  load: str, amplitude: float = 1.0, duration: float = 0.02, n_modes: int = 20,
                                  substeps: int = 10) -> np.ndarray:
    """The analytic in-plane tip displacement along n3 under the same half-sine (VerticalModalModel).

    The inputs are held over substeps of the time grid at their mid-step values (second order in the
    substep), with the static correction on.

    Parameters
    ----------
    params, theta3, shoulder, elbow, load, amplitude, duration
        As in :func:`simulate_fe_vertical_pulse`.
    times : numpy.ndarray
        Uniform output times [s], from 0.
    n_modes, substeps : int, optional

    Returns
    -------
    numpy.ndarray
        Tip displacement along n3 [m] at ``times``.

    Examples
    --------
    >>> t = np.linspace(0.0, 0.05, 51)
    >>> y = simulate_modal_vertical_pulse(ArmParameters.preset(), t, theta3=0.0, shoulder=Clamped(), elbow=Clamped(),
    ...                                   load="tip_force_normal", amplitude=0.05, n_modes=4)
    >>> bool(y.max() > 0)
    True
    """
    from modal.vertical import VERTICAL_INPUT_NAMES, VerticalModalModel

    m = solve_vertical_modes(params, theta3=theta3, shoulder=shoulder, elbow=elbow, n_modes=n_modes)
    model = VerticalModalModel(m)
    dt = (times[1] - times[0]) / substeps
    t = np.arange(times.size * substeps - substeps + 1) * dt
    tm = t + 0.5 * dt
    u = np.zeros((t.size, len(VERTICAL_INPUT_NAMES)))
    u[:, VERTICAL_INPUT_NAMES.index(load)] = np.where(tm <= duration, amplitude * np.sin(np.pi * np.clip(tm, 0, duration)
                                                                                          / duration), 0.0)
    y, _ = model.simulate(t, u)
    return y[::substeps, VERTICAL_OUTPUT_NAMES.index("tip_normal")]
