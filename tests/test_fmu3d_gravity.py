"""FlexArm3D with gravity's stiffness (Spec3D.gravity, the FMU parameter gravity_stiffness): the nodes' modes are
the preloaded vertical ones (of theta2 and theta3) and the horizontal gravity modes about the sag, with their exact
static correction (the sag equals the exact preloaded static solve for 2 modes as for 12); gravity_stiffness = false
and gravity off are unchanged; the native FlexArm3DNative refuses gravity_stiffness = true with gravity = true at
exitInitializationMode with fmi2Error and a message; against the exudyn witness (slow): the static sag and the
tau2 / tau3 pulses about it."""

from __future__ import annotations

import math
import shutil
import tempfile

import numpy as np
import pytest
from fmpy.fmi2 import fmi2Error, fmi2OK

from fmu.engine3d import Arm3DStepper, Spec3D
from fmu.testing import Slave
from modal import ArmParameters, Clamped, PinnedSpring, SpringHinge, solve_modes, solve_vertical_modes
from modal.vertical import PreloadedVerticalFrequencyEquation
from modal.vertical_loads import gravity_load, vertical_forced_fields

P = ArmParameters.preset()
PAPER = ArmParameters.preset("paper")
G = 9.81


def _spec(gravity, n_v=4, shoulder=SpringHinge(K=100.0), elbow=SpringHinge(K=100.0), params=P):
    return Spec3D(params, PinnedSpring(K1=100.0), shoulder, elbow, n_horizontal=3, n_vertical=n_v, gravity=gravity)


def test_node_modes_are_the_gravity_modes_of_both_planes():
    th2, th3 = 1.1, 0.6
    s = Arm3DStepper(_spec(G), 0.0, th2, th3, g=G, shared=False)
    h = solve_modes(P, theta2=th2, theta3=th3, joint=PinnedSpring(K1=100.0), n_modes=3, gravity=G, sag=True)
    v = solve_vertical_modes(P, theta3=th3, shoulder=SpringHinge(K=100.0), elbow=SpringHinge(K=100.0), n_modes=4,
                             gravity=G, theta2=th2)
    np.testing.assert_allclose(s.engine.omega, np.r_[h.omega, v.omega], rtol=1e-12)
    plain = Arm3DStepper(_spec(0.0), 0.0, th2, th3, g=G, shared=False)
    assert np.abs(s.engine.omega / plain.engine.omega - 1.0).max() > 0.005   # the weights shift the modes


@pytest.mark.parametrize("th2, th3", [(1.1, 0.6), (0.4, 1.3), (2.6, -0.4)])
def test_sag_is_the_exact_preloaded_static_solve_with_few_modes_as_with_many(th2, th3):
    """The static correction is exact with the preload: the vertical sag (docs/model.md 11.5, linear tip) of
    the preloaded model with 2 or 12 vertical modes equals vertical_forced_fields on the preloaded equation."""
    sh, el = SpringHinge(K=100.0), SpringHinge(K=100.0)
    eq = PreloadedVerticalFrequencyEquation(P, th3, sh, el, gravity=G, theta2=th2)
    f = vertical_forced_fields(eq, 0.0, [gravity_load(P, theta2=th2, theta3=th3, shoulder=sh, elbow=el, g=G)])
    u, w = f.tip_displacement[0]
    b3 = th2 - th3
    ref = np.array([u * math.sin(b3) - w * math.cos(b3), u * math.cos(b3) + w * math.sin(b3)])   # outward, up
    for n_v in (2, 12):
        s = Arm3DStepper(_spec(G, n_v), 0.0, th2, th3, g=G, shared=False, second_order=False)
        y = s.outputs()
        np.testing.assert_allclose([y["sag_x"], y["sag_z"]], ref, rtol=1e-9, atol=1e-12)
        assert abs(y["sag_y"]) < 1e-15 and abs(y["tip_z"] - y["sag_z"]) < 1e-12   # theta1 = 0: plane x-z; at rest
    plain = Arm3DStepper(_spec(0.0), 0.0, th2, th3, g=G, shared=False, second_order=False).outputs()
    assert abs(plain["sag_z"] / ref[1] - 1.0) > 1e-3   # the linear sag differs (the preload's P-delta)


def test_a_pulse_about_the_sag_decays_back_to_it_and_the_stepper_checks_g():
    s = Arm3DStepper(_spec(G), 0.0, 1.2, 0.5, g=G, damping_ratio=1.0, shared=False)
    y0 = s.outputs()
    for k in range(3000):
        y = s.step(1e-3, theta1=0.0, theta2=1.2, theta3=0.5, tau2=1.0 if k < 20 else 0.0,
                   tau3=-0.5 if 10 <= k < 30 else 0.0)
        if k == 100:
            assert abs(y["tip_z"] - y0["tip_z"]) > 1e-4
    assert abs(y["tip_z"] - y0["tip_z"]) < 1e-6 and abs(y["tip_x"] - y0["tip_x"]) < 1e-6
    with pytest.raises(ValueError, match="g = 1.0 m/s\\^2 is not allowed with spec.gravity = 9.81"):
        Arm3DStepper(_spec(G), 0.0, 1.2, 0.5, g=1.0, shared=False)


# --- the FMUs ------------------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def python3d():
    from fmu.build import build_fmu

    tmp = tempfile.mkdtemp(prefix="flexarm_fmu3d_gravity_test_")
    try:
        yield build_fmu(tmp, model="3d")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


OUT = ("tip_x", "tip_y", "tip_z", "strain_link2_v", "joint2_reaction_torque", "sag_z", "f1", "f2", "fv1", "fv2")


def _run(fmu, sv, n=200):
    with Slave(fmu, dict(sv, theta2=1.1, theta3=0.6)) as s:
        assert all(st == fmi2OK for _, st in s.init_statuses), s.messages
        rows = [s.get(*OUT)]
        for k in range(n):
            s.set(tau2=0.5 if k < 20 else 0.0, tau3=-0.3 if 10 <= k < 40 else 0.0)
            s.step(1e-3)
            rows.append(s.get(*OUT))
        assert s.errors() == []
        return np.array(rows)


def test_fmu_gravity_stiffness_default_gives_the_gravity_modes_and_false_the_linear_sag(python3d):
    base = {"joint1": 1, "K1": 100.0, "joint2": 1, "K2": 100.0, "joint3": 1, "K3": 100.0, "gravity": True,
            "n_modes": 3, "n_modes_vertical": 4, "tip_second_order": False}
    on = _run(python3d, base)
    off = _run(python3d, dict(base, gravity_stiffness=False))
    h = solve_modes(PAPER, theta2=1.1, theta3=0.6, joint=PinnedSpring(K1=100.0), n_modes=3, gravity=G, sag=True)
    v = solve_vertical_modes(PAPER, theta3=0.6, shoulder=SpringHinge(K=100.0), elbow=SpringHinge(K=100.0),
                             n_modes=4, gravity=G, theta2=1.1)
    v0 = solve_vertical_modes(PAPER, theta3=0.6, shoulder=SpringHinge(K=100.0), elbow=SpringHinge(K=100.0),
                              n_modes=4)
    i = {n: k for k, n in enumerate(OUT)}
    np.testing.assert_allclose(on[0, [i["f1"], i["f2"]]], h.frequencies_hz[:2], rtol=1e-12)
    np.testing.assert_allclose(on[0, [i["fv1"], i["fv2"]]], v.frequencies_hz[:2], rtol=1e-12)
    np.testing.assert_allclose(off[0, [i["fv1"], i["fv2"]]], v0.frequencies_hz[:2], rtol=1e-12)
    eq = PreloadedVerticalFrequencyEquation(PAPER, 0.6, SpringHinge(K=100.0), SpringHinge(K=100.0), gravity=G,
                                            theta2=1.1)
    f = vertical_forced_fields(eq, 0.0, [gravity_load(PAPER, theta2=1.1, theta3=0.6, shoulder=SpringHinge(K=100.0),
                                                      elbow=SpringHinge(K=100.0), g=G)])
    u, w = f.tip_displacement[0]
    assert on[0, i["sag_z"]] == pytest.approx(u * math.cos(0.5) + w * math.sin(0.5), rel=1e-9)
    assert abs(on[0, i["sag_z"]] / off[0, i["sag_z"]] - 1.0) > 1e-3
    assert np.ptp(on[:, i["tip_z"]]) > 1e-5   # the pulses move it


def test_fmu_gravity_off_is_unchanged_by_gravity_stiffness(python3d):
    base = {"joint2": 1, "K2": 100.0, "joint3": 1, "K3": 100.0, "gravity": False, "n_modes": 3,
            "n_modes_vertical": 4}
    a = _run(python3d, base, n=100)
    b = _run(python3d, dict(base, gravity_stiffness=False), n=100)
    assert np.array_equal(a, b)


@pytest.fixture(scope="module")
def native():
    from fmu.native.testing import native_fmu3d

    return native_fmu3d()


def test_native_refuses_gravity_stiffness_with_gravity_at_exit_initialization(native):
    with Slave(native, {"gravity": True}) as s:   # gravity_stiffness at its default, true
        st = s.init_statuses
        assert all(x == fmi2OK for _, x in st[:-1]) and st[-1] == ("exitInitializationMode", fmi2Error), st
        errs = [m for x, _, m in s.messages if x >= 2]
        assert any("gravity_stiffness = true is not allowed with gravity = true" in m for m in errs), errs
    for sv in ({"gravity": True, "gravity_stiffness": False}, {"gravity": False}, {"gravity": False,
                                                                                  "gravity_stiffness": True}):
        with Slave(native, sv) as s:
            assert all(x == fmi2OK for _, x in s.init_statuses), (sv, s.messages)
            s.step(1e-3)
            assert s.errors() == []


def test_native_equals_the_python_fmu_with_gravity_stiffness_false(native, python3d):
    sv = {"joint1": 1, "K1": 100.0, "joint2": 1, "K2": 100.0, "joint3": 1, "K3": 100.0, "gravity": True,
          "gravity_stiffness": False, "n_modes": 3, "n_modes_vertical": 4}
    a, b = _run(native, sv, n=100), _run(python3d, sv, n=100)
    scale = np.maximum(np.abs(b).max(axis=0), 1e-30)
    assert (np.abs(a - b).max(axis=0) / scale).max() < 1e-9


# --- the exudyn witness --------------------------------------------------------------------------------------------
SERVO_CASES = [(1.2, 0.8, SpringHinge(K=100.0), Clamped()), (2.0, -0.6, Clamped(), SpringHinge(K=100.0)),
               (1.2, 0.8, SpringHinge(K=100.0), SpringHinge(K=100.0))]


@pytest.mark.slow
@pytest.mark.parametrize("theta2, theta3, shoulder, elbow", SERVO_CASES, ids=["s/c", "c/s", "s/s"])
def test_sag_with_gravity_stiffness_against_the_exudyn_static_sag(theta2, theta3, shoulder, elbow):
    """Servo joints K = 100 (the case where the linear sag is 1.0-1.4 % off the FE at g/10).

    Measured (|3-D sag - FE| / |FE|, second-order tip, 12 vertical modes, FE 32 elements per link, exact statics):
    g/10: gravity stiffness 0.033 / 0.018 / 0.033 %, linear sag 1.32 / 1.01 / 1.41 %; g: 3.7 / 0.78 / 3.9 %
    against 10.6 / 10.8 / 11.4 % (at g the sag is 150-230 mm, a fifth of the arm: what remains is the weights'
    nonlinear geometry, e.g. the servo's own turn by M/K, which no linear model about the commanded
    configuration has). The FE's mesh error: 16 against 32 elements changes these by 0.013-0.025 points (second
    order: about a quarter of that left at 32), so 0.1 % at g/10 is three times the measured error and five times
    the mesh's; 5 % at g is above the measured 3.9 % and half the linear sag's error."""
    from fe_reference.arm3d import fe_gravity_sag

    for g, tol, lin_min in ((0.981, 1e-3, 0.009), (9.81, 0.05, 0.1)):
        fe = fe_gravity_sag(P, theta2=theta2, theta3=theta3, shoulder=shoulder, elbow=elbow, g=g).tip_displacement
        err = {}
        for gs in (0.0, g):
            s = Arm3DStepper(Spec3D(P, Clamped(), shoulder, elbow, n_horizontal=4, n_vertical=12, gravity=gs), 0.0,
                             theta2, theta3, g=g, shared=False)
            y = s.outputs()
            err[gs] = np.linalg.norm(np.array([y["sag_x"], y["sag_y"], y["sag_z"]]) - fe) / np.linalg.norm(fe)
        assert err[g] < tol, (g, err)
        assert err[0.0] > lin_min, (g, err)   # the linear sag is off by more (so the check can tell them apart)


def _pulse_errors(name, g, elements_per_link=32):
    """|3-D tip (dynamic part) - FE| / FE peak for the tau2 / tau3 pulse about the sag, linear sag and gravity
    stiffness; the FE (fe_reference.arm3d.simulate_arm3d with gravity) starts at rest in its static sag."""
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    if str(root / "benchmarks") not in sys.path:
        sys.path.insert(0, str(root / "benchmarks"))
    import arm3d_fe as bench
    from fe_reference.arm3d import simulate_arm3d

    case = bench.cases()[name]
    fe = simulate_arm3d(P, theta2=case.theta2, theta3=case.theta3, joint2=case.joint2, joint3=case.joint3,
                        gravity=True, g=g, t_end=case.t_end, step=bench.STEP, elements_per_link=elements_per_link)
    t = fe.t
    dt = t[1] - t[0]
    tau2 = np.zeros_like(t) if case.tau2 is None else np.array([case.tau2(x) for x in t], dtype=float).ravel()
    tau3 = np.zeros_like(t) if case.tau3 is None else np.array([case.tau3(x) for x in t], dtype=float).ravel()
    ref = np.stack([fe.tip_horizontal, fe.tip_radial, fe.tip_vertical], axis=1)
    ref = ref - ref[0]
    out = {}
    for gs in (0.0, g):
        s = Arm3DStepper(Spec3D(P, Clamped(), case.shoulder, case.elbow, n_horizontal=20, n_vertical=20, gravity=gs),
                         0.0, case.theta2, case.theta3, g=g, shared=False)
        rows = [s.outputs()]
        for k in range(t.size - 1):
            rows.append(s.step(dt, theta1=0.0, theta2=case.theta2, theta3=case.theta3, tau2=tau2[k], tau3=tau3[k]))
        lin = np.array([[r["tip_horizontal"], r["tip_outward"], r["tip_vertical"]] for r in rows])
        lin = lin - lin[0]
        out[gs] = float(np.linalg.norm(lin - ref, axis=1).max() / np.linalg.norm(ref, axis=1).max())
    return out


@pytest.mark.slow
@pytest.mark.parametrize("name, tol", [("tau2 pulse", 0.015), ("tau3 pulse", 0.04)])
def test_joint_pulses_about_the_sag_against_the_exudyn_arm(name, tol):
    """Servo shoulder (tau2) / elbow (tau3) K = 100, theta2 = 90 deg, theta3 = 60 / 30 deg, half-sine 1 N m 20 ms
    (benchmarks/arm3d_fe.py's cases) about the sag at g/10, 3-D tip, 20 + 20 modes, FE 32 elements, 0.5 ms.

    Measured (% of the FE's peak): tau2 gravity stiffness 0.94, linear sag 0.86 (gravity off: 0.38); tau3 2.85
    and 3.23 (gravity off 1.07, most of it the FE's own error on the 51 Hz mode: 16 elements give 5.4 / 5.6).
    At g: tau2 10.7 / 7.0, tau3 22.6 / 26.5. The pulses are not helped the way the static sag is: the
    part of the difference that grows linearly with g is the sagged geometry of the vertical plane (the links'
    static curvature coupling their bending and stretching, and their turn; the vertical modes carry the
    preload about the undeformed links, docs/model.md 10.9), which neither FMU variant has. The bounds are the
    measured values plus the FE's mesh error (about 0.5 point for tau2, 1 point for tau3 at 32 elements)."""
    err = _pulse_errors(name, 0.981)
    assert err[0.981] < tol, err
    assert abs(err[0.981] - err[0.0]) < 0.01, err   # the preload's share of a pulse at g/10 is small
