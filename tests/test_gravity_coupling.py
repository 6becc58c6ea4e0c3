"""The bending-torsion coupling under the weights' in-plane moment, and the sag to first order (modal.gravity:
solve_modes(..., gravity=, coupling=True / sag=True); modal.preloaded.CoupledBendingTorsionMember).

Independent witnesses coded here: a Rayleigh-Ritz solution of the whole horizontal problem written from the
energy alone (docs/model.md 12.3: Legendre polynomials for y2, T2, y3 on each link, the joint and elbow
kinematics as constraints, no boundary row of the exact solver used), a Chebyshev collocation of the clamped
coupled member, the gravity-off member witnesses (PreloadedBendingMember and the torsion rod), invariants
(self-adjointness, orthogonality, the rigid turn about the vertical), and the FE shifts printed in
fe_reference/README.md (the gravity witness; copied here as numbers)."""

import math

import numpy as np
import pytest
import scipy.linalg

from modal import ArmParameters, Clamped, PinnedSpring, solve_modes
from modal.basis import torsion_end_values
from modal.frequency import rod_member
from modal.gravity import CoupledGravityFrequencyEquation, CoupledGravityModeSet
from modal.modes import FieldSet
from modal.preloaded import CoupledBendingTorsionMember, PreloadedBendingMember

P = ArmParameters.preset()
G = 9.81
C = Clamped()
Poly = np.polynomial.polynomial
Leg = np.polynomial.legendre


# ------------------------------------------------------------------------------- the energy, coded here
def _resultants(p, theta2, theta3, g):
    """(N, p, q, r) of link 2 and (N, p3, r3) of link 3 as callables, from docs/model.md 12.3 (no sag)."""
    s2, c2 = math.sin(theta2), math.cos(theta2)
    s23, c23 = math.sin(theta2 - theta3), math.cos(theta2 - theta3)
    mb2 = lambda x: p.rho2 * (p.L2 - x) + p.Mc + p.rho3 * p.L3 + p.Mtip  # noqa: E731
    mb3 = lambda x: p.rho3 * (p.L3 - x) + p.Mtip  # noqa: E731
    M2 = lambda x: (g * s2 * (p.rho2 * (p.L2 - x) ** 2 / 2 + (p.Mc + p.rho3 * p.L3 + p.Mtip) * (p.L2 - x))  # noqa: E731
                    + g * s23 * (p.rho3 * p.L3**2 / 2 + p.Mtip * p.L3))
    M3 = lambda x: g * s23 * (p.rho3 * (p.L3 - x) ** 2 / 2 + p.Mtip * (p.L3 - x))  # noqa: E731
    V2 = lambda x: -g * s2 * mb2(x)  # noqa: E731
    V3 = lambda x: -g * s23 * mb3(x)  # noqa: E731
    return dict(N2=lambda x: -g * c2 * mb2(x), N3=lambda x: -g * c23 * mb3(x), M2=M2, M3=M3, V2=V2, V3=V3, mb2=mb2)


def _basis(n, L, x, d, order=2):
    """The Ritz witnesses' basis in xi = 2x/L - 1: 1, xi (bending only), and the order-fold integrals of the
    Legendre polynomials (so that the strain, y'' or T', is a Legendre series: a well-conditioned stiffness);
    d-th x-derivative at x, (len(x), n+1)."""
    xi = 2 * np.asarray(x) / L - 1
    out = np.empty((np.size(x), n + 1))
    for k in range(n + 1):
        if k < order:
            c = np.zeros(k + 1); c[k] = 1.0
        else:
            c = np.zeros(k - order + 1); c[-1] = 1.0
            c = Leg.legint(c, order, lbnd=-1)
        out[:, k] = Leg.legval(xi, Leg.legder(c, d) if d else c) * (2 / L) ** d
    return out


def _eigen(p, theta2, theta3, joint, K, Mm, end, slices, size):
    """Both Ritz witnesses' common end: the bodies' inertia, the joint spring, the root and elbow kinematics as
    constraints (a null space), and the eigenvalues w^2 of the reduced problem."""
    iy2, it2, iy3, ith = slices
    c, s = math.cos(theta3), math.sin(theta3)
    for vec, mass in ((end(iy2, p.L2, p.L2, 0), p.Mc), (end(iy2, p.L2, p.L2, 1), p.Ic),
                      (end(it2, p.L2, p.L2, 0), p.Jc(theta3)), (end(iy3, p.L3, p.L3, 0), p.Mtip),
                      (end(iy3, p.L3, p.L3, 1), p.Itip)):
        Mm = Mm + mass * np.outer(vec, vec)
    cons = [end(iy2, p.L2, 0.0, 0), end(iy2, p.L2, 0.0, 1), end(it2, p.L2, 0.0, 0),
            end(iy3, p.L3, 0.0, 0) - end(iy2, p.L2, p.L2, 0),
            end(iy3, p.L3, 0.0, 1) - c * end(iy2, p.L2, p.L2, 1) + s * end(it2, p.L2, p.L2, 0)]
    if isinstance(joint, PinnedSpring):
        e = np.zeros(size); e[ith] = 1.0
        K = K + joint.K1 * np.outer(e, e); Mm = Mm + p.J1 * np.outer(e, e)
        cons[1] = cons[1] - math.sin(theta2) * e
        if joint.root_twist:
            cons[2] = cons[2] - math.cos(theta2) * e
    Z = scipy.linalg.null_space(np.array(cons))
    return scipy.linalg.eigh(Z.T @ K @ Z, Z.T @ Mm @ Z, eigvals_only=True)


def _ritz(p, theta2, theta3, joint, g, *, sag=False, n=18, nq=64):
    """Rayleigh-Ritz on the energy: U = 1/2 int EI y2''^2 + GJ T2'^2 + N2 y2'^2 + int (M2/2)(T2 y2'' - y2' T2')
    - (V2/2) T2 y2' (+ the sag's curvature -EI k0 T y'' + GJ k0 T' y') + 1/2 int EI3 y3''^2 + N3 y3'^2
    + T3 int (M3/2) y3'' - (V3/2) y3' (- EI3 k03 T3 y3'') + K1 theta1^2 / 2; kinetic energy of Eq. (37).
    Returns the eigenvalues w^2 (ascending)."""
    R = _resultants(p, theta2, theta3, g)
    EI2v, EI3v = p.in_plane_rigidities()
    N2, N3 = R["N2"], R["N3"]
    pin = isinstance(joint, PinnedSpring)
    if sag:
        return _ritz_sagged(p, theta2, theta3, joint, g, n=n, nq=nq)
    t, wq = Leg.leggauss(nq)
    u = 0.5 * (t + 1.0)

    vals = lambda L, x, d, order=2: _basis(n, L, x, d, order)  # noqa: E731

    nb = n + 1
    iy2, it2, iy3 = slice(0, nb), slice(nb, 2 * nb), slice(2 * nb, 3 * nb)
    ith = 3 * nb
    size = 3 * nb + (1 if pin else 0)
    x2, x3 = u * p.L2, u * p.L3
    w2, w3 = wq * p.L2 / 2, wq * p.L3 / 2
    Y2 = [vals(p.L2, x2, d) for d in range(3)]; T2 = [vals(p.L2, x2, d, 1) for d in range(2)]
    Y3 = [vals(p.L3, x3, d) for d in range(3)]

    def emb(sl, A):
        out = np.zeros((A.shape[0], size)); out[:, sl] = A; return out

    y2, y2x, y2xx = (emb(iy2, A) for A in Y2)
    t2, t2x = (emb(it2, A) for A in T2)
    y3, y3x, y3xx = (emb(iy3, A) for A in Y3)
    end = lambda sl, L, x, d: emb(sl, vals(L, [x], d, 1 if sl is it2 else 2))[0]  # noqa: E731
    c, s = math.cos(theta3), math.sin(theta3)
    T3 = s * end(iy2, p.L2, p.L2, 1) + c * end(it2, p.L2, p.L2, 0)
    M2, V2, M3, V3 = R["M2"](x2), R["V2"](x2), R["M3"](x3), R["V3"](x3)
    pc2, qc2, rc2 = 0.5 * M2, -0.5 * M2, -0.5 * V2
    pc3, rc3 = 0.5 * M3, -0.5 * V3
    if sag:
        pc2 = pc2 - p.EI2 * M2 / EI2v; qc2 = qc2 + p.GJ2 * M2 / EI2v; pc3 = pc3 - p.EI3 * M3 / EI3v
    q = lambda A, wgt, B: (A * wgt[:, None]).T @ B  # noqa: E731
    K = (q(y2xx, w2 * p.EI2, y2xx) + q(t2x, w2 * p.GJ2, t2x) + q(y2x, w2 * N2(x2), y2x)
         + q(y3xx, w3 * p.EI3, y3xx) + q(y3x, w3 * N3(x3), y3x))
    X = q(t2, w2 * pc2, y2xx) + q(t2x, w2 * qc2, y2x) + q(t2, w2 * rc2, y2x)
    l3 = (w3 * pc3) @ y3xx + (w3 * rc3) @ y3x
    X += np.outer(T3, l3)
    K += X + X.T
    Mm = q(y2, w2 * p.rho2, y2) + q(t2, w2 * p.b2, t2) + q(y3, w3 * p.rho3, y3)
    return _eigen(p, theta2, theta3, joint, K, Mm, end, (iy2, it2, iy3, ith), size)


def _elastica(p, theta2, theta3, g):
    """The exact in-plane sag by scipy's solve_bvp (independent of modal.gravity.SaggedState's shooting):
    theta' = M / EIv, M' = -g m_b sin(theta) on both links (arc length s over 0..L2+L3, the elbow's jump
    -theta3 in theta, M continuous, M = 0 at the tip). Returns callables theta(link, x), M(link, x)."""
    from scipy.integrate import solve_bvp
    EI2v, EI3v = p.in_plane_rigidities()
    L2, L3 = p.L2, p.L3
    mb2 = lambda x: p.rho2 * (L2 - x) + p.Mc + p.rho3 * L3 + p.Mtip  # noqa: E731
    mb3 = lambda x: p.rho3 * (L3 - x) + p.Mtip  # noqa: E731
    # the two links mapped onto one interval t in [0, 1]: link 2 at x = t L2, link 3 at x = t L3
    def f(t, y):
        th2, M2, th3, M3 = y
        return np.vstack([L2 * M2 / EI2v, -L2 * g * mb2(t * L2) * np.sin(th2),
                          L3 * M3 / EI3v, -L3 * g * mb3(t * L3) * np.sin(th3)])
    def bc(ya, yb):
        return np.array([ya[0] - theta2, yb[1] - ya[3], ya[2] - (yb[0] - theta3), yb[3]])
    t = np.linspace(0.0, 1.0, 41)
    y0 = np.vstack([np.full_like(t, theta2), np.zeros_like(t), np.full_like(t, theta2 - theta3), np.zeros_like(t)])
    sol = solve_bvp(f, bc, t, y0, tol=1e-11, bc_tol=1e-12, max_nodes=100000)
    assert sol.status == 0, sol.message
    def theta(link, x):
        return sol.sol(np.asarray(x) / (L2 if link == 2 else L3))[0 if link == 2 else 2]
    def M(link, x):
        return sol.sol(np.asarray(x) / (L2 if link == 2 else L3))[1 if link == 2 else 3]
    return theta, M, (lambda link, x: mb2(x) if link == 2 else mb3(x))


def _ritz_sagged(p, theta2, theta3, joint, g, *, n=18, nq=64):
    """Rayleigh-Ritz on the exact second-order energy about the exact sag, written unreduced (docs/model.md 12.4):
    on each link, with k0 = M/EIv, N = -g m_b cos(theta), V = -g m_b sin(theta),
    1/2 int [EI (y'' - k0 T)^2 + GJ (T' + k0 y')^2 + N y'^2 - V y' T + M (T y'' - y' T') - M k0 (y'^2 + T^2)],
    link 3 torsion-rigid: T3(x) = T3(0) - int_0^x k0 y3' (zero twist strain), the joint and elbow kinematics as
    constraints; kinetic energy of Eq. (37). Returns the eigenvalues w^2 (ascending)."""
    theta, Mf, mb = _elastica(p, theta2, theta3, g)
    EI2v, EI3v = p.in_plane_rigidities()
    pin = isinstance(joint, PinnedSpring)
    t, wq = Leg.leggauss(nq)
    u = 0.5 * (t + 1.0)

    vals = lambda L, x, d, order=2: _basis(n, L, x, d, order)  # noqa: E731

    nb = n + 1
    iy2, it2, iy3 = slice(0, nb), slice(nb, 2 * nb), slice(2 * nb, 3 * nb)
    ith = 3 * nb
    size = 3 * nb + (1 if pin else 0)
    x2, x3 = u * p.L2, u * p.L3
    w2, w3 = wq * p.L2 / 2, wq * p.L3 / 2

    def emb(sl, A):
        out = np.zeros((A.shape[0], size)); out[:, sl] = A; return out

    end = lambda sl, L, x, d: emb(sl, vals(L, [x], d, 1 if sl is it2 else 2))[0]  # noqa: E731
    c, s = math.cos(theta3), math.sin(theta3)
    y2, y2x, y2xx = (emb(iy2, vals(p.L2, x2, d)) for d in range(3))
    t2, t2x = (emb(it2, vals(p.L2, x2, d, 1)) for d in range(2))
    y3, y3x, y3xx = (emb(iy3, vals(p.L3, x3, d)) for d in range(3))
    T3e = s * end(iy2, p.L2, p.L2, 1) + c * end(it2, p.L2, p.L2, 0)
    # link 3's twist: T3e - int_0^x k0 y3', by Gauss on [0, x] at every quadrature point
    k03 = lambda x: Mf(3, x) / EI3v  # noqa: E731
    I3 = np.zeros((nq, size))
    for i, xi in enumerate(x3):
        sx = 0.5 * (t + 1.0) * xi
        I3[i] = (0.5 * xi * wq * k03(sx)) @ emb(iy3, vals(p.L3, sx, 1))
    t3 = T3e[None, :] - I3
    t3x = -(k03(x3)[:, None] * y3x)
    K = np.zeros((size, size))
    q = lambda A, wgt, B: (A * wgt[:, None]).T @ B  # noqa: E731
    for (L, xq, wl, y, yx, yxx, T, Tx, EI, EIv, GJ, link) in (
            (p.L2, x2, w2, y2, y2x, y2xx, t2, t2x, p.EI2, EI2v, p.GJ2, 2),
            (p.L3, x3, w3, y3, y3x, y3xx, t3, t3x, p.EI3, EI3v, 0.0, 3)):
        th, M = theta(link, xq), Mf(link, xq)
        k0 = M / EIv
        N, V = -g * mb(link, xq) * np.cos(th), -g * mb(link, xq) * np.sin(th)
        b = yxx - k0[:, None] * T
        K += q(b, wl * EI, b) + q(yx, wl * N, yx) - 0.5 * (q(yx, wl * V, T) + q(T, wl * V, yx))
        K += 0.5 * (q(T, wl * M, yxx) + q(yxx, wl * M, T)) - 0.5 * (q(yx, wl * M, Tx) + q(Tx, wl * M, yx))
        K -= q(yx, wl * M * k0, yx) + q(T, wl * M * k0, T)
        if GJ:
            a = Tx + k0[:, None] * yx
            K += q(a, wl * GJ, a)
    Mm = q(y2, w2 * p.rho2, y2) + q(t2, w2 * p.b2, t2) + q(y3, w3 * p.rho3, y3)
    return _eigen(p, theta2, theta3, joint, K, Mm, end, (iy2, it2, iy3, ith), size)


CONFIGS = [  # theta2, theta3, joint, g, sag
    (math.pi / 2, 0.0, C, G, False),
    (math.pi / 2, math.pi / 2, C, G, False),
    (math.pi / 2, -math.pi / 2, C, G, False),
    (math.pi / 2, 0.7, PinnedSpring(K1=100.0, root_twist=True), G, False),
    (math.pi / 2, -1.2, PinnedSpring(K1=50.0), G, False),
    (2.2, -0.3, PinnedSpring(K1=300.0, root_twist=True), G, False),
    (1.0, 2.0, C, G, False),
    (2.6, -1.0, PinnedSpring(K1=20.0, root_twist=True), 30.0, False),
    (math.pi / 2, 0.4, C, 30.0, False),
    (math.pi / 2, 0.0, C, G, True),
    (math.pi / 2, 1.3, PinnedSpring(K1=100.0, root_twist=True), G, True),
    (1.9, -0.8, C, G, True),
]


def _id(cfg):
    th2, th3, j, g, sag = cfg
    return f"{math.degrees(th2):.0f}-{math.degrees(th3):.0f}-{type(j).__name__}{getattr(j, 'K1', '')}-g{g:g}-{'sag' if sag else 'cpl'}"


@pytest.mark.parametrize("cfg", CONFIGS, ids=[_id(c) for c in CONFIGS])
def test_roots_and_count_against_an_independent_ritz_solution(cfg):
    """Twelve gravity configurations (clamped, pinned with and without root twist, K1 20..300, g 9.81..30,
    coupling alone and with the sag): the first eight exact roots = the Ritz solution of the energy (degree 18
    Legendre fields) to 1e-7, and the Wittrick-Williams count = the number of Ritz eigenvalues below omega^2
    on 400 points up to 1.2 times the eighth root (points within 1e-5 of a root skipped)."""
    th2, th3, j, g, sag = cfg
    m = solve_modes(P, theta2=th2, theta3=th3, joint=j, n_modes=8, gravity=g, coupling=True, sag=sag)
    assert isinstance(m, CoupledGravityModeSet)
    w2 = _ritz(P, th2, th3, j, g, sag=sag)
    ref = np.sqrt(w2[:8])
    np.testing.assert_allclose(m.omega, ref, rtol=1e-7)
    ref_all = np.sqrt(w2[:12])
    ws = np.geomspace(0.05 * ref[0], 1.2 * ref[7], 400)
    far = np.min(np.abs(ws[:, None] / ref_all[None, :] - 1.0), axis=1) > 1e-5
    ws = ws[far]
    J = m.equation.count(ws)
    np.testing.assert_array_equal(J, np.searchsorted(ref_all, ws))


def test_orthogonality_in_the_preloaded_coupled_inner_product():
    """30 modes, two configurations: mass product = I and stiffness product (with N, the coupling and the sag's
    curvature) = diag(w^2) to 1e-9; without the weights' terms it is off by > 1e-5."""
    for th2, th3, j, sag in ((math.pi / 2, 1.0, C, False), (2.0, -0.6, PinnedSpring(K1=100.0, root_twist=True), True)):
        m = solve_modes(P, theta2=th2, theta3=th3, joint=j, n_modes=30, gravity=G, coupling=True, sag=sag)
        w2 = m.omega**2
        np.testing.assert_allclose(m.mass_matrix, np.eye(30), atol=1e-9)
        Ks = m.stiffness_matrix / np.sqrt(np.outer(w2, w2))
        np.testing.assert_allclose(Ks, np.eye(30), atol=1e-9)
        plain = FieldSet.stiffness_product(m)  # the strain energy without the weights' terms
        assert np.abs(plain / np.sqrt(np.outer(w2, w2)) - np.eye(30)).max() > 1e-5


def test_member_dynamic_stiffness_is_self_adjoint_and_reduces_without_coupling():
    """Link 2's coupled member: K = F D^-1 symmetric before symmetrization to 1e-12 (series and bounded
    bases, 1 .. 3e4 rad/s); with p = q = r = 0 it is PreloadedBendingMember's bending stiffness and the torsion
    rod's (1e-12), and its J0 theirs. Link 3's 5 x 5 stiffness (with T3) is symmetric too."""
    eq = CoupledGravityFrequencyEquation(P, 2.0, 0.8, PinnedSpring(K1=100.0, root_twist=True), gravity=30.0, sag=True)
    w = np.array([0.0, 1.0, 60.0, 170.0, 500.0, 3000.0, 30000.0])
    mem = eq.member2
    series = mem.series_mask(w)
    assert series.any() and not series.all()
    B = mem.end_values(w, series); F = mem.end_forces(B)
    D = np.stack([B[:, 0, 0], B[:, 0, 1], B[:, 0, 4], B[:, 1, 0], B[:, 1, 1], B[:, 1, 4]], axis=1)
    Fm = np.stack([F[:, 0, 0], -F[:, 0, 1], -F[:, 0, 2], -F[:, 1, 0], F[:, 1, 1], F[:, 1, 2]], axis=1)
    K = np.linalg.solve(D.transpose(0, 2, 1), Fm.transpose(0, 2, 1)).transpose(0, 2, 1)
    assert (np.abs(K - K.transpose(0, 2, 1)).max(axis=(1, 2)) / np.abs(K).max(axis=(1, 2))).max() < 1e-12
    K3 = eq._link3_stiffness(w[w > 0])
    assert (np.abs(K3 - K3.transpose(0, 2, 1)).max(axis=(1, 2)) / np.abs(K3).max(axis=(1, 2))).max() < 1e-10
    c0 = CoupledBendingTorsionMember(P.EI2, P.GJ2, P.rho2, P.b2, P.L2, N=[-21.4, 4.3], p=[0.0], q=[0.0], r=[0.0])
    pb = PreloadedBendingMember(P.EI2, P.rho2, P.L2, N0=-21.4, N1=4.3)
    Kc, Jc = c0.dynamic_stiffness(w)
    Kb, Jb = pb.dynamic_stiffness(w)
    kap = math.sqrt(P.b2 / P.GJ2) * w
    Kt = rod_member(torsion_end_values(kap, P.L2), P.GJ2)
    ib = [0, 1, 3, 4]
    scale = np.abs(Kc).max(axis=(1, 2))[:, None, None]
    np.testing.assert_allclose(Kc[:, ib][:, :, ib] / scale, Kb / scale, atol=1e-12)
    np.testing.assert_allclose(Kc[:, [2, 5]][:, :, [2, 5]] / scale, Kt / scale, atol=1e-12)
    np.testing.assert_array_equal(Jc, Jb + np.floor(kap * P.L2 / np.pi).astype(int))


def _member_collocation(mem, n=40):
    """Clamped-clamped coupled member by Chebyshev collocation of its field equations: eigenvalues w^2."""
    L = mem.L
    x = np.cos(np.pi * np.arange(n + 1) / n)
    cc = np.ones(n + 1); cc[0] = cc[-1] = 2.0; cc *= (-1.0) ** np.arange(n + 1)
    Xm = np.tile(x, (n + 1, 1)).T
    D = np.outer(cc, 1.0 / cc) / (Xm - Xm.T + np.eye(n + 1)); D -= np.diag(D.sum(axis=1))
    xs, D = (1.0 - x) * L / 2.0, -D * 2.0 / L
    I = np.eye(n + 1)
    fN, (fp, fq, fr) = mem.N(xs), mem.coupling(xs)
    dg = lambda v: np.diag(v)  # noqa: E731
    D2, D4 = D @ D, np.linalg.matrix_power(D, 4)
    # EI y'''' - (N y')' + (p T)'' - (q T' + r T)' = rho w^2 y ; -GJ T'' + p y'' - (q y')' + r y' = b w^2 T
    Ayy = mem.EI * D4 - D @ dg(fN) @ D
    Ayt = D2 @ dg(fp) - D @ (dg(fq) @ D + dg(fr))
    Aty = dg(fp) @ D2 - D @ dg(fq) @ D + dg(fr) @ D
    Att = -mem.GJ * D2
    A = np.block([[Ayy, Ayt], [Aty, Att]]); B = np.block([[mem.rho * I, 0 * I], [0 * I, mem.b * I]])
    m = n + 1
    bc = [np.concatenate([I[0], 0 * I[0]]), np.concatenate([I[-1], 0 * I[0]]), np.concatenate([D[0], 0 * I[0]]),
          np.concatenate([D[-1], 0 * I[0]]), np.concatenate([0 * I[0], I[0]]), np.concatenate([0 * I[0], I[-1]])]
    rows = [0, 1, m - 2, m - 1, m, 2 * m - 1]  # replace the rows next to the ends
    for r, b in zip(rows, bc):
        A[r] = b; B[r] = 0.0
    e = scipy.linalg.eigvals(A, B)
    e = e[np.isfinite(e)].real
    return np.sort(e[e > 0])


def test_member_clamped_count_against_collocation():
    """J0 of the coupled member (the Wittrick-Williams count on its segments) = the number of clamped-clamped
    eigenvalues of an independent Chebyshev collocation below w^2, on 300 points up to its 12th frequency."""
    eq = CoupledGravityFrequencyEquation(P, 1.2, 0.9, C, gravity=60.0, sag=True)
    mem = eq.member2
    ev = _member_collocation(mem)
    ref = np.sqrt(ev[:12])
    ws = np.linspace(10.0, 1.05 * ref[-1], 300)
    ws = ws[np.min(np.abs(ws[:, None] / ref[None, :] - 1), axis=1) > 1e-6]
    np.testing.assert_array_equal(mem.clamped_count(ws), np.searchsorted(ref, ws))


def test_free_joint_keeps_the_rigid_turn_with_the_coupling():
    """K1 = 0 with the complete root kinematics: the whole arm turned about the vertical stores no energy with the
    coupling (12.3), and about the exact sag (12.4: the unreduced energy on the sagged links, in the Ritz witness),
    so the exact solver returns a rigid mode at 0 and the next ones equal the Ritz solution's (whose lowest
    eigenvalue is 0 to round-off); the preload alone gives the turn a spurious stiffness."""
    j = PinnedSpring(K1=0.0, root_twist=True)
    for th2, th3, sag in ((2.2, -0.3, False), (2.6, -1.0, False), (2.2, -0.3, True), (2.6, -1.0, True)):
        m = solve_modes(P, theta2=th2, theta3=th3, joint=j, n_modes=4, gravity=G, coupling=True, sag=sag)
        w2 = _ritz(P, th2, th3, j, G, sag=sag)
        assert m.omega[0] == 0.0 and abs(w2[0]) < 1e-6 * w2[1]
        np.testing.assert_allclose(m.omega[1:], np.sqrt(w2[1:4]), rtol=1e-7)
        pre = solve_modes(P, theta2=th2, theta3=th3, joint=j, n_modes=1, gravity=G).omega[0]
        assert pre**2 > 1.0   # the preload alone stiffens the rigid turn (8.5 / 15 rad^2/s^2, docs/model.md 12.3)


# FE shifts of f1 [%] (fe_reference/README.md, Richardson 32/64), clamped, theta2 = 90 deg
FE_CLAMPED_F1 = {0: 0.762, 90: -4.568, -90: 4.499}


@pytest.mark.parametrize("theta3_deg", [0, 90, -90])
def test_coupling_moves_the_shift_towards_the_fe(theta3_deg):
    """The moment terms' sign against the FE witness: at 90 deg up/down the coupling moves the preload's
    clamped f1 shift towards the FE's; linearized about the exact sag the shift is within 0.01 point of the
    FE's (Richardson 32/64, itself converged to about 7e-4 point) at all three angles (measured 0.000 / 0.001 /
    0.000; the first-order sag of the previous model was 0.15 / 0.08 / 0.04 off)."""
    th3 = math.radians(theta3_deg)
    kw = dict(theta2=math.pi / 2, theta3=th3, joint=C, n_modes=1)
    off = solve_modes(P, **kw).omega[0]
    sh = lambda **o: 100 * (solve_modes(P, gravity=G, **kw, **o).omega[0] / off - 1)  # noqa: E731
    pre, cpl, sag = sh(), sh(coupling=True), sh(sag=True)
    fe = FE_CLAMPED_F1[theta3_deg]
    if theta3_deg:
        assert abs(cpl - fe) < abs(pre - fe)
    assert abs(sag - fe) < 0.01


def test_bad_options():
    with pytest.raises(ValueError, match="torsion"):
        solve_modes(P, theta2=1.0, theta3=0.0, joint=C, gravity=G, coupling=True, torsion=False)
    with pytest.raises(ValueError, match="only with gravity"):
        solve_modes(P, theta2=1.0, theta3=0.0, joint=C, coupling=True)
    with pytest.raises(TypeError, match="sag"):
        solve_modes(P, theta2=1.0, theta3=0.0, joint=C, gravity=G, sag=1)


def test_servo_joints_static_turns_and_their_limits():
    """The in-plane joints' static turns (SaggedState): theta2_static - theta2 = M(0)/K2 and theta3 - theta3_static =
    M(L2)/K3 with the elastica's own moments; K -> 1e9 joins the rigid joints (to 1e-7 rad and 1e-6 in f); a free
    hinge and the joints without the sag are refused by name."""
    from modal import SpringHinge
    from modal.gravity import SaggedState
    th2, th3 = 1.4, 0.5
    s = SaggedState(P, th2, th3, G, shoulder=SpringHinge(K=80.0), elbow=SpringHinge(K=120.0))
    M0 = float(s.state(2, [0.0])[1][0]); Me = float(s.state(2, [P.L2])[1][0])
    assert abs(s.theta2_static - th2 - M0 / 80.0) < 1e-12 and abs(th3 - s.theta3_static - Me / 120.0) < 1e-12
    assert float(s.state(2, [0.0])[0][0]) == pytest.approx(s.theta2_static, abs=1e-14)
    assert M0 > 1.0 and Me > 0.5                                               # a real turn (degrees)
    r = SaggedState(P, th2, th3, G)
    k = SaggedState(P, th2, th3, G, shoulder=SpringHinge(K=1e9), elbow=SpringHinge(K=1e9))
    assert abs(k.theta2_static - th2) < 1e-7 and abs(k.theta3_static - th3) < 1e-7
    assert abs(k.tip_drop - r.tip_drop) < 1e-7
    kw = dict(theta2=th2, theta3=th3, joint=C, n_modes=3, gravity=G, sag=True)
    np.testing.assert_allclose(solve_modes(P, shoulder=SpringHinge(K=1e9), elbow=SpringHinge(K=1e9), **kw).omega,
                               solve_modes(P, **kw).omega, rtol=1e-6)
    with pytest.raises(ValueError, match="shoulder"):
        SaggedState(P, th2, th3, G, shoulder=SpringHinge(K=0.0))
    with pytest.raises(ValueError, match="sag=True"):
        CoupledGravityFrequencyEquation(P, th2, th3, C, gravity=G, elbow=SpringHinge(K=100.0))
    with pytest.raises(ValueError, match="shoulder"):
        solve_modes(P, theta2=th2, theta3=th3, joint=C, shoulder=SpringHinge(K=100.0))
    with pytest.raises(TypeError, match="elbow"):
        SaggedState(P, th2, th3, G, elbow=PinnedSpring(K1=1.0))
