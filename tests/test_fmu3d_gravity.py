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
from fmu.driver import Slave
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


def _elastica_tip(p, th2, th3, K2, K3, g):
    """The exact static tip sag (outward, up) [m] by shooting, independent of modal.gravity.SaggedState: theta' = M/EIv,
    M' = -g m_b sin(theta) (scipy DOP853, secant on M(0) for M = 0 at the tip), the servos turning by M/K at the
    shoulder and the elbow, the positions integrated along."""
    from scipy.integrate import solve_ivp

    EI2v, EI3v = p.in_plane_rigidities()
    links = ((p.L2, p.rho2, p.Mc + p.rho3 * p.L3 + p.Mtip, EI2v), (p.L3, p.rho3, p.Mtip, EI3v))

    def shoot(M0):
        th, M, pos = th2 + M0 / K2, M0, np.zeros(2)
        for k, (L, rho, lump, EI) in enumerate(links):
            f = lambda x, y, L=L, rho=rho, lump=lump, EI=EI: [y[1] / EI, -g * (rho * (L - x) + lump) * math.sin(y[0]),  # noqa: E731
                                                         math.sin(y[0]), math.cos(y[0])]
            s = solve_ivp(f, (0.0, L), [th, M, 0.0, 0.0], method="DOP853", rtol=1e-12, atol=1e-14)
            pos += s.y[2:, -1]
            th, M = s.y[0, -1] - (th3 - s.y[1, -1] / K3 if k == 0 else 0.0), s.y[1, -1]
        return M, pos

    a, b = 0.0, 1.0
    fa, fb = shoot(a)[0], shoot(b)[0]
    for _ in range(50):
        if abs(fb) < 1e-12:
            break
        a, fa, b = b, fb, b - fb * (b - a) / (fb - fa)
        fb = shoot(b)[0]
    pos = shoot(b)[1]
    return pos - np.array([p.L2 * math.sin(th2) + p.L3 * math.sin(th2 - th3),
                           p.L2 * math.cos(th2) + p.L3 * math.cos(th2 - th3)])


@pytest.mark.parametrize("th2, th3", [(1.1, 0.6), (0.4, 1.3), (2.6, -0.4)])
def test_sag_is_the_exact_elastica_and_the_static_correction_exact_with_the_preload(th2, th3):
    """With gravity's stiffness the FMU's sag is the exact (nonlinear) static sag: equal, with 2 or 12 vertical
    modes, to an independent shooting of the elastica with the servos' turns (1e-8); at rest the tip is there.
    The linear part stays the exact preloaded static solution (vertical_forced_fields on the preloaded equation),
    which the sag leaves only by the weights' nonlinear geometry: their relative difference falls in proportion to g
    (1.1e-3 at g/100, 1.1e-4 at g/1000, down to the links' stretch, which only the linear model has, about 2e-5;
    13 % at g, where the linear sag is what the FMU had before)."""
    sh, el = SpringHinge(K=100.0), SpringHinge(K=100.0)
    ref = _elastica_tip(P, th2, th3, 100.0, 100.0, G)
    for n_v in (2, 12):
        s = Arm3DStepper(_spec(G, n_v), 0.0, th2, th3, g=G, shared=False, second_order=False)
        y = s.outputs()
        np.testing.assert_allclose([y["sag_x"], y["sag_z"]], ref, rtol=1e-8, atol=1e-12)
        assert abs(y["sag_y"]) < 1e-15 and abs(y["tip_z"] - y["sag_z"]) < 1e-12   # theta1 = 0: plane x-z; at rest
        assert abs(y["tip_x"] - y["sag_x"]) < 1e-12
        # the linear model's own static solution is the exact preloaded one
        np.testing.assert_allclose(s._sag_in_plane(), _preloaded_linear_sag(th2, th3, sh, el, G), rtol=1e-9,
                                   atol=1e-12)
    rel = []
    for g in (G / 100, G / 1000):
        small = Arm3DStepper(_spec(g), 0.0, th2, th3, g=g, shared=False, second_order=False)
        exact, lin = np.array(small.engine.exact_sag), np.array(small._sag_in_plane())
        rel.append(np.linalg.norm(exact - lin) / np.linalg.norm(exact))
    assert rel[0] < 3e-3 and rel[1] < 3e-4 and rel[0] > 5 * rel[1]   # alike to first order (the rest: EA, 2e-5)
    plain = Arm3DStepper(_spec(0.0), 0.0, th2, th3, g=G, shared=False, second_order=False).outputs()
    assert abs(plain["sag_z"] / ref[1] - 1.0) > 1e-3   # the linear sag about the unloaded arm differs


def _preloaded_linear_sag(th2, th3, sh, el, g):
    eq = PreloadedVerticalFrequencyEquation(P, th3, sh, el, gravity=g, theta2=th2)
    f = vertical_forced_fields(eq, 0.0, [gravity_load(P, theta2=th2, theta3=th3, shoulder=sh, elbow=el, g=g)])
    u, w = f.tip_displacement[0]
    b3 = th2 - th3
    return np.array([u * math.sin(b3) - w * math.cos(b3), u * math.cos(b3) + w * math.sin(b3)])   # outward, up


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
    assert on[0, i["sag_z"]] == pytest.approx(_elastica_tip(PAPER, 1.1, 0.6, 100.0, 100.0, G)[1], rel=1e-8)  # exact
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

    Measured (|3-D sag - FE| / |FE|, 12 vertical modes, FE 32 elements per link): with gravity's stiffness the
    sag is the exact elastica (the servos' turns by M/K included): 0.0045 / 0.0083 / 0.0044 % at g/10 and
    0.0049 / 0.0077 / 0.0048 % at g (a 150-230 mm sag), the rest being the FE's mesh and the links' stretch,
    which the inextensible elastica leaves out (about 5e-5). The linear sag about the unloaded arm: 1.32 / 1.01 /
    1.41 % at g/10, 10.6 / 10.8 / 11.4 % at g. So 5e-4 is six times the largest measured error."""
    from fe_reference.arm3d import fe_gravity_sag

    for g, tol, lin_min in ((0.981, 5e-4, 0.009), (9.81, 5e-4, 0.1)):
        fe = fe_gravity_sag(P, theta2=theta2, theta3=theta3, shoulder=shoulder, elbow=elbow, g=g).tip_displacement
        err = {}
        for gs in (0.0, g):
            s = Arm3DStepper(Spec3D(P, Clamped(), shoulder, elbow, n_horizontal=4, n_vertical=12, gravity=gs), 0.0,
                             theta2, theta3, g=g, shared=False)
            y = s.outputs()
            err[gs] = np.linalg.norm(np.array([y["sag_x"], y["sag_y"], y["sag_z"]]) - fe) / np.linalg.norm(fe)
        assert err[g] < tol, (g, err)
        assert err[0.0] > lin_min, (g, err)   # the linear sag is off by more (so the check can tell them apart)


def _pulse_errors(name, g):
    """flexarm/validation/arm3d_fe.py's pulse_errors_about_the_sag (the FE and the stepper, one function for both)."""
    from flexarm.validation.arm3d_fe import pulse_errors_about_the_sag

    return pulse_errors_about_the_sag(name, g)


@pytest.mark.slow
@pytest.mark.parametrize("name, tol", [("tau2 pulse", 0.015), ("tau3 pulse", 0.04)])
def test_joint_pulses_about_the_sag_against_the_exudyn_arm(name, tol):
    """Servo shoulder (tau2) / elbow (tau3) K = 100, theta2 = 90 deg, theta3 = 60 / 30 deg, half-sine 1 N m 20 ms
    (flexarm/validation/arm3d_fe.py's cases) about the sag at g/10, 3-D tip, 20 + 20 modes, FE 32 elements, 0.5 ms.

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
