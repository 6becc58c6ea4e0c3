"""System modes: ``solve_modes`` and the ``ModeSet`` it returns (shapes, inner product, maps)."""

from __future__ import annotations

import functools
import math

import numpy as np

from ._validation import check_in_range, check_int_in_range
from .frequency import FrequencyEquation
from .joints import Joint, PinnedSpring
from .parameters import ArmParameters

__all__ = ["FieldSet", "ModeSet", "solve_modes", "MAX_MODES", "CLUSTER_RTOL", "LinkFieldSet", "NaturalModes",
           "gauss_legendre", "lowest_roots", "root_clusters", "build_modeset"]

#: Largest ``n_modes`` accepted by :func:`solve_modes`.
MAX_MODES = 60


@functools.lru_cache(maxsize=64)
def gauss_legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    """The ``n``-point Gauss-Legendre nodes and weights on [-1, 1] (the quadrature of every inner product).

    Examples
    --------
    >>> x, w = gauss_legendre(3)
    >>> round(float(w.sum()), 12), round(float((w * x**4).sum()), 12)   # exact to degree 5
    (2.0, 0.4)
    """
    return np.polynomial.legendre.leggauss(n)


class LinkFieldSet:
    """What the field sets of both subsystems share: storage, configuration, point checks, quadrature.

    A subclass (:class:`FieldSet`, horizontal; :class:`modal.vertical.VerticalFieldSet`, in-plane)
    names the wavenumber arrays its equation's ``wavenumbers(omega)`` returns
    (``_WAVENUMBERS``), the (wavenumber, link length) pairs that set the Gauss-Legendre order of
    its inner products (``_QUAD_WAVES``), and provides ``_samples(n_quad)``: a dict of fields at
    the nodes (arrays (n, n_quad)) and ``"points"`` (rows, n) at discrete points.

    Parameters
    ----------
    equation : FrequencyEquation or modal.vertical.VerticalFrequencyEquation
        The configuration and the unknowns' layout.
    omega : array_like, shape (n,)
        Circular frequency of each field [rad/s].
    coefficients : array_like, shape (n, equation.size)
        Coefficients of each field in the bases of :mod:`modal.basis`.
    series2, series3 : array_like of bool, shape (n,)
        Bending basis used for links 2 and 3 in each field.
    basis_omega : array_like, shape (n,), optional
        Frequency at which each field solves the link equations, if not ``omega`` (the modes of
        a cluster of nearly coincident roots are Ritz vectors at the cluster's mean frequency).
    """

    _WAVENUMBERS: tuple[str, ...] = ()
    _QUAD_WAVES: tuple[tuple[str, str], ...] = ()

    def __init__(self, equation, omega, coefficients, series2, series3, *, basis_omega=None):
        self._eq = equation
        self._omega = np.asarray(omega, dtype=float)
        self._basis_omega = self._omega if basis_omega is None else np.asarray(basis_omega, dtype=float)
        self._coef = np.asarray(coefficients, dtype=float)
        self._series2 = np.asarray(series2, dtype=bool)
        self._series3 = np.asarray(series3, dtype=bool)
        for name, k in zip(self._WAVENUMBERS, equation.wavenumbers(self._basis_omega), strict=True):
            setattr(self, name, k)

    # --- configuration -------------------------------------------------------------
    @property
    def params(self) -> ArmParameters:
        """The arm's parameters."""
        return self._eq.params

    @property
    def theta3(self) -> float:
        """Relative elbow angle [rad]."""
        return self._eq.theta3

    @property
    def equation(self):
        """The configuration's frequency equation (a :class:`~modal.frequency.FrequencyEquation`
        or a :class:`~modal.vertical.VerticalFrequencyEquation`)."""
        return self._eq

    @property
    def coefficients(self) -> np.ndarray:
        """Basis coefficients of each field, shape (n, size) (a copy)."""
        return self._coef.copy()

    def __len__(self) -> int:
        return self._coef.shape[0]

    @staticmethod
    def _points(name, x, L):
        x = np.atleast_1d(np.asarray(x, dtype=float))
        if x.ndim != 1:
            raise ValueError(f"{name} must be a number or a 1-D array of points, got shape {x.shape}")
        bad = ~np.isfinite(x) | (x < -1e-12 * L) | (x > L * (1 + 1e-12))
        if bad.any():
            shown = ", ".join(f"{float(v)!r}" for v in x[bad][:3]) + (", ..." if bad.sum() > 3 else "")
            raise ValueError(f"{name} = {shown} m is out of range: points must be finite and lie in [0, {L:g}] m")
        return np.clip(x, 0.0, L)

    # --- quadrature ----------------------------------------------------------------
    def _n_quad(self) -> int:
        """Gauss-Legendre order of these fields' products: 32 plus about 1.5 per radian of the largest k L."""
        p = self.params
        kl = max(float(np.max(getattr(self, k), initial=0.0)) * getattr(p, L) for k, L in self._QUAD_WAVES)
        return 32 + 4 * (int(1.5 * kl) // 4)

    def _quadrature(self, other: "LinkFieldSet") -> tuple[np.ndarray, dict, dict]:
        """The Gauss-Legendre weights and both sets' samples, at the order that suits both."""
        nq = max(self._n_quad(), other._n_quad())
        return gauss_legendre(nq)[1], self._samples(nq), other._samples(nq)

    def _scaled_copy_of_samples(self, other: "LinkFieldSet", factors: np.ndarray) -> None:
        """Give ``other`` (same fields times ``factors``) this set's samples, scaled."""
        cache = other.__dict__.setdefault("_sample_cache", {})
        for nq, s in self.__dict__.get("_sample_cache", {}).items():
            cache[nq] = {k: (v * factors[None, :] if k == "points" else v * factors[:, None]) for k, v in s.items()}


class NaturalModes:
    """The results a mode set of either subsystem adds to its fields (mixed into :class:`ModeSet`
    and :class:`modal.vertical.VerticalModeSet` before their field-set class)."""

    @property
    def omega(self) -> np.ndarray:
        """Natural circular frequencies [rad/s], ascending, shape (n_modes,) (a copy)."""
        return self._omega.copy()

    @property
    def frequencies_hz(self) -> np.ndarray:
        """Natural frequencies [Hz], ascending, shape (n_modes,)."""
        return self._omega / (2.0 * math.pi)

    @property
    def n_modes(self) -> int:
        """Number of modes."""
        return len(self)

    @functools.cached_property
    def mass_matrix(self) -> np.ndarray:
        """Modal mass matrix in the subsystem's inner product (Eq. (37) for the horizontal one); identity to round-off."""
        return self.inner_product()

    @functools.cached_property
    def stiffness_matrix(self) -> np.ndarray:
        """Modal stiffness matrix (``diag(omega**2)`` to round-off)."""
        return self.stiffness_product()


class FieldSet(LinkFieldSet):
    """A set of deflection fields y2 = phi, y3 = psi, T2 = eta (and theta1) of one configuration.

    It holds, per field, the coefficients of the exact link solutions at one circular
    frequency each; :class:`ModeSet` is the set of natural modes, and the exact static or
    harmonic solutions of :mod:`modal.response` are field sets too.

    Parameters
    ----------
    equation : FrequencyEquation
        The configuration (parameters, angles, joint, torsion) and the unknowns' layout.
    omega : array_like, shape (n,)
        Circular frequency of each field [rad/s].
    coefficients : array_like, shape (n, equation.size)
        Coefficients of each field in the bases of :mod:`modal.basis`.
    series2, series3 : array_like of bool, shape (n,)
        Basis used for links 2 and 3 in each field.
    basis_omega : array_like, shape (n,), optional
        Frequency at which each field solves the link equations, if not ``omega`` (the modes of
        a cluster of nearly coincident roots are Ritz vectors at the cluster's mean frequency).
    """

    _WAVENUMBERS = ("_lam", "_mu", "_kap")
    _QUAD_WAVES = (("_lam", "L2"), ("_mu", "L3"))

    # --- configuration -------------------------------------------------------------
    @property
    def theta2(self) -> float:
        """Shoulder angle from the vertical axis [rad]."""
        return self._eq.theta2

    @property
    def joint(self) -> Joint:
        """The joint-1 model."""
        return self._eq.joint

    @property
    def torsion(self) -> bool:
        """Whether link-2 torsion is modelled."""
        return self._eq.torsion

    # --- fields --------------------------------------------------------------------
    def _bending_values(self, link: int, x: np.ndarray, n_deriv: int) -> np.ndarray:
        """The bending basis of link 2 or 3 at points x, derivatives 0 .. n_deriv - 1, shape (n, p, n_deriv, 4).

        :func:`modal.basis.bending_basis`; the gravity-preloaded fields (:mod:`modal.gravity`) use
        their members' beam-column bases instead.
        """
        from .basis import bending_basis

        if link == 2:
            return bending_basis(self._lam, x, self.params.L2, self._series2, n_deriv=n_deriv)
        return bending_basis(self._mu, x, self.params.L3, self._series3, n_deriv=n_deriv)

    def phi(self, x2, *, derivative: int = 0) -> np.ndarray:
        """Link-2 bending deflection y2 (or its ``derivative``-th x-derivative).

        Parameters
        ----------
        x2 : array_like
            Points on link 2, 0 <= x2 <= L2 [m].
        derivative : int, optional
            0 to 4.

        Returns
        -------
        numpy.ndarray, shape (n, len(x2))
        """
        x = self._points("x2", x2, self.params.L2)
        B = self._bending_values(2, x, derivative + 1)[:, :, derivative]
        return np.einsum("mpk,mk->mp", B, self._coef[:, self._eq.ia])

    def psi(self, x3, *, derivative: int = 0) -> np.ndarray:
        """Link-3 bending deflection y3 (or a derivative) at points ``x3`` in [0, L3] (m, m/m, ...).

        Returns
        -------
        numpy.ndarray, shape (n, len(x3))
        """
        x = self._points("x3", x3, self.params.L3)
        B = self._bending_values(3, x, derivative + 1)[:, :, derivative]
        return np.einsum("mpk,mk->mp", B, self._coef[:, self._eq.ib])

    def eta(self, x2, *, derivative: int = 0) -> np.ndarray:
        """Link-2 twist T2 (or a derivative) at points ``x2`` in [0, L2] (rad, rad/m, ...).

        Zero when torsion is not modelled.

        Returns
        -------
        numpy.ndarray, shape (n, len(x2))
        """
        x = self._points("x2", x2, self.params.L2)
        if not self.torsion:
            return np.zeros((len(self), x.size))
        from .basis import torsion_basis

        T = torsion_basis(self._kap, x, n_deriv=derivative + 1)[:, :, derivative]
        return np.einsum("mpk,mk->mp", T, self._coef[:, self._eq.ic])

    @property
    def theta1(self) -> np.ndarray:
        """Joint-1 angle of each field, ``y2'(0)/sin(theta2)`` [rad]; zeros when clamped."""
        if self._eq.it is None:
            return np.zeros(len(self))
        return self._coef[:, self._eq.it].copy()

    # --- inner products ------------------------------------------------------------
    def _samples(self, n_quad: int) -> dict:
        """Fields sampled once for the inner products: Gauss-Legendre nodes and end points.

        Keys: ``y2``, ``y2xx``, ``y3``, ``y3xx``, ``t2``, ``t2x`` (n, n_quad) at the nodes, and
        ``points`` (6, n): y2(L2), y2'(L2), y3(L3), y3'(L3), T2(L2), theta1.
        """
        cache = self.__dict__.setdefault("_sample_cache", {})
        if n_quad in cache:
            return cache[n_quad]
        from .basis import torsion_basis

        p, eq = self.params, self._eq
        t, _ = gauss_legendre(n_quad)
        u = 0.5 * (t + 1.0)
        B2 = self._bending_values(2, np.concatenate([u * p.L2, [p.L2]]), 3)
        B3 = self._bending_values(3, np.concatenate([u * p.L3, [p.L3]]), 3)
        a, b = self._coef[:, eq.ia], self._coef[:, eq.ib]
        y2 = np.einsum("mpdk,mk->mdp", B2, a)
        y3 = np.einsum("mpdk,mk->mdp", B3, b)
        n = len(self)
        if self.torsion:
            T = torsion_basis(self._kap, np.concatenate([u * p.L2, [p.L2]]), n_deriv=2)
            t2 = np.einsum("mpdk,mk->mdp", T, self._coef[:, eq.ic])
        else:
            t2 = np.zeros((n, 2, n_quad + 1))
        s = {"y2": y2[:, 0, :-1], "y2xx": y2[:, 2, :-1], "y3": y3[:, 0, :-1], "y3xx": y3[:, 2, :-1],
             "t2": t2[:, 0, :-1], "t2x": t2[:, 1, :-1],
             "points": np.stack([y2[:, 0, -1], y2[:, 1, -1], y3[:, 0, -1], y3[:, 1, -1], t2[:, 0, -1], self.theta1])}
        cache[n_quad] = s
        return s

    def inner_product(self, other: "FieldSet | None" = None) -> np.ndarray:
        """Eq. (37)'s mass inner product ``<self_i, other_j>``, with this configuration's weights.

        Parameters
        ----------
        other : FieldSet, optional
            Fields to project on (default: ``self``); they may belong to another
            configuration of the same arm, whose fields are then weighted with this one's
            point inertias (Jc(theta3), J1): the projection used to carry a modal state from
            one configuration to the next.

        Returns
        -------
        numpy.ndarray, shape (len(self), len(other))
        """
        other = self if other is None else other
        p = self.params
        wq, a, b = self._quadrature(other)
        M = (0.5 * p.L2 * p.rho2) * (a["y2"] * wq) @ b["y2"].T + (0.5 * p.L3 * p.rho3) * (a["y3"] * wq) @ b["y3"].T
        if self.torsion and other.torsion:
            M += (0.5 * p.L2 * p.b2) * (a["t2"] * wq) @ b["t2"].T
        weights = np.array([p.Mc, p.Ic, p.Mtip, p.Itip, self._eq.Jc,
                            p.J1 if isinstance(self.joint, PinnedSpring) else 0.0])
        M += (a["points"] * weights[:, None]).T @ b["points"]
        return M

    def stiffness_product(self, other: "FieldSet | None" = None) -> np.ndarray:
        """The strain-energy inner product (docs/model.md): ``int EI2 phi_i'' phi_j'' + ... + K1 theta1_i theta1_j``.

        Returns
        -------
        numpy.ndarray, shape (len(self), len(other))
        """
        other = self if other is None else other
        p = self.params
        wq, a, b = self._quadrature(other)
        K = (0.5 * p.L2 * p.EI2) * (a["y2xx"] * wq) @ b["y2xx"].T + (0.5 * p.L3 * p.EI3) * (a["y3xx"] * wq) @ b["y3xx"].T
        if self.torsion and other.torsion:
            K += (0.5 * p.L2 * p.GJ2) * (a["t2x"] * wq) @ b["t2x"].T
        K1 = self.joint.K1 if isinstance(self.joint, PinnedSpring) else 0.0
        K += K1 * np.outer(self.theta1, other.theta1)
        return K

    # --- output maps ---------------------------------------------------------------
    @property
    def tip_deflection(self) -> np.ndarray:
        """Horizontal tip deflection y3(L3) of each field [m per unit coordinate]."""
        return self.psi([self.params.L3])[:, 0]

    def bending_strain(self, link: int, x: float, r: float) -> np.ndarray:
        """Bending surface strain ``-r y''(x)`` at a gauge (tension positive on the +y side).

        Parameters
        ----------
        link : {2, 3}
        x : float
            Gauge position along the link from its root [m].
        r : float
            Distance of the gauge from the neutral axis [m].
        """
        if link == 2:
            return -r * self.phi([x], derivative=2)[:, 0]
        if link == 3:
            return -r * self.psi([x], derivative=2)[:, 0]
        shown = repr(int(link)) if isinstance(link, (int, np.integer)) else repr(link)
        raise ValueError(f"link = {shown} is not allowed: it must be 2 or 3")

    def shear_strain(self, x: float, r: float) -> np.ndarray:
        """Torsional shear strain ``r T2'(x)`` on link 2 at a gauge at ``x`` [m], radius ``r`` [m]."""
        return r * self.eta([x], derivative=1)[:, 0]

    @property
    def joint_torque(self) -> np.ndarray:
        """Torque the arm exerts on joint 1 about the vertical axis [N m per unit coordinate].

        ``sin(theta2) EI2 y2''(0) + cos(theta2) GJ2 T2'(0)``: the bending moment's and the
        link-2 torque's components on the joint axis. For the clamped joint this is the
        reaction torque; at theta2 = 90 deg it is docs/model.md's ``EI2 y2''(0) sin(theta2)``.
        """
        p = self.params
        return (math.sin(self.theta2) * p.EI2 * self.phi([0.0], derivative=2)[:, 0]
                + math.cos(self.theta2) * p.GJ2 * self.eta([0.0], derivative=1)[:, 0])


class ModeSet(NaturalModes, FieldSet):
    """The n lowest system modes of one configuration, mass-normalized by Eq. (37).

    Returned by :func:`solve_modes`; see :class:`FieldSet` for shapes and output maps.

    Examples
    --------
    >>> import math
    >>> from modal import ArmParameters, Clamped, solve_modes
    >>> m = solve_modes(ArmParameters.preset(), theta2=math.pi / 2, theta3=0.0, joint=Clamped(), n_modes=3)
    >>> m.frequencies_hz.shape
    (3,)
    >>> bool(np.allclose(m.mass_matrix, np.eye(3), atol=1e-9))
    True
    >>> m                                          # doctest: +ELLIPSIS
    ModeSet(joint=Clamped(), theta2=1.5708, theta3=0, torsion=True, n_modes=3, frequencies_hz=[1.68..., 5.00..., 16.92...])
    """

    #: Hook of :func:`modal.response.static_gain`: a function ``(modes, gauges) -> (7, 5)`` for a mode set whose
    #: exact statics are not the gravity-free ones (gravity's mode sets set it), or None.
    static_gain_override = None

    def __repr__(self) -> str:
        """The configuration (angles in rad, as in the API) and the frequencies [Hz]."""
        hz = ", ".join(f"{float(f):.6g}" for f in self.frequencies_hz)
        return (f"ModeSet(joint={self.joint!r}, theta2={float(self.theta2):.6g}, theta3={float(self.theta3):.6g}, "
                f"torsion={self.torsion}, n_modes={self.n_modes}, frequencies_hz=[{hz}])")

    @property
    def tau1_participation(self) -> np.ndarray:
        """Modal force per unit joint-1 torque, ``phi_j'(0)/sin(theta2)`` (zeros when clamped)."""
        return self.theta1

    @property
    def tip_force_participation(self) -> np.ndarray:
        """Modal force per unit horizontal tip force, ``psi_j(L3)``."""
        return self.tip_deflection


def solve_modes(
    params: ArmParameters,
    *,
    theta2: float,
    theta3: float,
    joint: Joint,
    n_modes: int = 4,
    torsion: bool = True,
    guess: np.ndarray | None = None,
    gravity: float = 0.0,
    coupling: bool = False,
    sag: bool = False,
    shoulder=None,
    elbow=None,
) -> ModeSet:
    """The ``n_modes`` lowest horizontal system modes without gravity (the solver :func:`modal.solve_modes` calls).

    :func:`modal.solve_modes` (:mod:`modal.solvers`) is the public entry: it takes ``gravity``,
    ``coupling``, ``sag``, ``shoulder`` and ``elbow`` too. Here they are deprecated: given with
    ``gravity > 0`` they are passed on to it with a :class:`DeprecationWarning`.

    Parameters
    ----------
    params, theta2, theta3, joint, n_modes, torsion, guess
        As :func:`modal.solve_modes`.
    gravity, coupling, sag, shoulder, elbow
        Deprecated here (see above).

    Returns
    -------
    ModeSet

    Raises
    ------
    ValueError, TypeError
        As :func:`modal.solve_modes`.

    Examples
    --------
    >>> import math
    >>> from modal import ArmParameters, PinnedSpring
    >>> m = solve_modes(ArmParameters.preset("paper"), theta2=math.pi / 2, theta3=math.radians(30),
    ...                 joint=PinnedSpring(K1=100.0), n_modes=4)
    >>> m.n_modes, bool(np.all(np.diff(m.frequencies_hz) > 0))
    (4, True)
    """
    check_int_in_range("n_modes", n_modes, 1, MAX_MODES)
    check_in_range("gravity", gravity, 0.0, 100.0, unit="m/s^2")
    if gravity > 0.0:
        import warnings

        warnings.warn("modal.modes.solve_modes(gravity=...) is deprecated: call modal.solve_modes (modal.solvers), "
                      "which dispatches gravity", DeprecationWarning, stacklevel=2)
        from .solvers import solve_modes as dispatch

        return dispatch(params, theta2=theta2, theta3=theta3, joint=joint, n_modes=n_modes, torsion=torsion,
                        guess=guess, gravity=gravity, coupling=coupling, sag=sag, shoulder=shoulder, elbow=elbow)
    if coupling is not False or sag is not False or shoulder is not None or elbow is not None:
        raise ValueError(f"coupling = {coupling!r}, sag = {sag!r}, shoulder = {shoulder!r}, elbow = {elbow!r}: these "
                         f"options act only with gravity > 0 (gravity = {gravity!r} m/s^2)")
    eq = FrequencyEquation(params, theta2, theta3, joint, torsion=torsion)
    rigid = isinstance(joint, PinnedSpring) and joint.K1 == 0.0
    return build_modeset(eq, lowest_roots(eq, n_modes, 1 if rigid else 0, guess))


def lowest_roots(eq, n_modes: int, n_rigid: int, guess, *, window: float = 0.02) -> np.ndarray:
    """The ``n_modes`` lowest circular frequencies of ``eq`` (a :class:`~modal.frequency.RootFinder`),
    the first ``n_rigid`` of them the rigid modes at exactly 0; ``guess`` seeds brackets of relative
    half-width ``window`` (each checked by the count; the cold search where a check fails)."""
    ks = np.arange(n_rigid + 1, n_modes + 1)
    omega = np.zeros(n_modes)
    if ks.size:
        brackets = _seeded_brackets(eq, ks, guess, window) if guess is not None else None
        if brackets is None:
            lo, hi, mk = eq.isolate(ks)
        else:
            lo, hi, mk = brackets
        w = np.where(mk == 1, 0.0, 0.5 * (lo + hi))  # roots coinciding to 8 ulp: repeated values
        single = mk == 1
        if single.any():
            w[single] = eq.polish(lo[single], hi[single], indices=ks[single])
        omega[ks - 1] = w
    return omega


def _seeded_brackets(eq: FrequencyEquation, ks: np.ndarray, guess, window: float = 0.02) -> tuple | None:
    g = np.asarray(guess, dtype=float).ravel()
    if g.size < ks.max() or not np.all(np.isfinite(g)) or np.any(g[ks - 1] <= 0):
        return None
    w = g[ks - 1]
    if np.any(np.diff(w) <= 0):
        return None
    gaps = np.minimum(np.diff(np.concatenate([[0.0], w])), np.diff(np.concatenate([w, [2 * w[-1]]])))
    delta = np.minimum(window * w, 0.3 * gaps)
    lo, hi = w - delta, w + delta
    J = eq.count(np.concatenate([lo, hi]))
    if np.array_equal(J[: ks.size], ks - 1) and np.array_equal(J[ks.size:], ks):
        return lo, hi, np.ones(ks.size, dtype=int)
    return None


#: Roots closer than this (relative) form a cluster whose shapes are found together.
CLUSTER_RTOL = 1e-7


def root_clusters(omega: np.ndarray, rtol: float = CLUSTER_RTOL) -> list[np.ndarray]:
    """Index groups of consecutive roots (ascending ``omega``) closer than ``rtol`` relative to each other.

    Examples
    --------
    >>> [g.tolist() for g in root_clusters(np.array([1.0, 2.0, 2.00000001, 3.0]), rtol=1e-4)]
    [[0], [1, 2], [3]]
    """
    groups, start = [], 0
    for k in range(1, omega.size + 1):
        if k == omega.size or omega[k] - omega[k - 1] > rtol * omega[k]:
            groups.append(np.arange(start, k))
            start = k
    return groups


def build_modeset(eq: FrequencyEquation, omega: np.ndarray, *, cls: type | None = None,
                   sign_rows: tuple[int, ...] = (2, 4, 0, 5)) -> ModeSet:
    """Mass-normalized shapes for the roots ``omega``.

    An isolated root's shape is the null vector of H there. Within a cluster of nearly or exactly
    coincident roots the null vector of each is ill-determined (the two smallest singular values
    of H are then close), so the cluster's shapes are found together: the m smallest right
    singular vectors of H at the cluster's mean frequency span its modes, and a Rayleigh-Ritz
    solve with the Eq. (37) mass and the strain-energy products separates them (to first order
    in the roots' spacing, below CLUSTER_RTOL).

    Shared by both subsystems: ``cls`` is the mode-set class (default :class:`ModeSet`; the
    vertical subsystem's :class:`modal.vertical.VerticalModeSet`), built as
    ``cls(eq, omega, coefficients, series2, series3, basis_omega=...)``, and ``sign_rows`` the
    rows of its samples' ``"points"`` that fix each mode's sign, in order of preference. The
    null vectors come from ``eq.right_singular_vectors`` when it exists (an H solved with
    column scaling returns them unscaled), else from the SVD of ``eq.h_matrix``.
    """
    cls = ModeSet if cls is None else cls
    n = omega.size
    groups = root_clusters(omega)
    basis = omega.copy()
    for g in groups:
        basis[g] = omega[g].mean()
    s2, s3 = eq.series_masks(basis)
    if hasattr(eq, "right_singular_vectors"):
        vh = eq.right_singular_vectors(basis, s2, s3)
    else:
        H = eq.h_matrix(basis, s2, s3)
        _, _, vh = np.linalg.svd(H)
    coef = vh[:, -1, :].copy()
    for g in groups:
        m = g.size
        if m > 1:
            coef[g] = vh[g[0], -m:, :][::-1]
    raw = cls(eq, omega, coef, s2, s3, basis_omega=basis)
    M = raw.inner_product()
    factors = 1.0 / np.sqrt(np.diag(M))
    if any(g.size > 1 for g in groups):
        K = raw.stiffness_product()
        for g in groups:
            if g.size > 1:  # Rayleigh-Ritz in the cluster's span: K x = w^2 M x, M-orthonormal x
                Lc = np.linalg.cholesky(M[np.ix_(g, g)])
                Li = np.linalg.inv(Lc)
                _, X = np.linalg.eigh(Li @ K[np.ix_(g, g)] @ Li.T)
                coef[g] = (Li.T @ X).T @ coef[g]
            else:
                coef[g] *= factors[g][:, None]
        raw = cls(eq, omega, coef, s2, s3, basis_omega=basis)
        factors = np.ones(n)
    # deterministic sign: tip deflection positive (else elbow twist, else elbow deflection, else theta1)
    pts = raw._samples(raw._n_quad())["points"] * factors[None, :]
    ref = pts[list(sign_rows)]
    scale = np.abs(ref).max(axis=0, initial=0.0)
    for j in range(n):
        for r in range(ref.shape[0]):
            if abs(ref[r, j]) > 1e-6 * max(scale[j], 1e-300):
                factors[j] = math.copysign(factors[j], ref[r, j])
                break
    modes = cls(eq, omega, coef * factors[:, None], s2, s3, basis_omega=basis)
    raw._scaled_copy_of_samples(modes, factors)
    return modes
