"""The FMI 3.0 variant of the native FMU (FlexArmHorizontalNative3.fmu): the same variables from the same table,
validated by fmpy, simulated by fmpy's FMI 3.0 support with the same results as the FMI 2.0 FMU (to 1e-12 of
each output's range; the C code below the interface is the same), fmi3DoStep's flags, statuses and messages,
FMU state."""

import math
import zipfile

import numpy as np
import pytest

from fmu import variables as _vars
from fmu.native.build import FMU_FILENAME3, MODEL_NAME3, cross_compiler, fmu_platforms
from fmu.native.testing import Slave3, native_fmu, native_fmu3
from fmu.driver import Slave

R = math.radians
INPUTS = list(_vars.INPUTS)
OUTPUTS = list(_vars.OUTPUTS) + ["energy"]
TYPES3 = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean"}


@pytest.fixture(scope="module")
def fmu3():
    return native_fmu3()


@pytest.fixture(scope="module")
def fmu2():
    return native_fmu()


def _scenario(kind, n=600, dt=1e-3):
    t = np.arange(1, n + 1) * dt
    u = np.zeros((n, len(INPUTS)))
    u[:, 1], u[:, 2] = R(90), R(30)
    if kind == "pulse":  # a 1 N m joint-torque pulse of 50 ms, then free vibration
        u[:, 3] = np.where((t > 0.1) & (t <= 0.15), 1.0, 0.0)
    elif kind == "moving":  # theta2 and theta3 move (the grid), a torque and a tip force
        u[:, 1] = R(90) + R(25) * np.sin(2 * np.pi * 1.3 * t)
        u[:, 2] = R(30) + R(60) * (1 - np.cos(2 * np.pi * 0.8 * t)) / 2
        u[:, 3] = 0.5 * np.sin(2 * np.pi * 3.0 * t)
        u[:, 4] = 0.2 * np.cos(2 * np.pi * 5.0 * t)
    elif kind == "slew":  # a cycloidal 0.6 rad theta1 slew in 0.3 s
        s = np.clip(t / 0.3, 0.0, 1.0)
        u[:, 0] = 0.6 * (s - np.sin(2 * np.pi * s) / (2 * np.pi))
    return u


def _run(slave, u, dts):
    rows = [slave.get(*OUTPUTS)]
    for row, h in zip(u, dts):
        slave.set(**dict(zip(INPUTS, row)))
        slave.step(h)
        rows.append(slave.get(*OUTPUTS))
    return np.array(rows)


def _rel_err(a, b):
    rng = np.ptp(b, axis=0)
    scale = np.where(rng > 0, rng, 1.0)
    return (np.abs(a - b) / scale).max(axis=0), rng


def test_build_contains_one_fmi3_model_description_and_its_binaries(fmu3):
    assert fmu3.name == FMU_FILENAME3
    names = zipfile.ZipFile(fmu3).namelist()
    assert "modelDescription.xml" in names and "sources/buildDescription.xml" in names
    expected = ["x86_64-linux"] + (["x86_64-windows"] if cross_compiler() else [])
    assert fmu_platforms(fmu3) == expected
    assert f"binaries/x86_64-linux/{MODEL_NAME3}.so" in names


def test_fmpy_validates_the_fmi3_fmu(fmu3):
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(fmu3)) == []


def test_the_variables_are_the_fmi2_fmus_from_the_same_table(fmu2, fmu3):
    from fmpy import read_model_description

    md2, md3 = read_model_description(str(fmu2)), read_model_description(str(fmu3))
    assert md3.fmiVersion == "3.0" and md3.coSimulation.modelIdentifier == MODEL_NAME3
    v2 = {v.name: v for v in md2.modelVariables}
    v3 = {v.name: v for v in md3.modelVariables}
    assert v3["time"].causality == "independent" and v3["time"].type == "Float64"
    assert set(v3) - {"time"} == set(v2) and len(v2) == len(_vars.variable_table())
    for name, a in v2.items():
        b = v3[name]
        assert b.type == TYPES3[a.type], name
        for attr in ("valueReference", "causality", "variability", "initial", "description", "unit",
                     "min", "max"):
            assert getattr(b, attr) == getattr(a, attr), (name, attr, getattr(a, attr), getattr(b, attr))
        sa, sb = a.start, b.start
        if a.type == "Real" and sa is not None:
            assert float(sb) == float(sa), name
        elif a.type == "Boolean" and sa is not None:
            assert str(sb).lower() == str(sa).lower(), name
        else:
            assert sb == sa, name
    outs = [v.name for v in md3.modelVariables if v.causality == "output"]
    assert [u.variable.name for u in md3.outputs] == outs == list(_vars.OUTPUTS)
    assert [u.variable.name for u in md3.initialUnknowns] == outs
    assert {v.unit for v in md3.modelVariables if v.unit} <= {u.name for u in md3.unitDefinitions}
    assert md3.coSimulation.canGetAndSetFMUstate and md3.coSimulation.canSerializeFMUstate


@pytest.mark.parametrize("kind, start", [("pulse", {"damping_ratio": 0.01}),
                                         ("moving", {"damping_ratio": 0.02, "n_modes": 6}),
                                         ("slew", {"joint": 0}),
                                         ("slew", {"K1": 300.0, "root_twist": True, "theta1": 0.0})])
def test_fmi3_loop_matches_the_fmi2_fmu(fmu2, fmu3, kind, start):
    u = _scenario(kind)
    dts = np.full(len(u), 1e-3)
    with Slave(fmu2, start) as s2, Slave3(fmu3, start) as s3:
        y2, y3 = _run(s2, u, dts), _run(s3, u, dts)
        assert s3.last_flags == (False, False, False, s3.time)
        assert s3.time == pytest.approx(0.6, abs=1e-12)
        assert s3.errors() == s2.errors() == []
    err, rng = _rel_err(y3, y2)
    assert (rng[[0, 2, 3, 4, 5, 6]] > 0).all()  # a real response
    assert np.isfinite(y3).all() and err.max() <= 1e-12, dict(zip(OUTPUTS, err))
    print(f"{kind}: max |FMI 3 - FMI 2| / range = {err.max():.2e}")


def test_changing_step_sizes_match_the_fmi2_fmu(fmu2, fmu3):
    rng_ = np.random.default_rng(11)
    dts = rng_.uniform(2e-4, 3e-3, 300)
    t = np.cumsum(dts)
    u = np.zeros((len(t), len(INPUTS)))
    u[:, 1] = R(90) + R(20) * np.sin(2 * np.pi * 1.1 * t)
    u[:, 2] = R(40) * np.cos(2 * np.pi * 0.7 * t)
    u[:, 3] = np.where((t > 0.05) & (t < 0.1), 1.0, 0.0)
    with Slave(fmu2, {"damping_ratio": 0.01}) as s2, Slave3(fmu3, {"damping_ratio": 0.01}) as s3:
        y2, y3 = _run(s2, u, dts), _run(s3, u, dts)
        assert s3.time == pytest.approx(t[-1], rel=1e-13)
    err, _ = _rel_err(y3, y2)
    assert err.max() <= 1e-12, err


def _input_table(kind, n=600, dt=1e-3):
    t = np.arange(0, n + 1) * dt
    u = np.vstack([_scenario(kind, n, dt)[:1], _scenario(kind, n, dt)])
    u[0] = u[1] if kind != "pulse" else u[0]
    dtype = [("time", np.float64)] + [(name, np.float64) for name in INPUTS]
    table = np.zeros(len(t), dtype=dtype)
    table["time"] = t
    for k, name in enumerate(INPUTS):
        table[name] = u[:, k]
    return table


@pytest.mark.parametrize("kind", ["pulse", "moving", "slew"])
def test_fmpy_simulate_fmu_fmi3_matches_fmi2(fmu2, fmu3, kind):
    from fmpy import simulate_fmu

    inputs = _input_table(kind)
    kw = dict(stop_time=0.6, output_interval=1e-3, input=inputs, output=OUTPUTS,
              start_values={"damping_ratio": 0.02})
    r2, r3 = simulate_fmu(str(fmu2), **kw), simulate_fmu(str(fmu3), **kw)
    assert len(r3) == len(r2) == 601
    np.testing.assert_array_equal(r3["time"], r2["time"])
    y2 = np.column_stack([r2[n] for n in OUTPUTS])
    y3 = np.column_stack([r3[n] for n in OUTPUTS])
    err, rng = _rel_err(y3, y2)
    assert (rng[[0, 2, 3, 5]] > 0).all()
    assert np.isfinite(y3).all() and err.max() <= 1e-12, dict(zip(OUTPUTS, err))


def _translated(msgs):
    """FMI 2.0 messages in FMI 3.0 words (what fmi3_flexarm.c's logger does)."""
    out = []
    for m in msgs:
        m = m.replace("fmi2", "fmi3").replace("fmi3SetReal", "fmi3SetFloat64").replace("fmi3SetInteger", "fmi3SetInt32")
        out.append(m)
    return out


def test_a_bad_parameter_is_fmi3_error_at_the_set_with_the_message(fmu2, fmu3):
    from fmpy.fmi1 import FMICallException

    with Slave3(fmu3, initialize=False) as s3, Slave(fmu2, initialize=False) as s2:
        s3.fmu.enterInitializationMode()
        with pytest.raises(FMICallException) as exc:
            s3.set(L2=-1.0)
        assert exc.value.status == 3  # fmi3Error
        s2.fmu.setupExperiment()
        s2.fmu.enterInitializationMode()
        with pytest.raises(FMICallException):
            s2.set(L2=-1.0)
        e3 = s3.errors()
        assert len(e3) == 1 and "L2" in e3[0] and "-1" in e3[0], e3
        assert e3 == _translated(s2.errors())
        with pytest.raises(FMICallException) as exc:  # the instance is refused: no model, no step
            s3.fmu.exitInitializationMode()
        assert exc.value.status == 3
        with pytest.raises(FMICallException) as exc:
            s3.step(1e-3)
        assert exc.value.status == 2 and s3.last_flags[:3] == (False, True, False) and s3.time == 0.0
        assert all(np.isfinite(s3.get(*OUTPUTS)))


def test_a_combination_refused_at_exit_initialization(fmu3):
    """A gauge beyond a shortened link 2 is known only at fmi3ExitInitializationMode."""
    with Slave3(fmu3, {"L2": 0.04, "gauge_x2": 0.05}) as s3:
        assert s3.init_statuses == [("set L2", 0), ("set gauge_x2", 0), ("exitInitializationMode", 3)]
        err = s3.errors()
        assert err and any("gauge_x2" in m for m in err), err


def test_simulate_fmu_raises_on_a_bad_parameter(fmu3):
    from fmpy import simulate_fmu
    from fmpy.fmi1 import FMICallException

    with pytest.raises(FMICallException):
        simulate_fmu(str(fmu3), stop_time=0.01, start_values={"n_modes": 31})


def test_a_bad_input_discards_the_step_terminates_and_a_good_one_resumes(fmu3):
    from fmpy.fmi1 import FMICallException

    with Slave3(fmu3, {"joint": 0}) as s3:
        s3.step(1e-3)
        assert s3.last_flags == (False, False, False, 1e-3)
        s3.set(theta2=4.0)  # beyond [0, pi]
        with pytest.raises(FMICallException) as exc:
            s3.step(1e-3)
        assert exc.value.status == 2  # fmi3Discard
        assert s3.last_flags == (False, True, False, 1e-3)  # no progress, terminateSimulation
        assert any("theta2" in m and "4" in m for m in s3.errors()), s3.errors()
        s3.set(theta2=R(90))
        s3.step(1e-3)
        assert s3.last_flags == (False, False, False, 2e-3)
        with pytest.raises(FMICallException):
            s3.step(-1e-3)
        assert s3.last_flags[1] is True and s3.time == 2e-3


def test_wrong_types_and_value_references_are_errors_with_messages(fmu3):
    from fmpy.fmi1 import FMICallException

    with Slave3(fmu3) as s3:
        with pytest.raises(FMICallException):
            s3.fmu.getInt32([s3.vr("K1")])
        assert "is a Float64, not an Int32" in s3.errors()[-1]
        with pytest.raises(FMICallException):
            s3.fmu.getFloat64([10_000])
        assert "value reference 10000 does not exist" in s3.errors()[-1]
        with pytest.raises(FMICallException):
            s3.fmu.setFloat64([s3.vr("time")], [1.0])
        assert "independent variable" in s3.errors()[-1]
        with pytest.raises(FMICallException):
            s3.set(L3=2.0)  # a fixed parameter after initialization
        assert "fmi3ExitInitializationMode" in s3.errors()[-1]
        with pytest.raises(FMICallException):  # as in FMI 2.0: the next step is discarded once, with the reason
            s3.step(2e-3)
        assert s3.errors()[-1].startswith("step discarded: L3 is a fixed parameter")
        assert s3.get("time") == 0.0
        s3.step(2e-3)
        assert s3.get("time") == 2e-3
        assert s3.get("joint") == 1 and s3.get("static_correction") is True


def test_initialization_mode_outputs_equal_the_values_after_initialization(fmu3):
    with Slave3(fmu3, initialize=False) as s3:
        s3.fmu.enterInitializationMode()
        s3.set(theta3=R(60), tau1=0.5)
        during = s3.get(*OUTPUTS[:-1])
        s3.fmu.exitInitializationMode()
        after = s3.get(*OUTPUTS[:-1])
    f1 = OUTPUTS.index("f1")
    assert during == after and abs(during[0]) > 0 and during[f1] > 0  # a static tip deflection, f1 > 0


def test_fmu_state_round_trips_exactly_also_serialized_into_another_instance(fmu3):
    u = _scenario("moving", n=300)
    dts = np.full(300, 1e-3)
    with Slave3(fmu3, {"damping_ratio": 0.01}) as a, Slave3(fmu3, {"damping_ratio": 0.01}) as b:
        _run(a, u[:100], dts[:100])
        state = a.fmu.getFMUState()
        blob = a.fmu.serializeFMUState(state)
        t0 = a.time
        y1 = _run(a, u[100:], dts[100:])
        a.fmu.setFMUState(state)
        a.time = t0
        y2 = _run(a, u[100:], dts[100:])
        b.fmu.setFMUState(b.fmu.deserializeFMUState(blob))
        b.time = t0
        assert b.get("time") == pytest.approx(t0, abs=0)
        y3 = _run(b, u[100:], dts[100:])
        a.fmu.freeFMUState(state)
    np.testing.assert_array_equal(y2, y1)
    np.testing.assert_array_equal(y3, y1)


def test_build_fmu_fmi3_needs_native(tmp_path, capsys):
    import argparse

    from fmu.cli import add_arguments, run

    ap = argparse.ArgumentParser()
    add_arguments(ap)
    args = ap.parse_args(["--fmi", "3", "-o", str(tmp_path)])
    assert args.fmi == 3 and not args.native
    assert run(args) == 2 and "--fmi 3 needs --native" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())


def test_fmpy_compile_rebuilds_the_fmi3_fmu_from_its_build_description(fmu3, tmp_path):
    """sources/buildDescription.xml (FMI 3.0's list of sources): a copy without binaries, rebuilt by fmpy compile,
    validates, links libm and runs bit-identically to the shipped binary."""
    import subprocess
    import sys

    from fmpy.validation import validate_fmu

    fmu = tmp_path / fmu3.name
    with zipfile.ZipFile(fmu3) as zin, zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            if not item.filename.startswith("binaries/"):
                zout.writestr(item, zin.read(item.filename))
    proc = subprocess.run([sys.executable, "-m", "fmpy", "compile", str(fmu)], capture_output=True, text=True,
                          timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert fmu_platforms(fmu) == ["x86_64-linux"]
    assert validate_fmu(str(fmu)) == []
    with zipfile.ZipFile(fmu) as zf:
        zf.extractall(tmp_path / "u")
    dump = subprocess.run(["readelf", "-d", str(tmp_path / "u" / "binaries" / "x86_64-linux" / f"{MODEL_NAME3}.so")],
                          capture_output=True, text=True, check=True).stdout
    assert "[libm.so.6]" in dump
    u = _scenario("moving", n=300)
    dts = np.full(300, 1e-3)
    with Slave3(fmu3, {"damping_ratio": 0.01}) as a, Slave3(fmu, {"damping_ratio": 0.01}) as b:
        np.testing.assert_array_equal(_run(b, u, dts), _run(a, u, dts))


def test_a_k1_change_mid_run_matches_the_fmi2_fmu(fmu2, fmu3):
    u = _scenario("moving", n=400)
    dts = np.full(400, 1e-3)
    ys = []
    for S, f in ((Slave, fmu2), (Slave3, fmu3)):
        with S(f, {"damping_ratio": 0.01}) as s:
            y = _run(s, u[:150], dts[:150])
            s.set(K1=250.0)
            y2 = _run(s, u[150:], dts[150:])
            assert s.errors() == [] and s.get("K1") == 250.0
        ys.append(np.vstack([y, y2]))
    np.testing.assert_array_equal(ys[1], ys[0])
    assert ys[0][-1, OUTPUTS.index("f1")] != ys[0][1, OUTPUTS.index("f1")]
