"""Vertical subsystem, never a missed root: an independent determinant scanned densely finds exactly the
solver's roots.

The determinant is written afresh here from docs/model.md's twelve in-plane conditions in the classic
basis (bending: sin, sinh, cos, cosh, the hyperbolic columns divided by cosh(lambda L), which keeps the
sign; axial: sin(kx), cos(kx)), sharing no code with modal.vertical or modal.frequency. Its entries are
entire in omega, so det changes sign exactly at the roots of odd multiplicity; with the working ranges
of K and J3 the closest pair of roots is several percent apart (docs/model.md), far wider than the scan
step, so every root shows as one sign change.
"""

import dataclasses
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from modal import ArmParameters, Clamped, SpringHinge, solve_vertical_modes
from modal.vertical import VerticalFrequencyEquation

P = ArmParameters.preset("paper")


def classic_det(p, theta3, shoulder, elbow, w):
    """det of the row-equilibrated 12 x 12 in-plane boundary-condition matrix at circular frequency w."""
    c, s = math.cos(theta3), math.sin(theta3)
    EI2 = p.EI2 if p.EI2v is None else p.EI2v
    EI3 = p.EI3 if p.EI3v is None else p.EI3v
    l2 = (p.rho2 * w**2 / EI2) ** 0.25
    l3 = (p.rho3 * w**2 / EI3) ** 0.25
    k2, k3 = w * math.sqrt(p.rho2 / p.EA2), w * math.sqrt(p.rho3 / p.EA3)

    def bend(l, x, L):  # rows: derivatives 0..3; columns sin, sinh, cos, cosh
        ch = math.cosh(l * L)
        sl, cl, shl, chl = math.sin(l * x), math.cos(l * x), math.sinh(l * x) / ch, math.cosh(l * x) / ch
        return np.array([[sl, shl, cl, chl], [l * cl, l * chl, -l * sl, l * shl],
                         [-l * l * sl, l * l * shl, -l * l * cl, l * l * chl],
                         [-l**3 * cl, l**3 * chl, l**3 * sl, l**3 * shl]])

    def rod(k, x):  # rows: derivatives 0, 1; columns sin, cos
        return np.array([[math.sin(k * x), math.cos(k * x)], [k * math.cos(k * x), -k * math.sin(k * x)]])

    W2, W3, U2, U3 = slice(0, 4), slice(4, 8), slice(8, 10), slice(10, 12)
    a0, aL = bend(l2, 0.0, p.L2), bend(l2, p.L2, p.L2)
    b0, bL = bend(l3, 0.0, p.L3), bend(l3, p.L3, p.L3)
    e0, eL = rod(k2, 0.0), rod(k2, p.L2)
    f0, fL = rod(k3, 0.0), rod(k3, p.L3)
    H = np.zeros((12, 12))
    H[0, W2] = a0[0]                                   # w2(0) = 0
    H[1, U2] = e0[0]                                   # u2(0) = 0
    if isinstance(shoulder, Clamped):
        H[2, W2] = a0[1]
    else:
        H[2, W2] = EI2 * a0[2] - (shoulder.K - w**2 * p.J2) * a0[1]
    H[3, U3] = f0[0]; H[3, U2] = -c * eL[0]; H[3, W2] = -s * aL[0]
    H[4, W3] = b0[0]; H[4, U2] = s * eL[0]; H[4, W2] = -c * aL[0]
    H[5, U2] = p.EA2 * eL[1] - w**2 * p.Mc * eL[0]; H[5, U3] = -c * p.EA3 * f0[1]; H[5, W3] = -s * EI3 * b0[3]
    H[6, W2] = -EI2 * aL[3] - w**2 * p.Mc * aL[0]; H[6, U3] = -s * p.EA3 * f0[1]; H[6, W3] = c * EI3 * b0[3]
    if isinstance(elbow, Clamped):
        H[7, W3] = b0[1]; H[7, W2] = -aL[1]
        H[8, W2] = EI2 * aL[2] - w**2 * (p.Icv + p.J3) * aL[1]; H[8, W3] = -EI3 * b0[2]
    else:
        K3 = elbow.K
        H[7, W2] = EI2 * aL[2] - w**2 * p.Icv * aL[1] + K3 * aL[1]; H[7, W3] = -K3 * b0[1]
        H[8, W3] = -EI3 * b0[2] - w**2 * p.J3 * b0[1] + K3 * b0[1]; H[8, W2] = -K3 * aL[1]
    H[9, U3] = p.EA3 * fL[1] - w**2 * p.Mtip * fL[0]
    H[10, W3] = EI3 * bL[2] - w**2 * p.Itipv * bL[1]
    H[11, W3] = EI3 * bL[3] + w**2 * p.Mtip * bL[0]
    H /= np.abs(H).max(axis=1, keepdims=True)
    return np.linalg.det(H)


def _joint(k):
    return Clamped() if k is None else SpringHinge(K=k)


# (theta3 [deg], K2 or None = clamped, K3 or None, J3): theta3 over +-180, every joint set, K from 5 to 2000
CASES = [
    (0.0, None, None, 0.0), (180.0, None, None, 0.0), (-180.0, None, None, 0.0), (45.0, None, None, 0.005),
    (-135.0, None, None, 0.0),
    (30.0, 5.0, None, 0.0), (-90.0, 2000.0, None, 0.0), (150.0, 100.0, None, 0.005),
    (60.0, None, 5.0, 0.0), (-120.0, None, 2000.0, 0.005), (170.0, None, 100.0, 0.0),
    (90.0, 100.0, 100.0, 0.0), (-30.0, 5.0, 5.0, 0.005), (90.0, 2000.0, 5.0, 0.0), (120.0, 2000.0, 2000.0, 0.005),
    (-170.0, 300.0, 50.0, 0.0), (10.0, 50.0, 1000.0, 0.005),
]
N_MODES = 8


@pytest.mark.parametrize("theta3_deg, K2, K3, J3", CASES)
def test_dense_scan_finds_exactly_the_solver_roots(theta3_deg, K2, K3, J3):
    p = dataclasses.replace(P, J3=J3)
    th = math.radians(theta3_deg)
    sh, el = _joint(K2), _joint(K3)
    m = solve_vertical_modes(p, theta3=th, shoulder=sh, elbow=el, n_modes=N_MODES)
    w_top = m.omega[-1] * 1.02
    # dense scan, 12 000 points from 0.1 % of f1 (nothing below: no rigid modes with K >= 5)
    grid = np.linspace(1e-3 * m.omega[0], w_top, 12000)
    d = np.array([classic_det(p, th, sh, el, w) for w in grid])
    flips = np.flatnonzero(np.sign(d[:-1]) * np.sign(d[1:]) < 0)
    roots = np.array([brentq(lambda w: classic_det(p, th, sh, el, w), grid[i], grid[i + 1], xtol=1e-14, rtol=1e-14)
                      for i in flips])
    assert roots.size == N_MODES, (roots / (2 * np.pi), m.frequencies_hz)
    # det's root vs the solver's: both to ~1e-13; 1e-10 leaves room for the classic basis' conditioning
    np.testing.assert_allclose(m.omega, roots, rtol=1e-10)
    # and the Wittrick-Williams count agrees with the scan between and around the roots
    eq = VerticalFrequencyEquation(p, th, sh, el)
    mids = np.concatenate([[0.5 * roots[0]], 0.5 * (roots[1:] + roots[:-1]), [w_top]])
    assert eq.count(mids).tolist() == list(range(N_MODES + 1))


def test_near_double_root_comes_back_twice_with_orthonormal_shapes():
    """docs/model.md: at theta3 = 71.9085 deg, K2 = 2421.86, K3 = 0.3191 f4 and f5 nearly coincide (a
    conical intersection). With the reference table's hub inertia J2 = 0.0531035 (docs/model.md: the
    table's J2, 0.0531 rounded) and these rounded angles and gains they are 2e-7 apart, so close that
    det H barely changes sign between them; the count still sees both. (With J2 = 0.0531 the pair
    opens to 2e-5: the intersection moves with J2, one more sign that the published point was found
    with the unrounded J2.) Orthogonality of a pair this close comes from two separate null vectors,
    each in error by round-off over the gap: 1e-7 is the bound docs/numerics.md gives for it."""
    p = dataclasses.replace(P, J2=0.0531035, J3=0.0)
    m = solve_vertical_modes(p, theta3=math.radians(71.9085), shoulder=SpringHinge(K=2421.86),
                             elbow=SpringHinge(K=0.3191), n_modes=6)
    f = m.frequencies_hz
    assert abs(f[4] - f[3]) < 1e-6 * f[3]                 # the pair, printed as 37.182581 Hz both
    assert f[3] == pytest.approx(37.182581, abs=2e-5) and f[4] == pytest.approx(37.182581, abs=2e-5)
    # separated by the Rayleigh-Ritz step: orthonormal in both products
    np.testing.assert_allclose(m.mass_matrix, np.eye(6), atol=1e-7)
    np.testing.assert_allclose(m.stiffness_matrix / m.omega[-1] ** 2, np.diag(m.omega**2) / m.omega[-1] ** 2,
                               atol=1e-7)
    eq = m.equation
    lo, hi = m.omega[3] * (1 - 1e-4), m.omega[4] * (1 + 1e-4)
    assert eq.count(np.array([lo, hi])).tolist() == [3, 5]
