"""Gravity preload in the vertical subsystem: the preloaded member (modal.preloaded) and the solver with gravity.

Independent witnesses coded here: closed forms of the constant-preload member, a scipy ODE
integration, Chebyshev collocation eigen-solves (one member clamped-clamped; the whole planar frame
with its end bodies, joints and axial rods), the energy (Clapeyron) identity of the dynamic
stiffness, and docs/model.md's gravity table (spec, printed to 0.01 percentage point)."""

import math

import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import solve_ivp

from modal.basis import bending_basis
from modal.frequency import _bending_count, bending_member
from modal.basis import bending_end_values
from modal.preloaded import PRELOAD_LIMIT, PreloadedBendingMember

# link 2 standing upright under the arm's weight (g = 9.81): N from -21.4 N (root) to -19.2 N
LINK2_UP = dict(EI=24.4, rho=0.44, L=0.52, N0=-21.41, N1=4.316)
MEMBERS = [LINK2_UP, dict(EI=24.4, rho=0.44, L=0.52, N0=21.41, N1=-4.316),       # hanging: tension
           dict(EI=6.35, rho=0.16, L=0.52, N0=-3.66, N1=1.57),                    # link 3 upright
           dict(EI=1.0, rho=1.0, L=1.0, N0=1.9, N1=-3.8)]                         # near the limit, sign change


def _member(d):
    return PreloadedBendingMember(d["EI"], d["rho"], d["L"], N0=d["N0"], N1=d["N1"])


def _omega(m, lamL):
    return (np.asarray(lamL, dtype=float) / m.L / m.wavenumber(1.0)) ** 2


def _cheb(n):
    """Trefethen's Chebyshev points on [-1, 1] (descending) and differentiation matrix."""
    x = np.cos(np.pi * np.arange(n + 1) / n)
    c = np.ones(n + 1); c[0] = c[-1] = 2.0
    c *= (-1.0) ** np.arange(n + 1)
    X = np.tile(x, (n + 1, 1)).T
    D = np.outer(c, 1.0 / c) / (X - X.T + np.eye(n + 1))
    D -= np.diag(D.sum(axis=1))
    return x, D


def _cheb_on(L, n):
    """Points on [0, L] ascending and the first-derivative matrix."""
    x, D = _cheb(n)
    return (1.0 - x) * L / 2.0, -D * 2.0 / L


def _member_clamped_frequencies(d, n=30):
    """Independent: clamped-clamped omega of the beam-column by Chebyshev collocation (row replacement).

    n = 30 reaches 1e-11 on the first four unloaded clamped-clamped frequencies (closed form); from n = 40
    on the fourth-derivative matrix's round-off spoils it (1e-5), so do not refine."""
    x, D1 = _cheb_on(d["L"], n)
    D2, D4 = D1 @ D1, D1 @ D1 @ D1 @ D1
    N = d["N0"] + d["N1"] * x
    A = d["EI"] * D4 - N[:, None] * D2 - d["N1"] * D1
    B = d["rho"] * np.eye(n + 1)
    for r, row in ((0, np.eye(n + 1)[0]), (1, D1[0]), (n - 1, D1[-1]), (n, np.eye(n + 1)[-1])):
        A[r], B[r] = row, 0.0
    ev = scipy.linalg.eigvals(A, B)
    ev = ev[np.isfinite(ev)]
    ev = np.sort(ev.real[np.abs(ev.imag) < 1e-6 * np.abs(ev)])
    return np.sqrt(ev[ev > 0])


# ---------------------------------------------------------------------------------------- the member
def test_without_preload_the_member_is_the_unloaded_one():
    """N = 0: the bases of modal.basis, bending_member's stiffness and the closed-form count J0."""
    m = PreloadedBendingMember(24.4, 0.44, 0.52, N0=0.0)
    lamL = np.linspace(0.05, 120.0, 300)
    w, lam = _omega(m, lamL), lamL / 0.52
    x = np.linspace(0.0, 0.52, 9)
    for ser in (True, False):
        sel = lamL <= 3.0 if ser else lamL > 2.0
        s = np.full(sel.sum(), ser)
        got, ref = m.basis(w[sel], x, s, 5), bending_basis(lam[sel], x, 0.52, s, 5)
        scale = np.maximum(1.0, lam[sel][:, None, None, None] ** np.arange(5)[None, None, :, None])
        assert np.max(np.abs(got - ref) / scale) < 1e-13
    K, J0 = m.dynamic_stiffness(w)
    K0 = bending_member(bending_end_values(lam, 0.52, lamL <= 2.5), 24.4)
    T = np.ones((w.size, 4)); T[:, 1] = T[:, 3] = lam   # (w, w'/lambda) scaling of the dofs
    rel = np.abs((K - K0) / (T[:, :, None] * T[:, None, :])).max(axis=(1, 2)) / np.abs(
        K0 / (T[:, :, None] * T[:, None, :])).max(axis=(1, 2))
    assert np.max(rel) < 1e-10
    np.testing.assert_array_equal(J0, _bending_count(lamL))


@pytest.mark.parametrize("N0", [-30.0, -5.0, 12.0, 45.0])
def test_constant_preload_bounded_basis_is_the_closed_form(N0):
    """N constant: the bounded basis is exactly cos(b x), sin(b x), exp(-a x), exp(-a (L - x)), with
    a^2, -b^2 the roots of EI r^4 - N r^2 - rho w^2 = 0 (closed form)."""
    EI, rho, L = 24.4, 0.44, 0.52
    m = PreloadedBendingMember(EI, rho, L, N0=N0)
    x = np.linspace(0.0, L, 13)
    for lamL in (2.6, 7.0, 31.0, 95.0):
        w = float(_omega(m, lamL))
        disc = math.sqrt(N0**2 + 4.0 * EI * rho * w**2)
        a, b = math.sqrt((N0 + disc) / (2 * EI)), math.sqrt((disc - N0) / (2 * EI))
        got = m.basis(np.array([w]), x, np.array([False]), 4)[0]  # (p, d, k)
        for d in range(4):
            ref = np.stack([b**d * np.cos(b * x + d * np.pi / 2), b**d * np.sin(b * x + d * np.pi / 2),
                            (-a) ** d * np.exp(-a * x), a**d * np.exp(-a * (L - x))], axis=1)
            np.testing.assert_allclose(got[:, d, :], ref, rtol=0, atol=2e-13 * max(a, b) ** d)


def test_static_constant_tension_is_cosh():
    """omega = 0, N constant > 0: the series basis spans cosh(k x), k^2 = N / EI (closed form)."""
    EI, L, N0 = 24.4, 0.52, 40.0
    m = PreloadedBendingMember(EI, 0.44, L, N0=N0)
    k = math.sqrt(N0 / EI)
    x = np.linspace(0.0, L, 11)
    B = m.basis(np.array([0.0]), x, np.array([True]), 3)[0]
    # cosh has Cauchy data (1, 0, k^2, 0): B_0 + k^2 B_2
    np.testing.assert_allclose(B[:, 0, 0] + k**2 * B[:, 0, 2], np.cosh(k * x), rtol=1e-14)
    np.testing.assert_allclose(B[:, 2, 0] + k**2 * B[:, 2, 2], k**2 * np.cosh(k * x), rtol=1e-13)


@pytest.mark.parametrize("d", MEMBERS)
@pytest.mark.parametrize("lamL, series", [(0.0, True), (1.3, True), (2.5, True), (2.6, False), (6.0, False),
                                          (9.0, False)])
def test_basis_solves_the_beam_column_equation(d, lamL, series):
    """Each basis function against scipy's ODE integration of EI w'''' - (N w')' = rho w^2 w from its own
    Cauchy data at x = 0 (an independent integrator; forward growth e^(lambda L) bounds the error)."""
    m = _member(d)
    w = float(_omega(m, lamL))
    x = np.linspace(0.0, d["L"], 21)
    B = m.basis(np.array([w]), x, np.array([series]), 4)[0]
    N0, N1, EI, rho = d["N0"], d["N1"], d["EI"], d["rho"]

    def rhs(t, y):
        return [y[1], y[2], y[3], ((N0 + N1 * t) * y[2] + N1 * y[1] + rho * w * w * y[0]) / EI]

    lam = max(m.wavenumber(w), 1.0 / d["L"])
    for k in range(4):
        sol = solve_ivp(rhs, (0.0, d["L"]), B[0, :, k], method="DOP853", rtol=1e-13, atol=1e-15, t_eval=x,
                        dense_output=False)
        kd = lam ** np.arange(4)
        err = np.abs(sol.y.T - B[:, :, k]).max() / kd
        assert np.all(err < 1e-10 * math.exp(lam * d["L"]) * np.max(np.abs(B[:, :, k]) / kd)), (k, err)


@pytest.mark.parametrize("d", MEMBERS)
def test_bounded_basis_stays_bounded_and_well_conditioned(d):
    """Up to lambda L = 150 (beyond the 30th system mode) the bounded basis stays of size 1 and its end
    matrix well conditioned, like the exponential basis it generalizes."""
    m = _member(d)
    lamL = np.array([3.0, 10.0, 40.0, 80.0, 150.0])
    w = _omega(m, lamL)
    B = m.basis(w, np.linspace(0.0, d["L"], 301), np.zeros(w.size, bool), 1)[:, :, 0, :]
    big = np.abs(B).max(axis=1)
    assert np.all(big < 1.6) and np.all(big > 0.6)
    E = m.end_values(w, np.zeros(w.size, bool))
    scaled = E / (m.wavenumber(w)[:, None, None, None] ** np.arange(4)[None, None, :, None])
    assert np.all(np.linalg.cond(scaled.reshape(-1, 8, 4).transpose(0, 2, 1) @ scaled.reshape(-1, 8, 4)) < 1e3)


@pytest.mark.parametrize("d", MEMBERS)
def test_series_and_bounded_bases_span_the_same_solutions(d):
    """Near the switch both bases are exact, so the stiffness formed from either is the same."""
    m = _member(d)
    w = _omega(m, np.array([1.0, 2.0, 2.5, 3.0, 4.5]))
    Ks = []
    for ser in (True, False):
        E = m.end_values(w, np.full(w.size, ser))
        P, Q = E[:, 0], E[:, 1]
        D = np.stack([P[:, 0], P[:, 1], Q[:, 0], Q[:, 1]], axis=1)
        Ks.append(np.linalg.solve(D.transpose(0, 2, 1), m.forces(E).transpose(0, 2, 1)).transpose(0, 2, 1))
    rel = np.abs(Ks[0] - Ks[1]).max(axis=(1, 2)) / np.abs(Ks[0]).max(axis=(1, 2))
    assert np.all(rel < 1e-12)


@pytest.mark.parametrize("d", MEMBERS)
def test_dynamic_stiffness_is_symmetric_and_is_the_energy(d):
    """Self-adjointness: F D^-1 (the end forces with the shear EI w''' - N w') is symmetric before any
    symmetrization, and d^T K d = int EI w''^2 + N w'^2 - rho w^2 w^2 of the member's own solution
    (Clapeyron), both to round-off."""
    m = _member(d)
    t, wq = np.polynomial.legendre.leggauss(160)
    xq = 0.5 * d["L"] * (t + 1.0)
    rng = np.random.default_rng(3)
    for lamL, ser in ((0.7, True), (2.2, True), (5.0, False), (23.0, False), (61.0, False)):
        w = np.array([float(_omega(m, lamL))])
        E = m.end_values(w, np.array([ser]))[0]
        D = np.stack([E[0, 0], E[0, 1], E[1, 0], E[1, 1]])
        K = m.forces(E[None])[0] @ np.linalg.inv(D)
        assert np.abs(K - K.T).max() < 1e-11 * np.abs(K).max()
        dvec = rng.standard_normal(4)
        c = np.linalg.solve(D, dvec)
        B = m.basis(w, xq, np.array([ser]), 3)[0]  # (p, d, k)
        f = B @ c  # (p, d)
        energy = 0.5 * d["L"] * np.sum(wq * (d["EI"] * f[:, 2] ** 2 + m.N(xq) * f[:, 1] ** 2
                                              - d["rho"] * w[0] ** 2 * f[:, 0] ** 2))
        terms = 0.5 * d["L"] * np.sum(wq * (d["EI"] * f[:, 2] ** 2 + d["rho"] * w[0] ** 2 * f[:, 0] ** 2))
        assert abs(dvec @ K @ dvec - energy) < 1e-11 * terms


@pytest.mark.parametrize("d", MEMBERS)
def test_clamped_count_against_an_independent_eigen_solve(d):
    """J0 (Wittrick-Williams on the member's own segments) = the number of clamped-clamped frequencies of a
    Chebyshev collocation of the beam-column below omega, on a dense grid through the first eight."""
    m = _member(d)
    ref = _member_clamped_frequencies(d)[:8]
    w = np.concatenate([np.linspace(1e-3, 1.05 * ref[-1], 4000), ref * (1 - 1e-7), ref * (1 + 1e-7)])
    J0 = m.clamped_count(w)
    np.testing.assert_array_equal(J0, np.searchsorted(ref, w))


def test_clamped_count_far_up_against_the_clamped_determinant():
    """Up to lambda L = 130 (40 clamped-clamped frequencies): J0 changes exactly where det of the clamped
    end matrix (bounded basis, continuous) changes sign, on 6 000 points."""
    m = _member(LINK2_UP)
    w = _omega(m, np.linspace(2.6, 130.0, 6001))
    E = m.end_values(w, np.zeros(w.size, bool))
    P, Q = E[:, 0], E[:, 1]
    det = np.linalg.det(np.stack([P[:, 0], P[:, 1], Q[:, 0], Q[:, 1]], axis=1))
    changes = np.concatenate([[0], np.cumsum(np.sign(det[1:]) != np.sign(det[:-1]))])
    J0 = m.clamped_count(w)
    assert J0[0] == 0 and J0[-1] == 40
    np.testing.assert_array_equal(J0, changes)


def test_member_rejects_bad_input():
    with pytest.raises(ValueError, match="EI"):
        PreloadedBendingMember(0.0, 1.0, 1.0, N0=0.0)
    with pytest.raises(ValueError, match="N1"):
        PreloadedBendingMember(1.0, 1.0, 1.0, N0=0.0, N1=float("nan"))
    with pytest.raises(ValueError, match=r"max\|N\| L\^2 / EI = 2.5"):
        PreloadedBendingMember(1.0, 1.0, 1.0, N0=-2.5)
    assert PRELOAD_LIMIT == 2.0
