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
from modal.frequency import bending_count, bending_member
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
    np.testing.assert_array_equal(J0, bending_count(lamL))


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


# ---------------------------------------------------------------------------------------- the frame
import dataclasses  # noqa: E402

from modal import ArmParameters, Clamped, SpringHinge, solve_vertical_modes  # noqa: E402
from modal.vertical import PreloadedVerticalFrequencyEquation, PreloadedVerticalModeSet  # noqa: E402

P = ArmParameters.preset("paper")
G = 9.81
C = Clamped()


def _frame_pencil(p, theta2, theta3, shoulder, elbow, g, n=30):
    """Independent planar frame: Chebyshev collocation of EI w'''' - (N w')' = rho w^2 w and EA u'' = -rho w^2 u
    on both links (n + 1 points each), the 12 conditions of docs/model.md section 10 with every shear
    EI w''' - N w' replacing rows; returns the pencil (A, B) with A v = w^2 B v."""
    EI2, EI3 = p.in_plane_rigidities()
    c, s = math.cos(theta3), math.sin(theta3)
    c2, c23 = math.cos(theta2), math.cos(theta2 - theta3)
    N2 = lambda x: -g * c2 * (p.rho2 * (p.L2 - x) + p.Mc + p.rho3 * p.L3 + p.Mtip)  # noqa: E731
    N3 = lambda x: -g * c23 * (p.rho3 * (p.L3 - x) + p.Mtip)  # noqa: E731
    dN2, dN3 = g * c2 * p.rho2, g * c23 * p.rho3
    x2, D2 = _cheb_on(p.L2, n)
    x3, D3 = _cheb_on(p.L3, n)
    m = n + 1
    iw2, iw3, iu2, iu3 = (slice(k * m, (k + 1) * m) for k in range(4))
    size = 4 * m
    A, B = np.zeros((size, size)), np.zeros((size, size))
    rows = []
    for sl, x, D, EI, rho, N, dN in ((iw2, x2, D2, EI2, p.rho2, N2, dN2), (iw3, x3, D3, EI3, p.rho3, N3, dN3)):
        Op = EI * np.linalg.matrix_power(D, 4) - N(x)[:, None] * (D @ D) - dN * D
        for k in range(2, n - 1):
            a, b = np.zeros(size), np.zeros(size)
            a[sl], b[sl.start + k] = Op[k], rho
            rows.append((a, b))
    for sl, D, EA, rho in ((iu2, D2, p.EA2, p.rho2), (iu3, D3, p.EA3, p.rho3)):
        Op = EA * (D @ D)
        for k in range(1, n):
            a, b = np.zeros(size), np.zeros(size)
            a[sl], b[sl.start + k] = Op[k], -rho
            rows.append((a, b))

    def ev(sl, D, end, d):
        """Row vector of the d-th derivative of the field in slice sl at end 0 (root) or -1 (tip)."""
        v = np.zeros(size)
        v[sl] = np.linalg.matrix_power(D, d)[end] if d else np.eye(m)[end]
        return v

    w2 = lambda e, d: ev(iw2, D2, e, d)  # noqa: E731
    w3 = lambda e, d: ev(iw3, D3, e, d)  # noqa: E731
    u2 = lambda e, d: ev(iu2, D2, e, d)  # noqa: E731
    u3 = lambda e, d: ev(iu3, D3, e, d)  # noqa: E731
    z = np.zeros(size)
    shear3_0 = EI3 * w3(0, 3) - N3(0.0) * w3(0, 1)
    bc = [(w2(0, 0), z), (u2(0, 0), z)]
    if isinstance(shoulder, SpringHinge):
        bc.append((EI2 * w2(0, 2) - shoulder.K * w2(0, 1), -p.J2 * w2(0, 1)))
    else:
        bc.append((w2(0, 1), z))
    bc += [(u3(0, 0) - c * u2(-1, 0) - s * w2(-1, 0), z),
           (w3(0, 0) + s * u2(-1, 0) - c * w2(-1, 0), z),
           (p.EA2 * u2(-1, 1) - c * p.EA3 * u3(0, 1) - s * shear3_0, p.Mc * u2(-1, 0)),
           (-(EI2 * w2(-1, 3) - N2(p.L2) * w2(-1, 1)) - s * p.EA3 * u3(0, 1) + c * shear3_0, p.Mc * w2(-1, 0))]
    if isinstance(elbow, SpringHinge):
        gam = w3(0, 1) - w2(-1, 1)
        bc += [(EI2 * w2(-1, 2) - elbow.K * gam, p.Icv * w2(-1, 1)),
               (-EI3 * w3(0, 2) + elbow.K * gam, p.J3 * w3(0, 1))]
    else:
        bc += [(w3(0, 1) - w2(-1, 1), z), (EI2 * w2(-1, 2) - EI3 * w3(0, 2), (p.Icv + p.J3) * w2(-1, 1))]
    bc += [(p.EA3 * u3(-1, 1), p.Mtip * u3(-1, 0)), (EI3 * w3(-1, 2), p.Itipv * w3(-1, 1)),
           (EI3 * w3(-1, 3) - N3(p.L3) * w3(-1, 1), -p.Mtip * w3(-1, 0))]
    rows += bc
    A = np.array([r[0] for r in rows]); B = np.array([r[1] for r in rows])
    assert A.shape == (size, size)
    return A, B


def _equilibrated_pencil(*args, w_ref=2 * math.pi * 10.0, **kw):
    """The pencil scaled by positive constant row and column factors (the axial rows carry EA ~ 1e7 beside
    bending terms ~ 10): eigenvalues and det's sign changes are kept, round-off falls to ~1e-8 on f1."""
    A, B = _frame_pencil(*args, **kw)
    for _ in range(3):
        r = np.abs(A).max(axis=1) + w_ref**2 * np.abs(B).max(axis=1)
        A, B = A / r[:, None], B / r[:, None]
        c = np.abs(A).max(axis=0) + w_ref**2 * np.abs(B).max(axis=0)
        A, B = A / c[None, :], B / c[None, :]
    return A, B


def _frame_frequencies(*args, n=20, **kw):
    """The pencil's finite positive real eigenvalues as frequencies [Hz], ascending (n = 20 per field: the
    first six frequencies steady to 1e-8 from n = 16 to 36 without gravity)."""
    A, B = _equilibrated_pencil(*args, n=n, **kw)
    ev = scipy.linalg.eigvals(A, B)
    ev = ev[np.isfinite(ev) & (np.abs(ev.imag) < 1e-8 * np.abs(ev.real))].real
    return np.sqrt(np.sort(ev[ev > 0])) / (2 * math.pi)


def test_frame_collocation_reproduces_the_reference_table_without_gravity():
    """The witness itself: without gravity it gives docs/model.md's reference table (clamped/clamped, 90 deg)."""
    f = _frame_frequencies(P, 0.0, math.radians(90), C, C, 0.0)[:4]
    np.testing.assert_allclose(f, [1.99866, 3.86732, 34.05611, 60.16915], rtol=0, atol=0.5e-5)


S100 = SpringHinge(K=100.0)


def _solve(p=P, *, theta2, theta3, shoulder, elbow, n_modes=6, gravity=G):
    return solve_vertical_modes(p, theta3=theta3, shoulder=shoulder, elbow=elbow, n_modes=n_modes,
                                gravity=gravity, theta2=theta2)


@pytest.mark.parametrize("theta2", [0.0, math.pi], ids=["standing", "hanging"])
@pytest.mark.parametrize("joints", [(C, C), (C, S100), (S100, C), (SpringHinge(K=0.0), C)],
                         ids=["clamped-clamped", "clamped-spring", "spring-clamped", "free-clamped"])
def test_vertical_column_against_collocation(theta2, joints):
    """theta3 = 0, link 2 standing (theta2 = 0) or hanging (pi): the exact preloaded solver against the
    independent Chebyshev collocation of the beam-column frame with the same end bodies, first six
    frequencies to 1e-6 (a free shoulder only hanging: standing it is unstable, which is refused)."""
    sh, el = joints
    if isinstance(sh, SpringHinge) and sh.K == 0.0 and theta2 == 0.0:
        with pytest.raises(ValueError, match="statically unstable"):
            _solve(theta2=theta2, theta3=0.0, shoulder=sh, elbow=el)
        return
    f = _solve(theta2=theta2, theta3=0.0, shoulder=sh, elbow=el).frequencies_hz
    ref = _frame_frequencies(P, theta2, 0.0, sh, el, G)[:6]
    np.testing.assert_allclose(f, ref, rtol=1e-6)
    off = solve_vertical_modes(P, theta3=0.0, shoulder=sh, elbow=el, n_modes=6).frequencies_hz
    # standing softens, hanging stiffens: f1 moves by more than 1 %
    assert (f[0] < 0.99 * off[0]) if theta2 == 0.0 else (f[0] > 1.01 * off[0] or off[0] == 0.0)


# the spec's gravity table (docs/model.md 10.9): theta2 = 0, theta3 = 90 deg, K = 100, g = 9.81, shifts in %
SPEC_TABLE = {
    "clamped/clamped": ((C, C), [-3.67, -0.93, -0.33, -0.03, -0.22]),
    "spring/clamped": ((S100, C), [-9.27, -0.58, -0.44, -0.31, -0.03]),
    "clamped/spring": ((C, S100), [-3.26, -1.33, -0.34, -0.03, -0.23]),
    "spring/spring": ((S100, S100), [-9.06, -0.78, -0.46, -0.32, -0.03]),
}


@pytest.mark.parametrize("row", sorted(SPEC_TABLE))
def test_spec_gravity_table_to_its_printed_precision(row):
    """The K_G rows of the gravity table, each entry to its printed 0.01 percentage point."""
    (sh, el), ref = SPEC_TABLE[row]
    th3 = math.radians(90)
    g = _solve(theta2=0.0, theta3=th3, shoulder=sh, elbow=el, n_modes=5).frequencies_hz
    off = solve_vertical_modes(P, theta3=th3, shoulder=sh, elbow=el, n_modes=5).frequencies_hz
    shift = 100.0 * (g / off - 1.0)
    np.testing.assert_allclose(shift, ref, rtol=0, atol=0.005 + 1e-4)


def _kg_first_order(p, theta2, theta3, shoulder, elbow, n_modes, g=1.0):
    """Gravity-off omega and the spec's first-order d(w_j^2) = sum_i int N_i (w_ij')^2 of its mass-normalized modes."""
    m = solve_vertical_modes(p, theta3=theta3, shoulder=shoulder, elbow=elbow, n_modes=n_modes)
    t, wq = np.polynomial.legendre.leggauss(160)
    u = 0.5 * (t + 1.0)
    eq = PreloadedVerticalFrequencyEquation(p, theta3, shoulder, elbow, gravity=g, theta2=theta2)
    d2 = 0.5 * p.L2 * ((m.w2(u * p.L2, derivative=1) ** 2 * eq.member2.N(u * p.L2)) @ wq)
    d3 = 0.5 * p.L3 * ((m.w3(u * p.L3, derivative=1) ** 2 * eq.member3.N(u * p.L3)) @ wq)
    return m.omega, d2 + d3


def test_first_order_formula_of_the_spec():
    """First order, f1 moves by -3.52 % (clamped/clamped) and -8.73 % (spring/clamped) at the table's point."""
    for (sh, el), ref in (((C, C), -3.52), ((S100, C), -8.73)):
        w, d = _kg_first_order(P, 0.0, math.radians(90), sh, el, 1, g=G)
        assert abs(100 * 0.5 * d[0] / w[0] ** 2 - ref) < 0.005 + 1e-4


@pytest.mark.parametrize("joints", [(C, C), (S100, S100), (C, SpringHinge(K=20.0))])
def test_small_gravity_shift_is_the_first_order_formula(joints):
    """The exact shift of w_j^2 over d(w_j^2) = sum int N (w_j')^2: ratio -> 1 linearly in g (its deviation
    falls tenfold from g/100 to g/1000), modes 1..8, link 3 at an angle so that both links are loaded."""
    sh, el = joints
    th2, th3 = 0.3, math.radians(50)
    w0, d = _kg_first_order(P, th2, th3, sh, el, 8)
    dev = []
    for g in (G / 100, G / 1000):
        w = _solve(theta2=th2, theta3=th3, shoulder=sh, elbow=el, n_modes=8, gravity=g).omega
        ratio = (w**2 - w0**2) / (g * d)
        dev.append(np.abs(ratio - 1.0))
    assert np.all(dev[0] < 2e-2) and np.all(dev[1] < 2e-3)
    big = dev[0] > 1e-5
    np.testing.assert_allclose(dev[0][big] / dev[1][big], 10.0, rtol=0.05)


def test_hanging_flips_the_sign():
    """theta2 -> pi - theta2 with theta3 fixed reverses both links' preloads: the shifts change sign and are
    opposite to first order (their sum is second order: below 4 % of their size)."""
    for sh, el in ((C, C), (S100, S100)):
        th3 = math.radians(40)
        off = solve_vertical_modes(P, theta3=th3, shoulder=sh, elbow=el, n_modes=6).omega ** 2
        up = _solve(theta2=0.2, theta3=th3, shoulder=sh, elbow=el).omega ** 2 - off
        down = _solve(theta2=math.pi - 0.2, theta3=th3, shoulder=sh, elbow=el).omega ** 2 - off
        # pi - theta2 flips cos(theta2); link 3's angle is theta2 - theta3, so flip theta3 too for an exact mirror
        down_m = _solve(theta2=math.pi - 0.2, theta3=-th3, shoulder=sh, elbow=el).omega ** 2 - off
        assert np.all(np.sign(up) == -np.sign(down_m))
        assert np.all(np.abs(up + down_m) < 0.04 * np.abs(up))
        assert np.sign(up[0]) == -np.sign(down[0])


def test_gravity_to_zero_is_continuous():
    """gravity -> 0 joins the gravity-off model: at g = 1e-12 m/s^2 (a physical shift of ~4e-15) frequencies to
    1e-12 and shapes to 1e-9, though above lambda L = 2.5 the bases are computed quite differently."""
    for sh, el, th3 in ((C, C, 0.7), (S100, SpringHinge(K=300.0), -2.0)):
        off = solve_vertical_modes(P, theta3=th3, shoulder=sh, elbow=el, n_modes=12)
        g = _solve(theta2=0.4, theta3=th3, shoulder=sh, elbow=el, n_modes=12, gravity=1e-12)
        np.testing.assert_allclose(g.omega, off.omega, rtol=1e-12)
        x = np.linspace(0.0, P.L2, 9)
        for f in ("w2", "w3", "u3"):
            a, b = getattr(g, f)(x), getattr(off, f)(x)
            assert np.abs(a - b).max() < 1e-9 * np.abs(b).max()
        assert isinstance(g, PreloadedVerticalModeSet) and type(off).__name__ == "VerticalModeSet"


ORTHO_CASES = [(0.0, 0.0, C, C, 0.0), (0.0, math.radians(90), S100, S100, 0.005), (1.1, -2.5, C, S100, 0.005),
               (math.pi, 0.4, SpringHinge(K=0.0), SpringHinge(K=0.0), 0.0), (2.0, 1.0, SpringHinge(K=2000.0),
                                                                          SpringHinge(K=5.0), 0.005)]


@pytest.mark.parametrize("case", ORTHO_CASES)
def test_orthogonality_in_mass_and_stiffness_up_to_30_modes(case):
    """<i, j> = delta_ij and [i, j] + int N w_i' w_j' = w_i^2 delta_ij (relative) to 1e-9, 30 modes."""
    th2, th3, sh, el, J3 = case
    m = _solve(dataclasses.replace(P, J3=J3), theta2=th2, theta3=th3, shoulder=sh, elbow=el, n_modes=30)
    assert np.all(np.diff(m.omega) > 0) and m.omega[0] > 0
    assert np.abs(m.mass_matrix - np.eye(30)).max() < 1e-9
    w = m.omega
    assert np.abs(m.stiffness_matrix / np.outer(w, w) - np.eye(30)).max() < 1e-9


def test_without_the_geometric_stiffness_the_stiffness_form_fails():
    """The check has teeth: the gravity modes in the gravity-off stiffness form are off-diagonal by >1e-3."""
    m = _solve(theta2=0.0, theta3=math.radians(90), shoulder=S100, elbow=C, n_modes=5)
    from modal.vertical import VerticalFieldSet
    K = VerticalFieldSet.stiffness_product(m)
    w = m.omega
    assert np.abs(K / np.outer(w, w) - np.eye(5)).max() > 1e-3


WW_CASES = [  # (theta2, theta3 [deg], shoulder, elbow, J3, g)
    (0.0, 90.0, S100, S100, 0.0, G), (0.0, 0.0, C, C, 0.0, G), (math.pi, 0.0, C, S100, 0.005, G),
    (0.5, -120.0, SpringHinge(K=40.0), C, 0.0, G), (1.2, 35.0, C, SpringHinge(K=15.0), 0.005, G),
    (2.6, 170.0, SpringHinge(K=500.0), SpringHinge(K=50.0), 0.005, G), (0.0, 60.0, SpringHinge(K=2000.0), S100, 0.0, G),
    (1.9, -60.0, S100, SpringHinge(K=2000.0), 0.005, G), (0.3, 150.0, SpringHinge(K=300.0), C, 0.0, 30.0),
    (3.0, -10.0, SpringHinge(K=0.0), SpringHinge(K=5.0), 0.0, G), (math.pi / 2, 90.0, C, C, 0.005, 60.0),
    (0.8, -10.0, SpringHinge(K=60.0), SpringHinge(K=8.0), 0.005, 25.0),
]


@pytest.mark.parametrize("case", WW_CASES)
def test_count_and_roots_against_an_independent_determinant_scan(case):
    """Never a root missed: the solver's first eight roots are exactly the sign changes of the independent
    collocation determinant det(A - w^2 B) on 1500 points (bisected: to 1e-6), and its Wittrick-Williams count
    equals the number of collocation eigenvalues below every point of that grid."""
    th2, th3_deg, sh, el, J3, g = case
    p = dataclasses.replace(P, J3=J3)
    th3 = math.radians(th3_deg)
    m = _solve(p, theta2=th2, theta3=th3, shoulder=sh, elbow=el, n_modes=9, gravity=g)
    A, B = _equilibrated_pencil(p, th2, th3, sh, el, g, n=20)
    f = m.frequencies_hz
    w = 2 * math.pi * np.geomspace(0.02 * f[0], 0.5 * (f[7] + f[8]), 1500)   # through root 8, short of root 9
    sign = np.array([np.linalg.slogdet(A - x * x * B)[0] for x in w])
    ch = np.flatnonzero(sign[1:] != sign[:-1])

    def det(x):
        sg, ld = np.linalg.slogdet(A - x * x * B)
        return sg * math.exp(ld - ref_ld)

    roots = []
    for i in ch:
        ref_ld = np.linalg.slogdet(A - w[i] ** 2 * B)[1]
        from scipy.optimize import brentq
        roots.append(brentq(det, w[i], w[i + 1], xtol=1e-13 * w[i], rtol=1e-14))
    roots = np.array(roots)
    assert roots.size == 8
    np.testing.assert_allclose(roots, m.omega[:8], rtol=1e-6)
    ev = 2 * math.pi * _frame_frequencies(p, th2, th3, sh, el, g)
    J = m.equation.count(w)
    np.testing.assert_array_equal(J, np.searchsorted(ev, w))


def test_solver_rejects_bad_gravity_input():
    kw = dict(theta3=0.0, shoulder=C, elbow=C)
    with pytest.raises(ValueError, match="theta2 is required"):
        solve_vertical_modes(P, gravity=G, **kw)
    with pytest.raises(ValueError, match="gravity = -1.0"):
        solve_vertical_modes(P, gravity=-1.0, theta2=0.0, **kw)
    with pytest.raises(ValueError, match="gravity = 150.0"):
        solve_vertical_modes(P, gravity=150.0, theta2=0.0, **kw)
    with pytest.raises(ValueError, match="theta2 = 4.0"):
        solve_vertical_modes(P, gravity=G, theta2=4.0, **kw)
    with pytest.raises(ValueError, match="too large for link 2"):
        solve_vertical_modes(P, gravity=100.0, theta2=0.0, **kw)
    with pytest.raises(ValueError, match="statically unstable"):   # -10.5 N m/rad beats K2 = 5 standing
        solve_vertical_modes(P, gravity=G, theta2=0.0, theta3=0.0, shoulder=SpringHinge(K=5.0), elbow=C)
    # gravity off: theta2 not needed, and the result is the plain VerticalModeSet
    assert type(solve_vertical_modes(P, n_modes=2, **kw)).__name__ == "VerticalModeSet"
