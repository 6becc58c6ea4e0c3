"""Gravity's axial preload in the horizontal subsystem (modal.gravity, solve_modes(..., gravity=)).

Independent witnesses coded here: a Chebyshev collocation of the whole horizontal problem (both
beam-column links, link-2 torsion, the elbow and tip bodies, joint 1) written from docs/model.md
sections 3 and 12; a shooting solution of the straight vertical column by scipy's ODE integrator;
the torsion rod's closed form; the first-order perturbation formula; invariants (orthogonality,
gravity -> 0)."""

import dataclasses
import math

import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from modal import ArmParameters, Clamped, PinnedSpring, solve_modes
from modal.gravity import GravityFrequencyEquation, GravityModeSet, solve_gravity_modes
from modal.modes import FieldSet

P = ArmParameters.preset()
G = 9.81
C = Clamped()


def _cheb_on(L, n):
    """Chebyshev points on [0, L] ascending and the first-derivative matrix (Trefethen)."""
    x = np.cos(np.pi * np.arange(n + 1) / n)
    c = np.ones(n + 1); c[0] = c[-1] = 2.0
    c *= (-1.0) ** np.arange(n + 1)
    X = np.tile(x, (n + 1, 1)).T
    D = np.outer(c, 1.0 / c) / (X - X.T + np.eye(n + 1))
    D -= np.diag(D.sum(axis=1))
    return (1.0 - x) * L / 2.0, -D * 2.0 / L


def _preloads(p, theta2, theta3, g):
    c2, c23 = math.cos(theta2), math.cos(theta2 - theta3)
    N2 = lambda x: -g * c2 * (p.rho2 * (p.L2 - x) + p.Mc + p.rho3 * p.L3 + p.Mtip)  # noqa: E731
    N3 = lambda x: -g * c23 * (p.rho3 * (p.L3 - x) + p.Mtip)  # noqa: E731
    return N2, g * c2 * p.rho2, N3, g * c23 * p.rho3


def _pencil(p, theta2, theta3, joint, g, *, torsion=True, n=24):
    """The collocated horizontal problem A v = w^2 B v: fields y2, y3 (and T2) on n + 1 points each, theta1 for
    the pinned joint; the rows of docs/model.md 3.1-3.3 with every shear EI y''' - N y' (section 12)."""
    c, s = math.cos(theta3), math.sin(theta3)
    s2, c2 = math.sin(theta2), math.cos(theta2)
    N2, dN2, N3, dN3 = _preloads(p, theta2, theta3, g)
    x2, D2 = _cheb_on(p.L2, n)
    x3, D3 = _cheb_on(p.L3, n)
    m = n + 1
    i2, i3, it = slice(0, m), slice(m, 2 * m), slice(2 * m, 3 * m)
    size = (3 if torsion else 2) * m
    pinned = isinstance(joint, PinnedSpring)
    k1 = size
    if pinned:
        size += 1
    rows = []

    def row(terms_a, terms_b=()):
        a, b = np.zeros(size), np.zeros(size)
        for sl, v in terms_a:
            a[sl] += v
        for sl, v in terms_b:
            b[sl] += v
        rows.append((a, b))

    for sl, x, D, EI, rho, N, dN in ((i2, x2, D2, p.EI2, p.rho2, N2, dN2), (i3, x3, D3, p.EI3, p.rho3, N3, dN3)):
        Op = EI * np.linalg.matrix_power(D, 4) - N(x)[:, None] * (D @ D) - dN * D
        for k in range(2, n - 1):
            row([(sl, Op[k])], [(sl.start + k, rho)])
    if torsion:
        Op = -p.GJ2 * (D2 @ D2)
        for k in range(1, n):
            row([(it, Op[k])], [(it.start + k, p.b2)])

    def ev(sl, D, end, d):
        return sl, (np.linalg.matrix_power(D, d)[end] if d else np.eye(m)[end])

    y2 = lambda e, d: ev(i2, D2, e, d)  # noqa: E731
    y3 = lambda e, d: ev(i3, D3, e, d)  # noqa: E731
    t2 = lambda e, d: ev(it, D2, e, d)  # noqa: E731

    def sc(f, term):
        return term[0], f * term[1]

    row([y2(0, 0)])
    if pinned:
        row([y2(0, 1), (k1, -s2)])
        if torsion:
            row([t2(0, 0)] + ([(k1, -c2)] if joint.root_twist else []))
        bal = [sc(s2 * p.EI2, y2(0, 2)), (k1, -joint.K1)]
        if joint.root_twist:
            bal.append(sc(c2 * p.GJ2, t2(0, 1)))
        row(bal, [(k1, -p.J1)])
    else:
        row([y2(0, 1)])
        if torsion:
            row([t2(0, 0)])
    row([y3(0, 0), sc(-1.0, y2(-1, 0))])
    row([y3(0, 1), sc(-c, y2(-1, 1))] + ([sc(s, t2(-1, 0))] if torsion else []))
    row([sc(p.EI2, y2(-1, 2)), sc(-c * p.EI3, y3(0, 2))], [sc(p.Ic, y2(-1, 1))])
    row([sc(p.EI2, y2(-1, 3)), sc(-N2(p.L2), y2(-1, 1)), sc(-p.EI3, y3(0, 3)), sc(N3(0.0), y3(0, 1))],
        [sc(-p.Mc, y2(-1, 0))])
    if torsion:
        row([sc(p.GJ2, t2(-1, 1)), sc(s * p.EI3, y3(0, 2))], [sc(p.Jc(theta3), t2(-1, 0))])
    row([sc(p.EI3, y3(-1, 2))], [sc(p.Itip, y3(-1, 1))])
    row([sc(p.EI3, y3(-1, 3)), sc(-N3(p.L3), y3(-1, 1))], [sc(-p.Mtip, y3(-1, 0))])
    A = np.array([r[0] for r in rows]); B = np.array([r[1] for r in rows])
    assert A.shape == (size, size)
    w_ref = 2 * math.pi * 10.0
    for _ in range(3):  # positive constant row and column scalings keep eigenvalues and det's sign changes
        r = np.abs(A).max(axis=1) + w_ref**2 * np.abs(B).max(axis=1)
        A, B = A / r[:, None], B / r[:, None]
        cc = np.abs(A).max(axis=0) + w_ref**2 * np.abs(B).max(axis=0)
        A, B = A / cc[None, :], B / cc[None, :]
    return A, B


def _collocation_omega(*args, **kw):
    A, B = _pencil(*args, **kw)
    e = scipy.linalg.eigvals(A, B)
    e = e[np.isfinite(e) & (np.abs(e.imag) < 1e-8 * np.abs(e.real))].real
    return np.sqrt(np.sort(e[e > 0]))


def _collocation_omega_bound(*args, n_roots, **kw):
    """The first ``n_roots`` collocation roots and the round-off bound of each (relative, in omega).

    QZ is backward stable: the computed eigenvalue lambda_i of the pencil is exact for (A + E, B + F) with
    ||E|| <= c eps ||A||, ||F|| <= c eps ||B|| and c a small constant; to first order lambda_i then moves by
    at most c eps kappa_i (||A|| + lambda_i ||B||), kappa_i = ||y_i|| ||x_i|| / |y_i^H B x_i| (left and right
    eigenvectors), and omega by half that relative. c = 4 here. At n = 24 the collocation's truncation is far
    below this (the error grows with n: round-off), so this is the witness's whole accuracy."""
    A, B = _pencil(*args, **kw)
    w, vl, vr = scipy.linalg.eig(A, B, left=True, right=True)
    ok = np.isfinite(w) & (np.abs(w.imag) < 1e-8 * np.abs(w.real)) & (w.real > 0)
    idx = np.flatnonzero(ok)
    idx = idx[np.argsort(w[idx].real)][:n_roots]
    lam = w[idx].real
    kappa = np.array([np.linalg.norm(vl[:, i]) * np.linalg.norm(vr[:, i]) / abs(vl[:, i].conj() @ B @ vr[:, i])
                      for i in idx])
    rel = 4 * np.finfo(float).eps * kappa * (np.linalg.norm(A, 2) + lam * np.linalg.norm(B, 2)) / lam
    return np.sqrt(lam), rel / 2


def test_collocation_witness_reproduces_the_gravity_off_solver():
    """The witness itself, without gravity: the first eight roots of today's exact solver (to 1e-12) within
    the collocation's own round-off bound (_collocation_omega_bound: about 3e-7 here; measured errors 6e-9
    to 3e-8, depending on the BLAS kernel)."""
    for th2, th3, j in ((math.pi / 2, 0.4, C), (1.0, -2.0, PinnedSpring(K1=100.0, root_twist=True))):
        ref = solve_modes(P, theta2=th2, theta3=th3, joint=j, n_modes=8).omega
        om, rel = _collocation_omega_bound(P, th2, th3, j, 0.0, n_roots=8)
        assert np.all(np.abs(om / ref - 1) <= rel + 1e-12), (np.abs(om / ref - 1), rel)
        assert rel.max() < 1e-6  # the witness is still a sharp one


# ------------------------------------------------------------------------------- the vertical column
def _column_shooting(p, theta2, g, n_roots):
    """Independent: the straight column (theta3 = 0) by shooting. From the clamped root the two free Cauchy data
    y'', y''' are integrated (scipy DOP853) through link 2, the elbow's jump conditions (continuity of y, y';
    moment jump w^2 Ic y'; shear jump -w^2 Mc y and the preload's N2(L2) - N3(0)), link 3; the tip's two
    conditions give a 2 x 2 determinant whose sign changes are the bending frequencies."""
    N2, dN2, N3, dN3 = _preloads(p, theta2, 0.0, g)

    def field(EI, rho, N, dN, w):
        return lambda x, y: [y[1], y[2], y[3], (N(x) * y[2] + dN * y[1] + rho * w * w * y[0]) / EI]

    def tip(w):
        out = []
        for y0 in ([0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]):
            a = solve_ivp(field(p.EI2, p.rho2, N2, dN2, w), (0.0, p.L2), y0, method="DOP853", rtol=1e-12,
                          atol=1e-14).y[:, -1]
            m2 = p.EI2 * a[2] - w * w * p.Ic * a[1]            # EI3 y3''(0)  (E3 with c = 1)
            v2 = p.EI2 * a[3] - N2(p.L2) * a[1] + w * w * p.Mc * a[0]   # (EI3 y3''' - N3 y3')(0)  (E4)
            b0 = [a[0], a[1], m2 / p.EI3, (v2 + N3(0.0) * a[1]) / p.EI3]
            b = solve_ivp(field(p.EI3, p.rho3, N3, dN3, w), (0.0, p.L3), b0, method="DOP853", rtol=1e-12,
                          atol=1e-14).y[:, -1]
            out.append([p.EI3 * b[2] - w * w * p.Itip * b[1],
                        p.EI3 * b[3] - N3(p.L3) * b[1] + w * w * p.Mtip * b[0]])
        return np.linalg.det(np.array(out))

    ws = np.geomspace(2.0, 2000.0, 400)
    d = np.array([tip(w) for w in ws])
    roots = [brentq(tip, ws[i], ws[i + 1], xtol=1e-12, rtol=1e-13) for i in np.flatnonzero(np.sign(d[1:]) != np.sign(d[:-1]))]
    return np.array(roots[:n_roots])


def _torsion_roots(p, n):
    """Closed form: the clamped torsion rod T = sin(k x) with the elbow inertia, GJ2 k cos(k L2) = Jc w^2 sin(k L2)."""
    at = math.sqrt(p.b2 / p.GJ2)
    f = lambda w: p.GJ2 * at * w * math.cos(at * w * p.L2) - p.Jc(0.0) * w * w * math.sin(at * w * p.L2)  # noqa: E731
    ws = np.linspace(1.0, 40000.0, 40000)
    d = np.array([f(w) for w in ws])
    return np.array([brentq(f, ws[i], ws[i + 1], xtol=1e-12) for i in np.flatnonzero(np.sign(d[1:]) != np.sign(d[:-1]))][:n])


@pytest.mark.parametrize("theta2, f1_shift", [(0.0, -7.1), (math.pi, 6.6)], ids=["standing", "hanging"])
def test_vertical_column_against_shooting_and_torsion_closed_form(theta2, f1_shift):
    """theta3 = 0, link 2 standing (theta2 = 0) or hanging (pi), clamped: the bending frequencies against the
    independent shooting solution to 1e-6 (the first six), the torsion frequency unmoved by the preload
    and equal to its closed form; f1 moves by the column's -7.1 % / +6.6 % (to its printed 0.1 point)."""
    m = solve_modes(P, theta2=theta2, theta3=0.0, joint=C, n_modes=8, gravity=G)
    off = solve_modes(P, theta2=theta2, theta3=0.0, joint=C, n_modes=8)
    tors = np.abs(m.eta([P.L2])[:, 0]) > 1e-6 * np.abs(m.phi([P.L2], derivative=1)[:, 0]).max()
    assert tors.sum() == 1   # one torsion mode among the first eight; decoupled: no bending in it
    k = int(np.flatnonzero(tors)[0])
    assert np.abs(m.phi(np.linspace(0, P.L2, 5))[k]).max() < 1e-9
    np.testing.assert_allclose(m.omega[k], _torsion_roots(P, 1)[0], rtol=1e-9)
    np.testing.assert_allclose(m.omega[k], off.omega[k], rtol=1e-12)
    bend = m.omega[~tors][:6]
    np.testing.assert_allclose(bend, _column_shooting(P, theta2, G, 6), rtol=1e-6)
    shift = 100 * (m.omega[0] / off.omega[0] - 1)
    assert abs(shift - f1_shift) < 0.05 + 1e-9


def test_level_straight_arm_has_no_axial_preload():
    """theta2 = 90 deg, theta3 = 0: both links level, N = 0 everywhere: the frequencies of the gravity-off model
    (to round-off: the preloaded member's series differs from modal.basis only in summation)."""
    m = solve_modes(P, theta2=math.pi / 2, theta3=0.0, joint=C, n_modes=10, gravity=G)
    off = solve_modes(P, theta2=math.pi / 2, theta3=0.0, joint=C, n_modes=10)
    np.testing.assert_allclose(m.omega, off.omega, rtol=1e-12)


# ------------------------------------------------------------------------------- general configurations
WW_CASES = [  # (theta2, theta3 [deg], joint, torsion, g)
    (0.0, 0.0, C, True, G), (math.pi, 0.0, C, True, G), (math.pi / 2, 90.0, C, True, G),
    (math.pi / 2, -90.0, C, True, G), (math.pi / 2, 90.0, PinnedSpring(K1=100.0), True, G),
    (0.4, 60.0, PinnedSpring(K1=50.0, root_twist=True), True, G), (2.5, -130.0, PinnedSpring(K1=300.0), True, G),
    (1.2, 170.0, C, False, G), (0.2, -30.0, PinnedSpring(K1=2000.0, root_twist=True), True, 30.0),
    (2.9, 45.0, PinnedSpring(K1=20.0), False, 60.0), (1.0, 120.0, C, True, 45.0),
    (math.pi / 2, 30.0, PinnedSpring(K1=100.0, root_twist=True), True, G),
]


@pytest.mark.parametrize("case", WW_CASES)
def test_count_and_roots_against_an_independent_determinant_scan(case):
    """Never a root missed: the solver's first eight roots are exactly the sign changes of the collocation
    determinant det(A - w^2 B) on 1500 points (each bisected: to 1e-6), and the Wittrick-Williams count equals
    the number of collocation eigenvalues below every point of that grid."""
    th2, th3_deg, joint, torsion, g = case
    th3 = math.radians(th3_deg)
    m = solve_modes(P, theta2=th2, theta3=th3, joint=joint, n_modes=9, torsion=torsion, gravity=g)
    assert isinstance(m, GravityModeSet)
    A, B = _pencil(P, th2, th3, joint, g, torsion=torsion)
    f = m.omega
    w = np.geomspace(0.02 * f[0], 0.5 * (f[7] + f[8]), 1500)
    sign = np.array([np.linalg.slogdet(A - x * x * B)[0] for x in w])
    ch = np.flatnonzero(sign[1:] != sign[:-1])
    roots = []
    for i in ch:
        ref_ld = np.linalg.slogdet(A - w[i] ** 2 * B)[1]

        def det(x):
            sg, ld = np.linalg.slogdet(A - x * x * B)
            return sg * math.exp(ld - ref_ld)

        roots.append(brentq(det, w[i], w[i + 1], xtol=1e-13 * w[i], rtol=1e-14))
    assert len(roots) == 8
    np.testing.assert_allclose(roots, f[:8], rtol=1e-6)
    ev = _collocation_omega(P, th2, th3, joint, g, torsion=torsion)
    np.testing.assert_array_equal(m.equation.count(w), np.searchsorted(ev, w))


ORTHO_CASES = [(0.0, 0.0, C), (math.pi / 2, math.radians(90), PinnedSpring(K1=100.0)),
               (2.2, -1.0, PinnedSpring(K1=50.0, root_twist=True)), (0.3, 2.5, C)]


@pytest.mark.parametrize("case", ORTHO_CASES)
def test_orthogonality_in_the_preloaded_inner_product_30_modes(case):
    """<i, j> = delta_ij (Eq. (37), unchanged) and [i, j] + int N y_i' y_j' = w_i^2 delta_ij (relative), to 1e-9."""
    th2, th3, joint = case
    m = solve_modes(P, theta2=th2, theta3=th3, joint=joint, n_modes=30, gravity=G)
    assert np.all(np.diff(m.omega) > 0) and m.omega[0] > 0
    assert np.abs(m.mass_matrix - np.eye(30)).max() < 1e-9
    w = m.omega
    assert np.abs(m.stiffness_matrix / np.outer(w, w) - np.eye(30)).max() < 1e-9
    # teeth: without the geometric stiffness the same modes are not K-orthogonal
    K0 = FieldSet.stiffness_product(m)
    assert np.abs(K0 / np.outer(w, w) - np.eye(30)).max() > 1e-4


def test_small_gravity_shift_is_the_first_order_formula():
    """d(w_j^2)/dg = int N2/g y2j'^2 + int N3/g y3j'^2 on the gravity-off mass-normalized modes: the exact
    shift's ratio to it tends to 1 linearly (tenfold closer from g/100 to g/1000), modes 1..8."""
    th2, th3, joint = 0.3, math.radians(50), PinnedSpring(K1=100.0, root_twist=True)
    off = solve_modes(P, theta2=th2, theta3=th3, joint=joint, n_modes=8)
    eq = GravityFrequencyEquation(P, th2, th3, joint, gravity=1.0)
    t, wq = np.polynomial.legendre.leggauss(120)
    u = 0.5 * (t + 1.0)
    d = (0.5 * P.L2 * (off.phi(u * P.L2, derivative=1) ** 2 * eq.member2.N(u * P.L2)) @ wq
         + 0.5 * P.L3 * (off.psi(u * P.L3, derivative=1) ** 2 * eq.member3.N(u * P.L3)) @ wq)
    dev = []
    for g in (G / 100, G / 1000):
        w = solve_modes(P, theta2=th2, theta3=th3, joint=joint, n_modes=8, gravity=g).omega
        dev.append(np.abs((w**2 - off.omega**2) / (g * d) - 1.0))
    assert np.all(dev[0] < 2e-2) and np.all(dev[1] < 2e-3)
    big = dev[0] > 1e-5
    np.testing.assert_allclose(dev[0][big] / dev[1][big], 10.0, rtol=0.05)


def test_gravity_to_zero_is_continuous():
    """g = 1e-12: frequencies to 1e-12 and shapes to 1e-9 of the gravity-off model (bases computed differently)."""
    for th2, th3, joint in ((0.7, 0.7, C), (2.0, -2.0, PinnedSpring(K1=300.0, root_twist=True))):
        off = solve_modes(P, theta2=th2, theta3=th3, joint=joint, n_modes=12)
        g = solve_modes(P, theta2=th2, theta3=th3, joint=joint, n_modes=12, gravity=1e-12)
        np.testing.assert_allclose(g.omega, off.omega, rtol=1e-12)
        x = np.linspace(0.0, P.L2, 9)
        for f in ("phi", "psi", "eta"):
            a, b = getattr(g, f)(x), getattr(off, f)(x)
            assert np.abs(a - b).max() < 1e-9 * np.abs(b).max()
        assert isinstance(g, GravityModeSet) and type(off).__name__ == "ModeSet"


def test_gravity_off_is_todays_model_exactly():
    """gravity = 0 (default or explicit) returns today's ModeSet, bit for bit (frequencies, coefficients)."""
    kw = dict(theta2=1.1, theta3=0.6, joint=PinnedSpring(K1=100.0), n_modes=6)
    a, b = solve_modes(P, **kw), solve_modes(P, gravity=0.0, **kw)
    assert type(a) is type(b) and type(a).__name__ == "ModeSet"
    assert np.array_equal(a.omega, b.omega) and np.array_equal(a.coefficients, b.coefficients)


def test_bad_gravity_input():
    kw = dict(theta2=0.0, theta3=0.0, joint=C)
    with pytest.raises(ValueError, match="gravity = -1.0"):
        solve_modes(P, gravity=-1.0, **kw)
    with pytest.raises(ValueError, match="gravity = 150.0"):
        solve_modes(P, gravity=150.0, **kw)
    with pytest.raises(ValueError, match="theta2 = 4.0"):
        solve_modes(P, gravity=G, theta2=4.0, theta3=0.0, joint=C)
    with pytest.raises(ValueError, match="too large for link 2"):
        solve_modes(dataclasses.replace(P, EI2=2.0), gravity=G, **kw)
    with pytest.raises(ValueError, match="statically unstable"):   # a free joint: neutral (N-only energy)
        solve_modes(P, gravity=G, theta2=0.5, theta3=0.0, joint=PinnedSpring(K1=0.0))
    with pytest.raises(ValueError, match="must be > 0"):
        GravityFrequencyEquation(P, 0.0, 0.0, C, gravity=0.0)
    with pytest.raises(TypeError, match="params"):
        solve_gravity_modes(object(), gravity=G, **kw)
