"""The FMI 3.0 variant of the native 3-D FMU (FlexArm3DNative3.fmu): fmpy validates it; its variables are the FMI 2.0
FlexArm3DNative's from the same table; fmpy's FMI 3.0 loop and simulate_fmu give the FMI 2.0 FMU's outputs (to 1e-12 of
each output's range: the C code below the interface is the same) over a coordinated 3-joint move with gravity and
torques, joint 1 spinning while theta3 moves and changing step sizes; the strict statuses (fmi3Error at the set, at
exit initialization, Discard from fmi3DoStep) with the FMI 2.0 FMU's messages in FMI 3.0's words; FMU state; a copy
rebuilt by fmpy compile from its buildDescription.xml."""

from __future__ import annotations

import math
import zipfile

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from fmu import variables3d as v3
from fmu.native.build import FMU_FILENAME_3D3, MODEL_NAME_3D3, cross_compiler, fmu_platforms
from fmu.native.testing import Slave3, native_fmu3d, native_fmu3d3
from fmu.driver import Slave

INPUTS = list(v3.INPUTS)
OUT = list(v3.OUTPUTS) + ["energy"]
TYPES3 = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean"}
TOL = 1e-12  # of each output's range over the run
NAN, INF = float("nan"), float("inf")


@pytest.fixture(scope="module")
def fmu3():
    return native_fmu3d3()


@pytest.fixture(scope="module")
def fmu2():
    return native_fmu3d()


def _cyclo(t, T, A):
    s = min(max(t / T, 0.0), 1.0)
    return A * (s - math.sin(2 * math.pi * s) / (2 * math.pi))


def _rows(times, *, moves, T, spin=0.0):
    """Input rows at the given step starts: cycloidal joint moves (name: (start, amplitude)), with ``spin`` theta1
    also turning at that rate; joint-torque pulses and a 3-D tip force."""
    rows = []
    for t in times:
        r = {name: a + _cyclo(t, T, A) for name, (a, A) in moves.items()}
        r["theta1"] += spin * t
        r.update(tau1=0.5 if 0.05 <= t < 0.1 else 0.0, tau2=1.0 if 0.1 <= t < 0.15 else 0.0,
                 tau3=-0.4 if 0.12 <= t < 0.2 else 0.0, tip_force_x=0.3 if t >= 0.2 else 0.0,
                 tip_force_y=-0.2 if t >= 0.25 else 0.0, tip_force_z=0.5 * math.sin(20 * t))
        r.update({k: 0.0 for k in ("omega1", "alpha1", "omega2", "alpha2", "omega3", "alpha3")})
        rows.append(np.array([r[n] for n in INPUTS]))
    return np.array(rows)


CASES = {
    # a coordinated 3-joint move with gravity, joint torques and a 3-D tip force, three spring joints, 5 + 5 modes
    "move_gravity": ({"joint1": 1, "K1": 100.0, "joint2": 1, "K2": 300.0, "joint3": 1, "K3": 150.0,
                      "gravity": True, "gravity_stiffness": False, "n_modes": 5, "n_modes_vertical": 5, "damping_ratio": 0.02},
                     dict(moves={"theta1": (0.3, 0.2), "theta2": (1.2, 0.15), "theta3": (0.5, -0.2)}, T=0.25)),
    # joint 1 spinning at 1 rad/s while theta3 moves (the coupled step: inter-plane Coriolis, centrifugal, frames)
    "spin": ({"joint1": 0, "joint2": 1, "K2": 300.0, "joint3": 1, "K3": 100.0, "damping_ratio": 0.005,
              "n_modes": 4, "n_modes_vertical": 4},
             dict(moves={"theta1": (0.0, 0.0), "theta2": (math.pi / 2, 0.0), "theta3": (0.3, 0.6)}, T=0.4, spin=1.0)),
}


def _run(slave, u, dts, t0=0.0):
    """Set the inputs, step, read every output; ``slave`` is an FMI 2.0 ``Slave`` or an FMI 3.0 ``Slave3``."""
    rows = [slave.get(*OUT)]
    t = t0
    for row, h in zip(u, dts):
        slave.set(**dict(zip(INPUTS, row)))
        if isinstance(slave, Slave3):
            slave.step(h)
        else:
            slave.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        t += h
        rows.append(slave.get(*OUT))
    return np.array(rows)


def _rel_err(a, b):
    """Largest |a - b| per output over the run, relative to b's range (its magnitude where it is constant, 1 where
    it is 0)."""
    rng = np.ptp(b, axis=0)
    big = np.abs(b).max(axis=0)
    scale = np.where(rng > 1e-9 * big, rng, big)
    return np.abs(a - b).max(axis=0) / np.where(scale > 0, scale, 1.0), rng


def _start(case, u0):
    start, _ = CASES[case]
    return dict(start, **dict(zip(INPUTS, u0)))


# FMI 2.0 names -> FMI 3.0 names, as the FMI 3.0 layer's logger writes them (fmi3_layer.h)
_RENAME = (("fmi3SetReal", "fmi3SetFloat64"), ("fmi3GetReal", "fmi3GetFloat64"), ("fmi3SetInteger", "fmi3SetInt32"),
           ("fmi3GetInteger", "fmi3GetInt32"), ("FMUstate", "FMUState"), ("is a Real", "is a Float64"),
           ("is a Integer", "is an Int32"), ("not a Real", "not a Float64"), ("not a Integer", "not an Int32"))


def _translated(msgs):
    out = []
    for m in msgs:
        m = m.replace("fmi2", "fmi3")
        for a, b in _RENAME:
            m = m.replace(a, b)
        out.append(m)
    return out


# --- the archive and the model description ---------------------------------------------------------------------
def test_build_contains_one_fmi3_model_description_its_build_description_and_binaries(fmu3):
    assert fmu3.name == FMU_FILENAME_3D3
    names = zipfile.ZipFile(fmu3).namelist()
    assert "modelDescription.xml" in names and "sources/buildDescription.xml" in names
    assert "sources/fmi3_layer.h" in names and "sources/fmi3_rename.h" in names
    expected = ["x86_64-linux"] + (["x86_64-windows"] if cross_compiler() else [])
    assert fmu_platforms(fmu3) == expected
    assert f"binaries/x86_64-linux/{MODEL_NAME_3D3}.so" in names


def test_fmpy_validates_the_fmi3_fmu(fmu3):
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(fmu3)) == []


def test_the_variables_are_the_fmi2_3d_fmus_from_the_same_table(fmu2, fmu3):
    from fmpy import read_model_description

    md2, md3 = read_model_description(str(fmu2)), read_model_description(str(fmu3))
    assert md3.fmiVersion == "3.0" and md3.coSimulation.modelIdentifier == MODEL_NAME_3D3
    v2 = {v.name: v for v in md2.modelVariables}
    v3_ = {v.name: v for v in md3.modelVariables}
    assert v3_["time"].causality == "independent" and v3_["time"].type == "Float64"
    assert v3_["time"].valueReference == len(v2)
    assert set(v3_) - {"time"} == set(v2) and [v.name for v in md2.modelVariables] == [
        t.name for t in v3.variable_table()]
    for name, a in v2.items():
        b = v3_[name]
        assert b.type == TYPES3[a.type], name
        for attr in ("valueReference", "causality", "variability", "initial", "description", "unit", "min", "max"):
            assert getattr(b, attr) == getattr(a, attr), (name, attr, getattr(a, attr), getattr(b, attr))
        sa, sb = a.start, b.start
        if a.type == "Real" and sa is not None:
            assert float(sb) == float(sa), name
        elif a.type == "Boolean" and sa is not None:
            assert str(sb).lower() == str(sa).lower(), name
        else:
            assert sb == sa, name
    outs = [v.name for v in md3.modelVariables if v.causality == "output"]
    assert [u.variable.name for u in md3.outputs] == outs == list(v3.OUTPUTS)
    assert [u.variable.name for u in md3.initialUnknowns] == outs
    assert {v.unit for v in md3.modelVariables if v.unit} <= {u.name for u in md3.unitDefinitions}
    cs = md3.coSimulation
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate and cs.canHandleVariableCommunicationStepSize
    assert not md2.coSimulation.canInterpolateInputs  # no input derivatives in either (FMI 3.0 has none)


# --- the same outputs as the FMI 2.0 FMU -----------------------------------------------------------------------
@pytest.mark.parametrize("case", list(CASES))
def test_fmi3_loop_equals_the_fmi2_3d_fmu(fmu2, fmu3, case):
    dt, n = 1e-3, 500
    u = _rows(np.arange(n) * dt, **CASES[case][1])
    dts = np.full(n, dt)
    sv = _start(case, u[0])
    with Slave(fmu2, sv) as s2, Slave3(fmu3, sv) as s3:
        assert all(st == 0 for _, st in s3.init_statuses), s3.init_statuses
        y2, y3 = _run(s2, u, dts), _run(s3, u, dts)
        assert s3.last_flags == (False, False, False, s3.time)
        assert s3.time == pytest.approx(n * dt, abs=1e-12)
        assert _translated(s2.errors()) == s3.errors() == []
        w2 = [m for st, _, m in s2.messages if st == 1]
        assert _translated(w2) == [m for st, _, m in s3.messages if st == 1]  # the same warnings
    err, rng = _rel_err(y3, y2)
    y = dict(zip(OUT, y2.T))
    for name in ("tip_horizontal", "tip_vertical", "strain_link2_h", "strain_link2_v", "joint2_reaction_torque",
                 "f1", "fv1"):
        assert np.ptp(y[name]) > 0, name  # both planes respond and the configuration moves
    if case == "move_gravity":
        assert y["sag_z"][0] < -0.01
    else:
        assert y["theta1_joint"][-1] == pytest.approx(0.5, abs=1e-12)
    assert np.isfinite(y3).all() and err.max() <= TOL, (OUT[int(np.argmax(err))], err.max())
    print(f"{case}: max |FMI 3 - FMI 2| / range = {err.max():.2e}")


def test_changing_step_sizes_equal_the_fmi2_3d_fmu(fmu2, fmu3):
    dts = np.random.default_rng(7).uniform(2e-4, 3e-3, 300)
    t = np.concatenate([[0.0], np.cumsum(dts)[:-1]])
    u = _rows(t, **CASES["spin"][1])
    sv = _start("spin", u[0])
    with Slave(fmu2, sv) as s2, Slave3(fmu3, sv) as s3:
        y2, y3 = _run(s2, u, dts), _run(s3, u, dts)
        assert s3.time == pytest.approx(dts.sum(), rel=1e-13)
    err, rng = _rel_err(y3, y2)
    assert rng[OUT.index("tip_vertical")] > 0
    assert err.max() <= TOL, (OUT[int(np.argmax(err))], err.max())


def test_fmpy_simulate_fmu_fmi3_equals_fmi2(fmu2, fmu3):
    from fmpy import simulate_fmu

    dt, n = 1e-3, 400
    t = np.arange(n + 1) * dt
    u = _rows(t, **CASES["move_gravity"][1])
    table = np.zeros(len(t), dtype=[("time", np.float64)] + [(k, np.float64) for k in INPUTS])
    table["time"] = t
    for k, name in enumerate(INPUTS):
        table[name] = u[:, k]
    kw = dict(stop_time=n * dt, output_interval=dt, input=table, output=OUT, start_values=CASES["move_gravity"][0])
    r2, r3 = simulate_fmu(str(fmu2), **kw), simulate_fmu(str(fmu3), **kw)
    assert len(r3) == len(r2) == n + 1
    np.testing.assert_array_equal(r3["time"], r2["time"])
    y2 = np.column_stack([r2[k] for k in OUT])
    y3 = np.column_stack([r3[k] for k in OUT])
    err, rng = _rel_err(y3, y2)
    assert rng[OUT.index("tip_horizontal")] > 0 and rng[OUT.index("tip_vertical")] > 0
    assert np.isfinite(y3).all() and err.max() <= TOL, (OUT[int(np.argmax(err))], err.max())


# --- statuses --------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name, value", [("L2", -1.0), ("K2", NAN), ("n_modes_vertical", 31), ("g", -1.0),
                                         ("joint3", -1)])
def test_a_bad_parameter_is_fmi3_error_at_the_set_with_the_message(fmu2, fmu3, name, value):
    with Slave3(fmu3, {name: value}) as s3, Slave(fmu2, {name: value}) as s2:
        st = dict(s3.init_statuses)
        assert st[f"set {name}"] == 3 and st["exitInitializationMode"] == 3  # fmi3Error at the set, then refused
        e3 = s3.errors()
        assert e3 and name in e3[0] and e3 == _translated(s2.errors()), (e3, s2.errors())
        assert not (isinstance(value, float) and math.isnan(s3.get(name)))  # the value was not stored
        with pytest.raises(FMICallException) as exc:
            s3.step(1e-3)
        assert exc.value.status == 2 and s3.last_flags[:3] == (False, True, False) and s3.time == 0.0
        assert all(math.isfinite(x) for x in s3.get(*OUT))


@pytest.mark.parametrize("sv", [{"gravity": True, "K1": 0.0}, {"gravity": True, "joint2": 1, "K2": 0.0},
                                {"L3": 0.04}])
def test_a_combination_refused_at_exit_initialization(fmu2, fmu3, sv):
    """Gravity with a free joint (K = 0 with the spring joint), a gauge beyond a shortened link 3: known only at
    fmi3ExitInitializationMode."""
    with Slave3(fmu3, sv) as s3, Slave(fmu2, sv) as s2:
        st = s3.init_statuses
        assert all(x == 0 for _, x in st[:-1]) and st[-1] == ("exitInitializationMode", 3), st
        e3 = s3.errors()
        assert e3 and any("bad parameter" in m for m in e3) and e3 == _translated(s2.errors()), e3
        if "gravity" in sv:
            assert any("gravity" in m and "free joint" in m for m in e3), e3
        with pytest.raises(FMICallException) as exc:
            s3.step(1e-3)
        assert exc.value.status == 2 and s3.last_flags[1] is True
        assert all(math.isfinite(x) for x in s3.get(*OUT))


def test_simulate_fmu_raises_on_a_bad_parameter(fmu3):
    from fmpy import simulate_fmu

    with pytest.raises(FMICallException):
        simulate_fmu(str(fmu3), stop_time=0.01, start_values={"n_modes_vertical": 31})


@pytest.mark.parametrize("name, value", [("theta3", 3.2), ("tau2", INF), ("tip_force_z", NAN)])
def test_a_bad_input_discards_the_step_terminates_and_a_good_one_resumes(fmu3, name, value):
    with Slave3(fmu3) as s3:
        s3.step(1e-3)
        assert s3.last_flags == (False, False, False, 1e-3)
        good, before = s3.get(name), s3.get(*OUT)
        s3.set(**{name: value})  # an input: accepted by the set, logged at once
        assert any(name in m and repr(value) in m for m in s3.errors()), s3.errors()
        with pytest.raises(FMICallException) as exc:
            s3.step(1e-3)
        assert exc.value.status == 2  # fmi3Discard
        assert s3.last_flags == (False, True, False, 1e-3)  # no progress, terminateSimulation
        assert s3.get(*OUT) == before and all(math.isfinite(x) for x in before)
        s3.set(**{name: good})
        s3.step(1e-3)
        assert s3.last_flags == (False, False, False, 2e-3)
        with pytest.raises(FMICallException):
            s3.step(-1e-3)
        assert s3.last_flags[1] is True and s3.time == 2e-3


def test_wrong_types_fixed_parameters_and_the_time_variable(fmu3):
    with Slave3(fmu3) as s3:
        with pytest.raises(FMICallException):
            s3.fmu.getInt32([s3.vr("K2")])
        assert "is a Float64, not an Int32" in s3.errors()[-1]
        with pytest.raises(FMICallException):
            s3.fmu.getFloat64([10_000])
        assert "value reference 10000 does not exist" in s3.errors()[-1]
        with pytest.raises(FMICallException):
            s3.fmu.setFloat64([s3.vr("time")], [1.0])
        assert "independent variable" in s3.errors()[-1]
        with pytest.raises(FMICallException) as exc:
            s3.set(K2=50.0)  # a fixed parameter after initialization: fmi3Error, the next step discarded once
        assert exc.value.status == 3 and "fmi3ExitInitializationMode" in s3.errors()[-1]
        with pytest.raises(FMICallException):
            s3.step(2e-3)
        assert s3.errors()[-1].startswith("step discarded: K2 is a fixed parameter"), s3.errors()[-1]
        assert s3.get("time") == 0.0
        s3.step(2e-3)
        assert s3.get("time") == 2e-3 and s3.get("K2") != 50.0
        s3.set(damping_ratio=0.3)  # tunable
        s3.step(2e-3)
        assert s3.get("damping_ratio") == 0.3 and s3.get("gravity") is False


# --- FMU state, fmpy compile, the CLI --------------------------------------------------------------------------
def test_fmu_state_round_trips_exactly_also_serialized_into_another_instance(fmu3):
    dt, n = 1e-3, 300
    u = _rows(np.arange(n) * dt, **CASES["spin"][1])
    dts = np.full(n, dt)
    sv = dict(_start("spin", u[0]), gravity=True, gravity_stiffness=False, joint1=1, K1=200.0)
    with Slave3(fmu3, sv) as a, Slave3(fmu3, {"damping_ratio": 0.3}, instance_name="fresh") as b:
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
        assert b.get("time") == t0 and b.get("K2") == 300.0 and b.get("gravity") is True  # parameters travel
        y3 = _run(b, u[100:], dts[100:], t0)
        a.fmu.freeFMUState(state)
        assert a.errors() == b.errors() == []
    np.testing.assert_array_equal(y2, y1)
    np.testing.assert_array_equal(y3, y1)
    assert np.ptp(y1[:, OUT.index("tip_vertical")]) > 0


def test_fmpy_compile_rebuilds_it_from_its_build_description(fmu3, tmp_path):
    """A copy without binaries, rebuilt by fmpy compile from sources/buildDescription.xml, validates, links libm and
    runs bit-identically to the shipped binary."""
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
    dump = subprocess.run(["readelf", "-d", str(tmp_path / "u" / "binaries" / "x86_64-linux" / f"{MODEL_NAME_3D3}.so")],
                          capture_output=True, text=True, check=True).stdout
    assert "[libm.so.6]" in dump
    dt, n = 1e-3, 200
    u = _rows(np.arange(n) * dt, **CASES["move_gravity"][1])
    sv = _start("move_gravity", u[0])
    with Slave3(fmu3, sv) as a, Slave3(fmu, sv) as b:
        np.testing.assert_array_equal(_run(b, u, np.full(n, dt)), _run(a, u, np.full(n, dt)))


def test_the_cli_builds_the_native_3d_fmi3_fmu(tmp_path):
    import argparse

    from fmpy import read_model_description

    from fmu.cli import add_arguments, run

    ap = argparse.ArgumentParser()
    add_arguments(ap)
    args = ap.parse_args(["--model", "3d", "--native", "--fmi", "3", "-o", str(tmp_path)])
    assert run(args) == 0
    assert [p.name for p in tmp_path.iterdir()] == [FMU_FILENAME_3D3]
    md = read_model_description(str(tmp_path / FMU_FILENAME_3D3))
    assert md.fmiVersion == "3.0" and md.coSimulation.modelIdentifier == MODEL_NAME_3D3
