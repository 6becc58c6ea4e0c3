"""The exact static response of the horizontal subsystem under gravity's preload (about the sag): a spectral Ritz solve.

The static deflection of the gravity-loaded horizontal problem (docs/model.md 12.6) minimizes the
energy the gravity mode sets use (:mod:`modal.gravity`), minus the work of the load::

    U = 1/2 int_0^L2 [EI2 y2''^2 + GJ2 T2'^2 + N2 y2'^2] + int_0^L2 [p T2 y2'' + q T2' y2' + r T2 y2']
      + 1/2 int_0^L3 [EI3 y3''^2 + N3 y3'^2] + T3 int_0^L3 [p3 y3'' + r3 y3'] + 1/2 K1 theta1^2,
    T3 = sin(theta3) y2'(L2) + cos(theta3) T2(L2),

with the kinematic conditions ``y2(0) = 0``, ``y2'(0) = sin(theta2) theta1`` (0 clamped),
``T2(0) = cos(theta2) theta1`` (with the root twist; else 0), ``y3(0) = y2(L2)`` and
``y3'(0) = cos(theta3) y2'(L2) - sin(theta3) T2(L2)``. N, p, q, r, p3, r3 are read as values at
the quadrature nodes from the equation's members (``member2.N``, ``member2.coupling``,
``member3.N``, ``_p3``, ``_r3``), so the solve does not depend on how they are computed nor on the
members' series bases or the frequency equation's rows.

Each link's deflection is a polynomial of degree ``degree`` in a basis whose second derivatives are
Legendre polynomials (the twist's first derivative), so the bending and torsion Gram matrices are
diagonal and the system stays well conditioned at high degree; the kinematic conditions are imposed
through a null-space basis and the integrals by Gauss-Legendre quadrature. The exact solution is
analytic on each link (polynomial-coefficient ODEs), so the error falls exponentially with the
degree: :data:`DEFAULT_DEGREE` is at round-off for every configuration of the tests (degree
doubling), which makes this the exact static solution of the gravity model, the static gain of its
:class:`~modal.response.ModalModel` (``modal.response.static_gain`` dispatches here for gravity
mode sets).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from ._validation import check_int_in_range
from .joints import PinnedSpring
from .loads import Load
from .modes import FieldSet, gauss_legendre
from .response import input_loads, output_matrix

__all__ = ["DEFAULT_DEGREE", "MAX_DEGREE", "GravityStaticFields", "gravity_static_fields", "gravity_static_gain",
           "energy_product"]

#: Polynomial degree of each link's deflection and twist used by default (round-off from about 12 in the tests: 2x margin).
DEFAULT_DEGREE = 24
#: Largest degree accepted.
MAX_DEGREE = 200
#: Quadrature nodes beyond the degree (the coefficients N, p, q, r are smooth, low-degree in practice).
_EXTRA_NODES = 24


@functools.lru_cache(maxsize=16)
def _basis(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Legendre coefficients (in xi on [-1, 1]) of the bending (n+1 functions of degree <= n) and twist bases.

    Bending: 1, (1 + xi), and for k = 0..n-2 the double integral from -1 of P_k (second derivative in
    xi = P_k). Twist: 1 and for k = 0..n-1 the integral from -1 of P_k. Columns are functions,
    rows Legendre coefficients 0..n.
    """
    L = np.polynomial.legendre
    Bb = np.zeros((n + 1, n + 1))
    Bb[0, 0] = 1.0
    Bb[0, 1], Bb[1, 1] = 1.0, 1.0
    for k in range(n - 1):
        e = np.zeros(k + 1); e[k] = 1.0
        c = L.legint(e, m=2, lbnd=-1.0)
        Bb[:c.size, k + 2] = c
    Bt = np.zeros((n + 1, n + 1))
    Bt[0, 0] = 1.0
    for k in range(n):
        e = np.zeros(k + 1); e[k] = 1.0
        c = L.legint(e, m=1, lbnd=-1.0)
        Bt[:c.size, k + 1] = c
    return Bb, Bt


def _values(coef: np.ndarray, xi: np.ndarray, L: float, n_deriv: int) -> np.ndarray:
    """Values and x-derivatives of Legendre series ``coef`` (rows: coefficients, columns: functions) at xi.

    Returns shape (n_deriv, len(xi), n_functions).
    """
    leg = np.polynomial.legendre
    out = np.empty((n_deriv, xi.size, coef.shape[1]))
    c = coef
    for d in range(n_deriv):
        out[d] = leg.legval(xi, c, tensor=True).T if c.shape[0] else 0.0
        out[d] *= (2.0 / L) ** d
        c = leg.legder(c, axis=0) if c.shape[0] > 1 else np.zeros((1, coef.shape[1]))
    return out


class _Layout:
    """Unknowns of the Ritz solve: link 2's bending (n+1), its twist (n+1, with torsion), link 3's bending, theta1."""

    def __init__(self, eq, n: int):
        self.n = n
        self.torsion = bool(eq.torsion)
        self.pinned = isinstance(eq.joint, PinnedSpring)
        k = n + 1
        self.y2 = slice(0, k)
        self.t2 = slice(k, 2 * k) if self.torsion else slice(k, k)
        self.y3 = slice(self.t2.stop, self.t2.stop + k)
        self.th = self.y3.stop if self.pinned else None
        self.size = self.y3.stop + (1 if self.pinned else 0)


def _coupling_values(eq, x2: np.ndarray, x3: np.ndarray):
    """N2, p, q, r at link 2's nodes and N3, p3, r3 at link 3's (zeros for a term the equation lacks)."""
    m2, m3 = eq.member2, eq.member3
    N2 = np.broadcast_to(np.asarray(m2.N(x2), dtype=float), x2.shape)
    N3 = np.broadcast_to(np.asarray(m3.N(x3), dtype=float), x3.shape)
    if hasattr(m2, "coupling"):
        pc, qc, rc = (np.broadcast_to(np.asarray(v, dtype=float), x2.shape) for v in m2.coupling(x2))
    else:
        pc = qc = rc = np.zeros_like(x2)
    if hasattr(eq, "_p3"):
        p3 = np.broadcast_to(np.asarray(eq._p3(x3), dtype=float), x3.shape)
        r3 = np.broadcast_to(np.asarray(eq._r3(x3), dtype=float), x3.shape)
    else:
        p3 = r3 = np.zeros_like(x3)
    return N2, pc, qc, rc, N3, p3, r3


def _energy_form(eq, y2, t2, y3, th1, n_quad_x):
    """The strain-energy bilinear form ``K(a, b)``, shape (na, nb), of two sets of sampled fields.

    ``y2``, ``t2``, ``y3``: pairs (a, b) of arrays (n_deriv, n_quad, n_fields) at link 2's and 3's
    Gauss nodes (y: derivatives 0..2, t: 0..1), with the end values appended as the last node
    (x = L); ``th1``: pair of theta1 arrays (n_fields,).
    """
    p = eq.params
    t, wq = gauss_legendre(n_quad_x)
    u = 0.5 * (t + 1.0)
    x2, x3 = u * p.L2, u * p.L3
    w2, w3 = 0.5 * p.L2 * wq, 0.5 * p.L3 * wq
    N2, pc, qc, rc, N3, p3, r3 = _coupling_values(eq, x2, x3)
    (A2, B2), (At, Bt), (A3, B3) = y2, t2, y3
    q2 = slice(0, n_quad_x)
    K = (A2[2, q2].T * (w2 * p.EI2)) @ B2[2, q2] + (A2[1, q2].T * (w2 * N2)) @ B2[1, q2]
    K += (A3[2, q2].T * (w3 * p.EI3)) @ B3[2, q2] + (A3[1, q2].T * (w3 * N3)) @ B3[1, q2]
    if eq.torsion:
        K += (At[1, q2].T * (w2 * p.GJ2)) @ Bt[1, q2]
        C = (At[0, q2].T * (w2 * pc)) @ B2[2, q2] + (At[1, q2].T * (w2 * qc)) @ B2[1, q2] \
            + (At[0, q2].T * (w2 * rc)) @ B2[1, q2]
        Ct = (Bt[0, q2].T * (w2 * pc)) @ A2[2, q2] + (Bt[1, q2].T * (w2 * qc)) @ A2[1, q2] \
            + (Bt[0, q2].T * (w2 * rc)) @ A2[1, q2]
        K += C + Ct.T
    # link 3's rigid twist T3 = s y2'(L2) + c T2(L2) against int p3 y3'' + r3 y3'
    def twist3(Y2, T2):
        return eq.s * Y2[1, -1] + (eq.c * T2[0, -1] if eq.torsion else 0.0)

    def load3(Y3):
        return (w3 * p3) @ Y3[2, q2] + (w3 * r3) @ Y3[1, q2]

    K += np.outer(twist3(A2, At), load3(B3)) + np.outer(load3(A3), twist3(B2, Bt))
    if isinstance(eq.joint, PinnedSpring):
        K += eq.joint.K1 * np.outer(th1[0], th1[1])
    return K


class GravityStaticFields(FieldSet):
    """Static fields of a gravity configuration from :func:`gravity_static_fields`, evaluated like a FieldSet.

    Each field is a polynomial of the Ritz degree on each link (Legendre series); ``phi``, ``psi``,
    ``eta`` take any derivative, ``theta1``, ``twist3``, ``tip_deflection``, ``bending_strain``,
    ``shear_strain`` and ``joint_torque`` are those of :class:`~modal.modes.FieldSet`, so
    :func:`modal.response.output_matrix` and :func:`modal.loads.generalized_force` evaluate them and
    a mode set's ``inner_product`` / ``stiffness_product`` take them as ``other``.
    :meth:`stiffness_product` is the gravity energy's bilinear form (module docstring).
    """

    def __init__(self, equation, degree: int, y2, t2, y3, theta1):
        self._eq = equation
        self.degree = int(degree)
        self._leg = (np.asarray(y2, dtype=float), np.asarray(t2, dtype=float), np.asarray(y3, dtype=float))
        self._theta1 = np.asarray(theta1, dtype=float)
        n = self._theta1.size
        self._omega = np.zeros(n)
        self._basis_omega = self._omega
        self._coef = np.concatenate([c.T for c in self._leg] + [self._theta1[:, None]], axis=1)
        self._series2 = self._series3 = np.ones(n, dtype=bool)

    def __len__(self) -> int:
        return self._theta1.size

    def __repr__(self) -> str:
        return (f"GravityStaticFields(joint={self.joint!r}, theta2={float(self.theta2):.6g}, "
                f"theta3={float(self.theta3):.6g}, gravity={self.gravity:.6g}, degree={self.degree}, "
                f"n_fields={len(self)})")

    @property
    def gravity(self) -> float:
        """Gravitational acceleration of the configuration [m/s^2]."""
        return self._eq.gravity

    def _eval(self, k: int, x, L: float, derivative: int) -> np.ndarray:
        if not isinstance(derivative, (int, np.integer)) or derivative < 0:
            raise ValueError(f"derivative = {derivative!r} is not allowed: it must be an integer >= 0")
        xi = 2.0 * x / L - 1.0
        return _values(self._leg[k], xi, L, derivative + 1)[derivative].T

    def phi(self, x2, *, derivative: int = 0) -> np.ndarray:
        """Link-2 bending deflection y2 (or its x-derivative) at points in [0, L2], shape (n, len(x2))."""
        return self._eval(0, self._points("x2", x2, self.params.L2), self.params.L2, derivative)

    def eta(self, x2, *, derivative: int = 0) -> np.ndarray:
        """Link-2 twist T2 (or its x-derivative) at points in [0, L2] (zeros without torsion)."""
        x = self._points("x2", x2, self.params.L2)
        if not self.torsion:
            return np.zeros((len(self), x.size))
        return self._eval(1, x, self.params.L2, derivative)

    def psi(self, x3, *, derivative: int = 0) -> np.ndarray:
        """Link-3 bending deflection y3 (or its x-derivative) at points in [0, L3], shape (n, len(x3))."""
        return self._eval(2, self._points("x3", x3, self.params.L3), self.params.L3, derivative)

    @property
    def theta1(self) -> np.ndarray:
        """Joint-1 angle of each field [rad] (zeros when clamped)."""
        return self._theta1.copy()

    @property
    def twist3(self) -> np.ndarray:
        """Link 3's rigid twist ``sin(theta3) y2'(L2) + cos(theta3) T2(L2)`` [rad]."""
        L2 = self.params.L2
        return self._eq.s * self.phi([L2], derivative=1)[:, 0] + self._eq.c * self.eta([L2])[:, 0]

    def _n_quad(self) -> int:
        return self.degree + _EXTRA_NODES

    def _samples(self, n_quad: int) -> dict:
        cache = self.__dict__.setdefault("_sample_cache", {})
        if n_quad not in cache:
            p = self.params
            u = 0.5 * (gauss_legendre(n_quad)[0] + 1.0)
            x2, x3 = np.append(u * p.L2, p.L2), np.append(u * p.L3, p.L3)
            y2 = np.stack([self.phi(x2, derivative=d) for d in range(3)])
            y3 = np.stack([self.psi(x3, derivative=d) for d in range(3)])
            t2 = np.stack([self.eta(x2, derivative=d) for d in range(2)])
            cache[n_quad] = {"y2": y2[0, :, :-1], "y2x": y2[1, :, :-1], "y2xx": y2[2, :, :-1],
                             "y3": y3[0, :, :-1], "y3x": y3[1, :, :-1], "y3xx": y3[2, :, :-1],
                             "t2": t2[0, :, :-1], "t2x": t2[1, :, :-1],
                             "points": np.stack([y2[0, :, -1], y2[1, :, -1], y3[0, :, -1], y3[1, :, -1],
                                                 t2[0, :, -1], self.theta1])}
        return cache[n_quad]

    def stiffness_product(self, other: "FieldSet | None" = None) -> np.ndarray:
        """The gravity strain-energy bilinear form ``K(self_i, other_j)`` (:func:`energy_product`), shape (n, len(other))."""
        return energy_product(self, self if other is None else other)


def _sampled(fields, n_quad: int):
    p = fields.params
    u = 0.5 * (gauss_legendre(n_quad)[0] + 1.0)
    x2, x3 = np.append(u * p.L2, p.L2), np.append(u * p.L3, p.L3)
    y2 = np.stack([fields.phi(x2, derivative=d).T for d in range(3)])
    y3 = np.stack([fields.psi(x3, derivative=d).T for d in range(3)])
    t2 = np.stack([fields.eta(x2, derivative=d).T for d in range(2)])
    return y2, t2, y3, np.asarray(fields.theta1, dtype=float)


def energy_product(a, b) -> np.ndarray:
    """The gravity strain-energy bilinear form ``K(a_i, b_j)`` of two horizontal field sets of one configuration.

    The module docstring's U polarized: ``U(v) = 1/2 K(v, v)``. The fields are sampled through their
    ``phi``, ``eta``, ``psi`` and ``theta1`` at Gauss-Legendre nodes of the order that suits both
    (``_n_quad``), and the coefficients N, p, q, r, p3, r3 are ``a``'s equation's; so this is
    independent of how either set represents its fields (a mode set, static fields, ...).

    Parameters
    ----------
    a, b : FieldSet
        Field sets whose equation carries gravity (``a.equation``: a gravity frequency equation).

    Returns
    -------
    numpy.ndarray, shape (len(a), len(b))

    Examples
    --------
    >>> import math
    >>> from modal import ArmParameters, Clamped, solve_modes
    >>> m = solve_modes(ArmParameters.preset(), theta2=math.pi / 2, theta3=0.3, joint=Clamped(), n_modes=2,
    ...                 gravity=9.81, sag=True)
    >>> bool(np.allclose(energy_product(m, m), np.diag(m.omega ** 2), rtol=0, atol=1e-8 * m.omega[-1] ** 2))
    True
    """
    nq = max(a._n_quad(), b._n_quad())
    sa, sb = _sampled(a, nq), _sampled(b, nq)
    return _energy_form(a.equation, (sa[0], sb[0]), (sa[1], sb[1]), (sa[2], sb[2]), (sa[3], sb[3]), nq)


def _check_equation(eq) -> None:
    g = getattr(eq, "gravity", None)
    if g is None or not hasattr(eq, "member2") or not hasattr(eq, "member3"):
        raise TypeError(f"eq must be a gravity frequency equation (modal.gravity), got {type(eq).__name__}")
    if isinstance(eq.joint, PinnedSpring) and eq.joint.K1 == 0.0:
        raise ValueError("K1 = 0.0 is not allowed for a static solution: a free joint has no static equilibrium "
                         "under load (K1 must be > 0)")


def gravity_static_fields(eq, loads, *, degree: int = DEFAULT_DEGREE) -> GravityStaticFields:
    """The exact static fields of a gravity configuration under each load (spectral Ritz, module docstring).

    Parameters
    ----------
    eq : modal.gravity.GravityFrequencyEquation or CoupledGravityFrequencyEquation
        The configuration (a gravity mode set's ``equation``).
    loads : sequence of modal.loads.Load
        One field per load.
    degree : int, optional
        Polynomial degree per link and field, 4..200 (default :data:`DEFAULT_DEGREE`, at round-off).

    Returns
    -------
    GravityStaticFields

    Raises
    ------
    TypeError
        For an equation without gravity or a load that is not a ``Load``.
    ValueError
        For K1 = 0 (no static equilibrium), a bad degree, or a configuration that the preload makes
        statically unstable (the reduced stiffness is not positive definite).

    Examples
    --------
    >>> import math
    >>> from modal import ArmParameters, Clamped, solve_modes
    >>> from modal.loads import Load
    >>> m = solve_modes(ArmParameters.preset(), theta2=math.pi / 2, theta3=0.0, joint=Clamped(), n_modes=1,
    ...                 gravity=9.81, sag=True)
    >>> f = gravity_static_fields(m.equation, [Load(tip_force=1.0)])
    >>> bool(0.0 < float(f.tip_deflection[0]) < 0.05)   # [m per N]: about 20 mm, the weights' preload changes it a little
    True
    """
    _check_equation(eq)
    check_int_in_range("degree", degree, 4, MAX_DEGREE)
    loads = list(loads)
    for ld in loads:
        if not isinstance(ld, Load):
            raise TypeError(f"loads must be Load objects, got {type(ld).__name__}")
    n = int(degree)
    lay = _Layout(eq, n)
    p = eq.params
    Bb, Bt = _basis(n)
    nq = n + _EXTRA_NODES
    t, wq = gauss_legendre(nq)
    xi = np.append(t, [-1.0, 1.0])            # nodes, then the two ends
    # basis functions at the nodes: (n_deriv, nq + 2, n + 1), x-derivatives
    Y2 = _values(Bb, xi, p.L2, 3)
    Y3 = _values(Bb, xi, p.L3, 3)
    T2 = _values(Bt, xi, p.L2, 2)
    m = lay.size
    k = n + 1

    def embed(V, sl):  # basis values (d, nodes, k) into the full unknown vector (d, nodes, m)
        out = np.zeros(V.shape[:2] + (m,))
        out[:, :, sl] = V
        return out

    def ends_last(V):  # nodes, then x = L (drop x = 0)
        return np.concatenate([V[:, :nq], V[:, nq + 1:nq + 2]], axis=1)

    y2f, y3f = embed(Y2, lay.y2), embed(Y3, lay.y3)
    t2f = embed(T2, lay.t2) if lay.torsion else np.zeros((2, nq + 2, m))
    th = np.zeros(m)
    if lay.pinned:
        th[lay.th] = 1.0
    a2, at, a3 = ends_last(y2f), ends_last(t2f), ends_last(y3f)
    K = _energy_form(eq, (a2, a2), (at, at), (a3, a3), (th, th), nq)
    K = 0.5 * (K + K.T)
    # kinematic conditions C v = 0
    i0, iL = nq, nq + 1
    s2, c2 = math.sin(eq.theta2), math.cos(eq.theta2)
    rows = [y2f[0, i0], y2f[1, i0] - (s2 * th if lay.pinned else 0.0)]
    if lay.torsion:
        root_twist = lay.pinned and eq.joint.root_twist
        rows.append(t2f[0, i0] - (c2 * th if root_twist else 0.0))
    rows.append(y3f[0, i0] - y2f[0, iL])
    rows.append(y3f[1, i0] - eq.c * y2f[1, iL] + (eq.s * t2f[0, iL] if lay.torsion else 0.0))
    C = np.array(rows)
    _, sv, vh = np.linalg.svd(C)              # the null space of C (numpy only: no scipy inside an FMU)
    Z = vh[int(np.sum(sv > 1e-12 * sv[0])):].T
    # the loads' work
    x2, x3 = 0.5 * (t + 1.0) * p.L2, 0.5 * (t + 1.0) * p.L3
    w2, w3 = 0.5 * p.L2 * wq, 0.5 * p.L3 * wq
    F = np.zeros((m, len(loads)))
    for j, ld in enumerate(loads):
        f = ((w2 * (ld.q2[0] + ld.q2[1] * x2)) @ y2f[0, :nq] + (w3 * (ld.q3[0] + ld.q3[1] * x3)) @ y3f[0, :nq]
             + ld.elbow_force * y2f[0, iL] + ld.elbow_moment * y2f[1, iL]
             + ld.tip_force * y3f[0, iL] + ld.tip_moment * y3f[1, iL])
        if lay.torsion:
            f = f + ld.m2 * (w2 @ t2f[0, :nq]) + ld.elbow_torque * t2f[0, iL]
        if lay.pinned:
            f = f + ld.tau1 * th
        F[:, j] = f
    Kr = Z.T @ K @ Z
    try:
        Lc = np.linalg.cholesky(Kr)
    except np.linalg.LinAlgError:
        raise ValueError(
            f"gravity = {eq.gravity!r} m/s^2 at theta2 = {float(eq.theta2)!r} rad, theta3 = {float(eq.theta3)!r} rad "
            f"with joint={eq.joint!r} has no stable static equilibrium: the preloaded stiffness is not positive "
            "definite (stiffen the joint or choose angles at which the links hang)") from None
    V = Z @ np.linalg.solve(Lc.T, np.linalg.solve(Lc, Z.T @ F))     # (m, n_loads)
    y2 = Bb @ V[lay.y2]
    t2 = Bt @ V[lay.t2] if lay.torsion else np.zeros((1, len(loads)))
    y3 = Bb @ V[lay.y3]
    theta1 = V[lay.th] if lay.pinned else np.zeros(len(loads))
    return GravityStaticFields(eq, n, y2, t2, y3, theta1)


def gravity_static_gain(modes, gauges=None, *, degree: int = DEFAULT_DEGREE) -> np.ndarray:
    """Exact static outputs per unit input of a gravity mode set, shape (7, 5) (``modal.response.static_gain``).

    The inputs are those of :func:`modal.response.input_loads`, the outputs those of
    :func:`modal.response.output_matrix`, the fields :func:`gravity_static_fields`'.

    Parameters
    ----------
    modes : modal.gravity.GravityModeSet or CoupledGravityModeSet
    gauges : modal.response.Gauges, optional
    degree : int, optional
        Ritz degree (default :data:`DEFAULT_DEGREE`).

    Returns
    -------
    numpy.ndarray, shape (7, 5)

    Raises
    ------
    ValueError
        For a free joint (K1 = 0) or an unstable configuration.

    Examples
    --------
    >>> import math
    >>> from modal import ArmParameters, PinnedSpring, solve_modes
    >>> m = solve_modes(ArmParameters.preset(), theta2=math.pi / 2, theta3=0.0, n_modes=1, gravity=9.81, sag=True,
    ...                 joint=PinnedSpring(K1=100.0, root_twist=True))
    >>> gravity_static_gain(m).shape
    (7, 5)
    """
    eq = modes.equation
    _check_equation(eq)
    loads = input_loads(modes.params, theta2=modes.theta2, theta3=modes.theta3, joint=modes.joint)
    return output_matrix(gravity_static_fields(eq, loads, degree=degree), gauges)
