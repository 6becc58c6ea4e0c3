"""The FlexArm3D FMU (pythonfmu, FMI 2.0): model description from its table, equal to fmu.engine3d's stepper,
the vertical plane equal to modal's exact reference, the strict statuses, the FMU state, the reference files.

Regenerate the reference files with ``python tests/test_fmu3d.py --write`` (from the repository root).
"""

from __future__ import annotations

import csv
import json
import math
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2Discard, fmi2Error, fmi2OK
from fmpy.validation import validate_fmu

from fmu import variables3d as v3
from fmu.engine3d import OUTPUTS_3D, Arm3DStepper, Spec3D
from fmu.driver import Slave
from modal import ArmParameters, Clamped, PinnedSpring, SpringHinge, solve_modes, solve_vertical_modes
from modal.arm3d import VerticalLoadModel, vertical_inputs
from modal.interplane import CoupledModalModel, interplane_coupling
from modal.response import Gauges, ModalModel

P = ArmParameters.preset("paper")
NAN, INF = float("nan"), float("inf")
OUT = list(v3.OUTPUTS)
REF_DIR = Path(__file__).resolve().parents[1] / "fmu" / "reference" / "FlexArm3D"


@pytest.fixture(scope="module")
def fmu3d():
    from fmu.build import build_fmu

    tmp = tempfile.mkdtemp(prefix="flexarm_fmu3d_test_")
    try:
        yield build_fmu(tmp, model="3d")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


@pytest.fixture(scope="module")
def unzipped3d(fmu3d, tmp_path_factory):
    from fmpy import extract

    return extract(str(fmu3d), str(tmp_path_factory.mktemp("fmu3d")))


def _no_percent(s):
    assert not any("%" in m for _, _, m in s.messages), s.messages


# --- the model description -------------------------------------------------------------------
def test_fmpy_validation_is_clean(fmu3d):
    assert validate_fmu(str(fmu3d)) == []
    md = read_model_description(str(fmu3d))
    assert md.modelName == "FlexArm3D" and md.coSimulation.modelIdentifier == "FlexArm3D"
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate


def test_model_description_is_generated_from_the_table(fmu3d):
    md = read_model_description(str(fmu3d))
    table = v3.variable_table()
    mv = md.modelVariables
    assert [v.name for v in mv] == [t.name for t in table]
    for var, row in zip(mv, table):
        assert (var.causality, var.variability, var.type) == (row.causality, row.variability, row.type), row.name
        assert var.unit == row.unit, row.name
        assert (None if var.min is None else float(var.min)) == (None if row.min is None else float(row.min))
        assert (None if var.max is None else float(var.max)) == (None if row.max is None else float(row.max))
        if row.start is not None and row.type == "Real":
            assert float(var.start) == row.start, row.name
        assert var.description == row.description
    outputs = [v.name for v in mv if v.causality == "output"]
    assert outputs == OUT
    assert [u.variable.name for u in md.outputs] == OUT and len(md.initialUnknowns) == len(OUT)
    # the table agrees with what it mirrors
    assert v3.OUTPUTS_3D == OUTPUTS_3D
    from modal.joints import MAX_HINGE_STIFFNESS
    from modal.parameters import VERTICAL_FIELDS

    assert v3.MAX_HINGE_STIFFNESS == MAX_HINGE_STIFFNESS and v3.VERTICAL_PARAMETER_FIELDS == VERTICAL_FIELDS
    assert v3.ARM_PARAMETER_FIELDS == ArmParameters.field_names(vertical=True)
    starts = {t.name: t.start for t in table}
    for name in ("EA2", "EA3", "Icv", "Itipv", "J2", "J3"):
        assert starts[name] == getattr(P, name)
    assert starts["EI2v"] == 0.0 and starts["EI3v"] == 0.0  # "equal to EI2/EI3", ArmParameters' None
    assert starts["gravity"] is False and starts["g"] == 9.81
    inputs = [v.name for v in mv if v.causality == "input"]
    assert inputs == list(v3.INPUTS)


def test_build_fmu_command_builds_flexarm3d(tmp_path, capsys):
    import argparse

    from fmu import cli

    parser = argparse.ArgumentParser()
    cli.add_arguments(parser)
    assert cli.run(parser.parse_args(["-o", str(tmp_path), "--model", "3d"])) == 0
    fmu = tmp_path / "FlexArm3D.fmu"
    assert fmu.is_file() and validate_fmu(str(fmu)) == [] and str(fmu) in capsys.readouterr().out
    # (--model 3d --native: tests/test_native_fmu3d.py)
    assert parser.parse_args([]).model == "horizontal"
    with pytest.raises(SystemExit):
        parser.parse_args(["--model", "2d"])


@pytest.mark.parametrize("name", ["fmu.slave3d", "fmu.variables3d"])
def test_modules_have_a_docstring_and_all(name):
    import importlib
    import inspect

    mod = importlib.import_module(name)
    assert mod.__doc__ and mod.__doc__.strip()
    assert isinstance(mod.__all__, list) and all(hasattr(mod, n) for n in mod.__all__)
    for n, obj in vars(mod).items():
        if inspect.isfunction(obj) and obj.__module__ == name:
            assert n == n.lower(), n


def test_readme_variable_table_is_the_fmus():
    readme = (Path(__file__).resolve().parents[1] / "fmu" / "README.md").read_text(encoding="utf-8")
    assert v3.markdown_table(v3.variable_table()) in readme


# --- the FMU equals the stepper driven directly ------------------------------------------------
def _cyclo(t, T, A):
    s = np.clip(t / T, 0.0, 1.0)
    return A * (s - np.sin(2 * np.pi * s) / (2 * np.pi))


def _cyclo_rate(t, T, A):
    s = np.clip(t / T, 0.0, 1.0)
    return np.where(t < T, A / T * (1 - np.cos(2 * np.pi * s)), 0.0)


def _cyclo_acc(t, T, A):
    s = np.clip(t / T, 0.0, 1.0)
    return np.where(t < T, A / T**2 * 2 * np.pi * np.sin(2 * np.pi * s), 0.0)


def _scenario(n, dt, rates):
    """Inputs at each step's start: a coordinated 3-joint cycloidal move (0.25 s), torque pulses, a 3-D tip force."""
    t = np.arange(n) * dt
    T = 0.25
    moves = {"theta1": (0.3, 0.2), "theta2": (1.2, 0.15), "theta3": (0.5, -0.2)}
    rows = []
    for k, tk in enumerate(t):
        r = {name: a + float(_cyclo(tk, T, A)) for name, (a, A) in moves.items()}
        r.update(tau1=0.5 if 0.05 <= tk < 0.1 else 0.0, tau2=1.0 if 0.1 <= tk < 0.15 else 0.0,
                 tau3=-0.4 if 0.12 <= tk < 0.2 else 0.0,
                 tip_force_x=0.3 if tk >= 0.2 else 0.0, tip_force_y=-0.2 if tk >= 0.25 else 0.0,
                 tip_force_z=0.5 * math.sin(20 * tk))
        for j, name in ((1, "theta1"), (2, "theta2"), (3, "theta3")):
            A = moves[name][1]
            r[f"omega{j}"] = float(_cyclo_rate(tk, T, A)) if rates else 0.0
            r[f"alpha{j}"] = float(_cyclo_acc(tk, T, A)) if rates else 0.0
        rows.append(r)
    return rows


def _stepper_outputs(st):
    f = st.engine.frequencies_hz.tolist()
    nh = st.spec.n_horizontal
    fh, fv = f[:nh], f[nh:]
    return list(st.outputs().values()) + fh + [0.0] * (30 - len(fh)) + fv + [0.0] * (30 - len(fv))


def _compare_with_stepper(fmu3d, sv, spec, *, g, joint_motion, rows, dt, zeta):
    r0 = rows[0]
    st = Arm3DStepper(spec, r0["theta1"], r0["theta2"], r0["theta3"], damping_ratio=zeta, g=g,
                      joint_motion=joint_motion, shared=False)
    if joint_motion == 1:  # the FMU takes the host's start rates as the rigid motion at t = 0
        st.motion1.rate = st.motion1.rate_end = r0["omega1"]
        st.motion23.rate2, st.motion23.rate3 = r0["omega2"], r0["omega3"]
    ref = [_stepper_outputs(st)]
    for r in rows:
        st.step(dt, theta1=r["theta1"], theta2=r["theta2"], theta3=r["theta3"], tau1=r["tau1"], tau2=r["tau2"],
                tau3=r["tau3"], force=(r["tip_force_x"], r["tip_force_y"], r["tip_force_z"]), omega1=r["omega1"],
                alpha1=r["alpha1"], omega2=r["omega2"], alpha2=r["alpha2"], omega3=r["omega3"], alpha3=r["alpha3"])
        ref.append(_stepper_outputs(st))
    ref = np.array(ref)
    start = dict(sv)
    start.update({k: r0[k] for k in v3.INPUTS})
    with Slave(fmu3d, start) as s:
        ivr = [s.vr(n) for n in v3.INPUTS]
        ovr = [s.vr(n) for n in OUT]
        Y = [s.fmu.getReal(ovr)]
        for k, r in enumerate(rows):
            s.fmu.setReal(ivr, [r[n] for n in v3.INPUTS])
            s.fmu.doStep(currentCommunicationPoint=k * dt, communicationStepSize=dt)
            Y.append(s.fmu.getReal(ovr))
        assert s.errors() == [], s.errors()
        _no_percent(s)
    Y = np.array(Y)
    scale = np.ptp(ref, axis=0)
    scale = np.where(scale > 0, scale, np.maximum(np.abs(ref).max(axis=0), 1e-300))
    err = np.abs(Y - ref).max(axis=0) / scale
    worst = int(np.argmax(err))
    assert err.max() <= 1e-12, (OUT[worst], err[worst])
    return Y, ref


def test_fmu_equals_the_stepper_for_a_coordinated_move_with_torques_tip_force_and_gravity(fmu3d):
    dt, n, zeta = 1e-3, 500, 0.02
    sv = {"joint1": 1, "K1": 100.0, "joint2": 1, "K2": 300.0, "joint3": 1, "K3": 150.0, "gravity": True,
          "gravity_stiffness": False, "n_modes": 5, "n_modes_vertical": 5, "damping_ratio": zeta}
    spec = Spec3D(P, PinnedSpring(K1=100.0), SpringHinge(K=300.0), SpringHinge(K=150.0), n_horizontal=5,
                  n_vertical=5)
    Y, ref = _compare_with_stepper(fmu3d, sv, spec, g=9.81, joint_motion=0, rows=_scenario(n, dt, False), dt=dt,
                                   zeta=zeta)
    y = dict(zip(OUT, Y.T))
    # every part of the model was exercised: both planes, the three joints, the sag, the move
    for name in ("tip_horizontal", "tip_outward", "tip_vertical", "strain_link2_h", "strain_link2_v",
                 "joint1_reaction_torque", "joint2_reaction_torque", "joint3_reaction_torque", "sag_z"):
        assert np.ptp(y[name]) > 0, name
    assert y["sag_z"][0] < -0.01 and y["tip_z"][0] == pytest.approx(y["sag_z"][0], rel=1e-12)  # starts in the sag
    assert np.count_nonzero(y["fv5"]) == len(Y) and not np.any(y["fv6"]) and not np.any(y["f6"])
    assert len(np.unique(y["f1"])) > 10  # the modes follow the move


def test_fmu_equals_the_stepper_in_rates_mode(fmu3d):
    dt, n, zeta = 1e-3, 400, 0.01
    sv = {"joint1": 0, "joint2": 1, "K2": 200.0, "joint3": 0, "joint_motion": 1, "damping_ratio": zeta,
          "n_modes": 4, "n_modes_vertical": 3, "torsion": False}
    spec = Spec3D(P, Clamped(), SpringHinge(K=200.0), Clamped(), n_horizontal=4, n_vertical=3, torsion=False)
    Y, _ = _compare_with_stepper(fmu3d, sv, spec, g=0.0, joint_motion=1, rows=_scenario(n, dt, True), dt=dt,
                                 zeta=zeta)
    y = dict(zip(OUT, Y.T))
    assert np.abs(y["tip_horizontal"]).max() > 1e-4 and np.abs(y["tip_vertical"]).max() > 1e-5


# --- the vertical plane equals modal's exact reference -------------------------------------------
def _vertical_reference(theta2, theta3, shoulder, elbow, joint1, nh, nv, zeta, u_v, g):
    """modal's exact reference (CoupledModalModel.simulate, joint 1 at rest) in the FMU's output convention."""
    h = solve_modes(P, theta2=theta2, theta3=theta3, joint=joint1, n_modes=nh)
    v = solve_vertical_modes(P, theta3=theta3, shoulder=shoulder, elbow=elbow, n_modes=nv)
    vm = VerticalLoadModel(v, gauges=Gauges())
    ref = CoupledModalModel(ModalModel(h, gauges=Gauges()), vm, interplane_coupling(h, v, theta2=theta2),
                            damping_ratio=zeta)
    N = u_v.shape[0]
    u = np.zeros((N, ref.n_inputs))
    u[:, 5:] = u_v
    q0 = np.zeros(ref.n)
    if g:
        q0[nh:] = vm.B @ u_v[0] / vm.omega**2  # at rest in the sag
    t = np.arange(N) * 1e-3
    yr, _ = ref.simulate(t, u, q0=q0)
    # FMU convention: the output at t_k+1 has the feedthrough of the input held over [t_k, t_k+1]
    y = yr.copy()  # y[0]: at rest (in the sag), the loads at t = 0 being the weights alone
    y[1:] += (u[:-1] - u[1:]) @ ref.D.T
    yv = y[:, 7:]
    b3 = theta2 - theta3
    sb, cb = math.sin(b3), math.cos(b3)
    return {"tip_outward": yv[:, 0] * sb - yv[:, 1] * cb, "tip_vertical": yv[:, 0] * cb + yv[:, 1] * sb,
            "theta2_joint": theta2 - yv[:, 2], "theta3_joint": theta3 + yv[:, 3], "strain_link2_v": yv[:, 4],
            "strain_link3_v": yv[:, 5], "joint2_reaction_torque": -yv[:, 6], "joint3_reaction_torque": yv[:, 7],
            "tip_horizontal": y[:, 0]}, h, v


@pytest.mark.parametrize("gravity", [False, True])
def test_vertical_outputs_equal_modals_exact_vertical_response(fmu3d, gravity):
    """Joints at rest, spring joints 2 and 3, tau2 and tau3 pulses: the vertical outputs are modal's
    VerticalLoadModel + CoupledModalModel.simulate (matrix exponential) to 1e-12 of their range."""
    th1, th2, th3, dt, N, zeta, g = 0.4, 1.1, 0.6, 1e-3, 400, 0.01, 9.81 if gravity else 0.0
    t = np.arange(N) * dt
    tau2 = np.where((t >= 0.02) & (t < 0.07), 0.8, 0.0)
    tau3 = np.where((t >= 0.05) & (t < 0.09), -0.5, 0.0)
    u_v = np.array([vertical_inputs(theta2=th2, tau2=a, tau3=b, g=g) for a, b in zip(tau2, tau3)])
    ref, h, v = _vertical_reference(th2, th3, SpringHinge(K=150.0), SpringHinge(K=80.0), PinnedSpring(K1=100.0),
                                    4, 6, zeta, u_v, g)
    sv = {"theta1": th1, "theta2": th2, "theta3": th3, "K2": 150.0, "K3": 80.0, "n_modes": 4,
          "n_modes_vertical": 6, "damping_ratio": zeta, "gravity": gravity, "gravity_stiffness": False, "tip_second_order": False}
    names = list(ref) + [f"fv{k}" for k in range(1, 7)] + ["f1", "f4", "fv7"]
    with Slave(fmu3d, sv) as s:
        Y = [s.get(*names)]
        for k in range(N - 1):
            s.set(tau2=float(tau2[k]), tau3=float(tau3[k]))
            s.step(dt)
            Y.append(s.get(*names))
        assert s.errors() == []
    Y = np.array(Y)
    for j, name in enumerate(ref):
        r = ref[name]
        rng = np.ptp(r)
        if name == "tip_horizontal":
            assert np.abs(Y[:, j]).max() <= 1e-15  # nothing loads the horizontal plane
            continue
        assert rng > 0, name
        assert np.abs(Y[:, j] - r).max() <= 1e-12 * rng, (name, np.abs(Y[:, j] - r).max() / rng)
    nf = len(ref)
    np.testing.assert_allclose(Y[-1, nf:nf + 6], v.omega / (2 * math.pi), rtol=1e-12)
    np.testing.assert_allclose(Y[-1, nf + 6:nf + 8], h.omega[[0, 3]] / (2 * math.pi), rtol=1e-12)
    assert Y[-1, nf + 8] == 0.0


def test_exact_statics_of_the_spring_joints(fmu3d):
    """docs' exact statics (no gravity): a held tau2 turns the whole arm rigidly by tau2/K2, a held tau3
    link 3 by tau3/K3; the static correction makes them exact with two vertical modes."""
    K2, K3, th2, th3 = 150.0, 80.0, 1.1, 0.6
    for name, tau, K, joint in (("tau2", 0.7, K2, "theta2_joint"), ("tau3", -0.3, K3, "theta3_joint")):
        with Slave(fmu3d, {"theta2": th2, "theta3": th3, "K2": K2, "K3": K3, "n_modes_vertical": 2,
                           "damping_ratio": 1.0, "tip_second_order": False, name: tau}) as s:
            for _ in range(3000):
                s.step(2e-3)
            y = dict(zip(OUT, s.get(*OUT)))
        angle = tau / K
        assert y[joint] == pytest.approx((th2 if joint == "theta2_joint" else th3) + angle, abs=1e-9 * abs(angle))
        # the tip turns about the shoulder (tau2) or the elbow (tau3) by the small angle: |d| = angle * radius
        if name == "tau2":
            radius = math.hypot(P.L2 * math.sin(th2) + P.L3 * math.sin(th2 - th3),
                                P.L2 * math.cos(th2) + P.L3 * math.cos(th2 - th3))
        else:
            radius = P.L3
        d = math.hypot(y["tip_outward"], y["tip_vertical"])
        assert d == pytest.approx(abs(angle) * radius, rel=1e-9)
        assert abs(y["strain_link2_v"]) < 1e-9 * abs(angle)  # link 2 unloaded in both cases


# --- statuses ------------------------------------------------------------------------------------
REFUSED = [("joint1", 2), ("joint1", -1), ("joint2", 2), ("joint3", -1), ("joint_motion", 2), ("n_modes", 0),
           ("n_modes", 31), ("n_modes_vertical", 0), ("n_modes_vertical", 31), ("K2", -1.0), ("K2", NAN),
           ("K2", INF), ("K2", 2e12), ("K3", -1.0), ("K3", NAN), ("g", NAN), ("g", -1.0), ("g", INF),
           ("EI2v", -1.0), ("EI2v", NAN), ("EI3v", -1.0), ("EA2", 0.0), ("EA2", -1.0), ("EA2", NAN), ("EA3", 0.0),
           ("EA3", INF), ("Icv", -1.0), ("Itipv", -1e-9), ("J2", -1.0), ("J2", NAN), ("J3", -1.0), ("K1", -1.0),
           ("L2", 0.0), ("damping_ratio", 10.5), ("config_grid_step", 0.2)]


@pytest.mark.parametrize("name, value", REFUSED)
def test_a_new_parameter_outside_its_static_range_is_refused_when_set(fmu3d, unzipped3d, name, value):
    with Slave(fmu3d, {name: value}, unzipdir=unzipped3d) as s:
        st = dict(s.init_statuses)
        assert st[f"set {name}"] == fmi2Error and st["exitInitializationMode"] == fmi2Error  # through fmu.guard
        text = repr(value) if isinstance(value, float) else str(value)
        first = [m for m in s.errors() if name in m and text in m]
        assert first and "refused" in first[0], s.messages
        assert not (isinstance(value, float) and math.isnan(s.get(name)))
        for _ in range(2):  # no step ever runs on a refused instance
            with pytest.raises(FMICallException) as exc:
                s.step(1e-3)
            assert exc.value.status == fmi2Discard
        assert all(math.isfinite(x) for x in s.get(*OUT))
        _no_percent(s)


COMBINATIONS = [
    ({"gravity": True, "K2": 0.0}, ["gravity", "K2 = 0"]),
    ({"gravity": True, "K3": 0.0}, ["gravity", "K3 = 0"]),
    ({"gravity": True, "K1": 0.0}, ["gravity", "K1 = 0"]),
    ({"L3": 0.04}, ["gauge_x3"]),
    ({"Jc0": 0.0, "Jc_sin2": -1e-3}, ["Jc_sin2"]),
]


@pytest.mark.parametrize("name, value", REFUSED)
def test_simulate_fmu_raises_at_a_refused_value_and_logs_its_name(fmu3d, name, value, capsys):
    """fmpy's simulate_fmu raises at the set (fmi2Error through fmu.guard) and its log, with logging off, names the
    parameter and the value: never a run that ends silently at t = 0."""
    from fmpy import simulate_fmu

    with pytest.raises(FMICallException) as exc:
        simulate_fmu(str(fmu3d), stop_time=0.01, start_values={name: value}, debug_logging=False)
    assert exc.value.status == fmi2Error and "fmi2Set" in str(exc.value)
    text = repr(value) if isinstance(value, float) else str(value)
    out = capsys.readouterr().out
    assert any(ln.startswith("[ERROR]") and f"{name} = {text}" in ln for ln in out.splitlines()), out


@pytest.mark.parametrize("sv, words", COMBINATIONS)
def test_simulate_fmu_raises_at_exit_initialization_for_a_wrong_combination(fmu3d, sv, words, capsys):
    from fmpy import simulate_fmu

    with pytest.raises(FMICallException) as exc:
        simulate_fmu(str(fmu3d), stop_time=0.01, start_values=sv, debug_logging=False)
    assert exc.value.status == fmi2Error and "fmi2ExitInitializationMode" in str(exc.value)
    out = capsys.readouterr().out
    assert any(ln.startswith("[ERROR] bad parameter") and all(w in ln for w in words) for ln in out.splitlines()), out


@pytest.mark.parametrize("sv, words", COMBINATIONS)
def test_a_combination_known_wrong_only_at_exit_initialization_is_refused_there(fmu3d, unzipped3d, sv, words):
    with Slave(fmu3d, sv, unzipdir=unzipped3d) as s:
        assert all(st == fmi2OK for _, st in s.init_statuses[:-1])  # each value alone is fine
        assert s.init_statuses[-1] == ("exitInitializationMode", fmi2Error)  # through fmu.guard, as native
        assert any(all(w in m for w in words) and "bad parameter" in m for m in s.errors()), s.messages
        for _ in range(2):
            with pytest.raises(FMICallException) as exc:
                s.step(1e-3)
            assert exc.value.status == fmi2Discard
        assert all(math.isfinite(x) for x in s.get(*OUT))
        _no_percent(s)


def test_gravity_with_a_clamped_joint_in_place_of_a_free_one_runs(fmu3d, unzipped3d):
    with Slave(fmu3d, {"gravity": True, "K2": 0.0, "joint2": 0}, unzipdir=unzipped3d) as s:
        s.step(1e-3)
        assert s.errors() == [] and s.get("sag_z") < 0.0


def test_static_correction_with_a_free_hinge_is_dropped_with_a_warning(fmu3d, unzipped3d):
    with Slave(fmu3d, {"K3": 0.0}, unzipdir=unzipped3d) as s:
        s.set(tau3=0.1)
        for _ in range(20):
            s.step(1e-3)
        assert s.errors() == []
        warnings = [m for st, _, m in s.messages if st == 1 and "static_correction" in m]
        assert warnings and "K3 = 0" in warnings[0]
        assert s.get("fv1") == 0.0  # the free hinge's rigid mode
        assert s.get("theta3_joint") > math.pi / 6  # the torque turns the free link 3
        _no_percent(s)


BAD_INPUTS = [(n, NAN) for n in v3.INPUTS] + [(n, INF) for n in ("tau2", "tip_force_z", "omega3", "alpha2")]
BAD_INPUTS += [("theta2", -0.1), ("theta2", 3.2), ("theta3", 3.2), ("theta3", -3.2), ("theta2", 1e-4),
               ("tip_force_x", 1e301)]


@pytest.mark.parametrize("name, value", BAD_INPUTS)
def test_a_bad_input_is_logged_at_once_and_the_next_step_discarded(fmu3d, unzipped3d, name, value):
    with Slave(fmu3d, {"joint_motion": 1}, unzipdir=unzipped3d) as s:
        s.step(1e-3)
        good = s.get(name)
        before = s.get(*OUT)
        n_msgs = len(s.errors())
        s.set(**{name: value})
        logged = s.errors()[n_msgs:]
        assert logged and name in logged[0] and repr(value) in logged[0], s.messages
        with pytest.raises(FMICallException) as exc:
            s.step(1e-3)
        assert exc.value.status == fmi2Discard
        assert s.get(*OUT) == before  # not advanced
        assert all(math.isfinite(x) for x in before)
        s.set(**{name: good})  # corrected: the host goes on
        s.step(1e-3)
        assert all(math.isfinite(x) for x in s.get(*OUT))
        _no_percent(s)


def test_theta2_near_the_vertical_is_allowed_with_a_clamped_joint1(fmu3d, unzipped3d):
    with Slave(fmu3d, {"joint1": 0, "theta2": 1e-4}, unzipdir=unzipped3d) as s:
        s.step(1e-3)
        s.set(theta2=0.0)
        s.step(1e-3)
        assert s.errors() == []


def test_a_fixed_parameter_set_during_the_run_is_refused_and_the_next_step_discarded(fmu3d, unzipped3d):
    with Slave(fmu3d, unzipdir=unzipped3d) as s:
        s.step(1e-3)
        for name, value in (("K2", 50.0), ("gravity", True), ("n_modes_vertical", 6), ("joint3", 0)):
            with pytest.raises(FMICallException) as exc:  # fmi2Error, as the native FMU
                s.set(**{name: value})
            assert exc.value.status == fmi2Error
            assert any(name in m and "fixed parameter" in m for m in s.errors())
            with pytest.raises(FMICallException) as exc:
                s.step(1e-3)
            assert exc.value.status == fmi2Discard
            s.step(1e-3)  # once only
        with pytest.raises(FMICallException):  # an output cannot be set
            s.set(tip_x=1.0)
        assert any("tip_x" in m and "cannot be set" in m for m in s.errors())
        with pytest.raises(FMICallException):
            s.step(1e-3)
        s.step(1e-3)
        _no_percent(s)


def test_damping_ratio_is_tunable_with_the_state_carried(fmu3d, unzipped3d):
    dt, n1, n2 = 1e-3, 100, 200
    spec = Spec3D(P, PinnedSpring(K1=100.0), SpringHinge(K=100.0), SpringHinge(K=100.0))
    st = Arm3DStepper(spec, 0.0, math.pi / 2, math.pi / 6, damping_ratio=0.0, shared=False)
    ref = []
    for k in range(n1 + n2):
        if k == n1:
            st.engine.zeta = 0.2
            st.engine._M = None  # the step coefficients rebuilt, as the FMU does
        st.step(dt, theta1=0.0, theta2=math.pi / 2, theta3=math.pi / 6, tau2=1.0 if k < 30 else 0.0)
        ref.append(_stepper_outputs(st))
    with Slave(fmu3d, unzipdir=unzipped3d) as s:
        Y = []
        for k in range(n1 + n2):
            if k == n1:
                s.set(damping_ratio=0.2)
            s.set(tau2=1.0 if k < 30 else 0.0)
            s.step(dt)
            Y.append(s.get(*OUT))
        assert s.errors() == []
    ref, Y = np.array(ref), np.array(Y)
    scale = np.where(np.ptp(ref, axis=0) > 0, np.ptp(ref, axis=0), 1.0)
    assert (np.abs(Y - ref).max(axis=0) / scale).max() <= 1e-12
    st = Arm3DStepper(spec, 0.0, math.pi / 2, math.pi / 6, damping_ratio=0.0, shared=False)  # without the change
    same = np.array([_stepper_outputs(st) if st.step(dt, theta1=0.0, theta2=math.pi / 2, theta3=math.pi / 6,
                                                     tau2=1.0 if k < 30 else 0.0) else None for k in range(n1 + n2)])
    k = OUT.index("tip_vertical")
    assert np.array_equal(same[:n1], Y[:n1]) and np.abs(same[n1:, k] - Y[n1:, k]).max() > 0.1 * scale[k]


# --- FMU state -------------------------------------------------------------------------------------
def _drive(s, n, k0=0):
    out = []
    for k in range(k0, k0 + n):
        t = k * 1e-3
        s.set(theta1=0.1 * math.sin(3 * t), theta2=1.2 + 0.05 * math.sin(2 * t), theta3=0.5 - 0.1 * t,
              tau2=0.5 if k % 200 < 20 else 0.0, tau3=0.2 if k % 150 < 10 else 0.0, tip_force_y=0.1)
        s.step(1e-3)
        out.append(s.get(*(OUT + ["energy"])))
    return np.array(out)


def test_state_round_trips_are_bit_exact(fmu3d, unzipped3d):
    with Slave(fmu3d, {"damping_ratio": 0.01, "gravity": True, "gravity_stiffness": False, "K2": 300.0},
               unzipdir=unzipped3d) as s:
        _drive(s, 300)
        st = s.fmu.getFMUstate()
        t_saved = s.time
        a = _drive(s, 300, 300)
        s.fmu.setFMUstate(st)
        s.time = t_saved
        b = _drive(s, 300, 300)
        blob = s.fmu.serializeFMUstate(st)
        s.fmu.freeFMUstate(st)
        with Slave(fmu3d, unzipdir=unzipped3d, instance_name="fresh") as fresh:
            fresh.fmu.setFMUstate(fresh.fmu.deSerializeFMUstate(blob))
            fresh.time = t_saved
            assert fresh.get("K2") == 300.0 and fresh.get("gravity") == 1  # parameters travel with the state
            c = _drive(fresh, 300, 300)
    assert np.array_equal(a, b) and np.array_equal(a, c)
    assert np.abs(a[:, OUT.index("tip_horizontal")]).max() > 0 and np.abs(a[:, OUT.index("tip_vertical")]).max() > 0


# --- reference files ---------------------------------------------------------------------------------
REF_START = {"joint1": 1, "K1": 100.0, "joint2": 1, "K2": 200.0, "joint3": 1, "K3": 100.0, "gravity": True,
             "g": 9.81, "gravity_stiffness": False, "n_modes": 4, "n_modes_vertical": 4, "damping_ratio": 0.02, "static_correction": True,
             "tip_second_order": False}  # the reference is the linear model (modal alone)
REF_ANGLES = {"theta1": 0.2, "theta2": 1.2, "theta3": 0.5}
REF_COLUMNS = ("tip_x", "tip_y", "tip_z", "tip_horizontal", "tip_outward", "tip_vertical", "strain_link2_h",
               "strain_link2_v", "strain_link3_v", "joint1_reaction_torque", "joint2_reaction_torque",
               "joint3_reaction_torque", "theta2_joint", "theta3_joint", "sag_z", "f1", "fv1")
REF_OPTS = {"StepSize": 1e-3, "StartTime": 0.0, "StopTime": 1.0, "RelTol": 1e-6}
#: input rows (time, tau1, tau2, tau3, tip_force_x, tip_force_y, tip_force_z); a repeated time is a step
REF_INPUT_ROWS = [(0.0, 0, 0, 0, 0, 0, 0), (0.1, 0, 0, 0, 0, 0, 0), (0.1, 0.5, 1.0, 0, 0, 0, 0),
                  (0.15, 0.5, 1.0, 0, 0, 0, 0), (0.15, 0, 0, -0.5, 0, 0, 0), (0.2, 0, 0, -0.5, 0, 0, 0),
                  (0.2, 0, 0, 0, 0, 0, 0), (0.5, 0, 0, 0, 0, 0, 0), (0.5, 0, 0, 0, 0.3, -0.2, 0.4),
                  (1.0, 0, 0, 0, 0.3, -0.2, 0.4)]
_IN_NAMES = ("tau1", "tau2", "tau3", "tip_force_x", "tip_force_y", "tip_force_z")


def _held_inputs(t):
    """The loads held over [t, t + dt] as fmpy applies the table at t (the later row at a repeated time)."""
    out = np.zeros((t.size, 6))
    for k, tk in enumerate(t):
        row = [r for r in REF_INPUT_ROWS if r[0] <= tk + 1e-9][-1]
        out[k] = row[1:]
    return out


def reference_outputs(params=None):
    """The reference run's outputs from modal alone (no fmu code): both planes' exact responses to the
    piecewise-constant loads at the fixed configuration (joints at rest, so the planes are uncoupled),
    the arm starting at rest in its sag, mapped to the base frame by docs/model.md 11.5."""
    p = P if params is None else params
    th1, th2, th3 = REF_ANGLES["theta1"], REF_ANGLES["theta2"], REF_ANGLES["theta3"]
    g = REF_START["g"]
    dt = REF_OPTS["StepSize"]
    n = int(round(REF_OPTS["StopTime"] / dt))
    t = np.arange(n + 1) * dt
    L = _held_inputs(t)
    h = solve_modes(p, theta2=th2, theta3=th3, joint=PinnedSpring(K1=REF_START["K1"]), n_modes=4)
    v = solve_vertical_modes(p, theta3=th3, shoulder=SpringHinge(K=REF_START["K2"]),
                             elbow=SpringHinge(K=REF_START["K3"]), n_modes=4)
    hm, vm = ModalModel(h), VerticalLoadModel(v)
    model = CoupledModalModel(hm, vm, interplane_coupling(h, v, theta2=th2), damping_ratio=REF_START["damping_ratio"])
    c1, s1 = math.cos(th1), math.sin(th1)
    b3 = th2 - th3
    sb, cb = math.sin(b3), math.cos(b3)
    u = np.zeros((t.size, model.n_inputs))
    for k in range(t.size):
        tau1, tau2, tau3, fx, fy, fz = L[k]
        f_h, f_r = -s1 * fx + c1 * fy, c1 * fx + s1 * fy
        u[k, :2] = tau1, f_h
        u[k, 5:] = vertical_inputs(theta2=th2, tau2=tau2, tau3=tau3, tip_force_axial=f_r * sb + fz * cb,
                                   tip_force_normal=-f_r * cb + fz * sb, g=g)
    ug = u[0, 5:]
    q0 = np.zeros(model.n)
    q0[4:] = vm.B @ ug / vm.omega**2
    yr, _ = model.simulate(t, u, q0=q0)
    y = yr.copy()
    y[1:] += (u[:-1] - u[1:]) @ model.D.T  # at t_k+1 the feedthrough of the load held over the step
    yv = y[:, 7:]
    out_r, up = yv[:, 0] * sb - yv[:, 1] * cb, yv[:, 0] * cb + yv[:, 1] * sb
    hz = y[:, 0]
    sag = vm.static_outputs(np.r_[np.zeros(8), ug[8:10], np.zeros(3)])
    cols = {"tip_x": out_r * c1 - hz * s1, "tip_y": out_r * s1 + hz * c1, "tip_z": up, "tip_horizontal": hz,
            "tip_outward": out_r, "tip_vertical": up, "strain_link2_h": y[:, 2], "strain_link2_v": yv[:, 4],
            "strain_link3_v": yv[:, 5], "joint1_reaction_torque": y[:, 5], "joint2_reaction_torque": -yv[:, 6],
            "joint3_reaction_torque": yv[:, 7], "theta2_joint": th2 - yv[:, 2], "theta3_joint": th3 + yv[:, 3],
            "sag_z": np.full(t.size, sag[0] * cb + sag[1] * sb), "f1": np.full(t.size, h.omega[0] / (2 * math.pi)),
            "fv1": np.full(t.size, v.omega[0] / (2 * math.pi))}
    res = np.zeros(t.size, dtype=[("time", float)] + [(c, float) for c in REF_COLUMNS])
    res["time"] = t
    for c in REF_COLUMNS:
        res[c] = cols[c]
    return res


def _input_table():
    rates = ("omega1", "alpha1", "omega2", "alpha2", "omega3", "alpha3")  # zero: a column for every input
    names = ("time",) + tuple(REF_ANGLES) + _IN_NAMES + rates
    tab = np.zeros(len(REF_INPUT_ROWS), dtype=[(n, float) for n in names])
    for k, row in enumerate(REF_INPUT_ROWS):
        tab[k] = (row[0], *REF_ANGLES.values(), *row[1:], *([0.0] * len(rates)))
    assert set(names[1:]) == set(v3.INPUTS)
    return tab


def write_reference(folder=REF_DIR):
    """Write the reference files (inputs, options, start values, reference outputs)."""
    folder.mkdir(parents=True, exist_ok=True)
    tab = _input_table()
    with open(folder / "FlexArm3D_in.csv", "w", newline="") as f:
        w = csv.writer(f, quoting=csv.QUOTE_NONNUMERIC)
        w.writerow(tab.dtype.names)
        for row in tab:
            w.writerow([float(x) for x in row])
    res = reference_outputs()
    with open(folder / "FlexArm3D_ref.csv", "w", newline="") as f:
        w = csv.writer(f, quoting=csv.QUOTE_NONNUMERIC)
        w.writerow(res.dtype.names)
        for row in res:
            w.writerow([float(x) for x in row])
    (folder / "FlexArm3D_ref.opt").write_text("".join(f"{k},{v!r}\n" for k, v in REF_OPTS.items()))
    sv = dict(REF_START, **REF_ANGLES)
    sv.update({k: getattr(P, k) for k in ArmParameters.field_names(vertical=True) if getattr(P, k) is not None})
    (folder / "FlexArm3D_start_values.json").write_text(json.dumps(sv, indent=1) + "\n")


def _read_csv(path):
    from fmpy.util import read_csv

    return read_csv(str(path))


def test_reference_files_are_complete_and_not_stale():
    names = {p.name for p in REF_DIR.iterdir()}
    assert {"README.md", "FlexArm3D_in.csv", "FlexArm3D_ref.csv", "FlexArm3D_ref.opt",
            "FlexArm3D_start_values.json"} <= names
    stored = _read_csv(REF_DIR / "FlexArm3D_ref.csv")
    assert stored.dtype.names == ("time",) + REF_COLUMNS
    sv = json.loads((REF_DIR / "FlexArm3D_start_values.json").read_text())
    fresh = reference_outputs(ArmParameters(**{k: sv[k] for k in ArmParameters.field_names(vertical=True) if k in sv}))
    for c in REF_COLUMNS:
        assert np.abs(fresh[c] - stored[c]).max() <= 1e-12 * np.abs(fresh[c]).max(), c
    opts = dict(line.split(",") for line in (REF_DIR / "FlexArm3D_ref.opt").read_text().split())
    assert {k: float(v) for k, v in opts.items()} == REF_OPTS


def test_simulate_fmu_reproduces_the_reference(fmu3d):
    from fmpy import simulate_fmu
    from fmpy.util import validate_result

    sv = json.loads((REF_DIR / "FlexArm3D_start_values.json").read_text())
    inputs = _read_csv(REF_DIR / "FlexArm3D_in.csv")
    reference = _read_csv(REF_DIR / "FlexArm3D_ref.csv")
    res = simulate_fmu(str(fmu3d), start_time=REF_OPTS["StartTime"], stop_time=REF_OPTS["StopTime"],
                       output_interval=REF_OPTS["StepSize"], input=inputs, start_values=sv, output=list(REF_COLUMNS))
    t = reference["time"]
    idx = np.searchsorted(res["time"], t - 1e-9, side="left")
    assert np.allclose(res["time"][idx], t, rtol=0, atol=1e-9)
    got = res[idx]
    for c in REF_COLUMNS:
        peak = np.abs(reference[c]).max()
        assert np.abs(got[c] - reference[c]).max() <= 1e-9 * peak, (c, np.abs(got[c] - reference[c]).max() / peak)
    assert validate_result(got, reference) == 0


if __name__ == "__main__":
    if sys.argv[1:] == ["--write"]:
        write_reference()
        print(f"wrote {REF_DIR}")
    else:
        print("usage: python tests/test_fmu3d.py --write")
