"""The FMU's numerical core without FMI: exact steps, the configuration grid, the state transfer."""

import dataclasses
import math

import numpy as np
import pytest

from fmu.engine import ModalEngine, ModelSpec, step_coefficients
from modal import ArmParameters, Clamped, PinnedSpring, solve_modes
from modal.response import ModalModel, step_matrices, transfer_state

P = ArmParameters.preset("paper")
PINNED = PinnedSpring(K1=100.0)
R = math.radians


def _exact_mode(w, z, dt, q0, v0, Q):
    """Closed-form solution of q'' + 2 z w q' + w^2 q = Q (constant) after dt."""
    if w == 0.0:
        return q0 + v0 * dt + 0.5 * Q * dt**2, v0 + Q * dt
    qs = Q / w**2
    a = q0 - qs
    if z < 1.0:
        wd = w * math.sqrt(1 - z * z)
        b = (v0 + z * w * a) / wd
        e = math.exp(-z * w * dt)
        q = qs + e * (a * math.cos(wd * dt) + b * math.sin(wd * dt))
        v = e * ((-z * w) * (a * math.cos(wd * dt) + b * math.sin(wd * dt))
                 + wd * (-a * math.sin(wd * dt) + b * math.cos(wd * dt)))
        return q, v
    r1 = -z * w + w * math.sqrt(z * z - 1)
    r2 = -z * w - w * math.sqrt(z * z - 1)
    c2 = (v0 - r1 * a) / (r2 - r1)
    c1 = a - c2
    return qs + c1 * math.exp(r1 * dt) + c2 * math.exp(r2 * dt), r1 * c1 * math.exp(r1 * dt) + r2 * c2 * math.exp(r2 * dt)


@pytest.mark.parametrize("zeta", [0.0, 0.03, 0.9, 2.0])
@pytest.mark.parametrize("dt", [1e-4, 1e-3, 0.37])
def test_step_coefficients_are_the_closed_form_solution(zeta, dt):
    w = np.array([0.0, 0.8, 7.9, 150.0, 2100.0])
    p00, p01, p10, p11, g0, g1 = step_coefficients(w, zeta, dt)
    q0, v0, Q = 0.7, -1.3, 2.2
    for k, wk in enumerate(w):
        q, v = _exact_mode(float(wk), zeta, dt, q0, v0, Q)
        # error allowed: round-off of the terms of the exact solution
        scale_q = abs(q0) + abs(v0) * min(dt, 1 / wk if wk else dt) + abs(Q) * min(dt**2, 1 / wk**2 if wk else dt**2)
        scale_v = abs(v0) + wk * abs(q0) + abs(Q) * min(dt, 1 / wk if wk else dt)
        assert abs(p00[k] * q0 + p01[k] * v0 + g0[k] * Q - q) < 1e-12 * scale_q
        assert abs(p10[k] * q0 + p11[k] * v0 + g1[k] * Q - v) < 1e-12 * scale_v


def test_origin_is_solved_exactly():
    th2, th3 = R(90), R(30)
    eng = ModalEngine(ModelSpec(P, PINNED, 4), th2, th3, shared=False)
    m = solve_modes(P, theta2=th2, theta3=th3, joint=PINNED, n_modes=4)
    mm = ModalModel(m)
    assert np.array_equal(eng.omega, m.omega)
    assert np.array_equal(eng.C, mm.C) and np.array_equal(eng.D, mm.D) and np.array_equal(eng.B, mm.B)


def _exact_reference(joint, steps, n, dt):
    """Re-solve and project (transfer_state) at every step, then step exactly: the definition."""
    m = solve_modes(P, theta2=steps[0][2], theta3=steps[0][3], joint=joint, n_modes=n)
    mm = ModalModel(m)
    q, v = np.zeros(n), np.zeros(n)
    cur = steps[0][2:]
    ys, fs = [], []
    for tau, F, t2, t3 in steps:
        if (t2, t3) != cur:
            m2 = solve_modes(P, theta2=t2, theta3=t3, joint=joint, n_modes=n, guess=m.omega)
            q, v = transfer_state(m, m2, q, v)
            m, mm, cur = m2, ModalModel(m2), (t2, t3)
        Phi, Gam = step_matrices(m.omega, 0.0, dt)
        u = np.array([tau, F, 0.0, 0.0, 0.0])
        Qm = mm.B @ u
        q, v = Phi[:, 0, 0] * q + Phi[:, 0, 1] * v + Gam[:, 0] * Qm, Phi[:, 1, 0] * q + Phi[:, 1, 1] * v + Gam[:, 1] * Qm
        ys.append(mm.C @ q + mm.D @ u)
        fs.append(m.frequencies_hz[:3])
    return np.array(ys), np.array(fs)


def _engine_run(joint, steps, n, dt, h):
    eng = ModalEngine(ModelSpec(P, joint, n), steps[0][2], steps[0][3], grid_step=h, shared=False)
    ys, fs = [], []
    for tau, F, t2, t3 in steps:
        eng.set_configuration(t2, t3)
        ys.append(eng.advance(dt, (tau, F)).copy())
        fs.append(eng.frequencies_hz[:3].copy())
    return np.array(ys), np.array(fs), eng


def _ramp_steps(a, b, n_ramp):
    """A pulse, then a tip force held while (theta2, theta3) moves from a to b [deg]."""
    a, b = np.radians(a), np.radians(b)
    steps = [(1.0, 0.0, *a)] * 50 + [(0.0, 0.5, *a)] * 50
    steps += [(0.0, 0.5, *(a + (b - a) * (k + 1) / n_ramp)) for k in range(n_ramp)]
    return steps + [(0.0, 0.5, *b)] * 100


@pytest.mark.parametrize("a, b", [((90, 30), (90, 40)), ((90, 30), (80, 30)), ((90, 30), (82, 40))],
                         ids=["theta3", "theta2", "both"])
def test_moving_configuration_matches_resolving_and_projecting_every_step(a, b):
    """Grid interpolation + transported state against the exact per-step re-solve and Eq. (37) projection.

    The differences are the grid's interpolation error: second order in the spacing.
    """
    steps = _ramp_steps(a, b, 500)
    Yr, Fr = _exact_reference(PINNED, steps, 4, 1e-3)
    errs = {}
    for h_deg in (2.0, 1.0, 0.5):
        Y, F, eng = _engine_run(PINNED, steps, 4, 1e-3, R(h_deg))
        errs[h_deg] = np.abs(Y - Yr).max(0) / np.abs(Yr).max(0)  # per output, relative to its peak
        assert np.abs(F / Fr - 1).max() < 3e-5 * h_deg**2  # frequencies: measured <= 2.5e-5 at 1 deg
        assert eng.grid.messages == []
    assert errs[1.0].max() < 3e-4  # measured 1.3e-4 (theta3), 2.5e-4 (theta2, both)
    assert np.all(errs[2.0] / errs[0.5] > 8.0)  # second order in the spacing: 16 ideally


def test_a_jump_is_walked_cell_by_cell_like_many_small_moves():
    spec = ModelSpec(P, Clamped(), 4)
    a = ModalEngine(spec, R(90), R(20), grid_step=R(1), shared=False)
    b = ModalEngine(spec, R(90), R(20), grid_step=R(1), shared=False)
    for e in (a, b):
        e.advance(0.01, (0.0, 1.0))
        e.advance(0.01, (0.0, 0.0))
    a.set_configuration(R(80), R(27.3))  # one jump across several cells in both angles
    for k in range(1, 2001):
        b.set_configuration(R(90) + (R(80) - R(90)) * k / 2000, R(20) + (R(27.3) - R(20)) * k / 2000)
    assert a.cell_index == b.cell_index
    assert np.abs(a.x - b.x).max() < 1e-6 * np.abs(a.x).max()
    assert np.array_equal(a.omega, b.omega)


def test_transfer_keeps_the_modal_norm_when_the_inertia_weights_do_not_change():
    """With Jc independent of theta3 the transfer is orthogonal: a configuration move alone keeps |q| and |q'|."""
    p = dataclasses.replace(P, Jc_sin2=0.0)
    eng = ModalEngine(ModelSpec(p, PINNED, 6), R(90), R(10), shared=False)
    eng.x[:] = np.linspace(1.0, 2.0, 12)
    n0q, n0v = np.linalg.norm(eng.q), np.linalg.norm(eng.v)
    for k in range(1, 3001):
        eng.set_configuration(R(90) - R(20) * math.sin(k / 900), R(10) + R(50) * k / 3000)
    assert abs(np.linalg.norm(eng.q) / n0q - 1) < 1e-10
    assert abs(np.linalg.norm(eng.v) / n0v - 1) < 1e-10
    moved = eng.q / np.linalg.norm(eng.q) - np.linspace(1.0, 1.5, 6) / np.linalg.norm(np.linspace(1.0, 1.5, 6))
    assert np.abs(moved).max() > 1e-2  # the state did rotate (the test is not vacuous)


def test_engine_state_round_trip_is_bit_exact():
    spec = ModelSpec(P, PINNED, 4)
    a = ModalEngine(spec, R(90), R(30), damping_ratio=0.02)
    for k in range(300):
        a.set_configuration(R(90), R(30) + R(5) * k / 300)
        a.advance(1e-3, (1.0 if k < 20 else 0.0, 0.0))
    st = a.get_state()
    b = ModalEngine(spec, R(90), R(30), damping_ratio=0.02, shared=False)  # fresh grid: recomputed nodes
    b.set_state(st)
    for k in range(300):
        for e in (a, b):
            e.set_configuration(R(90), R(35) + R(5) * k / 300)
            e.advance(1e-3, (0.0, 0.3))
    assert np.array_equal(a.x, b.x) and np.array_equal(a.y, b.y)
