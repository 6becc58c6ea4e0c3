"""Loads on the vertical (in-plane) subsystem (modal.vertical_loads): the unit loads' virtual work on
modes against independent integrations of their vector definitions, exact statics against closed
forms and moment balances, reciprocity, the harmonic solutions against the field equations and
boundary rows and against the modal sum, the cross-check with the horizontal subsystem, bad input."""

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import quad, simpson

from modal import ArmParameters, Clamped, SpringHinge, solve_vertical_modes
from modal.frequency import FrequencyEquation
from modal.loads import Load, forced_fields
from modal.vertical import VerticalFrequencyEquation
from modal.vertical_loads import (UNIT_LOAD_NAMES, VerticalLoad, inplane_rigid_inertia, inplane_unit_loads,
                                  gravity_load, vertical_forced_fields, vertical_generalized_force)

P = dataclasses.replace(ArmParameters.preset(), J3=0.004)   # a rotor on link 3's root, so its couples count
C, S = Clamped(), SpringHinge
JOINTS = [(C, C), (S(K=100.0), C), (C, S(K=40.0)), (S(K=100.0), S(K=40.0))]
JID = ["c/c", "s/c", "c/s", "s/s"]


# --- independent pieces: 2-D vectors in link-2 axes (e2 = (1, 0), n2 = (0, 1)) ----------------
def _frames(theta3):
    c, s = math.cos(theta3), math.sin(theta3)
    return np.array([1.0, 0.0]), np.array([0.0, 1.0]), np.array([c, s]), np.array([-s, c])


def _ez_cross(v):
    return np.stack([-v[..., 1], v[..., 0]], axis=-1)


def _density(name, P2, P3):
    """Force per unit mass of each unit load at points with positions P2 (from the shoulder), P3 (from the elbow)."""
    e2, n2 = np.array([1.0, 0.0]), np.array([0.0, 1.0])
    a, b = P2 @ e2, P2 @ n2
    return {"rotation2": -_ez_cross(P2), "rotation3": -_ez_cross(P3), "centripetal2": P2, "centripetal3": P3,
            "uniform_e2": np.broadcast_to(e2, P2.shape), "uniform_n2": np.broadcast_to(n2, P2.shape),
            "centrifugal_ee": a[:, None] * e2, "centrifugal_en": a[:, None] * n2 + b[:, None] * e2,
            "centrifugal_nn": b[:, None] * n2}[name]


def _couples(name, p):
    """(elbow body, rotor3, tip, hub2) couples of each unit load (angular accelerations of the bodies)."""
    return {"rotation2": (-p.Icv, -p.J3, -p.Itipv, -p.J2), "rotation3": (0.0, -p.J3, -p.Itipv, 0.0)}.get(
        name, (0.0, 0.0, 0.0, 0.0))


def _virtual_work_fine(fields, name, p, n=2001):
    """The unit load's virtual work on each field by Simpson's rule on a fine grid of the public field values."""
    e2, n2, e3, n3 = _frames(fields.theta3)
    x2, x3 = np.linspace(0.0, p.L2, n), np.linspace(0.0, p.L3, n)
    P2_l2 = x2[:, None] * e2
    P2_l3 = p.L2 * e2 + x3[:, None] * e3
    P3_l3 = x3[:, None] * e3
    f2 = _density(name, P2_l2, 0.0 * P2_l2)
    f3 = _density(name, P2_l3, P3_l3)
    d2 = fields.u2(x2)[..., None] * e2 + fields.w2(x2)[..., None] * n2      # (nf, n, 2)
    d3 = fields.u3(x3)[..., None] * e3 + fields.w3(x3)[..., None] * n3
    Q = p.rho2 * simpson((d2 * f2).sum(-1), x=x2) + p.rho3 * simpson((d3 * f3).sum(-1), x=x3)
    fe = _density(name, (p.L2 * e2)[None], np.zeros((1, 2)))[0]
    ft = _density(name, (p.L2 * e2 + p.L3 * e3)[None], (p.L3 * e3)[None])[0]
    Q += p.Mc * (d2[:, -1] @ fe) + p.Mtip * (d3[:, -1] @ ft)
    Me, Mr, Mt, Mh = _couples(name, p)
    Q += Me * fields.w2([p.L2], derivative=1)[:, 0] + Mr * fields.w3([0.0], derivative=1)[:, 0]
    Q += Mt * fields.w3([p.L3], derivative=1)[:, 0]
    if isinstance(fields.shoulder, SpringHinge):
        Q += Mh * fields.w2([0.0], derivative=1)[:, 0]
    return Q


def _I_shoulder(p, theta3, spring2):
    """Rigid inertia about the shoulder by quadrature of |P2|^2 (independent of the closed form)."""
    e2, n2, e3, n3 = _frames(theta3)
    tip = p.L2 * e2 + p.L3 * e3
    link3 = quad(lambda x: np.sum((p.L2 * e2 + x * e3) ** 2), 0.0, p.L3)[0]
    return (p.rho2 * quad(lambda x: x * x, 0.0, p.L2)[0] + p.rho3 * link3 + p.Mc * p.L2**2 + p.Mtip * tip @ tip
            + p.Icv + p.J3 + p.Itipv + (p.J2 if spring2 else 0.0))


def _I_elbow(p):
    return p.rho3 * quad(lambda x: x * x, 0.0, p.L3)[0] + p.Mtip * p.L3**2 + p.Itipv + p.J3


# --- the loads' virtual work on modes ------------------------------------------------------------
@pytest.mark.parametrize("joints", JOINTS, ids=JID)
@pytest.mark.parametrize("theta3", [0.0, 0.7, -2.2])
def test_unit_loads_virtual_work_on_modes_equals_a_fine_integration_of_their_definitions(joints, theta3):
    m = solve_vertical_modes(P, theta3=theta3, shoulder=joints[0], elbow=joints[1], n_modes=6)
    units = inplane_unit_loads(P, theta3=theta3, shoulder=joints[0], elbow=joints[1])
    assert tuple(units) == UNIT_LOAD_NAMES
    for name, ld in units.items():
        Q = vertical_generalized_force(m, ld)
        ref = _virtual_work_fine(m, name, P)
        # Simpson on 2001 points: ~1e-12 of the modes' scale
        np.testing.assert_allclose(Q, ref, rtol=0, atol=1e-9 * max(1.0, np.abs(ref).max()), err_msg=name)


def test_rotation_loads_are_minus_the_inner_product_with_the_rigid_rotation():
    """Q_j(rotation2) = -<r2, phi_j>: r2 the displacement of a unit rigid turn about the shoulder
    (w2 = x2; u3 = L2 s, w3 = L2 c + x3; every slope 1), the project's in-plane inner product
    (hub J2 included with the spring shoulder). Built as the exact static response to tau2 of a spring
    shoulder (a rigid turn by tau2/K2) so that the inner product's own code computes it."""
    from modal.vertical import vertical_static_deflection
    th = 0.9
    for elbow in (C, S(K=40.0)):
        m = solve_vertical_modes(P, theta3=th, shoulder=S(K=100.0), elbow=elbow, n_modes=6)
        r = vertical_static_deflection(P, theta3=th, shoulder=S(K=100.0), elbow=elbow, tau2=100.0)
        np.testing.assert_allclose(r.w2([P.L2], derivative=1)[0], [1.0], rtol=1e-9)   # it is the unit rigid turn
        u = inplane_unit_loads(P, theta3=th, shoulder=S(K=100.0), elbow=elbow)
        np.testing.assert_allclose(vertical_generalized_force(m, u["rotation2"]), -m.inner_product(r)[:, 0],
                                   rtol=0, atol=1e-9)
        # the rigid inertia is <r2, r2> and the work of -rotation2 on r2
        I_s, _ = inplane_rigid_inertia(P, theta3=th, shoulder=S(K=100.0), elbow=elbow)
        assert abs(r.inner_product()[0, 0] / I_s - 1.0) < 1e-9
        assert abs(-vertical_generalized_force(r, u["rotation2"])[0] / I_s - 1.0) < 1e-9


@pytest.mark.parametrize("theta3", [0.0, 1.1, math.pi])
def test_rigid_inertia_closed_forms_equal_a_quadrature(theta3):
    for sh in (C, S(K=1.0)):
        Is, Ie = inplane_rigid_inertia(P, theta3=theta3, shoulder=sh, elbow=C)
        assert abs(Is / _I_shoulder(P, theta3, isinstance(sh, SpringHinge)) - 1.0) < 1e-13
        assert abs(Ie / _I_elbow(P) - 1.0) < 1e-13


def test_load_algebra_and_the_rigid_acceleration_combination():
    """The docstring's combination reproduces -M a of a rigid acceleration, a point on link 3 at x3."""
    th = 0.6
    u = inplane_unit_loads(P, theta3=th, shoulder=C, elbow=C)
    a2, a3, w2, w3 = 0.7, -1.3, 0.4, 2.1
    ld = (u["rotation2"].scaled(a2) + u["rotation3"].scaled(a3) + u["centripetal2"].scaled(w2**2)
          + u["centripetal3"].scaled(2 * w2 * w3 + w3**2))
    # link-3 point x3 = L3 (the tip body): absolute acceleration of L2 e2(phi) + L3 e3(phi + theta3)
    e2, n2, e3, n3 = _frames(th)
    p_acc = P.L2 * (a2 * n2 - w2**2 * e2) + P.L3 * ((a2 + a3) * n3 - (w2 + w3) ** 2 * e3)
    F = -P.Mtip * p_acc
    np.testing.assert_allclose(ld.tip_force, [F @ e3, F @ n3], rtol=1e-13, atol=1e-15)
    assert abs(ld.tip_moment + P.Itipv * (a2 + a3)) < 1e-16 and abs(ld.rotor3_moment + P.J3 * (a2 + a3)) < 1e-16
    assert abs(ld.elbow_moment + P.Icv * a2) < 1e-16 and abs(ld.hub2_moment + P.J2 * a2) < 1e-16
    # scaled / add are linear, field by field
    z = ld + ld.scaled(-1.0)
    assert all(np.allclose(getattr(z, f.name), 0.0, atol=1e-15) for f in dataclasses.fields(VerticalLoad))


# --- statics: closed forms and moment balances ---------------------------------------------------
def _two_segment_cantilever(p, q2, q3, F_elbow, F_tip, EI2, EI3):
    """Straight cantilever 0..L2 (q2, EI2), L2..L2+L3 (q3, EI3), point forces at L2 and at the end:
    the moment diagram M(x) = moment of the loads beyond x, w'' = M/EI, w(0) = w'(0) = 0;
    tip deflection = int M(x)/EI(x) (L - x) dx, root moment M(0)."""
    L2, L = p.L2, p.L2 + p.L3
    q = lambda x: q2 if x < L2 else q3
    EI = lambda x: EI2 if x < L2 else EI3

    def M(x):
        dist = quad(lambda xi: q(xi) * (xi - x), x, L, points=[L2] if x < L2 else None)[0]
        return dist + (F_elbow * (L2 - x) if x < L2 else 0.0) + F_tip * (L - x)

    tip = quad(lambda x: M(x) / EI(x) * (L - x), 0.0, L, points=[L2], epsabs=0, epsrel=1e-13, limit=200)[0]
    return tip, M(0.0)


def test_statics_straight_arm_under_a_normal_body_force_equals_the_cantilever_moment_diagram():
    p = dataclasses.replace(P, EI3v=4.1, rho3=0.21)   # different EI, rho per segment
    EI2, EI3 = p.in_plane_rigidities()
    eq = VerticalFrequencyEquation(p, 0.0, C, C)
    f = vertical_forced_fields(eq, 0.0, [inplane_unit_loads(p, theta3=0.0, shoulder=C, elbow=C)["uniform_n2"]])
    tip, M0 = _two_segment_cantilever(p, p.rho2, p.rho3, p.Mc, p.Mtip, EI2, EI3)
    assert abs(f.tip_displacement[0, 1] / tip - 1.0) < 1e-11
    assert abs(f.shoulder_torque[0] / M0 - 1.0) < 1e-12
    assert abs(f.tip_displacement[0, 0]) < 1e-18   # no axial part at theta3 = 0


def test_statics_straight_arm_under_an_axial_body_force_is_int_N_over_EA():
    p = dataclasses.replace(P, rho3=0.21)
    eq = VerticalFrequencyEquation(p, 0.0, C, C)
    f = vertical_forced_fields(eq, 0.0, [inplane_unit_loads(p, theta3=0.0, shoulder=C, elbow=C)["uniform_e2"]])
    L2, L3 = p.L2, p.L3
    N2 = lambda x: p.rho2 * (L2 - x) + p.Mc + p.rho3 * L3 + p.Mtip       # tension in link 2 at x
    N3 = lambda x: p.rho3 * (L3 - x) + p.Mtip
    ref = quad(N2, 0, L2)[0] / p.EA2 + quad(N3, 0, L3)[0] / p.EA3
    assert abs(f.tip_displacement[0, 0] / ref - 1.0) < 1e-12
    assert abs(f.tip_displacement[0, 1]) < 1e-18
    np.testing.assert_allclose(f.u2([0.3], derivative=1)[0] * p.EA2, [N2(0.3)], rtol=1e-12)


@pytest.mark.parametrize("elbow", [C, S(K=40.0)], ids=["c", "s"])
@pytest.mark.parametrize("theta3", [0.0, 0.8, -2.5])
def test_statics_rotation2_moment_balance_about_the_shoulder(elbow, theta3):
    """The moment balance about the shoulder. A static field under a load does, on the unit rigid turn
    about the shoulder r2 (no strain; the spring shoulder turns by 1), virtual work
    K2 w2'(0) = Q(r2) = the load's moment about the shoulder; for rotation2 that is -I_shoulder
    (J2 included: the hub couple acts on the spring's side). Link 2's root then carries
    EI2 w2''(0) = K2 w2'(0) - tau2 - M_hub2 (row V3) = -(I_shoulder - J2); with a clamped shoulder
    EI2 w2''(0) is the whole moment of the loads on the arm beyond the root, the same -(I_shoulder - J2)
    (the sign of EI2 w2''(0) is that of a tip force: a force F along n2 at x gives F x > 0)."""
    for sh in (C, S(K=100.0)):
        spring = isinstance(sh, SpringHinge)
        eq = VerticalFrequencyEquation(P, theta3, sh, elbow)
        u = inplane_unit_loads(P, theta3=theta3, shoulder=sh, elbow=elbow)
        f = vertical_forced_fields(eq, 0.0, [u["rotation2"]])
        Is = _I_shoulder(P, theta3, spring)
        if spring:
            assert abs(100.0 * f.theta2_elastic[0] / -Is - 1.0) < 1e-10
            assert abs(f.shoulder_torque[0] / -(Is - P.J2) - 1.0) < 1e-10
        else:
            assert abs(f.theta2_elastic[0]) < 1e-14
            assert abs(f.shoulder_torque[0] / -Is - 1.0) < 1e-10


@pytest.mark.parametrize("shoulder", [C, S(K=100.0)], ids=["c", "s"])
@pytest.mark.parametrize("theta3", [0.0, 0.8, -2.5])
def test_statics_moment_balance_about_the_elbow_and_radial_loads(shoulder, theta3):
    """About the elbow: link 3's root carries the moment of the loads on link 3 and the tip,
    EI3 w3''(0) = -(I_elbow - J3) under rotation3 (the rotor's couple goes into the joint: into
    K3 gamma = -I_elbow with a spring elbow, into the elbow body when locked). Radial loads have no
    moment: centripetal3 about the elbow (EI3 w3''(0) = 0, gamma = 0), centripetal2 about the
    shoulder (EI2 w2''(0) = 0 clamped, w2'(0) = 0 with a spring)."""
    Ie = _I_elbow(P)
    for el in (C, S(K=40.0)):
        eq = VerticalFrequencyEquation(P, theta3, shoulder, el)
        u = inplane_unit_loads(P, theta3=theta3, shoulder=shoulder, elbow=el)
        f = vertical_forced_fields(eq, 0.0, [u["rotation3"], u["centripetal3"], u["centripetal2"]])
        assert abs(f.elbow_torque[0] / -(Ie - P.J3) - 1.0) < 1e-10
        if isinstance(el, SpringHinge):
            assert abs(40.0 * f.theta3_elastic[0] / -Ie - 1.0) < 1e-10
        # scale of a torque under these loads: rho3 L3^2 ~ 0.04 N m
        assert abs(f.elbow_torque[1]) < 1e-13 and abs(f.theta3_elastic[1]) < 1e-14
        if isinstance(shoulder, SpringHinge):
            assert abs(f.theta2_elastic[2]) < 1e-14
        else:
            assert abs(f.shoulder_torque[2]) < 1e-12
        # but the radial loads do bend the arm
        assert abs(f.tip_displacement[1, 0]) > 1e-9 or abs(f.tip_displacement[1, 1]) > 1e-9


@pytest.mark.parametrize("theta3", [0.0, 0.9])
def test_gravity_on_a_spring_shoulder_with_link_2_level_is_the_weights_first_moment(theta3):
    """theta2 = 90 deg: link 2 level, up = n2. The weights' moment about the shoulder is
    -g sum m (P2 . e2) (a weight -g m n2 at horizontal distance P2 . e2), which the spring carries:
    K2 w2'(0) = that moment; with theta2 = 0 (link 2 up) the link-2 weight has no moment."""
    K2 = 300.0
    g = 9.81
    eq = VerticalFrequencyEquation(P, theta3, S(K=K2), S(K=40.0))
    ld90 = gravity_load(P, theta2=math.pi / 2, theta3=theta3, shoulder=S(K=K2), elbow=S(K=40.0))
    ld0 = gravity_load(P, theta2=0.0, theta3=theta3, shoulder=S(K=K2), elbow=S(K=40.0))
    f = vertical_forced_fields(eq, 0.0, [ld90, ld0])
    c, s = math.cos(theta3), math.sin(theta3)
    first = (P.rho2 * quad(lambda x: x, 0, P.L2)[0] + P.Mc * P.L2 + P.rho3 * quad(lambda x: P.L2 + c * x, 0, P.L3)[0]
             + P.Mtip * (P.L2 + c * P.L3))
    assert abs(K2 * f.theta2_elastic[0] / (-g * first) - 1.0) < 1e-10
    # theta2 = 0: weight -g along e2; only link 3's offset s x3 from link 2's line gives a moment
    # a force -g m e2 at P2 = a e2 + b n2 has the moment (P2 x F).e_z = +g m b, b = s x3 on link 3
    m0 = g * (P.rho3 * quad(lambda x: s * x, 0, P.L3)[0] + P.Mtip * s * P.L3)
    assert abs(K2 * f.theta2_elastic[1] - m0) < 1e-10 * max(1.0, abs(m0))


def test_statics_reciprocity_and_energy_of_every_unit_and_point_load():
    """Maxwell-Betti: the static field of load A does on load B the work field B does on load A, and
    both equal the strain-energy product [x_A, x_B] (a symmetric positive matrix)."""
    th = 1.2
    sh, el = S(K=100.0), S(K=40.0)
    eq = VerticalFrequencyEquation(P, th, sh, el)
    loads = list(inplane_unit_loads(P, theta3=th, shoulder=sh, elbow=el).values())
    loads += [VerticalLoad(elbow_force=(3.0, -2.0)), VerticalLoad(elbow_moment=0.7), VerticalLoad(rotor3_moment=-0.4),
              VerticalLoad(hub2_moment=0.3), VerticalLoad(tip_force=(5.0, 1.0)), VerticalLoad(tip_moment=0.2),
              VerticalLoad(tau2=1.0), VerticalLoad(tau3=-0.5), VerticalLoad(p2=(0.3, -2.0), a3=(7.0, 3.0))]
    f = vertical_forced_fields(eq, 0.0, loads)
    W = np.stack([vertical_generalized_force(f, ld) for ld in loads], axis=1)   # W[a, b]: field a, load b
    K = f.stiffness_product()
    scale = np.sqrt(np.outer(np.diag(K), np.diag(K)))
    assert np.all(np.diag(K) > 0)
    np.testing.assert_allclose(W / scale, W.T / scale, rtol=0, atol=1e-10)
    np.testing.assert_allclose(K / scale, W / scale, rtol=0, atol=1e-10)


def test_statics_with_a_locked_elbow_rotor_and_elbow_couples_act_alike_and_hub_couple_is_absorbed_by_a_clamp():
    eq = VerticalFrequencyEquation(P, 0.5, C, C)
    f = vertical_forced_fields(eq, 0.0, [VerticalLoad(rotor3_moment=1.0), VerticalLoad(elbow_moment=1.0),
                                         VerticalLoad(hub2_moment=1.0), VerticalLoad(tau2=1.0), VerticalLoad(tau3=1.0)])
    np.testing.assert_allclose(f.outputs()[:, 0], f.outputs()[:, 1], rtol=1e-12, atol=1e-18)
    assert np.abs(f.outputs()[:, 2:]).max() == 0.0
    # the couple's moment about the shoulder goes into the clamp: EI2 w2''(0) = 1
    assert abs(f.shoulder_torque[0] - 1.0) < 1e-12


# --- harmonic solutions --------------------------------------------------------------------------
def _row_residuals(f, k, ld, omega, p):
    """docs/model.md's rows (V1)..(V12) with the loads, written out from the fields' values; each
    relative to its largest term. Load signs from the virtual work: a force F along +n2 on the elbow
    body enters its n2 balance (the dw2(L2) terms of dV - w^2 dT - dW = 0) as
    -EI2 w2''' + c EI3 w3''' - s EA3 u3' - w^2 Mc w2 - F_n2 = 0 (a cantilever's end load: -EI w''' = F), etc."""
    EI2, EI3 = p.in_plane_rigidities()
    eq = f.equation
    c, s = eq.c, eq.s
    L2, L3, W = p.L2, p.L3, omega**2
    w2 = lambda x, d=0: f.w2([x], derivative=d)[k, 0]
    w3 = lambda x, d=0: f.w3([x], derivative=d)[k, 0]
    u2 = lambda x, d=0: f.u2([x], derivative=d)[k, 0]
    u3 = lambda x, d=0: f.u3([x], derivative=d)[k, 0]
    # kinematic rows relative to the field's displacement (slope) scale, balance rows to their largest term
    xs2, xs3 = np.linspace(0, L2, 9), np.linspace(0, L3, 9)
    disp = max(np.abs(f.w2(xs2)[k]).max(), np.abs(f.w3(xs3)[k]).max(), np.abs(f.u2(xs2)[k]).max(),
               np.abs(f.u3(xs3)[k]).max(), 1e-300)
    slope = max(np.abs(f.w2(xs2, derivative=1)[k]).max(), np.abs(f.w3(xs3, derivative=1)[k]).max(), 1e-300)
    rows = [([w2(0)], disp), ([u2(0)], disp)]
    if eq.spring2:
        rows.append(([EI2 * w2(0, 2), -(eq.K2 - W * p.J2) * w2(0, 1), ld.tau2 + ld.hub2_moment], None))
    else:
        rows.append(([w2(0, 1)], slope))
    rows.append(([u3(0), -c * u2(L2), -s * w2(L2)], disp))
    rows.append(([w3(0), s * u2(L2), -c * w2(L2)], disp))
    rows.append(([p.EA2 * u2(L2, 1), -c * p.EA3 * u3(0, 1), -s * EI3 * w3(0, 3), -W * p.Mc * u2(L2),
                  -ld.elbow_force[0]], None))
    rows.append(([-EI2 * w2(L2, 3), -s * p.EA3 * u3(0, 1), c * EI3 * w3(0, 3), -W * p.Mc * w2(L2),
                  -ld.elbow_force[1]], None))
    gamma = w3(0, 1) - w2(L2, 1)
    if eq.spring3:
        rows.append(([EI2 * w2(L2, 2), -W * p.Icv * w2(L2, 1), -eq.K3 * gamma, ld.tau3, -ld.elbow_moment], None))
        rows.append(([-EI3 * w3(0, 2), -W * p.J3 * w3(0, 1), eq.K3 * gamma, -ld.tau3, -ld.rotor3_moment], None))
    else:
        rows.append(([w3(0, 1), -w2(L2, 1)], slope))
        rows.append(([EI2 * w2(L2, 2), -EI3 * w3(0, 2), -W * (p.Icv + p.J3) * w2(L2, 1), -ld.elbow_moment,
                      -ld.rotor3_moment], None))
    rows.append(([p.EA3 * u3(L3, 1), -W * p.Mtip * u3(L3), -ld.tip_force[0]], None))
    rows.append(([EI3 * w3(L3, 2), -W * p.Itipv * w3(L3, 1), -ld.tip_moment], None))
    rows.append(([EI3 * w3(L3, 3), W * p.Mtip * w3(L3), ld.tip_force[1]], None))
    # balance rows relative to the largest term of any balance row of this field (force and moment
    # scales alike: the links are ~0.5 m long)
    force = max(max(max(abs(v) for v in t) for t, sc in rows if sc is None), 1e-300)
    return np.array([abs(sum(t)) / (sc if sc is not None else force) for t, sc in rows])


def _field_residuals(f, k, ld, omega, p):
    EI2, EI3 = p.in_plane_rigidities()
    out = []
    for link, EI, EA, rho, L, pq, aq in ((2, EI2, p.EA2, p.rho2, p.L2, ld.p2, ld.a2),
                                         (3, EI3, p.EA3, p.rho3, p.L3, ld.p3, ld.a3)):
        x = np.linspace(0.0, L, 9)
        w = getattr(f, f"w{link}")
        u = getattr(f, f"u{link}")
        q, a = pq[0] + pq[1] * x, aq[0] + aq[1] * x
        # EI w'''' - rho w^2 w = p;  EA u'' + rho w^2 u = -a
        tb = [EI * w(x, derivative=4)[k], -rho * omega**2 * w(x)[k], -q]
        ta = [EA * u(x, derivative=2)[k], rho * omega**2 * u(x)[k], a]
        for t in (tb, ta):
            size = np.max(np.abs(np.stack(t)))
            out.append(np.max(np.abs(sum(t))) / max(size, 1e-300))
    return np.array(out)


@pytest.mark.parametrize("joints", JOINTS, ids=JID)
@pytest.mark.parametrize("theta3, omega", [(0.0, 0.0), (0.7, 0.0), (0.7, 2 * math.pi * 2.6), (-2.0, 2 * math.pi * 17.0),
                                           (2.9, 2 * math.pi * 80.0)])
def test_forced_fields_satisfy_field_equations_and_every_row(joints, theta3, omega):
    eq = VerticalFrequencyEquation(P, theta3, *joints)
    loads = list(inplane_unit_loads(P, theta3=theta3, shoulder=joints[0], elbow=joints[1]).values())
    loads += [VerticalLoad(p2=(0.3, -2.0), p3=(1.0, 4.0), a2=(-5.0, 8.0), a3=(7.0, 3.0), elbow_force=(3.0, -2.0),
                           elbow_moment=0.7, rotor3_moment=-0.4, hub2_moment=0.3, tip_force=(5.0, 1.0),
                           tip_moment=0.2, tau2=1.0, tau3=-0.5)]
    f = vertical_forced_fields(eq, omega, loads)
    for k, ld in enumerate(loads):
        assert _row_residuals(f, k, ld, omega, P).max() < 1e-10, k
        assert _field_residuals(f, k, ld, omega, P).max() < 1e-9, k


def test_harmonic_solution_equals_the_modal_sum_with_static_correction_converging():
    """x(w) = x_static + sum_j phi_j Q_j [1/(w_j^2 - w^2) - 1/w_j^2] (undamped, mass-normalized modes):
    the truncated sum converges to the exact harmonic field as modes are added."""
    th, omega = 0.8, 2 * math.pi * 2.5
    sh, el = S(K=100.0), S(K=40.0)
    eq = VerticalFrequencyEquation(P, th, sh, el)
    u = inplane_unit_loads(P, theta3=th, shoulder=sh, elbow=el)
    ld = u["rotation2"] + u["uniform_n2"].scaled(-3.0) + VerticalLoad(tip_force=(2.0, 1.0), tau3=0.4)
    exact = vertical_forced_fields(eq, omega, [ld]).outputs()[:, 0]
    static = vertical_forced_fields(eq, 0.0, [ld]).outputs()[:, 0]
    m = solve_vertical_modes(P, theta3=th, shoulder=sh, elbow=el, n_modes=24)
    Q = vertical_generalized_force(m, ld)
    Y = m.outputs()
    errs = []
    for n in (2, 6, 12, 24):
        wj2 = m.omega[:n] ** 2
        approx = static + Y[:, :n] @ (Q[:n] * (1.0 / (wj2 - omega**2) - 1.0 / wj2))
        errs.append(np.max(np.abs(approx - exact) / np.abs(exact)))
    assert errs[-1] < 1e-9 and all(b < 1e-2 * a for a, b in zip(errs, errs[1:])), errs   # 6e-3, 2e-5, 2e-8, 4e-11
    # without the static correction it is far worse
    plain = Y @ (Q / (m.omega**2 - omega**2))
    assert np.max(np.abs(plain - exact) / np.abs(exact)) > 10 * errs[-1]


@pytest.mark.parametrize("omega", [0.0, 2 * math.pi * 3.1])
def test_straight_arm_equals_the_horizontal_subsystem_under_the_same_distributed_load(omega):
    """theta3 = 0, EA huge: the in-plane bending rows are the horizontal no-torsion ones with
    Ic = Icv + J3, Itip = Itipv (docs/model.md 10.3); same loads in both implementations."""
    p = dataclasses.replace(P, J3=0.0, EA2=1e13, EA3=1e13, Ic=P.Icv, Itip=P.Itipv)
    eqv = VerticalFrequencyEquation(p, 0.0, C, C)
    eqh = FrequencyEquation(p, math.pi / 2, 0.0, Clamped(), torsion=False)
    uv = inplane_unit_loads(p, theta3=0.0, shoulder=C, elbow=C)["uniform_n2"]
    lv = [uv, VerticalLoad(p2=(0.2, 1.5), p3=(-0.4, 3.0), tip_moment=0.3, elbow_moment=-0.2)]
    lh = [Load(q2=(p.rho2, 0.0), q3=(p.rho3, 0.0), elbow_force=p.Mc, tip_force=p.Mtip),
          Load(q2=(0.2, 1.5), q3=(-0.4, 3.0), tip_moment=0.3, elbow_moment=-0.2)]
    fv = vertical_forced_fields(eqv, omega, lv)
    fh = forced_fields(eqh, omega, lh)
    x2, x3 = np.linspace(0, p.L2, 5), np.linspace(0, p.L3, 5)
    for k in range(2):
        np.testing.assert_allclose(fv.w2(x2)[k], fh.phi(x2)[k], rtol=1e-9, atol=1e-12 * abs(fh.tip_deflection[k]))
        np.testing.assert_allclose(fv.w3(x3)[k], fh.psi(x3)[k], rtol=1e-9, atol=1e-12 * abs(fh.tip_deflection[k]))
        np.testing.assert_allclose(fv.w2(x2, derivative=2)[k], fh.phi(x2, derivative=2)[k], rtol=1e-8,
                                   atol=1e-10 * np.abs(fh.phi(x2, derivative=2)[k]).max())


# --- bad input -----------------------------------------------------------------------------------
@pytest.mark.parametrize("kwargs, match", [
    ({"p2": (1.0, float("nan"))}, r"p2\[1\] = nan"),
    ({"tip_force": (1.0, 2.0, 3.0)}, r"tip_force = \(1.0, 2.0, 3.0\) is not allowed: it must be a pair"),
    ({"elbow_force": 1.0}, "elbow_force = 1.0 is not allowed: it must be a pair"),
    ({"tau3": float("inf")}, "tau3 = inf"),
    ({"hub2_moment": float("-inf")}, "hub2_moment = -inf"),
])
def test_bad_loads_are_refused_naming_the_field(kwargs, match):
    with pytest.raises(ValueError, match=match):
        VerticalLoad(**kwargs)


def test_bad_solves_are_refused():
    eq = VerticalFrequencyEquation(P, 0.3, S(K=100.0), C)
    ld = [VerticalLoad(tip_force=(0.0, 1.0))]
    m = solve_vertical_modes(P, theta3=0.3, shoulder=S(K=100.0), elbow=C, n_modes=2)
    with pytest.raises(ValueError, match="natural frequency"):
        vertical_forced_fields(eq, float(m.omega[1]), ld)
    with pytest.raises(ValueError, match=r"omega = -1.0 rad/s is not allowed"):
        vertical_forced_fields(eq, -1.0, ld)
    with pytest.raises(ValueError, match="omega = nan"):
        vertical_forced_fields(eq, float("nan"), ld)
    for sh, el, who in ((S(K=0.0), C, "the shoulder"), (C, S(K=0.0), "the elbow"),
                        (S(K=0.0), S(K=0.0), "the shoulder and the elbow")):
        eq0 = VerticalFrequencyEquation(P, 0.3, sh, el)
        with pytest.raises(ValueError, match=f"K = 0.0 is not allowed: {who} is a free hinge"):
            vertical_forced_fields(eq0, 0.0, ld)
        vertical_forced_fields(eq0, 5.0, ld)   # a forcing frequency is fine
    with pytest.raises(TypeError, match="VerticalLoad"):
        vertical_forced_fields(eq, 1.0, [Load(tip_force=1.0)])
    with pytest.raises(TypeError, match="VerticalFrequencyEquation"):
        vertical_forced_fields(FrequencyEquation(P, 1.0, 0.3, Clamped()), 1.0, ld)
    with pytest.raises(TypeError, match="VerticalFieldSet"):
        vertical_generalized_force(object(), ld[0])
    with pytest.raises(ValueError, match="theta3"):
        inplane_unit_loads(P, theta3=4.0, shoulder=C, elbow=C)
    with pytest.raises(ValueError, match="g = nan"):
        gravity_load(P, theta2=0.0, theta3=0.0, shoulder=C, elbow=C, g=float("nan"))
