"""The 3-D arm's model (fmu.engine3d.Arm3DStepper: what FlexArm3D runs, equal to it in tests/test_fmu3d.py) against the
exudyn 3-D witness (fe_reference.arm3d): in-plane pulses, slews of joint 2 and of all three joints, the inter-plane
Coriolis case and the gravity sag (flexarm/validation/arm3d_fe.py prints the same numbers)."""

import math

import numpy as np
import pytest

pytest.importorskip("exudyn")

from flexarm.validation import arm3d_fe as bench  # noqa: E402
from modal import Clamped, SpringHinge  # noqa: E402

CASES = bench.cases()


@pytest.mark.slow
@pytest.mark.parametrize("name", ["tau2 pulse", "tau3 pulse"])
def test_inplane_pulses_within_one_percent(name):
    # 48 elements per link and 0.2 ms: at 32 elements and 0.5 ms the FE itself is 1.4 % and -2.4 % off on the
    # 51 Hz mode the tau3 pulse excites (fe_reference/README.md)
    fe = bench.run_fe(CASES[name], elements_per_link=48, step=2e-4)
    e = bench.errors(fe, bench.run_linear(CASES[name], fe.t))
    assert e["tip_3d"] < 0.01, e
    assert e["tip_vertical"] < 0.01 and e["tip_outward"] < 0.01, e


@pytest.mark.slow
def test_joint2_slew_within_one_percent():
    fe = bench.run_fe(CASES["joint-2 slew"])
    lin = bench.run_linear(CASES["joint-2 slew"], fe.t)
    e = bench.errors(fe, lin)
    assert e["tip_3d"] < 0.01, e  # measured 0.70 %
    # the links' second-order shortening is what makes it: the linear tip alone is 2.9 % off
    case = CASES["joint-2 slew"]
    th2 = case.theta2 + case.joint2.motion.theta1(fe.t)
    th3 = np.full_like(fe.t, case.theta3)
    spec = bench.Spec3D(bench.P, Clamped(), n_horizontal=20, n_vertical=20)
    st = bench.Arm3DStepper(spec, 0.0, th2[0], th3[0], second_order=False)
    rows = [st.outputs()] + [st.step(fe.t[1], theta1=0.0, theta2=th2[k], theta3=th3[k]) for k in range(fe.t.size - 1)]
    linear = {k: np.array([r[k] for r in rows]) for k in rows[0]}
    assert bench.errors(fe, linear)["tip_3d"] > 0.02


@pytest.mark.slow
def test_coordinated_three_joint_slew_within_two_percent():
    fe = bench.run_fe(CASES["3-joint slew"])
    e = bench.errors(fe, bench.run_linear(CASES["3-joint slew"], fe.t))
    assert e["tip_3d"] < 0.02, e  # measured 0.86 % (tip 70 mm, 6.7 % of the arm's length)


@pytest.mark.slow
def test_interplane_coriolis_case_within_five_percent_and_the_horizontal_only_model_misses_it(interplane_fe):
    case = CASES["inter-plane"]
    fe = interplane_fe   # = bench.run_fe(case), shared with tests/test_fe_arm3d.py (conftest)
    lin = bench.run_linear(case, fe.t)
    post = fe.t >= 2.0
    peak = np.abs(fe.tip_horizontal[post]).max()
    err = np.abs(lin["tip_horizontal"] - fe.tip_horizontal)[post].max() / peak
    assert err < 0.05, err  # measured 2.8 %
    assert bench.errors(fe, lin)["tip_3d"] < 0.05
    only = bench.run_linear(case, fe.t, coupling=False)
    err_only = np.abs(only["tip_horizontal"] - fe.tip_horizontal)[post].max() / peak
    assert err_only > 0.5, err_only  # measured 69 %: most of the horizontal response comes through the plane


@pytest.mark.slow
@pytest.mark.parametrize("theta2, theta3, shoulder, elbow, g", [
    (math.pi / 2, 0.0, Clamped(), Clamped(), 0.981),
    (2.0, -0.6, Clamped(), Clamped(), 0.981),
    (1.2, 0.8, SpringHinge(K=100.0), Clamped(), 0.0981),
    (2.0, -0.6, Clamped(), SpringHinge(K=100.0), 0.0981),
])
def test_gravity_sag_within_one_percent(theta2, theta3, shoulder, elbow, g):
    # small sag: the linear sag leaves out the weights' P-delta (the preload's geometric stiffness, of relative
    # size g x first moment / K: 1.3 % at g/10 with a K = 100 servo shoulder, hence g/100 for the servo cases)
    lin, fe = bench.gravity_sag(theta2, theta3, shoulder, elbow, g=g)
    assert np.linalg.norm(lin - fe) < 0.01 * np.linalg.norm(fe), (lin, fe)
