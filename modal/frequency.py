"""The exact frequency equation: H(omega), the Wittrick-Williams count and root isolation.

For one configuration (parameters, theta2, theta3, joint, torsion) :class:`FrequencyEquation`
builds, for arrays of circular frequencies at once:

- ``H(omega)``, the boundary-condition matrix of docs/model.md in the bases of :mod:`modal.basis`.
  Unknowns: 4 bending coefficients of link 2, 4 of link 3, 2 torsion coefficients of link 2
  (if ``torsion``), and, for the pinned-spring joint, the joint angle theta1 itself, so that
  ``y2'(0) = sin(theta2) theta1`` and ``T2(0) = cos(theta2) theta1`` are rows of H (eliminating
  theta1 gives docs/model.md's 10 x 10 matrix exactly);
- the exact dynamic stiffness matrix ``K(omega)`` on the joint degrees of freedom, and from it
  the Wittrick-Williams count ``J(omega)`` of natural frequencies below omega;
- the roots: isolated by the count (never missed, close pairs included) and polished on the
  sign change of the row-equilibrated ``det H`` with a vectorized Chandrupatla iteration.
"""

from __future__ import annotations

import math

import numpy as np

from ._validation import check_bool, check_in_range
from .basis import bending_end_values, torsion_end_values, use_series
from .joints import Clamped, Joint, PinnedSpring
from .parameters import ArmParameters

__all__ = ["FrequencyEquation", "RootFinder", "chandrupatla", "wittrick_williams_count", "SIN_THETA2_MIN", "bending_member", "rod_member", "dof_matrix",
           "check_configuration", "negative_eigenvalue_count", "bending_count"]

#: Smallest |sin(theta2)| accepted with the pinned-spring joint.
SIN_THETA2_MIN = 1e-3
_EPS = np.finfo(float).eps


def check_configuration(params: object, theta2: object, theta3: object, joint: object, torsion: object) -> None:
    """Raise a clear error for a configuration the model does not accept.

    Parameters
    ----------
    params : ArmParameters
    theta2 : float
        Shoulder angle from the vertical axis [rad], in [0, pi].
    theta3 : float
        Relative elbow angle [rad], in [-pi, pi].
    joint : Clamped or PinnedSpring
    torsion : bool

    Raises
    ------
    TypeError, ValueError

    Examples
    --------
    >>> from modal import ArmParameters, PinnedSpring
    >>> check_configuration(ArmParameters.preset(), 0.0, 0.0, PinnedSpring(K1=1.0), True)
    Traceback (most recent call last):
    ...
    ValueError: theta2 = 0.0 rad is not allowed with the pinned-spring joint: sin(theta2) = 0 must be >= 0.001 (theta2 in [0.00100000016667, 3.14059265342] rad), since the joint moment is EI2 sin(theta2) y2''(0)
    """
    if not isinstance(params, ArmParameters):
        raise TypeError(f"params must be an ArmParameters, got {type(params).__name__}")
    if not isinstance(joint, (Clamped, PinnedSpring)):
        raise TypeError(f"joint must be Clamped() or PinnedSpring(K1=...), got {joint!r}")
    check_in_range("theta2", theta2, 0.0, math.pi, unit="rad")
    check_in_range("theta3", theta3, -math.pi, math.pi, unit="rad")
    check_bool("torsion", torsion)
    if isinstance(joint, PinnedSpring):
        s2 = math.sin(theta2)
        if s2 < SIN_THETA2_MIN:
            lo = math.asin(SIN_THETA2_MIN)
            # twelve digits: a value just below the bound must not print as the bound itself
            raise ValueError(
                f"theta2 = {float(theta2)!r} rad is not allowed with the pinned-spring joint: "
                f"sin(theta2) = {s2:.12g} must be >= {SIN_THETA2_MIN:g} "
                f"(theta2 in [{lo:.12g}, {math.pi - lo:.12g}] rad), since the joint moment is "
                "EI2 sin(theta2) y2''(0)"
            )
        if joint.root_twist and not torsion:
            raise ValueError(
                "PinnedSpring(root_twist=True) needs torsion=True: with torsion neglected "
                "T2 = 0 along link 2 and cannot take the root twist cot(theta2) y2'(0)"
            )


def negative_eigenvalue_count(K: np.ndarray) -> np.ndarray:
    """Number of negative eigenvalues of each symmetric matrix in a batch (Sylvester's inertia).

    Gaussian elimination without pivoting (the LDL^T pivots of the Jacobi-scaled matrix), as in
    Wittrick and Williams' algorithm; matrices with a pivot too small to trust fall back to a
    symmetric eigen-solve.

    Parameters
    ----------
    K : numpy.ndarray, shape (m, n, n)

    Returns
    -------
    numpy.ndarray of int, shape (m,)

    Examples
    --------
    >>> negative_eigenvalue_count(np.array([[[1.0, 2.0], [2.0, 1.0]], [[2.0, 0.0], [0.0, 3.0]]])).tolist()
    [1, 0]
    """
    d = np.sqrt(np.abs(np.einsum("mii->mi", K)))
    d[d == 0.0] = 1.0
    A = K / (d[:, :, None] * d[:, None, :])
    n = A.shape[1]
    neg = np.zeros(A.shape[0], dtype=int)
    tiny = np.zeros(A.shape[0], dtype=bool)
    for k in range(n):
        piv = A[:, k, k]
        tiny |= np.abs(piv) < 1e-10
        neg += piv < 0.0
        if k + 1 < n:
            col = A[:, k + 1:, k] / np.where(piv == 0.0, 1.0, piv)[:, None]
            A[:, k + 1:, k + 1:] -= col[:, :, None] * A[:, k, k + 1:][:, None, :]
    if tiny.any():
        neg[tiny] = np.count_nonzero(np.linalg.eigvalsh(K[tiny]) < 0.0, axis=1)
    return neg


def dof_matrix(rows, index: dict[str, int]) -> np.ndarray:
    """The matrix taking a frame's joint dofs to member end values, from named terms.

    Parameters
    ----------
    rows : sequence of sequences of (str, float)
        Per member end value, the ``(dof name, coefficient)`` terms that make it (an empty row
        is an end value fixed at zero).
    index : dict of str to int
        Column of each dof name; the matrix has ``len(index)`` columns.

    Returns
    -------
    numpy.ndarray, shape (len(rows), len(index))

    Examples
    --------
    >>> dof_matrix([[("a", 1.0)], [], [("a", 0.5), ("b", -2.0)]], {"a": 0, "b": 1})
    array([[ 1. ,  0. ],
           [ 0. ,  0. ],
           [ 0.5, -2. ]])
    """
    t = np.zeros((len(rows), len(index)))
    for r, terms in enumerate(rows):
        for nm, coef in terms:
            t[r, index[nm]] += coef
    return t


def bending_count(b: np.ndarray) -> np.ndarray:
    """Clamped-clamped natural frequencies of a bending member below b = lambda L."""
    i = np.floor(b / np.pi)
    sg = np.sign(1.0 / np.cosh(np.minimum(b, 700.0)) - np.cos(b))
    return (i - (1.0 - (-1.0) ** i * sg) / 2.0).astype(int)


def bending_member(B: np.ndarray, EI: float) -> np.ndarray:
    """Exact dynamic stiffness of a bending member on ``(w(0), w'(0), w(L), w'(L))``, shape (m, 4, 4).

    The member's end forces, conjugate to those displacements (``EI w'''(0), -EI w''(0),
    -EI w'''(L), EI w''(L)``), times the inverse of its end displacements, both in the basis whose
    end values ``B`` (m, end, derivative, function) are given (:func:`modal.basis.bending_end_values`).
    It has poles at the member's clamped-clamped frequencies.

    Parameters
    ----------
    B : numpy.ndarray, shape (m, 2, 4, 4)
    EI : float
        Flexural rigidity [N m^2].

    Returns
    -------
    numpy.ndarray, shape (m, 4, 4)

    Examples
    --------
    >>> from modal.basis import bending_end_values
    >>> K = bending_member(bending_end_values(np.array([0.0]), 2.0, np.array([True])), 1.0)
    >>> (K[0, 0] * 2.0**3).round(12).tolist()   # static beam, L^3 times (12, 6 L, -12, 6 L) EI / L^3
    [12.0, 12.0, -12.0, 12.0]
    """
    P, Q = B[:, 0], B[:, 1]
    D = np.stack([P[:, 0], P[:, 1], Q[:, 0], Q[:, 1]], axis=1)
    F = EI * np.stack([P[:, 3], -P[:, 2], -Q[:, 3], Q[:, 2]], axis=1)
    return np.linalg.solve(D.transpose(0, 2, 1), F.transpose(0, 2, 1)).transpose(0, 2, 1)


def rod_member(Tb: np.ndarray, EA: float) -> np.ndarray:
    """Exact dynamic stiffness of a rod member (axial or torsional) on ``(u(0), u(L))``.

    Equal to ``EA k / sin(k L) [[cos kL, -1], [-1, cos kL]]``, formed like :func:`bending_member`
    from the end values of the basis ``sin(k x)/k, cos(k x)`` (:func:`modal.basis.torsion_end_values`).

    Parameters
    ----------
    Tb : numpy.ndarray, shape (m, 2, 2, 2)
    EA : float
        Axial (or torsional) rigidity [N or N m^2].

    Returns
    -------
    numpy.ndarray, shape (m, 2, 2)

    Examples
    --------
    >>> from modal.basis import torsion_end_values
    >>> rod_member(torsion_end_values(np.array([0.0]), 2.0), 4.0)[0].tolist()   # static: EA / L
    [[2.0, -2.0], [-2.0, 2.0]]
    """
    D = np.stack([Tb[:, 0, 0], Tb[:, 1, 0]], axis=1)
    F = EA * np.stack([-Tb[:, 0, 1], Tb[:, 1, 1]], axis=1)
    return np.linalg.solve(D.transpose(0, 2, 1), F.transpose(0, 2, 1)).transpose(0, 2, 1)


def wittrick_williams_count(stiffness, omega: np.ndarray, j0: np.ndarray, *, first: np.ndarray | None = None
                            ) -> np.ndarray:
    """The Wittrick-Williams count ``J = J0 + s{K(omega)}``: natural frequencies below each omega.

    Parameters
    ----------
    stiffness : callable
        ``stiffness(omega, rows)``: the exact dynamic stiffness matrices at ``omega`` for the
        entries ``rows`` (a boolean mask of the full array) [shape (m, nd, nd)].
    omega : numpy.ndarray, shape (m,)
    j0 : numpy.ndarray of int, shape (m,)
        The members' clamped-clamped counts.
    first : numpy.ndarray, optional
        ``stiffness(omega, all rows)`` when the caller already has it (computed with ``j0`` from the
        same member stiffnesses); ``stiffness`` is then called only to step off a pole.

    Returns
    -------
    numpy.ndarray of int, shape (m,)
        ``j0`` plus the number of negative eigenvalues of K; at an omega exactly on a member pole
        (K not finite) the count is taken 64 ulp above it.

    Examples
    --------
    >>> K = lambda w, rows: np.array([[[1.0 - x * x]] for x in w])
    >>> wittrick_williams_count(K, np.array([0.5, 2.0]), np.array([0, 1])).tolist()
    [0, 2]
    """
    K = stiffness(omega, np.ones(omega.shape, dtype=bool)) if first is None else first
    bad = ~np.all(np.isfinite(K), axis=(1, 2))
    if bad.any():  # exactly on a member pole: step off it
        K[bad] = stiffness(omega[bad] * (1.0 + 64 * _EPS), bad)
    return j0 + negative_eigenvalue_count(K)


def chandrupatla(f, a: np.ndarray, b: np.ndarray, fa: np.ndarray, fb: np.ndarray, *, skip: np.ndarray | None = None,
                 only_open: bool = True, xtol: float = 1e-14, maxiter: int = 100) -> np.ndarray:
    """Chandrupatla's bracketing iteration on many brackets at once (inverse quadratic or bisection).

    Parameters
    ----------
    f : callable
        ``f(x, rows)``: the function at points ``x`` for the brackets ``rows`` (a boolean mask).
    a, b : numpy.ndarray
        Bracket ends, ``fa`` and ``fb`` of opposite signs (or zero).
    fa, fb : numpy.ndarray
        The function there.
    skip : numpy.ndarray of bool, optional
        Brackets not to iterate (their result is ``b``).
    only_open : bool, optional
        Evaluate ``f`` only on the brackets still open (default), or on all of them every
        iteration (the same roots; a batched ``f`` then sees the same batch every time, which
        keeps its results bit for bit).
    xtol : float, optional
        Relative tolerance on the root.
    maxiter : int, optional

    Returns
    -------
    numpy.ndarray
        The roots (the bracket's midpoint where ``maxiter`` ran out).

    Examples
    --------
    >>> r = chandrupatla(lambda x, rows: x**2 - 2.0, np.array([2.0]), np.array([1.0]), np.array([2.0]),
    ...                  np.array([-1.0]))
    >>> bool(abs(r[0] - 2**0.5) < 1e-14 * 2**0.5)
    True
    """
    a, b = np.array(a, dtype=float), np.array(b, dtype=float)
    fa, fb = np.array(fa, dtype=float), np.array(fb, dtype=float)
    c, fc = a.copy(), fa.copy()
    done = (fa == 0) | (fb == 0)
    if skip is not None:
        done |= skip
    x = np.where(fa == 0, a, b)
    t = np.full_like(a, 0.5)
    for _ in range(maxiter):
        if done.all():
            break
        xt = a + t * (b - a)
        act = ~done
        if only_open:
            ft = fa.copy()
            ft[act] = f(xt[act], act)
        else:
            ft = f(xt, np.ones(act.shape, dtype=bool))
        same = np.sign(ft) == np.sign(fa)
        c, fc = np.where(same, a, b), np.where(same, fa, fb)
        b, fb = np.where(same, b, a), np.where(same, fb, fa)
        a, fa = np.where(act, xt, a), np.where(act, ft, fa)
        small_a = np.abs(fa) < np.abs(fb)
        xm = np.where(small_a, a, b)
        fm = np.where(small_a, fa, fb)
        tol = 2 * _EPS * np.abs(xm) + xtol * np.abs(xm)
        with np.errstate(divide="ignore", invalid="ignore"):
            tl = tol / np.abs(b - a)  # converged once the bracket [a, b] is narrower than 2 tol
        newly = ~done & ((tl > 0.5) | (fm == 0))
        x = np.where(newly, xm, x)
        done |= newly
        with np.errstate(divide="ignore", invalid="ignore"):
            xi = (a - b) / (c - b)
            ph = (fa - fb) / (fc - fb)
            iqi = (ph**2 < xi) & ((1 - ph) ** 2 < 1 - xi)
            tq = fa / (fb - fa) * fc / (fb - fc) + (c - a) / (b - a) * fa / (fc - fa) * fb / (fc - fb)
        t = np.where(iqi, tq, 0.5)
        t = np.clip(np.nan_to_num(t, nan=0.5), np.minimum(tl, 0.5), 1 - np.minimum(tl, 0.5))
    return np.where(done, x, 0.5 * (a + b))


class RootFinder:
    """Root isolation (Wittrick-Williams) and polishing (det H), shared by every frequency equation.

    A subclass provides ``count(omega)`` (natural frequencies strictly below omega),
    ``frequency_scale()`` (a typical circular frequency), ``series_masks(omega)`` (the basis choice
    of links 2 and 3), ``h_matrix(omega, series2, series3)`` (the equilibrated H) and
    ``det_h(omega, series2, series3)`` (its determinant, continuous for a fixed basis).
    :class:`FrequencyEquation` (horizontal) and :class:`modal.vertical.VerticalFrequencyEquation`
    (in-plane) are the two.
    """

    def isolate(self, indices: np.ndarray, *, w_hint: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Brackets ``[lo, hi]`` with ``count(lo) < k <= count(hi)`` holding one root each.

        Parameters
        ----------
        indices : array_like of int
            1-based root numbers (root k is the k-th natural frequency, counting a rigid
            mode at 0 as root 1).
        w_hint : float, optional
            A typical circular frequency to start the search from [rad/s].

        Returns
        -------
        lo, hi : numpy.ndarray
            Brackets of each root.
        multiplicity : numpy.ndarray of int
            1 for an isolated root; m > 1 where m roots coincide to round-off (the bracket
            is then narrower than 8 ulp).
        """
        ks = np.asarray(indices, dtype=int)
        kmax = int(ks.max())
        w0 = self.frequency_scale() if w_hint is None else w_hint
        grid = w0 * 2.0 ** (np.arange(-48, 48) / 4.0)
        J = self.count(grid)
        while J[-1] < kmax:  # far beyond the usual scale: extend the geometric grid
            more = grid[-1] * 2.0 ** (np.arange(1, 65) / 4.0)
            grid, J = np.concatenate([grid, more]), np.concatenate([J, self.count(more)])
        top = int(np.searchsorted(J, kmax, side="left"))
        pts = np.concatenate([[0.0], grid[: top + 1]])
        Jp = np.maximum.accumulate(np.concatenate([[0], J[: top + 1]]))
        for _ in range(400):
            pos = np.searchsorted(Jp, ks, side="left")  # first point with J >= k
            a, b = pts[pos - 1], pts[pos]
            jump = Jp[pos] - Jp[pos - 1]
            need = (jump > 1) & (b - a > 8 * _EPS * b)
            if not need.any():
                break
            intervals = np.unique(np.stack([a[need], b[need]], axis=1), axis=0)
            new = np.concatenate([np.linspace(x0, x1, 9)[1:-1] for x0, x1 in intervals])
            pts = np.concatenate([pts, new])
            Jp = np.concatenate([Jp, self.count(new)])
            order = np.argsort(pts, kind="stable")
            pts, Jp = pts[order], np.maximum.accumulate(Jp[order])  # the count never decreases
        return a, b, np.where(jump > 1, jump, 1)

    def bisect(self, lo: np.ndarray, hi: np.ndarray, indices: np.ndarray) -> np.ndarray:
        """Root k in ``[lo, hi]`` by bisection on the count, to a few ulp; checked on H.

        Raises
        ------
        FloatingPointError
            If H is not (numerically) singular at the result: the count was wrong, which only
            numerically ill-conditioned parameters (extreme stiffness or length ratios) cause.
        """
        lo = np.asarray(lo, dtype=float).copy(); hi = np.asarray(hi, dtype=float).copy()
        ks = np.asarray(indices, dtype=int)
        for _ in range(200):
            open_ = hi - lo > 4 * _EPS * hi
            if not open_.any():
                break
            mid = 0.5 * (lo + hi)
            above = self.count(mid[open_]) >= ks[open_]
            idx = np.flatnonzero(open_)
            hi[idx[above]] = mid[open_][above]
            lo[idx[~above]] = mid[open_][~above]
        w = 0.5 * (lo + hi)
        sv = np.linalg.svd(self.h_matrix(w), compute_uv=False)
        if np.any(sv[:, -1] > 1e-8 * sv[:, 0]):
            raise FloatingPointError(
                f"root isolation failed near {w.tolist()} rad/s: the Wittrick-Williams count changes there but "
                "H is not singular; the parameters are numerically ill-conditioned (extreme stiffness or "
                "length ratios)")
        return w

    def polish(self, lo: np.ndarray, hi: np.ndarray, *, indices: np.ndarray | None = None, xtol: float = 1e-14,
               maxiter: int = 100) -> np.ndarray:
        """Roots of det H inside brackets that each hold exactly one root (Chandrupatla).

        The basis of each root is fixed over its bracket, so det H is continuous there and
        changes sign exactly once. Where two roots lie so close that det H (quadratic between
        them) is below its round-off, the sign change is lost; with ``indices`` (the roots'
        numbers) such brackets are narrowed by bisection on the Wittrick-Williams count instead,
        whose eigenvalue signs stay resolvable.

        Raises
        ------
        FloatingPointError
            If a bracket shows no sign change and cannot be resolved by the count either (the
            parameters are numerically ill-conditioned).
        """
        lo = np.asarray(lo, dtype=float).copy(); hi = np.asarray(hi, dtype=float).copy()
        s2, s3 = self.series_masks(hi)
        lo = np.maximum(lo, hi * 1e-12)  # det H vanishes at omega = 0: start just above
        f = lambda w: self.det_h(w, s2, s3)
        a, b = hi, lo
        fa, fb = f(a), f(b)
        no_change = np.sign(fa) * np.sign(fb) > 0
        if np.any(no_change):
            bad = np.flatnonzero(no_change)
            if indices is None:
                raise FloatingPointError(
                    f"root polishing failed: det H does not change sign over the bracket(s) "
                    f"{[(float(lo[i]), float(hi[i])) for i in bad]} rad/s")
            roots = self.bisect(lo[bad], hi[bad], np.asarray(indices)[bad])
            good = ~no_change
            out = np.empty_like(lo)
            out[bad] = roots
            if good.any():
                out[good] = self.polish(lo[good], hi[good], xtol=xtol, maxiter=maxiter)
            return out
        return chandrupatla(lambda w, rows: self.det_h(w, s2[rows], s3[rows]), a, b, fa, fb, only_open=False,
                            xtol=xtol, maxiter=maxiter)

    def _ww_count(self, omega: np.ndarray, j0: np.ndarray, *, first: np.ndarray | None = None) -> np.ndarray:
        """The Wittrick-Williams count ``J = J0 + s{K(omega)}`` from the members' clamped counts ``j0``.

        ``s{K}`` is the number of negative eigenvalues of ``self.dynamic_stiffness(omega)`` (or of
        ``first``, the same matrices already at hand); at an omega exactly on a member pole (K not
        finite) the count is taken 64 ulp above it.
        """
        return wittrick_williams_count(lambda w, rows: self.dynamic_stiffness(w), omega, j0, first=first)

    def unstable_count(self) -> int:
        """Modes with omega^2 <= 0 (counted below 1e-6 of the frequency scale): 0 for a stable configuration."""
        return int(self.count(np.array([1e-6 * self.frequency_scale()]))[0])


class FrequencyEquation(RootFinder):
    """The frequency equation of one configuration, evaluated for arrays of omega.

    Parameters
    ----------
    params : ArmParameters
    theta2, theta3 : float
        Shoulder and elbow angles [rad].
    joint : Clamped or PinnedSpring
    torsion : bool, optional
        Include link-2 torsion (default). ``False`` is the paper's Table 3 variant.

    Examples
    --------
    >>> from modal import ArmParameters, Clamped
    >>> fe = FrequencyEquation(ArmParameters.preset(), 1.5707963, 0.0, Clamped())
    >>> fe.count(np.array([2 * np.pi * 1.0, 2 * np.pi * 2.0])).tolist()
    [0, 1]
    """

    def __init__(self, params: ArmParameters, theta2: float, theta3: float, joint: Joint, *, torsion: bool = True):
        check_configuration(params, theta2, theta3, joint, torsion)
        self.params, self.theta2, self.theta3, self.joint, self.torsion = params, theta2, theta3, joint, torsion
        self.pinned = isinstance(joint, PinnedSpring)
        self.root_twist = self.pinned and joint.root_twist
        p = params
        self.c, self.s = math.cos(theta3), math.sin(theta3)
        self.s2, self.c2 = math.sin(theta2), math.cos(theta2)
        self.Jc = p.Jc(theta3)
        self.K1 = joint.K1 if self.pinned else 0.0
        # column layout of H
        self.ia = slice(0, 4)
        self.ib = slice(4, 8)
        n = 8
        self.ic = None
        if torsion:
            self.ic = slice(8, 10)
            n = 10
        self.it = None
        if self.pinned:
            self.it = n
            n += 1
        self.size = n
        # rows carrying the loads (see h_matrix): the joint balance and the tip shear
        self.row_tau1 = 3 if torsion else 2
        self.row_tip_force = n - 1
        # joint dofs of the dynamic stiffness: [theta1], w_e, r2, [t2], w_t, r_t
        names = (["theta1"] if self.pinned else []) + ["w_e", "r2"] + (["t2"] if torsion else []) + ["w_t", "r_t"]
        self.dofs = tuple(names)
        idx = {nm: k for k, nm in enumerate(names)}

        def tmat(rows):
            return dof_matrix(rows, idx)

        th = [("theta1", 1.0)] if self.pinned else []
        self._T2b = tmat([[], [(nm, self.s2 * cf) for nm, cf in th], [("w_e", 1.0)], [("r2", 1.0)]])
        self._T3b = tmat([[("w_e", 1.0)], [("r2", self.c)] + ([("t2", -self.s)] if torsion else []),
                          [("w_t", 1.0)], [("r_t", 1.0)]])
        self._Tt = tmat([[(nm, self.c2 * cf) for nm, cf in th] if self.root_twist else [], [("t2", 1.0)]]) if torsion else None
        mass = {"w_e": p.Mc, "r2": p.Ic, "t2": self.Jc, "w_t": p.Mtip, "r_t": p.Itip, "theta1": p.J1}
        self._lumped_mass = np.array([mass[nm] for nm in names])
        self._lumped_stiff = np.array([self.K1 if nm == "theta1" else 0.0 for nm in names])
        # wavenumber factors: lambda = a2 sqrt(w), mu = a3 sqrt(w), kappa = at w
        self._a2 = (p.rho2 / p.EI2) ** 0.25
        self._a3 = (p.rho3 / p.EI3) ** 0.25
        self._at = math.sqrt(p.b2 / p.GJ2)
        self._h_map = self._h_linear_map()

    # ------------------------------------------------------------------ wavenumbers
    def wavenumbers(self, omega: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(lambda, mu, kappa)`` for circular frequencies ``omega`` [rad/s]."""
        w = np.abs(np.asarray(omega, dtype=float))
        return self._a2 * np.sqrt(w), self._a3 * np.sqrt(w), self._at * w

    def series_masks(self, omega: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Basis choice (True: series) for link 2 and link 3 at ``omega``."""
        lam, mu, _ = self.wavenumbers(omega)
        return use_series(lam * self.params.L2), use_series(mu * self.params.L3)

    def _end_values(self, omega, series2, series3):
        lam, mu, kap = self.wavenumbers(omega)
        p = self.params
        B2 = bending_end_values(lam, p.L2, series2)  # (m, end, derivative, function)
        B3 = bending_end_values(mu, p.L3, series3)
        Tb = torsion_end_values(kap, p.L2) if self.torsion else None  # (m, end, derivative, function)
        return B2, B3, Tb

    # ------------------------------------------------------------------ H(omega)
    def h_matrix(self, omega: np.ndarray, series2: np.ndarray | None = None, series3: np.ndarray | None = None,
                 *, equilibrate: bool = True) -> np.ndarray:
        """The boundary-condition matrix ``H(omega)``, shape (m, size, size).

        Parameters
        ----------
        omega : array_like, shape (m,)
            Circular frequencies [rad/s].
        series2, series3 : array_like of bool, optional
            Basis choice per frequency for links 2 and 3 (default: by lambda L).
        equilibrate : bool, optional
            Scale each row by its largest magnitude (keeps det's sign and null space).
        """
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        if series2 is None or series3 is None:
            series2, series3 = self.series_masks(omega)
        B2, B3, Tb = self._end_values(omega, series2, series3)
        w2 = omega**2
        m = omega.shape[0]
        parts = [B2.reshape(m, -1), B3.reshape(m, -1)] + ([Tb.reshape(m, -1)] if self.torsion else [])
        ends = np.concatenate([np.ones((m, 1))] + parts, axis=1)
        features = np.concatenate([ends, w2[:, None] * ends], axis=1)
        H = (features @ self._h_map).reshape(m, self.size, self.size)
        if equilibrate:
            H /= np.abs(H).max(axis=2, keepdims=True)
        return H

    def _h_linear_map(self) -> np.ndarray:
        """The constant matrix G with ``H(omega).ravel() = features(omega) @ G``.

        H is affine in w^2 and linear in the basis end values (plus constants), so probing
        :meth:`_assemble` with unit end values, at w^2 = 0 and 1, gives G exactly.
        """
        n2, n3, nt = 32, 32, (8 if self.torsion else 0)
        ne = 1 + n2 + n3 + nt
        probes = np.eye(ne)
        B2 = probes[:, 1:1 + n2].reshape(ne, 2, 4, 4)
        B3 = probes[:, 1 + n2:1 + n2 + n3].reshape(ne, 2, 4, 4)
        Tb = probes[:, 1 + n2 + n3:].reshape(ne, 2, 2, 2) if self.torsion else None
        one = probes[:, 0]
        at0 = self._assemble(B2, B3, Tb, np.zeros(ne), one).reshape(ne, -1)
        at1 = self._assemble(B2, B3, Tb, np.ones(ne), one).reshape(ne, -1)
        return np.concatenate([at0, at1 - at0], axis=0)

    def _assemble(self, B2, B3, Tb, w2, one) -> np.ndarray:
        """The rows of H (docs/model.md) from basis end values; ``one`` multiplies the constant entries."""
        p = self.params
        m = w2.shape[0]
        H = np.zeros((m, self.size, self.size))
        ia, ib, ic, it = self.ia, self.ib, self.ic, self.it
        P2, Q2, P3, Q3 = B2[:, 0], B2[:, 1], B3[:, 0], B3[:, 1]  # (m, 4 deriv, 4)
        r = 0
        # --- joint 1
        H[:, r, ia] = P2[:, 0]; r += 1  # phi(0) = 0
        H[:, r, ia] = P2[:, 1]  # phi'(0) = sin(theta2) theta1 (clamped: = 0)
        if self.pinned:
            H[:, r, it] = -self.s2 * one
        r += 1
        if self.torsion:
            H[:, r, ic] = Tb[:, 0, 0]  # eta(0) = cos(theta2) theta1 (root twist) or 0
            if self.root_twist:
                H[:, r, it] = -self.c2 * one
            r += 1
        if self.pinned:  # sin EI2 phi''(0) + cos GJ2 eta'(0) = (K1 - w^2 J1) theta1 - tau1
            H[:, r, ia] = self.s2 * p.EI2 * P2[:, 2]
            if self.root_twist:
                H[:, r, ic] = self.c2 * p.GJ2 * Tb[:, 0, 1]
            H[:, r, it] = -(self.K1 * one - w2 * p.J1 * one)
            r += 1
        # --- elbow
        H[:, r, ia] = Q2[:, 0]; H[:, r, ib] = -P3[:, 0]; r += 1  # (16)
        H[:, r, ib] = P3[:, 1]; H[:, r, ia] = -self.c * Q2[:, 1]  # (17')
        if self.torsion:
            H[:, r, ic] = self.s * Tb[:, 1, 0]
        r += 1
        H[:, r, ia] = p.EI2 * Q2[:, 2] - (w2 * p.Ic)[:, None] * Q2[:, 1]  # (18')
        H[:, r, ib] = -self.c * p.EI3 * P3[:, 2]; r += 1
        H[:, r, ia] = p.EI2 * Q2[:, 3] + (w2 * p.Mc)[:, None] * Q2[:, 0]  # (19)
        H[:, r, ib] = -p.EI3 * P3[:, 3]; r += 1
        if self.torsion:  # (20')
            H[:, r, ic] = p.GJ2 * Tb[:, 1, 1] - (w2 * self.Jc)[:, None] * Tb[:, 1, 0]
            H[:, r, ib] = self.s * p.EI3 * P3[:, 2]; r += 1
        # --- tip
        H[:, r, ib] = p.EI3 * Q3[:, 2] - (w2 * p.Itip)[:, None] * Q3[:, 1]; r += 1
        H[:, r, ib] = p.EI3 * Q3[:, 3] + (w2 * p.Mtip)[:, None] * Q3[:, 0]  # = -F (tip force)
        r += 1
        assert r == self.size
        return H

    def load_vector(self, *, tau1: float = 0.0, tip_force: float = 0.0) -> np.ndarray:
        """Right-hand side of ``H v = rhs`` (unequilibrated H) for a joint torque and a tip force.

        Parameters
        ----------
        tau1 : float
            Joint-1 torque [N m]; acts only with the pinned-spring joint (the clamp absorbs it).
        tip_force : float
            Horizontal tip force [N] along the positive deflection.
        """
        rhs = np.zeros(self.size)
        if self.pinned:
            rhs[self.row_tau1] = -tau1
        rhs[self.row_tip_force] = -tip_force  # EI3 psi'''(L3) + w^2 Mtip psi(L3) = -F
        return rhs

    def det_h(self, omega: np.ndarray, series2: np.ndarray | None = None, series3: np.ndarray | None = None) -> np.ndarray:
        """``det H(omega)`` of the row-equilibrated matrix (continuous for a fixed basis)."""
        return np.linalg.det(self.h_matrix(omega, series2, series3))

    # ------------------------------------------------------------------ Wittrick-Williams
    def dynamic_stiffness(self, omega: np.ndarray) -> np.ndarray:
        """Exact dynamic stiffness matrix on the joint dofs :attr:`dofs`, shape (m, nd, nd).

        Member matrices come from the exact link solutions (end forces times the inverse of
        end displacements), so they have poles at the members' clamped-clamped frequencies.
        """
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        p = self.params
        series2, series3 = self.series_masks(omega)
        B2, B3, Tb = self._end_values(omega, series2, series3)

        K = self._T2b.T @ bending_member(B2, p.EI2) @ self._T2b
        K += self._T3b.T @ bending_member(B3, p.EI3) @ self._T3b
        if self.torsion:
            Kt = rod_member(Tb, p.GJ2)
            K += self._Tt.T @ Kt @ self._Tt
        diag = self._lumped_stiff[None, :] - (omega**2)[:, None] * self._lumped_mass[None, :]
        K[:, np.arange(len(self.dofs)), np.arange(len(self.dofs))] += diag
        return 0.5 * (K + K.transpose(0, 2, 1))

    def count(self, omega: np.ndarray) -> np.ndarray:
        """Wittrick-Williams count: number of natural frequencies strictly below each omega.

        Parameters
        ----------
        omega : array_like, shape (m,)
            Circular frequencies [rad/s], > 0.

        Returns
        -------
        numpy.ndarray of int, shape (m,)
        """
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        return self._ww_count(omega, self.member_count(omega))

    def member_count(self, omega: np.ndarray) -> np.ndarray:
        """J0 of the Wittrick-Williams count: the members' clamped-clamped frequencies below omega.

        It depends on the parameters and the torsion setting only, not on the angles.
        """
        lam, mu, kap = self.wavenumbers(omega)
        p = self.params
        j0 = bending_count(lam * p.L2) + bending_count(mu * p.L3)
        if self.torsion:
            j0 = j0 + np.floor(kap * p.L2 / np.pi).astype(int)
        return j0

    # ------------------------------------------------------------------ roots
    def frequency_scale(self) -> float:
        """A typical circular frequency of the arm [rad/s] (link 2 as a cantilever)."""
        p = self.params
        return (1.8751 / p.L2) ** 2 * math.sqrt(p.EI2 / p.rho2)
