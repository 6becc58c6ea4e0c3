"""The damped frequency response (modal.linear.frequency_response) against a direct sine sweep of the FlexArmHorizontal FMU.

The FMU (fmpy FMU2Slave, pinned-spring joint, 10 modes, 10 % modal damping, exact static correction)
is driven by tau1 = A sin(w t) or tip_force = A sin(w t) at frequencies below, near and between the
natural frequencies, run until the free response has died out (checked: two consecutive fit windows
agree to 2e-4), and the steady amplitude and phase of every output are fitted by least squares
(y = a sin w t + b cos w t + c, so H = (a + i b) / A). They must equal the frequency response within
1 % (|H_fmu - H| <= 0.01 |H|: amplitude and phase together).

The input is sampled at each step's midpoint and held over the step (the FMU's zero-order hold), so
the staircase's fundamental has the sinusoid's phase and the amplitude sinc(w dt / 2) (here within
2e-5 of 1); the output's feed-through D u then lags by dt / 2, which with 400 steps per period (or
0.5 ms) is a phase error of at most pi / 400 on the static-correction part alone. Both are far below
the 1 % tolerance and are not corrected for. Measured here: the seven modal outputs and tip_velocity agree
to 1e-5; tip_acceleration under tip_force to 5e-3 at 5 Hz, which is that half-step lag on its large
feed-through c_tip B (pi / 400 = 7.9e-3 times the feed-through's share of the response).
The accelerometer outputs of the FMU (tip_velocity = c_tip q', tip_acceleration = c_tip q'', without
the static correction's input derivatives) are compared with the state-space model's transfer function
C (i w - A)^-1 B + D evaluated directly, which has the same definition.
"""

import math

import numpy as np
import pytest

from modal import ArmParameters, PinnedSpring, solve_modes
from modal.linear import frequency_response, state_space
from modal.response import OUTPUT_NAMES, ModalModel

ZETA = 0.10
N_MODES = 10
THETA2, THETA3, K1 = math.pi / 2, math.pi / 6, 100.0
SETTLE = 12.0  # s: the slowest free mode (f1 = 1.25 Hz) decays by exp(-zeta w1 SETTLE) = 8e-5
WINDOW = 2.0   # s per fit window (whole periods)
TOL = 0.01


@pytest.fixture(scope="module")
def model():
    m = solve_modes(ArmParameters.preset("paper"), theta2=THETA2, theta3=THETA3, joint=PinnedSpring(K1=K1),
                    n_modes=N_MODES)
    return ModalModel(m, damping_ratio=ZETA)


def _fit(t, y, w):
    X = np.column_stack([np.sin(w * t), np.cos(w * t), np.ones_like(t)])
    coef, *_ = np.linalg.lstsq(X, y, rcond=None)
    return coef[0] + 1j * coef[1]


def _sweep(fmu_file, unzipped, input_name: str, amplitude: float, f_hz: float, outputs):
    """Steady complex amplitudes per unit input of ``outputs`` (two consecutive windows)."""
    from fmu.driver import Slave

    w = 2 * math.pi * f_hz
    period = 1.0 / f_hz
    steps_per_period = max(400, math.ceil(period / 5e-4))
    dt = period / steps_per_period
    n_win = max(1, round(WINDOW / period)) * steps_per_period
    n_total = math.ceil(SETTLE / dt) + 2 * n_win
    start = {"joint": 1, "K1": K1, "n_modes": N_MODES, "damping_ratio": ZETA, "theta2": THETA2, "theta3": THETA3,
             "static_correction": True}
    Y = np.empty((2 * n_win, len(outputs)))
    with Slave(fmu_file, start_values=start, unzipdir=unzipped) as s:
        assert not s.errors() and all(st == 0 for _, st in s.init_statuses)
        f = s.fmu
        vin = [s.vr(input_name)]
        vout = [s.vr(n) for n in outputs]
        t = 0.0
        for k in range(n_total):
            f.setReal(vin, [amplitude * math.sin(w * (k + 0.5) * dt)])  # the step's midpoint, held over it
            f.doStep(currentCommunicationPoint=k * dt, communicationStepSize=dt)
            j = k - (n_total - 2 * n_win)
            if j >= 0:
                Y[j] = f.getReal(vout)
        assert not s.errors()
    t = (np.arange(n_total - 2 * n_win, n_total) + 1) * dt
    H1 = np.array([_fit(t[:n_win], Y[:n_win, i], w) for i in range(len(outputs))]) / amplitude
    H2 = np.array([_fit(t[n_win:], Y[n_win:, i], w) for i in range(len(outputs))]) / amplitude
    return H1, H2


CASES = [  # input, frequency [Hz] (f1 = 1.251, f2 = 3.804, f3 = 10.90 Hz), amplitude
    ("tau1", 0.5, 1.0),     # below f1
    ("tau1", 1.2, 1.0),     # near f1 (4 % below: within the half-power band, zeta = 0.1)
    ("tau1", 2.4, 1.0),     # between f1 and f2
    ("tau1", 3.7, 1.0),     # near f2 (2.7 % below)
    ("tau1", 7.0, 1.0),     # between f2 and f3
    ("tip_force", 1.25, 1.0),  # at f1
    ("tip_force", 5.0, 1.0),
]


@pytest.mark.parametrize("input_name, f_hz, amplitude", CASES)
def test_fmu_sine_sweep_matches_the_damped_frequency_response(model, fmu_file, unzipped, input_name, f_hz, amplitude):
    assert model.modes.frequencies_hz[0] == pytest.approx(1.251, abs=1e-3)  # the frequencies CASES are placed on
    outs = list(OUTPUT_NAMES) + ["tip_velocity", "tip_acceleration"]
    H1, H2 = _sweep(fmu_file, unzipped, input_name, amplitude, f_hz, outs)
    # steady state reached: the last two windows agree
    scale = np.maximum(np.abs(H2), 1e-300)
    assert np.all(np.abs(H2 - H1) <= 2e-4 * scale), (np.abs(H2 - H1) / scale).max()
    ref = frequency_response(model, [f_hz])
    ss = state_space(model)
    w = 2 * math.pi * f_hz
    j = ss.input_names.index(input_name)
    G = ss.C @ np.linalg.solve(1j * w * np.eye(ss.A.shape[0]) - ss.A, ss.B[:, j]) + ss.D[:, j]
    errors = {}
    for i, name in enumerate(outs):
        if name in OUTPUT_NAMES:
            expected = ref.response(name, input_name)[0]
        else:
            expected = G[ss.output_names.index(name)]
        if name == "shear_strain_link2" and abs(expected) == 0.0:
            continue
        errors[name] = abs(H2[i] - expected) / abs(expected)
    assert len(errors) >= 8
    worst = max(errors, key=errors.get)
    assert errors[worst] <= TOL, {k: f"{v:.2e}" for k, v in errors.items()}


def test_resonance_is_sharp_enough_to_test_the_damping(model):
    """The near-resonance case checks the damping: 10 % more or less damping changes the response there by > 1 %."""
    f = 1.2
    base = frequency_response(model, [f]).response("tip_deflection", "tau1")[0]
    for z in (0.9 * ZETA, 1.1 * ZETA):
        other = frequency_response(ModalModel(model.modes, damping_ratio=z), [f]).response("tip_deflection", "tau1")[0]
        assert abs(other - base) > 3 * TOL * abs(base)
