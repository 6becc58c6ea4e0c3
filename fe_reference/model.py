"""Builds the 3-D exudyn beam model of the arm from ``ArmParameters``, a configuration and a joint model."""

from __future__ import annotations

import dataclasses
import math
import numbers

import numpy as np

from modal import ArmParameters, Clamped, PinnedSpring

from ._exudyn import exu, eu

__all__ = [
    "FEOptions",
    "ArmFEModel",
    "build_arm_model",
    "STEEL_YOUNGS_MODULUS",
    "STEEL_POISSON_RATIO",
    "MIN_ELEMENTS_PER_LINK",
    "MAX_ELEMENTS_PER_LINK",
]

#: Young's modulus of steel [Pa]: with the rigidities it sizes the solid round sections.
STEEL_YOUNGS_MODULUS = 210.0e9
#: Poisson's ratio of steel: link 3's torsional rigidity is EI3 / (1 + nu) (solid round section).
STEEL_POISSON_RATIO = 0.3
#: Fewest / most finite elements per link accepted by :func:`build_arm_model`.
MIN_ELEMENTS_PER_LINK = 2
MAX_ELEMENTS_PER_LINK = 512

# out-of-plane coordinates of a NodeRigidBodyRxyz: uZ, rotation about X, rotation about Y
_OOP = (2, 3, 4)


def _check_real(name: str, value: object, *, positive: bool) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {value!r} ({type(value).__name__})")
    x = float(value)
    ok = math.isfinite(x) and (x > 0.0 if positive else x >= 0.0)
    if not ok:
        rule = "> 0" if positive else ">= 0"
        raise ValueError(f"{name} = {x!r} is not allowed: it must be finite and {rule}")
    return x


@dataclasses.dataclass(frozen=True)
class FEOptions:
    """Section and body data the analytic model does not have, chosen so that they do not matter.

    Every default makes the FE model a discretization of the analytic model's physics
    (Euler-Bernoulli bending, link-2 torsion, no link-3 torsion) and nothing else; ``None``
    means "derived from the arm's parameters" as described.

    Parameters
    ----------
    youngs_modulus : float, optional
        E [Pa] of the (steel) rods; sizes the solid round sections from EI2, EI3.
    poisson_ratio : float, optional
        nu of the rods, for link 3's torsional rigidity; 0 <= nu < 0.5.
    r2, r3 : float, optional
        Section radii [m]; default ``(4 EI / (pi E))**0.25`` (3.5 mm and 2.5 mm for the paper).
        Used for EA and for drawing only.
    EA2, EA3 : float, optional
        Axial stiffness [N]; default ``E pi r**2`` (physical; in-plane, no effect on the
        horizontal modes).
    GA2, GA3 : float, optional
        Shear stiffness [N]; default ``1e8`` N, about 36 times a steel rod's kappa G A, so that
        the Timoshenko (shear) lowering of the first four frequencies is below 5e-6 while the
        round-off this penalty brings into the linearization (which grows like GA / h) stays
        near 1e-6 at 64 elements per link; a steel rod's own GA would lower f4 by ~1e-4 (see
        the README).
    GJ3 : float, optional
        Link-3 torsional rigidity [N m^2]; default ``EI3 / (1 + nu)`` (steel rod). With no polar
        inertia along link 3 or at the tip about link 3's axis, link 3 carries no torque
        whatever GJ3 is: the analytic model's "link-3 torsion neglected".
    polar_inertia3 : float, optional
        Polar mass moment per length of link 3 [kg m]; default 0 (as the analytic model).
    rotary_inertia2, rotary_inertia3 : float, optional
        Bending rotary inertia of the sections per length [kg m]; default 0: the analytic model
        is Euler-Bernoulli (a steel rod's ``rho r**2 / 4`` would lower f4 by ~2e-5).
    tip_axial_inertia : float, optional
        Tip body's inertia about link 3's axis [kg m^2]; default 0 (link-3 torsion neglected).
    elbow_inplane_inertia, tip_inplane_inertia : float, optional
        Inertia of the elbow and tip bodies about the horizontal axis normal to the arm's plane
        (in-plane rotation) [kg m^2]; default Ic and Itip. In-plane motion is decoupled from
        the horizontal modes, so their value does not matter.
    torsion_off_factor : float, optional
        ``torsion=False`` multiplies GJ2 by this (>= 1); default 1e6 (T2 -> 0, as the paper's
        Table 3 model; the remaining twist lowers the frequencies by < 1e-6).
    inplane_bending_factor : float, optional
        Multiplies the *in-plane* bending rigidity of both links (about the normal to the arm's
        plane; the section's EIz) against the out-of-plane EI2, EI3 of the analytic model (> 0);
        default 1 (the real, isotropic round section). In-plane motion is decoupled from the
        horizontal modes of the arm at rest, so it changes none of them; it matters only when
        the arm moves (a moving elbow sets off in-plane vibration that joint 1's rate couples
        into the horizontal plane): a large factor takes that vibration out.

    Raises
    ------
    ValueError
        For a value out of range, naming it.

    Examples
    --------
    >>> FEOptions().GA2
    100000000.0
    >>> FEOptions(GA2=-1.0)
    Traceback (most recent call last):
    ...
    ValueError: GA2 = -1.0 is not allowed: it must be finite and > 0
    """

    youngs_modulus: float = STEEL_YOUNGS_MODULUS
    poisson_ratio: float = STEEL_POISSON_RATIO
    r2: float | None = None
    r3: float | None = None
    EA2: float | None = None
    EA3: float | None = None
    GA2: float = 1.0e8
    GA3: float = 1.0e8
    GJ3: float | None = None
    polar_inertia3: float = 0.0
    rotary_inertia2: float = 0.0
    rotary_inertia3: float = 0.0
    tip_axial_inertia: float = 0.0
    elbow_inplane_inertia: float | None = None
    tip_inplane_inertia: float | None = None
    torsion_off_factor: float = 1.0e6
    inplane_bending_factor: float = 1.0

    def __post_init__(self) -> None:
        for name in ("youngs_modulus", "GA2", "GA3"):
            object.__setattr__(self, name, _check_real(name, getattr(self, name), positive=True))
        for name in ("r2", "r3", "EA2", "EA3", "GJ3"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, _check_real(name, getattr(self, name), positive=True))
        for name in ("polar_inertia3", "rotary_inertia2", "rotary_inertia3", "tip_axial_inertia"):
            object.__setattr__(self, name, _check_real(name, getattr(self, name), positive=False))
        for name in ("elbow_inplane_inertia", "tip_inplane_inertia"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, _check_real(name, getattr(self, name), positive=False))
        nu = _check_real("poisson_ratio", self.poisson_ratio, positive=False)
        if not nu < 0.5:
            raise ValueError(f"poisson_ratio = {nu!r} is out of range: it must lie in [0, 0.5)")
        object.__setattr__(self, "poisson_ratio", nu)
        f = _check_real("torsion_off_factor", self.torsion_off_factor, positive=True)
        if f < 1.0:
            raise ValueError(f"torsion_off_factor = {f!r} is out of range: it must be finite and >= 1")
        object.__setattr__(self, "torsion_off_factor", f)
        object.__setattr__(self, "inplane_bending_factor",
                           _check_real("inplane_bending_factor", self.inplane_bending_factor, positive=True))

    def radius(self, EI: float) -> float:
        """Radius [m] of the solid round section of rigidity ``EI`` [N m^2] and modulus E.

        >>> round(FEOptions().radius(24.4), 6)
        0.003488
        """
        return (4.0 * EI / (math.pi * self.youngs_modulus)) ** 0.25

    def resolved(self, params: ArmParameters) -> dict[str, float]:
        """Every section and body value for ``params`` [SI], the ``None`` defaults filled in.

        Returns
        -------
        dict
            Keys ``r2, r3, EA2, EA3, GA2, GA3, GJ3, polar_inertia3, rotary_inertia2,
            rotary_inertia3, tip_axial_inertia, elbow_inplane_inertia, tip_inplane_inertia,
            torsion_off_factor, inplane_bending_factor``.

        Examples
        --------
        >>> v = FEOptions().resolved(ArmParameters.preset("paper"))
        >>> round(v["GJ3"], 4)   # EI3 / 1.3
        4.8846
        """
        r2 = self.r2 if self.r2 is not None else self.radius(params.EI2)
        r3 = self.r3 if self.r3 is not None else self.radius(params.EI3)
        E = self.youngs_modulus
        return {
            "r2": r2,
            "r3": r3,
            "EA2": self.EA2 if self.EA2 is not None else E * math.pi * r2**2,
            "EA3": self.EA3 if self.EA3 is not None else E * math.pi * r3**2,
            "GA2": self.GA2,
            "GA3": self.GA3,
            "GJ3": self.GJ3 if self.GJ3 is not None else params.EI3 / (1.0 + self.poisson_ratio),
            "polar_inertia3": self.polar_inertia3,
            "rotary_inertia2": self.rotary_inertia2,
            "rotary_inertia3": self.rotary_inertia3,
            "tip_axial_inertia": self.tip_axial_inertia,
            "elbow_inplane_inertia": (self.elbow_inplane_inertia if self.elbow_inplane_inertia is not None
                                      else params.Ic),
            "tip_inplane_inertia": (self.tip_inplane_inertia if self.tip_inplane_inertia is not None
                                    else params.Itip),
            "torsion_off_factor": self.torsion_off_factor,
            "inplane_bending_factor": self.inplane_bending_factor,
        }


def _rot_z(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


class ArmFEModel:
    """An assembled exudyn model of the arm and the maps between its coordinates and the paper's fields.

    Built by :func:`build_arm_model`. Exudyn frame: joint 1's axis is global Y (up), the arm
    lies in the X-Y plane, the horizontal direction is Z. The map to the base frame of
    :mod:`modal.geometry` is ``x -> X, z -> Y, y -> -Z``, so the horizontal deflection of the
    paper is ``y = -uZ``, and in-plane angles from X are ``alpha2 = pi/2 - theta2`` (link 2)
    and ``alpha3 = pi/2 - theta2 + theta3`` (link 3).

    Attributes
    ----------
    system_container, mbs : exudyn objects
        The system (assembled, no gravity).
    params : ArmParameters
    theta2, theta3 : float
        Configuration [rad].
    joint : Clamped or PinnedSpring
    torsion : bool
    elements_per_link : int
    section : dict
        The resolved :meth:`FEOptions.resolved` values used.
    x2, x3 : numpy.ndarray
        Node positions along links 2 and 3 from each link's root [m].
    nodes2, nodes3 : list of int
        Exudyn node numbers of links 2 and 3 (``nodes3[0]`` is link 3's own elbow node).
    e2, e3, n2, n3 : numpy.ndarray, shape (3,)
        Link axes and in-plane normals (bending rotation axes) in the exudyn frame.
    tip_marker, root_marker : int
        Rigid node markers at the tip and at link 2's root (loads).
    elbow_joint : int
        Object number of the elbow kink's ``ObjectJointGeneric`` (prescribed with ``elbow_offset``).
    """

    def __init__(self, system_container, mbs, **attributes):
        self.system_container = system_container
        self.mbs = mbs
        for k, v in attributes.items():
            setattr(self, k, v)

    # --- coordinate maps -----------------------------------------------------------------
    def node_coordinates(self, node: int) -> np.ndarray:
        """Global ODE2 indices of a node's six coordinates ``[uX, uY, uZ, rotX, rotY, rotZ]``."""
        i0 = self.mbs.GetNodeODE2Index(node)
        return np.arange(i0, i0 + 6)

    @property
    def n_coordinates(self) -> int:
        """Number of ODE2 coordinates of the whole model."""
        return int(self.mbs.systemData.ODE2Size())

    @property
    def out_of_plane_indices(self) -> np.ndarray:
        """Sorted global indices of all out-of-plane coordinates (uZ, rotX, rotY of every node)."""
        idx = [self.node_coordinates(n)[list(_OOP)] for n in list(self.nodes2) + list(self.nodes3)]
        return np.sort(np.concatenate(idx))

    def fields(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """The paper's fields at the nodes from full ODE2 coordinate vectors.

        Parameters
        ----------
        q : array_like, shape (n_coordinates,) or (n, n_coordinates)
            Small displacements from the reference configuration.

        Returns
        -------
        dict
            ``y2, slope2, T2`` (n, len(x2)); ``y3, slope3, T3`` (n, len(x3)); ``theta1`` (n,).
            ``y`` = -uZ [m], ``slope`` = rotation about the link's in-plane normal (y'),
            ``T`` = rotation about the link's axis [rad], ``theta1`` = root rotation about the
            vertical.
        """
        q = np.atleast_2d(np.asarray(q, dtype=float))
        out = {}
        for name, nodes, e, n in (("2", self.nodes2, self.e2, self.n2), ("3", self.nodes3, self.e3, self.n3)):
            idx = np.array([self.node_coordinates(k) for k in nodes])  # (nn, 6)
            u = q[:, idx]  # (n, nn, 6)
            rot = u[:, :, 3:6]
            out["y" + name] = -u[:, :, 2]
            out["slope" + name] = rot @ n
            out["T" + name] = rot @ e
        root = self.node_coordinates(self.nodes2[0])
        out["theta1"] = q[:, root[4]] if isinstance(self.joint, PinnedSpring) else np.zeros(q.shape[0])
        return out


def build_arm_model(
    params: ArmParameters,
    *,
    theta2: float,
    theta3: float,
    joint,
    torsion: bool = True,
    elements_per_link: int = 32,
    options: FEOptions | None = None,
    elbow_offset=None,
) -> ArmFEModel:
    """Build and assemble the exudyn model of the arm in one configuration.

    Links 2 and 3 are chains of ``ObjectBeamGeometricallyExact`` elements (3-D, shear-deformable,
    bending about both axes, torsion) on ``NodeRigidBodyRxyz`` nodes. The elbow is a rigid
    ``ObjectRigidBody`` (Mc; Jc(theta3) about link 2's axis, Ic about link 2's in-plane normal)
    on link 2's end node, tied rigidly to link 3's first node by an ``ObjectJointGeneric`` (the
    kink). The tip is a rigid body (Mtip; Itip about link 3's in-plane normal). Joint 1 is a
    full ``ObjectJointGeneric`` clamp, or a generic joint leaving the rotation about the vertical
    free, with the servo spring K1 (``ObjectConnectorCoordinateSpringDamper``) and a rigid body
    of inertia J1 on link 2's root node.

    Parameters
    ----------
    params : ArmParameters
    theta2 : float
        Shoulder angle from the vertical [rad], in [0, pi].
    theta3 : float
        Relative elbow angle [rad], in [-pi, pi].
    joint : Clamped or PinnedSpring
        ``PinnedSpring.root_twist`` is ignored: the 3-D model has the complete root kinematics.
    torsion : bool, optional
        ``False`` stiffens link-2 torsion by ``options.torsion_off_factor``.
    elements_per_link : int, optional
        Elements on each link, 2..512.
    options : FEOptions, optional
        Section and body data not in the analytic model (defaults: :class:`FEOptions`).
    elbow_offset : callable, optional
        ``f(t) -> theta3(t) - theta3`` [rad]: a prescribed elbow motion. The kink joint then
        turns link 3's first node against link 2's end node by ``f(t)`` about the normal to the
        arm's plane (the offset user function of the same ``ObjectJointGeneric``, all six axes
        still constrained; ``f(0)`` should be 0, the built configuration). The elbow body stays
        on link 2 with the inertia ``Jc(theta3)`` of the built configuration. Default ``None``:
        the rigid kink.

    Returns
    -------
    ArmFEModel

    Raises
    ------
    ValueError, TypeError
        For a bad argument, naming it, its value and the accepted range.

    Examples
    --------
    >>> import math
    >>> from modal import ArmParameters, Clamped
    >>> m = build_arm_model(ArmParameters.preset(), theta2=math.pi / 2, theta3=0.0, joint=Clamped(),
    ...                     elements_per_link=4)
    >>> m.n_coordinates, m.x2.size
    (60, 5)
    """
    if not isinstance(params, ArmParameters):
        raise TypeError(f"params must be an ArmParameters, got {type(params).__name__}")
    if not isinstance(joint, (Clamped, PinnedSpring)):
        raise TypeError(f"joint must be Clamped() or PinnedSpring(...), got {joint!r}")
    if not isinstance(torsion, bool):
        raise TypeError(f"torsion must be True or False, got {torsion!r} ({type(torsion).__name__})")
    for name, v, lo, hi in (("theta2", theta2, 0.0, math.pi), ("theta3", theta3, -math.pi, math.pi)):
        if isinstance(v, bool) or not isinstance(v, numbers.Real):
            raise TypeError(f"{name} must be a real number, got {v!r} ({type(v).__name__})")
        if not (math.isfinite(v) and lo <= v <= hi):
            raise ValueError(f"{name} = {v!r} rad is out of range: it must lie in [{lo:.6g}, {hi:.6g}] rad")
    if isinstance(elements_per_link, bool) or not isinstance(elements_per_link, numbers.Integral):
        raise TypeError(f"elements_per_link must be an integer, got {elements_per_link!r}")
    if not MIN_ELEMENTS_PER_LINK <= elements_per_link <= MAX_ELEMENTS_PER_LINK:
        raise ValueError(f"elements_per_link = {elements_per_link!r} is out of range: it must be an integer in "
                         f"[{MIN_ELEMENTS_PER_LINK}, {MAX_ELEMENTS_PER_LINK}]")
    opts = FEOptions() if options is None else options
    if not isinstance(opts, FEOptions):
        raise TypeError(f"options must be an FEOptions, got {type(opts).__name__}")
    if elbow_offset is not None and not callable(elbow_offset):
        raise TypeError(f"elbow_offset must be a callable f(t) -> angle [rad] or None, got {elbow_offset!r}")
    sec = opts.resolved(params)
    theta2, theta3 = float(theta2), float(theta3)
    n = int(elements_per_link)
    p = params

    alpha2 = 0.5 * math.pi - theta2
    alpha3 = 0.5 * math.pi - theta2 + theta3
    e2 = np.array([math.cos(alpha2), math.sin(alpha2), 0.0])
    e3 = np.array([math.cos(alpha3), math.sin(alpha3), 0.0])
    n2 = np.array([-math.sin(alpha2), math.cos(alpha2), 0.0])  # e2 x y_hat, y_hat = -Z
    n3 = np.array([-math.sin(alpha3), math.cos(alpha3), 0.0])

    SC = exu.SystemContainer()
    mbs = SC.AddSystem()

    GJ2 = p.GJ2 * (1.0 if torsion else sec["torsion_off_factor"])

    def section(EA, GA, GJ, EI, rho, polar, rotary):
        s = exu.BeamSection()
        # local y = the link's in-plane normal (out-of-plane bending), local z = the plane's normal
        s.stiffnessMatrix = np.diag([EA, GA, GA, GJ, EI, EI * sec["inplane_bending_factor"]])
        s.inertia = np.diag([polar, rotary, rotary])
        s.massPerLength = rho
        return s

    sec2 = section(sec["EA2"], sec["GA2"], GJ2, p.EI2, p.rho2, p.b2, sec["rotary_inertia2"])
    sec3 = section(sec["EA3"], sec["GA3"], sec["GJ3"], p.EI3, p.rho3, sec["polar_inertia3"], sec["rotary_inertia3"])

    x2 = np.linspace(0.0, p.L2, n + 1)
    x3 = np.linspace(0.0, p.L3, n + 1)
    elbow = p.L2 * e2
    nodes2 = [mbs.AddNode(eu.NodeRigidBodyRxyz(referenceCoordinates=list(x * e2) + [0.0, 0.0, alpha2])) for x in x2]
    nodes3 = [mbs.AddNode(eu.NodeRigidBodyRxyz(referenceCoordinates=list(elbow + x * e3) + [0.0, 0.0, alpha3]))
              for x in x3]
    h2, h3 = p.L2 / n, p.L3 / n
    for nodes, h, s in ((nodes2, h2, sec2), (nodes3, h3, sec3)):
        for a, b in zip(nodes[:-1], nodes[1:]):
            mbs.AddObject(eu.ObjectBeamGeometricallyExact(nodeNumbers=[a, b], length=h, sectionData=s))

    def inertia6(diag_local):
        # rigid-body inertia [Jxx, Jyy, Jzz, Jyz, Jxz, Jxy] in the node (body) frame, x along the link
        return [float(diag_local[0]), float(diag_local[1]), float(diag_local[2]), 0.0, 0.0, 0.0]

    # elbow body on link 2's end node: Jc about e2 (local x), Ic about n2 (local y)
    mbs.AddObject(eu.ObjectRigidBody(mass=p.Mc, nodeNumber=nodes2[-1],
                                     inertia=inertia6([p.Jc(theta3), p.Ic, sec["elbow_inplane_inertia"]])))
    # tip body on link 3's end node: Itip about n3 (local y)
    mbs.AddObject(eu.ObjectRigidBody(mass=p.Mtip, nodeNumber=nodes3[-1],
                                     inertia=inertia6([sec["tip_axial_inertia"], p.Itip, sec["tip_inplane_inertia"]])))

    ground = mbs.AddObject(eu.ObjectGround(referencePosition=[0.0, 0.0, 0.0]))
    m_ground = mbs.AddMarker(eu.MarkerBodyRigid(bodyNumber=ground, localPosition=[0.0, 0.0, 0.0]))

    def node_marker(node, alpha):
        # joint frame = global frame in the reference configuration
        return mbs.AddMarker(eu.MarkerNodeRigid(nodeNumber=node,
                                                localHT=exu.HT(rotation=_rot_z(-alpha), translation=[0.0, 0.0, 0.0])))

    # the elbow kink: link 2's end node and link 3's first node tied rigidly (or turned against
    # each other by the prescribed offset about the joint frame's Z: the normal to the arm's plane)
    kink = {}
    if elbow_offset is not None:
        kink["offsetUserFunction"] = lambda mbs_, t, item, par: [0.0, 0.0, 0.0, 0.0, 0.0, float(elbow_offset(t))]
    elbow_joint = mbs.AddObject(eu.ObjectJointGeneric(
        markerNumbers=[node_marker(nodes2[-1], alpha2), node_marker(nodes3[0], alpha3)],
        constrainedAxes=[1, 1, 1, 1, 1, 1], **kink))
    root_marker = node_marker(nodes2[0], alpha2)
    if isinstance(joint, Clamped):
        mbs.AddObject(eu.ObjectJointGeneric(markerNumbers=[m_ground, root_marker], constrainedAxes=[1, 1, 1, 1, 1, 1]))
    else:
        # revolute about global Y (the vertical); joint-1 inertia J1 (isotropic: only the
        # vertical component can move) and the servo spring on the root's rotation about Y
        mbs.AddObject(eu.ObjectJointGeneric(markerNumbers=[m_ground, root_marker], constrainedAxes=[1, 1, 1, 1, 0, 1]))
        if p.J1 > 0.0:
            mbs.AddObject(eu.ObjectRigidBody(mass=0.0, nodeNumber=nodes2[0], inertia=[p.J1, p.J1, p.J1, 0.0, 0.0, 0.0]))
        m_ry = mbs.AddMarker(eu.MarkerNodeCoordinate(nodeNumber=nodes2[0], coordinate=4))
        nG = mbs.AddNode(eu.NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
        m_g0 = mbs.AddMarker(eu.MarkerNodeCoordinate(nodeNumber=nG, coordinate=0))
        mbs.AddObject(eu.ObjectConnectorCoordinateSpringDamper(markerNumbers=[m_g0, m_ry], stiffness=joint.K1,
                                                                damping=0.0))
    tip_marker = mbs.AddMarker(eu.MarkerNodeRigid(nodeNumber=nodes3[-1]))
    load_root_marker = mbs.AddMarker(eu.MarkerNodeRigid(nodeNumber=nodes2[0]))
    mbs.Assemble()
    return ArmFEModel(
        SC, mbs, params=p, theta2=theta2, theta3=theta3, joint=joint, torsion=torsion, elements_per_link=n,
        section=sec, x2=x2, x3=x3, nodes2=nodes2, nodes3=nodes3, e2=e2, e3=e3, n2=n2, n3=n3,
        alpha2=alpha2, alpha3=alpha3, tip_marker=tip_marker, root_marker=load_root_marker, elbow_joint=elbow_joint,
    )
