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

import functools
import math

import numpy as np

from ._validation import check_finite, check_positive
from .parameters import ArmParameters

__all__ = ["PreloadedBendingMember", "CoupledBendingTorsionMember", "SERIES_LIMIT", "SEGMENT_LIMIT", "PRELOAD_LIMIT",
           "COUPLED_SERIES_LIMIT", "COUPLING_LIMIT", "poly_shift", "MAX_GRAVITY", "link_preloads"]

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


def _series_coefficients_poly(c: np.ndarray, q: np.ndarray, n_terms: int) -> np.ndarray:
    """As :func:`_series_coefficients` for a polynomial preload: ``w'''' = (P(z) w')' + q w``, ``P = sum_j c_j z^j``.

    ``c`` has shape S + (J,) (ascending coefficients in z), ``q`` broadcasts to S. The coefficient of
    z^n in ``(P w')'`` is ``sum_j c_j (n + 1)(n + 2 - j) a_(n+2-j)``, so
    ``a_(n+4) (n+1)(n+2)(n+3)(n+4) = sum_j c_j (n+1)(n+2-j) a_(n+2-j) + q a_n`` (j <= n + 1); with J <= 2
    this is :func:`_series_coefficients`' recurrence. Returns S + (4, n_terms).
    """
    c = np.asarray(c, dtype=float)
    shape = c.shape[:-1]
    J = c.shape[-1]
    q = np.broadcast_to(q, shape)[..., None]
    cj = [c[..., j, None] for j in range(J)]
    a = np.zeros(shape + (4, n_terms))
    for i in range(4):
        a[..., i, i] = 1.0 / math.factorial(i)
    for n in range(n_terms - 4):
        acc = q * a[..., n]
        for j in range(min(J, n + 2)):
            acc = acc + cj[j] * ((n + 1) * (n + 2 - j)) * a[..., n + 2 - j]
        a[..., n + 4] = acc / ((n + 1) * (n + 2) * (n + 3) * (n + 4))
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


def _godunov_march(Phi: np.ndarray, g: np.ndarray, p: np.ndarray, ell: np.ndarray) -> np.ndarray:
    """The bounded basis' node states from the segments' transfer matrices (Godunov-Conte), any state size n.

    ``Phi`` (m, M, n, n): each segment's transfer matrix; at x = 0 the n - 1 prescribed functions ``p``
    (m, n, n - 1) and the unit growing direction ``g`` (m, n); ``ell`` (m, n): the growing component at
    x = L. The march keeps g normalized and the others orthogonal
    to it, then the backward sweep fixes the n-th function by ``ell y(L) = 1`` with the others' growing
    content at L removed. Returns the node states (m, M + 1, n state, n function).
    """
    m, M = Phi.shape[:2]
    n, k = p.shape[1], p.shape[2]
    G = np.empty((m, M + 1, n)); Pm = np.empty((m, M + 1, n, k))
    mu = np.empty((m, M, k)); nrm = np.empty((m, M))
    G[:, 0], Pm[:, 0] = g, p
    for j in range(M):
        gn = np.einsum("mdi,mi->md", Phi[:, j], g)
        nrm[:, j] = np.linalg.norm(gn, axis=1)
        g = gn / nrm[:, j, None]
        pn = np.einsum("mdi,mik->mdk", Phi[:, j], p)
        mu[:, j] = np.einsum("md,mdk->mk", g, pn)
        p = pn - g[:, :, None] * mu[:, j, None, :]
        G[:, j + 1], Pm[:, j + 1] = g, p
    lg = np.einsum("md,md->m", ell, g)
    tau = np.empty((m, M + 1, n))
    tau[:, M, :k] = -np.einsum("md,mdk->mk", ell, p) / lg[:, None]
    tau[:, M, k] = 1.0 / lg
    for j in range(M - 1, -1, -1):
        t = tau[:, j + 1].copy()
        t[:, :k] -= mu[:, j]
        tau[:, j] = t / nrm[:, j, None]
    Y = G[:, :, :, None] * tau[:, :, None, :]
    Y[..., :k] += Pm
    return Y


class PreloadedBendingMember:
    """A bending member with the axial preload ``N(x) = N0 + N1 x`` (or any polynomial): exact bases, stiffness, J0.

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
    N0 : float, optional
        Axial force at x = 0 [N], tension positive (required unless ``N`` is given).
    N1 : float, optional
        Its slope dN/dx [N/m] (a link's own weight gives ``rho g cos``).
    N : sequence of float, optional
        Instead of N0, N1: the preload as ascending polynomial coefficients in x [N, N/m, N/m^2, ...]
        of any degree (the local series carry polynomial coefficients exactly; a linear N goes through
        the (N0, N1) arithmetic).

    Raises
    ------
    ValueError
        For a non-positive EI, rho or L, a non-finite preload, both or neither of N0 and N, or
        ``max|N| L^2 / EI`` above :data:`PRELOAD_LIMIT` (near buckling; the count's bound is proven
        below it).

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

    def __init__(self, EI: float, rho: float, L: float, *, N0: float | None = None, N1: float = 0.0, N=None):
        for name, v in (("EI", EI), ("rho", rho), ("L", L)):
            check_positive(name, v)
        self.EI, self.rho, self.L = float(EI), float(rho), float(L)
        if (N0 is None) == (N is None):
            raise ValueError(f"give the preload either as N0 (and N1) or as N coefficients, got N0 = {N0!r}, N = {N!r}")
        if N is not None:
            c = np.atleast_1d(np.asarray(N, dtype=float))
            if c.ndim != 1 or c.size == 0 or not np.all(np.isfinite(c)):
                raise ValueError(f"N = {N!r} must be a finite 1-D sequence of polynomial coefficients")
            c = np.trim_zeros(c, "b") if np.any(c) else np.zeros(1)
        else:
            check_finite("N0", N0)
            check_finite("N1", N1)
            c = np.array([float(N0), float(N1)])
        #: ascending polynomial coefficients of N(x) [N, N/m, ...]
        self.Nc = c
        self._linear = c.size <= 2
        self.N0 = float(c[0])
        self.N1 = float(c[1]) if c.size > 1 else 0.0
        if self._linear:
            self.NL = self.N0 + self.N1 * self.L
            n_max = max(abs(self.N0), abs(self.NL))
        else:
            self.NL = float(np.polynomial.polynomial.polyval(self.L, c))
            n_max = float(np.abs(np.polynomial.polynomial.polyval(np.linspace(0.0, self.L, 201), c)).max())
        ratio = n_max * self.L**2 / self.EI
        if ratio > PRELOAD_LIMIT:
            raise ValueError(
                f"the axial preload is too large: max|N| L^2 / EI = {ratio:.6g} (max|N| = {n_max:.6g} N, "
                f"L = {self.L:g} m, EI = {self.EI:g} N m^2) must be <= {PRELOAD_LIMIT:g}, about 80 % of the "
                "cantilever's buckling load")
        self._a = (self.rho / self.EI) ** 0.25

    # ------------------------------------------------------------------ helpers
    def N(self, x) -> np.ndarray:
        """The axial force ``N0 + N1 x`` (or the polynomial ``N``) [N] at points x [m]."""
        if self._linear:
            return self.N0 + self.N1 * np.asarray(x, dtype=float)
        return np.polynomial.polynomial.polyval(np.asarray(x, dtype=float), self.Nc)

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
        if self._linear:
            return _series_coefficients(np.full(lam.shape, self.N0 * L**2 / EI), self.N1 * L**3 / EI, (lam * L) ** 4,
                                        _N_SERIES)
        cz = self.Nc * L ** (np.arange(self.Nc.size) + 2.0) / EI
        return _series_coefficients_poly(np.broadcast_to(cz, lam.shape + cz.shape), (lam * L) ** 4, _N_SERIES)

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
        if self._linear:
            beta = self.N1 / (EI * lam**3)
            a = _series_coefficients(nu[:, :M], beta[:, None], 1.0, _N_LOCAL)
        else:  # N(x0 + z / lambda) / (EI lambda^2), in z, on each segment
            s = np.broadcast_to((1.0 / lam)[:, None], (lam.size, M))
            cz = poly_shift(self.Nc, np.broadcast_to(xn[None, :M], (lam.size, M)), s) * (s**2 / EI)[..., None]
            a = _series_coefficients_poly(cz, 1.0, _N_LOCAL)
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
        V0 = self._exp_states(nu[:, 0])
        VL = self._exp_states(nu[:, M])
        ell_L = np.linalg.inv(VL)[:, 3, :]  # c_grow at L
        # at x = 0: y0 = p0 + t g0 with p0 = V0[:, :, :3] (c = e_k), g0 along exp(a z) (null space of c_cos, c_sin, c_dec)
        g = V0[:, :, 3] / np.linalg.norm(V0[:, :, 3], axis=1, keepdims=True)
        p = V0[:, :, :3].copy()
        # at x = L: ell_L (p + t g) = s, s = (0, 0, 0, 1)
        return _godunov_march(Phi, g, p, ell_L), a, Phi, nu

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


# ====================================================================== the coupled bending-torsion member
#: lambda L (and kappa L) at or below which :class:`CoupledBendingTorsionMember` uses its series basis.
COUPLED_SERIES_LIMIT = (2.5, 1.25)
#: Largest ``(max|p| + max|q| + L max|r|)^2 L^2 / (EI GJ)`` accepted (the coupling's bound on J0 holds below it).
COUPLING_LIMIT = 4.8
_N_CSERIES = 60  # terms of the member-long coupled series (z <= 1)
_N_CLOCAL = 36   # terms of a segment's coupled series (z <= 1.25)


def poly_shift(c: np.ndarray, x0: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Coefficients in z of ``P(x0 + s z)`` for ``P(x) = sum c_i x^i``; x0, s broadcast (shape S): S + (len(c),)."""
    c = np.asarray(c, dtype=float)
    n = c.size
    x0 = np.asarray(x0, dtype=float)[..., None]
    s = np.asarray(s, dtype=float)[..., None]
    shape = np.broadcast_shapes(x0.shape[:-1], s.shape[:-1])
    if n <= 3:
        out = np.zeros(shape + (n,))
        for i in range(n):  # c_i (x0 + s z)^i = c_i sum_j C(i, j) x0^(i-j) s^j z^j
            for j in range(i + 1):
                out[..., j] += c[i] * math.comb(i, j) * x0[..., 0] ** (i - j) * s[..., 0] ** j
        return out
    # higher degree: sum_i c_i C(i, j) x0^(i-j), one contraction over i for every j, times s^j
    B = _binomial_table(n) * c[:, None]                       # B[i, j] = c_i C(i, j)
    X = x0 ** np.arange(n)                                     # S + (n,)
    idx = np.arange(n)[:, None] - np.arange(n)[None, :]        # i - j
    Xs = np.where(idx >= 0, X[..., np.clip(idx, 0, None)], 0.0)  # S + (n, n)
    out = np.einsum("...ij,ij->...j", Xs, B)
    return np.broadcast_to(out, shape + (n,)) * s ** np.arange(n)


@functools.lru_cache(maxsize=None)
def _binomial_table(n: int) -> np.ndarray:
    """``C(i, j)`` for i, j < n (0 above the diagonal)."""
    return np.array([[math.comb(i, j) if j <= i else 0 for j in range(n)] for i in range(n)], dtype=float)


def _poly_der(c: np.ndarray) -> np.ndarray:
    c = np.asarray(c, dtype=float)
    return c[1:] * np.arange(1, c.size) if c.size > 1 else np.zeros(1)


def _poly_val(c: np.ndarray, x) -> np.ndarray:
    return np.polynomial.polynomial.polyval(np.asarray(x, dtype=float), np.asarray(c, dtype=float))


class CoupledBendingTorsionMember:
    """Out-of-plane bending y and twist T of a link coupled by polynomial terms: exact bases, dynamic stiffness, J0.

    The energy on ``0 <= x <= L`` (all coefficient functions polynomials in x, given as ascending
    coefficient sequences)::

        U = 1/2 int [EI y''^2 + GJ T'^2 + N y'^2] + int [p T y'' + q T' y' + r T y']
        K = 1/2 int [rho y_t^2 + b T_t^2]

    (the weights' in-plane moment M and shear V give ``p = M/2, q = -M/2, r = -V/2``; a curved
    reference of in-plane curvature k0 adds ``p = -EI k0, q = GJ k0``: docs/model.md 12.3, 12.4).
    The harmonic field equations, with ``a = p - q``::

        EI y'''' - (N y')' + (p T)'' - (q T' + r T)' = rho w^2 y
        -GJ T'' + a y'' + (r - q') y' = b w^2 T

    and the end forces conjugate to ``(y, y', T)``: ``S = EI y''' - N y' + p' T + a T' - r T`` (the
    shear), ``G = EI y'' + p T`` (the moment), ``Q = GJ T' + q y'`` (the torque), entering
    ``[-S dy + G dy' + Q dT]_0^L``. With ``p = q = r = 0`` the bending part is
    :class:`PreloadedBendingMember`'s and the twist is the torsion rod's.

    The six basis functions (state ``(y, y', y'', y''', T, T')``):

    - *series* (``lambda L <= 2.5`` and ``kappa L <= 1.25``, :data:`COUPLED_SERIES_LIMIT`): the
      Cauchy solutions with unit initial data at x = 0, one power series over the member (the
      system has polynomial coefficients, so the series is entire; summed to round-off);
    - *bounded* (above): the member cut into M = 2^n segments with ``max(lambda, kappa) h <= 1.25``,
      each segment's exact transfer matrix from its local series; functions 1..5 start with the
      state components 2..6 (scaled) equal to the unit vectors and carry no growing content at
      x = L, function 6 is the solution decaying from x = L (unit growing component there). The
      growing direction is that of the frozen-coefficient system at each end; the two-point
      problems are solved by the same Godunov-Conte march as :class:`PreloadedBendingMember`'s.

    J0 (clamped-clamped frequencies below omega) is the negative-eigenvalue count of the segments'
    assembled dynamic stiffness on the interior nodes (Wittrick-Williams on the member itself);
    each segment (and, in the series range, the member) has no clamped-clamped frequency below
    omega: on a clamped-clamped segment of length h <= L, Wirtinger's inequality bounds the
    coupling by ``beta |y''| |T'|`` with ``beta^2 <= c EI GJ / pi^2``,
    ``c = (max|p| + max|q| + L max|r|)^2 L^2 / (EI GJ) <= 4.8`` (:data:`COUPLING_LIMIT`), so
    ``beta <= 0.7 sqrt(EI GJ)``; with ``max|N| L^2 / EI <= 2`` the strain energy is at least
    ``1/2 [0.097 EI |y''|^2 + 0.3 GJ |T'|^2]``, and the Rayleigh quotient at least
    ``min(48.8 EI / (rho h^4), 2.96 GJ / (b h^2))``: above ``omega^2`` while ``lambda h <= 2.5`` and
    ``kappa h <= 1.25``.

    Parameters
    ----------
    EI, GJ : float
        Bending and torsional rigidity [N m^2], > 0.
    rho, b : float
        Mass per length [kg/m] and polar inertia per length [kg m], > 0.
    L : float
        Length [m], > 0.
    N, p, q, r : sequence of float
        Ascending polynomial coefficients in x [SI]: the axial force N (tension positive) and the
        coupling coefficients.

    Raises
    ------
    ValueError
        For a non-positive rigidity, inertia or length, non-finite coefficients, or a preload /
        coupling beyond :data:`PRELOAD_LIMIT` / :data:`COUPLING_LIMIT`.

    Examples
    --------
    >>> m = CoupledBendingTorsionMember(24.4, 17.23, 0.44, 1.7e-6, 0.52, N=[0.0], p=[6.1, -11.7, 5.6],
    ...                                 q=[-6.1, 11.7, -5.6], r=[5.9, -1.1])
    >>> K, J0 = m.dynamic_stiffness(np.array([1.0, 3000.0]))
    >>> K.shape, bool(np.allclose(K, K.transpose(0, 2, 1), rtol=1e-10, atol=1e-9 * np.abs(K).max()))
    ((2, 6, 6), True)
    """

    def __init__(self, EI: float, GJ: float, rho: float, b: float, L: float, *, N, p, q, r):
        for name, v in (("EI", EI), ("GJ", GJ), ("rho", rho), ("b", b), ("L", L)):
            check_positive(name, v)
        self.EI, self.GJ, self.rho, self.b, self.L = float(EI), float(GJ), float(rho), float(b), float(L)
        polys = {}
        for name, c in (("N", N), ("p", p), ("q", q), ("r", r)):
            c = np.atleast_1d(np.asarray(c, dtype=float))
            if c.ndim != 1 or not np.all(np.isfinite(c)):
                raise ValueError(f"{name} = {c!r} must be a finite 1-D sequence of polynomial coefficients")
            polys[name] = c
        self.Nc, self.pc, self.qc, self.rc = polys["N"], polys["p"], polys["q"], polys["r"]
        xs = np.linspace(0.0, self.L, 201)
        n_max = float(np.abs(_poly_val(self.Nc, xs)).max())
        ratio = n_max * self.L**2 / self.EI
        if ratio > PRELOAD_LIMIT:
            raise ValueError(f"the axial preload is too large: max|N| L^2 / EI = {ratio:.6g} must be <= {PRELOAD_LIMIT:g}")
        cpl = (float(np.abs(_poly_val(self.pc, xs)).max()) + float(np.abs(_poly_val(self.qc, xs)).max())
               + self.L * float(np.abs(_poly_val(self.rc, xs)).max())) ** 2 * self.L**2 / (self.EI * self.GJ)
        if cpl > COUPLING_LIMIT:
            raise ValueError(f"the coupling is too large: (max|p| + max|q| + L max|r|)^2 L^2 / (EI GJ) = {cpl:.6g} "
                             f"must be <= {COUPLING_LIMIT:g}")
        self._a = (self.rho / self.EI) ** 0.25
        self._at = math.sqrt(self.b / self.GJ)
        # derived polynomials of the field equations
        pd, qd = _poly_der(self.pc), _poly_der(self.qc)
        self._ac = np.polynomial.polynomial.polysub(self.pc, self.qc)
        self._tc1 = np.polynomial.polynomial.polysub(self.rc, qd)              # r - q'
        self._yt0 = np.polynomial.polynomial.polysub(_poly_der(pd), _poly_der(self.rc))  # p'' - r'
        self._yt1 = np.polynomial.polynomial.polysub(np.polynomial.polynomial.polysub(2.0 * pd, qd), self.rc)  # 2p' - q' - r
        self._Nd = _poly_der(self.Nc)
        self._pd = pd

    # ------------------------------------------------------------------ helpers
    def N(self, x) -> np.ndarray:
        """Axial force [N] at x [m]."""
        return _poly_val(self.Nc, x)

    def coupling(self, x) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(p, q, r)`` at x [m]."""
        return _poly_val(self.pc, x), _poly_val(self.qc, x), _poly_val(self.rc, x)

    def wavenumbers(self, omega) -> tuple[np.ndarray, np.ndarray]:
        """``(lambda, kappa)``: the unloaded member's bending and torsion wavenumbers [1/m]."""
        w = np.abs(np.asarray(omega, dtype=float))
        return self._a * np.sqrt(w), self._at * w

    def series_mask(self, omega) -> np.ndarray:
        """Basis choice per omega: True (series) where ``lambda L <= 2.5`` and ``kappa L <= 1.25``."""
        lam, kap = self.wavenumbers(omega)
        return (lam * self.L <= COUPLED_SERIES_LIMIT[0]) & (kap * self.L <= COUPLED_SERIES_LIMIT[1])

    def _scale(self, omega) -> np.ndarray:
        lam, kap = self.wavenumbers(omega)
        return 1.0 / np.maximum(np.maximum(lam, kap), 1e-300)

    def _n_segments(self, omega) -> np.ndarray:
        lam, kap = self.wavenumbers(omega)
        r = np.maximum(np.maximum(lam, kap) * self.L / SEGMENT_LIMIT, 1.0)
        return (2.0 ** np.ceil(np.log2(r) - 1e-12)).astype(int)

    # ------------------------------------------------------------------ local series
    def _local_coefficients(self, x0: np.ndarray, s: np.ndarray, omega: np.ndarray):
        """Dimensionless polynomial coefficients in z (x = x0 + s z) of the equations, each S + (deg+1,)."""
        EI, GJ = self.EI, self.GJ
        sh = lambda c: poly_shift(c, x0, s)  # noqa: E731
        s_ = np.asarray(s, dtype=float)[..., None]
        w2 = (np.asarray(omega, dtype=float) ** 2)[..., None]
        shape = np.broadcast_shapes(np.shape(x0), np.shape(s), np.shape(omega))
        s_ = np.broadcast_to(s_, shape + (1,))
        w2 = np.broadcast_to(w2, shape + (1,))
        x0 = np.broadcast_to(x0, shape)
        return {
            "T2": sh(self._ac) * s_ / GJ, "T1": sh(self._tc1) * s_**2 / GJ, "T0": -self.b * w2 * s_**2 / GJ,
            "Y2": sh(self.Nc) * s_**2 / EI, "Y1": sh(self._Nd) * s_**3 / EI,
            "YT0": -sh(self._yt0) * s_**3 / EI, "YT1": -sh(self._yt1) * s_**2 / EI, "YT2": -sh(self._ac) * s_ / EI,
            "Y0": self.rho * w2 * s_**4 / EI,
        }

    @staticmethod
    def _series(cf: dict, n_terms: int) -> tuple[np.ndarray, np.ndarray]:
        """Series of the six Cauchy solutions in the scaled state u = (Y, Y_z, Y_zz, Y_zzz, T, T_z), Y = y/s.

        Returns (A, C), each S + (6, n_terms): coefficients of Y and T in z^k per solution.
        """
        shape = cf["Y0"].shape[:-1]
        A = np.zeros(shape + (6, n_terms)); Cc = np.zeros(shape + (6, n_terms))
        A[..., 0, 0] = 1.0; A[..., 1, 1] = 1.0; A[..., 2, 2] = 0.5; A[..., 3, 3] = 1.0 / 6.0
        Cc[..., 4, 0] = 1.0; Cc[..., 5, 1] = 1.0
        co = {k: v[..., None, :] for k, v in cf.items()}  # broadcast over the solution axis
        Y1 = lambda j: (j + 1) * A[..., j + 1]  # noqa: E731
        Y2 = lambda j: (j + 1) * (j + 2) * A[..., j + 2]  # noqa: E731
        T1 = lambda j: (j + 1) * Cc[..., j + 1]  # noqa: E731
        T2 = lambda j: (j + 1) * (j + 2) * Cc[..., j + 2]  # noqa: E731

        def conv(c, f, k):
            out = 0.0
            for i in range(min(c.shape[-1], k + 1)):
                ci = c[..., i]
                if np.any(ci):
                    out = out + ci * f(k - i)
            return out

        if max(v.shape[-1] for v in cf.values()) <= 3:   # low degree: the term-by-term loop is cheaper
            for k in range(n_terms - 4):
                if k + 2 < n_terms and k + 2 >= 2:
                    Cc[..., k + 2] = (conv(co["T2"], Y2, k) + conv(co["T1"], Y1, k)
                                      + co["T0"][..., 0] * Cc[..., k]) / ((k + 1) * (k + 2))
                A[..., k + 4] = (conv(co["Y2"], Y2, k) + conv(co["Y1"], Y1, k)
                                 + conv(co["YT0"], lambda j: Cc[..., j], k) + conv(co["YT1"], T1, k)
                                 + conv(co["YT2"], T2, k) + co["Y0"][..., 0] * A[..., k]) / (
                    (k + 1) * (k + 2) * (k + 3) * (k + 4))
            for k in range(n_terms - 4, n_terms - 2):
                Cc[..., k + 2] = (conv(co["T2"], Y2, k) + conv(co["T1"], Y1, k) + co["T0"][..., 0] * Cc[..., k]) / (
                    (k + 1) * (k + 2)) if k + 2 < n_terms else 0.0
            return A, Cc
        # higher degree (the sagged links): the convolutions of each recurrence as one windowed product
        # with the reversed, zero-padded coefficients; the sequences F = (DY2, DY1, Cc, DT1, DT2),
        # DY2[j] = (j+1)(j+2) A[j+2], DY1[j] = (j+1) A[j+1], DT1[j] = (j+1) Cc[j+1], DT2[j] = (j+1)(j+2) Cc[j+2],
        # are kept as they fill
        names = ("Y2", "Y1", "YT0", "YT1", "YT2")
        Jm = max(cf[k].shape[-1] for k in names + ("T2", "T1"))

        def padded_rev(k):
            v = cf[k][..., ::-1]
            return np.concatenate([np.zeros(v.shape[:-1] + (Jm - v.shape[-1],)), v], axis=-1)

        RY = np.stack([padded_rev(k) for k in names], axis=-2)             # S + (5, Jm)
        RT = np.stack([padded_rev(k) for k in ("T2", "T1")], axis=-2)      # S + (2, Jm)
        F = np.zeros(shape + (5, 6, n_terms))
        for j in range(2):
            F[..., 0, :, j] = (j + 1) * (j + 2) * A[..., j + 2]
        for j in range(3):
            F[..., 1, :, j] = (j + 1) * A[..., j + 1]
        F[..., 2, :, :2] = Cc[..., :2]
        F[..., 3, :, 0] = Cc[..., 1]
        y0, t0 = co["Y0"][..., 0], co["T0"][..., 0]
        for k in range(n_terms - 2):
            m = min(Jm, k + 1)
            w = F[..., :, :, k - m + 1:k + 1]                                   # S + (5, 6, m)
            Cc[..., k + 2] = (np.einsum("...psk,...pk->...s", w[..., :2, :, :], RT[..., Jm - m:])
                              + t0 * Cc[..., k]) / ((k + 1) * (k + 2))
            F[..., 2, :, k + 2] = Cc[..., k + 2]
            F[..., 4, :, k] = (k + 1) * (k + 2) * Cc[..., k + 2]
            if k + 1 < n_terms:
                F[..., 3, :, k + 1] = (k + 2) * Cc[..., k + 2]
            if k + 4 < n_terms:
                w = F[..., :, :, k - m + 1:k + 1]
                A[..., k + 4] = (np.einsum("...psk,...pk->...s", w, RY[..., Jm - m:]) + y0 * A[..., k]) / (
                    (k + 1) * (k + 2) * (k + 3) * (k + 4))
                if k + 2 < n_terms:
                    F[..., 0, :, k + 2] = (k + 3) * (k + 4) * A[..., k + 4]
                F[..., 1, :, k + 3] = (k + 4) * A[..., k + 4]
        return A, Cc

    @staticmethod
    def _series_state(A: np.ndarray, Cc: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Scaled state u(z) (..., 6 state, 6 solution) from series (..., 6, K); z has shape (...)."""
        K = A.shape[-1]
        z = np.asarray(z, dtype=float)[..., None]
        k = np.arange(K)
        out = np.empty(np.broadcast_shapes(A.shape[:-2], z.shape[:-1]) + (6, 6))
        ff = _FF_C.get(K)
        if ff is None:
            ff = _falling(K, 4)
        zk = z ** k
        for d in range(4):
            out[..., d, :] = np.einsum("...ik,...k->...i", A[..., :, d:] * ff[d, d:], zk[..., :K - d])
        for d in range(2):
            out[..., 4 + d, :] = np.einsum("...ik,...k->...i", Cc[..., :, d:] * ff[d, d:], zk[..., :K - d])
        return out

    def _system_matrix(self, cf: dict) -> np.ndarray:
        """Frozen-coefficient matrix of ``u_z = A u`` at z = 0 (..., 6, 6)."""
        c0 = {k: v[..., 0] for k, v in cf.items()}
        shape = c0["Y0"].shape
        A = np.zeros(shape + (6, 6))
        A[..., 0, 1] = A[..., 1, 2] = A[..., 2, 3] = A[..., 4, 5] = 1.0
        # T_zz = T2 u2 + T1 u1 + T0 u4
        A[..., 5, 2], A[..., 5, 1], A[..., 5, 4] = c0["T2"], c0["T1"], c0["T0"]
        A[..., 3, 2] = c0["Y2"] + c0["YT2"] * c0["T2"]
        A[..., 3, 1] = c0["Y1"] + c0["YT2"] * c0["T1"]
        A[..., 3, 4] = c0["YT0"] + c0["YT2"] * c0["T0"]
        A[..., 3, 5] = c0["YT1"]
        A[..., 3, 0] = c0["Y0"]
        return A

    def _phys(self, s: np.ndarray) -> np.ndarray:
        """``diag(s, 1, 1/s, 1/s^2, 1, 1/s)`` (physical state = D u), shape s.shape + (6,)."""
        s = np.asarray(s, dtype=float)[..., None]
        one = np.ones_like(s)
        return np.concatenate([s, one, 1 / s, 1 / s**2, one, 1 / s], axis=-1)

    # ------------------------------------------------------------------ the series basis
    def _series_basis_states(self, omega: np.ndarray, x: np.ndarray) -> np.ndarray:
        """(m, p, 6 state, 6 func) physical states of the Cauchy basis (unit physical data at 0)."""
        L = self.L
        s = np.full(omega.shape, L)
        cf = self._local_coefficients(np.zeros(omega.shape), s, omega)
        A, Cc = self._series(cf, _N_CSERIES)
        z = x / L
        U = self._series_state(A[:, None], Cc[:, None], np.broadcast_to(z, (omega.size, x.size)))  # (m,p,6,6)
        D = self._phys(s)  # (m, 6)
        return U * D[:, None, :, None] / D[:, None, None, :]

    # ------------------------------------------------------------------ the bounded basis
    def _segments(self, omega: np.ndarray, M: int):
        h = self.L / M
        s = self._scale(omega)  # (m,)
        xn = h * np.arange(M)
        cf = self._local_coefficients(xn[None, :], s[:, None], omega[:, None])  # (m, M, deg)
        A, Cc = self._series(cf, _N_CLOCAL)
        zh = np.broadcast_to((h / s)[:, None], (omega.size, M))
        Phi = self._series_state(A, Cc, zh)  # (m, M, 6, 6)
        return s, A, Cc, Phi, cf

    def _bounded_states(self, omega: np.ndarray, M: int):
        s, A, Cc, Phi, cf = self._segments(omega, M)
        m = omega.size
        cf0 = self._local_coefficients(np.zeros(m), s, omega)
        cfL = self._local_coefficients(np.full(m, self.L), s, omega)
        ev0, V0 = np.linalg.eig(self._system_matrix(cf0))
        evL, VL = np.linalg.eig(self._system_matrix(cfL))
        i0 = np.argmax(ev0.real, axis=1)
        iL = np.argmax(evL.real, axis=1)
        g = np.real(V0[np.arange(m), :, i0])
        g *= np.sign(g[:, :1] + (g[:, :1] == 0)) / np.linalg.norm(g, axis=1, keepdims=True)
        vL = VL[np.arange(m), :, iL]
        vL = vL / (np.linalg.norm(vL, axis=1, keepdims=True) * np.exp(1j * np.angle(vL[:, :1])))
        VL[np.arange(m), :, iL] = vL
        ell = np.real(np.linalg.inv(VL)[np.arange(m), iL, :])  # growing component at L
        p = np.zeros((m, 6, 5))
        p[:, 1:, :] = np.eye(5)[None]
        return _godunov_march(Phi, g, p, ell), s, A, Cc, Phi, cf

    def _bounded_basis_states(self, omega: np.ndarray, x: np.ndarray) -> np.ndarray:
        out = np.empty((omega.size, x.size, 6, 6))
        for M, rows in _groups(self._n_segments(omega)):
            w = omega[rows]
            Y, s, A, Cc, _, _ = self._bounded_states(w, M)
            h = self.L / M
            seg = np.minimum((x / h).astype(int), M - 1)
            z = (x - h * seg)[None, :] / s[:, None]
            F = self._series_state(A[:, seg], Cc[:, seg], z)  # (mr, p, 6, 6)
            vals = np.einsum("mpdi,mpik->mpdk", F, Y[:, seg])
            out[rows] = vals * self._phys(s)[:, None, :, None]
        return out

    # ------------------------------------------------------------------ public
    def basis(self, omega, x, series) -> np.ndarray:
        """Physical states ``(y, y', y'', y''', T, T')`` of the six basis functions at points x.

        Parameters
        ----------
        omega : array_like, shape (m,)
            Circular frequencies [rad/s] (> 0 where ``series`` is False).
        x : array_like, shape (p,)
            Points, 0 <= x <= L [m].
        series : array_like of bool, shape (m,)
            Basis choice per frequency.

        Returns
        -------
        numpy.ndarray, shape (m, p, 6, 6)
            ``out[i, q, d, k]``: state component d of function k at ``x[q]`` for ``omega[i]``.
        """
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        x = np.atleast_1d(np.asarray(x, dtype=float))
        series = np.broadcast_to(np.asarray(series, dtype=bool), omega.shape)
        out = np.empty((omega.size, x.size, 6, 6))
        if series.any():
            out[series] = self._series_basis_states(omega[series], x)
        if not series.all():
            out[~series] = self._bounded_basis_states(omega[~series], x)
        return out

    def end_values(self, omega, series) -> np.ndarray:
        """Basis states at both ends, shape (m, 2, 6, 6) (end, state component, function)."""
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        series = np.broadcast_to(np.asarray(series, dtype=bool), omega.shape)
        out = np.empty((omega.size, 2, 6, 6))
        if series.any():
            out[series] = self._series_basis_states(omega[series], np.array([0.0, self.L]))
        if not series.all():
            rows_b = np.flatnonzero(~series)
            for M, r in _groups(self._n_segments(omega[rows_b])):
                rows = rows_b[r]
                Y, s, *_ = self._bounded_states(omega[rows], M)
                D = self._phys(s)[:, None, :, None]
                out[rows] = np.stack([Y[:, 0], Y[:, -1]], axis=1) * D
        return out

    def end_forces(self, B: np.ndarray) -> np.ndarray:
        """``(S, G, Q)`` at both ends from end states B (m, 2, 6, n): shape (m, 2, 3, n)."""
        out = np.empty(B.shape[:2] + (3,) + B.shape[3:])
        for e, x in enumerate((0.0, self.L)):
            st = B[:, e]
            N, (p, q, r) = self.N(x), self.coupling(x)
            pd, a = _poly_val(self._pd, x), p - q
            out[:, e, 0] = self.EI * st[:, 3] - N * st[:, 1] + pd * st[:, 4] + a * st[:, 5] - r * st[:, 4]
            out[:, e, 1] = self.EI * st[:, 2] + p * st[:, 4]
            out[:, e, 2] = self.GJ * st[:, 5] + q * st[:, 1]
        return out

    def dynamic_stiffness(self, omega) -> tuple[np.ndarray, np.ndarray]:
        """Exact dynamic stiffness on ``(y(0), y'(0), T(0), y(L), y'(L), T(L))`` and the clamped count J0.

        Returns
        -------
        K : numpy.ndarray, shape (m, 6, 6)
            Symmetric (the forces ``(S(0), -G(0), -Q(0), -S(L), G(L), Q(L))`` times the inverse of
            the end displacements); poles at the member's clamped-clamped frequencies.
        J0 : numpy.ndarray of int, shape (m,)
        """
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        series = self.series_mask(omega)
        B = self.end_values(omega, series)
        F = self.end_forces(B)
        D = np.stack([B[:, 0, 0], B[:, 0, 1], B[:, 0, 4], B[:, 1, 0], B[:, 1, 1], B[:, 1, 4]], axis=1)
        Fm = np.stack([F[:, 0, 0], -F[:, 0, 1], -F[:, 0, 2], -F[:, 1, 0], F[:, 1, 1], F[:, 1, 2]], axis=1)
        K = np.linalg.solve(D.transpose(0, 2, 1), Fm.transpose(0, 2, 1)).transpose(0, 2, 1)
        J0 = np.zeros(omega.size, dtype=int)
        if not series.all():
            rows_b = np.flatnonzero(~series)
            for M, r in _groups(self._n_segments(omega[rows_b])):
                rows = rows_b[r]
                if M > 1:
                    J0[rows] = self._interior_count(omega[rows], M)
        return 0.5 * (K + K.transpose(0, 2, 1)), J0

    def clamped_count(self, omega) -> np.ndarray:
        """J0: the member's clamped-clamped natural frequencies strictly below each omega."""
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        J0 = np.zeros(omega.size, dtype=int)
        series = self.series_mask(omega)
        rows_b = np.flatnonzero(~series)
        for M, r in _groups(self._n_segments(omega[rows_b])):
            if M > 1:
                J0[rows_b[r]] = self._interior_count(omega[rows_b[r]], M)
        return J0

    def _segment_stiffness(self, omega: np.ndarray, M: int) -> np.ndarray:
        """Scaled exact dynamic stiffness of each segment on (Y, y', T) at its two nodes, (m, M, 6, 6)."""
        s, _, _, Phi, cf = self._segments(omega, M)
        m = omega.size
        h = self.L / M
        EI = self.EI

        def forces(u, x):  # (S s^2, G s, Q s) / EI from scaled states u (m, M, 6, 6), x (M,)
            N, (p, q, r) = self.N(x), self.coupling(x)
            pd = _poly_val(self._pd, x)
            ss = s[:, None, None]
            Sx = (u[..., 3, :] - (N * 1.0)[None, :, None] * ss**2 / EI * u[..., 1, :]
                  + ((pd - r)[None, :, None] * ss**2 / EI) * u[..., 4, :] + ((p - q)[None, :, None] * ss / EI) * u[..., 5, :])
            Gx = u[..., 2, :] + (p[None, :, None] * ss / EI) * u[..., 4, :]
            Qx = (self.GJ / EI) * u[..., 5, :] + (q[None, :, None] * ss / EI) * u[..., 1, :]
            return Sx, Gx, Qx

        I6 = np.broadcast_to(np.eye(6), (m, M, 6, 6))
        xl, xr = h * np.arange(M), h * np.arange(1, M + 1)
        S0, G0, Q0 = forces(I6, xl)
        S1, G1, Q1 = forces(Phi, xr)
        Dm = np.stack([I6[..., 0, :], I6[..., 1, :], I6[..., 4, :], Phi[..., 0, :], Phi[..., 1, :], Phi[..., 4, :]], axis=-2)
        Fm = np.stack([S0, -G0, -Q0, -S1, G1, Q1], axis=-2)
        k = np.linalg.solve(Dm.swapaxes(-1, -2), Fm.swapaxes(-1, -2)).swapaxes(-1, -2)
        return 0.5 * (k + k.swapaxes(-1, -2))

    def _interior_count(self, omega: np.ndarray, M: int) -> np.ndarray:
        """Negative eigenvalues of the segments' assembled stiffness on the interior nodes (block LDL^T, 3x3 pivots)."""
        k = self._segment_stiffness(omega, M)
        m = omega.size
        J0 = np.zeros(m, dtype=int)
        doubt = np.zeros(m, dtype=bool)
        S = k[:, 0, 3:, 3:].copy()
        for j in range(1, M):
            e = k[:, j]
            D = S + e[:, :3, :3]
            ev = np.linalg.eigvalsh(D)
            doubt |= np.abs(ev).min(axis=1) <= 1e-10 * np.abs(ev).max(axis=1)
            J0 += np.count_nonzero(ev < 0.0, axis=1)
            Dinv = np.linalg.inv(np.where(doubt[:, None, None], np.eye(3), D))
            Bq = e[:, :3, 3:]
            S = e[:, 3:, 3:] - Bq.swapaxes(1, 2) @ Dinv @ Bq
        if doubt.any():
            n = 3 * (M + 1)
            Afull = np.zeros((int(doubt.sum()), n, n))
            for j in range(M):
                Afull[:, 3 * j:3 * j + 6, 3 * j:3 * j + 6] += k[doubt, j]
            J0[doubt] = np.count_nonzero(np.linalg.eigvalsh(Afull[:, 3:-3, 3:-3]) < 0.0, axis=1)
        return J0


_FF_C = {n: _falling(n, 4) for n in (_N_CSERIES, _N_CLOCAL)}


#: Gravity accepted by :func:`modal.solve_modes` and :func:`modal.solve_vertical_modes` [m/s^2], 0 (off) .. this value.
MAX_GRAVITY = 100.0


def link_preloads(params: ArmParameters, gravity: float, theta2: float, theta3: float):
    """(N0, N1) of links 2 and 3, ``N(x) = N0 + N1 x`` [N, N/m], tension positive (docs/model.md 10.9).

    ``N2(x) = -g cos(theta2) [rho2 (L2 - x) + Mc + rho3 L3 + Mtip]``,
    ``N3(x) = -g cos(theta2 - theta3) [rho3 (L3 - x) + Mtip]`` (theta2 from the upward vertical).
    """
    p, g = params, float(gravity)
    c2, c23 = math.cos(theta2), math.cos(theta2 - theta3)
    n2 = (-g * c2 * (p.rho2 * p.L2 + p.Mc + p.rho3 * p.L3 + p.Mtip), g * c2 * p.rho2)
    n3 = (-g * c23 * (p.rho3 * p.L3 + p.Mtip), g * c23 * p.rho3)
    return n2, n3
