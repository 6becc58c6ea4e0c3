"""Bad input for every variable: a discard/error status and a log message naming it; the host survives."""

import math

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2Discard, fmi2Error

from fmu.driver import RUNNERS, Slave, input_table
from modal import ArmParameters

P = ArmParameters.preset("paper")
NAN, INF = float("nan"), float("inf")
OUTPUTS = ["tip_deflection", "theta1_elastic", "strain_link2", "f1", "tip_x"]


def _assert_discarded(s, name, value_text):
    with pytest.raises(FMICallException) as exc:
        s.step(1e-3)
    assert exc.value.status == fmi2Discard
    msgs = [m for m in s.errors() if name in m]
    assert msgs, s.messages
    assert any(value_text in m for m in msgs), msgs
    return msgs


BAD_INPUTS = [
    ("theta1", NAN, "nan"), ("theta1", INF, "inf"), ("theta1", 1e301, "1e+301"), ("theta1", -1e301, "-1e+301"),
    ("theta2", NAN, "nan"), ("theta2", -0.1, "-0.1"), ("theta2", 3.2, "3.2"),
    ("theta2", 0.0, "0.0"), ("theta2", math.pi, repr(math.pi)), ("theta2", 5e-4, "0.0005"),  # sin(theta2) -> 0, pinned
    ("theta3", NAN, "nan"), ("theta3", 3.2, "3.2"), ("theta3", -3.2, "-3.2"), ("theta3", -INF, "-inf"),
    ("tau1", NAN, "nan"), ("tau1", INF, "inf"), ("tau1", -INF, "-inf"),
    ("tip_force", NAN, "nan"), ("tip_force", INF, "inf"),
]


@pytest.mark.parametrize("name, value, text", BAD_INPUTS)
def test_bad_input_discards_the_step_with_a_message_and_recovers(fmu_file, unzipped, name, value, text):
    with Slave(fmu_file, unzipdir=unzipped) as s:
        s.set(tau1=0.5)
        for _ in range(5):
            s.step(1e-3)
        before = s.get(*OUTPUTS)
        good = s.get(name)
        s.set(**{name: value})
        msgs = _assert_discarded(s, name, text)
        s.time -= 1e-3  # the discarded step did not happen
        if name.startswith("theta") and math.isfinite(value):
            assert any("[" in m and "rad" in m for m in msgs), msgs  # the accepted range is stated
        assert s.get(*OUTPUTS) == before  # the state did not advance
        s.set(**{name: good})
        s.step(1e-3)  # recovered
        assert s.get(*OUTPUTS) != before


def test_clamped_joint_accepts_a_vertical_link_2(fmu_file, unzipped):
    with Slave(fmu_file, {"joint": 0, "theta2": 0.0}, unzipdir=unzipped) as s:
        s.set(tip_force=1.0)
        s.step(1e-3)
        assert s.errors() == [] and s.get("tip_deflection") != 0.0


BAD_PARAMETERS = [(n, NAN, "nan") for n in
                  ["K1", *ArmParameters.field_names(), "damping_ratio", "gauge_x2", "gauge_r2", "gauge_x3",
                   "gauge_r3", "gauge_x2_shear", "gauge_r2_shear", "config_grid_step"]]
BAD_PARAMETERS += [(n, INF, "inf") for n in ["K1", "EI2", "L3", "Jc_sin2"]]
BAD_PARAMETERS += [
    ("K1", -1.0, "-1.0"),  # negative stiffness
    ("L2", 0.0, "0.0"), ("L3", -1.0, "-1.0"), ("rho2", 0.0, "0.0"), ("rho3", -1.0, "-1.0"),
    ("Mc", -1.0, "-1.0"), ("Mtip", -1.0, "-1.0"), ("Ic", -1.0, "-1.0"), ("Itip", -1.0, "-1.0"),
    ("J1", -1.0, "-1.0"), ("EI2", -1.0, "-1.0"), ("EI3", 0.0, "0.0"), ("GJ2", -1.0, "-1.0"),
    ("b2", -1.0, "-1.0"), ("Jc0", -1.0, "-1.0"), ("Jc_sin2", -1.0, "-1.0"),
    ("damping_ratio", -0.1, "-0.1"), ("damping_ratio", 10.5, "10.5"),
    ("gauge_x2", 0.6, "0.6"), ("gauge_x2", -0.01, "-0.01"), ("gauge_r2", -1.0, "-1.0"),
    ("gauge_x3", 0.6, "0.6"), ("gauge_r3", -1.0, "-1.0"), ("gauge_x2_shear", 0.53, "0.53"),
    ("gauge_r2_shear", -1.0, "-1.0"), ("config_grid_step", 0.0, "0.0"), ("config_grid_step", 0.5, "0.5"),
    ("joint", 2, "2"), ("joint", -1, "-1"), ("n_modes", 2, "2"), ("n_modes", 31, "31"),
]


@pytest.mark.parametrize("name, value, text", BAD_PARAMETERS)
def test_bad_parameter_is_reported_at_initialisation_and_every_step_discards(fmu_file, unzipped, name, value, text):
    with Slave(fmu_file, {name: value}, unzipdir=unzipped) as s:
        init_msgs = [m for m in s.errors() if name in m and text in m]
        assert init_msgs, s.messages
        for _ in range(2):
            _assert_discarded(s, name, text)


@pytest.mark.parametrize("sv", [{"root_twist": True, "joint": 0}, {"root_twist": True, "torsion": False}])
def test_inconsistent_switches_are_reported(fmu_file, unzipped, sv):
    with Slave(fmu_file, sv, unzipdir=unzipped) as s:
        assert any("root_twist" in m for m in s.errors())
        _assert_discarded(s, "root_twist", "true")


def test_valid_switch_combinations_run(fmu_file, unzipped):
    for sv in ({"root_twist": True, "theta2": 1.2}, {"torsion": False}, {"static_correction": False},
               {"joint": 0, "torsion": False}, {"K1": 0.0}):
        with Slave(fmu_file, sv, unzipdir=unzipped) as s:
            s.set(tau1=1.0, tip_force=0.1)
            for _ in range(10):
                s.step(1e-3)
            assert all(math.isfinite(x) for x in s.get(*OUTPUTS)), sv
            assert [m for m in s.errors()] == [], (sv, s.messages)


def test_a_pinned_joint_started_with_sin_theta2_zero_runs_once_theta2_is_valid(fmu_file, unzipped):
    with Slave(fmu_file, {"theta2": 0.0}, unzipdir=unzipped) as s:
        assert any("theta2" in m and "sin(theta2)" in m for m in s.errors())
        _assert_discarded(s, "theta2", "0.0")
        s.time -= 1e-3
        s.set(theta2=math.pi / 2)
        s.step(1e-3)
        assert s.get("f1") > 0


def _refused(s, **values):
    """The set returns fmi2Error (fmpy raises), as in the native FMU; the instance carries on."""
    with pytest.raises(FMICallException) as exc:
        s.set(**values)
    assert exc.value.status == fmi2Error


def test_setting_a_fixed_parameter_after_initialisation_is_rejected_once(fmu_file, unzipped):
    with Slave(fmu_file, unzipdir=unzipped) as s:
        _refused(s, L3=0.4)
        assert s.get("L3") == 0.52
        assert any("L3" in m and "fixed" in m for m in s.errors())
        _assert_discarded(s, "L3", "0.4")
        s.time -= 1e-3
        s.step(1e-3)  # the rejection is reported once


def test_setting_an_output_is_rejected(fmu_file, unzipped):
    with Slave(fmu_file, unzipdir=unzipped) as s:
        _refused(s, f1=3.0)
        assert s.get("f1") != 3.0
        _assert_discarded(s, "f1", "3.0")


@pytest.mark.parametrize("dt, text", [(0.0, "0.0"), (-1e-3, "-0.001"), (NAN, "nan"), (INF, "inf")])
def test_bad_step_size_is_discarded(fmu_file, unzipped, dt, text):
    with Slave(fmu_file, unzipdir=unzipped) as s:
        with pytest.raises(FMICallException) as exc:
            s.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=dt)
        assert exc.value.status == fmi2Discard
        assert any("step size" in m and text in m for m in s.errors()), s.messages
        s.step(1e-3)


def test_wrong_value_references_are_logged_not_fatal(fmu_file, unzipped):
    with Slave(fmu_file, unzipdir=unzipped) as s:
        for call in (lambda: s.fmu.getReal([s.vr("joint")]), lambda: s.fmu.setReal([9999], [1.0])):
            with pytest.raises(FMICallException) as exc:  # fmi2Error (as the native FMU), not fmi2Fatal
                call()
            assert exc.value.status == fmi2Error
        assert any("9999" in m for m in s.errors()) and any("joint" in m and "not a Real" in m for m in s.errors())
        s.step(1e-3)


def test_simulate_fmu_raises_at_the_refused_set_and_the_host_carries_on(fmu_file, capsys):
    """The refused value is fmi2Error from fmi2SetReal (through fmu.guard, as the native FMU), so fmpy's
    simulate_fmu raises there; the reason reaches fmpy's logger with logging off (printed by fmpy's default
    logger; a logger= of its own would stay fmpy's process-wide proxy after the call), and the host carries on."""
    with pytest.raises(FMICallException, match="fmi2SetReal failed with status 3"):
        simulate_fmu(str(fmu_file), stop_time=0.1, start_values={"EI2": -1.0}, debug_logging=False)
    out = capsys.readouterr().out
    assert "[ERROR]" in out and "EI2 = -1.0" in out and "> 0" in out, out
    with pytest.raises(FMICallException, match="fmi2ExitInitializationMode failed with status 3"):
        simulate_fmu(str(fmu_file), stop_time=0.1, start_values={"L3": 0.04}, debug_logging=False)
    out = capsys.readouterr().out
    assert "[ERROR] bad parameter: gauge_x3" in out, out
    r = simulate_fmu(str(fmu_file), stop_time=0.01)  # the host carries on
    assert np.isfinite(r["f1"]).all()


def test_libcosim_reports_a_failed_step_instead_of_crashing(fmu_file):
    table = input_table([0.0, 0.005, 0.005, 1.0], tau1=[0.0, 0.0, NAN, NAN])
    with pytest.raises(RuntimeError, match="libcosim step"):
        RUNNERS["libcosim"](fmu_file, start_values={}, dt=1e-3, n_steps=10, outputs=["f1"], table=table)
    _, Y = RUNNERS["libcosim"](fmu_file, start_values={}, dt=1e-3, n_steps=3, outputs=["f1"])
    assert np.isfinite(Y[1:]).all()
