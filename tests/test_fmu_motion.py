"""Joint motion through the FMU: theta1 slews from a plain table, the exactness of the sample scheme,
the omega1/alpha1 inputs, the servo following its reference, the free joint, statics, bad input."""

import math

import numpy as np
import pytest

from fmu.driver import RUNNERS, Slave, input_table
from modal import ArmParameters, Clamped, PinnedSpring, solve_modes
from modal.loads import cycloidal_slew, rigid_inertia, rigid_rotation_field
from modal.response import OUTPUT_NAMES, ModalModel, output_matrix, static_deflection

P = ArmParameters.preset("paper")
R = math.radians
TH2, TH3 = R(90), R(30)
OUT = list(OUTPUT_NAMES)  # the seven modal outputs
MOTION_OUT = OUT + ["theta1_joint", "omega1_joint"]
ALPHA = 2


def _joint(joint_id, K1=100.0):
    return Clamped() if joint_id == 0 else PinnedSpring(K1=K1)


def _exact_slew(model, t, *, amplitude, duration, sub=20):
    """The modal model's response to the exact cycloid: acceleration held over sub-steps of dt/sub
    at its mid-sub-step value (error O((dt/sub)^2)), outputs at t."""
    dt = float(t[1] - t[0]) / sub
    tf = np.arange((t.size - 1) * sub + 1) * dt
    u = np.zeros((tf.size, 5))
    u[:, ALPHA] = cycloidal_slew(tf + 0.5 * dt, amplitude=amplitude, duration=duration)[2]
    y, _ = model.simulate(tf, u)
    # the outputs' feedthrough at t uses the acceleration at t
    y = y - np.outer(u[:, ALPHA], model.D[:, ALPHA]) + np.outer(
        cycloidal_slew(tf, amplitude=amplitude, duration=duration)[2], model.D[:, ALPHA])
    return y[::sub]


@pytest.mark.parametrize("joint_id", [0, 1])
def test_plain_theta1_table_slew_matches_the_exact_response(fmu_file, joint_id):
    """A 0.05 rad cycloidal slew in 0.4 s given as a plain theta1 table (1 ms samples, no derivatives,
    no extra inputs) through simulate_fmu: every output within 1 % of its peak of the exact response."""
    dt, n, A, T = 1e-3, 2000, 0.05, 0.4
    t = np.arange(n + 1) * dt
    table = input_table(t, theta1=cycloidal_slew(t, amplitude=A, duration=T)[0])
    sv = {"joint": joint_id, "damping_ratio": 0.01, "n_modes": 10}
    _, Y = RUNNERS["simulate_fmu"](fmu_file, start_values=sv, dt=dt, n_steps=n, outputs=MOTION_OUT, table=table)
    model = ModalModel(solve_modes(P, theta2=TH2, theta3=TH3, joint=_joint(joint_id), n_modes=10), damping_ratio=0.01)
    exact = _exact_slew(model, t, amplitude=A, duration=T)
    for k, name in enumerate(OUT):
        peak = np.abs(exact[:, k]).max()
        if peak == 0.0:  # theta1_elastic of the clamp
            assert np.abs(Y[:, k]).max() == 0.0
            continue
        err = np.abs(Y[:, k] - exact[:, k]).max() / peak
        assert err < 0.01, (name, err)
    # the slew moves the tip by millimetres: nothing is silently zero
    assert np.abs(Y[:, OUT.index("tip_deflection_elastic")]).max() > 1e-3
    assert np.abs(Y[:, OUT.index("joint1_reaction_torque")]).max() > 0.05
    th = cycloidal_slew(t, amplitude=A, duration=T)[0]
    np.testing.assert_allclose(Y[:, -2] - Y[:, OUT.index("theta1_elastic")], th, atol=1e-5)  # extrapolated over the step


@pytest.mark.parametrize("static_correction", [False, True])
def test_samples_give_the_exact_response_to_the_piecewise_linear_theta1(fmu_file, static_correction):
    """theta1 linear between samples: each change of slope is a rate jump, applied exactly one step
    late. Away from the two communication points after each jump, the outputs equal the modal
    model's exact impulse response to round-off."""
    dt, n, zeta, rate = 1e-3, 800, 0.02, 0.1
    table = input_table([0.0, 0.1, 0.3, 1.0], theta1=[0.0, 0.0, 0.2 * rate, 0.2 * rate])
    sv = {"joint": 1, "damping_ratio": zeta, "n_modes": 6, "static_correction": static_correction}
    t, Y = RUNNERS["fmpy_loop"](fmu_file, start_values=sv, dt=dt, n_steps=n, outputs=OUT, table=table)
    m = solve_modes(P, theta2=TH2, theta3=TH3, joint=PinnedSpring(K1=100.0), n_modes=6)
    model = ModalModel(m, damping_ratio=zeta, static_correction=static_correction)
    b = model.B[:, ALPHA]
    wd = m.omega * math.sqrt(1 - zeta**2)
    q = np.zeros((t.size, m.n_modes))
    for tb, jump in ((0.1, rate), (0.3, -rate)):
        tau = np.clip(t - tb, 0.0, None)[:, None]
        q += jump * b * np.exp(-zeta * m.omega * tau) * np.sin(wd * tau) / wd
    exact = q @ model.C.T
    late = {100 + 1, 100 + 2, 300 + 1, 300 + 2}
    keep = np.array([k not in late for k in range(t.size)])
    scale = np.abs(exact).max(axis=0)
    err = np.abs(Y[keep] - exact[keep]).max(axis=0) / np.where(scale > 0, scale, 1.0)
    assert err.max() < 1e-10, dict(zip(OUT, err))
    assert np.abs(exact).max(axis=0)[0] > 1e-4  # the response is not trivially zero


def test_omega1_alpha1_inputs_are_the_modal_models_zoh_response(fmu_file):
    """joint1_motion = 1: alpha1 held over each step. With omega1 consistent with it (its running
    integral) the outputs are exactly the modal model's ZOH response; with the cycloid's own omega1
    and alpha1 sampled at the communication points (rate mismatches applied as jumps) they are
    within 0.2 % of the exact response."""
    dt, n, A, T = 1e-3, 700, 0.05, 0.4
    t = np.arange(n + 1) * dt
    th, w, a = cycloidal_slew(t, amplitude=A, duration=T)
    a_mid = cycloidal_slew(t + 0.5 * dt, amplitude=A, duration=T)[2]
    w_int = np.concatenate([[0.0], np.cumsum(a_mid[:-1] * dt)])
    sv = {"joint": 0, "joint1_motion": 1, "damping_ratio": 0.01, "n_modes": 5}
    _, Y = RUNNERS["fmpy_loop"](fmu_file, start_values=sv, dt=dt, n_steps=n, outputs=MOTION_OUT,
                                table=input_table(t, theta1=th, omega1=w_int, alpha1=a_mid))
    model = ModalModel(solve_modes(P, theta2=TH2, theta3=TH3, joint=Clamped(), n_modes=5), damping_ratio=0.01)
    u = np.zeros((t.size, 5))
    u[:, ALPHA] = a_mid
    _, q = model.simulate(t, u)
    expected = q[1:] @ model.C.T + u[:-1] @ model.D.T
    scale = np.abs(expected).max(axis=0)
    err = np.abs(Y[1:, :7] - expected).max(axis=0) / np.where(scale > 0, scale, 1.0)
    assert err.max() < 1e-10, dict(zip(OUT, err))
    np.testing.assert_allclose(Y[1:, 8], w_int[1:], rtol=0, atol=1e-15)  # the joint rate (clamped)
    # the cycloid's own samples
    _, Y2 = RUNNERS["fmpy_loop"](fmu_file, start_values=sv, dt=dt, n_steps=n, outputs=MOTION_OUT,
                                 table=input_table(t, theta1=th, omega1=w, alpha1=a))
    exact = _exact_slew(model, t, amplitude=A, duration=T)
    err2 = np.abs(Y2[:, :7] - exact).max(axis=0) / np.where(scale > 0, scale, 1.0)
    assert err2.max() < 2e-3, dict(zip(OUT, err2))


def test_constant_alpha1_settles_on_the_exact_statics(fmu_file):
    """A held alpha1 (rates mode, 50 % damping) settles on the exact static deflection; the clamp
    then holds the whole arm's rigid inertia: joint1_reaction_torque = -J alpha1."""
    a1 = 0.7
    with Slave(fmu_file, {"joint": 0, "joint1_motion": 1, "damping_ratio": 0.5, "alpha1": a1}) as s:
        for k in range(1500):
            s.set(omega1=a1 * 0.01 * k)  # consistent with alpha1 (the turntable speeds up)
            s.step(0.01)
        y = np.array(s.get(*OUT))
    exact = output_matrix(static_deflection(P, theta2=TH2, theta3=TH3, joint=Clamped(), alpha1=a1))[:, 0]
    np.testing.assert_allclose(y, exact, rtol=1e-9, atol=1e-12)
    J = rigid_inertia(P, theta2=TH2, theta3=TH3, joint=Clamped())
    assert y[OUT.index("joint1_reaction_torque")] == pytest.approx(-J * a1, rel=1e-9)


def test_servo_follows_its_reference_after_the_transient(fmu_file):
    dt, n, A, T = 2e-3, 3000, 0.05, 0.4
    t = np.arange(n + 1) * dt
    table = input_table(t, theta1=cycloidal_slew(t, amplitude=A, duration=T)[0])
    _, Y = RUNNERS["fmpy_loop"](fmu_file, start_values={"joint": 1, "damping_ratio": 0.2}, dt=dt, n_steps=n,
                                outputs=MOTION_OUT, table=table)
    lag = Y[:, OUT.index("theta1_elastic")]
    assert np.abs(lag).max() > 1e-3 * A  # the servo lags during the slew
    assert np.abs(lag).max() > 1e-2 * A
    assert abs(Y[-1, 7] - A) < 1e-4 * A and abs(Y[-1, 8]) < 1e-4 * 2 * A / T and abs(lag[-1]) < 1e-4 * A


def test_free_joint_turns_with_the_torque_impulse(fmu_file):
    """K1 = 0 under a 1 N m, 50 ms torque pulse: once modal damping (which spares the rigid mode) has
    taken out the vibration, the arm turns at impulse / J (J in closed form); the elastic tip
    deflection stays bounded while the tip relative to the fixed reference runs away."""
    dt, n = 2e-3, 3000
    table = input_table([0.0, 0.05, 0.05, 10.0], tau1=[1.0, 1.0, 0.0, 0.0])
    sv = {"joint": 1, "K1": 0.0, "root_twist": True, "static_correction": False, "n_modes": 8, "damping_ratio": 0.2}
    t, Y = RUNNERS["fmpy_loop"](fmu_file, start_values=sv, dt=dt, n_steps=n, outputs=MOTION_OUT, table=table)
    J = rigid_inertia(P, theta2=TH2, theta3=TH3, joint=PinnedSpring(K1=0.0, root_twist=True))
    assert Y[-1, 8] == pytest.approx(0.05 / J, rel=1e-6)
    assert Y[-1, 7] == pytest.approx(0.05 / J * (t[-1] - 0.025), rel=1e-4)
    r = rigid_rotation_field(P, theta2=TH2, theta3=TH3, joint=PinnedSpring(K1=0.0))
    assert Y[-1, OUT.index("tip_deflection")] == pytest.approx(r.tip * Y[-1, 7], rel=1e-6)
    runaway = abs(Y[-1, OUT.index("tip_deflection")])
    assert np.abs(Y[:, OUT.index("tip_deflection_elastic")]).max() < 0.05 * runaway
    assert abs(Y[-1, OUT.index("tip_deflection_elastic")]) < 1e-7


def test_samples_state_round_trip_mid_slew_is_bit_exact(fmu_file, unzipped):
    dt = 1e-3
    th = cycloidal_slew(np.arange(600) * dt, amplitude=0.05, duration=0.4)[0]
    with Slave(fmu_file, {"damping_ratio": 0.01}, unzipdir=unzipped) as s:
        for k in range(200):
            s.set(theta1=th[k], theta3=TH3 + 1e-3 * k * dt)
            s.step(dt)
        st = s.fmu.getFMUstate()
        t0 = s.time

        def run():
            out = []
            for k in range(200, 600):
                s.set(theta1=th[k], theta3=TH3 + 1e-3 * k * dt)
                s.step(dt)
                out.append(s.get(*MOTION_OUT))
            return np.array(out)

        a = run()
        s.fmu.setFMUstate(st)
        s.time = t0
        b = run()
    assert np.array_equal(a, b)


def test_bad_motion_parameter_and_inputs_get_a_clear_status(fmu_file):
    with Slave(fmu_file, {"joint1_motion": 2}) as s:
        assert any("joint1_motion = 2" in m and "0 (theta1 samples) or 1" in m for m in s.errors())
        with pytest.raises(Exception):
            s.step(1e-3)
    with Slave(fmu_file, {"joint1_motion": 1}) as s:
        s.step(1e-3)
        s.set(alpha1=float("nan"))
        assert any("alpha1 = nan" in m for m in s.errors())
        with pytest.raises(Exception):
            s.step(1e-3)
        s.set(alpha1=0.0)
        s.step(1e-3)


def test_leaving_the_linear_envelope_is_logged_not_failed(fmu_file):
    dt, n = 1e-3, 400
    t = np.arange(n + 1) * dt
    table = input_table(t, theta1=cycloidal_slew(t, amplitude=0.5, duration=0.2)[0])
    with Slave(fmu_file, {"joint": 0}) as s:
        for k in range(n):
            s.set(theta1=float(table["theta1"][k]))
            s.step(dt)
        warnings = [m for st, _, m in s.messages if st == 1]
    assert any("of the arm's length" in m and "linear model" in m for m in warnings), warnings


@pytest.mark.parametrize("which", ["theta2", "theta3"])
def test_coriolis_load_reaches_the_fmu(fmu_file, which):
    """Joint 1 turning at a constant 1 rad/s (rates mode) while theta2 or theta3 moves slowly at a
    constant rate: the heavily damped arm sits on the exact static deflection under the Coriolis
    load omega1 theta' at the current configuration (quasi-static to O(rate))."""
    from modal.loads import coriolis_loads

    dt, n, w1 = 2e-3, 2500, 1.0
    rate = R(10) / (n * dt)  # 10 deg over the run
    t = np.arange(n + 1) * dt
    th2 = R(60) - rate * t if which == "theta2" else np.full(t.size, TH2)  # where cos(theta2) varies slowly
    th3 = TH3 + rate * t if which == "theta3" else np.full(t.size, TH3)
    table = input_table(t, theta2=th2, theta3=th3, omega1=np.full(t.size, w1))
    sv = {"joint": 0, "joint1_motion": 1, "damping_ratio": 0.7, "n_modes": 6, "config_grid_step": R(0.5)}
    _, Y = RUNNERS["fmpy_loop"](fmu_file, start_values=sv, dt=dt, n_steps=n, outputs=OUT, table=table)
    k = n // 2 + 1  # output after step k-1: configuration of sample k-1, rate over the step
    c2, c3 = coriolis_loads(P, theta2=th2[k - 1], theta3=th3[k - 1])
    load = (c2.scaled(-w1 * rate) if which == "theta2" else c3.scaled(w1 * rate))
    exact = output_matrix(static_deflection(P, theta2=th2[k - 1], theta3=th3[k - 1], joint=Clamped(), load=load))[:, 0]
    tip = OUT.index("tip_deflection")
    assert abs(exact[tip]) > 1e-6
    assert Y[k, tip] == pytest.approx(exact[tip], rel=0.02)
    torque = OUT.index("joint1_reaction_torque")
    assert Y[k, torque] == pytest.approx(exact[torque], rel=0.02)
