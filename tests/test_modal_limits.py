"""Closed-form limits the exact model must reach: single beams, K1 -> infinity, torsion decoupling, statics."""

import dataclasses
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from modal import ArmParameters, Clamped, PinnedSpring, solve_modes
from modal.geometry import tip_position
from modal.response import ModalModel, static_deflection, static_gain

P = ArmParameters.preset("paper")
# a uniform beam of length L2 + L3: link 3 equal to link 2, no lumped masses
UNIFORM = dataclasses.replace(P, EI3=P.EI2, rho3=P.rho2, Mc=0.0, Ic=0.0, Mtip=0.0, Itip=0.0, Jc0=0.0, Jc_sin2=0.0,
                              J1=0.0)
L = P.L2 + P.L3
# roots of the classic characteristic equations (1.8751, 4.6941, 7.8548, ... and 3.9266, 7.0686, ...)
CANTILEVER_BL = [brentq(lambda b: 1 + math.cos(b) * math.cosh(b), (k + 0.5) * math.pi - 0.6, (k + 0.5) * math.pi + 0.6,
                        xtol=1e-15) for k in range(6)]
PINNED_FREE_BL = [brentq(lambda b: math.sin(b) * math.cosh(b) - math.cos(b) * math.sinh(b), (k + 1.25) * math.pi - 0.3,
                         (k + 1.25) * math.pi + 0.3, xtol=1e-15) for k in range(4)]


def beam_omega(bl, length, p):
    return (bl / length) ** 2 * math.sqrt(p.EI2 / p.rho2)


@pytest.mark.parametrize("torsion", [False, True])
def test_uniform_cantilever(torsion):
    assert CANTILEVER_BL[:3] == pytest.approx([1.8751, 4.6941, 7.8548], abs=1e-4)
    m = solve_modes(UNIFORM, theta2=math.pi / 2, theta3=0.0, joint=Clamped(), n_modes=6, torsion=torsion)
    expected = np.array([beam_omega(b, L, UNIFORM) for b in CANTILEVER_BL])
    np.testing.assert_allclose(m.omega, expected, rtol=1e-10)


def test_uniform_pinned_free_beam_with_rigid_mode():
    m = solve_modes(UNIFORM, theta2=math.pi / 2, theta3=0.0, joint=PinnedSpring(K1=0.0), n_modes=5)
    assert m.omega[0] == 0.0
    expected = np.array([beam_omega(b, L, UNIFORM) for b in PINNED_FREE_BL])
    np.testing.assert_allclose(m.omega[1:], expected, rtol=1e-10)
    # the rigid mode turns the arm rigidly: no curvature, y = theta1 * x
    x = np.linspace(0, P.L2, 7)
    np.testing.assert_allclose(m.phi(x, derivative=2)[0], 0.0, atol=1e-9)
    np.testing.assert_allclose(m.phi(x)[0], m.theta1[0] * x, rtol=1e-9, atol=1e-12)


def test_uniform_cantilever_with_tip_mass():
    """Links 2 and 3 equal, only a tip mass: the closed-form cantilever-with-tip-mass equation."""
    p = dataclasses.replace(UNIFORM, Mtip=0.29)
    m = solve_modes(p, theta2=math.pi / 2, theta3=0.0, joint=Clamped(), n_modes=3, torsion=False)
    mu = p.Mtip / (p.rho2 * L)

    def char(b):  # 1 + cos cosh + mu b (cos sinh - sin cosh) = 0
        return 1 + math.cos(b) * math.cosh(b) + mu * b * (math.cos(b) * math.sinh(b) - math.sin(b) * math.cosh(b))

    roots = [brentq(char, lo, hi) for lo, hi in ((0.3, 1.87), (1.9, 4.69), (4.7, 7.85))]
    np.testing.assert_allclose(m.omega, [beam_omega(b, L, p) for b in roots], rtol=1e-10)


@pytest.mark.parametrize("theta3_deg", [0.0, 40.0, 90.0, 150.0])
def test_large_k1_approaches_clamped(theta3_deg):
    th3 = math.radians(theta3_deg)
    clamped = solve_modes(P, theta2=math.pi / 2, theta3=th3, joint=Clamped(), n_modes=5).omega
    errors = []
    for k1 in (1e4, 1e6, 1e8):
        w = solve_modes(P, theta2=math.pi / 2, theta3=th3, joint=PinnedSpring(K1=k1), n_modes=5).omega
        assert np.all(w < clamped * (1 + 1e-12))  # a softer joint lowers every frequency
        errors.append(np.max(1 - w / clamped))
    assert errors[-1] < 1e-5
    assert errors[0] > errors[1] > errors[2]
    # error ~ 1/K1
    assert errors[1] / errors[2] == pytest.approx(100, rel=0.2)


def test_torsion_mode_decouples_at_theta3_zero():
    m_t = solve_modes(P, theta2=math.pi / 2, theta3=0.0, joint=Clamped(), n_modes=6, torsion=True)
    m_b = solve_modes(P, theta2=math.pi / 2, theta3=0.0, joint=Clamped(), n_modes=5, torsion=False)
    # closed form: eta = sin(kappa x), GJ2 kappa cos(kappa L2) = w^2 Jc0 sin(kappa L2)
    a = math.sqrt(P.b2 / P.GJ2)

    def torsion_eq(w):
        k = a * w
        return P.GJ2 * k * math.cos(k * P.L2) - w**2 * P.Jc0 * math.sin(k * P.L2)

    w_t = brentq(torsion_eq, 10.0, 1000.0)
    expected = np.sort(np.concatenate([m_b.omega, [w_t]]))
    np.testing.assert_allclose(m_t.omega, expected, rtol=1e-10)
    # the torsion mode has no bending, the bending modes no twist
    j = int(np.argmin(np.abs(m_t.omega - w_t)))
    x = np.linspace(0, P.L2, 5)
    assert np.abs(m_t.phi(x)[j]).max() < 1e-9 * np.abs(m_t.eta(x)[j]).max()
    others = [i for i in range(6) if i != j]
    assert np.abs(m_t.eta(x)[others]).max() < 1e-9


@pytest.mark.parametrize("joint", [Clamped(), PinnedSpring(K1=80.0)])
def test_elbow_angle_sign_changes_no_frequency(joint):
    a = solve_modes(P, theta2=math.pi / 2, theta3=0.8, joint=joint, n_modes=5).omega
    b = solve_modes(P, theta2=math.pi / 2, theta3=-0.8, joint=joint, n_modes=5).omega
    np.testing.assert_allclose(a, b, rtol=1e-11)


def test_clamped_does_not_depend_on_theta2():
    a = solve_modes(P, theta2=0.4, theta3=0.8, joint=Clamped(), n_modes=4).omega
    b = solve_modes(P, theta2=2.0, theta3=0.8, joint=Clamped(), n_modes=4).omega
    np.testing.assert_allclose(a, b, rtol=1e-12)


@pytest.mark.parametrize("theta2_deg, theta3_deg", [(90, 0), (90, 35), (60, 70), (120, 150), (30, -45)])
def test_static_rigid_turn_under_tau1(theta2_deg, theta3_deg):
    """docs/model.md: y2'(0) = tau1 sin(theta2)/K1, y3(L3) = tau1 sin(theta2)(L2 + L3 cos(theta3))/K1, no strain."""
    th2, th3, k1, tau1 = math.radians(theta2_deg), math.radians(theta3_deg), 75.0, 2.5
    d = static_deflection(P, theta2=th2, theta3=th3, joint=PinnedSpring(K1=k1), tau1=tau1)
    assert d.phi([0.0], derivative=1)[0, 0] == pytest.approx(tau1 * math.sin(th2) / k1, rel=1e-12)
    assert d.tip_deflection[0] == pytest.approx(tau1 * math.sin(th2) * (P.L2 + P.L3 * math.cos(th3)) / k1, rel=1e-12)
    x = np.linspace(0, P.L2, 9)
    assert np.abs(d.phi(x, derivative=2)).max() < 1e-12
    assert np.abs(d.psi(x, derivative=2)).max() < 1e-12
    # with static correction the 4-mode model has the same quasi-static outputs
    m = solve_modes(P, theta2=th2, theta3=th3, joint=PinnedSpring(K1=k1), n_modes=4)
    y = ModalModel(m).static_outputs(np.array([tau1, 0.0]))
    assert y[0] == pytest.approx(tau1 * math.sin(th2) * (P.L2 + P.L3 * math.cos(th3)) / k1, rel=1e-9)
    assert y[1] == pytest.approx(tau1 / k1, rel=1e-9)
    assert abs(y[2]) < 1e-12 and abs(y[3]) < 1e-12


@pytest.mark.parametrize("theta2_deg, theta3_deg", [(30, 40), (60, -70), (135, 100)])
def test_static_rigid_turn_with_root_twist_matches_geometry(theta2_deg, theta3_deg):
    """Complete kinematics: the arm turns rigidly about the vertical axis (checked against geometry)."""
    th2, th3, k1, tau1 = math.radians(theta2_deg), math.radians(theta3_deg), 50.0, 1.0
    d = static_deflection(P, theta2=th2, theta3=th3, joint=PinnedSpring(K1=k1, root_twist=True), tau1=tau1)
    dth = tau1 / k1
    h = 1e-6
    tip_move = (tip_position(P.L2, P.L3, h, th2, th3) - tip_position(P.L2, P.L3, -h, th2, th3)) / (2 * h) * dth
    assert d.theta1[0] == pytest.approx(dth, rel=1e-12)
    assert d.tip_deflection[0] == pytest.approx(tip_move[1], rel=1e-7)
    assert d.eta([0.0])[0, 0] == pytest.approx(math.cos(th2) * dth, rel=1e-12)


def test_static_cantilever_tip_force():
    d = static_deflection(UNIFORM, theta2=math.pi / 2, theta3=0.0, joint=Clamped(), tip_force=3.0)
    assert d.tip_deflection[0] == pytest.approx(3.0 * L**3 / (3 * UNIFORM.EI2), rel=1e-12)
    assert d.joint_torque[0] == pytest.approx(3.0 * L, rel=1e-12)  # the root moment balances F L


def test_static_reciprocity():
    m = solve_modes(P, theta2=1.2, theta3=0.9, joint=PinnedSpring(K1=120.0, root_twist=True), n_modes=3)
    G = static_gain(m)
    assert G[0, 0] == pytest.approx(G[1, 1], rel=1e-10)  # tip deflection per tau1 == theta1 per tip force


def test_modal_static_sum_converges_without_correction():
    th = dict(theta2=math.pi / 2, theta3=0.7, joint=PinnedSpring(K1=100.0))
    exact = static_deflection(P, **th, tip_force=1.0).tip_deflection[0]
    errs = []
    for n in (2, 6, 18):
        m = solve_modes(P, **th, n_modes=n)
        errs.append(abs(ModalModel(m, static_correction=False).static_outputs(np.array([0.0, 1.0]))[0] / exact - 1))
    assert errs[0] > errs[1] > errs[2] and errs[2] < 1e-5
