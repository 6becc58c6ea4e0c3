"""Vertical (in-plane) subsystem: the reference table, orthogonality, the field equations and every
boundary condition on the returned shapes, the sanity limits of docs/model.md, the cross-check with
the horizontal subsystem, exact statics and the static correction."""

import dataclasses
import math

import numpy as np
import pytest
import scipy.linalg
from scipy.optimize import brentq

from modal import ArmParameters, Clamped, SpringHinge, solve_modes, solve_vertical_modes
from modal.vertical import (VERTICAL_OUTPUT_NAMES, VerticalModalModel, vertical_harmonic_response,
                            vertical_static_deflection)

P = ArmParameters.preset("paper")
#: the reference table's hub inertia (docs/model.md: the table was computed with the unrounded value
#: of the default J2 = 0.0531; fitted on the single entry f3 at theta3 = 0, spring/spring)
J2_TABLE = 0.0531035

# docs/model.md's reference table (Hz): theta3 -> (clamped/clamped f1..f4, spring/spring K2 = K3 = 100 f1..f4)
TABLE = {
    0: ([1.68394, 5.00051, 34.15589, 60.61341], [1.20211, 3.78071, 10.99132, 34.55896]),
    30: ([1.71766, 4.78952, 34.13494, 60.50067], [1.22489, 3.63127, 10.96758, 34.53731]),
    60: ([1.82123, 4.32618, 34.09262, 60.29461], [1.29420, 3.30209, 10.92319, 34.49327]),
    90: ([1.99866, 3.86732, 34.05611, 60.16915], [1.41007, 2.97966, 10.89225, 34.45466]),
    120: ([2.24051, 3.52961, 34.03359, 60.17556], [1.56014, 2.75652, 10.88383, 34.42997]),
}
C, S = Clamped(), SpringHinge


@pytest.mark.parametrize("theta3_deg", sorted(TABLE))
def test_reference_table_to_its_printed_precision(theta3_deg):
    th = math.radians(theta3_deg)
    cc = solve_vertical_modes(P, theta3=th, shoulder=C, elbow=C, n_modes=4).frequencies_hz
    ss = solve_vertical_modes(dataclasses.replace(P, J2=J2_TABLE), theta3=th, shoulder=S(K=100.0),
                              elbow=S(K=100.0), n_modes=4).frequencies_hz
    ref_cc, ref_ss = TABLE[theta3_deg]
    # printed to 5 decimals: +-0.5e-5 Hz, plus a hair for the rounding of the printed parameters
    np.testing.assert_allclose(cc, ref_cc, rtol=0, atol=0.5e-5)
    np.testing.assert_allclose(ss, ref_ss, rtol=0, atol=0.5e-5)


def test_the_printed_default_j2_moves_only_the_hub_dominated_f3():
    """With the documented J2 = 0.0531 the spring/spring f3 (the J2 hub mode) is 3.2e-4 Hz above the table."""
    ss = solve_vertical_modes(P, theta3=0.0, shoulder=S(K=100.0), elbow=S(K=100.0), n_modes=4).frequencies_hz
    assert P.J2 == 0.0531
    d = ss - np.array(TABLE[0][1])
    assert 2.5e-4 < d[2] < 4e-4 and np.all(np.abs(d[[0, 1]]) < 1.5e-5) and abs(d[3]) < 5e-5


JOINT_SETS = [(C, C), (S(K=100.0), C), (C, S(K=100.0)), (S(K=100.0), S(K=100.0)), (S(K=0.0), C), (C, S(K=0.0)),
              (S(K=0.0), S(K=0.0)), (S(K=2000.0), S(K=5.0))]


@pytest.mark.parametrize("joints", JOINT_SETS, ids=lambda j: f"{j[0]!r}-{j[1]!r}")
@pytest.mark.parametrize("theta3_deg, J3", [(0.0, 0.0), (-75.0, 0.005), (150.0, 0.0), (180.0, 0.005)])
def test_orthogonality_of_mass_and_stiffness(joints, theta3_deg, J3):
    p = dataclasses.replace(P, J3=J3)
    m = solve_vertical_modes(p, theta3=math.radians(theta3_deg), shoulder=joints[0], elbow=joints[1], n_modes=8)
    np.testing.assert_allclose(m.mass_matrix, np.eye(8), atol=1e-9)
    w2max = m.omega[-1] ** 2
    np.testing.assert_allclose(m.stiffness_matrix / w2max, np.diag(m.omega**2) / w2max, atol=1e-9)


def _residuals(m, p):
    """Relative residuals of every field equation and boundary condition of docs/model.md, per mode."""
    EI2, EI3 = p.in_plane_rigidities()
    c, s = math.cos(m.theta3), math.sin(m.theta3)
    L2, L3 = p.L2, p.L3
    w = m.omega
    x2, x3 = np.linspace(0, L2, 7), np.linspace(0, L3, 7)
    W2 = lambda x, d=0: m.w2([x], derivative=d)[:, 0]
    W3 = lambda x, d=0: m.w3([x], derivative=d)[:, 0]
    U2 = lambda x, d=0: m.u2([x], derivative=d)[:, 0]
    U3 = lambda x, d=0: m.u3([x], derivative=d)[:, 0]
    out = {}
    # field equations, relative to the terms' size
    for name, f, EI, rho, x in (("w2", m.w2, EI2, p.rho2, x2), ("w3", m.w3, EI3, p.rho3, x3)):
        a, b = EI * f(x, derivative=4), rho * w[:, None] ** 2 * f(x)
        out["field " + name] = np.abs(a - b).max(axis=1) / np.abs(b).max(axis=1)
    for name, f, EA, rho, x in (("u2", m.u2, p.EA2, p.rho2, x2), ("u3", m.u3, p.EA3, p.rho3, x3)):
        a, b = EA * f(x, derivative=2), -rho * w[:, None] ** 2 * f(x)
        out["field " + name] = np.abs(a - b).max(axis=1) / np.maximum(np.abs(b).max(axis=1), 1e-300)
    wsq = w**2
    disp = np.max([np.abs(W2(L2)), np.abs(W3(L3)), np.abs(U3(L3))], axis=0)
    slope = np.max([np.abs(W2(L2, 1)), np.abs(W3(L3, 1)), np.abs(W3(0.0, 1))], axis=0)
    F = EI2 * np.abs(m.w2(x2, derivative=3)).max(axis=1) + EI3 * np.abs(m.w3(x3, derivative=3)).max(axis=1)
    Mo = EI2 * np.abs(m.w2(x2, derivative=2)).max(axis=1) + EI3 * np.abs(m.w3(x3, derivative=2)).max(axis=1)
    out["w2(0)"] = np.abs(W2(0.0)) / disp
    out["u2(0)"] = np.abs(U2(0.0)) / disp
    if isinstance(m.shoulder, Clamped):
        out["w2'(0)"] = np.abs(W2(0.0, 1)) / slope
    else:
        out["shoulder"] = np.abs(EI2 * W2(0.0, 2) - (m.shoulder.K - wsq * p.J2) * W2(0.0, 1)) / Mo
    out["u3(0)"] = np.abs(U3(0.0) - c * U2(L2) - s * W2(L2)) / disp
    out["w3(0)"] = np.abs(W3(0.0) + s * U2(L2) - c * W2(L2)) / disp
    out["e2"] = np.abs(p.EA2 * U2(L2, 1) - c * p.EA3 * U3(0.0, 1) - s * EI3 * W3(0.0, 3) - wsq * p.Mc * U2(L2)) / F
    out["n2"] = np.abs(-EI2 * W2(L2, 3) - s * p.EA3 * U3(0.0, 1) + c * EI3 * W3(0.0, 3) - wsq * p.Mc * W2(L2)) / F
    if isinstance(m.elbow, Clamped):
        out["w3'(0)"] = np.abs(W3(0.0, 1) - W2(L2, 1)) / slope
        out["elbow"] = np.abs(EI2 * W2(L2, 2) - EI3 * W3(0.0, 2) - wsq * (p.Icv + p.J3) * W2(L2, 1)) / Mo
    else:
        K3, g = m.elbow.K, W3(0.0, 1) - W2(L2, 1)
        out["elbow body"] = np.abs(EI2 * W2(L2, 2) - wsq * p.Icv * W2(L2, 1) - K3 * g) / Mo
        out["elbow rotor"] = np.abs(-EI3 * W3(0.0, 2) - wsq * p.J3 * W3(0.0, 1) + K3 * g) / Mo
    out["tip axial"] = np.abs(p.EA3 * U3(L3, 1) - wsq * p.Mtip * U3(L3)) / F
    out["tip moment"] = np.abs(EI3 * W3(L3, 2) - wsq * p.Itipv * W3(L3, 1)) / Mo
    out["tip shear"] = np.abs(EI3 * W3(L3, 3) + wsq * p.Mtip * W3(L3)) / F
    return out


@pytest.mark.parametrize("joints", JOINT_SETS[:4] + JOINT_SETS[-1:], ids=lambda j: f"{j[0]!r}-{j[1]!r}")
@pytest.mark.parametrize("theta3_deg", [0.0, 55.0, -140.0])
def test_shapes_satisfy_field_equations_and_every_boundary_condition(joints, theta3_deg):
    p = dataclasses.replace(P, J3=0.005)
    m = solve_vertical_modes(p, theta3=math.radians(theta3_deg), shoulder=joints[0], elbow=joints[1], n_modes=6)
    for name, r in _residuals(m, p).items():
        # 1e-7: residuals are differences of terms evaluated separately; the axial field equation's
        # terms are ~(kL)^2 ~ 1e-6 of EA u' (round-off 1e-16 EA u' / that), hence its looser 1e-6
        tol = 1e-6 if name.startswith("field u") else 1e-7
        assert np.all(r < tol), (name, r)


# --------------------------------------------------------------------------- closed forms and limits
def _transfer_cantilever_roots(p, shoulder, elbow, n):
    """First n roots (rad/s) of the collinear (theta3 = 0) arm's bending problem by transfer matrices."""
    EI2, EI3 = p.in_plane_rigidities()

    def T(EI, rho, L, w):  # state [w, w', EI w'', EI w'''] across a uniform beam, from expm
        l4 = rho * w**2 / EI
        A = np.array([[0, 1, 0, 0], [0, 0, 1 / EI, 0], [0, 0, 0, 1], [EI * l4, 0, 0, 0]], dtype=float)
        return scipy.linalg.expm(A * L)

    def tip_residual(w):
        w2 = w**2
        if isinstance(shoulder, Clamped):
            Z0 = np.array([[0, 0, 1, 0], [0, 0, 0, 1]], dtype=float).T      # free: moment, shear
        else:  # w = 0; slope free; EI w'' = (K - w^2 J2) w'
            Z0 = np.array([[0, 1, shoulder.K - w2 * p.J2, 0], [0, 0, 0, 1]], dtype=float).T
        Z = T(EI2, p.rho2, p.L2, w) @ Z0
        wd, th, Mo, V = Z
        V3 = V + w2 * p.Mc * wd                                           # EI3 w3''' = EI2 w2''' + w^2 Mc w2
        if isinstance(elbow, Clamped):
            th3, M3 = th, Mo - w2 * (p.Icv + p.J3) * th
        else:
            g = (Mo - w2 * p.Icv * th) / elbow.K
            th3 = th + g
            M3 = -w2 * p.J3 * th3 + elbow.K * g
        Z3 = T(EI3, p.rho3, p.L3, w) @ np.array([wd, th3, M3, V3])
        r1 = Z3[2] - w2 * p.Itipv * Z3[1]
        r2 = Z3[3] + w2 * p.Mtip * Z3[0]
        R = np.array([r1, r2])
        return np.linalg.det(R / np.abs(R).max(axis=1, keepdims=True))

    grid = np.geomspace(0.5, 2 * np.pi * 200, 3000)
    d = np.array([tip_residual(w) for w in grid])
    i = np.flatnonzero(np.sign(d[:-1]) * np.sign(d[1:]) < 0)[:n]
    return np.array([brentq(tip_residual, grid[k], grid[k + 1], xtol=1e-14, rtol=1e-15) for k in i])


@pytest.mark.parametrize("joints", JOINT_SETS[:4], ids=lambda j: f"{j[0]!r}-{j[1]!r}")
def test_collinear_arm_against_transfer_matrices(joints):
    p = dataclasses.replace(P, J3=0.005)
    m = solve_vertical_modes(p, theta3=0.0, shoulder=joints[0], elbow=joints[1], n_modes=4)
    roots = _transfer_cantilever_roots(p, joints[0], joints[1], 4)
    np.testing.assert_allclose(m.omega, roots, rtol=1e-11)


def test_theta3_zero_clamped_spectrum_equals_the_horizontal_no_torsion_clamped_one():
    """The cross-check between the subsystems: at theta3 = 0 the bending rows coincide (docs/model.md)."""
    v = solve_vertical_modes(P, theta3=0.0, shoulder=C, elbow=C, n_modes=5).omega
    h = solve_modes(P, theta2=math.pi / 2, theta3=0.0, joint=C, n_modes=5, torsion=False).omega
    np.testing.assert_allclose(v, h, rtol=1e-12)


@pytest.mark.parametrize("joints", JOINT_SETS[:4], ids=lambda j: f"{j[0]!r}-{j[1]!r}")
@pytest.mark.parametrize("theta3_deg", [35.0, 90.0, 160.0])
def test_frequencies_are_even_in_theta3(joints, theta3_deg):
    a = solve_vertical_modes(P, theta3=math.radians(theta3_deg), shoulder=joints[0], elbow=joints[1], n_modes=6)
    b = solve_vertical_modes(P, theta3=-math.radians(theta3_deg), shoulder=joints[0], elbow=joints[1], n_modes=6)
    np.testing.assert_allclose(a.omega, b.omega, rtol=1e-12)


def test_inextensible_limit_error_scales_as_one_over_EA():
    th = math.radians(90)

    def f(scale):
        p = dataclasses.replace(P, EA2=P.EA2 * scale, EA3=P.EA3 * scale)
        return solve_vertical_modes(p, theta3=th, shoulder=C, elbow=C, n_modes=5).omega

    inf = f(1e6)                  # 1e-6 of the steel EA's effect: the inextensible limit to ~1e-10
    e1, e2 = np.abs(f(1.0) / inf - 1), np.abs(f(100.0) / inf - 1)
    assert e1.max() < 7e-5        # docs/model.md: steel EA shifts the first five modes by <= 5.7e-5
    big = e1 > 1e-8
    np.testing.assert_allclose(e1[big] / e2[big], 100.0, rtol=0.03)   # error proportional to 1/EA
    assert np.all(f(1.0) <= inf * (1 + 1e-13))                        # a softer rod lowers every mode


def test_stiff_hinges_approach_clamped_once_hub_modes_have_left():
    p = dataclasses.replace(P, J3=0.005)
    th = math.radians(60)
    ref = solve_vertical_modes(p, theta3=th, shoulder=C, elbow=C, n_modes=5).omega
    errs = []
    for K in (1e6, 1e8):
        w = solve_vertical_modes(p, theta3=th, shoulder=S(K=K), elbow=S(K=K), n_modes=5).omega
        assert np.all(w < ref)                          # a spring is softer than the clamp
        errs.append(1 - w / ref)
    errs = np.array(errs)
    assert errs[0].max() < 2e-4                          # docs/model.md: 1.2e-4 at 1e6
    np.testing.assert_allclose(errs[0] / errs[1], 100.0, rtol=0.05)   # error proportional to 1/K


def test_free_hinges_give_rigid_modes_and_small_K_gives_the_pendulum_formula():
    p = dataclasses.replace(P, J3=0.005)
    th = math.radians(40)
    c = math.cos(th)
    L2, L3 = p.L2, p.L3
    m = solve_vertical_modes(p, theta3=th, shoulder=S(K=0.0), elbow=S(K=0.0), n_modes=4)
    assert m.omega[:2].tolist() == [0.0, 0.0] and m.omega[2] > 2 * np.pi * 1.0
    np.testing.assert_allclose(m.mass_matrix, np.eye(4), atol=1e-9)
    I_sh = (p.J2 + p.rho2 * L2**3 / 3 + p.Mc * L2**2 + p.Icv + p.J3
            + p.rho3 * (L2**2 * L3 + c * L2 * L3**2 + L3**3 / 3) + p.Mtip * (L2**2 + 2 * c * L2 * L3 + L3**2) + p.Itipv)
    I_el = p.J3 + p.rho3 * L3**3 / 3 + p.Mtip * L3**2 + p.Itipv
    errs = {}
    for K in (1e-2, 1e-3):
        sh = solve_vertical_modes(p, theta3=th, shoulder=S(K=K), elbow=C, n_modes=2).omega[0]
        el = solve_vertical_modes(p, theta3=th, shoulder=C, elbow=S(K=K), n_modes=2).omega[0]
        errs[K] = (sh / math.sqrt(K / I_sh) - 1, el / math.sqrt(K / I_el) - 1)
    # docs/model.md: 4e-5 at K = 0.01 for the shoulder; the elbow's is larger, ~K L2 / EI2 (link 2's
    # end turning under the elbow moment, 2e-4 here, and link 3 bending) but as well first order in K
    assert abs(errs[1e-2][0]) < 1e-4 and abs(errs[1e-2][1]) < 1e-3
    for j in range(2):                                                 # relative error proportional to K
        assert errs[1e-2][j] / errs[1e-3][j] == pytest.approx(10.0, rel=0.02)


# --------------------------------------------------------------------------- statics and the modal model
def test_tau2_turns_the_whole_arm_rigidly():
    th, K2 = math.radians(50), 80.0
    c, s = math.cos(th), math.sin(th)
    d = vertical_static_deflection(P, theta3=th, shoulder=S(K=K2), elbow=S(K=30.0), tau2=2.0)
    a = 2.0 / K2
    # tip moves a e_z x r_tip, r_tip = L2 e2 + L3 e3; in link-3 axes: (a s L2, a (L3 + c L2))
    np.testing.assert_allclose(d.tip_displacement[0], [a * s * P.L2, a * (P.L3 + c * P.L2)], rtol=1e-12)
    assert d.theta2_elastic[0] == pytest.approx(a, rel=1e-12)
    assert abs(d.theta3_elastic[0]) < 1e-14
    for link, L in ((2, P.L2), (3, P.L3)):
        for x in (0.0, 0.3 * L, L):
            assert abs(d.strain(link, x, 0.003)[0]) < 1e-15
    assert abs(d.shoulder_torque[0]) < 1e-12 and abs(d.elbow_torque[0]) < 1e-12


def test_tau3_turns_link3_rigidly_and_leaves_link2_unloaded():
    th, K3 = math.radians(-110), 40.0
    d = vertical_static_deflection(P, theta3=th, shoulder=S(K=90.0), elbow=S(K=K3), tau3=1.5)
    a = 1.5 / K3
    np.testing.assert_allclose(d.tip_displacement[0], [0.0, a * P.L3], atol=1e-15, rtol=1e-12)
    assert d.theta3_elastic[0] == pytest.approx(a, rel=1e-12)
    x2 = np.linspace(0, P.L2, 5)
    assert np.abs(d.w2(x2)).max() < 1e-15 and np.abs(d.u2(x2)).max() < 1e-15
    assert abs(d.theta2_elastic[0]) < 1e-15


@pytest.mark.parametrize("theta3_deg", [0.0, 70.0, -130.0])
def test_clamped_shoulder_torque_is_the_tip_force_moment(theta3_deg):
    """EI2 w2''(0) = (r_tip x F) . e_z under a static tip force (docs/model.md)."""
    th = math.radians(theta3_deg)
    c, s = math.cos(th), math.sin(th)
    Fa, Fn = 0.7, -1.3
    d = vertical_static_deflection(P, theta3=th, shoulder=C, elbow=C, tip_force_axial=Fa, tip_force_normal=Fn)
    # r_tip = L2 e2 + L3 e3, F = Fa e3 + Fn n3: e2 x e3 = s e_z, e2 x n3 = c e_z, e3 x n3 = e_z
    expected = P.L2 * (s * Fa + c * Fn) + P.L3 * Fn
    assert d.shoulder_torque[0] == pytest.approx(expected, rel=1e-11)
    assert d.elbow_torque[0] == pytest.approx(P.L3 * Fn, rel=1e-11)


def test_cantilever_like_tip_deflection_at_theta3_zero():
    """Collinear clamped arm, normal tip force: the two-segment cantilever's F-deflection (closed form)."""
    F = 1.0
    EI2, EI3 = P.in_plane_rigidities()
    L2, L3 = P.L2, P.L3
    # link 2 carries V = F and M(L2) = F L3 at its end; link 3 is a cantilever on link 2's end
    w_e = F * L2**3 / (3 * EI2) + F * L3 * L2**2 / (2 * EI2)
    t_e = F * L2**2 / (2 * EI2) + F * L3 * L2 / EI2
    tip = w_e + t_e * L3 + F * L3**3 / (3 * EI3)
    d = vertical_static_deflection(P, theta3=0.0, shoulder=C, elbow=C, tip_force_normal=F)
    assert d.tip_displacement[0, 1] == pytest.approx(tip, rel=1e-12)
    d = vertical_static_deflection(P, theta3=0.0, shoulder=C, elbow=C, tip_force_axial=F)
    assert d.tip_displacement[0, 0] == pytest.approx(F * (L2 / P.EA2 + L3 / P.EA3), rel=1e-10)


@pytest.mark.parametrize("joints", JOINT_SETS[:4], ids=lambda j: f"{j[0]!r}-{j[1]!r}")
def test_static_correction_makes_statics_exact_and_tracks_the_harmonic_solution(joints):
    th = math.radians(75)
    m = solve_vertical_modes(P, theta3=th, shoulder=joints[0], elbow=joints[1], n_modes=3)
    model = VerticalModalModel(m)
    for k, name in enumerate(("tau2", "tau3", "tip_force_axial", "tip_force_normal")):
        u = np.zeros(4); u[k] = 1.0
        d = vertical_static_deflection(P, theta3=th, shoulder=joints[0], elbow=joints[1], **{name: 1.0})
        np.testing.assert_allclose(model.static_outputs(u), d.outputs()[:, 0], rtol=1e-9, atol=1e-14)
        # harmonic, below f1: modal sum + the static correction against the exact solution
        w = 0.5 * m.omega[0]
        h = vertical_harmonic_response(P, theta3=th, shoulder=joints[0], elbow=joints[1], omega=w, **{name: 1.0})
        exact = h.outputs()[:, 0]
        modal = model.C @ (model.B @ u / (m.omega**2 - w**2)) + model.D @ u
        plain = model.C @ (model.B @ u / (m.omega**2 - w**2))
        scale = np.abs(exact).max()
        if scale == 0.0:     # a torque on a clamped joint does nothing
            assert np.abs(modal).max() == 0.0
            continue
        err = np.abs(modal - exact)[:2].max() / scale           # tip displacements
        assert err < 1e-3 and err < 0.2 * np.abs(plain - exact)[:2].max() / scale + 1e-12


def test_modal_model_step_settles_on_the_static_value():
    m = solve_vertical_modes(P, theta3=0.4, shoulder=S(K=100.0), elbow=S(K=60.0), n_modes=4)
    model = VerticalModalModel(m, damping_ratio=0.7)   # slowest decay e^(-0.7 w1 t): 1e-13 after 6 s
    t = np.arange(0, 6.0, 1e-3)
    u = np.tile([0.5, -0.2, 0.1, 0.3], (t.size, 1))
    y, _ = model.simulate(t, u)
    np.testing.assert_allclose(y[-1], model.static_outputs(u[0]), rtol=1e-6, atol=1e-12)
    assert len(VERTICAL_OUTPUT_NAMES) == y.shape[1]
