"""Joint motion as forcing in modal/: the rigid-rotation field and load, closed-form statics, the servo
reference, the free joint's rigid mode, and the energy balance of a slew."""

import dataclasses
import math

import numpy as np
import pytest

from modal import ArmParameters, Clamped, PinnedSpring, solve_modes
from modal.frequency import FrequencyEquation
from modal.loads import (Load, forced_fields, generalized_force, rigid_inertia, rigid_rotation_field,
                         rigid_rotation_load)
from modal.response import INPUT_NAMES, OUTPUT_NAMES, ModalModel, harmonic_response, output_matrix, static_deflection, \
    step_matrices

P = ArmParameters.preset("paper")
ALPHA = INPUT_NAMES.index("alpha1")
TORQUE = OUTPUT_NAMES.index("joint1_reaction_torque")
LAG = OUTPUT_NAMES.index("theta1_elastic")


def _uniform_arm(EI=3.0, rho=0.7, L=0.4):
    """Two equal links, no bodies: with theta3 = 0 the straight arm is one uniform beam of length 2L."""
    return ArmParameters(L2=L, L3=L, rho2=rho, rho3=rho, EI2=EI, EI3=EI, GJ2=1.0, b2=1e-6, Mc=0.0, Ic=0.0, Jc0=0.0,
                         Jc_sin2=0.0, Mtip=0.0, Itip=0.0, J1=0.0)


def test_uniform_cantilever_under_constant_alpha1_matches_closed_form():
    """11 rho alpha1 L^5 / (120 EI): a uniform cantilever under the load rho alpha1 x (the straight
    horizontal arm, equal links, no bodies, torsion off) -- exactly, and from the modal model's
    statics with the static correction (any number of modes)."""
    p = _uniform_arm()
    alpha1, L = 2.5, 2 * p.L2
    closed = -11.0 * p.rho2 * alpha1 * L**5 / (120.0 * p.EI2)  # the inertial load points against the turn
    cfg = dict(theta2=math.pi / 2, theta3=0.0, joint=Clamped(), torsion=False)
    exact = static_deflection(p, **cfg, alpha1=alpha1)
    assert float(exact.tip_deflection[0]) == pytest.approx(closed, rel=1e-12)
    for n in (1, 3):
        model = ModalModel(solve_modes(p, **cfg, n_modes=n))
        u = np.zeros(len(INPUT_NAMES)); u[ALPHA] = alpha1
        assert model.static_outputs(u)[0] == pytest.approx(closed, rel=1e-9)
        raw = (model.C @ (model.B @ u / model.omega**2))[0]
        assert abs(raw / closed - 1) > 1e-6  # the correction is doing work


def test_slowly_applied_alpha1_settles_on_the_exact_static_deflection():
    """A damped arm under alpha1 ramped up over 2 s and then held settles on the exact static value (1e-9)."""
    cfg = dict(theta2=math.pi / 2, theta3=math.radians(30), joint=Clamped())
    model = ModalModel(solve_modes(P, **cfg, n_modes=4), damping_ratio=0.5)
    t = np.arange(0.0, 12.0, 1e-3)
    u = np.zeros((t.size, len(INPUT_NAMES)))
    u[:, ALPHA] = 0.8 * np.clip(t / 2.0, 0.0, 1.0)
    y, _ = model.simulate(t, u)
    exact = output_matrix(static_deflection(P, **cfg, alpha1=0.8), model.gauges)[:, 0]
    np.testing.assert_allclose(y[-1], exact, rtol=1e-9, atol=1e-9 * np.abs(exact).max())


@pytest.mark.parametrize("theta2", [math.pi / 2, 1.0, 2.3])
def test_clamp_reacts_the_rigid_inertia_times_alpha1(theta2):
    """Statically the clamp holds the whole arm's rigid inertia: joint1_reaction_torque = -J alpha1,
    J in closed form (rigid_inertia); bending and torsion shares both count off the horizontal."""
    theta3 = 0.7
    J = rigid_inertia(P, theta2=theta2, theta3=theta3, joint=Clamped())
    d = static_deflection(P, theta2=theta2, theta3=theta3, joint=Clamped(), alpha1=1.0)
    assert float(d.joint_torque[0]) == pytest.approx(-J, rel=1e-10)


@pytest.mark.parametrize("joint, theta2", [(PinnedSpring(K1=80.0), math.pi / 2), (PinnedSpring(K1=80.0), 1.1),
                                           (PinnedSpring(K1=80.0, root_twist=True), 1.1)])
def test_servo_lags_the_reference_by_the_rigid_inertia(joint, theta2):
    """Under a constant reference acceleration the joint lags by J alpha / K1 (whole-arm balance)."""
    J = rigid_inertia(P, theta2=theta2, theta3=0.4, joint=joint)
    d = static_deflection(P, theta2=theta2, theta3=0.4, joint=joint, alpha1=2.0)
    assert float(d.theta1[0]) == pytest.approx(-2.0 * J / joint.K1, rel=1e-10)


@pytest.mark.parametrize("joint", [Clamped(), PinnedSpring(K1=50.0), PinnedSpring(K1=50.0, root_twist=True)])
def test_rigid_field_is_strain_free_and_its_inertia_is_the_closed_form(joint):
    """The exact static turn under tau1 is r / K1 (pinned); the virtual work of the rigid-rotation
    load on it is -J / K1 (quadrature of the exact field against the closed-form J)."""
    theta2, theta3 = 1.2, -0.6
    p = P
    if isinstance(joint, Clamped):  # the clamp: build the rigid field as the pinned joint's static turn
        joint_s = PinnedSpring(K1=50.0, root_twist=True)
    else:
        joint_s = joint
    turn = static_deflection(p, theta2=theta2, theta3=theta3, joint=joint_s, tau1=50.0)  # r exactly
    r = rigid_rotation_field(p, theta2=theta2, theta3=theta3, joint=joint_s)
    x = np.linspace(0, p.L2, 7)
    np.testing.assert_allclose(turn.phi(x)[0], r.slope2 * x, atol=1e-12)
    np.testing.assert_allclose(turn.eta(x)[0], r.twist2, atol=1e-12)
    np.testing.assert_allclose(turn.psi(x * p.L3 / p.L2)[0], r.y3_root + r.slope3 * x * p.L3 / p.L2, atol=1e-12)
    assert float(turn.tip_deflection[0]) == pytest.approx(r.tip, rel=1e-12)
    load = rigid_rotation_load(p, theta2=theta2, theta3=theta3, joint=joint_s)
    J = rigid_inertia(p, theta2=theta2, theta3=theta3, joint=joint_s)
    assert float(generalized_force(turn, load)[0]) == pytest.approx(-J, rel=1e-12)
    # the paper's pinned joint (no root twist) turns about link 2's in-plane normal: no twist
    assert (r.twist2 == 0.0) == (isinstance(joint_s, PinnedSpring) and not joint_s.root_twist)


def test_rigid_inertia_of_the_default_arm():
    """The paper preset at theta2 = 90 deg, theta3 = 30 deg, summed by hand from the parameters."""
    p, s = P, math.sin(math.radians(60))  # link 3 at theta2 - theta3 = 60 deg from the vertical
    X = p.L2 + p.L3 * s
    J = (p.rho2 * p.L2**3 / 3 + p.rho3 * (p.L2**2 * p.L3 + p.L2 * s * p.L3**2 + s * s * p.L3**3 / 3) + p.Mc * p.L2**2
         + p.Ic + p.Mtip * X**2 + p.Itip * s * s)
    cfg = dict(theta2=math.pi / 2, theta3=math.radians(30))
    assert rigid_inertia(p, **cfg, joint=Clamped()) == pytest.approx(J, rel=1e-14)
    assert rigid_inertia(p, **cfg, joint=PinnedSpring(K1=1.0)) == pytest.approx(J + p.J1, rel=1e-14)


@pytest.mark.parametrize("joint, theta2", [(PinnedSpring(K1=100.0), math.pi / 2),
                                           (PinnedSpring(K1=100.0, root_twist=True), 1.0),
                                           (PinnedSpring(K1=30.0), 2.0)])
def test_servo_reference_is_the_response_to_K1_theta_ref(joint, theta2):
    """Relative to the reference, the arm obeys (M+J1) z'' + (K+K1) z = -alpha_ref (M+J1) r: the same
    as the absolute arm under tau1 = K1 theta_ref. Exact harmonic solutions of both agree (to
    round-off), and the modal forces obey -<mode, r> = -K1 phi_j'(0)/(sin(theta2) w_j^2)."""
    cfg = dict(theta2=theta2, theta3=0.5, joint=joint)
    for w in (3.0, 47.0, 160.0):
        absolute = output_matrix(harmonic_response(P, **cfg, omega=w, tau1=joint.K1))[:, 0]
        relative = output_matrix(harmonic_response(P, **cfg, omega=w, alpha1=-w * w))[:, 0]  # theta_ref = 1 e^{iwt}
        r = rigid_rotation_field(P, **cfg)
        shift = np.zeros(len(OUTPUT_NAMES))
        shift[OUTPUT_NAMES.index("tip_deflection")] = r.tip
        shift[OUTPUT_NAMES.index("theta1_elastic")] = 1.0
        # two separate exact solves of an 11 x 11 system with condition ~1e4..1e5: round-off ~1e-12
        np.testing.assert_allclose(relative + shift, absolute, rtol=0, atol=1e-11 * np.abs(absolute).max())
    m = solve_modes(P, **cfg, n_modes=8)
    B = ModalModel(m).B
    np.testing.assert_allclose(B[:, ALPHA], -joint.K1 * B[:, 0] / m.omega**2, rtol=0,
                               atol=1e-12 * np.abs(B[:, ALPHA]).max())


@pytest.mark.parametrize("joint, theta2", [(PinnedSpring(K1=0.0), math.pi / 2),
                                           (PinnedSpring(K1=0.0, root_twist=True), 1.0)])
def test_free_joint_rigid_mode_is_the_rigid_rotation(joint, theta2):
    """K1 = 0: mode 1 is r / sqrt(J) (Eq. (37) normalization with the closed-form J), it carries no
    elastic tip deflection, and its participation in alpha1 is -sqrt(J)."""
    cfg = dict(theta2=theta2, theta3=0.6, joint=joint)
    m = solve_modes(P, **cfg, n_modes=4)
    J = rigid_inertia(P, **cfg)
    assert m.omega[0] == 0.0
    assert abs(m.theta1[0]) == pytest.approx(1.0 / math.sqrt(J), rel=1e-10)
    model = ModalModel(m)
    assert abs(model.C[OUTPUT_NAMES.index("tip_deflection_elastic"), 0]) < 1e-12
    assert model.B[0, ALPHA] * np.sign(m.theta1[0]) == pytest.approx(-math.sqrt(J), rel=1e-10)


@pytest.mark.parametrize("joint", [Clamped(), PinnedSpring(K1=100.0, root_twist=True)])
def test_undamped_slew_energy_balance(joint):
    """The work the joint does on the arm, integrated from the model's own reaction-torque output,
    equals the change of kinetic plus strain energy of the arm (rigid turn + modes) over a slew."""
    cfg = dict(theta2=math.radians(80), theta3=math.radians(30), joint=joint)
    m = solve_modes(P, **cfg, n_modes=8)
    model = ModalModel(m)
    J = rigid_inertia(P, **cfg)
    b = -model.B[:, ALPHA]  # <mode_j, r>
    pinned = isinstance(joint, PinnedSpring)
    h, T = 2e-3, 0.4
    nodes, weights = np.polynomial.legendre.leggauss(8)
    s_nodes, w_nodes = 0.5 * h * (nodes + 1), 0.5 * h * weights
    steps = [step_matrices(m.omega, 0.0, s) for s in s_nodes]
    Phi, Gam = step_matrices(m.omega, 0.0, h)
    x = np.zeros((2, m.n_modes))
    th, om = 0.0, 0.0
    work = 0.0

    def alpha(t):  # cycloidal slew of 0.05 rad in T, acceleration held per step (its value mid-step)
        return 0.05 * 2 * math.pi / T**2 * math.sin(2 * math.pi * t / T) if t < T else 0.0

    def energy(x, om):
        return 0.5 * J * om**2 + om * (b @ x[1]) + 0.5 * np.sum(x[1] ** 2 + m.omega**2 * x[0] ** 2)

    e0 = energy(x, om)
    for k in range(int(0.6 / h)):
        a = alpha((k + 0.5) * h)
        u = np.zeros(len(INPUT_NAMES)); u[ALPHA] = a
        Q = model.B @ u
        for (Ph, Gm), s, wq in zip(steps, s_nodes, w_nodes):
            xs = np.einsum("nij,jn->in", Ph, x) + Gm.T * Q
            if pinned:  # the reference drives the arm (with J1) through the servo spring K1 (theta_ref - theta)
                drive = -joint.K1 * (model.C[LAG] @ xs[0] + model.D[LAG] @ u)
            else:  # the clamp's torque on the arm: minus that of link 2 on the joint (undamped)
                drive = -(model.C[TORQUE] @ xs[0] + model.D[TORQUE] @ u)
            work += wq * (om + a * s) * drive
        x = np.einsum("nij,jn->in", Phi, x) + Gam.T * Q
        om += a * h
    exchanged = energy(x, om) - e0
    assert exchanged > 0
    assert abs(work - exchanged) < 1e-9 * exchanged


@pytest.mark.parametrize("theta2", [math.pi / 2, 1.1, 2.2])
@pytest.mark.parametrize("which", [2, 3])
def test_coriolis_loads_turn_the_arm_like_its_changing_inertia(theta2, which):
    """While the configuration moves, the arm's angular momentum J(theta) omega1 changes by
    J' theta' omega1: the Coriolis loads' moment about the axis (their virtual work on the rigid
    field) is -dJ/dtheta per unit omega1 theta', and statically the clamp reacts with exactly that.
    J from the closed form, differentiated numerically. (Jc_sin2 = 0: the elbow's theta3-dependent
    inertia is a model of the elbow, not a motion.)"""
    from modal.loads import coriolis_loads

    p = dataclasses.replace(P, Jc_sin2=0.0)
    theta3, h = 0.7, 1e-5
    J = lambda t2, t3: rigid_inertia(p, theta2=t2, theta3=t3, joint=Clamped())
    dJ = ((J(theta2 + h, theta3) - J(theta2 - h, theta3)) if which == 2 else
          (J(theta2, theta3 + h) - J(theta2, theta3 - h))) / (2 * h)
    load = coriolis_loads(p, theta2=theta2, theta3=theta3)[which - 2]
    turn = static_deflection(p, theta2=theta2, theta3=theta3, joint=PinnedSpring(K1=50.0, root_twist=True),
                             tau1=50.0)  # the rigid field r, exactly
    assert float(generalized_force(turn, load)[0]) == pytest.approx(-dJ, rel=1e-7, abs=1e-9)
    clamp = static_deflection(p, theta2=theta2, theta3=theta3, joint=Clamped(), load=load)
    assert float(clamp.joint_torque[0]) == pytest.approx(-dJ, rel=1e-7, abs=1e-9)
