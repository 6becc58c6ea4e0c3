"""The exact solution of a bending member under a linearly varying axial preload (beam-column), with its count.

The member ``0 <= x <= L`` obeys ``EI w'''' - (N(x) w')' - rho w^2 w = 0`` with ``N(x) = N0 + N1 x``
(tension positive), the harmonic form of the Euler-Bernoulli beam with the geometric stiffness
``1/2 int N w'^2`` of an axial preload (a link carrying its own weight and the bodies beyond it).
Its transverse force is ``-(EI w''' - N w')``. :class:`PreloadedBendingMember` gives, for arrays of
circular frequencies, what :mod:`modal.basis` and :func:`modal.frequency.bending_member` give for
the unloaded member: four basis solutions with their derivatives (anywhere, and at the ends), the
exact dynamic stiffness on ``(w(0), w'(0), w(L), w'(L))``, and the member's clamped-clamped count
J0 (its natural frequencies below omega) that the Wittrick-Williams count of a frame needs.

How (docs/model.md, "Gravity preload"):

- *Local series.* With ``z = kappa x`` the equation is ``w'''' = ((nu + beta z) w')' + q w``
  (``nu = N/(EI kappa^2)``, ``beta = N1/(EI kappa^3)``, ``q = (lambda/kappa)^4``), whose power series
  ``a_(k+4) (k+1)(k+2)(k+3)(k+4) = nu (k+1)(k+2) a_(k+2) + beta (k+1)^2 a_(k+1) + q a_k`` is entire:
  summed to round-off it is exact, not an approximation.
- *Series basis* (``lambda L <= SERIES_LIMIT``): one series over the member, ``kappa = 1/L``, the four
  solutions with ``B_j^(d)(0) = delta_jd`` (the Krylov functions of :mod:`modal.basis` at N = 0);
  exact at omega = 0 (the static beam-column solutions).
- *Bounded basis* (higher frequencies): the member is cut into M = 2^n segments with
  ``lambda h <= 1.25`` (``kappa = lambda``); each segment's exact transfer matrix comes from its
  local series. The four basis functions are the solutions of the two-point problems
  ``c_cos(0) = e1, c_sin(0) = e2, c_dec(0) = e3, c_grow(L) = e4``, where the ``c`` are the
  coefficients of the state in the constant-preload exponential solutions ``cos(b z), sin(b z),
  exp(-a z), exp(a z)`` at that end's own N (``a^2 = (nu + sqrt(nu^2 + 4))/2``, ``b = 1/a``). So
  they are ``cos, sin, exp(-lambda x), exp(-lambda (L - x))`` exactly when N = 0 and bounded by
  about 1 whatever lambda L; the two-point problems are solved by a march that keeps the one
  growing direction orthonormal and the rest orthogonal to it (Godunov-Conte), then a stable
  backward sweep.
- *Dynamic stiffness and J0.* Below ``SERIES_LIMIT`` the member's first clamped-clamped frequency is
  above omega (the Rayleigh bound below), so J0 = 0 and K is formed from the series basis' end
  values. Above, each segment's exact dynamic stiffness (from its transfer matrix) is assembled
  and the interior nodes condensed out one at a time; the Wittrick-Williams theorem applied to the
  member itself (ends clamped, interior nodes free, segments with no clamped-clamped frequency
  below omega) gives J0 = the number of negative eigenvalues of the condensation pivots, exactly.
  The bound: with ``|N| <= n_max``, a clamped-clamped member of length h has
  ``omega_1^2 >= (1 - n_max h^2 / (pi^2 EI)) EI (4.7300/h)^4 / rho`` (Rayleigh quotient and
  Wirtinger's inequality for w'), so ``lambda h <= 4.47`` suffices while ``n_max L^2 / EI <= 2``
  (:data:`PRELOAD_LIMIT`, about 80 % of the cantilever's buckling load).
"""

from __future__ import annotations

import math

import numpy as np

from ._validation import check_finite, check_positive

__all__ = ["PreloadedBendingMember", "SERIES_LIMIT", "SEGMENT_LIMIT", "PRELOAD_LIMIT"]

#: lambda L at or below which the series basis is used (the value of :data:`modal.basis.SERIES_LIMIT`).
SERIES_LIMIT = 2.5
#: Largest lambda h of a segment of the bounded basis.
SEGMENT_LIMIT = 1.25
#: Largest ``max|N| L^2 / EI`` accepted (the clamped-clamped bound of the module docstring holds below it).
PRELOAD_LIMIT = 2.0
_N_SERIES = 48   # terms of the member-long series (z <= 1, (lambda L)^4 <= 39, |nu| <= 2: last term < 1e-40)
_N_LOCAL = 30    # terms of a segment's series (z <= 1.25, |nu| <= 0.32: last term < 1e-28)


def _falling(n_terms: int, n_deriv: int) -> np.ndarray:
    """``ff[d, k] = k! / (k - d)!`` (0 for k < d)."""
    ff = np.zeros((n_deriv, n_terms))
    for d in range(n_deriv):
        for k in range(d, n_terms):
            ff[d, k] = math.perm(k, d)
    return ff


_FF = {n: _falling(n, 5) for n in (_N_SERIES, _N_LOCAL)}


def _series_coefficients(nu: np.ndarray, beta: np.ndarray, q: np.ndarray, n_terms: int) -> np.ndarray:
    """Power-series coefficients of the four solutions with ``w^(d)(0) = delta_id`` (in z).

    ``w'''' = ((nu + beta z) w')' + q w``. ``nu`` has any shape S; ``beta``, ``q`` broadcast to it.
    Returns shape S + (4, n_terms): ``a[..., i, k]``, solution i, coefficient of ``z^k``.
    """
    nu = np.asarray(nu, dtype=float)
    beta = np.broadcast_to(beta, nu.shape)[..., None]
    q = np.broadcast_to(q, nu.shape)[..., None]
    nu = nu[..., None]
    a = np.zeros(nu.shape[:-1] + (4, n_terms))
    for i in range(4):
        a[..., i, i] = 1.0 / math.factorial(i)
    for k in range(n_terms - 4):
        a[..., k + 4] = ((k + 2) * (k + 1) * nu * a[..., k + 2] + (k + 1) ** 2 * beta * a[..., k + 1]
                         + q * a[..., k]) / ((k + 1) * (k + 2) * (k + 3) * (k + 4))
    return a


def _series_values(a: np.ndarray, z: np.ndarray, n_deriv: int) -> np.ndarray:
    """``F[..., d, i]``: d-th z-derivative of solution i at z, from coefficients ``a[..., i, k]``.

    ``a`` has shape S + (4, K) and ``z`` shape S.
    """
    K = a.shape[-1]
    zk = np.asarray(z, dtype=float)[..., None] ** np.arange(K)  # S + (K,)
    ff = _FF[K][:n_deriv] if K in _FF else _falling(K, n_deriv)
    out = np.empty(a.shape[:-2] + (n_deriv, 4))
    for d in range(n_deriv):
        # sum_k a_k k!/(k-d)! z^(k-d)
        coef = a[..., :, d:] * ff[d, d:]
        out[..., d, :] = np.einsum("...ik,...k->...i", coef, zk[..., : K - d])
    return out


def _groups(M_all: np.ndarray):
    """Rows sharing a segment count M, in chunks of bounded memory: yields (M, row indices)."""
    for M in np.unique(M_all):
        rows = np.flatnonzero(M_all == M)
        step = max(8, 2**15 // int(M))
        for i in range(0, rows.size, step):
            yield int(M), rows[i:i + step]


def _inertia_2x2(D: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Negative-eigenvalue count of symmetric 2x2 matrices (..., 2, 2), and a mask of singular ones."""
    a, b, d = D[..., 0, 0], 0.5 * (D[..., 0, 1] + D[..., 1, 0]), D[..., 1, 1]
    det = a * d - b * b
    neg = np.where(det < 0.0, 1, np.where(a + d < 0.0, 2, 0))
    return neg, det == 0.0


class PreloadedBendingMember:
    """A bending member with the axial preload ``N(x) = N0 + N1 x``: exact bases, dynamic stiffness, J0.

    ``EI w'''' - (N w')' = rho w^2 w`` on ``0 <= x <= L`` (tension positive). With ``N0 = N1 = 0``
    the bases are those of :func:`modal.basis.bending_basis` (Krylov series; ``cos, sin,
    exp(-lambda x), exp(-lambda (L - x))``) to round-off, and the dynamic stiffness is
    :func:`modal.frequency.bending_member`'s.

    Parameters
    ----------
    EI : float
        Flexural rigidity [N m^2], > 0.
    rho : float
        Mass per length [kg/m], > 0.
    L : float
        Length [m], > 0.
    N0 : float
        Axial force at x = 0 [N], tension positive.
    N1 : float, optional
        Its slope dN/dx [N/m] (a link's own weight gives ``rho g cos``).

    Raises
    ------
    ValueError
        For a non-positive EI, rho or L, a non-finite preload, or ``max|N| L^2 / EI`` above
        :data:`PRELOAD_LIMIT` (near buckling; the count's bound is proven below it).

    Examples
    --------
    >>> m = PreloadedBendingMember(24.4, 0.44, 0.52, N0=-21.4, N1=4.3)
    >>> K, J0 = m.dynamic_stiffness(np.array([1.0, 2000.0]))
    >>> K.shape, J0.tolist()      # clamped-clamped: 614 and 1696 rad/s lie below 2000
    ((2, 4, 4), [0, 2])
    >>> v = m.basis(np.array([0.0]), np.array([0.3]), np.array([True]))  # static beam-column solutions
    >>> v.shape
    (1, 1, 4, 4)
    """

    def __init__(self, EI: float, rho: float, L: float, *, N0: float, N1: float = 0.0):
        for name, v in (("EI", EI), ("rho", rho), ("L", L)):
            check_positive(name, v)
        check_finite("N0", N0)
        check_finite("N1", N1)
        self.EI, self.rho, self.L = float(EI), float(rho), float(L)
        self.N0, self.N1 = float(N0), float(N1)
        self.NL = self.N0 + self.N1 * self.L
        n_max = max(abs(self.N0), abs(self.NL))
        ratio = n_max * self.L**2 / self.EI
        if ratio > PRELOAD_LIMIT:
            raise ValueError(
                f"the axial preload is too large: max|N| L^2 / EI = {ratio:.6g} (max|N| = {n_max:.6g} N, "
                f"L = {self.L:g} m, EI = {self.EI:g} N m^2) must be <= {PRELOAD_LIMIT:g}, about 80 % of the "
                "cantilever's buckling load")
        self._a = (self.rho / self.EI) ** 0.25

    # ------------------------------------------------------------------ helpers
    def N(self, x) -> np.ndarray:
        """The axial force ``N0 + N1 x`` [N] at points x [m]."""
        return self.N0 + self.N1 * np.asarray(x, dtype=float)

    def wavenumber(self, omega) -> np.ndarray:
        """``lambda = (rho omega^2 / EI)^(1/4)`` [1/m] (the unloaded member's)."""
        return self._a * np.sqrt(np.abs(np.asarray(omega, dtype=float)))

    def series_mask(self, omega) -> np.ndarray:
        """Basis choice per omega: True (series) where ``lambda L <= SERIES_LIMIT``."""
        return self.wavenumber(omega) * self.L <= SERIES_LIMIT

    def _n_segments(self, lam: np.ndarray) -> np.ndarray:
        """Segments of the bounded basis: the smallest power of 2 with ``lambda L / M <= SEGMENT_LIMIT``."""
        r = np.maximum(lam * self.L / SEGMENT_LIMIT, 1.0)
        return (2.0 ** np.ceil(np.log2(r) - 1e-12)).astype(int)

    # ------------------------------------------------------------------ the series basis
    def _series_coef(self, lam: np.ndarray) -> np.ndarray:
        L, EI = self.L, self.EI
        return _series_coefficients(np.full(lam.shape, self.N0 * L**2 / EI), self.N1 * L**3 / EI, (lam * L) ** 4,
                                    _N_SERIES)

    def _series_basis(self, lam: np.ndarray, x: np.ndarray, n_deriv: int) -> np.ndarray:
        """(m, p, n_deriv, 4): ``B_j^(d)(x)`` with ``B_j^(d)(0) = delta_jd``."""
        L = self.L
        a = self._series_coef(lam)  # (m, 4, K)
        z = x / L
        F = _series_values(np.broadcast_to(a[:, None], (lam.size, x.size) + a.shape[1:]),
                           np.broadcast_to(z, (lam.size, x.size)), n_deriv)  # (m, p, d, i)
        d = np.arange(n_deriv)[:, None]
        j = np.arange(4)[None, :]
        return F * float(L) ** (j - d)

    # ------------------------------------------------------------------ the bounded basis
    def _segments(self, lam: np.ndarray, M: int):
        """Local series coefficients (m, M, 4, K), segment transfer matrices (m, M, 4, 4), node nu (m, M+1)."""
        h = self.L / M
        xn = h * np.arange(M + 1)
        EI = self.EI
        l2 = lam[:, None] ** 2
        nu = self.N(xn)[None, :] / (EI * l2)  # (m, M+1)
        beta = self.N1 / (EI * lam**3)
        a = _series_coefficients(nu[:, :M], beta[:, None], 1.0, _N_LOCAL)
        zh = np.broadcast_to((lam * h)[:, None], (lam.size, M))
        Phi = _series_values(a, zh, 4)  # (m, M, d, i): state at the segment's end per unit Cauchy datum i
        return a, Phi, nu

    @staticmethod
    def _exp_states(nu: np.ndarray) -> np.ndarray:
        """States (w, w', w'', w''') in z of cos(b z), sin(b z), exp(-a z), exp(a z) at z = 0, (..., 4, 4)."""
        s = np.sqrt(nu * nu + 4.0)
        a2 = np.where(nu >= 0.0, 0.5 * (nu + s), 2.0 / (s - nu))
        a = np.sqrt(a2)
        b = 1.0 / a
        V = np.zeros(nu.shape + (4, 4))
        V[..., 0, 0], V[..., 2, 0] = 1.0, -b * b
        V[..., 1, 1], V[..., 3, 1] = b, -b**3
        V[..., 0, 2], V[..., 1, 2], V[..., 2, 2], V[..., 3, 2] = 1.0, -a, a2, -a * a2
        V[..., 0, 3], V[..., 1, 3], V[..., 2, 3], V[..., 3, 3] = 1.0, a, a2, a * a2
        return V

    def _bounded_states(self, lam: np.ndarray, M: int):
        """Node states (m, M+1, 4 state, 4 function) of the bounded basis in z, and the series data."""
        a, Phi, nu = self._segments(lam, M)
        m = lam.size
        V0 = self._exp_states(nu[:, 0])
        VL = self._exp_states(nu[:, M])
        ell_L = np.linalg.inv(VL)[:, 3, :]  # c_grow at L
        # at x = 0: y0 = p0 + t g0 with p0 = V0[:, :, :3] (c = e_k), g0 along exp(a z) (null space of c_cos, c_sin, c_dec)
        g = V0[:, :, 3] / np.linalg.norm(V0[:, :, 3], axis=1, keepdims=True)
        p = V0[:, :, :3].copy()
        G = np.empty((m, M + 1, 4)); Pm = np.empty((m, M + 1, 4, 3))
        mu = np.empty((m, M, 3)); nrm = np.empty((m, M))
        G[:, 0], Pm[:, 0] = g, p
        for j in range(M):
            gn = np.einsum("mdi,mi->md", Phi[:, j], g)
            nrm[:, j] = np.linalg.norm(gn, axis=1)
            g = gn / nrm[:, j, None]
            pn = np.einsum("mdi,mik->mdk", Phi[:, j], p)
            mu[:, j] = np.einsum("md,mdk->mk", g, pn)
            p = pn - g[:, :, None] * mu[:, j, None, :]
            G[:, j + 1], Pm[:, j + 1] = g, p
        # at x = L: ell_L (p + t g) = s, s = (0, 0, 0, 1)
        lg = np.einsum("md,md->m", ell_L, g)
        tau = np.empty((m, M + 1, 4))
        tau[:, M, :3] = -np.einsum("md,mdk->mk", ell_L, p) / lg[:, None]
        tau[:, M, 3] = 1.0 / lg
        for j in range(M - 1, -1, -1):
            t = tau[:, j + 1].copy()
            t[:, :3] -= mu[:, j]
            tau[:, j] = t / nrm[:, j, None]
        Y = G[:, :, :, None] * tau[:, :, None, :]
        Y[..., :3] += Pm
        return Y, a, Phi, nu

    def _bounded_basis(self, lam: np.ndarray, x: np.ndarray, n_deriv: int) -> np.ndarray:
        out = np.empty((lam.size, x.size, n_deriv, 4))
        for M, rows in _groups(self._n_segments(lam)):
            lr = lam[rows]
            Y, a, _, _ = self._bounded_states(lr, M)
            h = self.L / M
            seg = np.minimum((x / h).astype(int), M - 1)  # (p,)
            z = lr[:, None] * (x - h * seg)[None, :]  # (mr, p)
            F = _series_values(a[:, seg], z, n_deriv)  # (mr, p, d, i)
            vals = np.einsum("mpdi,mpik->mpdk", F, Y[:, seg])
            out[rows] = vals * (lr[:, None, None, None] ** np.arange(n_deriv)[None, None, :, None])
        return out

    # ------------------------------------------------------------------ public bases
    def basis(self, omega, x, series, n_deriv: int = 4) -> np.ndarray:
        """Values of the four basis solutions and their x-derivatives.

        Parameters
        ----------
        omega : array_like, shape (m,)
            Circular frequencies [rad/s] (> 0 where ``series`` is False).
        x : array_like, shape (p,)
            Points, 0 <= x <= L [m].
        series : array_like of bool, shape (m,)
            Basis choice per frequency (True: series basis, else the bounded basis).
        n_deriv : int, optional
            Derivative orders returned (0 .. n_deriv - 1), at most 5.

        Returns
        -------
        numpy.ndarray, shape (m, p, n_deriv, 4)
            ``out[i, q, d, k]``: d-th derivative of basis function k at ``x[q]`` for ``omega[i]``.

        Examples
        --------
        >>> from modal.basis import bending_basis
        >>> m = PreloadedBendingMember(6.35, 0.16, 0.52, N0=0.0)
        >>> w, x, s = np.array([3.0, 800.0]), np.linspace(0.0, 0.52, 5), np.array([True, False])
        >>> bool(np.allclose(m.basis(w, x, s, 1), bending_basis(m.wavenumber(w), x, 0.52, s, 1), rtol=0, atol=1e-13))
        True
        """
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        x = np.atleast_1d(np.asarray(x, dtype=float))
        series = np.broadcast_to(np.asarray(series, dtype=bool), omega.shape)
        lam = self.wavenumber(omega)
        out = np.empty((omega.size, x.size, n_deriv, 4))
        if series.any():
            out[series] = self._series_basis(lam[series], x, n_deriv)
        if not series.all():
            out[~series] = self._bounded_basis(lam[~series], x, n_deriv)
        return out

    def end_values(self, omega, series) -> np.ndarray:
        """Basis values and derivatives 0..3 at both ends, shape (m, 2, 4, 4) (end, derivative, function).

        Equal to ``basis(omega, [0, L], series)``; the bounded basis' end values are its end nodes' states.

        Examples
        --------
        >>> m = PreloadedBendingMember(24.4, 0.44, 0.52, N0=-21.4, N1=4.3)
        >>> w, s = np.array([5.0, 900.0]), np.array([True, False])
        >>> bool(np.allclose(m.end_values(w, s), m.basis(w, [0.0, 0.52], s), rtol=1e-13, atol=1e-13))
        True
        """
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        series = np.broadcast_to(np.asarray(series, dtype=bool), omega.shape)
        lam = self.wavenumber(omega)
        out = np.empty((omega.size, 2, 4, 4))
        if series.any():
            out[series] = self._series_basis(lam[series], np.array([0.0, self.L]), 4)
        if not series.all():
            rows_b = np.flatnonzero(~series)
            for M, r in _groups(self._n_segments(lam[rows_b])):
                rows = rows_b[r]
                out[rows] = self._bounded_ends(lam[rows], self._bounded_states(lam[rows], M)[0])
        return out

    @staticmethod
    def _bounded_ends(lam: np.ndarray, Y: np.ndarray) -> np.ndarray:
        """End values (m, 2, 4, 4) from the node states Y (m, M+1, 4, 4) in z."""
        scale = lam[:, None, None] ** np.arange(4)[None, :, None]
        return np.stack([Y[:, 0] * scale, Y[:, -1] * scale], axis=1)

    # ------------------------------------------------------------------ dynamic stiffness and J0
    def forces(self, B: np.ndarray) -> np.ndarray:
        """End forces conjugate to ``(w(0), w'(0), w(L), w'(L))`` from end values B (m, 2, 4, 4), shape (m, 4, 4).

        ``(EI w'''(0) - N(0) w'(0), -EI w''(0), -(EI w'''(L) - N(L) w'(L)), EI w''(L))``: the shear
        with the preload's transverse component, and the moments.
        """
        P, Q = B[:, 0], B[:, 1]
        EI = self.EI
        return np.stack([EI * P[:, 3] - self.N0 * P[:, 1], -EI * P[:, 2], -(EI * Q[:, 3] - self.NL * Q[:, 1]),
                         EI * Q[:, 2]], axis=1)

    def dynamic_stiffness(self, omega) -> tuple[np.ndarray, np.ndarray]:
        """Exact dynamic stiffness on ``(w(0), w'(0), w(L), w'(L))`` and the clamped-clamped count J0.

        Parameters
        ----------
        omega : array_like, shape (m,)
            Circular frequencies [rad/s], >= 0.

        Returns
        -------
        K : numpy.ndarray, shape (m, 4, 4)
            Symmetric; not finite exactly on a clamped-clamped frequency (a pole).
        J0 : numpy.ndarray of int, shape (m,)
            The member's clamped-clamped natural frequencies strictly below omega.

        Examples
        --------
        >>> m = PreloadedBendingMember(1.0, 1.0, 1.0, N0=0.0)
        >>> w = np.array([4.7300407448627**2 * 0.999, 4.7300407448627**2 * 1.001])   # first clamped-clamped
        >>> m.dynamic_stiffness(w)[1].tolist()
        [0, 1]
        """
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        lam = self.wavenumber(omega)
        series = lam * self.L <= SERIES_LIMIT
        B = np.empty((omega.size, 2, 4, 4))
        J0 = np.zeros(omega.size, dtype=int)
        if series.any():  # J0 = 0: the first clamped-clamped frequency is above omega (module docstring)
            B[series] = self._series_basis(lam[series], np.array([0.0, self.L]), 4)
        if not series.all():
            rows_b = np.flatnonzero(~series)
            for M, r in _groups(self._n_segments(lam[rows_b])):
                rows = rows_b[r]
                Y, _, Phi, nu = self._bounded_states(lam[rows], M)
                B[rows] = self._bounded_ends(lam[rows], Y)
                J0[rows] = self._interior_count(Phi, nu)
        P, Q = B[:, 0], B[:, 1]
        D = np.stack([P[:, 0], P[:, 1], Q[:, 0], Q[:, 1]], axis=1)
        K = np.linalg.solve(D.transpose(0, 2, 1), self.forces(B).transpose(0, 2, 1)).transpose(0, 2, 1)
        return 0.5 * (K + K.transpose(0, 2, 1)), J0

    def clamped_count(self, omega) -> np.ndarray:
        """J0: the member's clamped-clamped natural frequencies strictly below each omega (int array)."""
        return self.dynamic_stiffness(omega)[1]

    @staticmethod
    def _segment_stiffness(Phi: np.ndarray, nu: np.ndarray) -> np.ndarray:
        """Exact scaled dynamic stiffness of each segment on (w, w_z) at its two nodes, (m, M, 4, 4).

        Forces in z, per EI kappa^3: the shear ``w_zzz - nu w_z`` and the moment ``w_zz``, signed as in
        :meth:`forces`, at the left and right node.
        """
        m, M = Phi.shape[:2]
        Dm = np.zeros((m, M, 4, 4)); Fm = np.zeros((m, M, 4, 4))
        Dm[..., 0, 0] = 1.0; Dm[..., 1, 1] = 1.0
        Dm[..., 2, :] = Phi[..., 0, :]; Dm[..., 3, :] = Phi[..., 1, :]
        Fm[..., 0, 3] = 1.0; Fm[..., 0, 1] = -nu[:, :M]; Fm[..., 1, 2] = -1.0
        Fm[..., 2, :] = -(Phi[..., 3, :] - nu[:, 1:, None] * Phi[..., 1, :])
        Fm[..., 3, :] = Phi[..., 2, :]
        k = np.linalg.solve(Dm.swapaxes(-1, -2), Fm.swapaxes(-1, -2)).swapaxes(-1, -2)
        return 0.5 * (k + k.swapaxes(-1, -2))

    @classmethod
    def _interior_count(cls, Phi: np.ndarray, nu: np.ndarray) -> np.ndarray:
        """Negative eigenvalues of the segments' assembled stiffness on the interior nodes (both ends clamped).

        By the Wittrick-Williams theorem on the member itself (segments with no clamped-clamped
        frequency below omega) this is the member's J0. The interior nodes are condensed one at a
        time (block LDL^T: Sylvester's inertia of the 2x2 pivots); where a pivot is too close to
        singular to trust its sign, the interior block's eigenvalues are counted instead.
        """
        k = cls._segment_stiffness(Phi, nu)
        m, M = k.shape[:2]
        J0 = np.zeros(m, dtype=int)
        doubt = np.zeros(m, dtype=bool)
        S = k[:, 0, 2:, 2:].copy()  # condensed stiffness at the current node (node 0 clamped)
        for j in range(1, M):
            e = k[:, j]
            D = S + e[:, :2, :2]
            neg, _ = _inertia_2x2(D)
            det = D[:, 0, 0] * D[:, 1, 1] - D[:, 0, 1] * D[:, 1, 0]
            doubt |= np.abs(det) <= 1e-9 * np.abs(D).max(axis=(1, 2)) ** 2
            J0 += neg
            Dinv = np.linalg.inv(np.where(doubt[:, None, None], np.eye(2), D))
            Bq = e[:, :2, 2:]
            S = e[:, 2:, 2:] - Bq.swapaxes(1, 2) @ Dinv @ Bq
        if doubt.any() and M > 1:
            n = 2 * (M + 1)
            A = np.zeros((int(doubt.sum()), n, n))
            for j in range(M):
                A[:, 2 * j:2 * j + 4, 2 * j:2 * j + 4] += k[doubt, j]
            J0[doubt] = np.count_nonzero(np.linalg.eigvalsh(A[:, 2:-2, 2:-2]) < 0.0, axis=1)
        return J0
