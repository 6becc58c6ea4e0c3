"""Status discipline of both FMUs (pythonfmu and native): refused parameters, no NaN outputs,
initialization-mode outputs, an unbounded theta1, a tunable damping_ratio, a varying step."""

import math

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2Discard, fmi2Error, fmi2OK

from fmu.engine import ModalEngine, ModelSpec
from fmu.native.testing import native_fmu
from fmu.driver import Slave, built_fmu
from fmu import variables as _vars
from modal import ArmParameters, PinnedSpring, solve_modes
from modal.response import Gauges, ModalModel, step_matrices

P = ArmParameters.preset("paper")
NAN, INF = float("nan"), float("inf")
OUTPUTS = list(_vars.OUTPUTS)


@pytest.fixture(scope="module", params=["pythonfmu", "native"])
def fmu(request):
    return (request.param, built_fmu() if request.param == "pythonfmu" else native_fmu())


# every parameter with a static range: NaN, inf, negative, zero where > 0 is required, beyond the range
REFUSED = [(n, NAN) for n in ["K1", *P.field_names(), "damping_ratio", "gauge_x2", "gauge_r2", "gauge_x3", "gauge_r3",
                               "gauge_x2_shear", "gauge_r2_shear", "config_grid_step"]]
REFUSED += [(n, INF) for n in ["K1", "L2", "rho3", "EI2", "Jc_sin2", "gauge_r2"]]
REFUSED += [(n, -1.0) for n in ["K1", *[f for f in P.field_names() if f != "Jc_sin2"], "gauge_x3", "gauge_r3"]]
REFUSED += [(n, 0.0) for n in _vars.POSITIVE_FIELDS + ("config_grid_step",)]
REFUSED += [("damping_ratio", 10.5), ("config_grid_step", 0.2), ("EI3", 1e-310), ("joint", 2), ("joint", -1),
            ("joint1_motion", 2), ("n_modes", 2), ("n_modes", 31)]


@pytest.mark.parametrize("name, value", REFUSED)
def test_a_value_outside_its_static_range_is_refused_when_set(fmu, name, value):
    kind, path = fmu
    with Slave(path, {name: value}) as s:
        st = dict(s.init_statuses)
        # both FMUs return fmi2Error from the set and from exit-initialization (pythonfmu's through fmu.guard)
        assert st[f"set {name}"] == fmi2Error and st["exitInitializationMode"] == fmi2Error
        text = repr(value) if isinstance(value, float) else str(value)
        first = [m for m in s.errors() if name in m and text in m]
        assert first and "refused" in first[0], s.messages
        assert s.get(name) != value or (isinstance(value, float) and math.isnan(value)) is False
        assert not (isinstance(value, float) and math.isnan(s.get(name)))
        for _ in range(2):  # no step ever runs on a refused instance
            with pytest.raises(FMICallException) as exc:
                s.step(1e-3)
            assert exc.value.status == fmi2Discard
        assert all(math.isfinite(x) for x in s.get(*OUTPUTS))  # never NaN


COMBINATIONS = [({"L2": 0.2, "gauge_x2": 0.3}, "gauge_x2"),
                ({"L3": 0.04}, "gauge_x3"),  # the default gauge (0.05 m) beyond a shorter L3
                ({"root_twist": True, "joint": 0}, "root_twist"),
                ({"root_twist": True, "torsion": False}, "root_twist"),
                ({"Jc0": 0.0, "Jc_sin2": -1e-3}, "Jc_sin2"),
                ({"gravity": True, "torsion": False}, "torsion"),
                ({"gravity": True, "joint": 1, "K1": 0.0}, "K1")]


@pytest.mark.parametrize("name, value", REFUSED)
def test_simulate_fmu_raises_at_a_refused_value_and_logs_its_name(fmu, name, value, capsys):
    """Both FMUs (the pythonfmu one through fmu.guard): fmpy's simulate_fmu raises at the set with fmi2Error, the
    reason (naming the parameter and the value) is in fmpy's log with logging off; never a run that ends silently
    or a NaN row."""
    kind, path = fmu
    if kind == "native" and name == "gravity":
        pytest.skip("the native FMU has no gravity")
    with pytest.raises(FMICallException) as exc:
        simulate_fmu(str(path), stop_time=0.01, start_values={name: value}, debug_logging=False)
    assert exc.value.status == fmi2Error and "fmi2Set" in str(exc.value)
    out = capsys.readouterr().out
    text = repr(value) if isinstance(value, float) else str(value)
    assert any(ln.startswith("[ERROR]") and f"{name} = {text}" in ln for ln in out.splitlines()), out


@pytest.mark.parametrize("sv, name", COMBINATIONS)
def test_simulate_fmu_raises_at_exit_initialization_for_a_wrong_combination(fmu, sv, name, capsys):
    kind, path = fmu
    if kind == "native" and "gravity" in sv:
        pytest.skip("the native FMU refuses gravity = true itself (tests/test_native_fmu.py)")
    with pytest.raises(FMICallException) as exc:
        simulate_fmu(str(path), stop_time=0.01, start_values=sv, debug_logging=False)
    assert exc.value.status == fmi2Error and "fmi2ExitInitializationMode" in str(exc.value)
    out = capsys.readouterr().out
    assert any(ln.startswith("[ERROR] bad parameter") and name in ln for ln in out.splitlines()), out


@pytest.mark.parametrize("sv, name", COMBINATIONS[:5])
def test_a_combination_known_wrong_only_at_exit_initialization_is_refused_there(fmu, sv, name):
    kind, path = fmu
    with Slave(path, sv) as s:
        st = dict(s.init_statuses)
        assert all(st[f"set {k}"] == fmi2OK for k in sv)  # each value alone is fine
        assert st["exitInitializationMode"] == fmi2Error
        assert any(name in m and "bad parameter" in m for m in s.errors()), s.messages
        with pytest.raises(FMICallException):
            s.step(1e-3)
        assert all(math.isfinite(x) for x in s.get(*OUTPUTS))


def test_outputs_read_in_initialization_mode_are_the_initial_outputs(fmu):
    kind, path = fmu
    th2, th3, th1 = 1.3, 0.7, 2.0
    with Slave(path, initialize=False) as s:
        s.fmu.setupExperiment(startTime=0.0)
        s.fmu.enterInitializationMode()
        s.set(theta1=th1, theta2=th2, theta3=th3, tau1=1.0, tip_force=0.3)
        during = s.get(*OUTPUTS)
        s.fmu.exitInitializationMode()
        after = s.get(*OUTPUTS)
    assert during == after
    y = dict(zip(OUTPUTS, after))
    f = solve_modes(P, theta2=th2, theta3=th3, joint=PinnedSpring(K1=100.0), n_modes=4).omega / (2 * math.pi)
    np.testing.assert_allclose([y["f1"], y["f2"], y["f3"]], f[:3], rtol=1e-10)
    r = P.L2 * math.sin(th2) + P.L3 * math.sin(th2 - th3)  # rigid kinematics, docs/model.md
    assert y["tip_z"] == pytest.approx(P.L2 * math.cos(th2) + P.L3 * math.cos(th2 - th3), rel=1e-14)
    d = y["tip_deflection"]
    assert d != 0.0  # the static correction: the initial deflection under the held loads
    assert y["tip_x"] == pytest.approx(r * math.cos(th1) - d * math.sin(th1), rel=1e-14)


def test_a_theta1_ramp_over_ten_revolutions_runs_to_the_end(fmu):
    kind, path = fmu
    n, dt, rate = 2000, 1e-3, 10 * 2 * math.pi / 2.0
    Y = []
    with Slave(path, {"damping_ratio": 0.05}) as s:
        for k in range(1, n + 1):
            s.set(theta1=rate * (k - 1) * dt)  # the sample at the step's start
            s.step(dt)
            Y.append(s.get(*OUTPUTS))
        assert s.errors() == []
    Y = np.array(Y)
    y = dict(zip(OUTPUTS, Y.T))
    assert np.isfinite(Y).all() and len(Y) == n
    assert y["theta1_joint"][-1] == pytest.approx(20 * math.pi + y["theta1_elastic"][-1], rel=1e-14)
    r = P.L2 * math.sin(math.pi / 2) + P.L3 * math.sin(math.pi / 2 - math.pi / 6)
    np.testing.assert_allclose(np.hypot(y["tip_x"], y["tip_y"]), np.hypot(r, y["tip_deflection"]), rtol=1e-12)


def _engine(zeta):
    spec = ModelSpec(P, PinnedSpring(K1=100.0), 4, True, Gauges(), True)
    return ModalEngine(spec, math.pi / 2, math.pi / 6, damping_ratio=zeta, shared=False)


def test_damping_ratio_changed_mid_run_takes_effect_at_the_next_step_with_the_state_carried(fmu):
    """Against fmu.engine restarted from the saved state with the new damping ratio."""
    kind, path = fmu
    dt, n1, n2, z0, z1 = 1e-3, 150, 300, 0.01, 0.3
    tau = lambda k: 1.0 if k < 50 else 0.0  # noqa: E731
    with Slave(path, {"damping_ratio": z0}) as s:
        Y = []
        for k in range(n1 + n2):
            if k == n1:
                s.set(damping_ratio=z1)
                assert s.get("damping_ratio") == z1
            s.set(tau1=tau(k))
            s.step(dt)
            Y.append(s.get(*OUTPUTS[:7]))
        assert s.errors() == []
    Y = np.array(Y)
    a = _engine(z0)
    ref = [a.advance(dt, (tau(k), 0.0, 0.0, 0.0, 0.0)).copy() for k in range(n1)]
    b = _engine(z1)
    b.set_state(a.get_state())
    ref += [b.advance(dt, (tau(k), 0.0, 0.0, 0.0, 0.0)).copy() for k in range(n1, n1 + n2)]
    ref = np.array(ref)
    rng = np.ptp(ref, axis=0)
    err = np.abs(Y - ref).max(axis=0) / np.where(rng > 0, rng, 1.0)
    assert err.max() < 1e-9, err  # the native solver agrees with modal to ~1e-12 (tests/test_native_solver.py)
    c = _engine(z0)  # without the change: visibly different after it
    yc = np.array([c.advance(dt, (tau(k), 0.0, 0.0, 0.0, 0.0)).copy() for k in range(n1 + n2)])
    assert np.abs(yc[n1:, 0] - Y[n1:, 0]).max() > 0.1 * rng[0]
    assert np.abs(yc[:n1] - Y[:n1]).max() <= 1e-9 * rng.max()  # and identical before it


def test_a_communication_step_changing_every_step_matches_the_exact_step_matrices(fmu):
    """Random step sizes (0.2 .. 3 ms) and a torque held per step, at a fixed configuration: the outputs
    against modal's own modes advanced with step_matrices of each step. A step matrix left stale after a
    change of step size would be off by tens of percent."""
    kind, path = fmu
    rng = np.random.default_rng(11)
    n = 400
    dts = rng.uniform(2e-4, 3e-3, n)
    taus = rng.uniform(-1.0, 1.0, n)
    zeta = 0.02
    model = ModalModel(solve_modes(P, theta2=math.pi / 2, theta3=math.pi / 6, joint=PinnedSpring(K1=100.0),
                                   n_modes=4), damping_ratio=zeta)
    q, qd = np.zeros(4), np.zeros(4)
    ref = []
    for dt, tau in zip(dts, taus):
        Phi, Gam = step_matrices(model.omega, zeta, dt)
        Q = model.B @ np.array([tau, 0.0, 0.0, 0.0, 0.0])
        q, qd = Phi[:, 0, 0] * q + Phi[:, 0, 1] * qd + Gam[:, 0] * Q, Phi[:, 1, 0] * q + Phi[:, 1, 1] * qd + Gam[:, 1] * Q
        ref.append(model.outputs(q, np.array([tau, 0.0, 0.0, 0.0, 0.0]))[:7])
    ref = np.array(ref)
    with Slave(path, {"damping_ratio": zeta}) as s:
        Y = []
        for dt, tau in zip(dts, taus):
            s.set(tau1=float(tau))
            s.step(float(dt))
            Y.append(s.get(*OUTPUTS[:7]))
    Y = np.array(Y)
    scale = np.ptp(ref, axis=0)
    err = np.abs(Y - ref).max(axis=0) / np.where(scale > 0, scale, 1.0)
    assert err.max() < 1e-9, err  # modal vs the FMU's engine (and the C port): round-off, ~1e-12
