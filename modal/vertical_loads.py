"""Loads on the vertical (in-plane) subsystem: distributed, point, joint and inertial loads, their virtual work, and their exact solutions.

A :class:`VerticalLoad` is any combination of distributed normal and axial forces (linear along
each link), forces and couples on the elbow body, the joint-3 rotor, the shoulder hub and the tip
body, and the two joint torques. Its generalized force on a set of in-plane fields is its virtual
work (:func:`vertical_generalized_force`), and :func:`vertical_forced_fields` solves the in-plane
boundary-value problem under it exactly (homogeneous link solutions plus polynomial particular
solutions), at omega = 0 (statics) or at a forcing frequency (undamped amplitudes). On a
:class:`~modal.vertical.PreloadedVerticalFrequencyEquation` (gravity's axial preload, docs/model.md
10.9) the links are beam-columns ``EI w(4) - (N w')' - rho w^2 w = p`` and the distributed loads'
particular solutions are theirs (an entire power series at omega = 0, a closed form above), so the
static correction of the preloaded modes is exact too; gravity off is the unpreloaded code, unchanged.

The loads of the arm's rigid-body motion and of gravity (:func:`inplane_unit_loads`,
:func:`gravity_load`): the rigid in-plane acceleration of the arm with joint rates ``w2, w3`` and
joint accelerations ``a2, a3`` (all counter-clockwise about e_z) loads it with

    ``a2 rotation2 + a3 rotation3 + w2**2 centripetal2 + (2 w2 w3 + w3**2) centripetal3``,

gravity (theta2 from the upward vertical) with ``-g (cos(theta2) uniform_e2 + sin(theta2)
uniform_n2)``, and joint 1 turning at ``w1`` about the vertical through the shoulder with
``w1**2 (sin^2 centrifugal_ee - sin cos centrifugal_en + cos^2 centrifugal_nn)`` (of theta2).
docs/model.md section 10.8 derives them and their signs.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ._validation import check_finite
from .joints import PlanarJoint, SpringHinge
from .loads import poly_end_values
from .modes import gauss_legendre
from .parameters import ArmParameters
from .vertical import (PreloadedVerticalFrequencyEquation, VerticalFieldSet, VerticalFrequencyEquation, _column_scales,
                       _PreloadedFields, check_vertical_configuration)

__all__ = [
    "VerticalLoad",
    "VerticalLoadedFieldSet",
    "PreloadedVerticalLoadedFieldSet",
    "vertical_generalized_force",
    "vertical_forced_fields",
    "inplane_unit_loads",
    "gravity_load",
    "inplane_rigid_inertia",
    "UNIT_LOAD_NAMES",
]

#: Keys of :func:`inplane_unit_loads`, in order.
UNIT_LOAD_NAMES = ("rotation2", "rotation3", "centripetal2", "centripetal3", "uniform_e2", "uniform_n2",
                   "centrifugal_ee", "centrifugal_en", "centrifugal_nn")

_PAIRS = ("p2", "p3", "a2", "a3", "elbow_force", "tip_force")
_SCALARS = ("elbow_moment", "rotor3_moment", "hub2_moment", "tip_moment", "tau2", "tau3")
_PAIR_MEANING = {"p2": "(value at the root [N/m], slope [N/m^2])", "p3": "(value at the root [N/m], slope [N/m^2])",
                 "a2": "(value at the root [N/m], slope [N/m^2])", "a3": "(value at the root [N/m], slope [N/m^2])",
                 "elbow_force": "(F_e2, F_n2) [N]", "tip_force": "(F_axial, F_normal) [N]"}


@dataclasses.dataclass(frozen=True)
class VerticalLoad:
    """A load on the in-plane subsystem (each along or about the positive displacements).

    Parameters
    ----------
    p2, p3 : tuple of float, optional
        Distributed force on link i along +n_i, ``p_i(x_i) = p_i[0] + p_i[1] x_i`` [N/m, N/m^2].
    a2, a3 : tuple of float, optional
        Distributed axial force on link i along +e_i, ``a_i[0] + a_i[1] x_i`` [N/m, N/m^2].
    elbow_force : tuple of float, optional
        Force on the elbow body ``(F_e2, F_n2)`` in link 2's axes [N].
    elbow_moment : float, optional
        Couple on the elbow body, in the sense of w2'(L2) (counter-clockwise) [N m].
    rotor3_moment : float, optional
        Couple on link 3's root (the joint-3 rotor J3), in the sense of w3'(0) [N m]. With a
        locked elbow it acts, like ``elbow_moment``, on the elbow's common rotation.
    hub2_moment : float, optional
        Couple on the shoulder hub (J2), in the sense of w2'(0) [N m]; does work only with a spring
        shoulder (a clamp absorbs it).
    tip_force : tuple of float, optional
        Force on the tip body ``(F_axial, F_normal)`` along e3 and n3 [N].
    tip_moment : float, optional
        Couple on the tip body, in the sense of w3'(L3) [N m].
    tau2 : float, optional
        Joint-2 motor torque (ground on link 2), on w2'(0) [N m]; spring shoulder only.
    tau3 : float, optional
        Joint-3 motor torque (link 2 on link 3), on gamma = w3'(0) - w2'(L2) [N m]; spring elbow only.

    Raises
    ------
    ValueError
        For a non-finite value or a pair that is not a pair.

    Examples
    --------
    >>> (VerticalLoad(tip_force=(0.0, 1.0)) + VerticalLoad(tau2=2.0)).scaled(0.5).tip_force
    (0.0, 0.5)
    >>> VerticalLoad(p2=(1.0,))
    Traceback (most recent call last):
    ...
    ValueError: p2 = (1.0,) is not allowed: it must be a pair (value at the root [N/m], slope [N/m^2])
    """

    p2: tuple[float, float] = (0.0, 0.0)
    p3: tuple[float, float] = (0.0, 0.0)
    a2: tuple[float, float] = (0.0, 0.0)
    a3: tuple[float, float] = (0.0, 0.0)
    elbow_force: tuple[float, float] = (0.0, 0.0)
    elbow_moment: float = 0.0
    rotor3_moment: float = 0.0
    hub2_moment: float = 0.0
    tip_force: tuple[float, float] = (0.0, 0.0)
    tip_moment: float = 0.0
    tau2: float = 0.0
    tau3: float = 0.0

    def __post_init__(self) -> None:
        for name in _PAIRS:
            v = getattr(self, name)
            if not isinstance(v, (tuple, list, np.ndarray)) or len(v) != 2:
                raise ValueError(f"{name} = {v!r} is not allowed: it must be a pair {_PAIR_MEANING[name]}")
            for k, c in enumerate(v):
                check_finite(f"{name}[{k}]", c)
            object.__setattr__(self, name, (float(v[0]), float(v[1])))
        for name in _SCALARS:
            check_finite(name, getattr(self, name))
            object.__setattr__(self, name, float(getattr(self, name)))

    def scaled(self, factor: float) -> "VerticalLoad":
        """This load times ``factor``."""
        check_finite("factor", factor)
        f = float(factor)
        return VerticalLoad(**{k: (f * getattr(self, k)[0], f * getattr(self, k)[1]) for k in _PAIRS},
                            **{k: f * getattr(self, k) for k in _SCALARS})

    def __add__(self, other: "VerticalLoad") -> "VerticalLoad":
        if not isinstance(other, VerticalLoad):
            return NotImplemented
        return VerticalLoad(**{k: (getattr(self, k)[0] + getattr(other, k)[0], getattr(self, k)[1] + getattr(other, k)[1])
                               for k in _PAIRS},
                            **{k: getattr(self, k) + getattr(other, k) for k in _SCALARS})


def _check_fields(fields) -> None:
    if not isinstance(fields, VerticalFieldSet):
        raise TypeError(f"fields must be a VerticalFieldSet (in-plane fields), got {type(fields).__name__}")


def vertical_generalized_force(fields: VerticalFieldSet, load: VerticalLoad) -> np.ndarray:
    """Virtual work of ``load`` on each field: the modal force when ``fields`` are modes.

    ``int (p2 w2 + a2 u2) + int (p3 w3 + a3 u3) + F_e2 u2(L2) + F_n2 w2(L2) + M_e w2'(L2)
    + M_r3 w3'(0) + F_a u3(L3) + F_n w3(L3) + M_t w3'(L3)``, plus ``(tau2 + M_hub2) w2'(0)`` with a
    spring shoulder and ``tau3 (w3'(0) - w2'(L2))`` with a spring elbow; Gauss-Legendre quadrature
    exact for the link solutions (the fields' cached samples, as the inner products use them).

    Parameters
    ----------
    fields : VerticalFieldSet
        Modes, or any in-plane fields (a :class:`VerticalLoadedFieldSet` included).
    load : VerticalLoad

    Returns
    -------
    numpy.ndarray, shape (len(fields),)

    Raises
    ------
    TypeError
        If ``fields`` or ``load`` is of the wrong type.

    Examples
    --------
    >>> from modal import ArmParameters, Clamped, solve_vertical_modes
    >>> m = solve_vertical_modes(ArmParameters.preset(), theta3=0.4, shoulder=Clamped(), elbow=Clamped(), n_modes=2)
    >>> bool(np.allclose(vertical_generalized_force(m, VerticalLoad(tip_force=(0.0, 1.0))), m.tip_displacement[:, 1]))
    True
    """
    _check_fields(fields)
    if not isinstance(load, VerticalLoad):
        raise TypeError(f"load must be a VerticalLoad, got {type(load).__name__}")
    p, eq = fields.params, fields.equation
    nq = fields._n_quad()
    t, wq = gauss_legendre(nq)
    u = 0.5 * (t + 1.0)
    s = fields._samples(nq)
    w3L, u3L, w2L, u2L, w2xL, w3xL, w2x0, w3x0 = s["points"]

    def lin(c, x):
        return wq * (c[0] + c[1] * x)

    x2, x3 = u * p.L2, u * p.L3
    Q = (0.5 * p.L2) * (s["w2"] @ lin(load.p2, x2) + s["u2"] @ lin(load.a2, x2))
    Q += (0.5 * p.L3) * (s["w3"] @ lin(load.p3, x3) + s["u3"] @ lin(load.a3, x3))
    Q += load.elbow_force[0] * u2L + load.elbow_force[1] * w2L + load.elbow_moment * w2xL
    Q += load.rotor3_moment * w3x0
    Q += load.tip_force[0] * u3L + load.tip_force[1] * w3L + load.tip_moment * w3xL
    if eq.spring2:
        Q += (load.tau2 + load.hub2_moment) * w2x0
    if eq.spring3:
        Q += load.tau3 * (w3x0 - w2xL)
    return Q


# --- exact solutions under a load ------------------------------------------------------------
def _particular(eq: VerticalFrequencyEquation, w2: float, load: VerticalLoad) -> tuple[np.ndarray, ...]:
    """Polynomial particular solutions (ascending coefficients) of w2, w3, u2, u3 under the distributed loads.

    Statics: ``EI w'''' = a + b x`` gives ``(a x^4/24 + b x^5/120)/EI``, ``EA u'' = -(a + b x)`` gives
    ``-(a x^2/2 + b x^3/6)/EA``. At omega > 0: ``EI w'''' - rho w^2 w = a + b x`` and
    ``EA u'' + rho w^2 u = -(a + b x)`` both give ``-(a + b x)/(rho w^2)``.
    """
    p = eq.params

    def bending(q, EI, rho):
        if w2 == 0.0:
            return np.array([0.0, 0.0, 0.0, 0.0, q[0] / (24.0 * EI), q[1] / (120.0 * EI)])
        return np.array([-q[0] / (rho * w2), -q[1] / (rho * w2)])

    def axial(q, EA, rho):
        if w2 == 0.0:
            return np.array([0.0, 0.0, -q[0] / (2.0 * EA), -q[1] / (6.0 * EA)])
        return np.array([-q[0] / (rho * w2), -q[1] / (rho * w2)])

    if isinstance(eq, PreloadedVerticalFrequencyEquation):
        return (_beam_column_particular(eq.member2, w2, load.p2), _beam_column_particular(eq.member3, w2, load.p3),
                axial(load.a2, p.EA2, p.rho2), axial(load.a3, p.EA3, p.rho3))
    return (bending(load.p2, eq.EI2, p.rho2), bending(load.p3, eq.EI3, p.rho3),
            axial(load.a2, p.EA2, p.rho2), axial(load.a3, p.EA3, p.rho3))


#: Most terms of the beam-column particular series (z <= 1, |N| L^2 / EI <= 2: the terms fall like 2^k / k!^2).
_PARTICULAR_TERMS = 40


def _beam_column_particular(member, w2: float, q) -> np.ndarray:
    """A polynomial particular solution of ``EI w(4) - (N w')' - rho w^2 w = q[0] + q[1] x``, N = N0 + N1 x.

    At omega > 0 it is exact and closed: ``w = -(a + b x)/(rho w^2) + N1 b/(rho w^2)^2`` (w'' = 0, so
    ``(N w')' = N1 w'``). At omega = 0 it is the entire power series ``w = sum c_k x^k`` with
    ``c_0..c_3 = 0`` and ``EI (k+1)(k+2)(k+3)(k+4) c_(k+4) = f_k + N0 (k+1)(k+2) c_(k+2) + N1 (k+1)^2 c_(k+1)``
    (``f_0 = a, f_1 = b``), summed until its terms on the link are below round-off: exact, like the
    member's own series (docs/model.md 10.9); N = 0 gives the unpreloaded ``(a x^4/24 + b x^5/120)/EI``.
    """
    a, b = float(q[0]), float(q[1])
    if w2 != 0.0:
        rw = member.rho * w2
        return np.array([-a / rw + member.N1 * b / (rw * rw), -b / rw])
    if a == 0.0 and b == 0.0:
        return np.zeros(6)
    EI, N0, N1, L = member.EI, member.N0, member.N1, member.L
    c = np.zeros(_PARTICULAR_TERMS + 4)
    top = 0.0
    for k in range(_PARTICULAR_TERMS):
        rhs = (a if k == 0 else b if k == 1 else 0.0) + N0 * (k + 1) * (k + 2) * c[k + 2] + N1 * (k + 1) ** 2 * c[k + 1]
        c[k + 4] = rhs / (EI * (k + 1) * (k + 2) * (k + 3) * (k + 4))
        size = abs(c[k + 4]) * L ** (k + 4)
        top = max(top, size)
        if k >= 2 and size <= 1e-18 * top and abs(c[k + 3]) * L ** (k + 3) <= 1e-18 * top:
            return c[:k + 5]
    return c


def _point_rhs(eq: VerticalFrequencyEquation, load: VerticalLoad) -> np.ndarray:
    """Right-hand side of the unequilibrated ``H v = rhs`` for the point loads (docs/model.md 10.3 and 10.8)."""
    rhs = eq.load_vector(tau2=load.tau2, tau3=load.tau3, tip_force_axial=load.tip_force[0],
                         tip_force_normal=load.tip_force[1])
    if eq.spring2:
        rhs[eq.row_tau2] -= load.hub2_moment        # (V3): ... = -(tau2 + M_hub2)
    rhs[5] += load.elbow_force[0]                   # (V6): ... = F_e2
    rhs[6] += load.elbow_force[1]                   # (V7): ... = F_n2
    if eq.spring3:
        rhs[eq.row_tau3_body] += load.elbow_moment  # (V8'): ... = M_e - tau3
        rhs[eq.row_tau3_link] += load.rotor3_moment  # (V9'): ... = tau3 + M_r3
    else:
        rhs[8] += load.elbow_moment + load.rotor3_moment  # (V9): ... = M_e + M_r3
    rhs[10] += load.tip_moment                      # (V11): ... = M_t
    return rhs


class VerticalLoadedFieldSet(VerticalFieldSet):
    """Exact in-plane forced fields: homogeneous link solutions plus polynomial particular solutions.

    Returned by :func:`vertical_forced_fields`; evaluates like any
    :class:`~modal.vertical.VerticalFieldSet` (w2, w3, u2, u3 and their derivatives, the tip
    displacement, strains, torques, :meth:`outputs`, the inner products), the particular parts
    included everywhere.
    """

    def __init__(self, equation, omega, coefficients, series2, series3, polys):
        super().__init__(equation, omega, coefficients, series2, series3)
        # polys: (w2, w3, u2, u3) particular polynomials, each (n, degree + 1), ascending
        self._poly = tuple(np.atleast_2d(np.asarray(c, dtype=float)) for c in polys)

    def _add_poly(self, k: int, base: np.ndarray, x, derivative: int) -> np.ndarray:
        P = np.polynomial.polynomial
        x = np.atleast_1d(np.asarray(x, dtype=float))
        out = base.copy()
        for i, c in enumerate(self._poly[k]):
            if np.any(c):
                out[i] += P.polyval(x, P.polyder(c, derivative) if derivative else c)
        return out

    def _bending(self, link: int, x, derivative: int) -> np.ndarray:
        return self._add_poly(0 if link == 2 else 1, super()._bending(link, x, derivative), x, derivative)

    def _axial(self, link: int, x, derivative: int) -> np.ndarray:
        return self._add_poly(2 if link == 2 else 3, super()._axial(link, x, derivative), x, derivative)

    def _samples(self, n_quad: int) -> dict:
        cache = self.__dict__.setdefault("_loaded_sample_cache", {})
        if n_quad in cache:
            return cache[n_quad]
        p = self.params
        t, _ = gauss_legendre(n_quad)
        u = 0.5 * (t + 1.0)
        x2, x3 = u * p.L2, u * p.L3
        L2, L3 = [p.L2], [p.L3]
        s = {"w2": self.w2(x2), "w2x": self.w2(x2, derivative=1), "w2xx": self.w2(x2, derivative=2),
             "w3": self.w3(x3), "w3x": self.w3(x3, derivative=1), "w3xx": self.w3(x3, derivative=2),
             "u2": self.u2(x2), "u2x": self.u2(x2, derivative=1), "u3": self.u3(x3), "u3x": self.u3(x3, derivative=1),
             "points": np.stack([self.w3(L3)[:, 0], self.u3(L3)[:, 0], self.w2(L2)[:, 0], self.u2(L2)[:, 0],
                                 self.w2(L2, derivative=1)[:, 0], self.w3(L3, derivative=1)[:, 0],
                                 self.w2([0.0], derivative=1)[:, 0], self.w3([0.0], derivative=1)[:, 0]])}
        cache[n_quad] = s
        return s


class PreloadedVerticalLoadedFieldSet(_PreloadedFields, VerticalLoadedFieldSet):
    """Exact in-plane forced fields with gravity's axial preload (from :func:`vertical_forced_fields`).

    The beam-column members' bases (:class:`~modal.vertical.PreloadedVerticalFrequencyEquation`) plus
    polynomial particular solutions of ``EI w(4) - (N w')' - rho w^2 w = p``; the stiffness product
    includes ``int N w' w'``.
    """


#: Condition number of the row- and column-equilibrated H above which omega counts as a natural frequency.
_SINGULAR_COND = 1e13


def vertical_forced_fields(eq: VerticalFrequencyEquation, omega: float, loads) -> VerticalLoadedFieldSet:
    """Exact solutions of the in-plane boundary-value problem under each load at one circular frequency.

    The fields are the homogeneous link solutions (the bases of :mod:`modal.basis` at ``omega``)
    plus the polynomial particular solutions of the distributed loads; the point loads enter the
    right-hand sides of docs/model.md's rows (V1)..(V12).

    Parameters
    ----------
    eq : VerticalFrequencyEquation
        The configuration; a :class:`~modal.vertical.PreloadedVerticalFrequencyEquation` gives the
        preloaded problem's solutions (a :class:`PreloadedVerticalLoadedFieldSet`).
    omega : float
        Forcing circular frequency [rad/s], >= 0: 0 for statics (every spring hinge with K > 0),
        else not a natural frequency.
    loads : sequence of VerticalLoad
        One field is returned per load (amplitudes of ``load e^{i omega t}``, undamped).

    Returns
    -------
    VerticalLoadedFieldSet

    Raises
    ------
    ValueError
        For omega negative or not finite; for omega = 0 with a free hinge (K = 0: a rigid mode, no
        static equilibrium); if omega is (numerically) a natural frequency.
    TypeError
        If ``eq`` or a load is of the wrong type.

    Examples
    --------
    >>> from modal import ArmParameters, Clamped
    >>> p = ArmParameters.preset()
    >>> eq = VerticalFrequencyEquation(p, 0.0, Clamped(), Clamped())
    >>> f = vertical_forced_fields(eq, 0.0, [VerticalLoad(a2=(1.0, 0.0), a3=(1.0, 0.0))])  # 1 N/m along the arm
    >>> L = p.L2 + p.L3   # u_tip = int_0^L2 (L - x)/EA2 + int_0^L3 (L3 - x)/EA3
    >>> ref = (L * p.L2 - p.L2**2 / 2) / p.EA2 + p.L3**2 / 2 / p.EA3
    >>> bool(abs(f.tip_displacement[0, 0] / ref - 1.0) < 1e-12)
    True
    >>> from modal.vertical import PreloadedVerticalFrequencyEquation
    >>> hang = PreloadedVerticalFrequencyEquation(p, 0.0, Clamped(), Clamped(), gravity=9.81, theta2=math.pi)
    >>> tip = [vertical_forced_fields(e, 0.0, [VerticalLoad(tip_force=(0.0, 1.0))]).tip_displacement[0, 1]
    ...        for e in (eq, hang)]
    >>> bool(tip[1] < tip[0])   # hanging, the weights' tension stiffens the arm
    True
    """
    if not isinstance(eq, VerticalFrequencyEquation):
        raise TypeError(f"eq must be a VerticalFrequencyEquation, got {type(eq).__name__}")
    check_finite("omega", omega)
    omega = float(omega)
    if omega < 0.0:
        raise ValueError(f"omega = {omega!r} rad/s is not allowed: it must be >= 0 (0 for statics)")
    loads = list(loads)
    for ld in loads:
        if not isinstance(ld, VerticalLoad):
            raise TypeError(f"loads must be VerticalLoad objects, got {type(ld).__name__}")
    if omega == 0.0 and eq.n_rigid:
        which = " and ".join(nm for nm, free in (("the shoulder", eq.spring2 and eq.K2 == 0.0),
                                                  ("the elbow", eq.spring3 and eq.K3 == 0.0)) if free)
        raise ValueError(f"omega = 0.0 with K = 0.0 is not allowed: {which} is a free hinge (a rigid mode), which has "
                         "no static equilibrium under load; use K > 0 or a forcing frequency omega > 0")
    p = eq.params
    w = np.array([omega])
    w2 = omega * omega
    s2, s3 = eq.series_masks(w)
    H = eq.h_matrix(w, s2, s3, equilibrate=False)[0]
    polys = [_particular(eq, w2, ld) for ld in loads]
    rhs = np.empty((eq.size, len(loads)))
    c2, c3, cu2, cu3 = eq.ia.start, eq.ib.start, eq.iu2.start, eq.iu3.start
    for k, (ld, (pw2, pw3, pu2, pu3)) in enumerate(zip(loads, polys)):
        # the particular solutions' contribution to every row: the rows assembled from their end
        # values in function slot 0 of each link's bases (every entry of H is linear in them)
        B2 = np.zeros((1, 2, 4, 4)); B2[0, :, :, 0] = poly_end_values(pw2, p.L2, 4)
        B3 = np.zeros((1, 2, 4, 4)); B3[0, :, :, 0] = poly_end_values(pw3, p.L3, 4)
        A2 = np.zeros((1, 2, 2, 2)); A2[0, :, :, 0] = poly_end_values(pu2, p.L2, 2)
        A3 = np.zeros((1, 2, 2, 2)); A3[0, :, :, 0] = poly_end_values(pu3, p.L3, 2)
        Hp = eq._assemble(B2, B3, A2, A3, np.array([w2]))[0]
        rhs[:, k] = _point_rhs(eq, ld) - (Hp[:, c2] + Hp[:, c3] + Hp[:, cu2] + Hp[:, cu3])
    # rows, then columns equilibrated (EA ~ 1e7 beside EI ~ 10), as the modal solver does
    r = np.abs(H).max(axis=1)
    Hs = H / r[:, None]
    col = _column_scales(Hs[None])[0, 0]
    Hs = Hs / col[None, :]
    if np.linalg.cond(Hs) > _SINGULAR_COND:
        raise ValueError(f"omega = {omega!r} rad/s is (numerically) a natural frequency of this configuration: "
                         "the forced response is unbounded there")
    v = np.linalg.solve(Hs, rhs / r[:, None]) / col[:, None]
    n = len(loads)

    def stack(k):  # the k-th particular polynomial of every load, zero-padded to one width
        out = np.zeros((n, max((pp[k].size for pp in polys), default=1)))
        for i, pp in enumerate(polys):
            out[i, :pp[k].size] = pp[k]
        return out

    cls = PreloadedVerticalLoadedFieldSet if isinstance(eq, PreloadedVerticalFrequencyEquation) \
        else VerticalLoadedFieldSet
    return cls(eq, np.full(n, omega), v.T, np.repeat(s2, n), np.repeat(s3, n), [stack(k) for k in range(4)])


# --- the loads of rigid motion, gravity and joint-1 rotation ----------------------------------
def inplane_unit_loads(params: ArmParameters, *, theta3: float, shoulder: PlanarJoint,
                       elbow: PlanarJoint) -> dict[str, VerticalLoad]:
    """The in-plane loads of the arm's rigid motion, of a uniform body force and of joint-1 rotation, per unit.

    P2 is the position from the shoulder (link 2: ``x2 e2``; link 3: ``L2 e2 + x3 e3``), P3 the
    position from the elbow (link 3: ``x3 e3``; zero on link 2); "M" is the mass per length on the
    links and the point masses Mc (at ``L2 e2``) and Mtip (at the tip). Rotary inertia of the link
    sections is not modelled (as in the inner product).

    - ``rotation2``: d'Alembert load of a unit counter-clockwise angular acceleration of the whole
      arm about the shoulder [per rad/s^2]: ``-M (e_z x P2)`` and the couples ``-Icv`` (elbow body),
      ``-J3`` (rotor3), ``-Itipv`` (tip), ``-J2`` (hub2: effective with a spring shoulder only);
    - ``rotation3``: unit angular acceleration of link 3 about the elbow: ``-M (e_z x P3)``, couples
      ``-J3`` (rotor3), ``-Itipv`` (tip);
    - ``centripetal2``, ``centripetal3``: ``+M P2``, ``+M P3`` (the load of the centripetal
      accelerations ``-w^2 P``, per unit ``w^2``);
    - ``uniform_e2``, ``uniform_n2``: a body force of 1 N/kg along e2 / n2 on every mass;
    - ``centrifugal_ee``, ``centrifugal_en``, ``centrifugal_nn``: ``M (P2.e2) e2``,
      ``M [(P2.e2) n2 + (P2.n2) e2]``, ``M (P2.n2) n2``.

    Combinations: the rigid in-plane acceleration of the arm with joint rates ``w2, w3`` and joint
    accelerations ``a2, a3`` (counter-clockwise), ``a2 (e_z x P2) + a3 (e_z x P3) - w2^2 P2 -
    (2 w2 w3 + w3^2) P3``, loads the arm with ``a2 rotation2 + a3 rotation3 + w2^2 centripetal2 +
    (2 w2 w3 + w3^2) centripetal3``. Gravity, with theta2 from the upward vertical (``h = cos(theta2)
    e2 + sin(theta2) n2`` up), is ``-g (cos(theta2) uniform_e2 + sin(theta2) uniform_n2)``
    (:func:`gravity_load`). Joint 1 turning at ``w1`` about the vertical through the shoulder gives
    the centrifugal load ``w1^2 M (P2.r) r``, ``r = sin(theta2) e2 - cos(theta2) n2`` (the outward
    horizontal in the arm's plane), ``= w1^2 (sin^2 centrifugal_ee - sin cos centrifugal_en + cos^2
    centrifugal_nn)``; the bodies' own centrifugal couples (from unequal principal inertias) are
    not included.

    Parameters
    ----------
    params : ArmParameters
    theta3 : float
        Relative elbow angle [rad], in [-pi, pi].
    shoulder, elbow : Clamped or SpringHinge
        Joint 2 and joint 3 (checked; the loads themselves do not depend on them: each joint's
        model decides what a couple on its hub or rotor does).

    Returns
    -------
    dict of str to VerticalLoad
        Keys :data:`UNIT_LOAD_NAMES`.

    Raises
    ------
    TypeError, ValueError
        For a bad configuration.

    Examples
    --------
    >>> from modal import ArmParameters, Clamped
    >>> p = ArmParameters.preset()
    >>> u = inplane_unit_loads(p, theta3=0.0, shoulder=Clamped(), elbow=Clamped())
    >>> u["rotation3"].p3 == (0.0, -p.rho3), u["rotation3"].tip_force == (0.0, -p.Mtip * p.L3)  # -M x3 along n3
    (True, True)
    """
    check_vertical_configuration(params, theta3, shoulder, elbow)
    p = params
    c, s = math.cos(theta3), math.sin(theta3)
    L2, L3, r2, r3, Mc, Mt = p.L2, p.L3, p.rho2, p.rho3, p.Mc, p.Mtip
    # link 3 in its own axes: e2 = c e3 - s n3, n2 = s e3 + c n3; P2 = (L2 + c x3) e2 + s x3 n2
    tip2 = (L2 * c + L3, -L2 * s)        # P2 at the tip in link-3 axes (e3, n3)
    out = {
        "rotation2": VerticalLoad(p2=(-0.0, -r2), p3=(-r3 * L2 * c, -r3), a3=(-r3 * L2 * s, -0.0),
                                  elbow_force=(-0.0, -Mc * L2), elbow_moment=-p.Icv, rotor3_moment=-p.J3,
                                  hub2_moment=-p.J2, tip_force=(Mt * tip2[1], -Mt * tip2[0]), tip_moment=-p.Itipv),
        "rotation3": VerticalLoad(p3=(-0.0, -r3), rotor3_moment=-p.J3, tip_force=(-0.0, -Mt * L3), tip_moment=-p.Itipv),
        "centripetal2": VerticalLoad(a2=(0.0, r2), a3=(r3 * L2 * c, r3), p3=(-r3 * L2 * s, 0.0), elbow_force=(Mc * L2, 0.0),
                                     tip_force=(Mt * tip2[0], Mt * tip2[1])),
        "centripetal3": VerticalLoad(a3=(0.0, r3), tip_force=(Mt * L3, 0.0)),
        "uniform_e2": VerticalLoad(a2=(r2, 0.0), a3=(r3 * c, 0.0), p3=(-r3 * s, 0.0), elbow_force=(Mc, 0.0),
                                   tip_force=(Mt * c, -Mt * s)),
        "uniform_n2": VerticalLoad(p2=(r2, 0.0), a3=(r3 * s, 0.0), p3=(r3 * c, 0.0), elbow_force=(0.0, Mc),
                                   tip_force=(Mt * s, Mt * c)),
        # M (P2.e2) e2: P2.e2 = L2 + c x3 on link 3
        "centrifugal_ee": VerticalLoad(a2=(0.0, r2), a3=(r3 * c * L2, r3 * c * c), p3=(-r3 * s * L2, -r3 * s * c),
                                       elbow_force=(Mc * L2, 0.0),
                                       tip_force=(Mt * (L2 + c * L3) * c, -Mt * (L2 + c * L3) * s)),
        # M [(P2.e2) n2 + (P2.n2) e2]: on link 3 (L2 + c x3) (s e3 + c n3) + s x3 (c e3 - s n3)
        "centrifugal_en": VerticalLoad(p2=(0.0, r2), a3=(r3 * s * L2, 2.0 * r3 * s * c),
                                       p3=(r3 * c * L2, r3 * (c * c - s * s)), elbow_force=(0.0, Mc * L2),
                                       tip_force=(Mt * (s * L2 + 2.0 * s * c * L3), Mt * (c * L2 + (c * c - s * s) * L3))),
        # M (P2.n2) n2: on link 3 s x3 (s e3 + c n3)
        "centrifugal_nn": VerticalLoad(a3=(0.0, r3 * s * s), p3=(0.0, r3 * s * c),
                                       tip_force=(Mt * s * s * L3, Mt * s * c * L3)),
    }
    return out


def gravity_load(params: ArmParameters, *, theta2: float, theta3: float, shoulder: PlanarJoint, elbow: PlanarJoint,
                 g: float = 9.81) -> VerticalLoad:
    """The in-plane weight of the arm: ``-g (cos(theta2) uniform_e2 + sin(theta2) uniform_n2)``.

    Parameters
    ----------
    params : ArmParameters
    theta2 : float
        Link 2's angle from the upward vertical [rad] (``h = cos(theta2) e2 + sin(theta2) n2`` is up).
    theta3 : float
        Relative elbow angle [rad], in [-pi, pi].
    shoulder, elbow : Clamped or SpringHinge
    g : float, optional
        Gravitational acceleration [m/s^2], finite.

    Returns
    -------
    VerticalLoad

    Raises
    ------
    TypeError, ValueError
        For a bad argument.

    Examples
    --------
    >>> from modal import ArmParameters, Clamped
    >>> p = ArmParameters.preset()
    >>> ld = gravity_load(p, theta2=math.pi / 2, theta3=0.0, shoulder=Clamped(), elbow=Clamped())
    >>> bool(np.isclose(ld.p2[0], -9.81 * p.rho2)), bool(np.isclose(ld.tip_force[1], -9.81 * p.Mtip))   # link 2 level
    (True, True)
    """
    check_finite("theta2", theta2)
    check_finite("g", g)
    u = inplane_unit_loads(params, theta3=theta3, shoulder=shoulder, elbow=elbow)
    return u["uniform_e2"].scaled(-g * math.cos(theta2)) + u["uniform_n2"].scaled(-g * math.sin(theta2))


def inplane_rigid_inertia(params: ArmParameters, *, theta3: float, shoulder: PlanarJoint,
                          elbow: PlanarJoint) -> tuple[float, float]:
    """The arm's rigid in-plane inertias about the shoulder and about the elbow [kg m^2].

    ``I_shoulder = rho2 L2^3/3 + Mc L2^2 + Icv + J3 + rho3 (L2^2 L3 + c L2 L3^2 + L3^3/3)
    + Mtip (L2^2 + 2 c L2 L3 + L3^2) + Itipv`` (+ J2 with a spring shoulder: the hub turns with
    link 2's root), ``I_elbow = J3 + rho3 L3^3/3 + Mtip L3^2 + Itipv``: the moments about the
    shoulder and the elbow of ``-rotation2`` and ``-rotation3`` (:func:`inplane_unit_loads`).

    Parameters
    ----------
    params : ArmParameters
    theta3 : float
        Relative elbow angle [rad], in [-pi, pi].
    shoulder, elbow : Clamped or SpringHinge
        Joint 2 (J2 counted only for a spring shoulder) and joint 3 (checked only: J3 turns with
        link 3's root in both models).

    Returns
    -------
    I_shoulder, I_elbow : float

    Raises
    ------
    TypeError, ValueError
        For a bad configuration.

    Examples
    --------
    >>> from modal import ArmParameters, Clamped, SpringHinge
    >>> p = ArmParameters.preset()
    >>> Is, Ie = inplane_rigid_inertia(p, theta3=0.0, shoulder=SpringHinge(K=100.0), elbow=Clamped())
    >>> bool(np.isclose(Ie, p.rho3 * p.L3**3 / 3 + p.Mtip * p.L3**2 + p.Itipv + p.J3, rtol=1e-14))
    True
    """
    check_vertical_configuration(params, theta3, shoulder, elbow)
    p = params
    c = math.cos(theta3)
    L2, L3 = p.L2, p.L3
    I_elbow = p.J3 + p.rho3 * L3**3 / 3.0 + p.Mtip * L3**2 + p.Itipv
    I_shoulder = (p.rho2 * L2**3 / 3.0 + p.Mc * L2**2 + p.Icv + p.J3
                  + p.rho3 * (L2 * L2 * L3 + c * L2 * L3**2 + L3**3 / 3.0)
                  + p.Mtip * (L2 * L2 + 2.0 * c * L2 * L3 + L3 * L3) + p.Itipv)
    if isinstance(shoulder, SpringHinge):
        I_shoulder += p.J2
    return float(I_shoulder), float(I_elbow)
