"""tip_velocity, tip_acceleration and f1..f30 in both FMUs (pythonfmu and native), against independent expectations:
finite differences of tip_deflection over a fine step, modal.linear's state space stepped with scipy's exact
zero-order-hold discretization, and modal.solve_modes's frequencies."""

import math

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2Error
from scipy.signal import cont2discrete

from fmu import variables as _vars
from fmu.native.testing import native_fmu
from fmu.driver import Slave, built_fmu
from modal import ArmParameters, Clamped, PinnedSpring, solve_modes
from modal.linear import state_space
from modal.response import ModalModel

P = ArmParameters.preset("paper")
R = math.radians
FREQS = [f"f{k}" for k in range(1, _vars.MAX_MODES + 1)]


@pytest.fixture(scope="module", params=["pythonfmu", "native"])
def fmu(request):
    return built_fmu() if request.param == "pythonfmu" else native_fmu()


@pytest.mark.parametrize("joint", [0, 1])
def test_velocity_and_acceleration_are_the_finite_differences_of_tip_deflection(fmu, joint):
    """Held inputs, fixed configuration, a fine step: tip_velocity is d(tip_deflection)/dt and tip_acceleration
    d(tip_velocity)/dt = d2(tip_deflection)/dt2 (central differences, O((w dt)^2))."""
    dt, n = 1e-5, 3000
    sv = {"joint": joint, "theta2": R(90), "theta3": R(30), "damping_ratio": 0.01, "tau1": 1.0, "tip_force": 0.5}
    with Slave(fmu, sv) as s:
        Y = [s.get("tip_deflection", "tip_velocity", "tip_acceleration")]
        for _ in range(n):
            s.step(dt)
            Y.append(s.get("tip_deflection", "tip_velocity", "tip_acceleration"))
        assert s.errors() == []
    d, v, a = np.array(Y).T
    fd_v = (d[2:] - d[:-2]) / (2 * dt)
    fd_a = (v[2:] - v[:-2]) / (2 * dt)
    fd2 = (d[2:] - 2 * d[1:-1] + d[:-2]) / dt**2
    assert np.ptp(v) > 0.01 and np.ptp(a) > 0.1  # the arm vibrates: the comparison means something
    assert np.abs(v[1:-1] - fd_v).max() < 1e-6 * np.ptp(v)  # measured <= 1.5e-8
    assert np.abs(a[1:-1] - fd_a).max() < 1e-6 * np.ptp(a)  # measured <= 9e-8
    assert np.abs(a[1:-1] - fd2).max() < 1e-6 * np.ptp(a)
    assert v[0] == 0.0  # at rest at t = 0; the held inputs accelerate the modes at once
    assert abs(a[0]) > 0.01 * np.ptp(a)


def _zoh_state_space(model, dt, U):
    """modal.linear's (A, B, C, D) stepped exactly for inputs held over each step: y_k+1 = C x_k+1 + D u_k."""
    ss = state_space(model)
    Ad, Bd, *_ = cont2discrete((ss.A, ss.B, ss.C, ss.D), dt, method="zoh")
    x = np.zeros(ss.A.shape[0])
    Y = [np.zeros(len(ss.output_names))]  # at rest, the inputs 0 at t = 0
    for u in U:
        x = Ad @ x + Bd @ u
        Y.append(ss.C @ x + ss.D @ u)
    return ss.output_names, np.array(Y)


@pytest.mark.parametrize("joint, th2, th3", [(1, 90, 30), (0, 60, -45)])
def test_outputs_are_modal_linear_state_space_stepped_with_scipy(fmu, joint, th2, th3):
    """Random held tau1, tip_force and joint-1 acceleration (joint1_motion = 1, omega1 consistent with alpha1): the
    FMU's tip_deflection, tip_velocity and tip_acceleration are those of modal.linear.state_space(model) (the
    velocity and acceleration rows without a static-correction term) discretized by scipy, to 1e-12 of the range."""
    zeta, dt, n = 0.02, 1e-3, 400
    rng = np.random.default_rng(13 + joint)
    hold = np.repeat(rng.normal(size=(n // 20, 3)), 20, axis=0)  # each input held over 20 steps
    U = np.zeros((n, 5))
    U[:, 0] = hold[:, 0] if joint == 1 else 0.0  # tau1 acts with the pinned-spring joint
    U[:, 1] = 0.5 * hold[:, 1]
    U[:, 2] = 20.0 * hold[:, 2]
    jt = PinnedSpring(K1=100.0) if joint == 1 else Clamped()
    model = ModalModel(solve_modes(P, theta2=R(th2), theta3=R(th3), joint=jt, n_modes=4), damping_ratio=zeta)
    names, Yss = _zoh_state_space(model, dt, U)
    want = Yss[:, [names.index(k) for k in ("tip_deflection", "tip_velocity", "tip_acceleration")]]
    sv = {"joint": joint, "K1": 100.0, "theta2": R(th2), "theta3": R(th3), "damping_ratio": zeta, "joint1_motion": 1}
    with Slave(fmu, sv) as s:
        got = [s.get("tip_deflection", "tip_velocity", "tip_acceleration")]
        omega, theta = 0.0, 0.0
        for k in range(n):
            s.set(theta1=theta, omega1=omega, tau1=U[k, 0], tip_force=U[k, 1], alpha1=U[k, 2])
            s.step(dt)
            theta += omega * dt + 0.5 * U[k, 2] * dt * dt
            omega += U[k, 2] * dt
            got.append(s.get("tip_deflection", "tip_velocity", "tip_acceleration"))
        assert s.errors() == []
    got = np.array(got)
    scale = np.ptp(want, axis=0)
    assert np.all(scale > [1e-4, 1e-2, 1.0])
    err = np.abs(got - want).max(axis=0) / scale
    assert np.all(err < 1e-12), err  # measured <= 4e-14
    # the acceleration's feed-through c B u is there: each jump of the held inputs (every 20 steps) shows at once
    jumps = np.abs(np.diff(got[:, 2]))[20::20]
    assert np.median(jumps) > 5 * np.median(np.abs(np.diff(got[:, 2])))


@pytest.mark.parametrize("joint, n_modes, th2, th3", [(0, 7, 60, -45), (1, 30, 90, 30), (1, 3, 120, 150)])
def test_frequencies_are_every_kept_modes_and_zero_beyond(fmu, joint, n_modes, th2, th3):
    """f1..f_n_modes are solve_modes's frequencies (1e-12), f_k for k > n_modes is exactly 0; after a move onto a
    grid node the frequencies are that node's exact ones."""
    jt = PinnedSpring(K1=100.0) if joint == 1 else Clamped()
    step = math.radians(1.0)
    sv = {"joint": joint, "n_modes": n_modes, "theta2": R(th2), "theta3": R(th3), "config_grid_step": step}
    with Slave(fmu, sv) as s:
        f0 = np.array(s.get(*FREQS))  # the initial outputs
        s.step(1e-3)
        f_start = np.array(s.get(*FREQS))
        t3_node = R(th3) - 2 * step  # grid node column -2 (ModeGrid.coord3)
        for k in range(1, 11):
            s.set(theta3=R(th3) + k / 10 * (t3_node - R(th3)) if k < 10 else t3_node)
            s.step(1e-3)
        f_node = np.array(s.get(*FREQS))
        assert s.errors() == []
    for f, t3 in ((f0, R(th3)), (f_start, R(th3)), (f_node, t3_node)):
        exact = solve_modes(P, theta2=R(th2), theta3=t3, joint=jt, n_modes=n_modes).frequencies_hz
        np.testing.assert_allclose(f[:n_modes], exact, rtol=1e-12)
        assert np.all(f[n_modes:] == 0.0)
        assert np.all(np.diff(f[:n_modes]) > 0)
    assert np.abs(f_node[:n_modes] / f_start[:n_modes] - 1).max() > 1e-4  # the move changed them


def test_the_new_outputs_are_declared_with_units_and_the_zero_beyond_n_modes_rule():
    table = {v.name: v for v in _vars.variable_table()}
    assert table["tip_velocity"].unit == "m/s" and table["tip_acceleration"].unit == "m/s2"
    assert all(table[f].causality == "output" and table[f].unit == "Hz" for f in FREQS)
    assert table["n_modes"].max == _vars.MAX_MODES == len(FREQS)
    assert "0 when n_modes < 30" in table["f30"].description
    assert _vars.unit_definitions()["m/s2"] == {"m": 1, "s": -2}


def test_setting_an_output_is_refused_with_a_message(fmu):
    with Slave(fmu, {}) as s:
        try:
            s.set(tip_acceleration=1.0)
            raise AssertionError("setting an output must return fmi2Error")
        except FMICallException as exc:  # both FMUs (the pythonfmu one through fmu.guard)
            assert exc.status == fmi2Error
        assert any("tip_acceleration" in m for m in s.errors()), s.messages
        assert s.get("tip_acceleration") != 1.0
