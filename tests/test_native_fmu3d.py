"""FlexArm3DNative (the C port of FlexArm3D, FMI 2.0) against the pythonfmu FlexArm3D: every output of a coordinated
3-joint move with torques, a 3-D tip force and gravity, of rates mode and of joint 1 spinning while theta3 moves (the
coupled step); fmpy validation; the model description = the pythonfmu FMU's; the strict statuses of the new
variables with the pythonfmu FMU's messages; FMU state round trips; the win64 DLL under wine.
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2Discard, fmi2Error, fmi2OK
from fmpy.validation import validate_fmu

from fmu import variables3d as v3
from fmu.native.build import FMU_FILENAME_3D, MODEL_NAME_3D, fmu_platforms
from fmu.native.testing import native_fmu3d
from fmu.driver import Slave

NAN, INF = float("nan"), float("inf")
OUT = list(v3.OUTPUTS) + ["energy"]
TOL = 1e-9  # of each output's range over the run


@pytest.fixture(scope="module")
def native():
    return native_fmu3d()


@pytest.fixture(scope="module")
def python3d():
    from fmu.build import build_fmu

    tmp = tempfile.mkdtemp(prefix="flexarm_fmu3d_native_test_")
    try:
        yield build_fmu(tmp, model="3d")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


@pytest.fixture(scope="module")
def unzipped(native, python3d, tmp_path_factory):
    from fmpy import extract

    return (extract(str(native), str(tmp_path_factory.mktemp("native3d"))),
            extract(str(python3d), str(tmp_path_factory.mktemp("python3d"))))


def _cyclo(t, T, A):
    s = min(max(t / T, 0.0), 1.0)
    return A * (s - math.sin(2 * math.pi * s) / (2 * math.pi))


def _cyclo_rate(t, T, A):
    return A / T * (1 - math.cos(2 * math.pi * t / T)) if 0.0 <= t < T else 0.0


def _cyclo_acc(t, T, A):
    return A / T**2 * 2 * math.pi * math.sin(2 * math.pi * t / T) if 0.0 <= t < T else 0.0


def _rows(n, dt, *, moves, T, rates, spin=0.0):
    """Input rows at each step's start: cycloidal joint moves (name: (start, amplitude)), torque pulses, a 3-D tip
    force; with spin, theta1 also turns at that constant rate."""
    rows = []
    for k in range(n):
        t = k * dt
        r = {name: a + _cyclo(t, T, A) for name, (a, A) in moves.items()}
        r["theta1"] += spin * t
        r.update(tau1=0.5 if 0.05 <= t < 0.1 else 0.0, tau2=1.0 if 0.1 <= t < 0.15 else 0.0,
                 tau3=-0.4 if 0.12 <= t < 0.2 else 0.0, tip_force_x=0.3 if t >= 0.2 else 0.0,
                 tip_force_y=-0.2 if t >= 0.25 else 0.0, tip_force_z=0.5 * math.sin(20 * t))
        for j, name in ((1, "theta1"), (2, "theta2"), (3, "theta3")):
            A = moves[name][1]
            r[f"omega{j}"] = (_cyclo_rate(t, T, A) + (spin if j == 1 else 0.0)) if rates else 0.0
            r[f"alpha{j}"] = _cyclo_acc(t, T, A) if rates else 0.0
        rows.append(r)
    return rows


def _run(fmu, start, rows, dt, unzipdir=None):
    start = dict(start)
    start.update({k: rows[0][k] for k in v3.INPUTS})
    with Slave(fmu, start, unzipdir=unzipdir) as s:
        assert all(st == fmi2OK for _, st in s.init_statuses), s.init_statuses
        ivr = [s.vr(n) for n in v3.INPUTS]
        ovr = [s.vr(n) for n in OUT]
        Y = [s.fmu.getReal(ovr)]
        for k, r in enumerate(rows):
            s.fmu.setReal(ivr, [r[n] for n in v3.INPUTS])
            s.fmu.doStep(currentCommunicationPoint=k * dt, communicationStepSize=dt)
            Y.append(s.fmu.getReal(ovr))
        return np.array(Y), [m for st, _, m in s.messages if st >= 1]


def _agreement(Y, ref):
    """Largest |native - python| over the run, per output, relative to the python output's range (its magnitude
    where it is constant to 1e-9 of it, 1 where it is 0)."""
    rng = np.ptp(ref, axis=0)
    big = np.abs(ref).max(axis=0)
    scale = np.where(rng > 1e-9 * big, rng, big)
    scale = np.where(scale > 0, scale, 1.0)
    return np.abs(Y - ref).max(axis=0) / scale


CASES = {
    # (a) coordinated 3-joint move in samples mode with torques, a 3-D tip force and gravity
    "samples_gravity": ({"joint1": 1, "K1": 100.0, "joint2": 1, "K2": 300.0, "joint3": 1, "K3": 150.0,
                         "gravity": True, "gravity_stiffness": False, "n_modes": 5, "n_modes_vertical": 5, "damping_ratio": 0.02},
                        dict(moves={"theta1": (0.3, 0.2), "theta2": (1.2, 0.15), "theta3": (0.5, -0.2)}, T=0.25,
                             rates=False)),
    # (b) rates mode
    "rates": ({"joint1": 1, "K1": 150.0, "joint2": 1, "K2": 200.0, "joint3": 0, "joint_motion": 1,
               "damping_ratio": 0.01, "n_modes": 4, "n_modes_vertical": 3, "torsion": False},
              dict(moves={"theta1": (0.3, 0.4), "theta2": (1.3, -0.2), "theta3": (0.5, 0.3)}, T=0.3, rates=True)),
    # (c) joint 1 spinning at 1 rad/s while theta3 moves: the coupled step (inter-plane Coriolis, centrifugal, frame)
    "spin": ({"joint1": 0, "joint2": 1, "K2": 300.0, "joint3": 1, "K3": 100.0, "damping_ratio": 0.005,
              "n_modes": 4, "n_modes_vertical": 4},
             dict(moves={"theta1": (0.0, 0.0), "theta2": (math.pi / 2, 0.0), "theta3": (0.3, 0.6)}, T=0.4,
                  rates=False, spin=1.0)),
}


@pytest.mark.parametrize("case", list(CASES))
def test_native_equals_pythonfmu_on_every_output(native, python3d, unzipped, case):
    start, kw = CASES[case]
    dt, n = 1e-3, 500
    rows = _rows(n, dt, **kw)
    Y, msg_native = _run(native, start, rows, dt, unzipped[0])
    ref, msg_python = _run(python3d, start, rows, dt, unzipped[1])
    err = _agreement(Y, ref)
    worst = int(np.argmax(err))
    print(f"{case}: max |native - pythonfmu| / range = {err.max():.3g} ({OUT[worst]})")
    assert err.max() <= TOL, (OUT[worst], err[worst])
    assert msg_native == msg_python  # the same warnings (e.g. the envelope), in the same order
    y = dict(zip(OUT, ref.T))
    for name in ("tip_horizontal", "tip_outward", "tip_vertical", "strain_link2_h", "strain_link2_v", "f1", "fv1"):
        assert np.ptp(y[name]) > 0, name  # the run exercises both planes and the moving configuration
    if case == "samples_gravity":
        assert y["sag_z"][0] < -0.01
    if case == "spin":
        assert y["theta1_joint"][-1] == pytest.approx(0.5, abs=1e-12)


def test_validation_is_clean_and_the_fmu_has_linux64(native):
    assert native.name == FMU_FILENAME_3D
    assert validate_fmu(str(native)) == []
    assert "linux64" in fmu_platforms(native)


def test_model_description_equals_the_pythonfmus(native, python3d):
    a, b = read_model_description(str(native)), read_model_description(str(python3d))
    assert a.coSimulation.modelIdentifier == MODEL_NAME_3D and a.fmiVersion == "2.0"
    assert a.coSimulation.canGetAndSetFMUstate and a.coSimulation.canSerializeFMUstate
    attrs = ("name", "valueReference", "causality", "variability", "initial", "type", "start", "min", "max",
             "unit", "description")
    va = [tuple(getattr(v, k) for k in attrs) for v in a.modelVariables]
    vb = [tuple(getattr(v, k) for k in attrs) for v in b.modelVariables]
    assert va == vb
    assert [u.variable.name for u in a.outputs] == [u.variable.name for u in b.outputs]
    assert [v.name for v in a.modelVariables] == [t.name for t in v3.variable_table()]


def test_the_cli_builds_the_native_3d_fmu(tmp_path, capsys):
    from fmu.cli import run

    class Args:
        out = str(tmp_path)
        native = True
        fmi = 2
        model = "3d"

    assert run(Args()) == 0
    assert (tmp_path / FMU_FILENAME_3D).is_file()  # --fmi 3: tests/test_native_fmi3d.py


# --- statuses -------------------------------------------------------------------------------------------------
REFUSED = [("joint1", 2), ("joint2", 2), ("joint3", -1), ("joint_motion", 2), ("n_modes_vertical", 0),
           ("n_modes_vertical", 31), ("K2", -1.0), ("K2", NAN), ("K2", 2e12), ("K3", INF), ("g", -1.0), ("g", NAN),
           ("EI2v", -1.0), ("EI3v", NAN), ("EA2", 0.0), ("EA3", -1.0), ("Icv", -1.0), ("Itipv", -1e-9),
           ("J2", NAN), ("J3", -1.0), ("K1", -1.0), ("L2", 0.0), ("damping_ratio", 10.5)]


def _errors(s):
    return [m for st, _, m in s.messages if st >= 2]


@pytest.mark.parametrize("name, value", REFUSED)
def test_a_bad_parameter_is_fmi2error_at_its_set_with_the_pythonfmus_message(native, python3d, unzipped, name,
                                                                              value):
    with Slave(native, {name: value}, unzipdir=unzipped[0]) as s, \
            Slave(python3d, {name: value}, unzipdir=unzipped[1]) as p:
        st = dict(s.init_statuses)
        assert st[f"set {name}"] == fmi2Error and st["exitInitializationMode"] == fmi2Error
        assert _errors(s) == _errors(p) and _errors(s), (s.messages, p.messages)
        assert not (isinstance(value, float) and math.isnan(s.get(name)))  # the value was not stored
        for _ in range(2):
            with pytest.raises(FMICallException) as exc:
                s.step(1e-3)
            assert exc.value.status == fmi2Discard
        assert all(math.isfinite(x) for x in s.get(*OUT))


@pytest.mark.parametrize("sv", [{"gravity": True, "joint2": 1, "K2": 0.0}, {"gravity": True, "K1": 0.0},
                                {"L3": 0.04}, {"Jc0": 0.0, "Jc_sin2": -1e-3}])
def test_a_combination_wrong_only_at_exit_initialization_is_fmi2error_there(native, python3d, unzipped, sv):
    with Slave(native, sv, unzipdir=unzipped[0]) as s, Slave(python3d, sv, unzipdir=unzipped[1]) as p:
        st = s.init_statuses
        assert all(x == fmi2OK for _, x in st[:-1]) and st[-1] == ("exitInitializationMode", fmi2Error)
        assert _errors(s) and any("bad parameter" in m for m in _errors(s))
        if "Jc_sin2" not in sv:  # ArmParameters' own wording of Jc0 + Jc_sin2 >= 0 differs from the C solver's
            assert _errors(s) == _errors(p), (s.messages, p.messages)
        with pytest.raises(FMICallException) as exc:
            s.step(1e-3)
        assert exc.value.status == fmi2Discard
        assert all(math.isfinite(x) for x in s.get(*OUT))


@pytest.mark.parametrize("name, value", [("theta2", NAN), ("theta3", 3.2), ("tau2", INF), ("tip_force_z", NAN),
                                         ("omega2", NAN), ("alpha3", INF), ("theta2", 1e-4)])
def test_a_bad_input_is_logged_at_once_and_the_next_step_discarded(native, python3d, unzipped, name, value):
    res = []
    for fmu, udir in ((native, unzipped[0]), (python3d, unzipped[1])):
        with Slave(fmu, {"joint_motion": 1}, unzipdir=udir) as s:
            s.step(1e-3)
            good, before = s.get(name), s.get(*OUT)
            s.set(**{name: value})  # accepted by the set (an input), logged at once
            with pytest.raises(FMICallException) as exc:
                s.step(1e-3)
            assert exc.value.status == fmi2Discard
            assert s.get(*OUT) == before and all(math.isfinite(x) for x in before)
            s.set(**{name: good})
            s.step(1e-3)
            res.append((_errors(s), s.get(*OUT)))
    assert res[0][0] == res[1][0] and res[0][0] and repr(value) in res[0][0][0]
    assert np.allclose(res[0][1], res[1][1], rtol=1e-9, atol=1e-15)


def test_fixed_and_tunable_parameters_during_the_run(native, python3d, unzipped):
    logs = []
    for fmu, udir in ((native, unzipped[0]), (python3d, unzipped[1])):
        with Slave(fmu, unzipdir=udir) as s:
            s.step(1e-3)
            for name, value in (("K2", 50.0), ("gravity", True), ("n_modes_vertical", 6), ("K1", 10.0)):
                with pytest.raises(FMICallException) as exc:  # both (the pythonfmu FMU through fmu.guard)
                    s.set(**{name: value})
                assert exc.value.status == fmi2Error
                with pytest.raises(FMICallException) as exc:
                    s.step(1e-3)
                assert exc.value.status == fmi2Discard
                s.step(1e-3)  # once only
            s.set(damping_ratio=0.3)  # tunable
            s.step(1e-3)
            with pytest.raises(FMICallException):
                s.set(damping_ratio=-1.0)
            with pytest.raises(FMICallException):
                s.step(1e-3)
            s.step(1e-3)
            assert s.get("damping_ratio") == 0.3
            logs.append((_errors(s), s.get(*OUT)))
    assert logs[0][0] == logs[1][0]
    assert np.allclose(logs[0][1], logs[1][1], rtol=1e-9, atol=1e-15)


# --- FMU state ------------------------------------------------------------------------------------------------
def _drive(s, n, k0=0):
    out = []
    for k in range(k0, k0 + n):
        t = k * 1e-3
        s.set(theta1=0.1 * math.sin(3 * t) + 0.5 * t, theta2=1.2 + 0.05 * math.sin(2 * t), theta3=0.5 - 0.1 * t,
              tau2=0.5 if k % 200 < 20 else 0.0, tau3=0.2 if k % 150 < 10 else 0.0, tip_force_y=0.1)
        s.step(1e-3)
        out.append(s.get(*OUT))
    return np.array(out)


def test_state_round_trips_are_bit_exact(native, unzipped):
    with Slave(native, {"damping_ratio": 0.01, "gravity": True, "gravity_stiffness": False, "K2": 300.0},
               unzipdir=unzipped[0]) as s:
        _drive(s, 300)
        st = s.fmu.getFMUstate()
        t_saved = s.time
        a = _drive(s, 300, 300)
        s.fmu.setFMUstate(st)
        s.time = t_saved
        b = _drive(s, 300, 300)
        blob = s.fmu.serializeFMUstate(st)
        s.fmu.freeFMUstate(st)
        with Slave(native, unzipdir=unzipped[0], instance_name="fresh") as fresh:
            fresh.fmu.setFMUstate(fresh.fmu.deSerializeFMUstate(blob))
            fresh.time = t_saved
            assert fresh.get("K2") == 300.0 and fresh.get("gravity") == 1  # parameters travel with the state
            c = _drive(fresh, 300, 300)
        assert s.errors() == []
    assert np.array_equal(a, b) and np.array_equal(a, c)
    assert np.abs(a[:, OUT.index("tip_horizontal")]).max() > 0 and np.abs(a[:, OUT.index("tip_vertical")]).max() > 0


# --- win64 ----------------------------------------------------------------------------------------------------
def test_wine_runs_the_win64_dll_like_the_linux64_binary(native, unzipped):
    from fmu.native.testing import host_script, run_c_host, run_wine_host, wine_available
    from fmu.driver import read_variables

    if not wine_available():
        if os.environ.get("FLEXARM_CI"):
            raise RuntimeError("FLEXARM_CI is set but x86_64-w64-mingw32-gcc or wine is missing")
        pytest.skip("mingw-w64 or wine not installed (apt-get install gcc-mingw-w64-x86-64 wine wine64)")
    assert fmu_platforms(native) == ["linux64", "win64"]
    udir = unzipped[0]
    start, kw = CASES["spin"]
    dt, n = 1e-3, 300
    rows = _rows(n, dt, **kw)
    V = read_variables(native)
    steps = np.array([[r[k] for k in v3.INPUTS] for r in rows[1:]])
    start = dict(start, gravity=True, gravity_stiffness=False, **{k: rows[0][k] for k in v3.INPUTS})
    cmds = host_script(V, start_values=start, inputs=list(v3.INPUTS), outputs=OUT, steps=steps)
    lin = run_c_host(cmds, library=f"{udir}/binaries/linux64/{MODEL_NAME_3D}.so", unzipdir=udir)
    win = run_wine_host(cmds, library=f"{udir}/binaries/win64/{MODEL_NAME_3D}.dll", unzipdir=udir)
    assert lin["returncode"] == 0 and win["returncode"] == 0, (lin["stderr"], win["stderr"])
    a, b = lin["rows"][:, 1:], win["rows"][:, 1:]
    assert a.shape == (n, len(OUT)) and b.shape == a.shape and not lin["status"] and not win["status"]
    err = _agreement(b, a)
    assert err.max() <= 1e-12, (OUT[int(np.argmax(err))], err.max())
