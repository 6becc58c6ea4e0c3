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

Not included (docs/model.md 12): the lateral-torsional coupling of the links under the in-plane
bending moment and shear of the weights (``int M T y''`` and its boundary terms), and the static
sag of the configuration.
"""

from __future__ import annotations

import math

import numpy as np

from ._validation import check_in_range, check_int_in_range
from .basis import torsion_end_values
from .frequency import FrequencyEquation, rod_member, wittrick_williams_count
from .joints import Joint, PinnedSpring
from .modes import MAX_MODES, FieldSet, ModeSet, _build_modeset, _gauss, _roots
from .parameters import ArmParameters
from .preloaded import PreloadedBendingMember
from .vertical import MAX_GRAVITY, _link_preloads

__all__ = ["GravityFrequencyEquation", "GravityFieldSet", "GravityModeSet", "solve_gravity_modes", "MAX_GRAVITY"]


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
        (a2, b2), (a3, b3) = _link_preloads(params, g, theta2, theta3)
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
        first = [self._frame_stiffness(omega, K2, K3)]
        return wittrick_williams_count(lambda w, rows: first.pop() if first else self.dynamic_stiffness(w),
                                       omega, j0)

    def unstable_count(self) -> int:
        """Modes with omega^2 <= 0 (counted below 1e-6 of the frequency scale): 0 for a stable configuration."""
        return int(self.count(np.array([1e-6 * self.frequency_scale()]))[0])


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
        u = 0.5 * (_gauss(wq.size)[0] + 1.0)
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

    Returns
    -------
    GravityModeSet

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
    eq = GravityFrequencyEquation(params, theta2, theta3, joint, torsion=torsion, gravity=gravity)
    unstable = eq.unstable_count()
    if unstable:
        raise ValueError(
            f"gravity = {eq.gravity!r} m/s^2 at theta2 = {float(theta2)!r} rad, theta3 = {float(theta3)!r} rad with "
            f"joint={joint!r} is statically unstable or neutral: the preload's geometric stiffness leaves "
            f"{unstable} mode(s) with omega^2 <= 0 (a joint too soft, or free, for what stands above it); "
            "stiffen the joint or choose angles at which the links hang")
    return _build_modeset(eq, _roots(eq, int(n_modes), 0, guess), cls=GravityModeSet)
