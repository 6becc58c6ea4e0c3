"""The C port of the FMU engine (configuration grid, state transport, exact steps) against fmu.engine."""

import dataclasses
import math

import numpy as np
import pytest

from fmu.engine import Joint1Motion, ModalEngine, ModelSpec
from fmu.native.testing import NativeSolver, config_struct
from modal import ArmParameters, Clamped, PinnedSpring
from modal.response import Gauges

P = ArmParameters.preset("paper")
R = math.radians


@pytest.fixture(scope="module")
def native():
    return NativeSolver()


def engines(native, params, joint, theta2, theta3, *, n=4, torsion=True, zeta=0.0, step=R(1.0),
            static_correction=True, gauges=None):
    g = Gauges() if gauges is None else gauges
    py = ModalEngine(ModelSpec(params, joint, n, torsion, g, static_correction), theta2, theta3,
                     damping_ratio=zeta, grid_step=step, shared=False)
    c = native.engine(config_struct(params, theta2, theta3, joint, n, torsion), gauges=g,
                      static_correction=static_correction, damping_ratio=zeta, grid_step=step)
    return py, c


def drive(py, c, t2, t3, tau, F, dt):
    yp, yc = [], []
    for k in range(len(t2)):
        py.set_configuration(t2[k], t3[k])
        c.set_configuration(t2[k], t3[k])
        yp.append(py.advance(dt, (tau[k], F[k])).copy())
        yc.append(c.advance(dt, (tau[k], F[k])))
    return np.array(yp), np.array(yc)


def assert_close_to_range(yc, yp, rel):
    span = np.maximum(yp.max(axis=0) - yp.min(axis=0), np.abs(yp).max(axis=0))
    assert np.all(np.abs(yc - yp) <= rel * span + (span == 0) * 0.0), np.abs(yc - yp).max(axis=0) / span


MOVES = [
    # joint, theta2, theta3, amplitudes (rad), zeta, n_modes, torsion, static correction
    (PinnedSpring(K1=100.0), R(75), R(25), (0.15, 0.3), 0.0, 4, True, True),
    (Clamped(), R(50), R(-60), (0.1, 0.25), 0.02, 5, True, True),
    (PinnedSpring(K1=40.0, root_twist=True), R(120), R(150), (0.2, 0.2), 0.05, 6, True, True),
    (PinnedSpring(K1=0.0), R(90), R(10), (0.1, 0.2), 0.01, 3, True, False),  # free joint: a rigid mode
    (PinnedSpring(K1=300.0), R(95), R(178), (0.05, 0.2), 1.5, 4, False, True),  # crosses theta3 = pi (clipped)
]


@pytest.mark.parametrize("case", range(len(MOVES)))
def test_moving_arm_matches_python_engine(native, case):
    joint, th2, th3, (a2, a3), zeta, n, torsion, sc = MOVES[case]
    py, c = engines(native, P, joint, th2, th3, n=n, torsion=torsion, zeta=zeta, static_correction=sc)
    dt, N = 1e-3, 1200
    t = np.arange(N) * dt
    t2 = th2 + a2 * np.sin(2 * np.pi * 0.6 * t)
    t3 = np.clip(th3 + a3 * np.sin(2 * np.pi * 0.45 * t + 0.4), -math.pi, math.pi)
    tau = np.sin(11 * t) + 0.3
    F = 0.2 * np.cos(17 * t)
    yp, yc = drive(py, c, t2, t3, tau, F, dt)
    assert_close_to_range(yc, yp, 1e-9)
    info = c.info()
    np.testing.assert_allclose(info["x"], py.x, rtol=1e-9, atol=1e-9 * np.abs(py.x).max())
    np.testing.assert_allclose(info["omega"], py.omega, rtol=1e-12)
    assert info["cell"] == py.cell_index
    assert info["solves"] == py.grid.solves  # the same nodes, solved lazily in the same order
    assert info["energy"] == pytest.approx(py.energy(), rel=1e-9)


def test_long_jumps_walk_cell_by_cell_like_python(native):
    py, c = engines(native, P, PinnedSpring(K1=100.0), R(80), R(20), n=5, zeta=0.01)
    rng = np.random.default_rng(3)
    for _ in range(12):  # jumps over up to ~20 cells in both angles, between short steps
        t2, t3 = R(80) + rng.uniform(-0.3, 0.3), R(20) + rng.uniform(-0.35, 0.35)
        py.set_configuration(t2, t3)
        c.set_configuration(t2, t3)
        for _ in range(20):
            yp = py.advance(1e-3, (1.0, 0.1))
            yc = c.advance(1e-3, (1.0, 0.1))
        np.testing.assert_allclose(yc, yp, rtol=1e-9, atol=1e-9 * np.abs(yp).max())
        assert c.info()["cell"] == py.cell_index


def test_constant_configuration_is_solved_once_and_is_exact(native):
    """A configuration that never moves is the grid's origin: one solve, the exact modes there."""
    cfg = config_struct(P, R(70), R(33), PinnedSpring(K1=100.0), 4)
    eng = native.engine(cfg, damping_ratio=0.0)
    for _ in range(100):
        eng.advance(1e-3, (1.0, 0.0))
    info = eng.info()
    assert info["solves"] == 1
    np.testing.assert_array_equal(info["omega"], native.solve(cfg)["omega"])


def test_transport_is_orthogonal_without_elbow_inertia_change(native):
    """With Jc_sin2 = 0 the transport T = I - X + X^2/2 (X skew) keeps |q| and |q'| to O(X^4) per move."""
    p = dataclasses.replace(P, Jc_sin2=0.0)
    eng = native.engine(config_struct(p, R(85), R(30), PinnedSpring(K1=100.0), 5), damping_ratio=0.0)
    for _ in range(50):
        eng.advance(1.7e-3, (1.0, 0.5))  # build up a state in every mode
    x0 = eng.info()["x"]
    t = np.linspace(0.0, 0.8, 2001)  # an open path, ending 0.19 rad and 0.38 rad away
    for a, b in zip(R(85) + 0.2 * np.sin(2 * np.pi * t), R(30) - 0.4 * np.sin(2 * np.pi * t)):
        eng.set_configuration(a, b)
    x1 = eng.info()["x"]
    n = 5
    assert np.linalg.norm(x1[:n]) == pytest.approx(np.linalg.norm(x0[:n]), rel=1e-9)
    assert np.linalg.norm(x1[n:]) == pytest.approx(np.linalg.norm(x0[n:]), rel=1e-9)
    assert np.linalg.norm(x1 - x0) > 1e-3 * np.linalg.norm(x0)  # the modes did change


def test_static_tip_under_tau1_after_moving_is_the_rigid_turn(native):
    """Closed form after the arm moved and settled (heavy damping): tau1 sin(theta2) (L2 + L3 cos theta3) / K1."""
    K1, tau1 = 100.0, 1.3
    eng = native.engine(config_struct(P, R(90), R(0), PinnedSpring(K1=K1), 4), damping_ratio=0.9)
    for a, b in zip(np.linspace(R(90), R(70), 400), np.linspace(R(0), R(40), 400)):
        eng.set_configuration(a, b)
        eng.advance(1e-3, (tau1, 0.0))
    for _ in range(20000):
        y = eng.advance(1e-3, (tau1, 0.0))
    tip = tau1 * math.sin(R(70)) * (P.L2 + P.L3 * math.cos(R(40))) / K1
    # at a grid node the static correction makes the static response exact; the final
    # configuration (70, 40) deg is a node of the 1-degree grid anchored at (90, 0) deg
    assert y[0] == pytest.approx(tip, rel=1e-9)
    assert abs(y[2]) < 1e-12 and abs(y[3]) < 1e-12


def test_undamped_free_vibration_keeps_its_energy(native):
    """Exact modal steps: after a load pulse, an undamped arm at a fixed configuration keeps its energy."""
    eng = native.engine(config_struct(P, R(90), R(30), PinnedSpring(K1=100.0), 6), damping_ratio=0.0)
    for _ in range(30):
        eng.advance(1e-3, (1.0, 0.3))
    e0 = eng.info()["energy"]
    for _ in range(100000):
        eng.advance(1e-3, (0.0, 0.0))
    assert e0 > 0 and eng.info()["energy"] == pytest.approx(e0, rel=1e-10)


# --- joint-1 motion: the rigid-body loads through the engine (fmu/engine.py, "Joint motion") ------------------

def test_joint1_motion_bookkeeping_equals_python(native):
    """fa_motion against fmu.engine.Joint1Motion: the same loads and state, step by step, over samples (with
    variable steps), input derivatives and rates, mixed."""
    rng = np.random.default_rng(7)
    py, c = Joint1Motion(0.3, 1.4, 0.2), native.motion(0.3, 1.4, 0.2)
    th1, th2, th3 = 0.3, 1.4, 0.2
    for k in range(300):
        dt = float(rng.choice([1e-3, 2.5e-3, 0.7e-3]))
        th1 += float(rng.normal(0.0, 2e-3))
        th2 += float(rng.normal(0.0, 1e-3))
        th3 += float(rng.normal(0.0, 1e-3))
        kind = (k // 40) % 3
        if kind == 0:
            lp, lc = py.samples(th1, th2, th3, dt), c.samples(th1, th2, th3, dt)
        else:
            w, a = float(rng.normal(0.0, 1.0)), float(rng.normal(0.0, 20.0)) if kind == 2 else 0.0
            lp, lc = py.derivatives(th1, th2, th3, dt, w, a), c.derivatives(th1, th2, th3, dt, w, a)
        assert [lc[f] for f in c.FIELDS] == [getattr(lp, f) for f in c.FIELDS]
        assert c.get_state() == py.get_state()


def engines_with_motion(native, joint, th1, th2, th3, *, n, zeta, step=R(1.0), torsion=True, sc=True):
    py, c = engines(native, P, joint, th2, th3, n=n, torsion=torsion, zeta=zeta, step=step, static_correction=sc)
    return py, c, Joint1Motion(th1, th2, th3), native.motion(th1, th2, th3)


def drive_motion(py, c, mp, mc, t1, t2, t3, tau, dt, *, mode="samples", w1=None, a1=None):
    """The FMU's step sequence (fmu/slave.py _step): motion loads, the late impulse in the last step's model, the
    configuration move, the step with the five inputs and the alpha1 feedthrough; outputs and the joint rate."""
    yp, yc = [], []
    for k in range(len(t1)):
        out = []
        for eng, m in ((py, mp), (c, mc)):
            if mode == "samples":
                ld = m.samples(t1[k], t2[k], t3[k], dt)
            else:
                ld = m.derivatives(t1[k], t2[k], t3[k], dt, w1[k], a1[k])
            get = (lambda f: getattr(ld, f)) if isinstance(ld, object) and not isinstance(ld, dict) else ld.get
            if get("impulse") != 0.0:
                eng.impulse(get("impulse"), get("elapsed"))
            eng.set_configuration(t2[k], t3[k])
            y = eng.advance(dt, (tau[k], 0.1, get("alpha1"), get("coriolis2"), get("coriolis3")),
                            get("alpha1_feedthrough"))
            out.append(np.concatenate([y, [eng.joint_rate()]]))
        yp.append(out[0].copy())
        yc.append(out[1])
    return np.array(yp), np.array(yc)


SLEWS = [
    # joint, theta1 amplitude (rad), moving theta2/theta3, zeta, n_modes, motion mode
    (Clamped(), 0.8, False, 0.0, 4, "samples"),
    (PinnedSpring(K1=100.0), 0.6, True, 0.02, 5, "samples"),
    (PinnedSpring(K1=40.0, root_twist=True), 0.5, True, 0.05, 4, "rates"),
    (PinnedSpring(K1=0.0), 0.4, True, 0.01, 3, "samples"),  # free joint: the rigid mode takes the motion
    (Clamped(), 0.7, True, 1.5, 4, "rates"),
]


@pytest.mark.parametrize("case", range(len(SLEWS)))
def test_theta1_slews_match_python_engine(native, case):
    """theta1 slews (sampled: late impulses with exact propagation; rates: omega1/alpha1 with their jumps), with
    theta2/theta3 moving (Coriolis loads): all seven outputs and the joint rate to 1e-9 of their range."""
    joint, amp, moving, zeta, n, mode = SLEWS[case]
    sc = not (isinstance(joint, PinnedSpring) and joint.K1 == 0.0)
    dt, N = 1e-3, 900
    t = np.arange(N) * dt
    t1 = amp * (t / 0.4 - np.sin(2 * np.pi * t / 0.4) / (2 * np.pi)) * (t < 0.4) + amp * (t >= 0.4)
    t2 = R(85) + (0.1 * np.sin(2 * np.pi * 0.7 * t) if moving else 0.0 * t)
    t3 = R(30) + (0.3 * np.sin(2 * np.pi * 0.5 * t) if moving else 0.0 * t)
    tau = 0.2 * np.sin(9 * t)
    w1 = amp / 0.4 * (1 - np.cos(2 * np.pi * t / 0.4)) * (t < 0.4)
    a1 = 2 * np.pi * amp / 0.4**2 * np.sin(2 * np.pi * t / 0.4) * (t < 0.4)
    if mode == "rates":
        w1 = w1 + 0.05 * (t > 0.6)  # a rate jump beyond what alpha1 explains
    py, c, mp, mc = engines_with_motion(native, joint, t1[0], t2[0], t3[0], n=n, zeta=zeta, sc=sc)
    yp, yc = drive_motion(py, c, mp, mc, t1, t2, t3, tau, dt, mode=mode, w1=w1, a1=a1)
    assert np.abs(yp).max() > 0
    assert_close_to_range(yc, yp, 1e-9)
    np.testing.assert_allclose(c.info()["x"], py.x, rtol=1e-9, atol=1e-9 * np.abs(py.x).max())
    assert c.info()["solves"] == py.grid.solves
    assert mc.get_state() == mp.get_state()


def test_late_impulse_is_the_exact_propagation(native):
    """impulse(d, elapsed=h) after a step equals the impulse applied before it (constant configuration, no other
    load over the step): the jump learned one step late is applied exactly."""
    cfg = config_struct(P, R(80), R(20), PinnedSpring(K1=100.0), 5)
    a, b = native.engine(cfg, damping_ratio=0.03), native.engine(cfg, damping_ratio=0.03)
    for eng in (a, b):
        for _ in range(10):
            eng.advance(1e-3, (1.0, 0.2))
    a.impulse(0.7)
    a.advance(2e-3, (1.0, 0.2))
    b.advance(2e-3, (1.0, 0.2))
    b.impulse(0.7, 2e-3)
    xa, xb = a.info()["x"], b.info()["x"]
    np.testing.assert_allclose(xb, xa, rtol=0, atol=1e-13 * np.abs(xa).max())
    # elapsed other than the step built: coefficients computed for it
    a.impulse(-0.3)
    a.advance(0.37e-3, (0.0, 0.0))
    b.advance(0.37e-3, (0.0, 0.0))
    b.impulse(-0.3, 0.37e-3)
    np.testing.assert_allclose(b.info()["x"], a.info()["x"], rtol=0, atol=1e-13 * np.abs(a.info()["x"]).max())
