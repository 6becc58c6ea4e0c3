"""The horizontal system modes with gravity's axial preload: exact beam-column links, their rows and count.

:func:`solve_gravity_modes` (reached as ``modal.solve_modes(..., gravity=g)``) solves the horizontal
(out-of-plane) subsystem of docs/model.md sections 1-8 with the axial force that the weights put in
each link (docs/model.md section 12):

    N2(x) = -g cos(theta2) [rho2 (L2 - x) + Mc + rho3 L3 + Mtip]
    N3(x) = -g cos(theta2 - theta3) [rho3 (L3 - x) + Mtip]              (tension positive)

the same N as the vertical subsystem's preload (docs/model.md 10.9), here acting on the
out-of-plane bending y2, y3. The preload adds ``1/2 int N y'^2`` to the strain energy, so

- each link is a :class:`modal.preloaded.PreloadedBendingMember` (``EI y'''' - (N y')' = rho w^2 y``,
  exact bases at every frequency);
- every shear in a boundary row becomes ``EI y''' - N y'``: the elbow's shear balance (E4) and the
  tip's (T2); the moment rows, the torsion and the joint rows are unchanged;
- the Wittrick-Williams count is kept: ``J = J0 + s{K}`` with the members' exact dynamic stiffness
  and their clamped-clamped counts J0 (the member's own Wittrick-Williams count on its segments);
- the modes are orthonormal in the unchanged Eq. (37) mass inner product, and the stiffness
  product gains ``int N2 y2i' y2j' + int N3 y3i' y3j'``.

This is ``gravity=`` alone. The lateral-torsional coupling under the weights' in-plane moment and
shear (``coupling=True``) and the linearization about the exact static sag (``sag=True``) are
:class:`CoupledGravityFrequencyEquation` below, with :class:`SaggedState` the sag itself
(docs/model.md 12.3, 12.4).
"""

from __future__ import annotations

import math

import numpy as np

from ._validation import check_bool, check_in_range, check_int_in_range
from .basis import torsion_end_values
from .frequency import FrequencyEquation, check_configuration, rod_member
from .gravity_statics import gravity_static_gain
from .joints import Joint, PinnedSpring
from .modes import MAX_MODES, FieldSet, ModeSet, build_modeset, gauss_legendre, lowest_roots
from .parameters import ArmParameters
from .preloaded import MAX_GRAVITY, CoupledBendingTorsionMember, PreloadedBendingMember, link_preloads

__all__ = ["GravityFrequencyEquation", "GravityFieldSet", "GravityModeSet", "solve_gravity_modes", "MAX_GRAVITY",
           "CoupledGravityFrequencyEquation", "CoupledGravityFieldSet", "CoupledGravityModeSet", "link_resultants",
           "SaggedState", "SAG_DEGREE", "SAG_MAX_DEGREE", "SAG_FIT_TOL"]


def _check_gravity(gravity: object) -> float:
    check_in_range("gravity", gravity, 0.0, MAX_GRAVITY, unit="m/s^2")
    if not float(gravity) > 0.0:
        raise ValueError(f"gravity = {gravity!r} m/s^2 is not allowed here: it must be > 0 "
                         "(without gravity use FrequencyEquation / solve_modes)")
    return float(gravity)


class GravityFrequencyEquation(FrequencyEquation):
    """The horizontal frequency equation with gravity's axial preload in the out-of-plane bending of both links.

    A :class:`~modal.frequency.FrequencyEquation` whose links are
    :class:`~modal.preloaded.PreloadedBendingMember` beam-columns carrying N2(x), N3(x) (module
    docstring); the elbow and tip shear rows read ``EI y''' - N y'``, and the Wittrick-Williams
    count uses the members' exact dynamic stiffness and clamped-clamped counts. The unknowns, the
    rows' order and every other row are those of the base class.

    Parameters
    ----------
    params : ArmParameters
    theta2, theta3 : float
        Shoulder angle from the upward vertical [rad] (0 standing, pi hanging) and relative elbow
        angle [rad] (link 3 at theta2 - theta3 from the upward vertical).
    joint : Clamped or PinnedSpring
    torsion : bool, optional
        Include link-2 torsion (default).
    gravity : float
        Gravitational acceleration [m/s^2], 0 < gravity <= :data:`MAX_GRAVITY`.

    Raises
    ------
    TypeError, ValueError
        For a bad argument, or a preload beyond :data:`modal.preloaded.PRELOAD_LIMIT`.

    Examples
    --------
    >>> from modal import ArmParameters, Clamped
    >>> eq = GravityFrequencyEquation(ArmParameters.preset(), 0.0, 0.0, Clamped(), gravity=9.81)
    >>> [round(n, 3) for n in eq.N2 + eq.N3]      # standing column: root, elbow, link 3's root, tip [N]
    [-21.405, -19.161, -3.661, -2.845]
    """

    def __init__(self, params: ArmParameters, theta2: float, theta3: float, joint: Joint, *, torsion: bool = True,
                 gravity: float):
        g = _check_gravity(gravity)
        check_in_range("theta2", theta2, 0.0, math.pi, unit="rad")
        check_in_range("theta3", theta3, -math.pi, math.pi, unit="rad")
        if not isinstance(params, ArmParameters):
            raise TypeError(f"params must be an ArmParameters, got {type(params).__name__}")
        self.gravity = g
        (a2, b2), (a3, b3) = link_preloads(params, g, theta2, theta3)
        members = []
        for i, (EI, rho, L, N0, N1) in ((2, (params.EI2, params.rho2, params.L2, a2, b2)),
                                        (3, (params.EI3, params.rho3, params.L3, a3, b3))):
            try:
                members.append(PreloadedBendingMember(EI, rho, L, N0=N0, N1=N1))
            except ValueError as err:
                raise ValueError(f"gravity = {g!r} m/s^2 at theta2 = {float(theta2)!r} rad is too large for "
                                 f"link {i}: {err}") from None
        self.member2, self.member3 = members
        #: axial forces at the root and the end of links 2 and 3 [N], tension positive
        self.N2 = (a2, a2 + b2 * params.L2)
        self.N3 = (a3, a3 + b3 * params.L3)
        n_root = 2 + (1 if torsion else 0) + (1 if isinstance(joint, PinnedSpring) else 0)
        self._row_elbow_shear = n_root + 3  # (E4), after (E1), (E2), (E3)
        super().__init__(params, theta2, theta3, joint, torsion=torsion)

    # ------------------------------------------------------------------ H(omega)
    def _end_values(self, omega, series2, series3):
        _, _, kap = self.wavenumbers(omega)
        Tb = torsion_end_values(kap, self.params.L2) if self.torsion else None
        return self.member2.end_values(omega, series2), self.member3.end_values(omega, series3), Tb

    def _assemble(self, B2, B3, Tb, w2, one) -> np.ndarray:
        """The rows of :meth:`FrequencyEquation._assemble` with the shears ``EI y''' - N y'`` in (E4) and (T2)."""
        H = super()._assemble(B2, B3, Tb, w2, one)
        Q2, P3, Q3 = B2[:, 1], B3[:, 0], B3[:, 1]
        r = self._row_elbow_shear
        # (E4): (EI2 y2''' - N2 y2')(L2) - (EI3 y3''' - N3 y3')(0) + w^2 Mc y2(L2) = 0
        H[:, r, self.ia] += -self.N2[1] * Q2[:, 1]
        H[:, r, self.ib] += self.N3[0] * P3[:, 1]
        # (T2): (EI3 y3''' - N3 y3')(L3) + w^2 Mtip y3(L3) = -F
        H[:, self.row_tip_force, self.ib] += -self.N3[1] * Q3[:, 1]
        return H

    # ------------------------------------------------------------------ Wittrick-Williams
    def _frame_stiffness(self, omega: np.ndarray, K2: np.ndarray, K3: np.ndarray) -> np.ndarray:
        p = self.params
        K = self._T2b.T @ K2 @ self._T2b
        K += self._T3b.T @ K3 @ self._T3b
        if self.torsion:
            _, _, kap = self.wavenumbers(omega)
            K += self._Tt.T @ rod_member(torsion_end_values(kap, p.L2), p.GJ2) @ self._Tt
        nd = len(self.dofs)
        K[:, np.arange(nd), np.arange(nd)] += self._lumped_stiff[None, :] - (omega**2)[:, None] * self._lumped_mass[None, :]
        return 0.5 * (K + K.transpose(0, 2, 1))

    def dynamic_stiffness(self, omega: np.ndarray) -> np.ndarray:
        """Exact dynamic stiffness of the preloaded frame on the joint dofs :attr:`dofs`, shape (m, nd, nd)."""
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        return self._frame_stiffness(omega, self.member2.dynamic_stiffness(omega)[0],
                                     self.member3.dynamic_stiffness(omega)[0])

    def member_count(self, omega: np.ndarray) -> np.ndarray:
        """J0: the preloaded members' clamped-clamped counts plus the torsion rod's ``floor(kappa L2 / pi)``."""
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        j0 = self.member2.clamped_count(omega) + self.member3.clamped_count(omega)
        if self.torsion:
            j0 = j0 + np.floor(self.wavenumbers(omega)[2] * self.params.L2 / np.pi).astype(int)
        return j0

    def count(self, omega: np.ndarray) -> np.ndarray:
        """Wittrick-Williams count with the preloaded members: natural frequencies strictly below omega.

        A destabilizing preload's modes with omega^2 <= 0 are counted too (J counts the eigenvalues
        omega_j^2 below omega^2).
        """
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        (K2, j2), (K3, j3) = self.member2.dynamic_stiffness(omega), self.member3.dynamic_stiffness(omega)
        j0 = j2 + j3
        if self.torsion:
            j0 = j0 + np.floor(self.wavenumbers(omega)[2] * self.params.L2 / np.pi).astype(int)
        return self._ww_count(omega, j0, first=self._frame_stiffness(omega, K2, K3))


class _GravityFields:
    """Mixed into the field and mode sets of :class:`GravityFrequencyEquation`: the members' bases instead
    of :mod:`modal.basis`, and the geometric stiffness in the stiffness product."""

    def _bending_values(self, link: int, x: np.ndarray, n_deriv: int) -> np.ndarray:
        eq = self._eq
        if link == 2:
            return eq.member2.basis(self._basis_omega, x, self._series2, n_deriv)
        return eq.member3.basis(self._basis_omega, x, self._series3, n_deriv)

    def stiffness_product(self, other=None) -> np.ndarray:
        """The strain-energy inner product with the preload: :meth:`FieldSet.stiffness_product` plus
        ``int N2 y2i' y2j' + int N3 y3i' y3j'``.

        Returns
        -------
        numpy.ndarray, shape (len(self), len(other))
        """
        other = self if other is None else other
        K = super().stiffness_product(other)
        p, eq = self.params, self._eq
        wq, _, _ = self._quadrature(other)
        u = 0.5 * (gauss_legendre(wq.size)[0] + 1.0)
        x2, x3 = u * p.L2, u * p.L3
        K += (0.5 * p.L2) * (self.phi(x2, derivative=1) * (wq * eq.member2.N(x2))) @ other.phi(x2, derivative=1).T
        K += (0.5 * p.L3) * (self.psi(x3, derivative=1) * (wq * eq.member3.N(x3))) @ other.psi(x3, derivative=1).T
        return K

    @property
    def gravity(self) -> float:
        """Gravitational acceleration of the preload [m/s^2]."""
        return self._eq.gravity


class GravityFieldSet(_GravityFields, FieldSet):
    """Horizontal fields of a configuration with gravity's preload (:class:`GravityFrequencyEquation`)."""


class GravityModeSet(_GravityFields, ModeSet):
    """The horizontal system modes with gravity's preload; a :class:`~modal.modes.ModeSet` in every other respect.

    Orthonormal in the unchanged Eq. (37) mass inner product; :attr:`stiffness_matrix` includes
    ``int N y_i' y_j'`` and is ``diag(omega**2)`` to round-off.
    """

    static_gain_override = staticmethod(gravity_static_gain)  # the exact statics of the preloaded energy

    def __repr__(self) -> str:
        """The configuration (angles in rad), the gravity [m/s^2] and the frequencies [Hz]."""
        hz = ", ".join(f"{float(f):.6g}" for f in self.frequencies_hz)
        return (f"GravityModeSet(joint={self.joint!r}, theta2={float(self.theta2):.6g}, "
                f"theta3={float(self.theta3):.6g}, torsion={self.torsion}, gravity={self.gravity:.6g}, "
                f"n_modes={self.n_modes}, frequencies_hz=[{hz}])")


def solve_gravity_modes(
    params: ArmParameters,
    *,
    theta2: float,
    theta3: float,
    joint: Joint,
    gravity: float,
    n_modes: int = 4,
    torsion: bool = True,
    guess: np.ndarray | None = None,
    coupling: bool = False,
    sag: bool = False,
    shoulder=None,
    elbow=None,
) -> GravityModeSet:
    """The ``n_modes`` lowest horizontal system modes with gravity's axial preload (``solve_modes(..., gravity=)``).

    Parameters
    ----------
    params : ArmParameters
    theta2 : float
        Shoulder angle from the upward vertical [rad], 0..pi (0: link 2 standing, pi: hanging).
    theta3 : float
        Relative elbow angle [rad], -pi..pi (positive turns link 3 up).
    joint : Clamped or PinnedSpring
    gravity : float
        Gravitational acceleration [m/s^2], 0 < gravity <= 100.
    n_modes : int, optional
        Number of modes, 1..60.
    torsion : bool, optional
        Include link-2 torsion (default).
    guess : array_like, optional
        Circular frequencies of a nearby configuration [rad/s] to seed the brackets (checked by
        the count).
    coupling : bool, optional
        Add the lateral-torsional coupling of the links under the weights' in-plane moment and
        shear (exact: :class:`CoupledGravityFrequencyEquation`; needs torsion). Default False: the
        axial preload alone.
    sag : bool, optional
        Linearize about the exact (nonlinear) static sag instead of the unloaded configuration:
        the resultants, the links' in-plane curvature and the terms of order g^2 of the exact
        second-order energy (:class:`SaggedState`, docs/model.md 12.4; implies the coupling; needs
        EI2v = EI2 and EI3v = EI3). Default False. This is the complete model.
    shoulder, elbow : Clamped or SpringHinge, optional
        With ``sag=True``: joints 2 and 3 in the plane (default rigid). A servo spring turns
        statically by the weights' moment over K; the modes are those at the turned angles (the
        mode set's ``theta2``, ``theta3`` are these static angles).

    Returns
    -------
    GravityModeSet or CoupledGravityModeSet

    Raises
    ------
    ValueError, TypeError
        For a bad argument; a preload beyond the members' limit; a configuration that the preload
        makes statically unstable (or neutral: a free joint, K1 = 0, whose rigid rotation the
        preload does not stiffen).

    Examples
    --------
    >>> import math
    >>> from modal import ArmParameters, Clamped, solve_modes
    >>> p = ArmParameters.preset()
    >>> off = solve_modes(p, theta2=0.0, theta3=0.0, joint=Clamped(), n_modes=1).frequencies_hz[0]
    >>> up = solve_gravity_modes(p, theta2=0.0, theta3=0.0, joint=Clamped(), gravity=9.81, n_modes=1)
    >>> round(100 * float(up.frequencies_hz[0] / off - 1), 2)    # the standing column softens
    -7.07
    """
    check_int_in_range("n_modes", n_modes, 1, MAX_MODES)
    check_bool("coupling", coupling)
    check_bool("sag", sag)
    if coupling or sag:
        eq = CoupledGravityFrequencyEquation(params, theta2, theta3, joint, torsion=torsion, gravity=gravity, sag=sag,
                                             shoulder=shoulder, elbow=elbow)
        cls = CoupledGravityModeSet
    else:
        eq = GravityFrequencyEquation(params, theta2, theta3, joint, torsion=torsion, gravity=gravity)
        cls = GravityModeSet
    unstable = eq.unstable_count()
    free = isinstance(joint, PinnedSpring) and joint.K1 == 0.0 and joint.root_twist and cls is CoupledGravityModeSet
    window = 0.02
    if guess is None:  # seed with the gravity-free roots at the same angles: the weights move them by < 8 %
        rigid = isinstance(joint, PinnedSpring) and joint.K1 == 0.0
        guess = lowest_roots(FrequencyEquation(params, eq.theta2, eq.theta3, joint, torsion=torsion), int(n_modes),
                       1 if rigid else 0, None)
        window = 0.08
    if free and unstable == 1:  # the rigid turn about the vertical: exactly neutral with the coupling (12.3)
        return build_modeset(eq, lowest_roots(eq, int(n_modes), 1, guess, window=window), cls=cls)
    if unstable:
        raise ValueError(
            f"gravity = {eq.gravity!r} m/s^2 at theta2 = {float(theta2)!r} rad, theta3 = {float(theta3)!r} rad with "
            f"joint={joint!r} is statically unstable or neutral: the preload's geometric stiffness leaves "
            f"{unstable} mode(s) with omega^2 <= 0 (a joint too soft, or free, for what stands above it); "
            "stiffen the joint or choose angles at which the links hang")
    return build_modeset(eq, lowest_roots(eq, int(n_modes), 0, guess, window=window), cls=cls)


# ====================================================================== the in-plane moment's coupling (exact)
def link_resultants(params: ArmParameters, theta2: float, theta3: float, gravity: float):
    """The weights' static stress resultants of both links as ascending polynomial coefficients in x.

    For each link ``(N, V, M)``: the axial force (tension positive), the in-plane shear along
    ``n = t x e_y`` and the in-plane bending moment about e_y (``M' = V``), docs/model.md 12.3::

        M2 = g s2 [rho2 (L2 - x)^2 / 2 + (Mc + rho3 L3 + Mtip)(L2 - x)] + g s23 (rho3 L3^2 / 2 + Mtip L3)
        M3 = g s23 [rho3 (L3 - x)^2 / 2 + Mtip (L3 - x)]

    Parameters
    ----------
    params : ArmParameters
    theta2, theta3 : float
        Angles [rad] (theta2 from the upward vertical, link 3 at theta2 - theta3).
    gravity : float
        [m/s^2].

    Returns
    -------
    tuple of two tuples of numpy.ndarray
        ``((N2, V2, M2), (N3, V3, M3))``, coefficients of 1, x, x^2.

    Examples
    --------
    >>> import math
    >>> (N2, V2, M2), _ = link_resultants(ArmParameters.preset(), math.pi / 2, 0.0, 9.81)
    >>> round(float(M2[0]), 2)      # the root moment of the level arm [N m]
    12.24
    """
    p, g = params, float(gravity)
    s2, c2 = math.sin(theta2), math.cos(theta2)
    s23, c23 = math.sin(theta2 - theta3), math.cos(theta2 - theta3)
    m3 = p.rho3 * p.L3 + p.Mtip
    out = []
    for (rho, L, lump, s, c, extra) in ((p.rho2, p.L2, p.Mc + m3, s2, c2, g * s23 * (p.rho3 * p.L3**2 / 2 + p.Mtip * p.L3)),
                                        (p.rho3, p.L3, p.Mtip, s23, c23, 0.0)):
        mb = np.array([rho * L + lump, -rho])                      # mass beyond x
        N = -g * c * mb
        V = -g * s * mb
        # M = g s [rho (L - x)^2 / 2 + lump (L - x)] + extra
        M = np.array([g * s * (rho * L**2 / 2 + lump * L) + extra, -g * s * (rho * L + lump), g * s * rho / 2])
        out.append((N, V, M))
    return tuple(out)


def _particular_series(nu, beta, q, f, n_terms):
    """Series in z of the solution of ``w'''' = ((nu + beta z) w')' + q w + f`` with zero initial data."""
    nu = np.asarray(nu, dtype=float)
    a = np.zeros(nu.shape + (n_terms,))
    for k in range(n_terms - 4):
        a[..., k + 4] = ((k + 2) * (k + 1) * nu * a[..., k + 2] + (k + 1) ** 2 * beta * a[..., k + 1]
                         + q * a[..., k] + (f if k == 0 else 0.0)) / ((k + 1) * (k + 2) * (k + 3) * (k + 4))
    return a


#: Chebyshev degree of the sag's collocation on each link (theta and M converge to round-off well below it).
SAG_DEGREE = 40
#: Largest Chebyshev degree of the sagged links' coefficient functions (docs/model.md 12.4).
SAG_MAX_DEGREE = 24
#: Relative accuracy the sagged links' coefficient fits reach (checked against the ODE solution).
SAG_FIT_TOL = 1e-12


class SaggedState:
    """The arm's exact in-plane static equilibrium under its weight (joints 2 and 3 rigid in the plane).

    The inextensible elastica along both links, arc length x from each link's root::

        theta' = M / EIv,    M' = V = -g m_b(x) sin(theta),    N = -g m_b(x) cos(theta)

    theta the tangent's angle from the upward vertical (theta2 at the shoulder, jumping by -theta3 at
    the elbow), m_b the mass beyond x (the links' and the lumps'), M the weights' in-plane bending
    moment (continuous through the elbow, 0 at the tip), V = M' the in-plane shear along
    ``n = t x e_y`` and N the axial force (tension positive): exact dead-load resultants on the sagged
    geometry. Solved by Newton on a Chebyshev collocation of theta (degree :data:`SAG_DEGREE` per link, M
    integrated exactly from the tip inwards; numpy only, so an FMU can run it in any host), then
    each link's theta, M, N as one Chebyshev interpolant of the lowest degree (<= :data:`SAG_MAX_DEGREE`)
    that reproduces the ODE solution to :data:`SAG_FIT_TOL`, handed on as ascending power
    coefficients in x (V = M' of the same polynomial, so M' = V holds exactly).

    Parameters
    ----------
    params : ArmParameters
    theta2, theta3 : float
        Commanded angles [rad].
    gravity : float
        [m/s^2], > 0.
    shoulder, elbow : Clamped or SpringHinge, optional
        Joints 2 and 3 in the plane (default rigid). A servo spring K turns by the weights' moment
        there over K: the root tangent is ``theta2 + M(0)/K2`` and the elbow's jump
        ``-theta3 + M(L2)/K3`` (:attr:`theta2_static`, :attr:`theta3_static`).

    Raises
    ------
    ValueError
        For a free hinge (K = 0: no static equilibrium), if the shooting does not converge (a sag
        far beyond the linearization's use) or a fit misses its tolerance.

    Examples
    --------
    >>> import math
    >>> s = SaggedState(ArmParameters.preset(), math.pi / 2, 0.0, 9.81)
    >>> round(math.degrees(s.elbow_turn), 1), round(1e3 * s.tip_drop, 1)   # elbow turn [deg], tip drop [mm]
    (8.3, 144.9)
    """

    def __init__(self, params: ArmParameters, theta2: float, theta3: float, gravity: float, *, shoulder=None,
                 elbow=None):
        from .joints import Clamped, SpringHinge

        p, g = params, float(gravity)
        EI2v, EI3v = p.in_plane_rigidities()
        self.params, self.theta2, self.theta3, self.gravity = p, float(theta2), float(theta3), g
        flex = []
        for name, j in (("shoulder", shoulder), ("elbow", elbow)):
            if j is None or isinstance(j, Clamped):
                flex.append(0.0)
            elif isinstance(j, SpringHinge):
                if not j.K > 0.0:
                    raise ValueError(f"{name} = {j!r} is not allowed with the sag: a free hinge (K = 0) has no static "
                                     "equilibrium under the weights (K must be > 0)")
                flex.append(1.0 / j.K)
            else:
                raise TypeError(f"{name} must be None, Clamped() or SpringHinge(K), got {j!r}")
        c2, c3 = flex          # joint compliances [rad/(N m)]
        m3 = p.rho3 * p.L3 + p.Mtip
        links = ((p.L2, p.rho2, p.Mc + m3, EI2v), (p.L3, p.rho3, p.Mtip, EI3v))
        self._links = links
        # Chebyshev-Lobatto collocation of theta on each link; M by the exact statics from the tip inwards,
        # M(x) = M(end) + g int_x^end m_b sin(theta); theta(x) = theta(0) + int_0^x M / EIv; Newton on theta.
        D = SAG_DEGREE
        Cb = np.polynomial.chebyshev
        u = -np.cos(np.pi * np.arange(D + 1) / D)                      # -1 .. 1, both ends
        Vinv = np.linalg.inv(Cb.chebvander(u, D))                      # nodal values -> coefficients
        Iu = np.zeros((D + 2, D + 1))
        for k in range(D + 1):
            e = np.zeros(D + 1); e[k] = 1.0
            Iu[:, k] = Cb.chebint(e, lbnd=-1.0)
        Qu = Cb.chebvander(u, D + 1) @ Iu @ Vinv                       # int_{-1}^{u_i} on [-1, 1]
        ops = []
        for (L, rho, lump, EIv) in links:
            Qf = 0.5 * L * Qu                                           # int_0^x
            Qb = Qf[-1][None, :] - Qf                                   # int_x^L
            x = 0.5 * L * (u + 1.0)
            ops.append((Qf, Qb, g * (rho * (L - x) + lump), EIv))
        n = D + 1
        last = np.zeros(n); last[-1] = 1.0
        first = np.zeros(n); first[0] = 1.0

        def evaluate(th):
            t2, t3 = th[:n], th[n:]
            (Qf2, Qb2, w2, E2), (Qf3, Qb3, w3, E3) = ops
            M3 = Qb3 @ (w3 * np.sin(t3))
            M2 = Qb2 @ (w2 * np.sin(t2)) + M3[0]
            r2 = t2 - (self.theta2 + c2 * M2[0] + Qf2 @ (M2 / E2))
            r3 = t3 - (t2[-1] - self.theta3 + c3 * M2[-1] + Qf3 @ (M3 / E3))
            # Jacobian of (r2, r3) in (t2, t3)
            dM3 = Qb3 * (w3 * np.cos(t3))[None, :]                      # dM3/dt3
            dM2_2 = Qb2 * (w2 * np.cos(t2))[None, :]                    # dM2/dt2
            dM2_3 = np.outer(np.ones(n), dM3[0])                        # dM2/dt3 (through M3(0))
            J = np.eye(2 * n)
            J[:n, :n] -= c2 * np.outer(np.ones(n), dM2_2[0]) + (Qf2 / E2) @ dM2_2
            J[:n, n:] -= c2 * np.outer(np.ones(n), dM2_3[0]) + (Qf2 / E2) @ dM2_3
            J[n:, :n] -= np.outer(np.ones(n), last) + c3 * np.outer(np.ones(n), dM2_2[-1])
            J[n:, n:] -= c3 * np.outer(np.ones(n), dM2_3[-1]) + (Qf3 / E3) @ dM3
            return np.concatenate([r2, r3]), J, M2, M3

        th = np.concatenate([np.full(n, self.theta2), np.full(n, self.theta2 - self.theta3)])
        ok = False
        for _ in range(100):
            r, J, M2, M3 = evaluate(th)
            nr = float(np.abs(r).max())
            if nr <= 1e-14 * (1.0 + abs(self.theta2)):
                ok = True
                break
            step = np.linalg.solve(J, r)
            lam = 1.0
            while lam > 1e-4:      # damped Newton: accept a step that reduces the residual
                trial = th - lam * step
                if float(np.abs(evaluate(trial)[0]).max()) < nr or nr < 1e-12:
                    th = trial
                    break
                lam *= 0.5
            else:
                break
        if not ok or not np.all(np.isfinite(th)):
            raise ValueError(f"gravity = {g!r} m/s^2 at theta2 = {self.theta2!r}, theta3 = {self.theta3!r} rad: the "
                             "static sag does not converge (a sag far beyond the linearization's range)")
        r, J, M2, M3 = evaluate(th)
        self._coef = [(Vinv @ th[:n], Vinv @ M2), (Vinv @ th[n:], Vinv @ M3)]
        M0, Me = float(M2[0]), float(M2[-1])
        #: the joints' static angles [rad]: link 2's root tangent and the elbow's relative angle (the commanded
        #: ones with rigid joints)
        self.theta2_static = self.theta2 + c2 * M0
        self.theta3_static = self.theta3 - c3 * Me
        #: the elbow's and the tip's in-plane turn by the sag [rad] (positive: down for a level arm), joints' turns
        #: included
        self.elbow_turn = float(th[n - 1]) - self.theta2
        self.tip_turn = float(th[-1]) - (self.theta2 - self.theta3)
        z = sum(float((ops[k][0] @ np.cos(th[k * n:(k + 1) * n]))[-1]) for k in range(2))
        r = sum(float((ops[k][0] @ np.sin(th[k * n:(k + 1) * n]))[-1]) for k in range(2))
        z0 = p.L2 * math.cos(self.theta2) + p.L3 * math.cos(self.theta2 - self.theta3)
        r0 = p.L2 * math.sin(self.theta2) + p.L3 * math.sin(self.theta2 - self.theta3)
        #: the tip's drop below its unloaded height [m]
        self.tip_drop = float(z0 - z)
        #: the tip's static displacement in the arm's plane from the unloaded (commanded) configuration,
        #: ``(outward, up)`` [m] (outward: horizontal, away from joint 1's axis; exact, joints' turns included)
        self.tip_displacement = (float(r - r0), float(z - z0))

    def state(self, link: int, x) -> tuple[np.ndarray, np.ndarray]:
        """``(theta, M)`` [rad, N m] on link 2 or 3 at arc lengths x [m] (the collocation's interpolants)."""
        L = self._links[link - 2][0]
        uu = 2.0 * np.atleast_1d(np.asarray(x, dtype=float)) / L - 1.0
        ct, cm = self._coef[link - 2]
        C = np.polynomial.chebyshev
        return C.chebval(uu, ct), C.chebval(uu, cm)

    def mass_beyond(self, link: int, x) -> np.ndarray:
        """m_b(x) [kg]: the mass beyond arc length x on link 2 or 3."""
        L, rho, lump, _ = self._links[link - 2]
        return rho * (L - np.asarray(x, dtype=float)) + lump

    def polynomial(self, link: int, fun, *, scale: float) -> np.ndarray:
        """Ascending power coefficients in x of ``fun(x, theta, M)`` on a link, to :data:`SAG_FIT_TOL` of ``scale``.

        The lowest even Chebyshev degree (6 .. :data:`SAG_MAX_DEGREE`) whose interpolant matches ``fun``
        on 97 check points; ValueError if none does.
        """
        C = np.polynomial.chebyshev
        L = self._links[link - 2][0]
        xt = np.linspace(0.0, L, 97)
        ft = fun(xt, *self.state(link, xt))
        tol = SAG_FIT_TOL * max(float(scale), float(np.abs(ft).max()), 1e-300)
        for deg in range(6, SAG_MAX_DEGREE + 1, 2):
            u = np.cos(np.pi * (np.arange(deg + 1) + 0.5) / (deg + 1))
            x = 0.5 * L * (u + 1.0)
            c = C.chebfit(u, fun(x, *self.state(link, x)), deg)
            pz = C.cheb2poly(c)                                # in u = 2x/L - 1
            out = np.zeros(pz.size)
            for k, ck in enumerate(pz):
                for j in range(k + 1):
                    out[j] += ck * math.comb(k, j) * (2.0 / L) ** j * (-1.0) ** (k - j)
            if np.abs(np.polynomial.polynomial.polyval(xt, out) - ft).max() <= tol:
                return out
        raise ValueError(f"the sagged link {link}'s coefficient misses {SAG_FIT_TOL:g} of its scale at Chebyshev degree "
                         f"{SAG_MAX_DEGREE} (a sag far beyond the linearization's range)")


class CoupledGravityFrequencyEquation(FrequencyEquation):
    """The horizontal frequency equation with the weights' preload and the in-plane moment's bending-torsion coupling.

    Link 2 is a :class:`modal.preloaded.CoupledBendingTorsionMember` (y2 and T2 together, preload
    N2, coupling ``p = M2/2, q = -M2/2, r = -V2/2``); link 3 a preloaded beam-column whose
    rigid twist ``T3 = sin(theta3) y2'(L2) + cos(theta3) T2(L2)`` (link 3's own torsion is not
    modelled) loads it through ``T3 int (p3 y3'' + r3 y3')``. With ``sag=True`` the links are the
    exactly sagged (curved) ones of :class:`SaggedState`: N, V, M on the sagged geometry, the
    in-plane curvature ``k0 = M/EIv`` (``p += -EI k0, q += GJ k0``), and the g^2 terms
    ``(GJ2 - EI2v) k0^2`` in link 2's and ``-M3 k03`` in link 3's axial force (docs/model.md 12.4),
    all as polynomials fitted to 1e-12. Unknowns: 6 coefficients of link 2, 4 of
    link 3, T3, and theta1 for the pinned joint; rows (docs/model.md 12.3): the root rows
    unchanged, the elbow's (E1), (E2), (E3') moment, (E4') shear, (E5') torque and T3's
    definition, the tip's moment and shear.

    Parameters
    ----------
    params : ArmParameters
    theta2, theta3 : float
        [rad].
    joint : Clamped or PinnedSpring
    torsion : bool, optional
        Must be True (the coupling acts between bending and twist).
    gravity : float
        [m/s^2], > 0.
    sag : bool, optional
        Linearize about the exact static sag (default False); needs EI2v = EI2 and EI3v = EI3.

    Examples
    --------
    >>> import math
    >>> from modal import ArmParameters, Clamped
    >>> eq = CoupledGravityFrequencyEquation(ArmParameters.preset(), math.pi / 2, 0.0, Clamped(), gravity=9.81)
    >>> eq.size, eq.count(np.array([2 * np.pi * 1.0, 2 * np.pi * 2.0])).tolist()
    (11, [0, 1])
    """

    def __init__(self, params: ArmParameters, theta2: float, theta3: float, joint: Joint, *, torsion: bool = True,
                 gravity: float, sag: bool = False, shoulder=None, elbow=None):
        g = _check_gravity(gravity)
        if (shoulder is not None or elbow is not None) and sag is not True:
            raise ValueError(f"shoulder = {shoulder!r}, elbow = {elbow!r}: the in-plane joints' static turns act only "
                             "with sag=True")
        check_in_range("theta2", theta2, 0.0, math.pi, unit="rad")
        check_in_range("theta3", theta3, -math.pi, math.pi, unit="rad")
        if not isinstance(params, ArmParameters):
            raise TypeError(f"params must be an ArmParameters, got {type(params).__name__}")
        if torsion is not True:
            raise ValueError(f"torsion = {torsion!r} is not allowed with the moment coupling: it couples link 2's "
                             "bending with its twist, so it needs torsion=True")
        if not isinstance(sag, bool):
            raise TypeError(f"sag must be a bool, got {sag!r}")
        self.gravity, self.sag = g, sag
        p = params
        (N2, V2, M2), (N3, V3, M3) = link_resultants(p, theta2, theta3, g)
        self.resultants = ((N2, V2, M2), (N3, V3, M3))
        EI2v, EI3v = p.in_plane_rigidities()
        pc2, qc2, rc2 = 0.5 * M2, -0.5 * M2, -0.5 * V2
        pc3, rc3 = 0.5 * M3, -0.5 * V3
        self.sagged = None
        if sag:  # the exact linearization about the exact sag (docs/model.md 12.4)
            if EI2v != p.EI2 or EI3v != p.EI3:
                raise ValueError(f"sag=True needs round (or square) sections, EI2v = EI2 and EI3v = EI3 (got EI2v = "
                                 f"{EI2v!r}, EI2 = {p.EI2!r}, EI3v = {EI3v!r}, EI3 = {p.EI3!r}): the terms of order g^2 "
                                 "that make the linearization exact are derived for them (docs/model.md 12.4); use "
                                 "coupling=True without the sag")
            st = self.sagged = SaggedState(p, theta2, theta3, g, shoulder=shoulder, elbow=elbow)
            W = g * (p.rho2 * p.L2 + p.Mc + p.rho3 * p.L3 + p.Mtip)   # the weight: scale of N
            Msc = W * (p.L2 + p.L3)
            polys = []
            for link, EI, EIv, GJ in ((2, p.EI2, EI2v, p.GJ2), (3, p.EI3, EI3v, 0.0)):
                M = st.polynomial(link, lambda x, th, M: M, scale=Msc)
                mb = (lambda lk: (lambda x: st.mass_beyond(lk, x)))(link)
                if link == 2:  # N + (GJ - EIv) k0^2
                    fN = lambda x, th, M, mb=mb, GJ=GJ, EIv=EIv: -g * mb(x) * np.cos(th) + (GJ - EIv) * (M / EIv) ** 2  # noqa: E731,E501
                else:          # N - M k0 (link 3's rigid twist, reduced: docs/model.md 12.4)
                    fN = lambda x, th, M, mb=mb, EIv=EIv: -g * mb(x) * np.cos(th) - M * M / EIv  # noqa: E731
                polys.append((M, np.polynomial.polynomial.polyder(M), st.polynomial(link, fN, scale=W)))
            (M2, V2, N2), (M3, V3, N3) = polys
            self.resultants = ((N2, V2, M2), (N3, V3, M3))
            pc2, qc2, rc2 = 0.5 * M2 - p.EI2 * M2 / EI2v, -0.5 * M2 + p.GJ2 * M2 / EI2v, -0.5 * V2
            pc3, rc3 = -0.5 * M3, -0.5 * V3        # 0.5 M3 - EI3 M3 / EI3v with EI3 = EI3v
            f3 = 0.0                                # p3'' - r3' = -(M3'' - V3') / 2 = 0 exactly
        else:
            f3 = float(2 * pc3[2] - rc3[1])
        self.coupling2 = (pc2, qc2, rc2)
        self.coupling3 = (pc3, rc3)
        try:
            self.member2 = CoupledBendingTorsionMember(p.EI2, p.GJ2, p.rho2, p.b2, p.L2, N=N2, p=pc2, q=qc2, r=rc2)
            self.member3 = PreloadedBendingMember(p.EI3, p.rho3, p.L3, N=N3)
        except ValueError as err:
            raise ValueError(f"gravity = {g!r} m/s^2 at theta2 = {float(theta2)!r} rad is too large: {err}") from None
        P_ = np.polynomial.polynomial
        self.N2 = (float(P_.polyval(0.0, N2)), float(P_.polyval(p.L2, N2)))
        self.N3 = (self.member3.N0, self.member3.NL)
        # link 3's rigid-twist load: y3'''' ... + T3 f3 = rho w^2 y3, f3 = p3'' - r3' (a constant or 0)
        self._f3 = f3
        pd3 = P_.polyder(pc3)
        self._p3 = lambda x: P_.polyval(x, pc3)  # noqa: E731
        self._p3d = lambda x: P_.polyval(x, pd3)  # noqa: E731
        self._r3 = lambda x: P_.polyval(x, rc3)  # noqa: E731
        if self.sagged is not None:  # the kinematics at the joints' static angles
            theta2, theta3 = self.sagged.theta2_static, self.sagged.theta3_static
            try:
                check_configuration(params, theta2, theta3, joint, True)
            except ValueError as err:
                raise ValueError(f"the joints' static turn under gravity = {g!r} m/s^2 takes the arm out of range "
                                 f"(static theta2 = {theta2!r}, theta3 = {theta3!r} rad): {err}") from None
        super().__init__(params, theta2, theta3, joint, torsion=True)
        # layout: link 2 (6), link 3 (4), T3, [theta1]
        self.ia = slice(0, 6)
        self.ib = slice(6, 10)
        self.ic = None
        self.i3 = 10
        self.it = 11 if self.pinned else None
        self.size = 12 if self.pinned else 11
        self.row_tau1 = 3
        self.row_tip_force = self.size - 1

    def _h_linear_map(self):  # H is assembled directly (h_matrix)
        return None

    # ------------------------------------------------------------------ link 3's particular solution
    def particular(self, omega, x, series3, n_deriv: int = 4) -> np.ndarray:
        """Link 3's response to a unit rigid twist T3: ``EI3 y'''' - (N3 y')' - rho3 w^2 y = -f3``, (m, p, n_deriv).

        Series basis: the solution with zero initial data (a power series); bounded basis: the
        constant ``f3 / (rho3 w^2)``.
        """
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        x = np.atleast_1d(np.asarray(x, dtype=float))
        series3 = np.broadcast_to(np.asarray(series3, dtype=bool), omega.shape)
        p, m3 = self.params, self.member3
        out = np.zeros((omega.size, x.size, n_deriv))
        if self._f3 == 0.0:
            return out
        L, EI = p.L3, p.EI3
        if series3.any():
            lam = m3.wavenumber(omega[series3])
            a = _particular_series(np.full(lam.shape, m3.N0 * L**2 / EI), m3.N1 * L**3 / EI, (lam * L) ** 4,
                                   -self._f3 * L**4 / EI, 48)
            K = a.shape[-1]
            z = x / L
            for d in range(n_deriv):
                c = a[:, d:] * np.array([math.perm(k, d) for k in range(d, K)])
                out[series3, :, d] = (c @ (z[None, :] ** np.arange(K - d)[:, None])) / L**d
        if not series3.all():
            out[~series3, :, 0] = (self._f3 / (p.rho3 * omega[~series3] ** 2))[:, None]
        return out

    def _integrals3(self, omega, series3, B3):
        """``int_0^L3`` of link 3's four basis functions (m, 4) and of the particular solution (m,)."""
        p, m3 = self.params, self.member3
        L, EI = p.L3, p.EI3
        I = np.empty((omega.size, 4)); Ip = np.zeros(omega.size)
        if series3.any():
            lam = m3.wavenumber(omega[series3])
            a = m3._series_coef(lam)  # (m, 4, K): B_j = L^j sum a_jk z^k
            K = a.shape[-1]
            I[series3] = L * (a / np.arange(1, K + 1)) .sum(axis=-1) * L ** np.arange(4)
            if self._f3 != 0.0:
                ap = _particular_series(np.full(lam.shape, m3.N0 * L**2 / EI), m3.N1 * L**3 / EI, (lam * L) ** 4,
                                        -self._f3 * L**4 / EI, 48)
                Ip[series3] = L * (ap / np.arange(1, ap.shape[-1] + 1)).sum(axis=-1)
        if not series3.all():
            w2 = omega[~series3] ** 2
            P, Q = B3[~series3, 0], B3[~series3, 1]
            I[~series3] = ((EI * Q[:, 3] - self.N3[1] * Q[:, 1]) - (EI * P[:, 3] - self.N3[0] * P[:, 1])) / (
                p.rho3 * w2)[:, None]
            Ip[~series3] = L * self._f3 / (p.rho3 * w2)
        return I, Ip

    def _link3(self, omega, series3):
        """Link 3's end states (m, 2, 4, 5) with the particular solution as a fifth function, and its
        generalized forces (m, 5 [S3(0), G3(0), S3(L), G3(L), R3], 5)."""
        p = self.params
        B = self.member3.end_values(omega, series3)
        yp = self.particular(omega, [0.0, p.L3], series3)  # (m, 2, 4)
        B5 = np.concatenate([B, yp[:, :, :, None]], axis=3)
        I, Ip = self._integrals3(omega, series3, B)
        I5 = np.concatenate([I, Ip[:, None]], axis=1)
        t3 = np.array([0.0, 0.0, 0.0, 0.0, 1.0])
        EI, L = p.EI3, p.L3
        P, Q = B5[:, 0], B5[:, 1]
        S0 = EI * P[:, 3] - self.N3[0] * P[:, 1] + (self._p3d(0.0) - self._r3(0.0)) * t3
        SL = EI * Q[:, 3] - self.N3[1] * Q[:, 1] + (self._p3d(L) - self._r3(L)) * t3
        G0 = EI * P[:, 2] + self._p3(0.0) * t3
        GL = EI * Q[:, 2] + self._p3(L) * t3
        R = (self._p3(L) * Q[:, 1] + (self._r3(L) - self._p3d(L)) * Q[:, 0]
             - self._p3(0.0) * P[:, 1] - (self._r3(0.0) - self._p3d(0.0)) * P[:, 0] + self._f3 * I5)
        return B5, np.stack([S0, G0, SL, GL, R], axis=1)

    # ------------------------------------------------------------------ H(omega)
    def series_masks(self, omega):
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        return self.member2.series_mask(omega), self.member3.series_mask(omega)

    def h_matrix(self, omega, series2=None, series3=None, *, equilibrate: bool = True) -> np.ndarray:
        """The boundary-condition matrix (m, size, size) (class docstring's rows)."""
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        if series2 is None or series3 is None:
            series2, series3 = self.series_masks(omega)
        p = self.params
        m = omega.size
        w2 = (omega**2)[:, None]
        B2 = self.member2.end_values(omega, series2)  # (m, 2, 6, 6)
        F2 = self.member2.end_forces(B2)  # (m, 2, 3, 6): S, G, Q
        B5, F3 = self._link3(omega, series3)
        H = np.zeros((m, self.size, self.size))
        ia, ib, i3, it = self.ia, self.ib, self.i3, self.it
        c, s, s2, c2 = self.c, self.s, self.s2, self.c2
        P2, Q2 = B2[:, 0], B2[:, 1]

        def put3(r, vals, scale=1.0):  # link-3 quantity (m, 5) into row r
            H[:, r, ib] += scale * vals[:, :4]
            H[:, r, i3] += scale * vals[:, 4]

        r = 0
        H[:, r, ia] = P2[:, 0]; r += 1
        H[:, r, ia] = P2[:, 1]
        if self.pinned:
            H[:, r, it] = -s2
        r += 1
        H[:, r, ia] = P2[:, 4]
        if self.root_twist:
            H[:, r, it] = -c2
        r += 1
        if self.pinned:
            H[:, r, ia] = s2 * F2[:, 0, 1] + (c2 * F2[:, 0, 2] if self.root_twist else 0.0)
            H[:, r, it] = -(self.K1 - omega**2 * p.J1)
            r += 1
        # elbow
        H[:, r, ia] = Q2[:, 0]; put3(r, B5[:, 0, 0], -1.0); r += 1                       # (E1)
        put3(r, B5[:, 0, 1]); H[:, r, ia] += -c * Q2[:, 1] + s * Q2[:, 4]; r += 1         # (E2)
        H[:, r, ia] = F2[:, 1, 1] - w2 * p.Ic * Q2[:, 1]                                   # (E3')
        put3(r, F3[:, 1], -c); put3(r, F3[:, 4], s); r += 1
        H[:, r, ia] = F2[:, 1, 0] + w2 * p.Mc * Q2[:, 0]; put3(r, F3[:, 0], -1.0); r += 1  # (E4')
        H[:, r, ia] = F2[:, 1, 2] - w2 * self.Jc * Q2[:, 4]                                # (E5')
        put3(r, F3[:, 1], s); put3(r, F3[:, 4], c); r += 1
        H[:, r, i3] = 1.0; H[:, r, ia] = -s * Q2[:, 1] - c * Q2[:, 4]; r += 1             # T3
        # tip
        put3(r, F3[:, 3]); r0 = r                                                          # moment (T1)
        H[:, r, ib] -= w2 * p.Itip * B5[:, 1, 1, :4]; H[:, r, i3] -= w2[:, 0] * p.Itip * B5[:, 1, 1, 4]; r += 1
        put3(r, F3[:, 2]); H[:, r, ib] += w2 * p.Mtip * B5[:, 1, 0, :4]; H[:, r, i3] += w2[:, 0] * p.Mtip * B5[:, 1, 0, 4]
        r += 1
        assert r == self.size and r0 == self.size - 2
        if equilibrate:
            H /= np.abs(H).max(axis=2, keepdims=True)
        return H

    # ------------------------------------------------------------------ Wittrick-Williams
    def _link3_stiffness(self, omega):
        series3 = self.member3.series_mask(omega)
        B5, F3 = self._link3(omega, series3)
        D = np.stack([B5[:, 0, 0], B5[:, 0, 1], B5[:, 1, 0], B5[:, 1, 1],
                      np.broadcast_to(np.eye(5)[4], (omega.size, 5))], axis=1)
        F = np.stack([F3[:, 0], -F3[:, 1], -F3[:, 2], F3[:, 3], F3[:, 4]], axis=1)
        return np.linalg.solve(D.transpose(0, 2, 1), F.transpose(0, 2, 1)).transpose(0, 2, 1)

    def member_stiffness(self, omega):
        """The members' exact dynamic stiffness: link 2 (m, 6, 6) on (y, y', T) at both ends, link 3 (m, 5, 5) on
        (y(0), y'(0), y(L3), y'(L3), T3), unsymmetrized (the self-adjointness check), and J0."""
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        K2, j2 = self.member2.dynamic_stiffness(omega)
        return K2, self._link3_stiffness(omega), j2 + self.member3.clamped_count(omega)

    def _frame(self, omega, K2, K3):
        th = [("theta1", 1.0)] if self.pinned else []
        from .frequency import dof_matrix
        idx = {nm: k for k, nm in enumerate(self.dofs)}
        T2b = dof_matrix([[], [(nm, self.s2 * cf) for nm, cf in th],
                          [(nm, self.c2 * cf) for nm, cf in th] if self.root_twist else [],
                          [("w_e", 1.0)], [("r2", 1.0)], [("t2", 1.0)]], idx)
        T3b = dof_matrix([[("w_e", 1.0)], [("r2", self.c), ("t2", -self.s)], [("w_t", 1.0)], [("r_t", 1.0)],
                          [("r2", self.s), ("t2", self.c)]], idx)
        K = T2b.T @ K2 @ T2b + T3b.T @ K3 @ T3b
        nd = len(self.dofs)
        K[:, np.arange(nd), np.arange(nd)] += self._lumped_stiff[None, :] - (omega**2)[:, None] * self._lumped_mass[None, :]
        return 0.5 * (K + K.transpose(0, 2, 1))

    def dynamic_stiffness(self, omega):
        """Exact dynamic stiffness of the frame on :attr:`dofs`, (m, nd, nd)."""
        K2, K3, _ = self.member_stiffness(omega)
        return self._frame(np.atleast_1d(np.asarray(omega, dtype=float)), K2, K3)

    def member_count(self, omega):
        """J0: link 2's coupled clamped count plus link 3's."""
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        return self.member2.clamped_count(omega) + self.member3.clamped_count(omega)

    def count(self, omega):
        """Wittrick-Williams count with the coupled members: natural frequencies (omega^2 counted) strictly below omega."""
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        K2, K3, j0 = self.member_stiffness(omega)
        return self._ww_count(omega, j0, first=self._frame(omega, K2, K3))


class _CoupledFields:
    """Fields of :class:`CoupledGravityFrequencyEquation`: link 2's coupled basis, link 3 with its rigid-twist
    response, the stiffness product with the preload and the coupling."""

    def phi(self, x2, *, derivative: int = 0):
        x = self._points("x2", x2, self.params.L2)
        if derivative > 3:
            raise ValueError(f"derivative = {derivative!r} must be 0..3 here")
        B = self._eq.member2.basis(self._basis_omega, x, self._series2)[:, :, derivative]
        return np.einsum("mpk,mk->mp", B, self._coef[:, self._eq.ia])

    def eta(self, x2, *, derivative: int = 0):
        x = self._points("x2", x2, self.params.L2)
        if derivative > 1:
            raise ValueError(f"derivative = {derivative!r} must be 0 or 1 here")
        B = self._eq.member2.basis(self._basis_omega, x, self._series2)[:, :, 4 + derivative]
        return np.einsum("mpk,mk->mp", B, self._coef[:, self._eq.ia])

    def psi(self, x3, *, derivative: int = 0):
        x = self._points("x3", x3, self.params.L3)
        eq = self._eq
        B = eq.member3.basis(self._basis_omega, x, self._series3, derivative + 1)[:, :, derivative]
        yp = eq.particular(self._basis_omega, x, self._series3, derivative + 1)[:, :, derivative]
        return np.einsum("mpk,mk->mp", B, self._coef[:, eq.ib]) + yp * self._coef[:, eq.i3][:, None]

    @property
    def twist3(self):
        """Link 3's rigid twist T3 of each field [rad]."""
        return self._coef[:, self._eq.i3].copy()

    def _samples(self, n_quad: int) -> dict:
        cache = self.__dict__.setdefault("_sample_cache", {})
        if n_quad in cache:
            return cache[n_quad]
        p = self.params
        u = 0.5 * (gauss_legendre(n_quad)[0] + 1.0)
        x2 = np.concatenate([u * p.L2, [p.L2]]); x3 = np.concatenate([u * p.L3, [p.L3]])
        eq = self._eq
        B2 = eq.member2.basis(self._basis_omega, x2, self._series2)
        y2 = np.einsum("mpdk,mk->mdp", B2, self._coef[:, eq.ia])
        y3 = np.stack([self.psi(x3, derivative=d) for d in range(3)], axis=1)
        s = {"y2": y2[:, 0, :-1], "y2x": y2[:, 1, :-1], "y2xx": y2[:, 2, :-1], "y3": y3[:, 0, :-1],
             "y3x": y3[:, 1, :-1], "y3xx": y3[:, 2, :-1], "t2": y2[:, 4, :-1], "t2x": y2[:, 5, :-1],
             "points": np.stack([y2[:, 0, -1], y2[:, 1, -1], y3[:, 0, -1], y3[:, 1, -1], y2[:, 4, -1], self.theta1])}
        cache[n_quad] = s
        return s

    def stiffness_product(self, other=None) -> np.ndarray:
        """The strain-energy product: :meth:`FieldSet.stiffness_product` plus ``int N y_i' y_j'`` on both links
        and the coupling's polarization ``int p (T_i y_j'' + T_j y_i'') + q (T_i' y_j' + T_j' y_i') + r (T_i y_j' +
        T_j y_i')`` on link 2, ``int p3 (T3_i y3_j'' + ...) + r3 (...)`` on link 3."""
        other = self if other is None else other
        K = FieldSet.stiffness_product(self, other)
        p, eq = self.params, self._eq
        wq, a, b = self._quadrature(other)
        u = 0.5 * (gauss_legendre(wq.size)[0] + 1.0)
        x2, x3 = u * p.L2, u * p.L3
        w2, w3 = wq * 0.5 * p.L2, wq * 0.5 * p.L3
        pc, qc, rc = (np.polynomial.polynomial.polyval(x2, c) for c in eq.coupling2)
        K += (a["y2x"] * (w2 * eq.member2.N(x2))) @ b["y2x"].T + (a["y3x"] * (w3 * eq.member3.N(x3))) @ b["y3x"].T
        A = (a["t2"] * (w2 * pc)) @ b["y2xx"].T + (a["t2x"] * (w2 * qc)) @ b["y2x"].T + (a["t2"] * (w2 * rc)) @ b["y2x"].T
        At = (b["t2"] * (w2 * pc)) @ a["y2xx"].T + (b["t2x"] * (w2 * qc)) @ a["y2x"].T + (b["t2"] * (w2 * rc)) @ a["y2x"].T
        K += A + At.T
        p3, r3 = eq._p3(x3), eq._r3(x3)
        l3s = a["y3xx"] @ (w3 * p3) + a["y3x"] @ (w3 * r3)
        l3o = b["y3xx"] @ (w3 * p3) + b["y3x"] @ (w3 * r3)
        K += np.outer(self.twist3, l3o) + np.outer(l3s, other.twist3)
        return K

    @property
    def gravity(self) -> float:
        """Gravitational acceleration [m/s^2]."""
        return self._eq.gravity


class CoupledGravityFieldSet(_CoupledFields, FieldSet):
    """Horizontal fields of :class:`CoupledGravityFrequencyEquation`."""


class CoupledGravityModeSet(_CoupledFields, ModeSet):
    """The horizontal system modes with the weights' preload and moment coupling (and, optionally, the sag's curvature).

    Orthonormal in the Eq. (37) mass product; :attr:`stiffness_matrix` includes the preload and the coupling.
    """

    static_gain_override = staticmethod(gravity_static_gain)  # the exact statics of the coupled (sagged) energy

    def __repr__(self) -> str:
        hz = ", ".join(f"{float(f):.6g}" for f in self.frequencies_hz)
        return (f"CoupledGravityModeSet(joint={self.joint!r}, theta2={float(self.theta2):.6g}, "
                f"theta3={float(self.theta3):.6g}, gravity={self.gravity:.6g}, sag={self._eq.sag}, "
                f"n_modes={self.n_modes}, frequencies_hz=[{hz}])")
