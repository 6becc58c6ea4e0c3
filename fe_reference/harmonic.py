"""The exudyn FE model's damped frequency response of the horizontal subsystem (the witness of ``flexarm bode``).

The linearized model of :func:`fe_reference.modes.horizontal_system` (``M``, ``K`` on the null space of
the out-of-plane constraints) is loaded by FE load vectors for the joint torque ``tau1`` (about the
vertical at link 2's root node), the horizontal tip force (along the paper's +y, exudyn -Z, at the tip
node) and the reference acceleration ``alpha1`` (``-M r``, ``r`` the rigid rotation about the vertical),
and read at FE output rows: the tip deflection ``y3(L3) = -uZ``, ``theta1_elastic`` (the root's rotation
about the vertical; 0 when clamped), the section moment at link 2's root about the vertical
(``joint1_reaction_torque``: the beams' elastic nodal moment on the root node), the tip deflection
relative to the rigid arm at the actual joint angle, and the tip velocity and acceleration
(``i w`` and ``-w^2`` times the tip deflection).

Damping is modal, through **all** the FE's own modes: the pencil ``M x = mu (K + sigma M) x`` is solved
completely (``X^T (K + sigma M) X = I``), so that

    H(w) = sum_j  x_j x_j^T / d_j(w),   d_j = mu_j (w_j^2 - w^2 + 2 i zeta w_j w),  w_j^2 = 1/mu_j - sigma

is exactly ``(K - w^2 M + i w C)^-1`` with ``C = M Phi diag(2 zeta w_j) Phi^T M`` on the mass-normalized
modes ``Phi``. The massless coordinates of the Euler-Bernoulli sections (``mu_j = 0``) have ``d_j = 1``:
their exact static flexibility, with no truncation. At ``zeta = 0`` it is the FE's own harmonic solve
``(K - w^2 M) x = f`` (and at ``w = 0`` its static solve ``K x = f``) up to round-off;
:meth:`FEHarmonicSystem.direct_response` does that complex solve for comparison.
"""

from __future__ import annotations

import dataclasses
import math
import numbers

import numpy as np
import scipy.linalg

from modal import ArmParameters, Clamped, PinnedSpring
from modal.linear import FrequencyResponse

from .model import ArmFEModel, FEOptions, build_arm_model
from .modes import HorizontalSystem, horizontal_system

__all__ = ["FE_INPUT_NAMES", "FE_OUTPUT_NAMES", "FEHarmonicSystem", "FEFrequencyResponse", "harmonic_system",
           "fe_frequency_response"]

#: Inputs the FE response has (a subset of :data:`modal.response.INPUT_NAMES`).
FE_INPUT_NAMES = ("tau1", "tip_force", "alpha1")
#: Outputs the FE response has (a subset of :data:`modal.linear.STATE_SPACE_OUTPUT_NAMES`).
FE_OUTPUT_NAMES = ("tip_deflection", "theta1_elastic", "joint1_reaction_torque", "tip_deflection_elastic",
                   "tip_velocity", "tip_acceleration")
_SIGMA = 1.0  # [rad^2/s^2], the shift of the pencil (as fe_reference.modes)
_RIGID_TOL = 1e-9  # |w_j^2| below this (x sigma) is a rigid mode
_FINITE_TOL = 100.0  # mu above this x eps x mu_max counts as a mode with mass (reporting only)


@dataclasses.dataclass(frozen=True)
class FEFrequencyResponse(FrequencyResponse):
    """The FE model's complex frequency responses (a :class:`modal.linear.FrequencyResponse` with FE facts).

    Attributes
    ----------
    f_hz, H, output_names, input_names
        As :class:`modal.linear.FrequencyResponse`; outputs :data:`FE_OUTPUT_NAMES`, inputs
        :data:`FE_INPUT_NAMES`.
    damping_ratio : float
        Modal damping ratio of every FE mode.
    elements_per_link : int
    n_dof : int
        Horizontal degrees of freedom of the FE model (null-space coordinates).
    n_mass_modes : int
        Modes with mass (finite frequency); the other ``n_dof - n_mass_modes`` are massless (static).
    mode_frequencies_hz : numpy.ndarray
        The lowest FE natural frequencies [Hz] (up to 10).
    method : str
        ``"modal"`` (the sum over all FE modes) or ``"direct"`` (the complex solve).

    Examples
    --------
    >>> r = FEFrequencyResponse(np.array([1.0]), np.ones((1, 1, 1), complex), ("tip_deflection",), ("tau1",),
    ...                         0.0, 8, 40, 20, np.array([1.0]), "modal")
    >>> r.magnitude("tip_deflection", "tau1").tolist()
    [1.0]
    """

    damping_ratio: float
    elements_per_link: int
    n_dof: int
    n_mass_modes: int
    mode_frequencies_hz: np.ndarray
    method: str


class FEHarmonicSystem:
    """The FE horizontal subsystem with its load vectors, output rows and complete eigen-decomposition.

    Built by :func:`harmonic_system`.

    Attributes
    ----------
    model : ArmFEModel
    system : HorizontalSystem
    loads : numpy.ndarray, shape (n_dof, 3)
        Reduced load vectors ``N^T f`` per unit input, columns :data:`FE_INPUT_NAMES`.
    outputs : numpy.ndarray, shape (4, n_dof)
        Reduced output rows (the first four of :data:`FE_OUTPUT_NAMES`; velocity and acceleration
        follow from the tip deflection).
    mu : numpy.ndarray, shape (n_dof,)
        Eigenvalues of ``M x = mu (K + sigma M) x``, descending (``mu = 1/(w^2 + sigma)``; 0: massless).
    X : numpy.ndarray, shape (n_dof, n_dof)
        Its eigenvectors (columns), ``X^T (K + sigma M) X = I``.
    """

    def __init__(self, model: ArmFEModel, system: HorizontalSystem):
        self.model, self.system = model, system
        Mr, Kr = system.mass_matrix, system.stiffness_matrix
        mu, X = scipy.linalg.eigh(Mr, Kr + _SIGMA * Mr)
        order = np.argsort(mu)[::-1]
        self.mu, self.X = mu[order], X[:, order]
        mu_c = np.clip(self.mu, 0.0, None)
        stiff = 1.0 - _SIGMA * mu_c  # mu_j w_j^2
        self._stiff = np.where(np.abs(stiff) < _RIGID_TOL, 0.0, stiff)
        if isinstance(model.joint, PinnedSpring) and model.joint.K1 == 0.0:
            # a free joint: the mode of largest mu is the rigid turn, w = 0 exactly (the penalty-conditioned
            # pencil leaves it at w^2 ~ 1e-6 rad^2/s^2 of round-off)
            self._stiff[0] = 0.0
        self._mass = mu_c  # mu_j (x_j^T M x_j)
        self._wmu = np.sqrt(mu_c * np.clip(self._stiff, 0.0, None))  # mu_j w_j
        self.loads, self.outputs = self._vectors()
        self._P = self.outputs @ self.X  # (4, n)
        self._Q = self.X.T @ self.loads  # (n, 3)

    # --- the FE load vectors and output rows ----------------------------------------------------
    def _vectors(self) -> tuple[np.ndarray, np.ndarray]:
        m, s = self.model, self.system
        n_full = s.M.shape[0]
        root = m.node_coordinates(m.nodes2[0])
        tip = m.node_coordinates(m.nodes3[-1])
        f = np.zeros((n_full, 3))
        f[root[4], 0] = 1.0  # tau1: a torque about exudyn Y (the vertical); G = I for Rxyz at rotX = rotY = 0
        f[tip[2], 1] = -1.0  # tip force along the paper's +y = exudyn -Z
        r = np.zeros(n_full)  # the rigid rotation about the vertical: uZ = -X, rotY = 1 at every node
        positions = [x * m.e2 for x in m.x2] + [m.params.L2 * m.e2 + x * m.e3 for x in m.x3]
        for k, pos in zip(list(m.nodes2) + list(m.nodes3), positions):
            idx = m.node_coordinates(k)
            r[idx[2]] = -pos[0]
            r[idx[4]] = 1.0
        f[:, 2] = -(s.M @ r)  # alpha1: the rigid-rotation inertia load -M r (J1 included when pinned)
        c = np.zeros((4, n_full))
        c[0, tip[2]] = -1.0
        pinned = isinstance(m.joint, PinnedSpring)
        if pinned:
            c[1, root[4]] = 1.0
        # the beams' elastic moment about the vertical on the root node, as the torque of link 2 on the joint
        k_row = s.K[root[4]].copy()
        if pinned:
            k_row[root[4]] -= float(m.joint.K1)  # the servo spring is the joint's, not the beam's
        c[2] = -k_row
        r_tip = -r[tip[2]]  # the tip's horizontal distance from the axis
        c[3] = c[0] - r_tip * c[1]
        N, oop = s.null_space, s.oop
        return N.T @ f[oop], c[:, oop] @ N

    # --- responses ---------------------------------------------------------------------------
    @property
    def n_dof(self) -> int:
        """Horizontal degrees of freedom (null-space coordinates)."""
        return int(self.mu.size)

    @property
    def n_mass_modes(self) -> int:
        """Modes with mass (finite frequency)."""
        return int(np.sum(self.mu > _FINITE_TOL * np.finfo(float).eps * self.mu[0]))

    @property
    def frequencies_hz(self) -> np.ndarray:
        """Natural frequencies of the modes with mass [Hz], ascending."""
        k = self.n_mass_modes
        return np.sqrt(self._stiff[:k] / self.mu[:k]) / (2.0 * math.pi)

    def _finish(self, f: np.ndarray, y: np.ndarray, zeta: float, method: str) -> FEFrequencyResponse:
        w = 2.0 * math.pi * f
        tip = y[:, 0]
        iw = (1j * w)[:, None]
        H = np.concatenate([y, (iw * tip)[:, None], (iw**2 * tip)[:, None]], axis=1)
        return FEFrequencyResponse(f_hz=f, H=H, output_names=FE_OUTPUT_NAMES, input_names=FE_INPUT_NAMES,
                                   damping_ratio=zeta, elements_per_link=int(self.model.elements_per_link),
                                   n_dof=self.n_dof, n_mass_modes=self.n_mass_modes,
                                   mode_frequencies_hz=self.frequencies_hz[:10].copy(), method=method)

    def response(self, f_hz, *, damping_ratio: float) -> FEFrequencyResponse:
        """The frequency response, modal damping on every FE mode (the sum over all of them).

        Parameters
        ----------
        f_hz : float or array_like
            Frequencies [Hz], finite and >= 0.
        damping_ratio : float
            Modal damping ratio zeta of every mode, in [0, 10].

        Returns
        -------
        FEFrequencyResponse
            ``method = "modal"``.

        Raises
        ------
        ValueError
            For a bad frequency or damping ratio, or, undamped, a frequency at a natural frequency
            (0 Hz with a free joint).

        Examples
        --------
        >>> import math
        >>> from modal import ArmParameters, PinnedSpring
        >>> hs = harmonic_system(ArmParameters.preset(), theta2=math.pi / 2, theta3=0.0, joint=PinnedSpring(K1=100.0),
        ...                      elements_per_link=4)
        >>> r = hs.response([0.0], damping_ratio=0.02)
        >>> # (L2 + L3) / K1, exact for the FE up to its linear solve's eps cond(K) ~ 1e-6 relative
        >>> round(float(r.response("tip_deflection", "tau1")[0].real), 7)
        0.0104
        """
        f = _frequencies(f_hz)
        zeta = _damping(damping_ratio)
        w = 2.0 * math.pi * f
        d = (self._stiff[None, :] - w[:, None] ** 2 * self._mass[None, :]
             + 2j * zeta * w[:, None] * self._wmu[None, :])
        if np.any(d == 0.0):
            i, j = np.argwhere(d == 0.0)[0]
            raise ValueError(f"f_hz = {float(f[i])!r} Hz is not allowed: it is the natural frequency of FE mode "
                             f"{j + 1} and the response is undamped there (give damping_ratio > 0 or another "
                             "frequency)")
        y = np.einsum("on,mn,ni->moi", self._P, 1.0 / d, self._Q)
        return self._finish(f, y, zeta, "modal")

    def direct_response(self, f_hz, *, damping_ratio: float = 0.0) -> FEFrequencyResponse:
        """The same response by a complex solve ``(K - w^2 M + i w C) x = f`` at each frequency.

        ``C = M Phi diag(2 zeta w_j) Phi^T M`` on the mass-normalized modes with mass ``Phi``. At
        ``damping_ratio = 0`` this is the FE's plain harmonic (static at 0 Hz) solve, independent of
        the eigen-decomposition.

        Parameters
        ----------
        f_hz : float or array_like
            Frequencies [Hz], finite and >= 0.
        damping_ratio : float, optional
            In [0, 10].

        Returns
        -------
        FEFrequencyResponse
            ``method = "direct"``.

        Raises
        ------
        ValueError
            For a bad frequency or damping ratio, or a singular dynamic stiffness.
        """
        f = _frequencies(f_hz)
        zeta = _damping(damping_ratio)
        Mr, Kr = self.system.mass_matrix, self.system.stiffness_matrix
        C = np.zeros_like(Mr)
        if zeta > 0.0:
            k = self.n_mass_modes
            phi = self.X[:, :k] / np.sqrt(self.mu[:k])  # mass-normalized
            w_j = np.sqrt(self._stiff[:k] / self.mu[:k])
            MP = Mr @ phi
            C = (MP * (2.0 * zeta * w_j)) @ MP.T
        y = np.empty((f.size, self.outputs.shape[0], self.loads.shape[1]), complex)
        for m, wm in enumerate(2.0 * math.pi * f):
            A = Kr - wm**2 * Mr + 1j * wm * C
            try:
                x = scipy.linalg.solve(A, self.loads.astype(complex), check_finite=False)
            except (np.linalg.LinAlgError, scipy.linalg.LinAlgError) as exc:
                raise ValueError(f"f_hz = {float(f[m])!r} Hz is not allowed: the dynamic stiffness is singular "
                                 "there (a natural frequency, undamped)") from exc
            y[m] = self.outputs @ x
        return self._finish(f, y, zeta, "direct")

    def static_solve(self) -> np.ndarray:
        """The FE's static solve ``K x = f`` read at the outputs (the first four), shape (4, 3).

        Raises
        ------
        ValueError
            For a free joint (K1 = 0): K is singular.
        """
        if isinstance(self.model.joint, PinnedSpring) and self.model.joint.K1 == 0.0:
            raise ValueError("K1 = 0.0 is not allowed for a static solve: a free joint has no static equilibrium "
                             "(K1 must be > 0)")
        return self.outputs @ np.linalg.solve(self.system.stiffness_matrix, self.loads)


def _frequencies(f_hz: object) -> np.ndarray:
    f = np.atleast_1d(np.asarray(f_hz, dtype=float))
    if f.ndim != 1 or f.size == 0:
        raise ValueError(f"f_hz has shape {f.shape}: it must be a number or a non-empty 1-D array of frequencies [Hz]")
    bad = ~np.isfinite(f) | (f < 0.0)
    if bad.any():
        raise ValueError(f"f_hz = {float(f[bad][0])!r} Hz is out of range: frequencies must be finite and >= 0")
    return f


def _damping(z: object) -> float:
    if isinstance(z, bool) or not isinstance(z, numbers.Real) or not (math.isfinite(z) and 0.0 <= z <= 10.0):
        raise ValueError(f"damping_ratio = {z!r} is out of range: it must be a number in [0, 10]")
    return float(z)


def harmonic_system(params: ArmParameters, *, theta2: float, theta3: float, joint, torsion: bool = True,
                    elements_per_link: int = 32, options: FEOptions | None = None) -> FEHarmonicSystem:
    """Build, linearize and decompose the FE model for frequency responses.

    Parameters
    ----------
    params : ArmParameters
    theta2 : float
        Shoulder angle from the vertical [rad], in [0, pi].
    theta3 : float
        Relative elbow angle [rad], in [-pi, pi].
    joint : Clamped or PinnedSpring
        The FE model has the complete root kinematics (compare with ``PinnedSpring(K1, root_twist=True)``
        at theta2 != pi/2, :func:`fe_reference.compare.analytic_joint`).
    torsion : bool, optional
    elements_per_link : int, optional
        2..512 (default 32).
    options : FEOptions, optional

    Returns
    -------
    FEHarmonicSystem

    Raises
    ------
    ValueError, TypeError
        For a bad argument (from :func:`fe_reference.model.build_arm_model`).

    Examples
    --------
    >>> import math
    >>> from modal import ArmParameters, Clamped
    >>> hs = harmonic_system(ArmParameters.preset(), theta2=math.pi / 2, theta3=0.3, joint=Clamped(),
    ...                      elements_per_link=4)
    >>> hs.n_dof, hs.loads.shape
    (24, (24, 3))
    """
    if not isinstance(joint, (Clamped, PinnedSpring)):
        raise TypeError(f"joint must be Clamped() or PinnedSpring(...), got {joint!r}")
    model = build_arm_model(params, theta2=theta2, theta3=theta3, joint=joint, torsion=torsion,
                            elements_per_link=elements_per_link, options=options)
    return FEHarmonicSystem(model, horizontal_system(model))


def fe_frequency_response(params: ArmParameters, f_hz, *, theta2: float, theta3: float, joint,
                          damping_ratio: float, torsion: bool = True, elements_per_link: int = 32,
                          options: FEOptions | None = None) -> FEFrequencyResponse:
    """The FE model's damped frequency response at ``f_hz`` (modal damping on all its modes).

    Parameters
    ----------
    params : ArmParameters
    f_hz : float or array_like
        Frequencies [Hz], finite and >= 0.
    theta2, theta3 : float
        Configuration [rad].
    joint : Clamped or PinnedSpring
    damping_ratio : float
        Modal damping ratio of every FE mode, in [0, 10].
    torsion : bool, optional
    elements_per_link : int, optional
    options : FEOptions, optional

    Returns
    -------
    FEFrequencyResponse

    Raises
    ------
    ValueError, TypeError
        For a bad argument.

    Examples
    --------
    >>> import math
    >>> from modal import ArmParameters, Clamped
    >>> r = fe_frequency_response(ArmParameters.preset(), [0.5, 2.0], theta2=math.pi / 2, theta3=0.0,
    ...                           joint=Clamped(), damping_ratio=0.02, elements_per_link=4)
    >>> r.H.shape, r.output_names[0], r.input_names[1]
    ((2, 6, 3), 'tip_deflection', 'tip_force')
    """
    hs = harmonic_system(params, theta2=theta2, theta3=theta3, joint=joint, torsion=torsion,
                         elements_per_link=elements_per_link, options=options)
    return hs.response(f_hz, damping_ratio=damping_ratio)
