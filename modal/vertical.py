"""The vertical (in-plane) subsystem: exact system modes of the planar two-link frame.

The arm's vertical vibration, caused by joints 2 (shoulder) and 3 (elbow), whose axes are normal to
the arm's plane: both links bend in the plane (Euler-Bernoulli, ``w2``, ``w3`` along the in-plane
normals ``n_i = e_z x e_i``) and stretch (axial rods, ``u2``, ``u3`` along the link axes ``e_i``);
the elbow carries a point body (Mc, Icv) turning with link 2's end, the tip a point body (Mtip,
Itipv). Each joint is :class:`~modal.joints.Clamped` or a servo-held
:class:`~modal.joints.SpringHinge` (K; hub inertia J2 on link 2's root, rotor J3 on link 3's root).
Without gravity the shoulder angle theta2 does not enter; only theta3 (link 3 turned from link 2
about e_z) does. The equations, with their signs, are docs/model.md's "Vertical (in-plane)
subsystem".

What it shares with the horizontal subsystem rather than copying it:

- the link bases (:mod:`modal.basis`: the series / exponential bending bases, and the
  ``sin(kx)/k, cos(kx)`` basis used there for torsion and here for the axial rods);
- the exact member dynamic stiffnesses (:func:`modal.frequency.bending_member`,
  :func:`modal.frequency.rod_member`), Sylvester's inertia count and the root isolation and
  polishing (:class:`modal.frequency.RootFinder`: Wittrick-Williams bisection, Chandrupatla on
  ``det H``, count bisection for near-double roots);
- the roots' driver, the SVD null vectors, the Rayleigh-Ritz treatment of clusters, the
  normalization and the sign rule (``modal.modes``), and the Gauss-Legendre quadrature;
- the field-set machinery (``modal.modes.LinkFieldSet``: storage, point checks, the quadrature
  order and the paired sampling of the inner products) and the mode-set results
  (``modal.modes.NaturalModes``: omega, frequencies, the modal mass and stiffness matrices);
- the Wittrick-Williams count step (``RootFinder._ww_count``) and the joint-dof maps
  (:func:`modal.frequency.dof_matrix`);
- the exact zero-order-hold simulation of the modal oscillators (:meth:`modal.response.ModalModel.simulate`,
  run on this model's matrices) and the strain-gauge description (:class:`modal.response.Gauges`).

Unknowns per mode (12): 4 bending coefficients of each link, 2 axial coefficients of each link.
``H`` is equilibrated by rows and then by columns (the axial rows carry EA ~ 1e7 N beside
bending rigidities ~ 10 N m^2); both scalings are positive and continuous in omega, so det H keeps
its sign changes, and the null vectors are returned unscaled.
"""

from __future__ import annotations

import math

import numpy as np

from ._validation import check_finite, check_in_range, check_int_in_range, check_positive
from .basis import bending_basis, bending_end_values, torsion_basis, torsion_end_values, use_series
from .frequency import RootFinder, bending_count, bending_member, dof_matrix, rod_member
from .joints import Clamped, PlanarJoint, SpringHinge
from .modes import MAX_MODES, build_modeset, gauss_legendre, LinkFieldSet, NaturalModes, lowest_roots
from .parameters import ArmParameters
from .preloaded import MAX_GRAVITY, PreloadedBendingMember, link_preloads  # noqa: F401 (re-exported here)
from .response import Gauges, ModalModel

__all__ = [
    "VerticalFrequencyEquation",
    "VerticalFieldSet",
    "VerticalModeSet",
    "VerticalModalModel",
    "solve_vertical_modes",
    "vertical_static_deflection",
    "vertical_harmonic_response",
    "check_vertical_configuration",
    "VERTICAL_INPUT_NAMES",
    "VERTICAL_OUTPUT_NAMES",
    "PreloadedVerticalFrequencyEquation",
    "PreloadedVerticalFieldSet",
    "PreloadedVerticalModeSet",
    "MAX_GRAVITY",
    "link_preloads",
]

#: Inputs of :class:`VerticalModalModel`, in column order: joint-2 torque [N m] (motor between
#: ground and link 2, positive counter-clockwise about e_z), joint-3 torque [N m] (motor between
#: links 2 and 3, positive on link 3), tip force along link 3's axis e3 and along its in-plane
#: normal n3 [N].
VERTICAL_INPUT_NAMES = ("tau2", "tau3", "tip_force_axial", "tip_force_normal")
#: Outputs of :class:`VerticalModalModel`, in row order (see :meth:`VerticalFieldSet.outputs`).
VERTICAL_OUTPUT_NAMES = ("tip_axial", "tip_normal", "theta2_elastic", "theta3_elastic", "strain_link2",
                         "strain_link3", "shoulder_torque", "elbow_torque")
_MAX_DAMPING_RATIO = 10.0


def check_vertical_configuration(params: object, theta3: object, shoulder: object, elbow: object) -> None:
    """Raise a clear error for a configuration the vertical model does not accept.

    Parameters
    ----------
    params : ArmParameters
    theta3 : float
        Relative elbow angle [rad], in [-pi, pi].
    shoulder, elbow : Clamped or SpringHinge
        Joint 2 and joint 3.

    Raises
    ------
    TypeError, ValueError

    Examples
    --------
    >>> from modal import ArmParameters, PinnedSpring
    >>> check_vertical_configuration(ArmParameters.preset(), 0.0, PinnedSpring(K1=1.0), Clamped())
    Traceback (most recent call last):
    ...
    TypeError: shoulder must be Clamped() or SpringHinge(K=...), got PinnedSpring(K1=1.0, root_twist=False)
    """
    if not isinstance(params, ArmParameters):
        raise TypeError(f"params must be an ArmParameters, got {type(params).__name__}")
    for name, joint in (("shoulder", shoulder), ("elbow", elbow)):
        if not isinstance(joint, (Clamped, SpringHinge)):
            raise TypeError(f"{name} must be Clamped() or SpringHinge(K=...), got {joint!r}")
    check_in_range("theta3", theta3, -math.pi, math.pi, unit="rad")


def _rod_end_values(k: np.ndarray, L: float) -> np.ndarray:
    """:func:`modal.basis.torsion_end_values` (the basis ``sin(kx)/k, cos(kx)`` at both ends), without
    ``np.sinc``'s overhead: the axial wavenumbers are tiny (kL < 1e-2 below 5 Hz) and never negative.

    >>> k = np.array([0.0, 1e-9, 3.0])
    >>> bool(np.allclose(_rod_end_values(k, 0.5), torsion_end_values(k, 0.5), rtol=1e-15, atol=0))
    True
    """
    out = np.zeros((k.shape[0], 2, 2, 2))
    out[:, 0, 0, 1] = 1.0
    out[:, 0, 1, 0] = 1.0
    kL = k * L
    small = kL < 1e-4
    safe = np.where(small, 1.0, k)
    sn = np.where(small, L * (1.0 - kL * kL / 6.0), np.sin(kL) / safe)   # sin(kL)/k, series below 1e-4
    cs = np.cos(kL)
    out[:, 1, 0, 0] = sn
    out[:, 1, 0, 1] = cs
    out[:, 1, 1, 0] = cs
    out[:, 1, 1, 1] = -(k * k) * sn
    return out


def _column_scales(H: np.ndarray) -> np.ndarray:
    """Largest magnitude of each column of the batch ``H`` (m, n, n), shape (m, 1, n); 1 for a zero column.

    A column vanishes only at omega = 0 exactly, for the unknown of a free hinge's rigid rotation
    (link 3's root slope with K3 = 0), which is then that rigid mode's null vector.
    """
    col = np.abs(H).max(axis=1, keepdims=True)
    col[col == 0.0] = 1.0
    return col


class VerticalFrequencyEquation(RootFinder):
    """The in-plane frequency equation of one configuration, evaluated for arrays of omega.

    Columns of H: link-2 bending (4), link-3 bending (4), link-2 axial (2), link-3 axial (2), in the
    bases of :mod:`modal.basis`. Rows: docs/model.md's shoulder, elbow and tip conditions, in order.

    Parameters
    ----------
    params : ArmParameters
    theta3 : float
        Relative elbow angle [rad], in [-pi, pi].
    shoulder, elbow : Clamped or SpringHinge
        Joint 2 and joint 3.

    Examples
    --------
    >>> from modal import ArmParameters, Clamped
    >>> eq = VerticalFrequencyEquation(ArmParameters.preset(), 0.0, Clamped(), Clamped())
    >>> eq.count(np.array([2 * np.pi * 1.0, 2 * np.pi * 2.0])).tolist()
    [0, 1]
    """

    size = 12
    ia, ib, iu2, iu3 = slice(0, 4), slice(4, 8), slice(8, 10), slice(10, 12)

    def __init__(self, params: ArmParameters, theta3: float, shoulder: PlanarJoint, elbow: PlanarJoint):
        check_vertical_configuration(params, theta3, shoulder, elbow)
        self.params, self.theta3, self.shoulder, self.elbow = params, float(theta3), shoulder, elbow
        self.spring2 = isinstance(shoulder, SpringHinge)
        self.spring3 = isinstance(elbow, SpringHinge)
        self.K2 = shoulder.K if self.spring2 else 0.0
        self.K3 = elbow.K if self.spring3 else 0.0
        self.c, self.s = math.cos(theta3), math.sin(theta3)
        self.EI2, self.EI3 = params.in_plane_rigidities()
        p = params
        # rows carrying the loads (unequilibrated H v = rhs)
        self.row_tau2, self.row_tau3_body, self.row_tau3_link = 2, 7, 8
        self.row_tip_axial, self.row_tip_normal = 9, 11
        # joint dofs of the planar frame's dynamic stiffness (elbow in link-2 axes, tip in link-3 axes)
        names = (["R0"] if self.spring2 else []) + ["Xc", "Yc", "Rc"] + (["R3"] if self.spring3 else []) \
            + ["Ut", "Wt", "Rt"]
        self.dofs = tuple(names)
        idx = {nm: k for k, nm in enumerate(names)}
        nd = len(names)

        def tmat(rows):
            return dof_matrix(rows, idx)

        c, s = self.c, self.s
        r3 = "R3" if self.spring3 else "Rc"
        self._T2b = tmat([[], [("R0", 1.0)] if self.spring2 else [], [("Yc", 1.0)], [("Rc", 1.0)]])
        self._T2a = tmat([[], [("Xc", 1.0)]])
        self._T3b = tmat([[("Xc", -s), ("Yc", c)], [(r3, 1.0)], [("Wt", 1.0)], [("Rt", 1.0)]])
        self._T3a = tmat([[("Xc", c), ("Yc", s)], [("Ut", 1.0)]])
        Ml, Kl = np.zeros((nd, nd)), np.zeros((nd, nd))
        for nm, m in (("Xc", p.Mc), ("Yc", p.Mc), ("Rc", p.Icv + (0.0 if self.spring3 else p.J3)),
                      ("Ut", p.Mtip), ("Wt", p.Mtip), ("Rt", p.Itipv)):
            Ml[idx[nm], idx[nm]] += m
        if self.spring2:
            Ml[idx["R0"], idx["R0"]] += p.J2
            Kl[idx["R0"], idx["R0"]] += self.K2
        if self.spring3:
            Ml[idx["R3"], idx["R3"]] += p.J3
            i, j = idx["Rc"], idx["R3"]
            Kl[np.ix_([i, j], [i, j])] += self.K3 * np.array([[1.0, -1.0], [-1.0, 1.0]])
        self._lumped_mass, self._lumped_stiff = Ml, Kl
        # wavenumber factors: lambda = a2 sqrt(w), mu = a3 sqrt(w), k_i = c_i w
        self._a2 = (p.rho2 / self.EI2) ** 0.25
        self._a3 = (p.rho3 / self.EI3) ** 0.25
        self._k2 = math.sqrt(p.rho2 / p.EA2)
        self._k3 = math.sqrt(p.rho3 / p.EA3)
        self._h_map = self._h_linear_map()

    @property
    def n_rigid(self) -> int:
        """Number of rigid modes at 0 Hz: one per spring hinge with K = 0."""
        return int(self.spring2 and self.K2 == 0.0) + int(self.spring3 and self.K3 == 0.0)

    # ------------------------------------------------------------------ wavenumbers, bases
    def wavenumbers(self, omega: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(lambda2, lambda3, k2, k3)``: bending and axial wavenumbers [1/m] at ``omega`` [rad/s]."""
        w = np.abs(np.asarray(omega, dtype=float))
        return self._a2 * np.sqrt(w), self._a3 * np.sqrt(w), self._k2 * w, self._k3 * w

    def series_masks(self, omega: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Bending-basis choice (True: series) for link 2 and link 3 at ``omega``."""
        lam, mu, _, _ = self.wavenumbers(omega)
        return use_series(lam * self.params.L2), use_series(mu * self.params.L3)

    def _end_values(self, omega, series2, series3):
        lam, mu, k2, k3 = self.wavenumbers(omega)
        p = self.params
        return (bending_end_values(lam, p.L2, series2), bending_end_values(mu, p.L3, series3),
                _rod_end_values(k2, p.L2), _rod_end_values(k3, p.L3))

    # ------------------------------------------------------------------ H(omega)
    def h_matrix(self, omega: np.ndarray, series2: np.ndarray | None = None, series3: np.ndarray | None = None,
                 *, equilibrate: bool = True) -> np.ndarray:
        """The boundary-condition matrix ``H(omega)``, shape (m, 12, 12).

        Parameters
        ----------
        omega : array_like, shape (m,)
            Circular frequencies [rad/s].
        series2, series3 : array_like of bool, optional
            Bending-basis choice per frequency (default: by lambda L).
        equilibrate : bool, optional
            Scale each row by its largest magnitude, then each column by its largest magnitude
            (both positive and continuous: det's sign changes and the null space, once unscaled by
            :meth:`column_scales`, are kept).

        Returns
        -------
        numpy.ndarray, shape (m, 12, 12)
        """
        H = self._raw_h(omega, series2, series3)
        if equilibrate:
            H /= np.abs(H).max(axis=2, keepdims=True)
            H /= _column_scales(H)
        return H

    def _raw_h(self, omega, series2=None, series3=None) -> np.ndarray:
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        if series2 is None or series3 is None:
            series2, series3 = self.series_masks(omega)
        m = omega.shape[0]
        ends = np.concatenate([np.ones((m, 1))] + [e.reshape(m, -1) for e in self._end_values(omega, series2, series3)],
                              axis=1)
        features = np.concatenate([ends, (omega**2)[:, None] * ends], axis=1)
        return (features @ self._h_map).reshape(m, self.size, self.size)

    def right_singular_vectors(self, omega: np.ndarray, series2: np.ndarray, series3: np.ndarray) -> np.ndarray:
        """Right singular vectors of the equilibrated H, unscaled to coefficients, shape (m, 12, 12).

        Row ``k`` of ``out[i]`` is the k-th right singular vector (by decreasing singular value) in
        the unknowns' own scale, so the last rows are the null vectors (used by ``modal.modes``).
        """
        H = self._raw_h(omega, series2, series3)
        H /= np.abs(H).max(axis=2, keepdims=True)
        col = _column_scales(H)  # (m, 1, 12)
        _, _, vh = np.linalg.svd(H / col)
        return vh / col

    def _h_linear_map(self) -> np.ndarray:
        """The constant matrix G with ``H(omega).ravel() = features(omega) @ G`` (probing :meth:`_assemble`).

        H is affine in w^2 and linear in the end values. The w^2 coefficients are probed at
        ``w^2 = 2^60`` and divided back (exactly, a power of two): probing at ``w^2 = 1`` would give
        them as a difference ``(K - J) - K`` that loses ``eps K / J`` of a hub inertia J beside a hinge
        stiffness K up to 1e12 (a 5e-7 frequency error at K = 1e8).
        """
        ne = 1 + 32 + 32 + 8 + 8
        probes = np.eye(ne)
        B2 = probes[:, 1:33].reshape(ne, 2, 4, 4)
        B3 = probes[:, 33:65].reshape(ne, 2, 4, 4)
        A2 = probes[:, 65:73].reshape(ne, 2, 2, 2)
        A3 = probes[:, 73:81].reshape(ne, 2, 2, 2)
        at0 = self._assemble(B2, B3, A2, A3, np.zeros(ne)).reshape(ne, -1)
        big = 2.0**60
        at1 = self._assemble(B2, B3, A2, A3, np.full(ne, big)).reshape(ne, -1)
        return np.concatenate([at0, (at1 - at0) / big], axis=0)

    def _assemble(self, B2, B3, A2, A3, w2) -> np.ndarray:
        """The 12 rows of H (docs/model.md, vertical subsystem) from basis end values."""
        p, c, s = self.params, self.c, self.s
        EI2, EI3 = self.EI2, self.EI3
        m = w2.shape[0]
        W = w2[:, None]
        H = np.zeros((m, 12, 12))
        ia, ib, iu2, iu3 = self.ia, self.ib, self.iu2, self.iu3
        P2, Q2, P3, Q3 = B2[:, 0], B2[:, 1], B3[:, 0], B3[:, 1]  # (m, derivative, function)
        U2a, U2b, U3a, U3b = A2[:, 0], A2[:, 1], A3[:, 0], A3[:, 1]
        # --- shoulder: position fixed, then the joint
        H[:, 0, ia] = P2[:, 0]                                          # w2(0) = 0
        H[:, 1, iu2] = U2a[:, 0]                                        # u2(0) = 0
        if self.spring2:  # EI2 w2''(0) - (K2 - w^2 J2) w2'(0) = -tau2
            H[:, 2, ia] = EI2 * P2[:, 2] - (self.K2 - W * p.J2) * P2[:, 1]
        else:
            H[:, 2, ia] = P2[:, 1]                                      # w2'(0) = 0
        # --- elbow kinematics: link 3's root displacement in link 3's axes
        H[:, 3, iu3] = U3a[:, 0]; H[:, 3, iu2] = -c * U2b[:, 0]; H[:, 3, ia] = -s * Q2[:, 0]   # u3(0) = c u2 + s w2
        H[:, 4, ib] = P3[:, 0]; H[:, 4, iu2] = s * U2b[:, 0]; H[:, 4, ia] = -c * Q2[:, 0]     # w3(0) = -s u2 + c w2
        # --- elbow body Mc: force balance along e2 and n2
        H[:, 5, iu2] = p.EA2 * U2b[:, 1] - W * p.Mc * U2b[:, 0]
        H[:, 5, iu3] = -c * p.EA3 * U3a[:, 1]
        H[:, 5, ib] = -s * EI3 * P3[:, 3]
        H[:, 6, ia] = -EI2 * Q2[:, 3] - W * p.Mc * Q2[:, 0]
        H[:, 6, iu3] = -s * p.EA3 * U3a[:, 1]
        H[:, 6, ib] = c * EI3 * P3[:, 3]
        # --- joint 3
        if self.spring3:
            K3 = self.K3
            # elbow body: EI2 w2''(L2) - w^2 Icv w2'(L2) - K3 (w3'(0) - w2'(L2)) = -tau3
            H[:, 7, ia] = EI2 * Q2[:, 2] - W * p.Icv * Q2[:, 1] + K3 * Q2[:, 1]
            H[:, 7, ib] = -K3 * P3[:, 1]
            # link-3 side, rotor J3: -EI3 w3''(0) - w^2 J3 w3'(0) + K3 (w3'(0) - w2'(L2)) = tau3
            H[:, 8, ib] = -EI3 * P3[:, 2] - W * p.J3 * P3[:, 1] + K3 * P3[:, 1]
            H[:, 8, ia] = -K3 * Q2[:, 1]
        else:
            H[:, 7, ib] = P3[:, 1]; H[:, 7, ia] = -Q2[:, 1]              # w3'(0) = w2'(L2)
            H[:, 8, ia] = EI2 * Q2[:, 2] - W * (p.Icv + p.J3) * Q2[:, 1]  # moment on the locked elbow
            H[:, 8, ib] = -EI3 * P3[:, 2]
        # --- tip body
        H[:, 9, iu3] = p.EA3 * U3b[:, 1] - W * p.Mtip * U3b[:, 0]       # = F_axial
        H[:, 10, ib] = EI3 * Q3[:, 2] - W * p.Itipv * Q3[:, 1]          # = 0
        H[:, 11, ib] = EI3 * Q3[:, 3] + W * p.Mtip * Q3[:, 0]           # = -F_normal
        return H

    def load_vector(self, *, tau2: float = 0.0, tau3: float = 0.0, tip_force_axial: float = 0.0,
                    tip_force_normal: float = 0.0) -> np.ndarray:
        """Right-hand side of ``H v = rhs`` (unequilibrated H) for joint torques and a tip force.

        Parameters
        ----------
        tau2, tau3 : float
            Joint torques [N m]; each acts only on a spring hinge (a clamp absorbs it).
        tip_force_axial, tip_force_normal : float
            Tip force components along e3 and n3 [N].

        Returns
        -------
        numpy.ndarray, shape (12,)
        """
        rhs = np.zeros(self.size)
        if self.spring2:
            rhs[self.row_tau2] = -tau2
        if self.spring3:
            rhs[self.row_tau3_body] = -tau3
            rhs[self.row_tau3_link] = tau3
        rhs[self.row_tip_axial] = tip_force_axial
        rhs[self.row_tip_normal] = -tip_force_normal
        return rhs

    def det_h(self, omega: np.ndarray, series2: np.ndarray | None = None, series3: np.ndarray | None = None) -> np.ndarray:
        """``det H(omega)`` of the row- and column-equilibrated matrix (continuous for a fixed basis)."""
        return np.linalg.det(self.h_matrix(omega, series2, series3))

    # ------------------------------------------------------------------ Wittrick-Williams
    def dynamic_stiffness(self, omega: np.ndarray) -> np.ndarray:
        """Exact dynamic stiffness of the planar frame on the joint dofs :attr:`dofs`, shape (m, nd, nd).

        Each link is a bending member on (w, w') at both ends plus a rod member on u, mapped to the
        dofs (elbow in link-2 axes, link 3's root through the angle theta3, tip in link-3 axes),
        plus the lumped masses, the hub inertias and the hinge springs.
        """
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        p = self.params
        B2, B3, A2, A3 = self._end_values(omega, *self.series_masks(omega))
        K = self._T2b.T @ bending_member(B2, self.EI2) @ self._T2b
        K += self._T3b.T @ bending_member(B3, self.EI3) @ self._T3b
        K += self._T2a.T @ rod_member(A2, p.EA2) @ self._T2a
        K += self._T3a.T @ rod_member(A3, p.EA3) @ self._T3a
        K += self._lumped_stiff[None] - (omega**2)[:, None, None] * self._lumped_mass[None]
        return 0.5 * (K + K.transpose(0, 2, 1))

    def count(self, omega: np.ndarray) -> np.ndarray:
        """Wittrick-Williams count: number of natural frequencies strictly below each omega (> 0).

        ``J = J0 + s{K}``: J0 sums the members' clamped-clamped counts (two bending members, two
        rods, ``floor(k L / pi)``), s{K} is the number of negative eigenvalues of the dynamic
        stiffness (Jacobi-scaled before the count, which fixes the 1e7 : 1 axial-to-bending scale).
        """
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        lam, mu, k2, k3 = self.wavenumbers(omega)
        p = self.params
        j0 = (bending_count(lam * p.L2) + bending_count(mu * p.L3)
              + np.floor(k2 * p.L2 / np.pi).astype(int) + np.floor(k3 * p.L3 / np.pi).astype(int))
        return self._ww_count(omega, j0)

    def frequency_scale(self) -> float:
        """A typical circular frequency of the arm [rad/s] (link 2 as an in-plane cantilever)."""
        p = self.params
        return (1.8751 / p.L2) ** 2 * math.sqrt(self.EI2 / p.rho2)


class VerticalFieldSet(LinkFieldSet):
    """In-plane fields w2, w3 (bending) and u2, u3 (axial) of one configuration.

    Per field, the coefficients of the exact link solutions at one circular frequency;
    :class:`VerticalModeSet` is the set of natural modes, and the exact static and harmonic solutions
    (:func:`vertical_static_deflection`, :func:`vertical_harmonic_response`) are field sets too.

    Parameters
    ----------
    equation : VerticalFrequencyEquation
    omega : array_like, shape (n,)
        Circular frequency of each field [rad/s].
    coefficients : array_like, shape (n, 12)
    series2, series3 : array_like of bool, shape (n,)
        Bending basis of links 2 and 3 per field.
    basis_omega : array_like, shape (n,), optional
        Frequency at which each field solves the link equations, if not ``omega`` (clusters).
    """

    _WAVENUMBERS = ("_lam", "_mu", "_k2", "_k3")
    _QUAD_WAVES = (("_lam", "L2"), ("_mu", "L3"), ("_k2", "L2"), ("_k3", "L3"))

    # --- configuration -------------------------------------------------------------
    @property
    def shoulder(self) -> PlanarJoint:
        """Joint 2's model."""
        return self._eq.shoulder

    @property
    def elbow(self) -> PlanarJoint:
        """Joint 3's model."""
        return self._eq.elbow

    # --- fields --------------------------------------------------------------------
    def _bending_values(self, link: int, x: np.ndarray, n_deriv: int) -> np.ndarray:
        """Link ``link``'s bending basis at points x, derivatives 0..n_deriv-1, shape (n, p, n_deriv, 4)."""
        p = self.params
        if link == 2:
            return bending_basis(self._lam, x, p.L2, self._series2, n_deriv=n_deriv)
        return bending_basis(self._mu, x, p.L3, self._series3, n_deriv=n_deriv)

    def _bending(self, link: int, x, derivative: int) -> np.ndarray:
        p = self.params
        L, cols = (p.L2, self._eq.ia) if link == 2 else (p.L3, self._eq.ib)
        check_int_in_range("derivative", derivative, 0, 4)
        xs = self._points(f"x{link}", x, L)
        B = self._bending_values(link, xs, derivative + 1)[:, :, derivative]
        return np.einsum("mpk,mk->mp", B, self._coef[:, cols])

    def _axial(self, link: int, x, derivative: int) -> np.ndarray:
        p = self.params
        L, k, cols = (p.L2, self._k2, self._eq.iu2) if link == 2 else (p.L3, self._k3, self._eq.iu3)
        check_int_in_range("derivative", derivative, 0, 4)
        xs = self._points(f"x{link}", x, L)
        T = torsion_basis(k, xs, n_deriv=derivative + 1)[:, :, derivative]
        return np.einsum("mpk,mk->mp", T, self._coef[:, cols])

    def w2(self, x2, *, derivative: int = 0) -> np.ndarray:
        """Link-2 in-plane bending deflection along n2 (or its ``derivative``-th x-derivative, 0..4).

        Parameters
        ----------
        x2 : array_like
            Points on link 2, 0 <= x2 <= L2 [m].
        derivative : int, optional

        Returns
        -------
        numpy.ndarray, shape (n, len(x2))
        """
        return self._bending(2, x2, derivative)

    def w3(self, x3, *, derivative: int = 0) -> np.ndarray:
        """Link-3 in-plane bending deflection along n3 (or a derivative) at ``x3`` in [0, L3], in m."""
        return self._bending(3, x3, derivative)

    def u2(self, x2, *, derivative: int = 0) -> np.ndarray:
        """Link-2 axial displacement along e2 (or a derivative) at ``x2`` in [0, L2], in m."""
        return self._axial(2, x2, derivative)

    def u3(self, x3, *, derivative: int = 0) -> np.ndarray:
        """Link-3 axial displacement along e3 (or a derivative) at ``x3`` in [0, L3], in m."""
        return self._axial(3, x3, derivative)

    # --- joint angles and output maps ----------------------------------------------
    @property
    def theta2_elastic(self) -> np.ndarray:
        """Joint-2 deflection ``w2'(0)`` [rad per unit coordinate] (zero when clamped)."""
        return self.w2([0.0], derivative=1)[:, 0]

    @property
    def theta3_elastic(self) -> np.ndarray:
        """Joint-3 deflection ``w3'(0) - w2'(L2)`` [rad per unit coordinate] (zero when clamped)."""
        return self.w3([0.0], derivative=1)[:, 0] - self.w2([self.params.L2], derivative=1)[:, 0]

    @property
    def tip_displacement(self) -> np.ndarray:
        """Tip displacement in link 3's axes, columns ``(u3(L3), w3(L3))`` (along e3, n3), shape (n, 2) [m]."""
        L3 = self.params.L3
        return np.stack([self.u3([L3])[:, 0], self.w3([L3])[:, 0]], axis=1)

    def tip_displacement_link2_axes(self) -> np.ndarray:
        """Tip displacement in link 2's axes, columns (along e2, along n2), shape (n, 2) [m].

        ``r = (c u3 - s w3) e2 + (s u3 + c w3) n2`` at x3 = L3.
        """
        c, s = self._eq.c, self._eq.s
        u, w = self.tip_displacement.T
        return np.stack([c * u - s * w, s * u + c * w], axis=1)

    def strain(self, link: int, x: float, r: float) -> np.ndarray:
        """Surface strain ``u_i'(x) - r w_i''(x)`` at a gauge on the +n_i side (tension positive).

        Parameters
        ----------
        link : {2, 3}
        x : float
            Gauge position along the link from its root [m].
        r : float
            Distance of the gauge from the neutral axis [m].

        Returns
        -------
        numpy.ndarray, shape (n,)

        Raises
        ------
        ValueError
            For a link other than 2 or 3, or a point off the link.
        """
        if link not in (2, 3) or isinstance(link, bool):
            raise ValueError(f"link = {link!r} is not allowed: it must be 2 or 3")
        return self._axial(link, [x], 1)[:, 0] - r * self._bending(link, [x], 2)[:, 0]

    @property
    def shoulder_torque(self) -> np.ndarray:
        """Torque link 2 exerts on joint 2 about e_z, ``EI2 w2''(0)`` [N m per unit coordinate]."""
        return self._eq.EI2 * self.w2([0.0], derivative=2)[:, 0]

    @property
    def elbow_torque(self) -> np.ndarray:
        """Torque link 3 exerts on the elbow about e_z, ``EI3 w3''(0)`` [N m per unit coordinate]."""
        return self._eq.EI3 * self.w3([0.0], derivative=2)[:, 0]

    def outputs(self, gauges: Gauges | None = None) -> np.ndarray:
        """Outputs per unit field coordinate, rows in :data:`VERTICAL_OUTPUT_NAMES` order, shape (8, n).

        ``tip_axial``, ``tip_normal`` [m] (:attr:`tip_displacement`), ``theta2_elastic``,
        ``theta3_elastic`` [rad], ``strain_link2``, ``strain_link3`` (:meth:`strain` at the gauges of
        :class:`modal.response.Gauges`: x2, r2, x3, r3), ``shoulder_torque``, ``elbow_torque`` [N m].
        """
        g = Gauges() if gauges is None else gauges
        g.check(self.params)
        tip = self.tip_displacement
        return np.stack([tip[:, 0], tip[:, 1], self.theta2_elastic, self.theta3_elastic,
                         self.strain(2, g.x2, g.r2), self.strain(3, g.x3, g.r3),
                         self.shoulder_torque, self.elbow_torque])

    # --- inner products ------------------------------------------------------------
    #: rows of the samples' "points": w3(L3), u3(L3), w2(L2), u2(L2), w2'(L2), w3'(L3), w2'(0), w3'(0)
    _POINT_ROWS = ("w3L", "u3L", "w2L", "u2L", "w2xL", "w3xL", "w2x0", "w3x0")

    def _samples(self, n_quad: int) -> dict:
        """Fields sampled once for the inner products (Gauss-Legendre nodes, then x = 0 and x = L)."""
        cache = self.__dict__.setdefault("_sample_cache", {})
        if n_quad in cache:
            return cache[n_quad]
        p, eq = self.params, self._eq
        t, _ = gauss_legendre(n_quad)
        u = 0.5 * (t + 1.0)
        x2 = np.concatenate([u * p.L2, [0.0, p.L2]])
        x3 = np.concatenate([u * p.L3, [0.0, p.L3]])
        w2 = np.einsum("mpdk,mk->mdp", self._bending_values(2, x2, 3), self._coef[:, eq.ia])
        w3 = np.einsum("mpdk,mk->mdp", self._bending_values(3, x3, 3), self._coef[:, eq.ib])
        u2 = np.einsum("mpdk,mk->mdp", torsion_basis(self._k2, x2, n_deriv=2), self._coef[:, eq.iu2])
        u3 = np.einsum("mpdk,mk->mdp", torsion_basis(self._k3, x3, n_deriv=2), self._coef[:, eq.iu3])
        q = slice(0, n_quad)
        s = {"w2": w2[:, 0, q], "w2x": w2[:, 1, q], "w2xx": w2[:, 2, q], "w3": w3[:, 0, q], "w3x": w3[:, 1, q],
             "w3xx": w3[:, 2, q],
             "u2": u2[:, 0, q], "u2x": u2[:, 1, q], "u3": u3[:, 0, q], "u3x": u3[:, 1, q],
             "points": np.stack([w3[:, 0, -1], u3[:, 0, -1], w2[:, 0, -1], u2[:, 0, -1], w2[:, 1, -1],
                                 w3[:, 1, -1], w2[:, 1, -2], w3[:, 1, -2]])}
        cache[n_quad] = s
        return s

    def _point_weights(self) -> np.ndarray:
        p, eq = self.params, self._eq
        # J3 always turns with link 3's root: with joint 3 clamped w3'(0) = w2'(L2), so the J3
        # term is the Icv + J3 of the locked elbow's moment row
        return np.array([p.Mtip, p.Mtip, p.Mc, p.Mc, p.Icv, p.Itipv, p.J2 if eq.spring2 else 0.0, p.J3])

    def inner_product(self, other: "VerticalFieldSet | None" = None) -> np.ndarray:
        """The kinetic-energy inner product (docs/model.md, vertical) ``<self_i, other_j>``.

        ``int rho2 (w2 w2 + u2 u2) + int rho3 (w3 w3 + u3 u3) + Mc (u2 u2 + w2 w2)(L2)
        + Icv w2' w2'(L2) + J2 w2' w2'(0) + J3 w3' w3'(0) + Mtip (u3 u3 + w3 w3)(L3) + Itipv w3' w3'(L3)``
        (J2 with a spring shoulder only), with this configuration's weights.

        Returns
        -------
        numpy.ndarray, shape (len(self), len(other))
        """
        other = self if other is None else other
        p = self.params
        wq, a, b = self._quadrature(other)
        M = (0.5 * p.L2 * p.rho2) * ((a["w2"] * wq) @ b["w2"].T + (a["u2"] * wq) @ b["u2"].T)
        M += (0.5 * p.L3 * p.rho3) * ((a["w3"] * wq) @ b["w3"].T + (a["u3"] * wq) @ b["u3"].T)
        M += (a["points"] * self._point_weights()[:, None]).T @ b["points"]
        return M

    def stiffness_product(self, other: "VerticalFieldSet | None" = None) -> np.ndarray:
        """The strain-energy inner product: ``int EA u' u' + EI w'' w''`` over both links plus the hinge springs.

        ``K2 w2'(0) w2'(0) + K3 (w3'(0) - w2'(L2)) (w3'(0) - w2'(L2))`` for spring hinges.

        Returns
        -------
        numpy.ndarray, shape (len(self), len(other))
        """
        other = self if other is None else other
        p, eq = self.params, self._eq
        wq, a, b = self._quadrature(other)
        K = (0.5 * p.L2) * (eq.EI2 * (a["w2xx"] * wq) @ b["w2xx"].T + p.EA2 * (a["u2x"] * wq) @ b["u2x"].T)
        K += (0.5 * p.L3) * (eq.EI3 * (a["w3xx"] * wq) @ b["w3xx"].T + p.EA3 * (a["u3x"] * wq) @ b["u3x"].T)
        pa, pb = a["points"], b["points"]
        if eq.spring2:
            K += eq.K2 * np.outer(pa[6], pb[6])
        if eq.spring3:
            K += eq.K3 * np.outer(pa[7] - pa[4], pb[7] - pb[4])
        return K


class VerticalModeSet(NaturalModes, VerticalFieldSet):
    """The n lowest in-plane system modes of one configuration, mass-normalized.

    Returned by :func:`solve_vertical_modes`; shapes and output maps are those of
    :class:`VerticalFieldSet`. Each mode's sign makes the tip's normal displacement w3(L3) positive
    (else its axial one, else the elbow's normal displacement, else the shoulder's slope).

    Examples
    --------
    >>> from modal import ArmParameters, Clamped
    >>> m = solve_vertical_modes(ArmParameters.preset(), theta3=0.0, shoulder=Clamped(), elbow=Clamped(), n_modes=2)
    >>> m                                          # doctest: +ELLIPSIS
    VerticalModeSet(shoulder=Clamped(), elbow=Clamped(), theta3=0, n_modes=2, frequencies_hz=[1.68394, 5.00051])
    """

    def __repr__(self) -> str:
        """The configuration (theta3 in rad) and the frequencies [Hz]."""
        hz = ", ".join(f"{float(f):.6g}" for f in self.frequencies_hz)
        return (f"VerticalModeSet(shoulder={self.shoulder!r}, elbow={self.elbow!r}, theta3={self.theta3:.6g}, "
                f"n_modes={self.n_modes}, frequencies_hz=[{hz}])")

    @property
    def tau2_participation(self) -> np.ndarray:
        """Modal force per unit joint-2 torque, ``w2_j'(0)`` (zeros when the shoulder is clamped)."""
        return self.theta2_elastic if self._eq.spring2 else np.zeros(self.n_modes)

    @property
    def tau3_participation(self) -> np.ndarray:
        """Modal force per unit joint-3 torque, ``w3_j'(0) - w2_j'(L2)`` (zeros when the elbow is clamped)."""
        return self.theta3_elastic if self._eq.spring3 else np.zeros(self.n_modes)

    @property
    def tip_force_participation(self) -> np.ndarray:
        """Modal force per unit tip force along e3 and n3, ``(u3_j(L3), w3_j(L3))``, shape (n, 2)."""
        return self.tip_displacement


class PreloadedVerticalFrequencyEquation(VerticalFrequencyEquation):
    """The in-plane frequency equation with gravity's axial preload (geometric stiffness) in both links.

    The links are :class:`modal.preloaded.PreloadedBendingMember` beam-columns carrying the axial
    forces N2(x), N3(x) of docs/model.md 10.9; every shear of :class:`VerticalFrequencyEquation`'s
    rows becomes ``EI w''' - N w'`` (the elbow balances V6, V7 and the tip row V12), and the
    Wittrick-Williams count uses the members' exact dynamic stiffness and clamped-clamped counts.
    The axial rows and the inner product are unchanged; the stiffness product gains
    ``int N w_i' w_j'``. The configuration is the undeformed one: the static sag is not in it.

    Parameters
    ----------
    params : ArmParameters
    theta3 : float
        Relative elbow angle [rad], in [-pi, pi].
    shoulder, elbow : Clamped or SpringHinge
    gravity : float
        Gravitational acceleration [m/s^2], 0 < gravity <= :data:`MAX_GRAVITY`.
    theta2 : float
        Link 2's angle from the upward vertical [rad], in [0, pi] (0: standing, pi: hanging).

    Raises
    ------
    TypeError, ValueError
        For a bad argument, or a preload beyond :data:`modal.preloaded.PRELOAD_LIMIT`.

    Examples
    --------
    >>> from modal import ArmParameters, Clamped
    >>> eq = PreloadedVerticalFrequencyEquation(ArmParameters.preset(), 0.0, Clamped(), Clamped(), gravity=9.81,
    ...                                         theta2=0.0)
    >>> [round(n, 3) for n in eq.N2 + eq.N3]      # -9.81 x the weight beyond: root, end of link 2, of link 3 [N]
    [-21.405, -19.161, -3.661, -2.845]
    """

    def __init__(self, params: ArmParameters, theta3: float, shoulder: PlanarJoint, elbow: PlanarJoint, *,
                 gravity: float, theta2: float):
        check_vertical_configuration(params, theta3, shoulder, elbow)
        check_in_range("gravity", gravity, 0.0, MAX_GRAVITY, unit="m/s^2")
        if not float(gravity) > 0.0:
            raise ValueError(f"gravity = {gravity!r} m/s^2 is not allowed here: it must be > 0 "
                             "(without gravity use VerticalFrequencyEquation)")
        check_in_range("theta2", theta2, 0.0, math.pi, unit="rad")
        self.gravity, self.theta2 = float(gravity), float(theta2)
        (a2, b2), (a3, b3) = link_preloads(params, gravity, theta2, theta3)
        EI2, EI3 = params.in_plane_rigidities()
        members = []
        for i, (EI, rho, L, N0, N1) in ((2, (EI2, params.rho2, params.L2, a2, b2)),
                                        (3, (EI3, params.rho3, params.L3, a3, b3))):
            try:
                members.append(PreloadedBendingMember(EI, rho, L, N0=N0, N1=N1))
            except ValueError as err:
                raise ValueError(f"gravity = {float(gravity)!r} m/s^2 at theta2 = {float(theta2)!r} rad is too "
                                 f"large for link {i}: {err}") from None
        self.member2, self.member3 = members
        #: axial forces at the root and the end of links 2 and 3 [N], tension positive
        self.N2 = (a2, a2 + b2 * params.L2)
        self.N3 = (a3, a3 + b3 * params.L3)
        super().__init__(params, theta3, shoulder, elbow)

    @property
    def n_rigid(self) -> int:
        """0: with gravity a free hinge's rigid mode becomes a pendulum (an unstable one is refused)."""
        return 0

    def _end_values(self, omega, series2, series3):
        _, _, k2, k3 = self.wavenumbers(omega)
        p = self.params
        return (self.member2.end_values(omega, series2), self.member3.end_values(omega, series3),
                _rod_end_values(k2, p.L2), _rod_end_values(k3, p.L3))

    def _assemble(self, B2, B3, A2, A3, w2) -> np.ndarray:
        """The rows of :meth:`VerticalFrequencyEquation._assemble` with the shears ``EI w''' - N w'``."""
        H = super()._assemble(B2, B3, A2, A3, w2)
        c, s = self.c, self.s
        Q2, P3, Q3 = B2[:, 1], B3[:, 0], B3[:, 1]
        ia, ib = self.ia, self.ib
        n2L, n30, n3L = self.N2[1], self.N3[0], self.N3[1]
        H[:, 5, ib] += s * n30 * P3[:, 1]       # e2: -s (EI3 w3'''(0) - N3(0) w3'(0))
        H[:, 6, ia] += n2L * Q2[:, 1]           # n2: -(EI2 w2'''(L2) - N2(L2) w2'(L2))
        H[:, 6, ib] += -c * n30 * P3[:, 1]      #     + c (EI3 w3'''(0) - N3(0) w3'(0))
        H[:, 11, ib] += -n3L * Q3[:, 1]         # tip: EI3 w3'''(L3) - N3(L3) w3'(L3) + w^2 Mtip w3(L3)
        return H

    def _frame_stiffness(self, omega: np.ndarray, K2: np.ndarray, K3: np.ndarray) -> np.ndarray:
        p = self.params
        _, _, k2, k3 = self.wavenumbers(omega)
        K = self._T2b.T @ K2 @ self._T2b
        K += self._T3b.T @ K3 @ self._T3b
        K += self._T2a.T @ rod_member(_rod_end_values(k2, p.L2), p.EA2) @ self._T2a
        K += self._T3a.T @ rod_member(_rod_end_values(k3, p.L3), p.EA3) @ self._T3a
        K += self._lumped_stiff[None] - (omega**2)[:, None, None] * self._lumped_mass[None]
        return 0.5 * (K + K.transpose(0, 2, 1))

    def dynamic_stiffness(self, omega: np.ndarray) -> np.ndarray:
        """Exact dynamic stiffness of the preloaded planar frame on :attr:`dofs`, shape (m, nd, nd)."""
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        return self._frame_stiffness(omega, self.member2.dynamic_stiffness(omega)[0],
                                     self.member3.dynamic_stiffness(omega)[0])

    def count(self, omega: np.ndarray) -> np.ndarray:
        """Wittrick-Williams count with the preloaded members: natural frequencies strictly below omega.

        ``J = J0 + s{K}``: J0 sums the bending members' clamped-clamped counts (each by the
        Wittrick-Williams theorem on the member's own exact segments,
        :class:`modal.preloaded.PreloadedBendingMember`) and the rods' ``floor(k L / pi)``. A
        destabilizing preload's modes with omega^2 <= 0 are counted too (J counts the eigenvalues
        omega_j^2 below omega^2).
        """
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        (K2, j2), (K3, j3) = self.member2.dynamic_stiffness(omega), self.member3.dynamic_stiffness(omega)
        _, _, k2, k3 = self.wavenumbers(omega)
        p = self.params
        j0 = j2 + j3 + np.floor(k2 * p.L2 / np.pi).astype(int) + np.floor(k3 * p.L3 / np.pi).astype(int)
        return self._ww_count(omega, j0, first=self._frame_stiffness(omega, K2, K3))


class _PreloadedFields:
    """Mixed into the field and mode sets of :class:`PreloadedVerticalFrequencyEquation`: the members'
    bases instead of :mod:`modal.basis`, and the geometric stiffness in the stiffness product."""

    def _bending_values(self, link: int, x: np.ndarray, n_deriv: int) -> np.ndarray:
        eq = self._eq
        if link == 2:
            return eq.member2.basis(self._basis_omega, x, self._series2, n_deriv)
        return eq.member3.basis(self._basis_omega, x, self._series3, n_deriv)

    def stiffness_product(self, other=None) -> np.ndarray:
        """The strain-energy inner product with the preload: :meth:`VerticalFieldSet.stiffness_product`
        plus ``int N2 w2i' w2j' + int N3 w3i' w3j'``.

        Returns
        -------
        numpy.ndarray, shape (len(self), len(other))
        """
        other = self if other is None else other
        K = super().stiffness_product(other)
        p, eq = self.params, self._eq
        wq, a, b = self._quadrature(other)
        u = 0.5 * (gauss_legendre(wq.size)[0] + 1.0)
        K += (0.5 * p.L2) * (a["w2x"] * (wq * eq.member2.N(u * p.L2))) @ b["w2x"].T
        K += (0.5 * p.L3) * (a["w3x"] * (wq * eq.member3.N(u * p.L3))) @ b["w3x"].T
        return K

    @property
    def gravity(self) -> float:
        """Gravitational acceleration of the preload [m/s^2]."""
        return self._eq.gravity

    @property
    def theta2(self) -> float:
        """Link 2's angle from the upward vertical [rad]."""
        return self._eq.theta2


class PreloadedVerticalFieldSet(_PreloadedFields, VerticalFieldSet):
    """In-plane fields of a configuration with gravity's preload (:class:`PreloadedVerticalFrequencyEquation`)."""


class PreloadedVerticalModeSet(_PreloadedFields, VerticalModeSet):
    """The in-plane system modes with gravity's preload; a :class:`VerticalModeSet` in every other respect.

    Orthonormal in the unchanged mass inner product; :attr:`stiffness_matrix` includes
    ``int N w_i' w_j'`` and is ``diag(omega**2)`` to round-off.
    """

    def __repr__(self) -> str:
        """The configuration (angles in rad), the gravity [m/s^2] and the frequencies [Hz]."""
        hz = ", ".join(f"{float(f):.6g}" for f in self.frequencies_hz)
        return (f"PreloadedVerticalModeSet(shoulder={self.shoulder!r}, elbow={self.elbow!r}, "
                f"theta2={self.theta2:.6g}, theta3={self.theta3:.6g}, gravity={self.gravity:.6g}, "
                f"n_modes={self.n_modes}, frequencies_hz=[{hz}])")


PreloadedVerticalFrequencyEquation.field_set_class = PreloadedVerticalFieldSet
PreloadedVerticalFrequencyEquation.mode_set_class = PreloadedVerticalModeSet


def solve_vertical_modes(
    params: ArmParameters,
    *,
    theta3: float,
    shoulder: PlanarJoint,
    elbow: PlanarJoint,
    n_modes: int = 4,
    guess: np.ndarray | None = None,
    gravity: float = 0.0,
    theta2: float | None = None,
    sag: bool = False,
) -> VerticalModeSet:
    """The ``n_modes`` lowest in-plane modes, gravity-free or with the weights' preload (what
    :func:`modal.solve_vertical_modes` calls).

    :func:`modal.solve_vertical_modes` (:mod:`modal.solvers`) is the public entry and documents every
    argument; it also gives the modes about the exact sag (``sag=True``), which here is deprecated:
    ``sag=True`` is passed on to it with a :class:`DeprecationWarning`.

    Parameters
    ----------
    params, theta3, shoulder, elbow, n_modes, guess, gravity, theta2
        As :func:`modal.solve_vertical_modes`.
    sag : bool, optional
        Deprecated here (see above). Default False.

    Returns
    -------
    VerticalModeSet
        With gravity a :class:`PreloadedVerticalModeSet` (its ``stiffness_matrix`` includes the
        geometric stiffness).

    Raises
    ------
    ValueError, TypeError
        As :func:`modal.solve_vertical_modes`.

    Examples
    --------
    >>> import math
    >>> from modal import ArmParameters, Clamped
    >>> m = solve_vertical_modes(ArmParameters.preset(), theta3=math.radians(90), shoulder=Clamped(),
    ...                          elbow=Clamped(), n_modes=4)
    >>> [round(float(f), 5) for f in m.frequencies_hz]     # docs/model.md's reference table
    [1.99866, 3.86732, 34.05611, 60.16915]
    """
    check_int_in_range("n_modes", n_modes, 1, MAX_MODES)
    if theta2 is not None:
        check_in_range("theta2", theta2, 0.0, math.pi, unit="rad")
    check_in_range("gravity", gravity, 0.0, MAX_GRAVITY, unit="m/s^2")
    if not isinstance(sag, bool):
        raise TypeError(f"sag must be a bool, got {sag!r}")
    if sag:
        if not gravity > 0.0 or theta2 is None:
            raise ValueError(f"sag=True needs gravity > 0 and theta2 (got gravity = {gravity!r} m/s^2, theta2 = "
                             f"{theta2!r})")
        import warnings

        warnings.warn("modal.vertical.solve_vertical_modes(sag=True) is deprecated: call modal.solve_vertical_modes "
                      "(modal.solvers), which dispatches the sag", DeprecationWarning, stacklevel=2)
        from .solvers import solve_vertical_modes as dispatch

        return dispatch(params, theta3=theta3, shoulder=shoulder, elbow=elbow, n_modes=n_modes, guess=guess,
                        gravity=gravity, theta2=theta2, sag=True)
    if gravity > 0.0:
        return _solve_preloaded(params, theta3, shoulder, elbow, int(n_modes), guess, gravity, theta2)
    eq = VerticalFrequencyEquation(params, theta3, shoulder, elbow)
    if eq.n_rigid > n_modes:
        raise ValueError(f"n_modes = {n_modes!r} is out of range: both hinges are free (K = 0), so the first "
                         f"{eq.n_rigid} modes are rigid; ask for at least {eq.n_rigid}")
    omega = lowest_roots(eq, int(n_modes), eq.n_rigid, guess)
    return build_modeset(eq, omega, cls=VerticalModeSet, sign_rows=(0, 1, 2, 6))


def _solve_preloaded(params, theta3, shoulder, elbow, n_modes, guess, gravity, theta2) -> PreloadedVerticalModeSet:
    """:func:`solve_vertical_modes` with gravity's preload."""
    if theta2 is None:
        raise ValueError(f"theta2 is required with gravity = {float(gravity)!r} m/s^2: link 2's angle from the "
                         "upward vertical [rad], in [0, pi] (the preload depends on it)")
    eq = PreloadedVerticalFrequencyEquation(params, theta3, shoulder, elbow, gravity=gravity, theta2=theta2)
    unstable = eq.unstable_count()
    if unstable:
        raise ValueError(
            f"gravity = {float(gravity)!r} m/s^2 at theta2 = {float(theta2)!r} rad, theta3 = {float(theta3)!r} rad "
            f"with shoulder={shoulder!r}, elbow={elbow!r} is statically unstable: the preload's geometric "
            f"stiffness leaves {unstable} mode(s) with omega^2 <= 0 (a spring hinge too soft to hold up what "
            "stands above it); stiffen the hinge, or choose angles at which the links hang (link 2 at theta2, "
            "link 3 at theta2 - theta3 from the upward vertical)")
    omega = lowest_roots(eq, n_modes, 0, guess)
    return build_modeset(eq, omega, cls=PreloadedVerticalModeSet, sign_rows=(0, 1, 2, 6))


def _forced(eq: VerticalFrequencyEquation, omega: float, rhs: np.ndarray) -> VerticalFieldSet:
    """Exact fields under the point loads ``rhs`` (columns) at circular frequency ``omega``."""
    w = np.array([float(omega)])
    s2, s3 = eq.series_masks(w)
    H = eq._raw_h(w, s2, s3)[0]
    r = np.abs(H).max(axis=1)
    Hs = H / r[:, None]
    col = _column_scales(Hs[None])[0, 0]
    v = np.linalg.solve(Hs / col[None, :], rhs / r[:, None]) / col[:, None]
    n = rhs.shape[1]
    cls = getattr(eq, "field_set_class", VerticalFieldSet)
    return cls(eq, np.full(n, float(omega)), v.T, np.repeat(s2, n), np.repeat(s3, n))


def _check_loads(eq: VerticalFrequencyEquation, tau2, tau3, fa, fn) -> np.ndarray:
    for name, v in (("tau2", tau2), ("tau3", tau3), ("tip_force_axial", fa), ("tip_force_normal", fn)):
        check_finite(name, v)
    return eq.load_vector(tau2=tau2, tau3=tau3, tip_force_axial=fa, tip_force_normal=fn)[:, None]


def vertical_static_deflection(params: ArmParameters, *, theta3: float, shoulder: PlanarJoint, elbow: PlanarJoint,
                               tau2: float = 0.0, tau3: float = 0.0, tip_force_axial: float = 0.0,
                               tip_force_normal: float = 0.0) -> VerticalFieldSet:
    """Exact in-plane static deflection under joint torques and a tip force (no modal truncation).

    Solves the boundary-value problem at omega = 0, where the bases are the exact static
    polynomials (cubic bending, linear axial).

    Parameters
    ----------
    params : ArmParameters
    theta3 : float
        Relative elbow angle [rad].
    shoulder, elbow : Clamped or SpringHinge
        A spring hinge needs K > 0 (a free hinge has no static equilibrium).
    tau2, tau3 : float, optional
        Joint torques [N m] (spring hinges only; a clamp absorbs its torque).
    tip_force_axial, tip_force_normal : float, optional
        Tip force along e3 and n3 [N].

    Returns
    -------
    VerticalFieldSet
        One field.

    Raises
    ------
    ValueError
        For a free hinge (K = 0), or a non-finite load.

    Examples
    --------
    >>> from modal import ArmParameters, Clamped, SpringHinge
    >>> d = vertical_static_deflection(ArmParameters.preset(), theta3=0.0, shoulder=SpringHinge(K=100.0),
    ...                                elbow=Clamped(), tau2=1.0)
    >>> round(float(d.tip_displacement[0, 1]), 12)   # rigid turn: tau2 (L2 + L3) / K2
    0.0104
    """
    eq = VerticalFrequencyEquation(params, theta3, shoulder, elbow)
    if eq.n_rigid:
        raise ValueError("K = 0.0 is not allowed for a static deflection: a free hinge has no static equilibrium "
                         "under load (K must be > 0)")
    return _forced(eq, 0.0, _check_loads(eq, tau2, tau3, tip_force_axial, tip_force_normal))


def vertical_harmonic_response(params: ArmParameters, *, theta3: float, shoulder: PlanarJoint, elbow: PlanarJoint,
                               omega: float, tau2: float = 0.0, tau3: float = 0.0, tip_force_axial: float = 0.0,
                               tip_force_normal: float = 0.0) -> VerticalFieldSet:
    """Exact undamped steady harmonic response (amplitudes) to loads ``... e^{i omega t}``.

    Parameters
    ----------
    omega : float
        Circular forcing frequency [rad/s], > 0, not a natural frequency.
    params, theta3, shoulder, elbow, tau2, tau3, tip_force_axial, tip_force_normal
        As in :func:`vertical_static_deflection`.

    Returns
    -------
    VerticalFieldSet
        One field of amplitudes.

    Raises
    ------
    ValueError
        For a bad argument.

    Examples
    --------
    >>> from modal import ArmParameters, Clamped
    >>> r = vertical_harmonic_response(ArmParameters.preset(), theta3=0.0, shoulder=Clamped(), elbow=Clamped(),
    ...                                omega=1.0, tip_force_normal=1.0)
    >>> bool(r.tip_displacement[0, 1] > 0)
    True
    """
    check_positive("omega", omega)
    eq = VerticalFrequencyEquation(params, theta3, shoulder, elbow)
    return _forced(eq, omega, _check_loads(eq, tau2, tau3, tip_force_axial, tip_force_normal))


class VerticalModalModel:
    """The in-plane modal state-space model of one configuration, with the exact static correction.

    ``q_j'' + 2 zeta w_j q_j' + w_j^2 q_j = (B u)_j``, ``y = C q + D u``, inputs
    :data:`VERTICAL_INPUT_NAMES` (tau2, tau3, tip force along e3 and n3), outputs
    :data:`VERTICAL_OUTPUT_NAMES`; ``D = G - C diag(1/w^2) B`` with G the exact static gain (one
    exact static solve per input), so the quasi-static part of every output is exact however few
    modes are kept.

    A class of its own rather than :class:`modal.response.ModalModel` generalized: that class's
    inputs are the horizontal loads (tau1, the horizontal tip force, joint-1 motion) wired into
    its load, gain and rigid-field machinery, while the in-plane model has other inputs, outputs
    and statics; a common base would have to change the horizontal model's public attributes. What
    is shared is the part that is the same: the exact zero-order-hold simulation of the modal
    oscillators (:meth:`modal.response.ModalModel.simulate`) and the gauges (:class:`modal.response.Gauges`).

    Parameters
    ----------
    modes : VerticalModeSet
    damping_ratio : float, optional
        Modal damping ratio of every mode, 0..10.
    gauges : modal.response.Gauges, optional
        Strain-gauge positions x2, x3 and radii r2, r3.
    static_correction : bool, optional
        Default True; not available with a free hinge (K = 0), where D is zero.

    Raises
    ------
    TypeError, ValueError
        For a bad argument.

    Examples
    --------
    >>> from modal import ArmParameters, Clamped, SpringHinge
    >>> m = solve_vertical_modes(ArmParameters.preset(), theta3=0.0, shoulder=Clamped(), elbow=SpringHinge(K=50.0))
    >>> y = VerticalModalModel(m).static_outputs(np.array([0.0, 1.0, 0.0, 0.0]))
    >>> round(float(y[1]), 12), round(float(y[3]), 12)   # tau3 turns link 3 rigidly: L3 tau3 / K3, tau3 / K3
    (0.0104, 0.02)
    """

    def __init__(self, modes: VerticalModeSet, *, damping_ratio: float = 0.0, gauges: Gauges | None = None,
                 static_correction: bool = True):
        if not isinstance(modes, VerticalModeSet):
            raise TypeError(f"modes must be a VerticalModeSet, got {type(modes).__name__}")
        check_in_range("damping_ratio", damping_ratio, 0.0, _MAX_DAMPING_RATIO)
        if gauges is not None and not isinstance(gauges, Gauges):
            raise TypeError(f"gauges must be a modal.response.Gauges, got {type(gauges).__name__}")
        self.modes = modes
        self.damping_ratio = float(damping_ratio)
        self.gauges = Gauges() if gauges is None else gauges
        self.omega = modes.omega
        self.B = np.stack([modes.tau2_participation, modes.tau3_participation,
                           modes.tip_force_participation[:, 0], modes.tip_force_participation[:, 1]], axis=1)
        self.C = modes.outputs(self.gauges)
        rigid = np.any(self.omega == 0.0)
        self.static_correction = bool(static_correction) and not rigid
        if self.static_correction:
            self.G = self.static_gain()
            self.D = self.G - self.C @ (self.B / self.omega[:, None] ** 2)
        else:
            self.G = None
            self.D = np.zeros((len(VERTICAL_OUTPUT_NAMES), len(VERTICAL_INPUT_NAMES)))

    def static_gain(self) -> np.ndarray:
        """Exact static outputs per unit input (no truncation), shape (8, 4).

        Raises
        ------
        ValueError
            With a free hinge (K = 0).
        """
        eq = self.modes.equation
        if eq.n_rigid:
            raise ValueError("K = 0.0 is not allowed for a static gain: a free hinge has no static equilibrium "
                             "under load (K must be > 0)")
        rhs = np.stack([eq.load_vector(tau2=1.0), eq.load_vector(tau3=1.0), eq.load_vector(tip_force_axial=1.0),
                        eq.load_vector(tip_force_normal=1.0)], axis=1)
        return _forced(eq, 0.0, rhs).outputs(self.gauges)

    def _inputs(self, u, rows: int | None = None) -> np.ndarray:
        a = np.asarray(u, dtype=float)
        k = len(VERTICAL_INPUT_NAMES)
        want = (k,) if rows is None else (rows, k)
        if a.shape != want:
            raise ValueError(f"u has shape {a.shape}: it must have shape {want} (inputs "
                             f"{', '.join(VERTICAL_INPUT_NAMES)})")
        if not np.all(np.isfinite(a)):
            raise ValueError("u contains NaN or inf: every input must be finite")
        return a

    def outputs(self, q: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Outputs ``C q + D u`` for modal coordinates ``q`` (n,) and inputs ``u`` (4,)."""
        return self.C @ np.asarray(q, dtype=float) + self.D @ self._inputs(u)

    def static_outputs(self, u: np.ndarray) -> np.ndarray:
        """Outputs at static equilibrium under constant inputs ``u`` (4,).

        Raises
        ------
        ValueError
            With a free hinge (K = 0).
        """
        if np.any(self.omega == 0.0):
            raise ValueError("K = 0.0 is not allowed for static outputs: a free hinge has no static equilibrium "
                             "under load (K must be > 0)")
        u = self._inputs(u)
        return self.outputs((self.B @ u) / self.omega**2, u)

    def energy(self, q: np.ndarray, qdot: np.ndarray) -> float:
        """Mechanical energy ``sum (qdot^2 + w^2 q^2) / 2`` [J] (mass-normalized modes)."""
        return 0.5 * float(np.sum(np.asarray(qdot) ** 2 + self.omega**2 * np.asarray(q) ** 2))

    def simulate(self, t: np.ndarray, u: np.ndarray, *, q0: np.ndarray | None = None,
                 qdot0: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Response to inputs held constant over each interval of a uniform time grid (exact steps).

        Parameters
        ----------
        t : array_like, shape (N,)
            Uniform increasing times [s], N >= 2.
        u : array_like, shape (N, 4)
            Inputs; ``u[k]`` acts over ``[t[k], t[k+1]]``.
        q0, qdot0 : array_like, shape (n_modes,), optional
            Initial modal state.

        Returns
        -------
        y : numpy.ndarray, shape (N, 8)
        q : numpy.ndarray, shape (N, n_modes)

        Raises
        ------
        ValueError
            For a bad time grid or inputs.
        """
        # the horizontal model's exact zero-order-hold stepping, on this model's omega, damping, B, C, D
        # and input check (it reads nothing else)
        return ModalModel.simulate(self, t, u, q0=q0, qdot0=qdot0)
