"""FlexArmHorizontal with gravity = true: an FMU built by ``flexarm build-fmu`` (the README's command), run by fmpy.

Independent witnesses: the modal solver's gravity modes (frequencies at rest), the exact gravity static solution
(modal.gravity_statics: a tau1 / tip-force step response's settled value), the gravity-free exact static solution
(the difference), and the error paths (a message naming the parameter, a discarded step, never NaN).
"""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2Discard

from fmu.driver import Slave, read_variables
from fmu.variables import MAX_GRAVITY
from modal import ArmParameters, Clamped, PinnedSpring, solve_modes
from modal.gravity import MAX_GRAVITY as MODAL_MAX_GRAVITY
from modal.gravity_statics import gravity_static_gain
from modal.response import static_gain

P = ArmParameters.preset("paper")
ROOT = Path(__file__).resolve().parent.parent
OUT7 = ["tip_deflection", "theta1_elastic", "strain_link2", "strain_link3", "shear_strain_link2",
        "joint1_reaction_torque", "tip_deflection_elastic"]


@pytest.fixture(scope="module")
def fmu_path(tmp_path_factory):
    """The FMU as the README builds it: ``flexarm build-fmu -o DIR`` (the console script's entry point)."""
    out = tmp_path_factory.mktemp("fmu_gravity")
    cmd = [sys.executable, "-c", "import sys; from flexarm.cli import main; sys.exit(main())", "build-fmu", "-o",
           str(out)]
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    path = out / "FlexArmHorizontal.fmu"
    assert path.is_file()
    return path


@pytest.fixture(scope="module")
def unzipped(fmu_path, tmp_path_factory):
    from fmpy import extract

    return extract(str(fmu_path), str(tmp_path_factory.mktemp("fmu_gravity_x")))


def test_the_parameters_and_their_defaults(fmu_path):
    v = read_variables(fmu_path)
    assert v["gravity"].type == "Boolean" and v["gravity"].start in ("false", False)
    assert "Default false" in v["gravity"].description and "paper" in v["gravity"].description
    assert v["g"].unit == "m/s2" and float(v["g"].start) == 9.81 and float(v["g"].max) == MODAL_MAX_GRAVITY
    assert MAX_GRAVITY == MODAL_MAX_GRAVITY


CASES = [
    ({"joint": 1, "K1": 100.0}, math.pi / 2, math.pi / 6, PinnedSpring(K1=100.0)),
    ({"joint": 1, "K1": 60.0, "root_twist": True}, 1.9, -0.5, PinnedSpring(K1=60.0, root_twist=True)),
    ({"joint": 0}, math.pi / 2, 1.0, Clamped()),
]
CASE_IDS = ["pinned", "pinned-root-twist", "clamped"]


@pytest.mark.parametrize("start, theta2, theta3, joint", CASES, ids=CASE_IDS)
def test_at_rest_the_frequencies_are_the_modal_solvers_gravity_modes(unzipped, start, theta2, theta3, joint):
    sv = {**start, "gravity": True, "g": 9.81, "theta2": theta2, "theta3": theta3, "n_modes": 5}
    m = solve_modes(P, theta2=theta2, theta3=theta3, joint=joint, n_modes=5, gravity=9.81, sag=True)
    off = solve_modes(P, theta2=theta2, theta3=theta3, joint=joint, n_modes=5)
    with Slave(unzipped, sv, unzipdir=unzipped) as s:
        s.step(1e-3)
        f = np.array(s.get("f1", "f2", "f3", "f4", "f5"))
        assert s.errors() == []
    assert np.allclose(f, m.frequencies_hz, rtol=1e-12, atol=0.0)
    assert np.abs(f / off.frequencies_hz - 1.0).max() > 1e-3       # gravity is on


@pytest.mark.parametrize("start, theta2, theta3, joint", CASES, ids=CASE_IDS)
def test_a_step_response_settles_at_the_exact_gravity_static_solution(unzipped, start, theta2, theta3, joint):
    """tau1 = 0.8 N m (pinned) and tip_force = 0.5 N stepped on at t = 0, damping 0.7: after 6 s the seven modal
    outputs equal the gravity model's exact static gain times the inputs (1e-9 of each output's scale), and
    differ from the gravity-free exact static solution by G_gravity - G_off (the sag's effect, >= 0.1 %)."""
    u = np.array([0.8 if isinstance(joint, PinnedSpring) else 0.0, 0.5, 0.0, 0.0, 0.0])
    m = solve_modes(P, theta2=theta2, theta3=theta3, joint=joint, n_modes=4, gravity=9.81, sag=True)
    off = solve_modes(P, theta2=theta2, theta3=theta3, joint=joint, n_modes=4)
    want, want_off = gravity_static_gain(m) @ u, static_gain(off) @ u
    got = {}
    for gravity in (True, False):
        sv = {**start, "gravity": gravity, "theta2": theta2, "theta3": theta3, "damping_ratio": 0.7}
        with Slave(unzipped, sv, unzipdir=unzipped) as s:
            s.set(tau1=u[0], tip_force=u[1])
            for _ in range(600):
                s.step(1e-2)
            got[gravity] = np.array(s.get(*OUT7))
            assert s.errors() == []
    scale = np.maximum(np.abs(want), 1e-12 * np.abs(want).max())
    assert np.all(np.abs(got[True] - want) <= 1e-9 * scale + 1e-15)
    assert np.all(np.abs(got[False] - want_off) <= 1e-9 * np.abs(want_off) + 1e-15)
    effect = got[True] - got[False]
    assert np.allclose(effect, want - want_off, rtol=1e-6, atol=1e-12 * np.abs(want).max())
    assert abs(effect[0]) > 1e-3 * abs(want_off[0])


def test_gravity_false_is_the_default_model_bit_for_bit(unzipped):
    """gravity = false set explicitly (and any g) runs the same numbers as the defaults, bit for bit."""
    runs = []
    for extra in ({}, {"gravity": False, "g": 20.0}):
        with Slave(unzipped, {"joint": 1, "K1": 100.0, "damping_ratio": 0.02, **extra}, unzipdir=unzipped) as s:
            rows = []
            for k in range(200):
                s.set(tau1=math.sin(0.05 * k), theta3=math.pi / 6 + 0.002 * k)
                s.step(1e-3)
                rows.append(s.get(*OUT7, "f1"))
            runs.append(np.array(rows))
    assert np.array_equal(runs[0], runs[1])


def test_joint_motion_inputs_keep_working_with_gravity(unzipped):
    """A theta1 ramp of the clamped joint (joint1_motion = 0) and alpha1 held (joint1_motion = 1) load the arm;
    with alpha1 held and damping the elastic tip deflection settles at the static gain's alpha1 column."""
    theta2, theta3 = math.pi / 2, math.pi / 6
    m = solve_modes(P, theta2=theta2, theta3=theta3, joint=Clamped(), n_modes=4, gravity=9.81, sag=True)
    want = gravity_static_gain(m)[:, 2] * 0.3
    with Slave(unzipped, {"joint": 0, "gravity": True, "joint1_motion": 1, "damping_ratio": 0.7},
               unzipdir=unzipped) as s:
        for _ in range(600):
            s.set(alpha1=0.3, omega1=0.3 * s.time)     # the rate the held acceleration gives (no rate jumps)
            s.step(1e-2)
        got = np.array(s.get(*OUT7))
        assert s.errors() == []
    assert np.all(np.abs(got - want) <= 1e-8 * np.abs(want).max())
    with Slave(unzipped, {"joint": 0, "gravity": True}, unzipdir=unzipped) as s:
        for k in range(100):
            s.set(theta1=0.5 * (k * 1e-3) ** 2 * 10.0)
            s.step(1e-3)
        assert s.errors() == [] and s.get("tip_deflection") != 0.0


# --- the error paths -----------------------------------------------------------------------------------------

def _discarded(s, *words):
    with pytest.raises(FMICallException) as exc:
        s.step(1e-3)
    assert exc.value.status == fmi2Discard
    msgs = s.errors()
    assert any(all(w in m for w in words) for m in msgs), msgs
    return msgs


@pytest.mark.parametrize("start, words", [
    ({"gravity": True, "torsion": False}, ("gravity = true", "torsion = false")),
    ({"gravity": True, "joint": 1, "K1": 0.0}, ("gravity = true", "K1 = 0")),
    ({"gravity": True, "g": 0.0}, ("g = 0.0", "<= 100")),
    ({"gravity": True, "g": 150.0}, ("g = 150.0", "<= 100")),
    ({"g": -1.0}, ("g = -1.0",)),
], ids=["no-torsion", "free-joint", "g-zero", "g-too-large", "g-negative"])
def test_bad_combinations_are_refused_with_a_message(unzipped, start, words):
    with Slave(unzipped, start, unzipdir=unzipped) as s:
        assert any(all(w in m for w in words) for m in s.errors()), s.messages    # logged at the call
        _discarded(s, *words)
        assert all(math.isfinite(x) for x in s.get(*OUT7, "f1"))


def test_a_gravity_the_model_cannot_hold_is_refused_at_initialization(unzipped):
    """g = 100 on the raised arm (the sag beyond the linearization, or a preload beyond a link's limit: the
    solver's own reason is logged): the step is discarded with a message naming g and the angles, no NaN."""
    with Slave(unzipped, {"gravity": True, "g": 100.0, "theta2": 0.3, "joint": 0}, unzipdir=unzipped) as s:
        _discarded(s, "gravity = 100.0", "theta2 = 0.3")
        assert all(math.isfinite(x) for x in s.get(*OUT7, "f1"))


def test_a_move_into_an_unstable_configuration_discards_the_step_and_keeps_the_state(unzipped):
    """K1 = 2 (paper's pinned joint): stable at theta2 = pi/2, unstable under the weights at theta2 = 1.3 (the
    count of the modal solver says so too). The step that asks for 1.3 is discarded with the solver's reason, the
    outputs are those before it (never NaN), and the run goes on once theta2 is back."""
    from modal.gravity import CoupledGravityFrequencyEquation

    assert CoupledGravityFrequencyEquation(P, 1.3, math.pi / 6, PinnedSpring(K1=2.0), gravity=9.81,
                                           sag=True).unstable_count() > 0
    sv = {"gravity": True, "joint": 1, "K1": 2.0, "config_grid_step": 0.1, "damping_ratio": 0.1}
    with Slave(unzipped, sv, unzipdir=unzipped) as s:
        s.set(tau1=0.01)
        for _ in range(20):
            s.step(1e-3)
        before = s.get(*OUT7, "f1", "energy")
        s.set(theta2=1.3)
        msgs = _discarded(s, "theta2 = 1.3", "unstable")
        assert any("state is kept" in m for m in msgs)
        s.time -= 1e-3
        assert s.get(*OUT7, "f1", "energy") == before
        s.set(theta2=math.pi / 2)
        n = len(s.errors())
        s.step(1e-3)
        assert len(s.errors()) == n and all(math.isfinite(x) for x in s.get(*OUT7, "f1"))
        assert s.get("tip_deflection") != before[0]


# --- the native C FMU shares the variable table but has no gravity model ----------------------------------------

@pytest.fixture(scope="module")
def native():
    from fmu.native.testing import native_fmu

    return native_fmu()


def test_the_native_fmu_refuses_gravity_true_at_set_boolean(native):
    from fmpy.fmi2 import fmi2Error, fmi2OK

    v = read_variables(native)
    assert v["gravity"].type == "Boolean" and v["g"].unit == "m/s2"
    with Slave(native, {"gravity": True}) as s:
        assert ("set gravity", fmi2Error) in s.init_statuses                 # refused by the call that receives it
        assert any("gravity = true is not available in the native FMU" in m for m in s.errors()), s.messages
        assert s.get("gravity") is False or s.get("gravity") == 0           # not stored
        _discarded(s, "gravity = true")                                       # the instance is refused until reset
        assert all(math.isfinite(x) for x in s.get(*OUT7, "f1"))
    with Slave(native, {"gravity": False, "g": 20.0}) as s:                  # false, and any g in range: accepted
        assert all(st == fmi2OK for _, st in s.init_statuses)
        s.set(tau1=1.0)
        s.step(1e-3)
        assert s.errors() == []
    with Slave(native, {"g": 0.0}) as s:
        assert ("set g", fmi2Error) in s.init_statuses
        assert any("g = 0.0" in m and "<= 100" in m for m in s.errors()), s.messages


def test_fmu_state_round_trip_with_gravity_is_bit_exact(unzipped):
    with Slave(unzipped, {"gravity": True, "joint": 1, "K1": 100.0, "damping_ratio": 0.05}, unzipdir=unzipped) as s:
        s.set(tau1=0.3)
        for _ in range(10):
            s.step(1e-3)
        state = s.fmu.getFMUstate()
        t = s.time
        runs = []
        for _ in range(2):
            rows = []
            for k in range(20):
                s.set(tip_force=0.1 * k, theta3=math.pi / 6 + 1e-3 * k)
                s.step(1e-3)
                rows.append(s.get(*OUT7, "f1", "energy"))
            runs.append(rows)
            s.fmu.setFMUstate(state)
            s.time = t
        s.fmu.freeFMUstate(state)
        assert runs[0] == runs[1] and s.errors() == []


def _modules_after_a_run(fmu_path, tmp_path, start_values) -> list[str]:
    """scipy modules a clean process holds after one simulate_fmu run of the FMU."""
    import json
    import os
    import textwrap

    out = tmp_path / "mods.json"
    code = textwrap.dedent(f"""
        import json, sys
        from fmpy import simulate_fmu
        simulate_fmu({str(fmu_path)!r}, stop_time=0.01, output=["f1"], start_values={start_values!r})
        json.dump(sorted(m for m in sys.modules if m.split(".")[0] == "scipy"), open({str(out)!r}, "w"))
    """)
    subprocess.run([sys.executable, "-c", code], check=True, timeout=300, cwd=tmp_path,
                   env=dict(os.environ, OMP_NUM_THREADS="1"))
    return json.loads(out.read_text())


@pytest.mark.parametrize("gravity", [False, True], ids=["gravity-off", "gravity-on"])
def test_the_fmu_imports_no_scipy_with_or_without_gravity(fmu_path, tmp_path, gravity):
    """C hosts abort at exit once scipy.linalg is imported inside an FMU: the gravity statics (imported at load)
    and the gravity modes (the sag, the coupled members) are numpy only, so no scipy module is loaded."""
    assert _modules_after_a_run(fmu_path, tmp_path, {"gravity": gravity}) == []
