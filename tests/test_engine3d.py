"""The 3-D engine (fmu.engine3d): both planes on one grid, held to modal's exact references and to closed forms."""

import math

import numpy as np
import pytest

from fmu.engine3d import (N_INPUTS_3D, OUTPUTS_3D, VERTICAL_OFFSET_IN, VERTICAL_OFFSET_OUT, Arm3DStepper, Engine3D,
                          Spec3D)
from modal import ArmParameters, Clamped, PinnedSpring, SpringHinge, solve_modes, solve_vertical_modes
from modal.arm3d import VerticalLoadModel, vertical_inputs
from modal.interplane import (CoupledModalModel, centrifugal_stiffness, inplane_gyroscopic, interplane_coupling,
                              interplane_frame_coupling)
from modal.response import ModalModel

P = ArmParameters.preset()
CASES = [
    (1.2, 0.7, PinnedSpring(K1=100.0), SpringHinge(K=100.0), Clamped()),
    (math.pi / 2, -0.4, Clamped(), Clamped(), SpringHinge(K=60.0)),
]


def reference(spec, theta2, theta3, zeta):
    h = solve_modes(spec.params, theta2=theta2, theta3=theta3, joint=spec.joint, n_modes=spec.n_horizontal)
    v = solve_vertical_modes(spec.params, theta3=theta3, shoulder=spec.shoulder, elbow=spec.elbow,
                             n_modes=spec.n_vertical)
    return CoupledModalModel(ModalModel(h, gauges=spec.gauges), VerticalLoadModel(v, gauges=spec.gauges),
                             interplane_coupling(h, v, theta2=theta2), inplane=inplane_gyroscopic(v),
                             centrifugal=centrifugal_stiffness(h, v, theta2=theta2),
                             frame=interplane_frame_coupling(h, v, theta2=theta2), damping_ratio=zeta)


def run_engine(eng, dt, u, omega1=None, alpha1=None):
    ys = [eng.y.copy()]
    for k in range(u.shape[0] - 1):
        w1 = 0.0 if omega1 is None else omega1[k]
        a1 = 0.0 if alpha1 is None else alpha1[k]
        ys.append(eng.advance(dt, u[k], omega1=w1, alpha1=a1).copy())
    return np.array(ys)


@pytest.mark.parametrize("theta2, theta3, joint, shoulder, elbow", CASES)
def test_uncoupled_steps_are_exact(theta2, theta3, joint, shoulder, elbow):
    spec = Spec3D(P, joint, shoulder, elbow, n_horizontal=5, n_vertical=5)
    eng = Engine3D(spec, theta2, theta3, damping_ratio=0.02, shared=False)
    ref = reference(spec, theta2, theta3, 0.02)
    rng = np.random.default_rng(7)
    N, dt = 400, 1e-3
    u = rng.normal(size=(N, N_INPUTS_3D))
    u[0] = 0.0
    y = run_engine(eng, dt, u)
    yr, _ = ref.simulate(np.arange(N) * dt, u)
    # the engine's first row is at t = 0 with u = 0; from then on y_k uses u_(k-1) held: compare with the ZOH reference
    yr_engine_convention = yr[1:] + (u[:-1] - u[1:]) @ ref.D.T
    scale = np.abs(yr).max(axis=0) + 1e-300
    assert np.abs((y[1:] - yr_engine_convention) / scale).max() < 1e-11


@pytest.mark.parametrize("theta2, theta3, joint, shoulder, elbow", CASES)
def test_coupled_steps_converge_at_second_order_to_the_exact_reference(theta2, theta3, joint, shoulder, elbow):
    spec = Spec3D(P, joint, shoulder, elbow, n_horizontal=5, n_vertical=5)
    ref = reference(spec, theta2, theta3, 0.0)
    T = 1.0
    errs = []
    for dt in (2e-3, 1e-3):
        N = int(round(T / dt)) + 1
        t = np.arange(N) * dt
        u = np.zeros((N, N_INPUTS_3D))
        u[t < 0.05, VERTICAL_OFFSET_IN + 1] = 1.0  # a tau3 pulse sets off the vertical plane (or a tip force)
        u[t < 0.05, VERTICAL_OFFSET_IN + 3] = 1.0
        w1 = np.full(N, 1.0)
        a1 = np.full(N, 0.3)
        eng = Engine3D(spec, theta2, theta3, shared=False)
        y = run_engine(eng, dt, u, w1, a1)
        yr, _ = ref.simulate(t, u, omega1=w1, alpha1=a1)
        yr_e = yr[1:] + (u[:-1] - u[1:]) @ ref.D.T
        tip_h = 0  # horizontal tip deflection: it moves only through the coupling (and alpha1)
        errs.append(np.abs(y[1:, tip_h] - yr_e[:, tip_h]).max() / np.abs(yr_e[:, tip_h]).max())
    assert errs[1] < 2e-4
    assert 3.0 < errs[0] / errs[1] < 5.0  # second order


def jacobi_integral(eng, omega1):
    """The energy in the turning frame, conserved at constant omega1: the modal energy minus the centrifugal potential."""
    nh, n = eng.n_h, eng.n
    Ch, Cv = eng.centrifugal
    q = eng.x[:n]
    return eng.energy() - 0.5 * omega1**2 * float(q[:nh] @ Ch @ q[:nh] + q[nh:] @ Cv @ q[nh:])


def test_coupled_steps_keep_energy_at_constant_rate():
    # the gyroscopic coupling does no work: at constant omega1 the exact system keeps its Jacobi integral. The
    # trapezoid around the exact modal step changes it at second order in the step (measured 1.9e-6, 4.8e-7,
    # 1.2e-7 over 2 s at 2, 1, 0.5 ms without the centrifugal terms), while it carries energy between the planes
    spec = Spec3D(P, PinnedSpring(K1=100.0), SpringHinge(K=100.0), Clamped(), n_horizontal=4, n_vertical=4)
    drift = []
    for dt in (1e-3, 5e-4):
        eng = Engine3D(spec, 1.2, 0.9, shared=False)
        eng.x[eng.n_h] = 1e-3  # the first vertical mode displaced
        e0 = jacobi_integral(eng, 1.0)
        u = np.zeros(N_INPUTS_3D)
        moved = 0.0
        for _ in range(int(round(2.0 / dt))):
            eng.advance(dt, u, omega1=1.0)
            moved = max(moved, float(np.abs(eng.x[:eng.n_h]).max()))
        drift.append(abs(jacobi_integral(eng, 1.0) - e0) / e0)
        assert moved > 1e-6  # the horizontal plane was set moving
    assert drift[0] < 1e-6
    assert 3.0 < drift[0] / drift[1] < 5.0


def I_shoulder(p, c):
    return (p.J2 + p.rho2 * p.L2**3 / 3 + p.Mc * p.L2**2 + p.Icv + p.J3
            + p.rho3 * (p.L2**2 * p.L3 + c * p.L2 * p.L3**2 + p.L3**3 / 3)
            + p.Mtip * (p.L2**2 + 2 * c * p.L2 * p.L3 + p.L3**2) + p.Itipv)


@pytest.mark.parametrize("theta3", [0.0, 0.8, -2.0])
def test_joint2_acceleration_gives_the_rigid_inertia_torque(theta3):
    # a clamped (prescribed) shoulder accelerated at alpha2: quasi-statically the arm exerts -I_shoulder alpha2
    # on the joint, in the sense of theta2 (I_shoulder of the locked arm about the shoulder, J2 excluded: the
    # clamp drives the hub)
    spec = Spec3D(P, Clamped(), Clamped(), Clamped(), n_horizontal=3, n_vertical=3)
    eng = Engine3D(spec, 1.0, theta3, shared=False)
    u = np.zeros(N_INPUTS_3D)
    u[VERTICAL_OFFSET_IN:] = vertical_inputs(theta2=1.0, alpha2=1.0)
    y = eng.static_outputs(u)
    expected = -(I_shoulder(P, math.cos(theta3)) - P.J2)
    assert abs(-y[VERTICAL_OFFSET_OUT + 6] - expected) < 1e-9 * abs(expected)


@pytest.mark.parametrize("theta2, theta3", [(math.pi / 2, 0.0), (0.7, 1.1), (2.2, -0.6)])
def test_gravity_joint_torques_are_the_weights_moments(theta2, theta3):
    p = P
    b3 = theta2 - theta3
    x_elbow = p.L2 * math.sin(theta2)
    moment2 = 9.81 * (p.rho2 * p.L2 * x_elbow / 2 + p.Mc * x_elbow + p.rho3 * p.L3 * (x_elbow + p.L3 * math.sin(b3) / 2)
                      + p.Mtip * (x_elbow + p.L3 * math.sin(b3)))
    moment3 = 9.81 * (p.rho3 * p.L3 * p.L3 * math.sin(b3) / 2 + p.Mtip * p.L3 * math.sin(b3))
    s = Arm3DStepper(Spec3D(p, Clamped(), n_horizontal=3, n_vertical=4), 0.3, theta2, theta3, g=9.81, shared=False)
    y = s.outputs()
    # the weights turn the arm towards larger theta2 (down) and link 3 towards smaller theta3 (down)
    assert abs(y["joint2_reaction_torque"] - moment2) < 1e-9 * abs(moment2)
    assert abs(y["joint3_reaction_torque"] + moment3) < 1e-9 * max(abs(moment3), 1e-12)
    # at rest in the sag: a step without motion keeps it
    y2 = s.step(1e-3, theta1=0.3, theta2=theta2, theta3=theta3)
    assert abs(y2["tip_z"] - y["tip_z"]) < 1e-12 * abs(y["tip_z"]) + 1e-15


def test_outputs_are_named_and_finite():
    s = Arm3DStepper(Spec3D(P, PinnedSpring(K1=100.0), SpringHinge(K=100.0), SpringHinge(K=100.0)), 0.0, 1.3, 0.5,
                     shared=False)
    y = None
    for k in range(50):
        y = s.step(1e-3, theta1=0.001 * k, theta2=1.3 + 0.001 * k, theta3=0.5 - 0.002 * k, tau2=0.5,
                   force=(0.1, 0.2, -0.3))
    assert tuple(y) == OUTPUTS_3D
    assert all(math.isfinite(v) for v in y.values())
    assert abs(y["tip_horizontal"]) > 0 and abs(y["tip_vertical"]) > 0
