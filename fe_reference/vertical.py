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
from modal.vertical import VerticalModeSet

from ._exudyn import eu
from .compare import observed_order, richardson
from .model import ArmFEModel, FEOptions, build_arm_model

__all__ = ["build_vertical_model", "solve_fe_vertical_modes", "FEVerticalModes", "VerticalCaseResult",
           "compare_vertical_case", "vertical_cases", "IN_PLANE", "INPLANE_SHEAR_PENALTY"]

#: In-plane coordinates of a NodeRigidBodyRxyz: uX, uY, rotation about Z.
IN_PLANE = (0, 1, 5)
#: Shear stiffness [N] of the links in the in-plane witness (see :func:`build_vertical_model`).
INPLANE_SHEAR_PENALTY = 3.0e8
_DECOUPLING_TOL = 1e-10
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
    """One configuration's comparison (see :func:`compare_vertical_case`)."""

    label: str
    analytic_hz: np.ndarray
    fe_hz: dict
    errors: dict
    richardson_error: np.ndarray
    order: np.ndarray
    mac: np.ndarray
    orthogonality: np.ndarray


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
