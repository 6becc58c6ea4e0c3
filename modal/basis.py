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

__all__ = ["SERIES_LIMIT", "bending_basis", "torsion_basis", "use_series"]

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
    lam = np.asarray(lam, dtype=float)[:, None]
    x = np.asarray(x, dtype=float)[None, :]
    series = np.asarray(series, dtype=bool)
    m, p = lam.shape[0], x.shape[1]
    out = np.empty((m, p, n_deriv, 4))
    # --- series basis
    l4 = lam**4
    z4 = l4 * x**4
    powers = z4[..., None] ** np.arange(_N_TERMS)  # (m, p, K)
    B = (powers @ _COEF) * (x[..., None] ** np.arange(4))  # (m, p, 4)
    ser = np.empty((m, p, n_deriv, 4))
    for d in range(n_deriv):
        for j in range(4):
            if j >= d:
                ser[:, :, d, j] = B[:, :, j - d]
            else:
                ser[:, :, d, j] = l4 * B[:, :, j - d + 4]
    # --- exponential basis
    lx = lam * x
    cos, sin = np.cos(lx), np.sin(lx)
    e0, eL = np.exp(-lx), np.exp(-lam * (L - x))
    ex = np.empty((m, p, n_deriv, 4))
    trig = ((cos, sin), (-sin, cos), (-cos, -sin), (sin, -cos))
    for d in range(n_deriv):
        ld = lam**d
        ct, st = trig[d % 4]
        ex[:, :, d, 0] = ld * ct
        ex[:, :, d, 1] = ld * st
        ex[:, :, d, 2] = ld * (-1) ** d * e0
        ex[:, :, d, 3] = ld * eL
    out[:] = np.where(series[:, None, None, None], ser, ex)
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
