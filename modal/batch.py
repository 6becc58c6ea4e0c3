"""Many configurations per numpy call: the frequency equation vectorized over configurations.

:class:`BatchFrequencyEquation` holds N configurations of one arm (same parameters, joint and
torsion; theta2 and theta3 vary) and evaluates H, the dynamic stiffness and the Wittrick-Williams
count for arrays of (configuration, omega) pairs at once. It is the same algebra as
:class:`modal.frequency.FrequencyEquation` (the rows of H come from the same
``FrequencyEquation._assemble``, the counts from the same member stiffnesses and Sylvester
count), so the roots agree with :func:`modal.solve_modes` to the polishing tolerance; the
single-configuration classes and functions are untouched.

:func:`solve_frequencies` isolates every root of every configuration with the count (a shared
geometric grid, then bisection on the count where a bracket holds more than one root; or brackets
seeded from nearby configurations and confirmed by the count), polishes all roots together by the
same Chandrupatla iteration on the row-equilibrated ``det H``, and hands any configuration it
cannot settle that way (coincident roots, a lost sign change) to :func:`modal.solve_modes`.
:func:`shape_vectors` gives the mass-weighted samples of each mode used for MAC tracking
(:mod:`modal.maps`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ._validation import check_int_in_range
from .basis import bending_basis, torsion_basis
from .frequency import (FrequencyEquation, bending_member, chandrupatla, rod_member,
                        wittrick_williams_count)
from .joints import Joint, PinnedSpring
from .modes import MAX_MODES, gauss_legendre, solve_modes
from .parameters import ArmParameters

__all__ = ["BatchFrequencyEquation", "BatchRoots", "solve_frequencies", "shape_vectors"]

_EPS = np.finfo(float).eps


class _Rows:
    """The per-row configuration scalars that ``FrequencyEquation._assemble`` reads, as arrays."""

    def __init__(self, template: FrequencyEquation, idx: np.ndarray, batch: "BatchFrequencyEquation"):
        for name in ("params", "size", "ia", "ib", "ic", "it", "pinned", "torsion", "root_twist", "K1"):
            setattr(self, name, getattr(template, name))
        self.c = batch.c[idx][:, None]
        self.s = batch.s[idx][:, None]
        # sin/cos(theta2) enter the joint rows both alone and times end values: assembled at 1
        # and applied per row by BatchFrequencyEquation.h_matrix
        self.s2 = 1.0
        self.c2 = 1.0
        self.Jc = batch.Jc[idx]


class BatchFrequencyEquation:
    """The frequency equations of N configurations of one arm, evaluated row-wise.

    Every method takes ``cfg`` (configuration index per row) and ``omega`` (circular frequency
    per row, rad/s), both shape (m,).

    Parameters
    ----------
    params : ArmParameters
    theta2, theta3 : array_like, shape (N,)
        Shoulder and elbow angles [rad] (broadcast against each other).
    joint : Clamped or PinnedSpring
    torsion : bool, optional

    Raises
    ------
    ValueError, TypeError
        For any configuration :class:`~modal.frequency.FrequencyEquation` refuses (the first
        one is named by its index).

    Examples
    --------
    >>> from modal import ArmParameters, Clamped, FrequencyEquation
    >>> p = ArmParameters.preset()
    >>> b = BatchFrequencyEquation(p, [1.5707963, 1.2], [0.0, 0.7], Clamped())
    >>> w = np.array([2 * np.pi * 2.0, 2 * np.pi * 2.0])
    >>> b.count(np.array([0, 1]), w).tolist() == [FrequencyEquation(p, 1.5707963, 0.0, Clamped()).count(w[:1])[0],
    ...                                            FrequencyEquation(p, 1.2, 0.7, Clamped()).count(w[:1])[0]]
    True
    """

    def __init__(self, params: ArmParameters, theta2, theta3, joint: Joint, *, torsion: bool = True):
        t2, t3 = np.broadcast_arrays(np.asarray(theta2, dtype=float).ravel(), np.asarray(theta3, dtype=float).ravel())
        if t2.size == 0:
            raise ValueError("theta2 and theta3 are empty: give at least one configuration")
        # validate every configuration with the single-configuration checks (cheap: no H map)
        from .frequency import check_configuration

        for i in range(t2.size):
            try:
                check_configuration(params, float(t2[i]), float(t3[i]), joint, torsion)
            except (ValueError, TypeError) as exc:
                raise type(exc)(f"configuration {i}: {exc}") from None
        self.params, self.joint, self.torsion = params, joint, torsion
        self.theta2, self.theta3 = t2.copy(), t3.copy()
        self.template = FrequencyEquation(params, float(t2[0]), float(t3[0]), joint, torsion=torsion)
        self.n = t2.size
        self.c, self.s = np.cos(t3), np.sin(t3)
        self.s2, self.c2 = np.sin(t2), np.cos(t2)
        self.Jc = params.Jc0 + params.Jc_sin2 * self.s**2
        tp = self.template
        names = tp.dofs
        nd = len(names)
        ix = {nm: k for k, nm in enumerate(names)}
        N = self.n
        # the kinematic maps of FrequencyEquation.__init__ (tmat), one per configuration
        self._T2b = np.zeros((N, 4, nd))
        if tp.pinned:
            self._T2b[:, 1, ix["theta1"]] = self.s2
        self._T2b[:, 2, ix["w_e"]] = 1.0
        self._T2b[:, 3, ix["r2"]] = 1.0
        self._T3b = np.zeros((N, 4, nd))
        self._T3b[:, 0, ix["w_e"]] = 1.0
        self._T3b[:, 1, ix["r2"]] = self.c
        if torsion:
            self._T3b[:, 1, ix["t2"]] = -self.s
        self._T3b[:, 2, ix["w_t"]] = 1.0
        self._T3b[:, 3, ix["r_t"]] = 1.0
        if torsion:
            self._Tt = np.zeros((N, 2, nd))
            if tp.root_twist:
                self._Tt[:, 0, ix["theta1"]] = self.c2
            self._Tt[:, 1, ix["t2"]] = 1.0
        self._mass = np.tile(tp._lumped_mass, (N, 1))
        if torsion:
            self._mass[:, ix["t2"]] = self.Jc
        self._stiff = tp._lumped_stiff
        self.size = tp.size

    # ------------------------------------------------------------------ pieces
    def series_masks(self, omega: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Basis choice of links 2 and 3 (as :meth:`FrequencyEquation.series_masks`)."""
        return self.template.series_masks(omega)

    def h_matrix(self, cfg: np.ndarray, omega: np.ndarray, series2=None, series3=None) -> np.ndarray:
        """Row-equilibrated ``H`` of configuration ``cfg[i]`` at ``omega[i]``, shape (m, size, size)."""
        omega = np.asarray(omega, dtype=float)
        cfg = np.asarray(cfg, dtype=int)
        if series2 is None or series3 is None:
            series2, series3 = self.series_masks(omega)
        B2, B3, Tb = self.template._end_values(omega, series2, series3)
        one = np.ones(omega.shape[0])
        tp = self.template
        H = FrequencyEquation._assemble(_Rows(tp, cfg, self), B2, B3, Tb, omega**2, one)
        if tp.pinned:  # the joint rows' sin(theta2), cos(theta2) factors (FrequencyEquation._assemble)
            s2, c2 = self.s2[cfg], self.c2[cfg]
            H[:, 1, tp.it] *= s2  # phi'(0) = sin(theta2) theta1
            H[:, tp.row_tau1, tp.ia] *= s2[:, None]  # sin EI2 phi''(0) + cos GJ2 eta'(0) = ...
            if tp.root_twist:
                H[:, 2, tp.it] *= c2  # eta(0) = cos(theta2) theta1
                H[:, tp.row_tau1, tp.ic] *= c2[:, None]
        H /= np.abs(H).max(axis=2, keepdims=True)
        return H

    def det_h(self, cfg, omega, series2, series3) -> np.ndarray:
        """``det H`` of the row-equilibrated matrices."""
        return np.linalg.det(self.h_matrix(cfg, omega, series2, series3))

    def dynamic_stiffness(self, cfg: np.ndarray, omega: np.ndarray) -> np.ndarray:
        """Exact dynamic stiffness on the joint dofs per row (as :meth:`FrequencyEquation.dynamic_stiffness`)."""
        omega = np.asarray(omega, dtype=float)
        cfg = np.asarray(cfg, dtype=int)
        p = self.params
        series2, series3 = self.series_masks(omega)
        B2, B3, Tb = self.template._end_values(omega, series2, series3)
        T2, T3 = self._T2b[cfg], self._T3b[cfg]
        K = T2.transpose(0, 2, 1) @ bending_member(B2, p.EI2) @ T2
        K += T3.transpose(0, 2, 1) @ bending_member(B3, p.EI3) @ T3
        if self.torsion:
            Tt = self._Tt[cfg]
            K += Tt.transpose(0, 2, 1) @ rod_member(Tb, p.GJ2) @ Tt
        nd = K.shape[1]
        K[:, np.arange(nd), np.arange(nd)] += self._stiff[None, :] - (omega**2)[:, None] * self._mass[cfg]
        return 0.5 * (K + K.transpose(0, 2, 1))

    def count(self, cfg: np.ndarray, omega: np.ndarray) -> np.ndarray:
        """Wittrick-Williams count per row: natural frequencies of ``cfg[i]`` strictly below ``omega[i]``."""
        omega = np.asarray(omega, dtype=float)
        cfg = np.asarray(cfg, dtype=int)
        return wittrick_williams_count(lambda w, rows: self.dynamic_stiffness(cfg[rows], w), omega,
                                       self.template.member_count(omega))


class BatchRoots(NamedTuple):
    """Result of :func:`solve_frequencies`."""

    #: Circular frequencies [rad/s], ascending per configuration, shape (N, n_modes).
    omega: np.ndarray
    #: Configurations handed to :func:`modal.solve_modes` (coincident roots or a lost sign change).
    fallback: np.ndarray
    #: Configurations whose seeded brackets (``guess``) the count confirmed.
    seeded: np.ndarray


def _polish(batch: BatchFrequencyEquation, cfg, lo, hi, *, xtol: float = 1e-14, maxiter: int = 100):
    """RootFinder.polish's Chandrupatla iteration on all rows at once; also returns rows without a sign change."""
    s2, s3 = batch.series_masks(hi)
    lo = np.maximum(lo, hi * 1e-12)
    f = lambda w: batch.det_h(cfg, w, s2, s3)  # noqa: E731
    a, b = hi.copy(), lo.copy()
    fa, fb = f(a), f(b)
    failed = np.sign(fa) * np.sign(fb) > 0
    x = chandrupatla(lambda w, rows: batch.det_h(cfg[rows], w, s2[rows], s3[rows]), a, b, fa, fb, skip=failed,
                     xtol=xtol, maxiter=maxiter)
    return x, failed


def solve_frequencies(params: ArmParameters, theta2, theta3, *, joint: Joint, n_modes: int = 4,
                      torsion: bool = True, guess: np.ndarray | None = None,
                      batch: BatchFrequencyEquation | None = None) -> BatchRoots:
    """The ``n_modes`` lowest natural circular frequencies of many configurations at once.

    Parameters
    ----------
    params : ArmParameters
    theta2, theta3 : array_like, shape (N,)
        Angles [rad] of each configuration (broadcast together).
    joint : Clamped or PinnedSpring
    n_modes : int, optional
        1..60.
    torsion : bool, optional
    guess : array_like, shape (N, >= n_modes), optional
        Circular frequencies of nearby configurations [rad/s] (e.g. interpolated from a coarser
        map) to seed the brackets; a configuration whose seeded brackets the count does not
        confirm is isolated cold.
    batch : BatchFrequencyEquation, optional
        A prebuilt equation for exactly these configurations (reused between calls).

    Returns
    -------
    BatchRoots
        ``omega`` (N, n_modes), ascending per row, equal to :func:`modal.solve_modes`' roots.

    Raises
    ------
    ValueError, TypeError
        For a bad argument or configuration (named with its index).

    Examples
    --------
    >>> import math
    >>> from modal import ArmParameters, PinnedSpring, solve_modes
    >>> p = ArmParameters.preset()
    >>> r = solve_frequencies(p, math.pi / 2, [0.0, 0.5, 1.0], joint=PinnedSpring(K1=100.0), n_modes=3)
    >>> one = solve_modes(p, theta2=math.pi / 2, theta3=0.5, joint=PinnedSpring(K1=100.0), n_modes=3).omega
    >>> bool(np.allclose(r.omega[1], one, rtol=1e-12, atol=0.0))
    True
    """
    check_int_in_range("n_modes", n_modes, 1, MAX_MODES)
    b = BatchFrequencyEquation(params, theta2, theta3, joint, torsion=torsion) if batch is None else batch
    N = b.n
    n_rigid = 1 if isinstance(joint, PinnedSpring) and joint.K1 == 0.0 else 0
    ks = np.arange(n_rigid + 1, n_modes + 1)
    omega = np.zeros((N, n_modes))
    seeded = np.zeros(N, dtype=bool)
    if ks.size == 0:
        return BatchRoots(omega, np.zeros(0, dtype=int), np.flatnonzero(seeded))
    nk = ks.size
    lo = np.zeros((N, nk))
    hi = np.zeros((N, nk))
    fallback = np.zeros(N, dtype=bool)
    if guess is not None:
        g = np.asarray(guess, dtype=float)
        if g.ndim != 2 or g.shape[0] != N or g.shape[1] < n_modes:
            raise ValueError(f"guess has shape {g.shape}: it must have shape ({N}, >= {n_modes})")
        w = g[:, ks - 1]
        ok = np.all(np.isfinite(w) & (w > 0), axis=1) & np.all(np.diff(w, axis=1) > 0, axis=1)
        wz = np.where(ok[:, None], w, 1.0)
        gaps = np.minimum(np.diff(np.concatenate([np.zeros((N, 1)), wz], axis=1), axis=1),
                          np.diff(np.concatenate([wz, 2 * wz[:, -1:]], axis=1), axis=1))
        delta = np.minimum(0.02 * wz, 0.3 * gaps)
        glo, ghi = wz - delta, wz + delta
        rows = np.flatnonzero(ok)
        if rows.size:
            cfg = np.repeat(rows, nk)
            J = b.count(np.concatenate([cfg, cfg]), np.concatenate([glo[rows].ravel(), ghi[rows].ravel()]))
            Jlo, Jhi = J[:cfg.size].reshape(-1, nk), J[cfg.size:].reshape(-1, nk)
            good = np.all(Jlo == ks - 1, axis=1) & np.all(Jhi == ks, axis=1)
            seeded[rows[good]] = True
            lo[rows[good]], hi[rows[good]] = glo[rows[good]], ghi[rows[good]]
    cold = np.flatnonzero(~seeded)
    if cold.size:
        # a shared geometric grid (ratio 2^(1/2)), then bisection on the count until each bracket
        # holds exactly its root (count(lo) = k - 1, count(hi) = k), as RootFinder.isolate demands
        w0 = b.template.frequency_scale()
        grid = w0 * 2.0 ** (np.arange(-24, 25) / 2.0)
        cfg = np.repeat(cold, grid.size)
        J = b.count(cfg, np.tile(grid, cold.size)).reshape(cold.size, grid.size)
        J = np.maximum.accumulate(J, axis=1)
        short = J[:, -1] < ks[-1]
        fallback[cold[short]] = True
        rows = cold[~short]
        J = J[~short]
        pos = np.stack([np.searchsorted(Jr, ks, side="left") for Jr in J]) if rows.size else np.zeros((0, nk), int)
        pts = np.concatenate([[0.0], grid])
        Jp = np.concatenate([np.zeros((J.shape[0], 1), int), J], axis=1)
        pos = pos + 1  # index into pts
        clo = pts[pos - 1]
        chi = pts[pos]
        Jlo = np.take_along_axis(Jp, pos - 1, axis=1)
        Jhi = np.take_along_axis(Jp, pos, axis=1)
        cfg = np.repeat(rows, nk)[:, None].reshape(-1, nk)
        kk = np.broadcast_to(ks, clo.shape)
        bad = np.zeros(clo.shape, dtype=bool)
        for _ in range(200):
            open_ = ~((Jlo == kk - 1) & (Jhi == kk)) & ~bad
            if not open_.any():
                break
            narrow = open_ & (chi - clo <= 8 * _EPS * chi)
            bad |= narrow  # coincident roots: the single-configuration solver handles them
            open_ &= ~narrow
            if not open_.any():
                break
            mid = 0.5 * (clo[open_] + chi[open_])
            Jm = b.count(cfg[open_], mid)
            up = Jm >= kk[open_]
            i_hi, i_lo = np.where(open_), np.where(open_)
            chi_o, clo_o, Jhi_o, Jlo_o = chi[open_], clo[open_], Jhi[open_], Jlo[open_]
            chi_o = np.where(up, mid, chi_o)
            Jhi_o = np.where(up, Jm, Jhi_o)
            clo_o = np.where(up, clo_o, mid)
            Jlo_o = np.where(up, Jlo_o, Jm)
            chi[i_hi], Jhi[i_hi], clo[i_lo], Jlo[i_lo] = chi_o, Jhi_o, clo_o, Jlo_o
        fallback[rows[np.any(bad | ~((Jlo == kk - 1) & (Jhi == kk)), axis=1)]] = True
        lo[rows], hi[rows] = clo, chi
    work = np.flatnonzero(~fallback)
    if work.size:
        cfg = np.repeat(work, nk)
        x, failed = _polish(b, cfg, lo[work].ravel(), hi[work].ravel())
        omega[work[:, None], ks - 1] = x.reshape(-1, nk)
        lost = np.unique(cfg[failed])
        fallback[lost] = True
    for i in np.flatnonzero(fallback):
        omega[i] = solve_modes(params, theta2=float(b.theta2[i]), theta3=float(b.theta3[i]), joint=joint,
                               n_modes=n_modes, torsion=torsion).omega
    return BatchRoots(omega, np.flatnonzero(fallback), np.flatnonzero(seeded))


def shape_vectors(batch: BatchFrequencyEquation, omega: np.ndarray, *, n_points: int = 10) -> np.ndarray:
    """Mass-weighted samples of each mode, unit length: the vectors MAC compares.

    For configuration i and root j the null vector of H at ``omega[i, j]`` is sampled at
    ``n_points`` Gauss-Legendre nodes per link and at the bodies, each sample weighted by the
    square root of its Eq. (37) mass (rho2, rho3, b2 with the quadrature weights; Mc, Ic, Jc, Mtip,
    Itip, J1), so ``v_a . v_b`` approximates the Eq. (37) product and ``MAC = (v_a . v_b)^2``.

    Parameters
    ----------
    batch : BatchFrequencyEquation
    omega : numpy.ndarray, shape (N, n)
        Roots of every configuration [rad/s] (a rigid mode at 0 is sampled as the static shape).
    n_points : int, optional
        Gauss-Legendre nodes per link, 4..64.

    Returns
    -------
    numpy.ndarray, shape (N, n, dim)
        Unit vectors (sign arbitrary; MAC does not see it).

    Examples
    --------
    >>> import math
    >>> from modal import ArmParameters, Clamped
    >>> b = BatchFrequencyEquation(ArmParameters.preset(), math.pi / 2, [0.3, 0.31], Clamped())
    >>> v = shape_vectors(b, solve_frequencies(b.params, b.theta2, b.theta3, joint=Clamped(), batch=b).omega)
    >>> mac = np.einsum("nd,md->nm", v[0], v[1]) ** 2
    >>> bool(np.all(np.diag(mac) > 0.99))
    True
    """
    check_int_in_range("n_points", n_points, 4, 64)
    omega = np.asarray(omega, dtype=float)
    N, n = omega.shape
    p = batch.params
    cfg = np.repeat(np.arange(N), n)
    w = omega.ravel()
    # a rigid mode (w = 0): H is singular for every field there; use a tiny frequency instead
    w_eval = np.where(w == 0.0, 1e-9 * batch.template.frequency_scale(), w)
    s2m, s3m = batch.series_masks(w_eval)
    H = batch.h_matrix(cfg, w_eval, s2m, s3m)
    # the null vector by one step of inverse iteration (H is singular to round-off at a root; its
    # error is ~ sigma_min / sigma_2), or by the SVD where the solve fails
    # (shifted by 1e-12 of the equilibrated rows' scale, so that no pivot is exactly zero)
    rhs = np.random.default_rng(12345).standard_normal((1, H.shape[1], 1)).repeat(H.shape[0], axis=0)
    try:
        with np.errstate(all="ignore"):
            coef = np.linalg.solve(H + 1e-12 * np.eye(H.shape[1]), rhs)[:, :, 0]
        ok = np.all(np.isfinite(coef), axis=1)
    except np.linalg.LinAlgError:
        coef, ok = np.zeros(H.shape[:2]), np.zeros(H.shape[0], dtype=bool)
    if not ok.all():
        coef[~ok] = np.linalg.svd(H[~ok])[2][:, -1, :]
    coef /= np.linalg.norm(coef, axis=1, keepdims=True)
    lam, mu, kap = batch.template.wavenumbers(w_eval)
    t, wq = gauss_legendre(n_points)
    u = 0.5 * (t + 1.0)
    tp = batch.template
    B2 = bending_basis(lam, np.concatenate([u * p.L2, [p.L2]]), p.L2, s2m, n_deriv=2)
    B3 = bending_basis(mu, np.concatenate([u * p.L3, [p.L3]]), p.L3, s3m, n_deriv=2)
    y2 = np.einsum("mpdk,mk->mdp", B2, coef[:, tp.ia])
    y3 = np.einsum("mpdk,mk->mdp", B3, coef[:, tp.ib])
    parts = [np.sqrt(0.5 * p.L2 * p.rho2 * wq) * y2[:, 0, :-1], np.sqrt(0.5 * p.L3 * p.rho3 * wq) * y3[:, 0, :-1],
             math.sqrt(p.Mc) * y2[:, 0, -1:], math.sqrt(p.Ic) * y2[:, 1, -1:],
             math.sqrt(p.Mtip) * y3[:, 0, -1:], math.sqrt(p.Itip) * y3[:, 1, -1:]]
    if batch.torsion:
        T = torsion_basis(kap, np.concatenate([u * p.L2, [p.L2]]), n_deriv=1)
        t2 = np.einsum("mpdk,mk->mdp", T, coef[:, tp.ic])
        parts += [np.sqrt(0.5 * p.L2 * p.b2 * wq) * t2[:, 0, :-1], np.sqrt(batch.Jc[cfg])[:, None] * t2[:, 0, -1:]]
    if tp.pinned:
        parts.append(math.sqrt(p.J1) * coef[:, tp.it:tp.it + 1])
    v = np.concatenate(parts, axis=1)
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    return v.reshape(N, n, -1)
