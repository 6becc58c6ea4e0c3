"""Well-conditioned solution bases of the link equations, with their derivatives.

Bending, ``EI phi'''' = rho w^2 phi`` with ``lambda^4 = rho w^2 / EI``, uses one of two bases:

- *series* (``lambda L <= SERIES_LIMIT``): the scaled Krylov functions
  ``B_j(x) = sum_k lambda^(4k) x^(4k+j) / (4k+j)!``, j = 0..3. They are entire in lambda^4,
  reduce to ``1, x, x^2/2, x^3/6`` at w = 0 (so static and rigid-body solutions are exact),
  and satisfy ``B_j' = B_(j-1)``, ``B_0' = lambda^4 B_3``.
- *exponential* (higher modes): ``cos(lambda x), sin(lambda x), exp(-lambda x),
  exp(-lambda (L - x))``, all bounded by 1 on the link, so H stays well conditioned however
  large lambda L grows.

Torsion, ``GJ eta'' = -b w^2 eta`` with ``kappa^2 = b w^2 / GJ``: ``sin(kappa x)/kappa,
cos(kappa x)``, regular as kappa -> 0.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["SERIES_LIMIT", "bending_basis", "bending_end_values", "torsion_basis", "torsion_end_values", "use_series"]

#: lambda*L at or below which the series basis is used.
SERIES_LIMIT = 2.5
_N_TERMS = 8
# _COEF[k, j] = 1 / (4k + j)!
_COEF = np.array([[1.0 / math.factorial(4 * k + j) for j in range(4)] for k in range(_N_TERMS)])


def use_series(lam_L: np.ndarray) -> np.ndarray:
    """Boolean mask: True where the series basis is used for ``lambda * L``.

    >>> use_series(np.array([0.5, 3.0])).tolist()
    [True, False]
    """
    return np.asarray(lam_L) <= SERIES_LIMIT


def bending_basis(lam: np.ndarray, x: np.ndarray, L: float, series: np.ndarray, n_deriv: int = 4) -> np.ndarray:
    """Values of the four bending basis functions and their derivatives.

    Parameters
    ----------
    lam : array_like, shape (m,)
        Wavenumbers lambda [1/m], one per frequency.
    x : array_like, shape (p,)
        Points along the link, 0 <= x <= L [m].
    L : float
        Link length [m] (sets the exponential basis' second decaying function).
    series : array_like of bool, shape (m,)
        Basis choice per frequency (True: series basis).
    n_deriv : int, optional
        Number of derivative orders returned (0 .. n_deriv-1), at most 5.

    Returns
    -------
    numpy.ndarray, shape (m, p, n_deriv, 4)
        ``out[i, q, d, k]`` = d-th x-derivative of basis function k at ``x[q]`` for ``lam[i]``.

    Examples
    --------
    >>> v = bending_basis(np.array([0.0]), np.array([2.0]), 2.0, np.array([True]))
    >>> v[0, 0, 0].tolist()   # 1, x, x^2/2, x^3/6 at w = 0
    [1.0, 2.0, 2.0, 1.3333333333333333]
    """
    lam = np.asarray(lam, dtype=float)
    x = np.asarray(x, dtype=float)
    series = np.asarray(series, dtype=bool)
    out = np.empty((lam.shape[0], x.shape[0], n_deriv, 4))
    if series.any():
        out[series] = _series_basis(lam[series], x, n_deriv)
    if not series.all():
        out[~series] = _exp_basis(lam[~series], x, L, n_deriv)
    return out


# derivative d of the series function j is B_((j - d) mod 4), times lambda^4 where j < d
_SER_IDX = np.array([[(j - d) % 4 for j in range(4)] for d in range(5)])
_SER_L4 = np.array([[j < d for j in range(4)] for d in range(5)])
_SIGN3 = np.array([(-1.0) ** d for d in range(5)])


def _series_basis(lam: np.ndarray, x: np.ndarray, n_deriv: int) -> np.ndarray:
    l4 = (lam**4)[:, None]
    z4 = l4 * x[None, :] ** 4  # (m, p)
    powers = z4[..., None] ** np.arange(_N_TERMS)  # (m, p, K)
    B = (powers @ _COEF) * (x[None, :, None] ** np.arange(4))  # (m, p, 4)
    ser = B[:, :, _SER_IDX[:n_deriv]]  # (m, p, d, 4)
    return np.where(_SER_L4[:n_deriv], l4[:, :, None, None] * ser, ser)


def _exp_basis(lam: np.ndarray, x: np.ndarray, L: float, n_deriv: int) -> np.ndarray:
    lx = lam[:, None] * x[None, :]
    d = np.arange(n_deriv)
    phase = lx[..., None] + 0.5 * np.pi * d  # cos(z + d pi/2) = d-th derivative of cos
    ld = lam[:, None, None] ** d  # (m, 1, d)
    out = np.empty(lx.shape + (n_deriv, 4))
    out[..., 0] = ld * np.cos(phase)
    out[..., 1] = ld * np.sin(phase)
    out[..., 2] = ld * _SIGN3[:n_deriv] * np.exp(-lx)[..., None]
    out[..., 3] = ld * np.exp(-lam[:, None] * (L - x[None, :]))[..., None]
    return out


def torsion_basis(kappa: np.ndarray, x: np.ndarray, n_deriv: int = 2) -> np.ndarray:
    """Values of the torsion basis ``sin(kappa x)/kappa, cos(kappa x)`` and derivatives.

    Parameters
    ----------
    kappa : array_like, shape (m,)
        Torsional wavenumbers [1/m].
    x : array_like, shape (p,)
        Points along link 2 [m].
    n_deriv : int, optional
        Number of derivative orders returned.

    Returns
    -------
    numpy.ndarray, shape (m, p, n_deriv, 2)

    Examples
    --------
    >>> torsion_basis(np.array([0.0]), np.array([0.5]))[0, 0].tolist()
    [[0.5, 1.0], [1.0, -0.0]]
    """
    kappa = np.asarray(kappa, dtype=float)[:, None]
    x = np.asarray(x, dtype=float)[None, :]
    e0 = x * np.sinc(kappa * x / np.pi)
    e1 = np.cos(kappa * x)
    k2 = -(kappa**2)
    out = np.empty((kappa.shape[0], x.shape[1], n_deriv, 2))
    for d in range(n_deriv):
        f = k2 ** (d // 2)
        if d % 2 == 0:
            out[:, :, d, 0], out[:, :, d, 1] = f * e0, f * e1
        else:
            out[:, :, d, 0], out[:, :, d, 1] = f * e1, f * k2 * e0
    return out


_HALF_PI_D = 0.5 * np.pi * np.arange(4)


def bending_end_values(lam: np.ndarray, L: float, series: np.ndarray) -> np.ndarray:
    """Basis values and derivatives 0..3 at both ends of a link: ``bending_basis(lam, [0, L], L, series)``.

    A fast path for the frequency equation (no quadrature points).

    Returns
    -------
    numpy.ndarray, shape (m, 2, 4, 4)

    Examples
    --------
    >>> lam, s = np.array([0.7, 9.0]), np.array([True, False])
    >>> bool(np.allclose(bending_end_values(lam, 1.3, s), bending_basis(lam, np.array([0.0, 1.3]), 1.3, s)))
    True
    """
    lam = np.asarray(lam, dtype=float)
    series = np.asarray(series, dtype=bool)
    if series.all():
        return _series_ends(lam, L)
    if not series.any():
        return _exp_ends(lam, L)
    out = np.empty((lam.shape[0], 2, 4, 4))
    out[series] = _series_ends(lam[series], L)
    out[~series] = _exp_ends(lam[~series], L)
    return out


_EYE4 = np.eye(4)
_COS_D = np.cos(_HALF_PI_D).round()
_SIN_D = np.sin(_HALF_PI_D).round()


def _series_ends(lam: np.ndarray, L: float) -> np.ndarray:
    out = np.empty((lam.shape[0], 2, 4, 4))
    out[:, 0] = _EYE4  # B_j^(d)(0) = delta_jd for d <= 3
    l4 = lam**4
    B = ((l4 * L**4)[:, None] ** np.arange(_N_TERMS)) @ _COEF * L ** np.arange(4)  # (m, 4)
    ser = B[:, _SER_IDX[:4]]
    out[:, 1] = np.where(_SER_L4[:4], l4[:, None, None] * ser, ser)
    return out


def _exp_ends(lam: np.ndarray, L: float) -> np.ndarray:
    out = np.empty((lam.shape[0], 2, 4, 4))
    ld = lam[:, None] ** np.arange(4)  # (m, d)
    eb = np.exp(-lam * L)[:, None]
    ph = (lam * L)[:, None] + _HALF_PI_D
    out[:, 0, :, 0] = ld * _COS_D
    out[:, 0, :, 1] = ld * _SIN_D
    out[:, 0, :, 2] = ld * _SIGN3[:4]
    out[:, 0, :, 3] = ld * eb
    out[:, 1, :, 0] = ld * np.cos(ph)
    out[:, 1, :, 1] = ld * np.sin(ph)
    out[:, 1, :, 2] = out[:, 0, :, 2] * eb
    out[:, 1, :, 3] = ld
    return out


def torsion_end_values(kappa: np.ndarray, L: float) -> np.ndarray:
    """Torsion basis values and first derivatives at both ends: ``torsion_basis(kappa, [0, L])``.

    Returns
    -------
    numpy.ndarray, shape (m, 2, 2, 2)

    Examples
    --------
    >>> k = np.array([0.0, 3.0])
    >>> bool(np.allclose(torsion_end_values(k, 0.5), torsion_basis(k, np.array([0.0, 0.5]))))
    True
    """
    kappa = np.asarray(kappa, dtype=float)
    out = np.zeros((kappa.shape[0], 2, 2, 2))
    out[:, 0, 0, 1] = 1.0
    out[:, 0, 1, 0] = 1.0
    kL = kappa * L
    sn, cs = L * np.sinc(kL / np.pi), np.cos(kL)
    out[:, 1, 0, 0] = sn
    out[:, 1, 0, 1] = cs
    out[:, 1, 1, 0] = cs
    out[:, 1, 1, 1] = -(kappa**2) * sn
    return out
