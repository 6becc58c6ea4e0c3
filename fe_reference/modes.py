"""The linearized horizontal (out-of-plane) eigen-solve of the exudyn arm model: ``solve_fe_modes``."""

from __future__ import annotations

import math
import numbers

import numpy as np
import scipy.linalg

from modal import ArmParameters

from .model import ArmFEModel, FEOptions, build_arm_model

__all__ = ["FEModes", "HorizontalSystem", "solve_fe_modes", "horizontal_system", "MAX_FE_MODES"]

#: Largest ``n_modes`` accepted by :func:`solve_fe_modes`.
MAX_FE_MODES = 60
# tolerances of the self-checks (relative to the matrices' scale)
_DECOUPLING_TOL = 1e-10
_RESIDUAL_TOL = 1e-12
_CONSTRAINT_RANK_TOL = 1e-10


class HorizontalSystem:
    """The out-of-plane subsystem of a linearized exudyn model, on the constraints' null space.

    Attributes
    ----------
    M, K : numpy.ndarray
        Full linearized ODE2 mass and stiffness matrices of the model (all coordinates).
    C : numpy.ndarray, shape (n_coordinates, n_constraints)
        Constraint Jacobian (transposed, as exudyn returns it).
    oop : numpy.ndarray of int
        Global indices of the out-of-plane coordinates (uZ, rotX, rotY of every node).
    null_space : numpy.ndarray, shape (len(oop), n_free)
        Orthonormal basis of the out-of-plane coordinates that satisfy the linearized constraints.
    mass_matrix, stiffness_matrix : numpy.ndarray, shape (n_free, n_free)
        ``N^T M_oo N`` and ``N^T K_oo N`` (symmetric).
    """

    def __init__(self, M, K, C, oop, null_space, mass_matrix, stiffness_matrix):
        self.M, self.K, self.C, self.oop = M, K, C, oop
        self.null_space = null_space
        self.mass_matrix = mass_matrix
        self.stiffness_matrix = stiffness_matrix

    def expand(self, reduced: np.ndarray) -> np.ndarray:
        """Full ODE2 coordinate vectors (rows) from reduced ones (rows), in-plane parts zero.

        Parameters
        ----------
        reduced : array_like, shape (n, n_free) or (n_free,)

        Returns
        -------
        numpy.ndarray, shape (n, n_coordinates)
        """
        reduced = np.atleast_2d(reduced)
        full = np.zeros((reduced.shape[0], self.M.shape[0]))
        full[:, self.oop] = reduced @ self.null_space.T
        return full


def horizontal_system(model: ArmFEModel) -> HorizontalSystem:
    """Linearize an assembled model and restrict it to the out-of-plane coordinates and constraints.

    Checks that the out-of-plane coordinates decouple from the in-plane ones (in M, K and in
    the constraints) before dropping the latter.

    Parameters
    ----------
    model : ArmFEModel

    Returns
    -------
    HorizontalSystem

    Raises
    ------
    RuntimeError
        If the decoupling does not hold (it does for any configuration of this arm).

    Examples
    --------
    >>> import math
    >>> from modal import ArmParameters, Clamped
    >>> from fe_reference.model import build_arm_model
    >>> m = build_arm_model(ArmParameters.preset(), theta2=math.pi / 2, theta3=0.3, joint=Clamped(),
    ...                     elements_per_link=4)
    >>> hs = horizontal_system(m)
    >>> hs.mass_matrix.shape    # 10 nodes x 3, minus 3 (clamp) and 3 (elbow tie)
    (24, 24)
    """
    M, K, _D, C = model.mbs.ComputeLinearizedSystem(returnConstraintJacobian=True)[:4]
    M, K, C = np.asarray(M, dtype=float), np.asarray(K, dtype=float), np.asarray(C, dtype=float)
    oop = model.out_of_plane_indices
    ip = np.setdiff1d(np.arange(M.shape[0]), oop)
    for name, A in (("mass", M), ("stiffness", K)):
        scale = np.abs(A).max()
        if np.abs(A[np.ix_(oop, ip)]).max(initial=0.0) > _DECOUPLING_TOL * scale:
            raise RuntimeError(f"the {name} matrix couples out-of-plane and in-plane coordinates")
    Coo = C[oop]  # (n_oop, n_constraints)
    cols = np.abs(Coo).max(axis=0) > 0.0
    cscale = np.abs(C).max(initial=1.0)
    if cols.any() and np.abs(C[np.ix_(ip, np.flatnonzero(cols))]).max(initial=0.0) > _DECOUPLING_TOL * cscale:
        raise RuntimeError("a constraint couples out-of-plane and in-plane coordinates")
    A = Coo[:, cols].T  # constraint rows on the out-of-plane coordinates
    if A.size:
        _, s, vh = np.linalg.svd(A)
        rank = int(np.sum(s > _CONSTRAINT_RANK_TOL * s.max()))
        N = vh[rank:].T
    else:
        N = np.eye(oop.size)
    Koo, Moo = K[np.ix_(oop, oop)], M[np.ix_(oop, oop)]
    Kr = N.T @ Koo @ N
    Mr = N.T @ Moo @ N
    return HorizontalSystem(M, K, C, oop, N, 0.5 * (Mr + Mr.T), 0.5 * (Kr + Kr.T))


class FEModes:
    """The lowest horizontal modes of the exudyn arm model, mass-normalized (FE mass matrix).

    Returned by :func:`solve_fe_modes`. Mode-shape arrays have one row per mode, sampled at
    the FE nodes :attr:`x2` and :attr:`x3` [m from each link's root], with the paper's signs
    (:mod:`modal.geometry`): a positive tip deflection for each mode when it has one.

    Attributes
    ----------
    frequencies_hz, omega : numpy.ndarray, shape (n_modes,)
        Natural frequencies [Hz] and [rad/s], ascending.
    y2, slope2, T2 : numpy.ndarray, shape (n_modes, len(x2))
        Link-2 horizontal deflection [m], bending slope y2' [rad], twist [rad].
    y3, slope3, T3 : numpy.ndarray, shape (n_modes, len(x3))
        Link-3 deflection, slope y3', twist (link 3's twist is not in the analytic model).
    theta1 : numpy.ndarray, shape (n_modes,)
        Joint-1 angle [rad]; zeros when clamped.
    coordinates : numpy.ndarray, shape (n_modes, n_coordinates)
        The modes as full exudyn ODE2 coordinate vectors (in-plane parts zero).
    reduced : numpy.ndarray, shape (n_modes, n_free)
        The modes in the null-space coordinates of :attr:`system`.
    system : HorizontalSystem
        Mass and stiffness matrices (full and reduced).
    model : ArmFEModel
    in_plane_fraction : numpy.ndarray, shape (n_modes,)
        Self-check: share of each mode's coordinates that is in-plane (0 by construction).
    residual : numpy.ndarray, shape (n_modes,)
        Self-check: ``|K x - w^2 M x| / |K x|`` over all coordinates, and ``|C^T x|``.
    """

    def __init__(self, model: ArmFEModel, system: HorizontalSystem, omega: np.ndarray, reduced: np.ndarray):
        self.model = model
        self.system = system
        self.omega = omega
        self.reduced = reduced
        self.coordinates = system.expand(reduced)
        f = model.fields(self.coordinates)
        self.y2, self.slope2, self.T2 = f["y2"], f["slope2"], f["T2"]
        self.y3, self.slope3, self.T3 = f["y3"], f["slope3"], f["T3"]
        self.theta1 = f["theta1"]

    @property
    def frequencies_hz(self) -> np.ndarray:
        """Natural frequencies [Hz], ascending."""
        return self.omega / (2.0 * math.pi)

    @property
    def n_modes(self) -> int:
        """Number of modes."""
        return self.omega.size

    @property
    def x2(self) -> np.ndarray:
        """Link-2 node positions [m]."""
        return self.model.x2

    @property
    def x3(self) -> np.ndarray:
        """Link-3 node positions [m]."""
        return self.model.x3

    @property
    def params(self) -> ArmParameters:
        """The arm's parameters."""
        return self.model.params

    @property
    def tip_deflection(self) -> np.ndarray:
        """Horizontal tip deflection y3(L3) of each mode [m per unit modal coordinate]."""
        return self.y3[:, -1].copy()

    @property
    def mass_matrix(self) -> np.ndarray:
        """Reduced (null-space) FE mass matrix of the horizontal subsystem."""
        return self.system.mass_matrix

    @property
    def stiffness_matrix(self) -> np.ndarray:
        """Reduced (null-space) FE stiffness matrix of the horizontal subsystem."""
        return self.system.stiffness_matrix

    @property
    def modal_mass(self) -> np.ndarray:
        """``X^T M X`` of the returned modes (identity to round-off)."""
        return self.reduced @ self.system.mass_matrix @ self.reduced.T

    @property
    def modal_stiffness(self) -> np.ndarray:
        """``X^T K X`` of the returned modes (``diag(omega**2)`` to round-off)."""
        return self.reduced @ self.system.stiffness_matrix @ self.reduced.T

    def check_out_of_plane(self) -> None:
        """Self-check that every mode is a purely out-of-plane mode of the *whole* model.

        Each mode, expanded to all coordinates, must have no in-plane part, satisfy the
        full eigen-equation ``K x = w^2 M x`` in every row (the in-plane rows included) and
        the linearized constraints ``C^T x = 0`` (with a Lagrange-multiplier term for the
        constrained rows).

        Raises
        ------
        RuntimeError
            Naming the mode that fails.

        Examples
        --------
        >>> import math
        >>> from modal import ArmParameters, Clamped
        >>> fe = solve_fe_modes(ArmParameters.preset(), theta2=math.pi / 2, theta3=0.3, joint=Clamped(),
        ...                     n_modes=2, elements_per_link=4)
        >>> fe.check_out_of_plane()   # passes silently (solve_fe_modes already ran it)
        """
        s = self.system
        k_norm, m_norm = np.linalg.norm(s.K), np.linalg.norm(s.M)  # Frobenius: cheap bounds of the 2-norms
        for j in range(self.n_modes):
            x = self.coordinates[j]
            ip = np.setdiff1d(np.arange(x.size), s.oop)
            if np.abs(x[ip]).max(initial=0.0) > 0.0:
                raise RuntimeError(f"mode {j + 1} has in-plane coordinates")
            r = s.K @ x - self.omega[j] ** 2 * (s.M @ x)
            # remove the constraint forces: project the residual on the constraints' complement
            if s.C.size:
                lam, *_ = np.linalg.lstsq(s.C, r, rcond=None)
                r = r - s.C @ lam
            # backward-error form: the stiffness penalties make |K x| << |K| |x| for a mode
            scale = (k_norm + self.omega[j] ** 2 * m_norm) * np.linalg.norm(x)
            if np.linalg.norm(r) > _RESIDUAL_TOL * scale:
                raise RuntimeError(f"mode {j + 1} is not an eigenvector of the full model (backward error "
                                   f"{np.linalg.norm(r) / scale:.2e})")
            if np.abs(r[ip]).max(initial=0.0) > _RESIDUAL_TOL * scale:
                raise RuntimeError(f"mode {j + 1} excites the in-plane coordinates")
            if s.C.size and np.abs(s.C.T @ x).max() > 1e-9 * max(np.abs(x).max(), 1e-300):
                raise RuntimeError(f"mode {j + 1} violates the constraints")


def _eigen(system: HorizontalSystem, n_modes: int) -> tuple[np.ndarray, np.ndarray]:
    """Lowest ``n_modes`` eigenpairs of ``K x = w^2 M x`` (M may be singular: massless DOFs).

    Solved as ``M x = mu (K + sigma M) x`` with ``mu = 1 / (w^2 + sigma)``: B = K + sigma M is
    positive definite for any arm (a free joint's rigid mode too), the massless coordinates
    get mu = 0, and the largest mu are the wanted modes, with errors relative to mu_max.
    """
    Mr, Kr = system.mass_matrix, system.stiffness_matrix
    n = Mr.shape[0]
    if n_modes > n:
        raise ValueError(f"n_modes = {n_modes!r} is out of range: this mesh has {n} horizontal degrees of freedom")
    sigma = 1.0  # [rad^2/s^2]
    mu, X = scipy.linalg.eigh(Mr, Kr + sigma * Mr, subset_by_index=[n - n_modes, n - 1], driver="gvx")
    order = np.argsort(mu)[::-1]
    mu, X = mu[order], X[:, order]
    lam = 1.0 / mu - sigma
    lam = np.where(np.abs(lam) < 1e-9 * sigma, 0.0, lam)
    omega = np.sqrt(np.clip(lam, 0.0, None))
    X = X.T
    X = X / np.sqrt(np.einsum("ij,jk,ik->i", X, Mr, X))[:, None]
    return omega, X


def solve_fe_modes(
    params: ArmParameters,
    *,
    theta2: float,
    theta3: float,
    joint,
    n_modes: int,
    torsion: bool = True,
    elements_per_link: int = 32,
    options: FEOptions | None = None,
) -> FEModes:
    """The ``n_modes`` lowest horizontal modes of the exudyn finite-element model of the arm.

    Builds the 3-D model (:func:`fe_reference.model.build_arm_model`), linearizes it with
    exudyn about the undeformed configuration, keeps the out-of-plane coordinates on the null
    space of the constraint Jacobian, solves the dense symmetric eigenproblem and self-checks
    that every mode is an out-of-plane mode of the whole model.

    Parameters
    ----------
    params : ArmParameters
        The arm (the same object the analytic model takes).
    theta2 : float
        Shoulder angle from the vertical [rad], in [0, pi].
    theta3 : float
        Relative elbow angle [rad], in [-pi, pi].
    joint : Clamped or PinnedSpring
        Joint-1 model. The FE model always has the complete root kinematics (compare with
        ``PinnedSpring(K1, root_twist=True)`` at theta2 != pi/2).
    n_modes : int
        Number of modes, 1..60.
    torsion : bool, optional
        ``False``: link-2 torsion stiffened by ``options.torsion_off_factor`` (the paper's
        Table 3 model).
    elements_per_link : int, optional
        Beam elements on each link (default 32), 2..512.
    options : FEOptions, optional
        Section and body data the analytic model does not have.

    Returns
    -------
    FEModes
        Frequencies ascending; mode shapes at the nodes; mass and stiffness matrices.

    Raises
    ------
    ValueError, TypeError
        For a bad argument, naming it, its value and the accepted range.
    RuntimeError
        If a self-check fails.

    Examples
    --------
    >>> import math
    >>> from modal import ArmParameters, Clamped
    >>> fe = solve_fe_modes(ArmParameters.preset(), theta2=math.pi / 2, theta3=0.0, joint=Clamped(),
    ...                     n_modes=3, elements_per_link=8)
    >>> fe.frequencies_hz.shape, bool(np.all(np.diff(fe.frequencies_hz) > 0))
    ((3,), True)
    """
    if isinstance(n_modes, bool) or not isinstance(n_modes, numbers.Integral):
        raise TypeError(f"n_modes must be an integer, got {n_modes!r} ({type(n_modes).__name__})")
    if not 1 <= n_modes <= MAX_FE_MODES:
        raise ValueError(f"n_modes = {n_modes!r} is out of range: it must be an integer in [1, {MAX_FE_MODES}]")
    model = build_arm_model(params, theta2=theta2, theta3=theta3, joint=joint, torsion=torsion,
                            elements_per_link=elements_per_link, options=options)
    system = horizontal_system(model)
    omega, X = _eigen(system, int(n_modes))
    modes = FEModes(model, system, omega, X)
    _fix_signs(modes)
    modes.check_out_of_plane()
    return modes


def _fix_signs(modes: FEModes) -> None:
    """Same deterministic sign rule as :mod:`modal`: tip deflection > 0, else elbow twist, ..."""
    ref = np.stack([modes.y3[:, -1], modes.T2[:, -1], modes.y2[:, -1], modes.theta1])
    scale = np.abs(ref).max(axis=0, initial=0.0)
    sign = np.ones(modes.n_modes)
    for j in range(modes.n_modes):
        for r in range(ref.shape[0]):
            if abs(ref[r, j]) > 1e-6 * max(scale[j], 1e-300):
                sign[j] = math.copysign(1.0, ref[r, j])
                break
    modes.reduced = modes.reduced * sign[:, None]
    modes.coordinates = modes.coordinates * sign[:, None]
    for name in ("y2", "slope2", "T2", "y3", "slope3", "T3"):
        setattr(modes, name, getattr(modes, name) * sign[:, None])
    modes.theta1 = modes.theta1 * sign
