"""Compares the FE modes with the analytic ``modal`` modes: frequencies, MAC, orthogonality, mesh convergence."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from modal import ArmParameters, Clamped, PinnedSpring, solve_modes
from modal.modes import ModeSet

from .modes import FEModes, solve_fe_modes
from .model import FEOptions

__all__ = [
    "Case",
    "CaseResult",
    "BOUNDS",
    "standard_cases",
    "analytic_joint",
    "frequency_errors",
    "analytic_at_nodes",
    "mac_matrix",
    "orthogonality_matrix",
    "richardson",
    "observed_order",
    "compare_case",
]

#: The acceptance bounds (never loosened): relative frequency error at 32 elements
#: per link, after Richardson extrapolation, MAC diagonal / off-diagonal, normalized
#: orthogonality off-diagonal of the FE modes in Eq. (37)'s inner product.
BOUNDS = {"freq32": 2e-4, "richardson": 5e-5, "mac_diag": 0.999, "mac_off": 0.01, "orth_off": 1e-3}

_GAUSS4 = np.polynomial.legendre.leggauss(4)


@dataclasses.dataclass(frozen=True)
class Case:
    """One configuration of the comparison set.

    Parameters
    ----------
    theta2, theta3 : float
        Joint angles [rad].
    joint : Clamped or PinnedSpring
        The joint as the FE model sees it (see :func:`analytic_joint` for the analytic side).
    torsion : bool, optional
    preset : str, optional
        Name of the :meth:`ArmParameters.preset`.

    Examples
    --------
    >>> Case(math.pi / 2, 0.0, Clamped()).label
    'paper clamped th2=90 th3=0'
    """

    theta2: float
    theta3: float
    joint: object
    torsion: bool = True
    preset: str = "paper"

    @property
    def label(self) -> str:
        """Short human-readable description (angles in degrees)."""
        j = self.joint.name if isinstance(self.joint, Clamped) else f"pinned K1={self.joint.K1:g}"
        t = "" if self.torsion else " no-torsion"
        return (f"{self.preset} {j} th2={math.degrees(self.theta2):.0f} "
                f"th3={math.degrees(self.theta3):.0f}{t}")

    @property
    def params(self) -> ArmParameters:
        """The case's parameters."""
        return ArmParameters.preset(self.preset)


def standard_cases(*, quick: bool = False, presets: tuple[str, ...] | None = None) -> tuple[Case, ...]:
    """The acceptance configurations (``quick``: a representative subset).

    Full set, per preset: clamped, theta2 = 90 deg, theta3 = 0, 15, ..., 90 deg;
    pinned-spring K1 = 50, 100, 300 N m/rad at theta2 = 90, theta3 = 0, 30, 60, 90;
    pinned-spring K1 = 100 with the complete root kinematics at theta2 = 30 and 60,
    theta3 = -45, 0, 45, 90; clamped without torsion at theta3 = 0 and 90.

    Parameters
    ----------
    quick : bool, optional
        A subset that touches every family (clamped, pinned, complete root kinematics at
        both signs of theta3, torsion off), first preset only.
    presets : tuple of str, optional
        Default: every :meth:`ArmParameters.preset_names`.

    Returns
    -------
    tuple of Case

    Examples
    --------
    >>> len(standard_cases(presets=("paper",))), len(standard_cases(quick=True))
    (29, 7)
    """
    names = ArmParameters.preset_names() if presets is None else tuple(presets)
    for n in names:
        if n not in ArmParameters.preset_names():
            raise ValueError(f"presets = {presets!r} is not allowed: each must be one of "
                             f"{ArmParameters.preset_names()}")
    r = math.radians
    out: list[Case] = []
    if quick:
        n = names[0]
        return (
            Case(r(90), r(0), Clamped(), preset=n),
            Case(r(90), r(60), Clamped(), preset=n),
            Case(r(90), r(30), PinnedSpring(50.0), preset=n),
            Case(r(90), r(90), PinnedSpring(300.0), preset=n),
            Case(r(30), r(45), PinnedSpring(100.0, root_twist=True), preset=n),
            Case(r(60), r(-45), PinnedSpring(100.0, root_twist=True), preset=n),
            Case(r(90), r(90), Clamped(), torsion=False, preset=n),
        )
    for n in names:
        out += [Case(r(90), r(t3), Clamped(), preset=n) for t3 in range(0, 91, 15)]
        out += [Case(r(90), r(t3), PinnedSpring(K1), preset=n) for K1 in (50.0, 100.0, 300.0) for t3 in (0, 30, 60, 90)]
        out += [Case(r(t2), r(t3), PinnedSpring(100.0, root_twist=True), preset=n)
                for t2 in (30, 60) for t3 in (-45, 0, 45, 90)]
        out += [Case(r(90), r(t3), Clamped(), torsion=False, preset=n) for t3 in (0, 90)]
    return tuple(out)


def analytic_joint(joint, theta2: float, torsion: bool):
    """The analytic joint model matching the FE model's (which has the complete root kinematics).

    ``PinnedSpring`` becomes ``root_twist=True`` whenever theta2 != 90 deg (at 90 deg the two
    are the same model); ``Clamped`` is unchanged.

    Raises
    ------
    ValueError
        For a pinned joint at theta2 != 90 deg without torsion: the analytic model has no
        complete root kinematics without link-2 torsion.

    Examples
    --------
    >>> analytic_joint(PinnedSpring(100.0), math.radians(60), True)
    PinnedSpring(K1=100.0, root_twist=True)
    """
    if isinstance(joint, PinnedSpring) and abs(math.cos(theta2)) > 1e-12:
        if not torsion:
            raise ValueError(f"theta2 = {theta2!r} rad is not allowed with a pinned joint and torsion=False: the FE "
                             "model twists link 2 at the root there, which the torsion-free analytic model cannot")
        return PinnedSpring(joint.K1, root_twist=True)
    return joint


def frequency_errors(fe: FEModes, analytic: ModeSet) -> np.ndarray:
    """``f_FE / f_analytic - 1`` per mode (the first ``min(n_FE, n_analytic)`` modes).

    Parameters
    ----------
    fe : FEModes
    analytic : ModeSet

    Returns
    -------
    numpy.ndarray
        Relative errors; for an analytic 0 Hz (rigid) mode, the FE frequency itself [Hz].

    Examples
    --------
    >>> from modal import solve_modes
    >>> p = ArmParameters.preset()
    >>> an = solve_modes(p, theta2=math.pi / 2, theta3=0.0, joint=Clamped(), n_modes=2)
    >>> fe = solve_fe_modes(p, theta2=math.pi / 2, theta3=0.0, joint=Clamped(), n_modes=2, elements_per_link=8)
    >>> bool(np.all(np.abs(frequency_errors(fe, an)) < 1e-2))
    True
    """
    n = min(fe.n_modes, analytic.n_modes)
    fa = analytic.frequencies_hz[:n]
    return fe.frequencies_hz[:n] / np.where(fa == 0.0, 1.0, fa) - np.where(fa == 0.0, 0.0, 1.0)


def analytic_at_nodes(analytic: ModeSet, fe: FEModes) -> dict[str, np.ndarray]:
    """The analytic modes sampled at the FE nodes, with the same names as :class:`FEModes`.

    Parameters
    ----------
    analytic : ModeSet
        Modes of :func:`modal.solve_modes`.
    fe : FEModes
        Supplies the node positions ``fe.x2``, ``fe.x3`` [m].

    Returns
    -------
    dict
        ``y2, slope2, T2`` (n, len(x2)), ``y3, slope3`` (n, len(x3)), ``theta1`` (n,).

    Examples
    --------
    >>> p = ArmParameters.preset()
    >>> an = solve_modes(p, theta2=math.pi / 2, theta3=0.0, joint=Clamped(), n_modes=2)
    >>> fe = solve_fe_modes(p, theta2=math.pi / 2, theta3=0.0, joint=Clamped(), n_modes=2, elements_per_link=4)
    >>> analytic_at_nodes(an, fe)["y3"].shape
    (2, 5)
    """
    x2, x3 = fe.x2, fe.x3
    return {
        "y2": analytic.phi(x2), "slope2": analytic.phi(x2, derivative=1), "T2": analytic.eta(x2),
        "y3": analytic.psi(x3), "slope3": analytic.psi(x3, derivative=1), "theta1": analytic.theta1,
    }


def _trapezoid_weights(x: np.ndarray) -> np.ndarray:
    w = np.zeros_like(x)
    d = np.diff(x)
    w[:-1] += 0.5 * d
    w[1:] += 0.5 * d
    return w


def _sample_vector(fields: dict[str, np.ndarray], params: ArmParameters, theta3: float, pinned: bool,
                   x2: np.ndarray, x3: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Stacked nodal samples (n, m) and their Eq. (37) weights (m,) with trapezoidal quadrature."""
    p = params
    w2, w3 = _trapezoid_weights(x2), _trapezoid_weights(x3)
    n = fields["y2"].shape[0]
    cols = [fields["y2"], fields["y3"], fields["T2"],
            fields["y2"][:, -1:], fields["slope2"][:, -1:], fields["y3"][:, -1:], fields["slope3"][:, -1:],
            fields["T2"][:, -1:], np.reshape(fields["theta1"], (n, 1))]
    weights = [p.rho2 * w2, p.rho3 * w3, p.b2 * w2, [p.Mc], [p.Ic], [p.Mtip], [p.Itip], [p.Jc(theta3)],
               [p.J1 if pinned else 0.0]]
    return np.concatenate(cols, axis=1), np.concatenate([np.asarray(w, dtype=float) for w in weights])


def mac_matrix(fe: FEModes, analytic: ModeSet) -> np.ndarray:
    """Modal assurance criterion between FE modes (rows) and analytic modes sampled at the nodes (columns).

    ``MAC_ij = (a_i^T W b_j)^2 / ((a_i^T W a_i) (b_j^T W b_j))`` on the nodal samples of y2, y3,
    T2 and the lumped terms (elbow and tip deflection and slope, elbow twist, theta1), with W
    the weights of Eq. (37) under trapezoidal quadrature: a mass-weighted MAC, so that the
    pure-torsion modes (no deflection) have a well-defined MAC.

    Parameters
    ----------
    fe : FEModes
    analytic : ModeSet
        Of the same configuration.

    Returns
    -------
    numpy.ndarray, shape (n_FE, n_analytic)

    Examples
    --------
    >>> p = ArmParameters.preset()
    >>> an = solve_modes(p, theta2=math.pi / 2, theta3=0.5, joint=Clamped(), n_modes=3)
    >>> fe = solve_fe_modes(p, theta2=math.pi / 2, theta3=0.5, joint=Clamped(), n_modes=3, elements_per_link=16)
    >>> mac = mac_matrix(fe, an)
    >>> bool(np.diag(mac).min() > 0.999), bool((mac - np.diag(np.diag(mac))).max() < 0.01)
    (True, True)
    """
    pinned = isinstance(fe.model.joint, PinnedSpring)
    a, w = _sample_vector({k: getattr(fe, k) for k in ("y2", "slope2", "T2", "y3", "slope3", "theta1")},
                          fe.params, fe.model.theta3, pinned, fe.x2, fe.x3)
    b, _ = _sample_vector(analytic_at_nodes(analytic, fe), fe.params, fe.model.theta3, pinned, fe.x2, fe.x3)
    ab = (a * w) @ b.T
    aa = np.einsum("im,m,im->i", a, w, a)
    bb = np.einsum("im,m,im->i", b, w, b)
    return ab**2 / np.outer(aa, bb)


def _hermite(y0, s0, y1, s1, h, t):
    """Cubic Hermite interpolation on an element of length h at local t in [0, 1] (vectorized)."""
    h00 = 2 * t**3 - 3 * t**2 + 1
    h10 = t**3 - 2 * t**2 + t
    h01 = -2 * t**3 + 3 * t**2
    h11 = t**3 - t**2
    return (y0[..., None] * h00 + h * s0[..., None] * h10 + y1[..., None] * h01 + h * s1[..., None] * h11)


def _link_integral(y, s, x, weight_per_length):
    """int rho y_i y_j over a link, y cubic-Hermite interpolated from nodal values and slopes."""
    t, wq = _GAUSS4
    t = 0.5 * (t + 1.0)
    wq = 0.5 * wq
    h = np.diff(x)  # (ne,)
    v = _hermite(y[:, :-1], s[:, :-1], y[:, 1:], s[:, 1:], h[None, :, None], t)  # (n, ne, nq)
    return weight_per_length * np.einsum("ieq,jeq,e,q->ij", v, v, h, wq)


def _linear_integral(T, x, weight_per_length):
    t, wq = _GAUSS4
    t = 0.5 * (t + 1.0)
    wq = 0.5 * wq
    h = np.diff(x)
    v = T[:, :-1, None] * (1.0 - t) + T[:, 1:, None] * t
    return weight_per_length * np.einsum("ieq,jeq,e,q->ij", v, v, h, wq)


def orthogonality_matrix(fe: FEModes, *, normalized: bool = True) -> np.ndarray:
    """Eq. (37)'s inner product of the FE modes, evaluated with the FE shapes.

    The bending fields are the cubic Hermite interpolants of the nodal deflections and slopes
    (y, y' from the nodes' rotation about the link's in-plane normal), the twist is linear
    between nodes (as in the element), and the lumped terms use the nodal values: this is not
    the FE mass matrix, so orthogonality in it is a check of the FE shapes as continuous fields.

    Parameters
    ----------
    fe : FEModes
    normalized : bool, optional
        Return ``O_ij / sqrt(O_ii O_jj)`` (default) instead of ``O_ij``.

    Returns
    -------
    numpy.ndarray, shape (n_modes, n_modes)

    Examples
    --------
    >>> p = ArmParameters.preset()
    >>> fe = solve_fe_modes(p, theta2=math.pi / 2, theta3=0.5, joint=Clamped(), n_modes=3, elements_per_link=16)
    >>> O = orthogonality_matrix(fe)
    >>> bool(np.abs(O - np.eye(3)).max() < 1e-3)
    True
    """
    p = fe.params
    O = _link_integral(fe.y2, fe.slope2, fe.x2, p.rho2) + _link_integral(fe.y3, fe.slope3, fe.x3, p.rho3)
    O += _linear_integral(fe.T2, fe.x2, p.b2)
    pinned = isinstance(fe.model.joint, PinnedSpring)
    for v, m in ((fe.y2[:, -1], p.Mc), (fe.slope2[:, -1], p.Ic), (fe.y3[:, -1], p.Mtip), (fe.slope3[:, -1], p.Itip),
                 (fe.T2[:, -1], p.Jc(fe.model.theta3)), (fe.theta1, p.J1 if pinned else 0.0)):
        O += m * np.outer(v, v)
    if normalized:
        d = np.sqrt(np.diag(O))
        O = O / np.outer(d, d)
    return O


def richardson(f_coarse: np.ndarray, f_fine: np.ndarray, *, ratio: float = 2.0, order: float = 2.0) -> np.ndarray:
    """Richardson extrapolation ``f_fine + (f_fine - f_coarse) / (ratio**order - 1)``.

    Parameters
    ----------
    f_coarse, f_fine : array_like
        Results at element size h and h / ratio.
    ratio : float, optional
        Refinement ratio (> 1).
    order : float, optional
        Convergence order of the discretization (2 for these elements).

    Returns
    -------
    numpy.ndarray

    Raises
    ------
    ValueError
        If ``ratio <= 1`` or ``order <= 0``.

    Examples
    --------
    >>> float(richardson(1.0 + 4e-4, 1.0 + 1e-4))   # exact for a pure h^2 error
    1.0
    """
    if not (math.isfinite(ratio) and ratio > 1.0):
        raise ValueError(f"ratio = {ratio!r} is out of range: it must be finite and > 1")
    if not (math.isfinite(order) and order > 0.0):
        raise ValueError(f"order = {order!r} is out of range: it must be finite and > 0")
    f_coarse, f_fine = np.asarray(f_coarse, dtype=float), np.asarray(f_fine, dtype=float)
    return f_fine + (f_fine - f_coarse) / (ratio**order - 1.0)


def observed_order(f_h: np.ndarray, f_h2: np.ndarray, f_h4: np.ndarray, *, ratio: float = 2.0) -> np.ndarray:
    """Observed convergence order from three meshes h, h/ratio, h/ratio**2 (no exact value needed).

    Parameters
    ----------
    f_h, f_h2, f_h4 : array_like
        Results on the three meshes, coarse to fine.
    ratio : float, optional
        Refinement ratio.

    Returns
    -------
    numpy.ndarray
        ``log(|f_h - f_h2| / |f_h2 - f_h4|) / log(ratio)``.

    Examples
    --------
    >>> round(float(observed_order(1 + 16e-4, 1 + 4e-4, 1 + 1e-4)), 12)
    2.0
    """
    a = np.asarray(f_h, dtype=float) - np.asarray(f_h2, dtype=float)
    b = np.asarray(f_h2, dtype=float) - np.asarray(f_h4, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.log(np.abs(a / b)) / math.log(ratio)


@dataclasses.dataclass(frozen=True)
class CaseResult:
    """The comparison of one :class:`Case` (frequencies in Hz, errors relative).

    Attributes
    ----------
    case : Case
    meshes : tuple of int
        Elements per link of each FE solve.
    f_analytic : numpy.ndarray, shape (n_modes,)
    f_fe : numpy.ndarray, shape (len(meshes), n_modes)
    errors : numpy.ndarray, shape (len(meshes), n_modes)
    f_richardson : numpy.ndarray, shape (n_modes,)
        From the two finest meshes, order 2.
    richardson_errors : numpy.ndarray, shape (n_modes,)
    order : numpy.ndarray, shape (n_modes,)
        Observed order from the three finest meshes.
    mac : numpy.ndarray, shape (n_modes, n_modes)
        At the 32-element mesh (or the mesh closest to it).
    orthogonality : numpy.ndarray, shape (n_modes, n_modes)
        Normalized, at the same mesh.
    seconds : float
        Wall time of the FE solves.
    """

    case: Case
    meshes: tuple
    f_analytic: np.ndarray
    f_fe: np.ndarray
    errors: np.ndarray
    f_richardson: np.ndarray
    richardson_errors: np.ndarray
    order: np.ndarray
    mac: np.ndarray
    orthogonality: np.ndarray
    seconds: float

    def error_at(self, elements_per_link: int) -> np.ndarray:
        """Relative frequency errors at one of :attr:`meshes`."""
        return self.errors[self.meshes.index(elements_per_link)]

    @property
    def mac_off_diagonal(self) -> float:
        """Largest off-diagonal MAC."""
        return float(np.max(np.abs(self.mac - np.diag(np.diag(self.mac)))))

    @property
    def orthogonality_off_diagonal(self) -> float:
        """Largest off-diagonal normalized orthogonality."""
        O = self.orthogonality
        return float(np.max(np.abs(O - np.diag(np.diag(O)))))

    def checks(self) -> dict[str, bool]:
        """Pass/fail of every :data:`BOUNDS` criterion (``freq32`` only if 32 is among the meshes)."""
        out = {}
        if 32 in self.meshes:
            out["freq32"] = bool(np.all(np.abs(self.error_at(32)) <= BOUNDS["freq32"]))
        out["richardson"] = bool(np.all(np.abs(self.richardson_errors) <= BOUNDS["richardson"]))
        out["mac_diag"] = bool(np.all(np.diag(self.mac) >= BOUNDS["mac_diag"]))
        out["mac_off"] = self.mac_off_diagonal <= BOUNDS["mac_off"]
        out["orth_off"] = self.orthogonality_off_diagonal <= BOUNDS["orth_off"]
        return out


def compare_case(case: Case, *, n_modes: int = 4, meshes: tuple = (16, 32, 64), options: FEOptions | None = None,
                 analytic: ModeSet | None = None) -> CaseResult:
    """Solve one case with the analytic model and the FE model at several meshes, and compare.

    Parameters
    ----------
    case : Case
    n_modes : int, optional
    meshes : tuple of int, optional
        Elements per link, ascending, each twice the previous (>= 2 meshes; 3 for the order).
    options : FEOptions, optional
    analytic : ModeSet, optional
        Precomputed analytic modes of this case.

    Returns
    -------
    CaseResult

    Raises
    ------
    ValueError
        If ``meshes`` is not a doubling sequence of >= 2 element counts.

    Examples
    --------
    >>> r = compare_case(Case(math.pi / 2, 0.3, Clamped()), n_modes=2, meshes=(8, 16, 32))
    >>> bool(np.all(np.abs(r.richardson_errors) < 5e-5)), bool(np.all(np.abs(r.order - 2) < 0.3))
    (True, True)
    """
    import time

    meshes = tuple(int(m) for m in meshes)
    if len(meshes) < 2 or any(b != 2 * a for a, b in zip(meshes[:-1], meshes[1:])):
        raise ValueError(f"meshes = {meshes!r} is not allowed: give >= 2 element counts, each twice the previous")
    p = case.params
    if analytic is None:
        analytic = solve_modes(p, theta2=case.theta2, theta3=case.theta3,
                               joint=analytic_joint(case.joint, case.theta2, case.torsion),
                               n_modes=n_modes, torsion=case.torsion)
    t0 = time.perf_counter()
    fes = [solve_fe_modes(p, theta2=case.theta2, theta3=case.theta3, joint=case.joint, n_modes=n_modes,
                          torsion=case.torsion, elements_per_link=m, options=options) for m in meshes]
    seconds = time.perf_counter() - t0
    f_fe = np.array([fe.frequencies_hz for fe in fes])
    fa = analytic.frequencies_hz
    errors = f_fe / fa - 1.0
    f_r = richardson(f_fe[-2], f_fe[-1])
    order = observed_order(*f_fe[-3:]) if len(meshes) >= 3 else np.full(n_modes, np.nan)
    k = int(np.argmin([abs(m - 32) for m in meshes]))
    return CaseResult(case=case, meshes=meshes, f_analytic=fa, f_fe=f_fe, errors=errors, f_richardson=f_r,
                      richardson_errors=f_r / fa - 1.0, order=order, mac=mac_matrix(fes[k], analytic),
                      orthogonality=orthogonality_matrix(fes[k]), seconds=seconds)
