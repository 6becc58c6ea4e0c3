"""Forced response: exact static and harmonic solutions, modal input/output maps, the static
(mode-acceleration) correction, exact per-step modal updates and modal state transfer."""

from __future__ import annotations

import dataclasses

import numpy as np

from ._validation import check_finite, check_in_range, check_nonnegative, check_positive
from .frequency import FrequencyEquation
from .joints import Joint, PinnedSpring
from .loads import Load, coriolis_loads, forced_fields, generalized_force, rigid_rotation_field, rigid_rotation_load
from .modes import FieldSet, ModeSet
from .parameters import ArmParameters

__all__ = [
    "INPUT_NAMES",
    "OUTPUT_NAMES",
    "Gauges",
    "static_deflection",
    "harmonic_response",
    "input_loads",
    "input_matrix",
    "output_matrix",
    "static_gain",
    "step_matrices",
    "ModalModel",
    "transfer_state",
]

#: Inputs of the modal model, in column order of :func:`input_matrix`: the joint-1 torque [N m],
#: the horizontal tip force [N], the joint-1 angular acceleration [rad/s^2] (clamped: prescribed;
#: pinned: the servo reference's) and the Coriolis products ``omega1 theta2'``, ``omega1 theta3'``
#: [rad^2/s^2].
INPUT_NAMES = ("tau1", "tip_force", "alpha1", "coriolis2", "coriolis3")
#: Outputs of the modal model, in row order of :func:`output_matrix`.
OUTPUT_NAMES = ("tip_deflection", "theta1_elastic", "strain_link2", "strain_link3",
                "shear_strain_link2", "joint1_reaction_torque", "tip_deflection_elastic")
#: Largest modal damping ratio accepted.
MAX_DAMPING_RATIO = 10.0


@dataclasses.dataclass(frozen=True)
class Gauges:
    """Strain-gauge positions [m from each link's root] and distances from the neutral axis [m].

    The defaults put the gauges 0.05 m from each link's root, on the surface of a solid steel
    rod with the paper's rigidities (E = 210 GPa: r = (4 EI / (pi E))^(1/4), 3.5 mm for EI2,
    2.5 mm for EI3).

    Examples
    --------
    >>> Gauges().x2, Gauges().r3
    (0.05, 0.0025)
    """

    x2: float = 0.05
    r2: float = 0.0035
    x3: float = 0.05
    r3: float = 0.0025
    x2_shear: float = 0.05
    r2_shear: float = 0.0035

    def __post_init__(self) -> None:
        for name in ("x2", "x3", "x2_shear"):
            check_nonnegative(name, getattr(self, name))
        for name in ("r2", "r3", "r2_shear"):
            check_nonnegative(name, getattr(self, name))

    def check(self, params: ArmParameters) -> None:
        """Raise ``ValueError`` if a gauge lies beyond its link's length."""
        for name, L in (("x2", params.L2), ("x3", params.L3), ("x2_shear", params.L2)):
            check_in_range(name, getattr(self, name), 0.0, L, unit="m")


def input_loads(params: ArmParameters, *, theta2: float, theta3: float, joint: Joint) -> tuple[Load, ...]:
    """The unit load of each input, in :data:`INPUT_NAMES` order.

    ``tau1`` [per N m], ``tip_force`` [per N], ``alpha1`` (the rigid-rotation load ``-M r`` per
    rad/s^2 of joint-1 acceleration, :func:`modal.loads.rigid_rotation_load`), ``coriolis2`` and
    ``coriolis3`` (per unit ``omega1 theta2'`` and ``omega1 theta3'`` [rad^2/s^2],
    :func:`modal.loads.coriolis_loads`).

    Examples
    --------
    >>> import math
    >>> from modal import ArmParameters, Clamped
    >>> [ld.tip_force for ld in input_loads(ArmParameters.preset(), theta2=math.pi / 2, theta3=0.0,
    ...                                      joint=Clamped())][:2]
    [0.0, 1.0]
    """
    c2, c3 = coriolis_loads(params, theta2=theta2, theta3=theta3)
    return (Load(tau1=1.0), Load(tip_force=1.0),
            rigid_rotation_load(params, theta2=theta2, theta3=theta3, joint=joint), c2, c3)


def _loads_of(tau1: float, tip_force: float, alpha1: float, load: Load | None, eq: FrequencyEquation) -> Load:
    check_finite("tau1", tau1)
    check_finite("tip_force", tip_force)
    check_finite("alpha1", alpha1)
    if load is not None and not isinstance(load, Load):
        raise TypeError(f"load must be a modal.loads.Load, got {type(load).__name__}")
    total = Load(tau1=tau1, tip_force=tip_force)
    if alpha1:
        total = total + rigid_rotation_load(eq.params, theta2=eq.theta2, theta3=eq.theta3, joint=eq.joint).scaled(alpha1)
    return total if load is None else total + load


def static_deflection(params: ArmParameters, *, theta2: float, theta3: float, joint: Joint,
                      torsion: bool = True, tau1: float = 0.0, tip_force: float = 0.0, alpha1: float = 0.0,
                      load: Load | None = None) -> FieldSet:
    """Exact static deflection under a joint-1 torque, a tip force, a joint-1 acceleration or any load.

    Solves the boundary-value problem at omega = 0, where the series basis is the exact
    static beam polynomials, so no modal truncation is involved.

    Parameters
    ----------
    params : ArmParameters
    theta2, theta3 : float
        Joint angles [rad].
    joint : Clamped or PinnedSpring
        With ``PinnedSpring`` K1 must be > 0 (a free joint has no static equilibrium).
    torsion : bool, optional
    tau1 : float, optional
        Joint-1 torque [N m] (pinned-spring joint only; the clamp absorbs it).
    tip_force : float, optional
        Horizontal tip force [N].
    alpha1 : float, optional
        Constant joint-1 angular acceleration [rad/s^2] (clamped: the prescribed joint's; pinned:
        the servo reference's): the deflection relative to the rigidly turning arm under the
        inertial load ``-alpha1 M r``.
    load : modal.loads.Load, optional
        Any further load (distributed, elbow and tip loads).

    Returns
    -------
    FieldSet
        One field: evaluate ``phi``, ``psi``, ``eta``, ``theta1``, ``tip_deflection``...

    Examples
    --------
    >>> import math
    >>> from modal import ArmParameters, PinnedSpring
    >>> p = ArmParameters.preset()
    >>> d = static_deflection(p, theta2=math.pi / 2, theta3=0.0, joint=PinnedSpring(K1=100.0), tau1=1.0)
    >>> round(float(d.tip_deflection[0]), 12)   # rigid turn: tau1 (L2 + L3) / K1
    0.0104
    """
    eq = FrequencyEquation(params, theta2, theta3, joint, torsion=torsion)
    if isinstance(joint, PinnedSpring) and joint.K1 == 0.0:
        raise ValueError("K1 = 0.0 is not allowed for a static deflection: a free joint has no static "
                         "equilibrium under load (K1 must be > 0)")
    return forced_fields(eq, 0.0, [_loads_of(tau1, tip_force, alpha1, load, eq)])


def harmonic_response(params: ArmParameters, *, theta2: float, theta3: float, joint: Joint, omega: float,
                      torsion: bool = True, tau1: float = 0.0, tip_force: float = 0.0, alpha1: float = 0.0,
                      load: Load | None = None) -> FieldSet:
    """Exact steady harmonic response (amplitudes) to ``tau1 e^{i omega t}``, ``F e^{i omega t}``, ...

    Parameters
    ----------
    omega : float
        Circular forcing frequency [rad/s], > 0 and not a natural frequency.
    tau1, tip_force, alpha1, load
        Amplitudes of the loads, as in :func:`static_deflection`.

    Returns
    -------
    FieldSet
        One field of amplitudes (undamped, real).

    Examples
    --------
    >>> import math
    >>> from modal import ArmParameters, Clamped
    >>> r = harmonic_response(ArmParameters.preset(), theta2=math.pi / 2, theta3=0.0, joint=Clamped(),
    ...                       omega=1.0, tip_force=1.0)
    >>> bool(r.tip_deflection[0] > 0)
    True
    """
    check_positive("omega", omega)
    eq = FrequencyEquation(params, theta2, theta3, joint, torsion=torsion)
    return forced_fields(eq, omega, [_loads_of(tau1, tip_force, alpha1, load, eq)])


def input_matrix(modes: ModeSet) -> np.ndarray:
    """Modal forces per unit input, columns in :data:`INPUT_NAMES` order.

    Column 0 ``tau1`` (``phi_j'(0)/sin(theta2)``), column 1 tip force (``psi_j(L3)``), then the
    virtual work of the rigid-rotation load (``-<mode_j, r>``, Eq. (37)) and of the two Coriolis
    loads on each mode.

    Returns
    -------
    numpy.ndarray, shape (n_modes, 5)
    """
    loads = input_loads(modes.params, theta2=modes.theta2, theta3=modes.theta3, joint=modes.joint)
    return np.stack([modes.tau1_participation, modes.tip_force_participation]
                    + [generalized_force(modes, ld) for ld in loads[2:]], axis=1)


def output_matrix(fields: FieldSet, gauges: Gauges | None = None) -> np.ndarray:
    """Outputs per unit field coordinate, rows in :data:`OUTPUT_NAMES` order.

    ``tip_deflection`` [m], ``theta1_elastic`` [rad], ``strain_link2``, ``strain_link3``
    (bending surface strain ``-r y''``), ``shear_strain_link2`` (``r T2'``) and
    ``joint1_reaction_torque`` [N m] (:attr:`FieldSet.joint_torque`), and
    ``tip_deflection_elastic`` [m]: the tip deflection relative to the rigid arm at the actual
    joint angle, ``y3(L3) - theta1 r_tip`` (:func:`modal.loads.rigid_rotation_field`).

    Returns
    -------
    numpy.ndarray, shape (7, len(fields))
    """
    g = Gauges() if gauges is None else gauges
    g.check(fields.params)
    r = rigid_rotation_field(fields.params, theta2=fields.theta2, theta3=fields.theta3, joint=fields.joint)
    return np.stack([
        fields.tip_deflection,
        fields.theta1,
        fields.bending_strain(2, g.x2, g.r2),
        fields.bending_strain(3, g.x3, g.r3),
        fields.shear_strain(g.x2_shear, g.r2_shear),
        fields.joint_torque,
        fields.tip_deflection - r.tip * fields.theta1,
    ])


def static_gain(modes: ModeSet, gauges: Gauges | None = None) -> np.ndarray:
    """Exact static outputs per unit input (no truncation), shape (7, 5).

    For a gravity mode set (``solve_modes(..., gravity=g)``) the static solution of the preloaded
    (and coupled, sagged) energy: :func:`modal.gravity_statics.gravity_static_gain`.

    Raises
    ------
    ValueError
        For a free joint (K1 = 0), which has no static equilibrium.
    """
    eq = modes.equation
    if isinstance(modes.joint, PinnedSpring) and modes.joint.K1 == 0.0:
        raise ValueError("K1 = 0.0 is not allowed for a static gain: a free joint has no static equilibrium "
                         "under load (K1 must be > 0)")
    if modes.static_gain_override is not None:  # gravity's mode sets: the exact spectral Ritz statics
        return modes.static_gain_override(modes, gauges)
    loads = input_loads(modes.params, theta2=modes.theta2, theta3=modes.theta3, joint=modes.joint)
    return output_matrix(forced_fields(eq, 0.0, loads), gauges)


def step_matrices(omega: np.ndarray, damping_ratio: float | np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact discretization of ``q'' + 2 zeta w q' + w^2 q = Q`` over ``dt`` with Q held constant.

    Parameters
    ----------
    omega : array_like, shape (n,)
        Circular frequencies [rad/s], >= 0 (0: rigid mode).
    damping_ratio : float or array_like
        Modal damping ratios zeta >= 0 (under-, critically and over-damped all exact).
    dt : float
        Step [s], > 0.

    Returns
    -------
    Phi : numpy.ndarray, shape (n, 2, 2)
        State transition of ``[q, q']``.
    Gamma : numpy.ndarray, shape (n, 2)
        Response of ``[q, q']`` to a unit modal force held over the step.

    Examples
    --------
    >>> Phi, Gam = step_matrices(np.array([0.0, 2.0]), 0.0, 0.1)
    >>> (Phi[0] + 0.0).tolist(), Gam[0].tolist()
    ([[1.0, 0.1], [0.0, 1.0]], [0.005000000000000001, 0.1])
    """
    check_positive("dt", dt)
    w = np.asarray(omega, dtype=float)
    z = np.broadcast_to(np.asarray(damping_ratio, dtype=float), w.shape)
    sig = z * w
    # es = e^(-sig dt) sin(wd dt)/wd and ec = e^(-sig dt) cos(wd dt), with wd = w sqrt(1 - z^2):
    # oscillatory below critical damping; above it, wd = i a and the hyperbolic functions are
    # formed from the two decaying exponentials so that nothing overflows for large a dt
    under = z < 1.0
    wd = w * np.sqrt(np.abs(1.0 - z**2))
    e = np.exp(-sig * dt)
    es = np.empty_like(w)
    ec = np.empty_like(w)
    es[under] = e[under] * dt * np.sinc(wd[under] * dt / np.pi)  # -> dt as wd -> 0
    ec[under] = e[under] * np.cos(wd[under] * dt)
    over = ~under
    if over.any():
        a, s = wd[over], sig[over]
        slow, fast = np.exp((a - s) * dt), np.exp(-(a + s) * dt)
        with np.errstate(divide="ignore", invalid="ignore"):
            shx = np.where(a * dt > 1e-8, (slow - fast) / (2.0 * a), e[over] * dt)
        es[over] = shx
        ec[over] = 0.5 * (slow + fast)
    Phi = np.empty(w.shape + (2, 2))
    Phi[:, 0, 0] = ec + sig * es
    Phi[:, 0, 1] = es
    Phi[:, 1, 0] = -(w**2) * es
    Phi[:, 1, 1] = ec - sig * es
    Gam = np.empty(w.shape + (2,))
    rigid = w == 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        Gam[:, 0] = np.where(rigid, 0.5 * dt**2, (1.0 - Phi[:, 0, 0]) / w**2)
    Gam[:, 1] = np.where(rigid, dt, es)
    return Phi, Gam


class ModalModel:
    """The modal state-space model of one configuration, with an optional static correction.

    ``q_j'' + 2 zeta w_j q_j' + w_j^2 q_j = B u``, outputs ``y = C q + D u`` with
    ``D = G - C diag(1/w^2) B`` (G: the exact static gain) when ``static_correction``, so
    that the quasi-static part of every output is exact however few modes are kept.

    Inputs ``u`` are :data:`INPUT_NAMES`: ``tau1``, ``tip_force``, ``alpha1`` (joint-1 angular
    acceleration: the clamped joint's prescribed one, or the pinned joint's servo reference's),
    ``coriolis2 = omega1 theta2'`` and ``coriolis3 = omega1 theta3'``. With ``alpha1`` the
    coordinates are relative to the arm turning rigidly with the prescribed (reference) angle, so
    modal damping acts on the motion relative to the rigidly moving arm; ``tip_deflection`` is
    measured from that rigid arm, ``tip_deflection_elastic`` from the rigid arm at the actual
    joint angle. Shorter input vectors are padded with zeros (``[tau1, tip_force]`` still works).

    Parameters
    ----------
    modes : ModeSet
    damping_ratio : float, optional
        Modal damping ratio of every mode, 0..10.
    gauges : Gauges, optional
    static_correction : bool, optional
        Default True; not available with a free joint (K1 = 0), where D is zero.

    Examples
    --------
    >>> import math
    >>> from modal import ArmParameters, PinnedSpring, solve_modes
    >>> m = solve_modes(ArmParameters.preset(), theta2=math.pi / 2, theta3=0.0, joint=PinnedSpring(K1=100.0))
    >>> model = ModalModel(m)
    >>> y = model.static_outputs(np.array([1.0, 0.0]))
    >>> round(float(y[0]), 12)   # tip deflection under 1 N m: (L2 + L3) / K1
    0.0104
    """

    def __init__(self, modes: ModeSet, *, damping_ratio: float = 0.0, gauges: Gauges | None = None,
                 static_correction: bool = True):
        check_in_range("damping_ratio", damping_ratio, 0.0, MAX_DAMPING_RATIO)
        self.modes = modes
        self.damping_ratio = float(damping_ratio)
        self.gauges = Gauges() if gauges is None else gauges
        self.omega = modes.omega
        self.B = input_matrix(modes)
        self.C = output_matrix(modes, self.gauges)
        rigid = np.any(self.omega == 0.0)
        self.static_correction = bool(static_correction) and not rigid
        if self.static_correction:
            self.G = static_gain(modes, self.gauges)
            self.D = self.G - self.C @ (self.B / self.omega[:, None] ** 2)
        else:
            self.G = None
            self.D = np.zeros((len(OUTPUT_NAMES), len(INPUT_NAMES)))
        self.rigid_field = rigid_rotation_field(modes.params, theta2=modes.theta2, theta3=modes.theta3,
                                                joint=modes.joint)

    def _inputs(self, u, *, rows: int | None = None) -> np.ndarray:
        """``u`` as an array with len(INPUT_NAMES) columns (missing trailing inputs zero), checked."""
        a = np.asarray(u, dtype=float)
        k = len(INPUT_NAMES)
        want = "(%d,)" % k if rows is None else "(%d, %d)" % (rows, k)
        if (rows is None and a.ndim != 1) or (rows is not None and (a.ndim != 2 or a.shape[0] != rows)) \
                or a.shape[-1] < 1 or a.shape[-1] > k:
            raise ValueError(f"u has shape {a.shape}: it must have shape {want} (inputs {', '.join(INPUT_NAMES)}; "
                             "trailing inputs may be left out)")
        if not np.all(np.isfinite(a)):
            raise ValueError("u contains NaN or inf: every input must be finite")
        if a.shape[-1] < k:
            pad = np.zeros(a.shape[:-1] + (k - a.shape[-1],))
            a = np.concatenate([a, pad], axis=-1)
        return a

    def outputs(self, q: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Outputs for modal coordinates ``q`` (n,) and inputs ``u`` (up to 5, :data:`INPUT_NAMES`)."""
        return self.C @ q + self.D @ self._inputs(u)

    def static_outputs(self, u: np.ndarray) -> np.ndarray:
        """Outputs at static equilibrium under constant inputs ``u`` (2,).

        Raises
        ------
        ValueError
            With a rigid mode (free joint, K1 = 0): there is no static equilibrium.
        """
        if np.any(self.omega == 0.0):
            raise ValueError("K1 = 0.0 is not allowed for static outputs: a free joint has no static equilibrium "
                             "under load (K1 must be > 0)")
        u = self._inputs(u)
        q = (self.B @ u) / self.omega**2
        return self.outputs(q, u)

    def state_space(self):
        """Deprecated: :func:`modal.linear.state_space` ``(model)``, the function, is the API (as in python-control).

        Returns
        -------
        modal.linear.StateSpace
            A, B, C, D with named states, inputs and outputs (the static correction as feed-through,
            tip velocity and acceleration added), and exports to python-control, scipy.signal,
            ``.mat`` and ``.npz``.

        Examples
        --------
        >>> import math
        >>> from modal import ArmParameters, Clamped, solve_modes
        >>> m = solve_modes(ArmParameters.preset(), theta2=math.pi / 2, theta3=0.0, joint=Clamped(), n_modes=2)
        >>> import warnings
        >>> with warnings.catch_warnings():
        ...     warnings.simplefilter("ignore", DeprecationWarning)
        ...     ModalModel(m).state_space().output_names[-2:]
        ('tip_velocity', 'tip_acceleration')
        """
        import warnings

        warnings.warn("ModalModel.state_space() is deprecated: call modal.linear.state_space(model)",
                      DeprecationWarning, stacklevel=2)
        from .linear import state_space

        return state_space(self)

    def energy(self, q: np.ndarray, qdot: np.ndarray) -> float:
        """Mechanical energy ``sum (qdot^2 + w^2 q^2) / 2`` [J] (mass-normalized modes)."""
        return 0.5 * float(np.sum(qdot**2 + self.omega**2 * q**2))

    def simulate(self, t: np.ndarray, u: np.ndarray, *, q0: np.ndarray | None = None,
                 qdot0: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Response to inputs held constant over each interval of a uniform time grid.

        Parameters
        ----------
        t : array_like, shape (N,)
            Uniform times [s], N >= 2.
        u : array_like, shape (N, k)
            Inputs in :data:`INPUT_NAMES` order (k <= 5; missing trailing inputs are zero);
            ``u[k]`` acts over ``[t[k], t[k+1]]``.

        Returns
        -------
        y : numpy.ndarray, shape (N, 7)
            Outputs at ``t`` (the feedthrough uses ``u[k]`` at ``t[k]``).
        q : numpy.ndarray, shape (N, n_modes)

        Raises
        ------
        ValueError
            If ``t`` is not a uniform increasing grid of at least two finite times, or ``u`` has
            the wrong shape or non-finite entries.
        """
        t = np.asarray(t, dtype=float)
        if t.ndim != 1 or t.size < 2 or not np.all(np.isfinite(t)):
            raise ValueError(f"t has shape {t.shape}: it must be a 1-D grid of at least two finite times")
        dt = float(t[1] - t[0])
        if not dt > 0.0 or not np.allclose(np.diff(t), dt, rtol=1e-9, atol=0.0):
            raise ValueError("t must be a uniform, increasing grid")
        u = self._inputs(u, rows=t.size)
        Phi, Gam = step_matrices(self.omega, self.damping_ratio, dt)
        n = self.omega.size
        x = np.zeros((2, n))
        if q0 is not None:
            x[0] = q0
        if qdot0 is not None:
            x[1] = qdot0
        qs = np.empty((t.size, n))
        Q = u @ self.B.T  # (N, n)
        for k in range(t.size):
            qs[k] = x[0]
            x = np.einsum("nij,jn->in", Phi, x) + Gam.T * Q[k]
        return qs @ self.C.T + u @ self.D.T, qs


def transfer_state(old: ModeSet, new: ModeSet, q: np.ndarray, qdot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Carry a modal state to another configuration's modes, keeping the fields continuous.

    The displacement and velocity fields ``sum q_i old_i`` are projected on the new modes with
    the new configuration's Eq. (37) inner product: ``q_new = <new_j, old_i> q_i``.

    Returns
    -------
    q_new, qdot_new : numpy.ndarray, shape (new.n_modes,)

    Examples
    --------
    >>> import math
    >>> from modal import ArmParameters, Clamped, solve_modes
    >>> m = solve_modes(ArmParameters.preset(), theta2=math.pi / 2, theta3=0.3, joint=Clamped())
    >>> q, v = transfer_state(m, m, np.array([1.0, 0, 0, 0]), np.zeros(4))
    >>> (np.round(q, 12) + 0.0).tolist()
    [1.0, 0.0, 0.0, 0.0]
    """
    P = new.inner_product(old)
    return P @ np.asarray(q, dtype=float), P @ np.asarray(qdot, dtype=float)
