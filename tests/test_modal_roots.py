"""Never a missed root: an independent determinant scanned densely agrees with the Wittrick-Williams count.

The determinant here is written afresh from docs/model.md's 10 x 10 boundary-condition matrix in the
classic sin/sinh/cos/cosh basis (hyperbolic columns scaled by 1/cosh(lambda L), which keeps the
sign), sharing no code with modal.frequency.
"""

import math

import numpy as np
import pytest

from modal import ArmParameters, Clamped, PinnedSpring, solve_modes
from modal.frequency import FrequencyEquation

P = ArmParameters.preset("paper")


def classic_det(p, theta2, theta3, joint, torsion, w):
    c, s = math.cos(theta3), math.sin(theta3)
    lam = (p.rho2 * w**2 / p.EI2) ** 0.25
    mu = (p.rho3 * w**2 / p.EI3) ** 0.25
    kap = math.sqrt(p.b2 / p.GJ2) * w
    Jc = p.Jc0 + p.Jc_sin2 * math.sin(theta3) ** 2

    def bend(l, x, L):  # rows: derivative 0..3; columns sin, sinh, cos, cosh (hyperbolic / cosh(lL))
        ch = math.cosh(l * L)
        sl, cl, shl, chl = math.sin(l * x), math.cos(l * x), math.sinh(l * x) / ch, math.cosh(l * x) / ch
        return np.array([[sl, shl, cl, chl], [l * cl, l * chl, -l * sl, l * shl],
                         [-l * l * sl, l * l * shl, -l * l * cl, l * l * chl],
                         [-l**3 * cl, l**3 * chl, l**3 * sl, l**3 * shl]])

    def tors(x):  # eta = A sin(kx)/k + B cos(kx)
        sk = x if kap == 0 else math.sin(kap * x) / kap
        return np.array([[sk, math.cos(kap * x)], [math.cos(kap * x), -kap * math.sin(kap * x)]])

    n = 10 if torsion else 8
    H = np.zeros((n, n))
    A, B, T = slice(0, 4), slice(4, 8), slice(8, 10)
    b0, bL = bend(lam, 0.0, p.L2), bend(lam, p.L2, p.L2)
    d0, dL = bend(mu, 0.0, p.L3), bend(mu, p.L3, p.L3)
    rows = []

    def row():
        r = np.zeros(n)
        rows.append(r)
        return r

    row()[A] = b0[0]
    if isinstance(joint, Clamped):
        row()[A] = b0[1]
    else:
        s2 = math.sin(theta2)
        r = row()
        r[A] = p.EI2 * s2**2 * b0[2] - (joint.K1 - w**2 * p.J1) * b0[1]
    if torsion:
        row()[T] = tors(0.0)[0]
    r = row(); r[A] = bL[0]; r[B] = -d0[0]
    r = row(); r[B] = d0[1]; r[A] = -c * bL[1]
    if torsion:
        r[T] = s * tors(p.L2)[0]
    r = row(); r[A] = p.EI2 * bL[2] - w**2 * p.Ic * bL[1]; r[B] = -c * p.EI3 * d0[2]
    r = row(); r[A] = p.EI2 * bL[3] + w**2 * p.Mc * bL[0]; r[B] = -p.EI3 * d0[3]
    if torsion:
        r = row(); r[T] = p.GJ2 * tors(p.L2)[1] - w**2 * Jc * tors(p.L2)[0]; r[B] = s * p.EI3 * d0[2]
    r = row(); r[B] = p.EI3 * dL[2] - w**2 * p.Itip * dL[1]
    r = row(); r[B] = p.EI3 * dL[3] + w**2 * p.Mtip * dL[0]
    H = np.array(rows)
    H /= np.abs(H).max(axis=1, keepdims=True)
    return np.linalg.det(H)


CONFIGS = [(Clamped(), 90, th3, True) for th3 in (0, 20, 45, 90, 135, 170, 180)] + [
    (Clamped(), 90, 60, False), (Clamped(), 90, 178, False),
    (PinnedSpring(K1=100.0), 90, 30, True), (PinnedSpring(K1=50.0), 90, 160, True), (PinnedSpring(K1=300.0), 45, 75, True),
    (PinnedSpring(K1=5.0), 20, 120, True), (PinnedSpring(K1=2000.0), 90, 90, False), (PinnedSpring(K1=100.0), 170, 10, True),
]


@pytest.mark.parametrize("joint, theta2, theta3, torsion", CONFIGS)
def test_dense_scan_finds_no_root_the_count_missed(joint, theta2, theta3, torsion):
    th2, th3 = math.radians(theta2), math.radians(theta3)
    n = 8
    m = solve_modes(P, theta2=th2, theta3=th3, joint=joint, n_modes=n, torsion=torsion)
    w_max = m.omega[-1] * 1.02
    # dense grid, geometric so that low, closely spaced roots get as many points as high ones
    grid = np.geomspace(m.omega[0] * 0.5, w_max, 12000)
    d = np.array([classic_det(P, th2, th3, joint, torsion, w) for w in grid])
    crossings = np.flatnonzero(np.sign(d[1:]) != np.sign(d[:-1]))
    assert len(crossings) == n, f"dense scan saw {len(crossings)} roots below {w_max:.3f} rad/s, the solver {n}"
    # every solved root sits in a sign-change interval of the independent determinant
    for k, i in enumerate(crossings):
        assert grid[i] <= m.omega[k] <= grid[i + 1]
    # and the Wittrick-Williams count agrees with the scan at every grid point
    eq = FrequencyEquation(P, th2, th3, joint, torsion=torsion)
    sub = grid[::97]
    scan_count = np.searchsorted(grid[crossings] + 0.0, sub, side="left")
    # a grid point inside a sign-change interval is ambiguous; compare only points away from roots
    away = np.min(np.abs(sub[:, None] / m.omega[None, :] - 1), axis=1) > 1e-3
    np.testing.assert_array_equal(eq.count(sub)[away], scan_count[away])


def test_close_pair_near_folded_arm():
    """Near theta3 = 180 deg f1 and f2 of the clamped arm come close; both are found, in order."""
    prev = None
    for deg in (170, 175, 178, 179.5, 180):
        m = solve_modes(P, theta2=math.pi / 2, theta3=math.radians(deg), joint=Clamped(), n_modes=4)
        assert np.all(np.diff(m.omega) > 0)
        eq = FrequencyEquation(P, math.pi / 2, math.radians(deg), Clamped())
        mid = 0.5 * (m.omega[:-1] + m.omega[1:])
        np.testing.assert_array_equal(eq.count(mid), np.arange(1, 4))
        prev = m
    assert prev is not None


@pytest.mark.parametrize("n_modes", [1, 12, 30])
def test_many_modes_are_consistent_with_the_count(n_modes):
    m = solve_modes(P, theta2=math.pi / 2, theta3=0.9, joint=PinnedSpring(K1=100.0), n_modes=n_modes)
    eq = FrequencyEquation(P, math.pi / 2, 0.9, PinnedSpring(K1=100.0))
    w = m.omega
    np.testing.assert_array_equal(eq.count(w * (1 - 1e-9)), np.arange(n_modes))
    np.testing.assert_array_equal(eq.count(w * (1 + 1e-9)), np.arange(1, n_modes + 1))
    # frequencies to 1e-10: det H changes sign within +-1e-10 of each root
    s2, s3 = eq.series_masks(w)
    lo, hi = eq.det_h(w * (1 - 1e-10), s2, s3), eq.det_h(w * (1 + 1e-10), s2, s3)
    assert np.all(np.sign(lo) != np.sign(hi))


def test_seeded_solve_equals_cold_solve():
    cold = solve_modes(P, theta2=math.pi / 2, theta3=0.61, joint=PinnedSpring(K1=100.0), n_modes=6)
    near = solve_modes(P, theta2=math.pi / 2, theta3=0.60, joint=PinnedSpring(K1=100.0), n_modes=6)
    seeded = solve_modes(P, theta2=math.pi / 2, theta3=0.61, joint=PinnedSpring(K1=100.0), n_modes=6, guess=near.omega)
    np.testing.assert_allclose(seeded.omega, cold.omega, rtol=1e-12)
    # a wrong seed (far away) falls back to the cold search instead of returning wrong roots
    bad = solve_modes(P, theta2=math.pi / 2, theta3=0.61, joint=PinnedSpring(K1=100.0), n_modes=6,
                      guess=near.omega * 1.7)
    np.testing.assert_allclose(bad.omega, cold.omega, rtol=1e-12)


def _crossing_params(k):
    """Jc0 tuned so that the decoupled torsion mode at theta3 = 0 coincides with bending mode k+1."""
    import dataclasses

    from modal.calibrate import jc0_from_torsion_frequency

    bending = solve_modes(P, theta2=math.pi / 2, theta3=0.0, joint=Clamped(), n_modes=4, torsion=False)
    return dataclasses.replace(P, Jc0=jc0_from_torsion_frequency(P, bending.frequencies_hz[k]), Jc_sin2=0.0), bending


@pytest.mark.parametrize("k", [1, 2])
def test_exactly_coincident_roots_are_both_returned(k):
    """At theta3 = 0 torsion decouples, so a torsion frequency can equal a bending one exactly
    (no veering): the double root is returned twice, with two mass-orthonormal shapes."""
    q, bending = _crossing_params(k)
    m = solve_modes(q, theta2=math.pi / 2, theta3=0.0, joint=Clamped(), n_modes=5)
    expected = np.sort(np.concatenate([bending.omega, [bending.omega[k]]]))
    np.testing.assert_allclose(m.omega, expected, rtol=1e-10)
    np.testing.assert_allclose(m.mass_matrix, np.eye(5), atol=1e-9)
    np.testing.assert_allclose(m.stiffness_matrix, np.diag(m.omega**2), atol=1e-9 * m.omega[-1] ** 2)
    # the double root's eigenspace holds the pure torsion mode and the pure bending mode
    x = np.linspace(0, P.L2, 7)
    pair = [k, k + 1]
    twist = np.abs(m.eta(x)[pair]).max(axis=1)
    bend = np.abs(m.phi(x)[pair]).max(axis=1)
    assert np.linalg.matrix_rank(np.stack([twist, bend]), tol=1e-6) == 2


@pytest.mark.parametrize("k", [1, 2])
@pytest.mark.parametrize("theta3", [1e-12, 1e-9, 1e-7, 1e-5])
def test_nearly_coincident_roots(k, theta3):
    """Just off theta3 = 0 the crossing becomes a veering with a gap ~ theta3: every root is found,
    in order, and confirmed by the count. The shapes of a pair closer than ~1e-6 are less well
    determined (a null vector's error grows as round-off / gap), so orthogonality is asserted to
    1e-7 here instead of 1e-9 (measured worst case over the band: 2.4e-8)."""
    q, _ = _crossing_params(k)
    m = solve_modes(q, theta2=math.pi / 2, theta3=theta3, joint=Clamped(), n_modes=5)
    assert np.all(np.diff(m.omega) >= 0)
    eq = FrequencyEquation(q, math.pi / 2, theta3, Clamped())
    np.testing.assert_array_equal(eq.count(m.omega[[0, 3, 4]] * (1 + 1e-9)), [1, 4, 5])
    np.testing.assert_array_equal(eq.count(np.array([m.omega[k] * (1 - 1e-12)])), [k])
    np.testing.assert_array_equal(eq.count(np.array([m.omega[k + 1] * (1 + 1e-12)])), [k + 2])
    np.testing.assert_allclose(m.mass_matrix, np.eye(5), atol=1e-7)
