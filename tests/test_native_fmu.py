"""FlexArmHorizontalNative.fmu against the pythonfmu FMU (same variables, outputs, bad-input behaviour),
in fmpy, libcosim and a plain C host without libpython; FMU state, reset, and its shipped sources."""

import math
import shutil
import subprocess
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from fmu.native.build import MODEL_NAME
from fmu.native.testing import host_script, native_fmu, native_library, native_unzipdir, run_c_host
from fmu.driver import RUNNERS, Slave, built_fmu, input_table, read_variables
from fmu import variables as _vars
from fmu.engine import theta2_limits
from modal import ArmParameters, Clamped, PinnedSpring, solve_modes
from modal.loads import cycloidal_slew
from modal.response import ModalModel

P = ArmParameters.preset("paper")
R = math.radians
INPUTS = list(_vars.INPUTS)  # theta1, theta2, theta3, tau1, tip_force, omega1, alpha1
OUTPUTS = list(_vars.OUTPUTS) + ["energy"]
N_MODAL = 7  # the modal outputs (modal.response.OUTPUT_NAMES) lead OUTPUTS


@pytest.fixture(scope="module")
def nat():
    return native_fmu()


@pytest.fixture(scope="module")
def pyfmu():
    return built_fmu()


def test_validate_fmu_reports_no_problems(nat):
    assert validate_fmu(str(nat)) == []


def test_no_python_inside(nat):
    names = zipfile.ZipFile(nat).namelist()
    assert not [n for n in names if n.endswith((".py", ".pyc"))]
    assert f"binaries/linux64/{MODEL_NAME}.so" in names
    for src in ("sources/CMakeLists.txt", "sources/flexarm_modal.c", "sources/fmi2_flexarm.c",
                "sources/flexarm_model.h", "sources/fmi2Functions.h"):
        assert src in names
    needed = subprocess.run(["readelf", "-d", str(native_library())], capture_output=True, text=True).stdout
    libs = [ln.split("[")[1].rstrip("]") for ln in needed.splitlines() if "(NEEDED)" in ln]
    assert libs and all(lib.startswith(("libm.", "libc.")) for lib in libs), libs
    md = read_model_description(str(nat))
    assert md.coSimulation.modelIdentifier == MODEL_NAME and not md.coSimulation.needsExecutionTool


def test_variables_are_the_pythonfmu_fmus(nat, pyfmu):
    """Names, value references, causality, variability, initial, type, unit, bounds, start and description."""
    a, b = read_model_description(str(nat)).modelVariables, read_model_description(str(pyfmu)).modelVariables
    assert [v.name for v in a] == [v.name for v in b]
    for va, vb in zip(a, b):
        for attr in ("valueReference", "causality", "variability", "initial", "type", "unit", "min", "max",
                     "description"):
            assert getattr(va, attr) == getattr(vb, attr), (va.name, attr)
        assert va.start == vb.start, va.name


def _random_scenario(seed):
    """Random parameters (x0.7..x1.4 of the preset), joint, switches, configuration and smooth input histories;
    a theta1 slew (cycloidal, random amplitude and timing) on a small oscillation, given as samples
    (joint1_motion = 0) or as omega1/alpha1 (joint1_motion = 1, every third scenario)."""
    rng = np.random.default_rng(seed)
    sv = {k: v * float(rng.uniform(0.7, 1.4)) for k, v in P.as_dict().items()}
    joint = int(rng.integers(0, 2))
    sv.update(joint=joint, n_modes=int(rng.integers(3, 8)), damping_ratio=float(rng.choice([0.0, 0.01, 0.05, 1.3])))
    if joint == 1:
        sv["K1"] = float(rng.uniform(10.0, 300.0))
        sv["root_twist"] = bool(rng.random() < 0.4)
    sv["gauge_x2"] = float(rng.uniform(0.0, sv["L2"]))
    sv["gauge_x3"] = float(rng.uniform(0.0, sv["L3"]))
    th2, th3 = float(rng.uniform(0.4, math.pi - 0.4)), float(rng.uniform(-2.8, 2.8))
    moving = seed % 2 == 1
    if moving:
        sv["config_grid_step"] = float(rng.uniform(R(0.8), R(3.0)))
    T = 0.5
    t = np.linspace(0.0, T, 101)
    f = rng.uniform(1.0, 4.0, 5)
    amp, dur, t0 = float(rng.uniform(-0.6, 0.6)), float(rng.uniform(0.1, 0.3)), float(rng.uniform(0.0, 0.15))
    th1, w1, a1 = cycloidal_slew(t, amplitude=amp, duration=dur, start=t0)
    wig = 0.02 * np.sin(2 * np.pi * f[0] * t)
    sv["joint1_motion"] = int(seed % 3 == 2)
    cols = {
        "theta1": th1 + wig,
        "omega1": w1 + 0.02 * 2 * np.pi * f[0] * np.cos(2 * np.pi * f[0] * t),
        "alpha1": a1 - 0.02 * (2 * np.pi * f[0]) ** 2 * np.sin(2 * np.pi * f[0] * t),
        "theta2": th2 + (0.12 * np.sin(2 * np.pi * f[1] * t) if moving else 0.0 * t),
        "theta3": th3 + (0.25 * np.sin(2 * np.pi * f[2] * t + 1.0) if moving else 0.0 * t),
        "tau1": rng.normal(0.0, 1.0) + np.sin(2 * np.pi * f[3] * t),
        "tip_force": 0.3 * np.cos(2 * np.pi * f[4] * t),
    }
    return sv, input_table(t, **cols)


def _range_scale(Y):
    return np.maximum(np.nanmax(Y, axis=0) - np.nanmin(Y, axis=0), np.nanmax(np.abs(Y), axis=0))


@pytest.mark.parametrize("seed", range(9))
def test_outputs_agree_with_the_pythonfmu_fmu(nat, pyfmu, seed):
    """Same start values and input histories (fmpy loop), theta1 slews in both motion modes: all outputs agree
    to 1e-9 of their range (exact port)."""
    sv, table = _random_scenario(seed)
    kw = dict(start_values=sv, dt=1e-3, n_steps=500, outputs=OUTPUTS, table=table)
    _, Yp = RUNNERS["fmpy_loop"](pyfmu, **kw)
    _, Yn = RUNNERS["fmpy_loop"](nat, **kw)
    scale = _range_scale(Yp)
    err = np.abs(Yn - Yp)
    assert np.all(err <= 1e-9 * scale), (err.max(axis=0) / np.where(scale > 0, scale, 1.0))
    assert np.all(np.isfinite(Yn))
    assert np.ptp(Yp[:, OUTPUTS.index("theta1_joint")]) > 0.01  # the slew moved the arm
    for name in ("tip_velocity", "tip_acceleration"):  # the rates are exercised (compared above, like the rest)
        assert np.ptp(Yp[:, OUTPUTS.index(name)]) > 0, name
    nm = sv["n_modes"]  # f1..f_n_modes positive, the rest exactly 0, in both
    beyond = [OUTPUTS.index(f"f{k}") for k in range(nm + 1, 31)]
    for Y in (Yp, Yn):
        assert (Y[:, OUTPUTS.index(f"f{nm}")] > 0).all() and (Y[:, beyond] == 0).all()


def test_the_c_host_runs_it_without_libpython_bit_identical_to_fmpy(nat):
    sv, table = _random_scenario(1)
    n = 300
    t, Y = RUNNERS["fmpy_loop"](nat, start_values=sv, dt=1e-3, n_steps=n, outputs=OUTPUTS, table=table)
    from fmu.driver import table_value

    steps = np.array([[table_value(table, name, tk) for name in INPUTS] for tk in t[:-1]])
    start = dict(sv)
    start.update({name: steps[0, k] for k, name in enumerate(INPUTS)})
    r = run_c_host(host_script(read_variables(nat), start_values=start, inputs=INPUTS, outputs=OUTPUTS, steps=steps,
                               dt=np.diff(t)))  # fmpy's step sizes, to the last bit
    assert r["returncode"] == 0, r["stderr"]
    assert r["libpython"] is False
    assert r["status"] == []
    np.testing.assert_array_equal(r["rows"][:, 1:], Y)


def test_libcosim_and_simulate_fmu_run_it_like_the_fmpy_loop(nat):
    sv, table = _random_scenario(3)
    kw = dict(start_values=sv, dt=1e-3, n_steps=300, outputs=OUTPUTS, table=table)
    _, Y = RUNNERS["fmpy_loop"](nat, **kw)
    for runner in ("libcosim", "simulate_fmu"):
        _, Yr = RUNNERS[runner](nat, **kw)
        scale = _range_scale(Y)
        first = 1 if runner == "libcosim" else 0  # libcosim's outputs after initialisation are not observable
        assert np.all(np.abs(Yr[first:] - Y[first:]) <= 1e-12 * scale), runner


def test_fmu_state_round_trip_is_bit_exact(nat):
    """get/set and serialize/deserialize in the middle of a moving-arm run: replay gives the same bits."""
    sv, table = _random_scenario(5)
    from fmu.driver import table_value

    vals = lambda tk: [table_value(table, n, tk) for n in INPUTS]  # noqa: E731
    with Slave(nat, start_values=sv) as s:
        ivr, ovr = [s.vr(n) for n in INPUTS], [s.vr(n) for n in OUTPUTS]
        for k in range(150):
            s.fmu.setReal(ivr, vals(k * 1e-3))
            s.fmu.doStep(k * 1e-3, 1e-3)
        state = s.fmu.getFMUstate()
        blob = s.fmu.serializeFMUstate(state)

        def rest():
            out = []
            for k in range(150, 300):
                s.fmu.setReal(ivr, vals(k * 1e-3))
                s.fmu.doStep(k * 1e-3, 1e-3)
                out.append(s.fmu.getReal(ovr))
            return np.array(out)

        first = rest()
        s.fmu.setFMUstate(state)
        np.testing.assert_array_equal(rest(), first)
        s.fmu.setFMUstate(s.fmu.deSerializeFMUstate(blob))
        np.testing.assert_array_equal(rest(), first)
        s.fmu.freeFMUstate(state)
        assert s.errors() == []
    # a state moves across instances (a fresh instance with other start values takes it whole)
    with Slave(nat, start_values={"n_modes": 3}) as s2:
        s2.fmu.setFMUstate(s2.fmu.deSerializeFMUstate(blob))
        ivr, ovr = [s2.vr(n) for n in INPUTS], [s2.vr(n) for n in OUTPUTS]
        out = []
        for k in range(150, 300):
            s2.fmu.setReal(ivr, vals(k * 1e-3))
            s2.fmu.doStep(k * 1e-3, 1e-3)
            out.append(s2.fmu.getReal(ovr))
        np.testing.assert_array_equal(np.array(out), first)


def test_state_round_trip_in_the_c_host(nat):
    V = read_variables(nat)
    steps = np.tile([0.1, R(80), R(20), 1.0, 0.2, 0.0, 0.0], (50, 1))
    steps[:, 0] += np.linspace(0.0, 0.02, 50) ** 2 * 50  # a theta1 slew: the motion state matters
    steps[:, 2] += np.linspace(0.0, 0.05, 50)
    cmds = host_script(V, start_values={"damping_ratio": 0.02}, inputs=INPUTS, outputs=OUTPUTS, steps=steps[:25])
    tail = [f"S 25 {1e-3!r}"] + [" ".join(repr(float(v)) for v in row) for row in steps[25:]]
    r = run_c_host(cmds + ["SAVE"] + tail + ["LOAD"] + tail)
    assert r["returncode"] == 0 and r["status"] == []
    rows = r["rows"]
    np.testing.assert_array_equal(rows[26:51], rows[51:76])


def test_reset_returns_to_the_defaults(nat):
    with Slave(nat, start_values={"K1": 50.0, "theta3": 0.1}) as s:
        s.set(tau1=1.0)
        for _ in range(10):
            s.step(1e-3)
        s.fmu.reset()
        assert s.get("K1") == 100.0 and s.get("theta3") == pytest.approx(math.pi / 6, rel=1e-15)
        s.initialize()
        s.set(tau1=1.0)
        for _ in range(10):
            s.step(1e-3)
        a = s.get(*OUTPUTS)
    with Slave(nat) as s:
        s.set(tau1=1.0)
        for _ in range(10):
            s.step(1e-3)
        assert s.get(*OUTPUTS) == a


def test_instances_are_independent(nat):
    with Slave(nat, {"K1": 50.0}, instance_name="a") as a, Slave(nat, {"joint": 0}, instance_name="b") as b:
        for s in (a, b):
            s.set(tau1=1.0, tip_force=0.1)
        for _ in range(20):
            a.step(1e-3)
            b.step(1e-3)
        assert a.get("theta1_elastic") != 0.0 and b.get("theta1_elastic") == 0.0
        assert a.get("f1") < b.get("f1")


def test_a_binary_refuses_another_builds_model_description(nat, tmp_path):
    r = run_c_host(["INIT"], guid="{00000000-0000-0000-0000-000000000000}")
    assert r["returncode"] == 4 and "does not match" in r["stderr"]


# ---------------------------------------------------------------- bad input, as the pythonfmu FMU handles it

NAN, INF = float("nan"), float("inf")
LO2, HI2 = theta2_limits(PinnedSpring(K1=1.0))  # the pinned joint's accepted theta2, to the last bit
# (start values, actions); an action is ("set", name, value), ("step", dt) or ("getreal", name)
BAD = [
    ({}, [("set", "theta3", 3.5), ("step", 1e-3), ("set", "theta3", 0.2), ("step", 1e-3)]),
    ({}, [("set", "theta2", NAN), ("step", 1e-3), ("set", "theta2", 1.0), ("step", 1e-3)]),
    ({}, [("set", "theta2", 5e-4), ("step", 1e-3), ("set", "theta2", 1.0), ("step", 1e-3)]),
    ({}, [("set", "theta1", -7.0), ("set", "tau1", INF), ("step", 1e-3), ("set", "theta1", 0.0),
          ("set", "tau1", 1.0), ("step", 1e-3)]),
    ({}, [("set", "tip_force", -INF), ("step", 1e-3), ("set", "tip_force", 0.0), ("step", 1e-3)]),
    ({}, [("set", "L2", 0.4), ("step", 1e-3), ("step", 1e-3)]),  # a fixed parameter after initialization
    ({}, [("set", "damping_ratio", -0.5), ("step", 1e-3), ("set", "damping_ratio", 0.2), ("step", 1e-3)]),
    ({"gauge_x2": 0.3, "L2": 0.2}, [("step", 1e-3)]),  # a gauge beyond a changed L2: known at exit only
    ({"L2": -1.0, "n_modes": 31}, [("step", 1e-3)]),  # two refusals at set; the first is the instance's
    ({}, [("set", "f1", 3.0), ("set", "energy", 1.0), ("step", 1e-3), ("step", 1e-3)]),
    ({}, [("step", 0.0), ("step", -1e-3), ("step", NAN), ("step", 1e-3)]),
    ({}, [("getreal", "joint"), ("getreal", "n_modes"), ("step", 1e-3)]),
    ({"theta2": 0.0}, [("step", 1e-3), ("set", "theta2", 1.2), ("step", 1e-3)]),
    ({"EI2": -1.0}, [("step", 1e-3), ("step", 1e-3)]),
    ({"Jc_sin2": -1.0}, [("step", 1e-3)]),
    ({"L3": NAN}, [("step", 1e-3)]),
    ({"K1": -1.0}, [("step", 1e-3)]),
    ({"n_modes": 2}, [("step", 1e-3)]),
    ({"joint": 2}, [("step", 1e-3)]),
    ({"damping_ratio": 10.5}, [("step", 1e-3)]),
    ({"gauge_x2": 0.6}, [("step", 1e-3)]),
    ({"gauge_r3": -1.0}, [("step", 1e-3)]),
    ({"config_grid_step": 0.5}, [("step", 1e-3)]),
    ({"root_twist": True, "joint": 0}, [("step", 1e-3)]),
    ({"root_twist": True, "torsion": False}, [("step", 1e-3)]),
    ({"K1": 0.0}, [("set", "tau1", 1.0), ("step", 1e-3)]),  # a warning: no static correction with a free joint
    ({}, [("set", "omega1", NAN), ("step", 1e-3), ("set", "omega1", 0.0), ("step", 1e-3)]),
    ({"joint1_motion": 1}, [("set", "alpha1", INF), ("step", 1e-3), ("set", "alpha1", 2.0), ("set", "omega1", 0.5),
                            ("step", 1e-3)]),
    ({"joint1_motion": 2}, [("step", 1e-3)]),
    ({"EI3": 1e-310}, [("step", 1e-3)]),  # > 0 but below the declared min (DBL_MIN)
    # a 0.9 rad joint kick in 1 ms: the envelope warning, once
    ({}, [("set", "theta1", 0.9), ("step", 1e-3), ("set", "theta1", 1.8), ("step", 1e-3), ("step", 1e-3),
          ("step", 0.1), ("step", 0.1)]),
    ({}, [("set", "theta2", HI2), ("step", 1e-3), ("set", "theta2", math.nextafter(HI2, 4.0)), ("step", 1e-3),
          ("set", "theta2", LO2), ("step", 1e-3), ("set", "theta2", math.nextafter(LO2, 0.0)), ("step", 1e-3)]),
]


def _play(fmu, start, actions):
    """Statuses of every action and the FMU's log (status, message)."""
    from fmpy.fmi2 import fmi2OK

    out = []
    with Slave(fmu, start_values=start) as s:
        out += s.init_statuses
        t = 0.0
        for act in actions:
            status = fmi2OK
            try:
                if act[0] == "set":
                    s.set(**{act[1]: act[2]})
                elif act[0] == "getreal":
                    try:
                        v = s.fmu.getReal([s.vr(act[1])])[0]
                    except FMICallException:  # the native FMU: fmi2Error (its value NaN)
                        v = float("nan")
                        out.append(("value", repr(v)))
                        raise
                    out.append(("value", repr(v)))
                else:
                    s.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=act[1])
                    t += act[1]
            except FMICallException as exc:
                status = exc.status
            out.append((act[0], status))
        outputs = np.array(s.get(*OUTPUTS[:N_MODAL + 2]))
        return out, [(st, m) for st, _, m in s.messages], outputs


@pytest.mark.parametrize("case", range(len(BAD)))
def test_bad_input_is_handled_exactly_as_by_the_pythonfmu_fmu(nat, pyfmu, case):
    start, actions = BAD[case]
    res_p, log_p, y_p = _play(pyfmu, start, actions)
    res_n, log_n, y_n = _play(nat, start, actions)
    assert res_n == res_p  # the same status from every call (the pythonfmu FMU's through fmu.guard)
    assert log_n == log_p
    # 1e-8: case 27 kicks the arm with a 900 rad/s rate jump (round-off grows with it)
    np.testing.assert_allclose(y_n, y_p, rtol=1e-8, atol=1e-15)
    assert np.isfinite(y_n).all()  # never NaN, also without a model
    assert any(st >= 1 for st, _ in log_n)  # something was reported


def test_the_shipped_sources_compile_with_their_cmakelists(nat, tmp_path):
    """What a user does on another platform: cmake on sources/, then the library runs in the C host."""
    src = tmp_path / "fmu"
    with zipfile.ZipFile(nat) as zf:
        zf.extractall(src)
    build = tmp_path / "build"
    for cmd in (["cmake", "-S", str(src / "sources"), "-B", str(build), "-DCMAKE_BUILD_TYPE=Release"],
                ["cmake", "--build", str(build), "-j", "1"]):
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stdout + proc.stderr
    lib = build / f"{MODEL_NAME}.so"
    V = read_variables(nat)
    steps = np.tile([0.0, R(90), R(30), 1.0, 0.0, 0.0, 0.0], (40, 1))
    steps[:, 0] = np.linspace(0.0, 0.04, 40)
    cmds = host_script(V, start_values={}, inputs=INPUTS, outputs=OUTPUTS, steps=steps)
    mine, shipped = run_c_host(cmds, library=lib), run_c_host(cmds)
    assert mine["returncode"] == 0 and mine["libpython"] is False
    np.testing.assert_allclose(mine["rows"], shipped["rows"], rtol=1e-12, atol=1e-300)
    shutil.rmtree(build, ignore_errors=True)


def test_simulate_fmu_and_libcosim_survive_bad_input(nat):
    from fmpy import simulate_fmu

    logs = []
    with pytest.raises(FMICallException, match="fmi2SetReal failed with status 3"):  # refused at set
        simulate_fmu(str(nat), stop_time=0.1, start_values={"EI2": -1.0}, debug_logging=False,
                     logger=lambda env, inst, status, cat, msg: logs.append((status, msg.decode())))
    # the message reaches the logger although logging is off
    assert any(st == 3 and "EI2 = -1.0 N.m2 is not allowed: it must be > 0" in m for st, m in logs), logs
    assert np.isfinite(simulate_fmu(str(nat), stop_time=0.01)["f1"]).all()  # the host carries on
    table = input_table([0.0, 0.005, 0.005, 1.0], tau1=[0.0, 0.0, NAN, NAN])
    with pytest.raises(RuntimeError, match="libcosim step"):
        RUNNERS["libcosim"](nat, start_values={}, dt=1e-3, n_steps=10, outputs=["f1"], table=table)
    _, Y = RUNNERS["libcosim"](nat, start_values={}, dt=1e-3, n_steps=3, outputs=["f1"])
    assert np.isfinite(Y[1:]).all()


def test_a_discarded_step_asks_the_host_to_terminate_like_the_pythonfmu_fmu(nat, pyfmu):
    """fmi2Terminated after a discard (fmpy's simulate_fmu stops on it) and the last successful time."""
    from fmpy.fmi2 import fmi2LastSuccessfulTime, fmi2Terminated

    seen = []
    for fmu in (pyfmu, nat):
        with Slave(fmu) as s:
            s.step(1e-3)
            ok = (s.fmu.getBooleanStatus(fmi2Terminated), s.fmu.getRealStatus(fmi2LastSuccessfulTime))
            s.set(theta3=9.0)
            with pytest.raises(FMICallException):
                s.step(1e-3)
            seen.append((ok, s.fmu.getBooleanStatus(fmi2Terminated), s.fmu.getRealStatus(fmi2LastSuccessfulTime)))
    assert seen[1] == seen[0] == ((False, 1e-3), True, 1e-3)


# ---------------------------------------------------------------- theta1 input derivatives (native only)

def _pwl_theta1(dt, n_steps, every, seed):
    """A piecewise-linear theta1 with random slopes, kinks every `every` steps (at communication points)."""
    rng = np.random.default_rng(seed)
    tb = np.arange(0, n_steps + every, every) * dt  # the same floats as fmpy's time grid (k * dt)
    slopes = rng.uniform(-0.6, 0.6, tb.size - 1)
    th = np.concatenate([[0.0], np.cumsum(slopes * np.diff(tb))])
    return tb, th, slopes


def _exact_pwl_response(model, tb, slopes, zeta, t):
    """Independent reference: the modal outputs C q(t) of the arm (relative to the rigidly turning reference)
    under the piecewise-linear theta1, whose acceleration is the impulse train sum_i ds_i delta(t - t_i):
    q_j(t) = sum_i ds_i B_j,alpha1 h_j(t - t_i), h the damped oscillator's impulse response (modal/ B, C)."""
    ds = np.diff(np.concatenate([[0.0], slopes]))  # rate jumps at tb[:-1], from rest
    w = model.omega
    wd = w * math.sqrt(1.0 - zeta**2)
    b = model.B[:, 2]
    q = np.zeros((t.size, w.size))
    for ti, d in zip(tb[:-1], ds):
        tau = t - ti
        on = tau > 0
        h = np.exp(-zeta * w[None, :] * tau[on, None]) * np.sin(wd[None, :] * tau[on, None]) / wd[None, :]
        q[on] += d * b[None, :] * h
    return q @ model.C.T


@pytest.mark.parametrize("joint", [Clamped(), PinnedSpring(K1=100.0)])
def test_input_derivatives_give_the_exact_response_to_a_piecewise_linear_theta1(nat, joint):
    """An FMU2Slave loop that sets theta1 and its rate over the coming step (order 1): every kink is applied at its
    time, so the modal outputs are the exact response to the piecewise-linear theta1 at every communication point
    (the samples mode learns each kink one step late). theta1_joint is theta1 plus the elastic joint angle."""
    dt, n, zeta = 1e-3, 400, 0.02
    tb, th, slopes = _pwl_theta1(dt, n, 10, 1)
    th2, th3 = R(90), R(30)
    sv = {"joint": int(isinstance(joint, PinnedSpring)), "damping_ratio": zeta, "theta2": th2, "theta3": th3}
    model = ModalModel(solve_modes(P, theta2=th2, theta3=th3, joint=joint, n_modes=4))
    t = np.arange(n + 1) * dt
    Y = np.empty((n + 1, len(OUTPUTS)))
    with Slave(nat, start_values=sv) as s:
        vr, ovr = s.vr("theta1"), [s.vr(o) for o in OUTPUTS]
        Y[0] = s.fmu.getReal(ovr)
        for k in range(n):
            i = min(k // 10, slopes.size - 1)
            s.fmu.setReal([vr], [th[i] + slopes[i] * (t[k] - tb[i])])
            s.fmu.setRealInputDerivatives([vr], [1], [slopes[i]])
            s.fmu.doStep(t[k], dt)
            Y[k + 1] = s.fmu.getReal(ovr)
        assert s.errors() == []
    ref = _exact_pwl_response(model, tb, slopes, zeta, t)
    scale = _range_scale(ref)
    assert np.all(np.abs(Y[:, :N_MODAL] - ref) <= 1e-9 * scale + 1e-300), np.abs(Y[:, :N_MODAL] - ref).max(axis=0) / scale
    theta_ref = np.interp(t, tb, th)
    j = OUTPUTS.index("theta1_joint")
    np.testing.assert_allclose(Y[:, j], theta_ref + ref[:, 1], rtol=0, atol=1e-12)


@pytest.fixture
def fmpy_input_derivatives(monkeypatch):
    """fmpy's Input keeps its input derivatives in a buffer of 9 values whatever the number of continuous inputs
    (fmpy 0.3.x: `derivatives=(value_type * 9)()`), so `set_input_derivatives=True` fails for any other count:
    size the buffer to the inputs."""
    import fmpy.simulation as sim

    orig = sim.Input.__init__

    def init(self, fmu, modelDescription, signals, set_input_derivatives=False):
        orig(self, fmu, modelDescription, signals, set_input_derivatives)
        if signals is not None:
            self.continuous = [c._replace(derivatives=(type(c.values)._type_ * len(c.vrs))()) for c in self.continuous]

    monkeypatch.setattr(sim.Input, "__init__", init)


@pytest.mark.parametrize("joint", [Clamped(), PinnedSpring(K1=100.0)])
def test_simulate_fmu_with_input_derivatives_is_the_exact_response_one_step_late(nat, joint, fmpy_input_derivatives):
    """fmpy's simulate_fmu(set_input_derivatives=True) gives at a table point the slope of the interval ending
    there (and 0 at the start): the FMU then sees every kink one step late, exactly, so its modal outputs are the
    exact response to the piecewise-linear theta1 table delayed by one step, y(t_k) = Y(t_(k-1)) (Y: the
    independent modal superposition above); without derivatives (samples) it differs."""
    from fmpy import simulate_fmu

    dt, n, zeta = 1e-3, 400, 0.02
    tb, th, slopes = _pwl_theta1(dt, n, 10, 2)
    th2, th3 = R(80), R(20)
    sv = {"joint": int(isinstance(joint, PinnedSpring)), "damping_ratio": zeta, "theta2": th2, "theta3": th3}
    model = ModalModel(solve_modes(P, theta2=th2, theta3=th3, joint=joint, n_modes=4))
    table = input_table(tb, theta1=th)
    out = OUTPUTS[:N_MODAL]
    kw = dict(start_values=sv, input=table, output=out, output_interval=dt, stop_time=n * dt)
    r = simulate_fmu(str(nat), set_input_derivatives=True, **kw)
    Y = np.stack([r[o] for o in out], axis=1)
    ref = _exact_pwl_response(model, tb, slopes, zeta, np.asarray(r["time"]) - dt)
    scale = _range_scale(ref)
    assert Y.shape[0] == n + 1 and scale.max() > 0
    assert np.all(np.abs(Y - ref) <= 1e-9 * scale + 1e-300), np.abs(Y - ref).max(axis=0) / scale
    rs = simulate_fmu(str(nat), **kw)  # samples: the kinks' effect arrives otherwise
    Ys = np.stack([rs[o] for o in out], axis=1)
    assert np.abs(Ys - ref).max(axis=0)[0] > 1e-3 * scale[0]


def test_input_derivatives_bad_calls_are_errors_naming_the_value(nat):
    from fmpy.fmi2 import fmi2Error

    with Slave(nat) as s:
        vr = s.vr("theta1")
        for vrs, order, value, words in (([vr], [3], [0.1], "order = 3 of the derivative of theta1 is out of range"),
                                         ([vr], [1], [NAN], "derivative of order 1 of theta1 = nan rad/s is out of range"),
                                         ([s.vr("f1")], [1], [0.1], "f1 is not an input")):
            with pytest.raises(FMICallException) as exc:
                s.fmu.setRealInputDerivatives(vrs, order, value)
            assert exc.value.status == fmi2Error
            assert any(words in m for _, _, m in s.messages), (words, s.messages)
        s.fmu.setRealInputDerivatives([s.vr("tau1")], [1], [5.0])  # accepted, not used (held samples)
        s.step(1e-3)
        assert np.isfinite(s.get(*OUTPUTS)).all()
