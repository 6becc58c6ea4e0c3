"""The combined slew (the last joint-motion case): joint 1 turning while theta3 moves, the FMU against the exudyn witness.

The case and the numbers are those of ``flexarm.validation.combined_slew`` (imported from there, so the
test and the README's table measure the same thing): a 0.05 rad cycloidal slew of joint 1 in
0.4 s (clamped) while theta3 goes 30 -> 60 deg in 1 s (cycloidal), both from t = 0, on the default
arm with Jc held at Jc(30 deg); 2 s; FE 32 elements per link, h = 0.5 ms; FMU 10 modes, zero
damping, 0.5 ms steps, 0.25 deg configuration grid.
"""

import math

import numpy as np
import pytest

pytest.importorskip("exudyn")

from flexarm.validation import combined_slew as cs  # noqa: E402

# Case (a) (in-plane bending 100x stiffer, so no vertical vibration to feed back), measured
# max |FE - FMU| / peak over 2 s: tip 1.08 %, root moment 1.25 % at 32 el, h = 0.5 ms
# (1.07 % / 1.23 % at 64 el, h = 0.25 ms; 1.15 % / 1.31 % at 16 el). The discretization is
# known to 0.1 % of the peak: 32 -> 64 elements changes the FE by 0.097 % / 0.094 %, halving h by
# 0.004 % / 0.008 %, halving the FMU's step and grid by 0.010 % / 0.012 %, 10 -> 20 modes by
# 1e-6. So the ~1.1 % is the linear model's own, not numerical: it is proportional to the
# elbow's travel (15 deg: 0.56 %), independent of its rate (30 deg in 2 s: 1.14 %) and of the
# slew's amplitude (0.025 rad: 1.13 %), i.e. a kinematic term of the moving configuration, and
# the theta1 slew alone agrees to 0.19 % / 0.26 %. Bound: the measured value plus the
# discretization uncertainty plus a margin of a quarter: 1.5 % for both.
TOLERANCE_A = 0.015


@pytest.fixture(scope="module")
def combined():
    return cs.cases()["combined"]


@pytest.fixture(scope="module")
def fmu_combined(combined):
    return cs.fmu_response(combined)


def test_stiff_in_plane_fe_agrees_with_the_fmu(combined, fmu_combined):
    """Case (a): moving modes and the Coriolis load omega1 theta3' are what the FE sees, within 1.5 %."""
    fe = cs.fe_run(combined, stiff_inplane=True)
    dev = cs.deviation(fe, fmu_combined)
    assert dev["tip_deflection_elastic"] < TOLERANCE_A, dev
    assert dev["joint1_reaction_torque"] < TOLERANCE_A, dev
    # the elbow's motion matters: the combined response is not the theta1 slew's alone
    alone = cs.fmu_response(cs.cases()["theta1 alone"])
    for k in cs.COMPARED:
        assert np.abs(fmu_combined[k] - alone[k]).max() > 0.5 * np.abs(alone[k]).max(), k
    # the prescribed elbow arrived: link 3 lies at 60 deg in the turned plane (tip within 1 mm
    # of the rigid arm in the plane; the rest is the out-of-plane bending's foreshortening)
    assert np.abs(fe.tip_deflection_inplane).max() < 1e-3


def test_elbow_motion_alone_moves_nothing_horizontally():
    """theta3 moving with joint 1 at rest: no horizontal response at all (symmetry), but the isotropic
    arm vibrates in its plane by centimetres (the vertical subsystem), the stiff one by ~0.1 mm."""
    case = cs.cases()["theta3 alone"]
    fe_b = cs.fe_run(case, stiff_inplane=False, elements_per_link=16)
    fe_a = cs.fe_run(case, stiff_inplane=True, elements_per_link=16)
    for fe in (fe_a, fe_b):
        assert np.abs(fe.tip_deflection_elastic).max() < 1e-12
        assert np.abs(fe.joint1_reaction_torque).max() < 1e-9
    # measured (32 el): 22.7 mm peak, 10.9 mm residual after the move (b); 0.11 mm / 0.009 mm (a)
    late = fe_b.t > case.elbow.end
    assert np.abs(fe_b.tip_deflection_inplane).max() > 0.015
    assert np.abs(fe_b.tip_deflection_inplane[late]).max() > 0.007
    assert np.abs(fe_a.tip_deflection_inplane).max() < 0.2e-3


@pytest.mark.slow
def test_isotropic_fe_shows_what_the_horizontal_model_misses(combined, fmu_combined):
    """Case (b): the real section's in-plane vibration, fed into the horizontal plane by joint 1's rate,
    adds to the deviation in the root moment (measured 2.56 % against 1.25 % in (a)); the tip's
    deviation stays near 1 % (0.93 %)."""
    fe_a = cs.fe_run(combined, stiff_inplane=True)
    fe_b = cs.fe_run(combined, stiff_inplane=False)
    dev_a, dev_b = cs.deviation(fe_a, fmu_combined), cs.deviation(fe_b, fmu_combined)
    assert dev_b["joint1_reaction_torque"] > 1.5 * dev_a["joint1_reaction_torque"], (dev_a, dev_b)
    assert dev_b["joint1_reaction_torque"] < 0.04
    assert dev_b["tip_deflection_elastic"] < TOLERANCE_A
    # the vertical feedback itself, far above the FE's discretization (0.1 %)
    fb = np.abs(fe_b.joint1_reaction_torque - fe_a.joint1_reaction_torque).max() / np.abs(fe_a.joint1_reaction_torque).max()
    assert fb > 0.01
    assert math.isfinite(fb)


@pytest.mark.slow
def test_elbow_during_a_slow_turn_is_where_the_vertical_feedback_counts():
    """The elbow moving while joint 1 turns at speed with little acceleration (0.2 rad in 2 s): the
    stiff-in-plane FE still agrees with the FMU (measured 0.88 % / 0.78 %), the isotropic one is off
    by a fifth of the peak (measured 20.9 % tip, 18.1 % root moment)."""
    case = cs.cases()["elbow during a slow turn"]
    lin = cs.fmu_response(case)
    dev_a = cs.deviation(cs.fe_run(case, stiff_inplane=True), lin)
    dev_b = cs.deviation(cs.fe_run(case, stiff_inplane=False), lin)
    for k in cs.COMPARED:
        assert dev_a[k] < TOLERANCE_A, (k, dev_a)
        assert dev_b[k] > 0.1, (k, dev_b)
