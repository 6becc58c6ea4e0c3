"""modal.linear: the state-space model, its exports and the damped frequency response."""

import math

import numpy as np
import pytest
from scipy import signal

from modal import ArmParameters, Clamped, PinnedSpring, solve_modes
from modal.linear import (STATE_SPACE_OUTPUT_NAMES, FrequencyResponse, StateSpace, frequency_response,
                          load_state_space, state_space)
from modal.response import (INPUT_NAMES, OUTPUT_NAMES, ModalModel, harmonic_response, input_loads, output_matrix,
                            static_deflection)

P = ArmParameters.preset()
CONFIGS = [dict(theta2=math.pi / 2, theta3=0.6, joint=Clamped()),
           dict(theta2=math.pi / 2, theta3=0.6, joint=PinnedSpring(K1=100.0)),
           dict(theta2=1.0, theta3=-1.2, joint=PinnedSpring(K1=60.0, root_twist=True))]
TIP, VEL, ACC = (STATE_SPACE_OUTPUT_NAMES.index(n) for n in ("tip_deflection", "tip_velocity", "tip_acceleration"))


@pytest.fixture(scope="module", params=range(len(CONFIGS)), ids=["clamped", "pinned", "root-twist"])
def case(request):
    cfg = CONFIGS[request.param]
    m = solve_modes(P, **cfg, n_modes=6)
    return cfg, m


def test_step_response_equals_modal_simulation(case):
    """scipy's zero-order-hold simulation of (A, B, C, D) against ModalModel.simulate: every output,
    steps of every input together, 1e-9 of each output's peak."""
    _, m = case
    model = ModalModel(m, damping_ratio=0.02)
    ss = state_space(model)
    t = np.arange(0.0, 1.5, 1e-3)
    u = np.zeros((t.size, len(INPUT_NAMES)))
    u[t >= 0.1] = [0.7, -1.3, 2.0, 0.5, -0.8]
    u[t >= 0.6, 1] = 0.4
    y_ref, _ = model.simulate(t, u)
    _, y, _ = signal.lsim(ss.to_scipy(), u, t, interp=False)
    for k, name in enumerate(OUTPUT_NAMES):
        peak = np.abs(y_ref[:, k]).max()
        if peak == 0.0:  # theta1_elastic of the clamped joint
            assert np.abs(y[:, k]).max() == 0.0
            continue
        assert np.abs(y[:, k] - y_ref[:, k]).max() <= 1e-9 * peak, name
    # tip velocity and acceleration are the time derivatives of the tip deflection between input
    # changes (the feed-through D u is constant there): central differences, away from the jumps
    dt = t[1] - t[0]
    inner = (np.abs(t - 0.1) > 0.005) & (np.abs(t - 0.6) > 0.005) & (t > 0.005) & (t < t[-1] - 0.005)
    for out, of in ((VEL, TIP), (ACC, VEL)):
        deriv = np.gradient(y[:, of], dt)
        assert np.abs(deriv - y[:, out])[inner].max() < 2e-3 * np.abs(y[:, out]).max()


def test_dc_gain_is_the_exact_static_solution(case):
    cfg, m = case
    ss = state_space(ModalModel(m, damping_ratio=0.05))
    G = ss.dcgain()
    # closed form: the servo joint under tau1 turns the arm rigidly (docs/model.md section 5)
    if isinstance(cfg["joint"], PinnedSpring) and not cfg["joint"].root_twist:
        rigid = math.sin(cfg["theta2"]) * (P.L2 + P.L3 * math.cos(cfg["theta3"])) / cfg["joint"].K1
        assert G[TIP, 0] == pytest.approx(rigid, rel=1e-11)
        assert abs(G[OUTPUT_NAMES.index("strain_link2"), 0]) < 1e-12 * rigid
    # every output row against the exact static boundary-value solve of each input's load
    loads = input_loads(P, **cfg)
    for k, load in enumerate(loads):
        exact = output_matrix(static_deflection(P, **cfg, load=load))[:, 0]
        scale = np.abs(exact).max()
        np.testing.assert_allclose(G[:len(OUTPUT_NAMES), k], exact, rtol=1e-9, atol=1e-12 * scale)
    # at rest nothing moves: the velocity and the acceleration have zero DC gain
    tip_scale = np.abs(G[TIP]).max()
    assert np.abs(G[VEL]).max() == 0.0
    assert np.abs(G[ACC]).max() < 1e-9 * tip_scale * m.omega[-1] ** 2
    # the truncated modal sum alone misses part of it (the feed-through matters)
    raw = -ss.C @ np.linalg.solve(ss.A, ss.B)
    rows = slice(0, len(OUTPUT_NAMES))
    scale = np.maximum(np.abs(G[rows]).max(axis=1), 1e-300)
    assert (np.abs(raw[rows] - G[rows]).max(axis=1) / scale).max() > 1e-4


def test_python_control_dcgain_and_names(case):
    control = pytest.importorskip("control")
    cfg, m = case
    ss = state_space(ModalModel(m, damping_ratio=0.03))
    sys = ss.to_control()
    assert isinstance(sys, control.StateSpace)
    assert list(sys.input_labels) == list(INPUT_NAMES)
    assert list(sys.output_labels) == list(STATE_SPACE_OUTPUT_NAMES)
    assert list(sys.state_labels)[:2] == ["q1", "q2"]
    exact = static_deflection(P, **cfg, tip_force=1.0).tip_deflection[0]
    np.testing.assert_allclose(np.asarray(control.dcgain(sys))[TIP, 1], exact, rtol=1e-10)
    np.testing.assert_allclose(np.asarray(control.dcgain(sys)), ss.dcgain(), rtol=1e-9,
                               atol=1e-12 * np.abs(ss.dcgain()).max())


@pytest.mark.parametrize("cfg", CONFIGS[:2], ids=["clamped", "pinned"])
def test_undamped_response_equals_exact_harmonic_solution(cfg):
    """Zero damping, 20 modes, static correction: every output of every input within 1e-6 of the
    exact harmonic solution (each output relative to its own size) between the resonances; the
    velocity and acceleration are i w and -w^2 times the exact tip amplitude."""
    m = solve_modes(P, **cfg, n_modes=20)
    model = ModalModel(m)
    f = m.frequencies_hz
    fs = np.array([0.37 * f[0], 0.5 * (f[0] + f[1]), 0.5 * (f[1] + f[2]), 0.6 * f[2] + 0.4 * f[3]])
    r = frequency_response(model, fs)
    loads = input_loads(P, **cfg)
    worst = 0.0
    for i, fi in enumerate(fs):
        w = 2 * math.pi * fi
        for k, load in enumerate(loads):
            if isinstance(cfg["joint"], Clamped) and k == 0:
                assert np.abs(r.H[i, :, 0]).max() == 0.0  # the clamp absorbs tau1
                continue
            ex = output_matrix(harmonic_response(P, **cfg, omega=w, load=load))[:, 0]
            ex = np.concatenate([ex, [1j * w * ex[0], -w**2 * ex[0]]])
            for o in range(len(STATE_SPACE_OUTPUT_NAMES)):
                if ex[o] == 0.0:
                    assert r.H[i, o, k] == 0.0
                    continue
                worst = max(worst, abs(r.H[i, o, k] - ex[o]) / abs(ex[o]))
    assert worst < 1e-6
    # without the static correction the same response is far off
    raw = frequency_response(ModalModel(m, static_correction=False), fs)
    scale = np.maximum(np.abs(r.H).max(axis=(0, 2)), 1e-300)
    assert (np.abs(raw.H - r.H).max(axis=(0, 2)) / scale).max() > 5e-6 > 5 * worst


def test_damped_response_is_the_state_space_response(case):
    """frequency_response against C (iwI - A)^-1 B + D solved directly on the state space: equal for the
    model's outputs; for velocity and acceleration they differ by exactly the static correction's
    i w D and -w^2 D, which a proper state-space model cannot carry."""
    _, m = case
    model = ModalModel(m, damping_ratio=0.04)
    ss = state_space(model)
    f = np.array([0.0, 0.3, 1.7, 4.0, 11.0, 40.0])
    r = frequency_response(model, f)
    w = 2 * math.pi * f
    H = np.empty_like(r.H)
    for k in range(len(INPUT_NAMES)):
        A, B, C, D = ss.A, ss.B[:, k:k + 1], ss.C, ss.D[:, k:k + 1]
        for i, wi in enumerate(w):
            H[i, :, k] = (C @ np.linalg.solve(1j * wi * np.eye(A.shape[0]) - A, B) + D)[:, 0]
    scale = np.abs(r.H).max(axis=0, keepdims=True)
    scale[scale == 0.0] = 1.0
    diff = np.abs(H - r.H) / scale
    assert diff[:, :len(OUTPUT_NAMES)].max() < 1e-10
    dtip = model.D[0]
    np.testing.assert_allclose(r.H[:, VEL] - H[:, VEL], (1j * w)[:, None] * dtip, rtol=1e-8, atol=1e-12 * scale[0, VEL].max())
    np.testing.assert_allclose(r.H[:, ACC] - H[:, ACC], (-(w**2))[:, None] * dtip, rtol=1e-8,
                               atol=1e-12 * scale[0, ACC].max())
    # the resonance peak is near each natural frequency, at the damped height 1 / (2 zeta)
    near = frequency_response(model, m.frequencies_hz[:1] * np.array([0.98, 1.0, 1.02]))
    mag = np.abs(near.response("tip_deflection", "tip_force"))
    assert mag[1] > mag[0] and mag[1] > mag[2]


def test_exports_round_trip(tmp_path, case):
    _, m = case
    ss = state_space(ModalModel(m, damping_ratio=0.01))
    for suffix in (".npz", ".mat"):
        back = load_state_space(ss.save_npz(tmp_path / "a.npz") if suffix == ".npz" else ss.save_mat(tmp_path / "a.mat"))
        for k in "ABCD":
            assert np.array_equal(getattr(back, k), getattr(ss, k)), (suffix, k)
        assert back.state_names == ss.state_names and back.output_names == ss.output_names
        assert back.input_names == INPUT_NAMES
        assert back.damping_ratio == 0.01
        assert back.configuration["theta3"] == ss.configuration["theta3"]
        assert back.configuration["joint"] == ss.configuration["joint"]
    from scipy import io

    raw = io.loadmat(str(tmp_path / "a.mat"))
    assert raw["A"].shape == ss.A.shape and raw["output_units"].size == len(STATE_SPACE_OUTPUT_NAMES)


def test_free_joint_has_no_dc_gain_but_a_frequency_response():
    m = solve_modes(P, theta2=math.pi / 2, theta3=0.3, joint=PinnedSpring(K1=0.0), n_modes=4)
    model = ModalModel(m, damping_ratio=0.02)
    ss = state_space(model)
    with pytest.raises(ValueError, match="K1 = 0.0"):
        ss.dcgain()
    with pytest.raises(ValueError, match="f_hz = 0.0 Hz"):
        frequency_response(model, [0.0, 1.0])
    r = frequency_response(model, [1.0, 2.0])
    assert np.all(np.isfinite(r.H))


def test_bad_input():
    m = solve_modes(P, theta2=math.pi / 2, theta3=0.3, joint=Clamped(), n_modes=2)
    model = ModalModel(m)
    with pytest.raises(TypeError, match="model must be a modal.response.ModalModel"):
        state_space(m)
    with pytest.raises(TypeError, match="model must be"):
        frequency_response("x", 1.0)
    with pytest.raises(ValueError, match=r"f_hz = -1.0 Hz is out of range"):
        frequency_response(model, [1.0, -1.0])
    with pytest.raises(ValueError, match="f_hz = nan Hz"):
        frequency_response(model, float("nan"))
    with pytest.raises(ValueError, match="natural frequency of mode 1"):
        frequency_response(model, m.frequencies_hz[0])
    with pytest.raises(ValueError, match="f_hz has shape"):
        frequency_response(model, np.ones((2, 2)))
    r = frequency_response(model, [1.0])
    assert isinstance(r, FrequencyResponse) and isinstance(state_space(model), StateSpace)
    with pytest.raises(ValueError, match="output = 'tip' is not allowed"):
        r.response("tip", "tau1")
    with pytest.raises(ValueError, match="input = 'F' is not allowed"):
        r.response("tip_deflection", "F")
    with pytest.raises(ValueError, match="suffix must be .npz or .mat"):
        load_state_space("model.txt")
