"""Loads on the horizontal subsystem: joint torque, tip and elbow loads, distributed loads, and the
loads of the arm's rigid-body motion (joint-1 acceleration, Coriolis); their exact solutions.

A :class:`Load` is any combination of distributed forces (linear along each link), a uniform
distributed torque on link 2, point loads on the elbow and tip bodies and the joint-1 torque.
Its generalized force on a set of fields is its virtual work (:func:`generalized_force`), and
:func:`forced_fields` solves the boundary-value problem under it exactly (homogeneous link
solutions plus polynomial particular solutions), at omega = 0 (statics) or any forcing frequency.

The rigid-body motion of the arm enters as loads (``docs/model.md``, "Joint motion as forcing"):

- joint 1 turning with angular acceleration ``alpha1`` about the vertical axis: the inertial load
  ``-alpha1 M r`` of the rigid-rotation field ``r`` (:func:`rigid_rotation_field`,
  :func:`rigid_rotation_load`), on coordinates relative to the rigidly turning arm;
- theta2 or theta3 moving while joint 1 turns at ``omega1``: the Coriolis load
  ``-2 omega1 dX/dt`` per unit mass (X the horizontal distance from the axis) and the bodies'
  gyroscopic couples (:func:`coriolis_loads`).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ._validation import check_finite
from .frequency import FrequencyEquation
from .joints import Clamped, Joint, PinnedSpring
from .modes import FieldSet, gauss_legendre
from .parameters import ArmParameters

__all__ = [
    "Load",
    "RigidField",
    "rigid_rotation_field",
    "rigid_rotation_load",
    "rigid_inertia",
    "coriolis_loads",
    "generalized_force",
    "forced_fields",
    "LoadedFieldSet",
    "cycloidal_slew",
    "poly_end_values",
]

_POINT_FIELDS = ("elbow_force", "elbow_moment", "elbow_torque", "tip_force", "tip_moment", "tau1")


@dataclasses.dataclass(frozen=True)
class Load:
    """A load on the horizontal subsystem (all along or about the positive deflections).

    Parameters
    ----------
    q2 : tuple of float, optional
        Distributed force on link 2 along +y, ``q2(x2) = q2[0] + q2[1] x2`` [N/m, N/m^2].
    q3 : tuple of float, optional
        Distributed force on link 3 along +y, ``q3(x3) = q3[0] + q3[1] x3`` [N/m, N/m^2].
    m2 : float, optional
        Uniform distributed torque on link 2 about its axis, in the sense of T2 [N m/m].
    elbow_force : float, optional
        Force on the elbow body along +y [N].
    elbow_moment : float, optional
        Couple on the elbow body about link 2's in-plane normal, in the sense of y2'(L2) [N m].
    elbow_torque : float, optional
        Couple on the elbow body about link 2's axis, in the sense of T2(L2) [N m].
    tip_force : float, optional
        Force on the tip body along +y [N].
    tip_moment : float, optional
        Couple on the tip body in the sense of y3'(L3) [N m].
    tau1 : float, optional
        Torque on joint 1 about the vertical axis, in the sense of theta1 [N m]; acts only with
        the pinned-spring joint (the clamp absorbs it).

    Examples
    --------
    >>> (Load(tip_force=1.0) + Load(tau1=2.0)).scaled(0.5)
    Load(q2=(0.0, 0.0), q3=(0.0, 0.0), m2=0.0, elbow_force=0.0, elbow_moment=0.0, elbow_torque=0.0, tip_force=0.5, tip_moment=0.0, tau1=1.0)
    """

    q2: tuple[float, float] = (0.0, 0.0)
    q3: tuple[float, float] = (0.0, 0.0)
    m2: float = 0.0
    elbow_force: float = 0.0
    elbow_moment: float = 0.0
    elbow_torque: float = 0.0
    tip_force: float = 0.0
    tip_moment: float = 0.0
    tau1: float = 0.0

    def __post_init__(self) -> None:
        for name in ("q2", "q3"):
            v = getattr(self, name)
            if not isinstance(v, (tuple, list)) or len(v) != 2:
                raise ValueError(f"{name} = {v!r} is not allowed: it must be a pair (value at the root [N/m], "
                                 "slope [N/m^2])")
            for k, c in enumerate(v):
                check_finite(f"{name}[{k}]", c)
            object.__setattr__(self, name, (float(v[0]), float(v[1])))
        for name in ("m2",) + _POINT_FIELDS:
            check_finite(name, getattr(self, name))
            object.__setattr__(self, name, float(getattr(self, name)))

    def scaled(self, factor: float) -> "Load":
        """This load times ``factor``."""
        f = float(factor)
        return Load(q2=(f * self.q2[0], f * self.q2[1]), q3=(f * self.q3[0], f * self.q3[1]), m2=f * self.m2,
                    **{k: f * getattr(self, k) for k in _POINT_FIELDS})

    def __add__(self, other: "Load") -> "Load":
        if not isinstance(other, Load):
            return NotImplemented
        return Load(q2=(self.q2[0] + other.q2[0], self.q2[1] + other.q2[1]),
                    q3=(self.q3[0] + other.q3[0], self.q3[1] + other.q3[1]), m2=self.m2 + other.m2,
                    **{k: getattr(self, k) + getattr(other, k) for k in _POINT_FIELDS})


@dataclasses.dataclass(frozen=True)
class RigidField:
    """The horizontal displacement field of a unit rigid rotation of joint 1 (per radian).

    ``y2(x2) = slope2 x2``, ``T2 = twist2`` (uniform), ``y3(x3) = y3_root + slope3 x3``,
    joint angle 1. For the clamped joint and for the complete joint kinematics
    (``root_twist=True``) it is the exact rotation about the vertical axis: ``slope2 =
    sin(theta2)``, ``twist2 = cos(theta2)``, ``slope3 = sin(theta2 - theta3)``. The paper's
    pinned joint (T2(0) = 0) turns the arm about link 2's in-plane normal instead (``twist2 = 0``,
    ``slope3 = cos(theta3) sin(theta2)``): its own zero-strain field, equal to the exact rotation at
    theta2 = 90 deg.

    Examples
    --------
    >>> from modal import ArmParameters, Clamped
    >>> r = rigid_rotation_field(ArmParameters.preset(), theta2=math.pi / 2, theta3=0.0, joint=Clamped())
    >>> round(r.slope2, 12), round(r.twist2, 12), round(r.tip, 12)
    (1.0, 0.0, 1.04)
    """

    slope2: float
    twist2: float
    y3_root: float
    slope3: float
    L3: float

    @property
    def tip(self) -> float:
        """Tip displacement per radian [m]: the tip's horizontal distance from the axis."""
        return self.y3_root + self.slope3 * self.L3


def rigid_rotation_field(params: ArmParameters, *, theta2: float, theta3: float, joint: Joint) -> RigidField:
    """The displacement of a unit joint-1 rotation in the model's coordinates (see :class:`RigidField`).

    Examples
    --------
    >>> from modal import ArmParameters, PinnedSpring
    >>> r = rigid_rotation_field(ArmParameters.preset(), theta2=math.pi / 3, theta3=0.5,
    ...                          joint=PinnedSpring(K1=1.0, root_twist=True))
    >>> bool(abs(r.slope3 - math.sin(math.pi / 3 - 0.5)) < 1e-15)
    True
    """
    s2, c2 = math.sin(theta2), math.cos(theta2)
    exact = isinstance(joint, Clamped) or (isinstance(joint, PinnedSpring) and joint.root_twist)
    t0 = c2 if exact else 0.0
    slope3 = math.cos(theta3) * s2 - math.sin(theta3) * t0
    return RigidField(slope2=s2, twist2=t0, y3_root=params.L2 * s2, slope3=slope3, L3=params.L3)


def rigid_rotation_load(params: ArmParameters, *, theta2: float, theta3: float, joint: Joint) -> Load:
    """Inertial load ``-M r`` of a unit joint-1 angular acceleration [per rad/s^2].

    Every mass element is accelerated along +y by its horizontal distance from the axis, every
    body turned about the vertical axis (components on its slope and twist axes); with the
    pinned joint the joint's own inertia J1 is accelerated too. Multiplied by ``alpha1`` it is
    the load on the coordinates relative to the rigidly turning arm.

    Examples
    --------
    >>> from modal import ArmParameters, Clamped
    >>> ld = rigid_rotation_load(ArmParameters.preset(), theta2=math.pi / 2, theta3=0.0, joint=Clamped())
    >>> ld.q2, ld.tau1
    ((-0.0, -0.44), 0.0)
    """
    p = params
    r = rigid_rotation_field(p, theta2=theta2, theta3=theta3, joint=joint)
    pinned = isinstance(joint, PinnedSpring)
    return Load(q2=(-0.0, -p.rho2 * r.slope2), q3=(-p.rho3 * r.y3_root, -p.rho3 * r.slope3), m2=-p.b2 * r.twist2,
                elbow_force=-p.Mc * r.y3_root, elbow_moment=-p.Ic * r.slope2, elbow_torque=-p.Jc(theta3) * r.twist2,
                tip_force=-p.Mtip * r.tip, tip_moment=-p.Itip * r.slope3, tau1=-p.J1 if pinned else 0.0)


def rigid_inertia(params: ArmParameters, *, theta2: float, theta3: float, joint: Joint) -> float:
    """The arm's rigid inertia about the joint-1 axis, ``r^T M r`` [kg m^2] (J1 included when pinned).

    Examples
    --------
    >>> from modal import ArmParameters, Clamped, PinnedSpring
    >>> p = ArmParameters.preset("paper")
    >>> round(rigid_inertia(p, theta2=math.pi / 2, theta3=math.radians(30), joint=Clamped()), 7)
    0.7721798
    >>> round(rigid_inertia(p, theta2=math.pi / 2, theta3=math.radians(30), joint=PinnedSpring(K1=1.0)), 7)
    0.8254435
    """
    p = params
    r = rigid_rotation_field(p, theta2=theta2, theta3=theta3, joint=joint)
    a, b, L3 = r.y3_root, r.slope3, p.L3
    J = (p.rho2 * r.slope2**2 * p.L2**3 / 3.0 + p.rho3 * (a * a * L3 + a * b * L3**2 + b * b * L3**3 / 3.0)
         + p.b2 * p.L2 * r.twist2**2 + p.Mc * a * a + p.Ic * r.slope2**2 + p.Jc(theta3) * r.twist2**2
         + p.Mtip * r.tip**2 + p.Itip * b * b)
    return J + (p.J1 if isinstance(joint, PinnedSpring) else 0.0)


def coriolis_loads(params: ArmParameters, *, theta2: float, theta3: float) -> tuple[Load, Load]:
    """Coriolis loads per unit ``omega1 * d(theta2)/dt`` and per unit ``omega1 * d(theta3)/dt`` [N s^2, ...].

    In the frame turning with joint 1 at ``omega1``, a mass element whose horizontal distance X
    from the axis changes receives ``-2 omega1 dX/dt`` per unit mass along +y. The elbow and tip
    bodies swinging in the arm's plane at ``a'`` (the rate of their angle a from the vertical)
    receive the gyroscopic couples ``-omega1 a' cos(a) (I_m + I_n - I_e)`` about their slope axis
    and ``+omega1 a' sin(a) (I_e + I_n - I_m)`` about their link axis (I_e about the link axis,
    I_m about the in-plane normal, I_n about the horizontal normal). The horizontal model gives
    I_m = Ic (Itip) and I_e = Jc (0 for the tip); I_n, the in-plane inertia, is taken equal to
    I_m (it does not change the loads' moment about the axis, which is ``-dJ/d(theta)`` of the rigid
    inertia J whatever I_n). The centrifugal terms (``omega1^2``, second order) are not included.

    Examples
    --------
    >>> from modal import ArmParameters
    >>> c2, c3 = coriolis_loads(ArmParameters.preset(), theta2=math.pi / 2, theta3=math.pi / 2)   # link 3 up
    >>> round(c3.q3[1], 12), round(c3.tip_force, 12)   # 2 rho3 cos(a3), 2 Mtip L3 cos(a3), a3 = 0
    (0.32, 0.3016)
    """
    p = params
    s2, c2 = math.sin(theta2), math.cos(theta2)
    a3 = theta2 - theta3
    ca3 = math.cos(a3)
    Jc = p.Jc(theta3)
    # link 2's sections (I_e = b2 per length, no bending rotary inertia) swing with theta2: a twisting
    # couple b2 sin(theta2) and a bending couple b2 cos(theta2) per length; a uniform bending couple
    # does the virtual work of a force of the same size at the elbow (y2(0) = 0), which is how it enters
    per_theta2 = Load(q2=(0.0, -2.0 * p.rho2 * c2), q3=(-2.0 * p.rho3 * p.L2 * c2, -2.0 * p.rho3 * ca3),
                      m2=p.b2 * s2, elbow_force=-2.0 * p.Mc * p.L2 * c2 + p.b2 * c2,
                      elbow_moment=-(2.0 * p.Ic - Jc) * c2,
                      elbow_torque=Jc * s2, tip_force=-2.0 * p.Mtip * (p.L2 * c2 + p.L3 * ca3),
                      tip_moment=-2.0 * p.Itip * ca3)
    per_theta3 = Load(q3=(0.0, 2.0 * p.rho3 * ca3), tip_force=2.0 * p.Mtip * p.L3 * ca3, tip_moment=2.0 * p.Itip * ca3)
    return per_theta2, per_theta3


def generalized_force(fields: FieldSet, load: Load) -> np.ndarray:
    """Virtual work of ``load`` on each field: the modal force when ``fields`` are modes.

    ``int q2 y2 + int q3 y3 + int m2 T2 + F_e y2(L2) + M_e y2'(L2) + T_e T2(L2) + F_t y3(L3)
    + M_t y3'(L3) + tau1 theta1``, with Gauss-Legendre quadrature exact for the link solutions.

    Returns
    -------
    numpy.ndarray, shape (len(fields),)

    Examples
    --------
    >>> from modal import ArmParameters, Clamped, solve_modes
    >>> m = solve_modes(ArmParameters.preset(), theta2=math.pi / 2, theta3=0.3, joint=Clamped(), n_modes=2)
    >>> bool(np.allclose(generalized_force(m, Load(tip_force=1.0)), m.tip_deflection))
    True
    """
    p = fields.params
    nq = fields._n_quad()
    t, wq = gauss_legendre(nq)
    u = 0.5 * (t + 1.0)
    s = fields._samples(nq)  # the fields at the nodes and end points, as the inner products use them
    y2e, s2e, y3e, s3e, t2e, theta1 = s["points"]
    Q = (0.5 * p.L2) * (s["y2"] * (wq * (load.q2[0] + load.q2[1] * u * p.L2))).sum(axis=1)
    Q += (0.5 * p.L3) * (s["y3"] * (wq * (load.q3[0] + load.q3[1] * u * p.L3))).sum(axis=1)
    Q += load.elbow_force * y2e + load.elbow_moment * s2e + load.tip_force * y3e + load.tip_moment * s3e
    if fields.torsion:
        Q += (0.5 * p.L2 * load.m2) * (s["t2"] * wq).sum(axis=1) + load.elbow_torque * t2e
    if isinstance(fields.joint, PinnedSpring):
        Q += load.tau1 * theta1
    return Q


# --- exact solutions under a load ------------------------------------------------------------
def _particular(eq: FrequencyEquation, omega: float, load: Load) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Polynomial particular solutions (ascending coefficients) of y2, y3, T2 under the distributed loads.

    Statics: ``EI y'''' = a + b x`` gives ``(a x^4/24 + b x^5/120)/EI``, ``GJ T'' = -m`` gives
    ``-m x^2/(2 GJ)``. At omega > 0: ``EI y'''' - rho w^2 y = a + b x`` gives ``-(a + b x)/(rho w^2)``
    and ``GJ T'' + b2 w^2 T = -m`` gives ``-m/(b2 w^2)``.
    """
    p = eq.params
    w2 = omega * omega

    def bending(q, EI, rho):
        if w2 == 0.0:
            return np.array([0.0, 0.0, 0.0, 0.0, q[0] / (24.0 * EI), q[1] / (120.0 * EI)])
        return np.array([-q[0] / (rho * w2), -q[1] / (rho * w2)])

    if not eq.torsion or load.m2 == 0.0:
        tors = np.zeros(1)
    elif w2 == 0.0 or p.b2 == 0.0:
        tors = np.array([0.0, 0.0, -load.m2 / (2.0 * p.GJ2)])
    else:
        tors = np.array([-load.m2 / (p.b2 * w2)])
    return bending(load.q2, p.EI2, p.rho2), bending(load.q3, p.EI3, p.rho3), tors


def poly_end_values(c: np.ndarray, L: float, n_deriv: int) -> np.ndarray:
    """Values and derivatives at x = 0 and x = L, shape (2 ends, n_deriv)."""
    P = np.polynomial.polynomial
    out = np.zeros((2, n_deriv))
    d = c
    for k in range(n_deriv):
        out[0, k] = P.polyval(0.0, d)
        out[1, k] = P.polyval(L, d)
        d = P.polyder(d) if d.size > 1 else np.zeros(1)
    return out


class LoadedFieldSet(FieldSet):
    """Exact forced fields: homogeneous link solutions plus polynomial particular solutions.

    Returned by :func:`forced_fields` (and by ``modal.response.static_deflection`` and
    ``harmonic_response``); evaluates like any :class:`~modal.modes.FieldSet`.
    """

    def __init__(self, equation, omega, coefficients, series2, series3, poly2, poly3, polyt):
        super().__init__(equation, omega, coefficients, series2, series3)
        self._poly = (np.asarray(poly2, dtype=float), np.asarray(poly3, dtype=float), np.asarray(polyt, dtype=float))

    def _add_poly(self, k: int, base: np.ndarray, x, derivative: int) -> np.ndarray:
        P = np.polynomial.polynomial
        x = np.atleast_1d(np.asarray(x, dtype=float))
        polys = self._poly[k]
        out = base.copy()
        for i in range(len(self)):
            c = polys[i]
            if np.any(c):
                out[i] += P.polyval(x, P.polyder(c, derivative) if derivative else c)
        return out

    def phi(self, x2, *, derivative: int = 0) -> np.ndarray:
        return self._add_poly(0, super().phi(x2, derivative=derivative), x2, derivative)

    def psi(self, x3, *, derivative: int = 0) -> np.ndarray:
        return self._add_poly(1, super().psi(x3, derivative=derivative), x3, derivative)

    def eta(self, x2, *, derivative: int = 0) -> np.ndarray:
        base = super().eta(x2, derivative=derivative)
        return self._add_poly(2, base, x2, derivative) if self.torsion else base

    def _samples(self, n_quad: int) -> dict:
        cache = self.__dict__.setdefault("_loaded_sample_cache", {})
        if n_quad in cache:
            return cache[n_quad]
        p = self.params
        t, _ = gauss_legendre(n_quad)
        u = 0.5 * (t + 1.0)
        x2, x3 = u * p.L2, u * p.L3
        s = {"y2": self.phi(x2), "y2xx": self.phi(x2, derivative=2), "y3": self.psi(x3),
             "y3xx": self.psi(x3, derivative=2), "t2": self.eta(x2), "t2x": self.eta(x2, derivative=1),
             "points": np.stack([self.phi([p.L2])[:, 0], self.phi([p.L2], derivative=1)[:, 0], self.psi([p.L3])[:, 0],
                                 self.psi([p.L3], derivative=1)[:, 0], self.eta([p.L2])[:, 0], self.theta1])}
        cache[n_quad] = s
        return s


def _point_rhs(eq: FrequencyEquation, load: Load) -> np.ndarray:
    """Right-hand side of the unequilibrated ``H v = rhs`` for the point loads (rows as in H's assembly)."""
    rhs = np.zeros(eq.size)
    if eq.pinned:
        rhs[eq.row_tau1] = -load.tau1
    e = 2 + (1 if eq.torsion else 0) + (1 if eq.pinned else 0)  # first elbow row: (16)
    rhs[e + 2] = load.elbow_moment  # (18'): EI2 y2''(L2) - w^2 Ic y2'(L2) - c EI3 y3''(0) = M_e
    rhs[e + 3] = -load.elbow_force  # (19): EI2 y2'''(L2) + w^2 Mc y2(L2) - EI3 y3'''(0) = -F_e
    if eq.torsion:
        rhs[e + 4] = load.elbow_torque  # (20'): GJ2 T2'(L2) - w^2 Jc T2(L2) + s EI3 y3''(0) = T_e
    rhs[eq.size - 2] = load.tip_moment  # EI3 y3''(L3) - w^2 Itip y3'(L3) = M_t
    rhs[eq.size - 1] = -load.tip_force  # EI3 y3'''(L3) + w^2 Mtip y3(L3) = -F_t
    return rhs


def forced_fields(eq: FrequencyEquation, omega: float, loads) -> LoadedFieldSet:
    """Exact solutions of the boundary-value problem under each load at one circular frequency.

    Parameters
    ----------
    eq : FrequencyEquation
        The configuration.
    omega : float
        Forcing circular frequency [rad/s]: 0 for statics (K1 > 0 with the pinned joint), else
        not a natural frequency.
    loads : sequence of Load
        One field is returned per load (amplitudes of ``load e^{i omega t}``, undamped).

    Returns
    -------
    LoadedFieldSet

    Raises
    ------
    ValueError
        If omega is (numerically) a natural frequency, where the response is unbounded.

    Examples
    --------
    >>> from modal import ArmParameters, Clamped
    >>> p = ArmParameters(L2=0.5, L3=0.5, rho2=1.0, rho3=1.0, EI2=2.0, EI3=2.0, GJ2=1.0, b2=1e-6, Mc=0.0,
    ...                   Ic=0.0, Jc0=0.0, Jc_sin2=0.0, Mtip=0.0, Itip=0.0, J1=0.0)
    >>> eq = FrequencyEquation(p, math.pi / 2, 0.0, Clamped(), torsion=False)
    >>> f = forced_fields(eq, 0.0, [Load(q2=(0.0, 1.0), q3=(0.5, 1.0))])   # the load x on 0..1 m
    >>> round(float(f.tip_deflection[0]), 12)   # 11 L^5 / (120 EI)
    0.045833333333
    """
    loads = list(loads)
    for ld in loads:
        if not isinstance(ld, Load):
            raise TypeError(f"loads must be Load objects, got {type(ld).__name__}")
    w = np.array([float(omega)])
    s2, s3 = eq.series_masks(w)
    H = eq.h_matrix(w, s2, s3, equilibrate=False)[0]
    p = eq.params
    ia0, ib0 = eq.ia.start, eq.ib.start
    ic0 = eq.ic.start if eq.torsion else None
    polys = [_particular(eq, float(omega), ld) for ld in loads]
    rhs = np.empty((eq.size, len(loads)))
    for k, (ld, (c2, c3, ct)) in enumerate(zip(loads, polys)):
        # the particular solution's contribution to every row: H assembled from its end values in
        # function slot 0 of each link (constant entries, which multiply theta1, switched off)
        B2 = np.zeros((1, 2, 4, 4)); B2[0, :, :, 0] = poly_end_values(c2, p.L2, 4)
        B3 = np.zeros((1, 2, 4, 4)); B3[0, :, :, 0] = poly_end_values(c3, p.L3, 4)
        Tb = None
        if eq.torsion:
            Tb = np.zeros((1, 2, 2, 2)); Tb[0, :, :, 0] = poly_end_values(ct, p.L2, 2)
        Hp = eq._assemble(B2, B3, Tb, w * w, np.zeros(1))[0]
        part = Hp[:, ia0] + Hp[:, ib0] + (Hp[:, ic0] if ic0 is not None else 0.0)
        rhs[:, k] = _point_rhs(eq, ld) - part
    scale = np.abs(H).max(axis=1)
    Hs, rs = H / scale[:, None], rhs / scale[:, None]
    if np.linalg.cond(Hs) > 1e13:
        raise ValueError(f"omega = {float(omega)!r} rad/s is (numerically) a natural frequency of this configuration: "
                         "the forced response is unbounded there")
    v = np.linalg.solve(Hs, rs)
    n = len(loads)

    def stack(k):  # the k-th particular polynomial of every load, zero-padded to one width
        out = np.zeros((n, max((pp[k].size for pp in polys), default=1)))
        for i, pp in enumerate(polys):
            out[i, :pp[k].size] = pp[k]
        return out

    return LoadedFieldSet(eq, np.repeat(w, n), v.T, np.repeat(s2, n), np.repeat(s3, n), stack(0), stack(1), stack(2))


def cycloidal_slew(t, *, amplitude: float, duration: float, start: float = 0.0):
    """A cycloidal joint slew: rest to rest, the acceleration starting and ending at zero.

    ``theta(t) = A (s - sin(2 pi s) / (2 pi))`` with ``s = (t - start)/duration`` in [0, 1], A before
    and after; its rate and acceleration are continuous, the acceleration
    ``2 pi A / T^2 sin(2 pi s)``.

    Parameters
    ----------
    t : array_like
        Times [s].
    amplitude : float
        Slew angle A [rad].
    duration : float
        Slew time T [s], > 0.
    start : float, optional
        Start time [s].

    Returns
    -------
    theta, omega, alpha : numpy.ndarray
        Angle [rad], rate [rad/s] and acceleration [rad/s^2] at ``t``.

    Examples
    --------
    >>> th, w, a = cycloidal_slew(np.array([0.0, 0.2, 0.4, 1.0]), amplitude=0.05, duration=0.4)
    >>> th.round(12).tolist(), round(float(w[1]), 12)   # peak rate 2 A / T at mid-slew
    ([0.0, 0.025, 0.05, 0.05], 0.25)
    """
    check_finite("amplitude", amplitude)
    if not (math.isfinite(duration) and duration > 0.0):
        raise ValueError(f"duration = {duration!r} s is not allowed: it must be finite and > 0")
    tt = np.asarray(t, dtype=float)
    s = np.clip((tt - start) / duration, 0.0, 1.0)
    inside = (tt > start) & (tt < start + duration)
    theta = amplitude * (s - np.sin(2 * math.pi * s) / (2 * math.pi))
    omega = np.where(inside, amplitude / duration * (1.0 - np.cos(2 * math.pi * s)), 0.0)
    alpha = np.where(inside, 2 * math.pi * amplitude / duration**2 * np.sin(2 * math.pi * s), 0.0)
    return theta, omega, alpha
