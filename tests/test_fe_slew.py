"""Joint-1 slews on the geometrically exact exudyn model: closed-form limits, invariants, and the
small-amplitude agreement with the linear modal model (the joint-motion witness)."""

import dataclasses
import math

import numpy as np
import pytest

from modal import ArmParameters, PinnedSpring

from fe_reference.model import build_arm_model
from fe_reference.slew import (
    COMPARED,
    AccelerationRamp,
    Slew,
    SlewCase,
    TorquePulse,
    compare_slew,
    rigid_inertia_fe,
    simulate_fe_slew,
    standard_slews,
)

TIME_BOUND = 0.01  # tip deflection and reaction torque within 1 % of their peaks


def _uniform_arm():
    """The straight horizontal arm with equal links and no bodies: one uniform cantilever (L = 1.04 m)."""
    p = ArmParameters.preset("paper")
    return dataclasses.replace(p, L3=p.L2, rho3=p.rho2, EI3=p.EI2, Mc=0.0, Mtip=0.0, Ic=0.0, Itip=0.0, Jc0=0.0,
                               Jc_sin2=0.0, b2=0.0)


def _rigid_inertia_closed_form(p, theta2, theta3, with_J1):
    """J about the vertical from the rigid geometry (rods, elbow and tip bodies), written out here."""
    s2, c2, s23 = math.sin(theta2), math.cos(theta2), math.sin(theta2 - theta3)
    X_elbow = p.L2 * s2
    # int_0^L rho (X0 + x s)^2 dx
    rod2 = p.rho2 * s2**2 * p.L2**3 / 3.0
    rod3 = p.rho3 * (X_elbow**2 * p.L3 + X_elbow * s23 * p.L3**2 + s23**2 * p.L3**3 / 3.0)
    X_tip = X_elbow + p.L3 * s23
    bodies = (p.b2 * p.L2 * c2**2 + p.Mc * X_elbow**2 + p.Ic * s2**2 + p.Jc(theta3) * c2**2
              + p.Mtip * X_tip**2 + p.Itip * s23**2)
    return rod2 + rod3 + bodies + (p.J1 if with_J1 else 0.0)


# --- motion profiles ---------------------------------------------------------------------------

@pytest.mark.parametrize("motion", [Slew(0.3, 0.4, start=0.1), AccelerationRamp(0.2, 0.5, start=0.05)],
                         ids=["slew", "ramp"])
def test_profiles_rate_and_acceleration_are_the_derivatives_of_the_angle(motion):
    t = np.linspace(0.0, 1.0, 20001)
    h = t[1] - t[0]
    # central differences, away from the two points where the jerk jumps (start and end of the profile)
    kinks = [motion.start, motion.start + (motion.duration if isinstance(motion, Slew) else motion.rise)]
    ok = np.all([np.abs(t - k) > 2 * h for k in kinks], axis=0)[1:-1]
    for f, df in ((motion.theta1, motion.omega1), (motion.omega1, motion.alpha1)):
        d = np.gradient(f(t), h)[1:-1] - df(t)[1:-1]
        assert np.abs(d[ok]).max() < 1e-6 * np.abs(df(t)).max()
    assert motion.theta1(0.0) == 0.0 and motion.omega1(0.0) == 0.0 and motion.alpha1(0.0) == 0.0


def test_cycloidal_slew_is_rest_to_rest():
    s = Slew(0.5, 0.4, start=0.2)
    for t in (0.0, 0.2, 0.6, 1.5):
        assert abs(s.omega1(t)) < 1e-15 and abs(s.alpha1(t)) < 1e-12
    assert s.theta1(0.6) == pytest.approx(0.5, abs=1e-15)
    assert np.abs(s.alpha1(np.linspace(0, 1, 1001))).max() == pytest.approx(s.peak_acceleration, rel=1e-5)


@pytest.mark.parametrize("make, name", [
    (lambda: Slew(0.1, 0.0), "duration"),
    (lambda: Slew(float("nan"), 0.4), "amplitude"),
    (lambda: Slew(0.1, 0.4, start=-1.0), "start"),
    (lambda: AccelerationRamp(0.1, -1.0), "rise"),
    (lambda: TorquePulse(1.0, 0.0), "duration"),
    (lambda: SlewCase("spring", Slew(0.1, 0.4)), "drive"),
    (lambda: SlewCase("free", Slew(0.1, 0.4)), "motion"),
    (lambda: SlewCase("clamped", TorquePulse(1.0, 0.1)), "motion"),
    (lambda: SlewCase("pinned", Slew(0.1, 0.4), K1=0.0), "K1"),
    (lambda: SlewCase("clamped", Slew(0.1, 0.4), t_end=0.0), "t_end"),
])
def test_bad_motions_raise_value_error_naming_the_field(make, name):
    with pytest.raises(ValueError, match=name):
        make()


@pytest.mark.parametrize("step", [0.0, -1e-3, 3e-4, float("inf")])
def test_bad_step_raises_value_error(step):
    with pytest.raises(ValueError, match="step"):
        simulate_fe_slew(SlewCase("clamped", Slew(0.01, 0.1), t_end=0.1), step=step, elements_per_link=4)


# --- FE alone: closed forms and invariants -----------------------------------------------------

def test_fe_rigid_inertia_is_the_closed_form_of_the_default_arm():
    """r^T M r of the FE mass matrix against J written out from the geometry (rods are exact under
    the consistent mass of a linear rigid field): th2 = 90, th3 = 30 deg, and a tilted link 2."""
    p = ArmParameters.preset("paper")
    for theta2, theta3 in ((math.pi / 2, math.radians(30)), (math.radians(60), math.radians(-45))):
        m = build_arm_model(p, theta2=theta2, theta3=theta3, joint=PinnedSpring(100.0), elements_per_link=4)
        J, _, _ = rigid_inertia_fe(m)
        assert J == pytest.approx(_rigid_inertia_closed_form(p, theta2, theta3, with_J1=True), rel=1e-12)


def test_modal_rigid_inertia_agrees_with_the_fe_mass_matrix():
    from modal import loads
    p = ArmParameters.preset("paper")
    for theta2, theta3 in ((math.pi / 2, math.radians(30)), (math.radians(60), math.radians(-45))):
        m = build_arm_model(p, theta2=theta2, theta3=theta3, joint=PinnedSpring(100.0), elements_per_link=4)
        J_fe, _, _ = rigid_inertia_fe(m)
        J_an = loads.rigid_inertia(p, theta2=theta2, theta3=theta3, joint=PinnedSpring(100.0, root_twist=True))
        assert J_an == pytest.approx(J_fe, rel=1e-10)


@pytest.fixture(scope="module")
def static_runs():
    """A slowly applied constant alpha1 = 0.1 rad/s^2 (1 s rise, 1 s hold) on the uniform clamped arm."""
    case = SlewCase("clamped", AccelerationRamp(0.1, 1.0), theta2=math.pi / 2, theta3=0.0, params=_uniform_arm(),
                    t_end=2.0)
    return case, {n: simulate_fe_slew(case, step=1e-3, elements_per_link=n) for n in (8, 16)}


def _mid(t, y, t_from=1.2):
    """Mean of the settled part: (max + min) / 2 over the hold, which removes the residual f1 ringing
    (3.9 Hz, 0.3 % of the static value after the smooth 1 s rise; three periods in the window)."""
    w = y[t >= t_from]
    return 0.5 * (w.max() + w.min())


def test_slowly_applied_alpha1_settles_on_the_cantilever_static_deflection(static_runs):
    """Tip deflection under the inertial load -rho alpha1 x: -11 rho alpha1 L^5 / (120 EI), the arm
    lagging. The FE converges onto it at second order (8 -> 16 elements), and its Richardson
    extrapolation hits the closed form: the rotating-frame measure and the mapping are right even
    though the arm has turned by 0.11 rad (geometrically exact model)."""
    case, runs = static_runs
    p = case.arm
    L = p.L2 + p.L3
    exact = -11.0 * p.rho2 * case.motion.alpha * L**5 / (120.0 * p.EI2)
    err = {n: _mid(r.t, r.tip_deflection_elastic) / exact - 1.0 for n, r in runs.items()}
    assert abs(err[16]) < 5e-4  # two-node element, O(h^2): ~1.5e-4 expected at 16 elements
    assert 3.0 < err[8] / err[16] < 5.0  # second order from one side
    assert abs((4.0 * err[16] - err[8]) / 3.0) < 5e-5  # Richardson: the closed form
    assert runs[16].theta1[-1] == pytest.approx(case.motion.theta1(2.0), abs=1e-12)  # prescribed exactly
    assert runs[16].omega1[-1] == pytest.approx(case.motion.omega1(2.0), abs=1e-10)


def test_quasi_static_clamp_torque_is_the_rigid_inertia_times_alpha1(static_runs):
    """At quasi-static state the clamp drives the arm with J alpha1, J = rho L^3 / 3, and the section
    moment at the root (modal joint1_reaction_torque convention) is minus it."""
    case, runs = static_runs
    p = case.arm
    J = p.rho2 * (p.L2 + p.L3) ** 3 / 3.0
    r = runs[16]
    assert _mid(r.t, r.joint_torque) == pytest.approx(J * case.motion.alpha, rel=1e-4)
    assert _mid(r.t, r.joint1_reaction_torque) == pytest.approx(-J * case.motion.alpha, rel=1e-4)


def test_free_joint_angular_momentum_equals_the_torque_impulse():
    """Free joint, 1 N m half-sine of 0.1 s: the angular momentum about the vertical (FE mass matrix on
    the nodal velocities, in the frame of the joint angle) follows the torque's integral during the
    pulse and keeps its impulse afterwards, while the arm rings. Bound 1e-3: the linearized momentum
    neglects terms of second order in the elastic deflection (tip 1.6 % of L)."""
    pulse = TorquePulse(1.0, 0.1)
    r = simulate_fe_slew(SlewCase("free", pulse, t_end=0.5), step=5e-4, elements_per_link=8, angular_momentum=True)
    tau = r.joint_torque
    impulse = np.concatenate([[0.0], np.cumsum(0.5 * (tau[1:] + tau[:-1]) * np.diff(r.t))])
    assert impulse[-1] == pytest.approx(pulse.impulse, rel=1e-4)  # trapezoid: (pi h / T)^2 / 12 = 2e-5
    assert np.abs(r.angular_momentum - impulse).max() < 1e-3 * pulse.impulse
    after = r.t > pulse.end
    assert np.abs(r.tip_deflection_elastic[after]).max() > 0.005  # it really vibrates (mm)
    # and turns: after the pulse the mean rate is impulse / J_total
    p = ArmParameters.preset("paper")
    J = _rigid_inertia_closed_form(p, math.pi / 2, math.radians(30), with_J1=True)
    rate = np.polyfit(r.t[after], r.theta1[after], 1)[0]
    assert rate == pytest.approx(pulse.impulse / J, rel=0.05)  # the ringing of theta1 biases a fitted rate


def test_pinned_joint_body_balance_and_spring_torque():
    """Servo: J1 theta'' = K1 (theta_ref - theta) + (torque of link 2 on the joint), the sign convention
    of joint1_reaction_torque; the joint angle follows the reference with an elastic lag."""
    case = SlewCase("pinned", Slew(0.05, 0.4), K1=100.0, t_end=0.6)
    r = simulate_fe_slew(case, step=5e-4, elements_per_link=8)
    acc = np.gradient(r.omega1, r.t)
    balance = case.arm.J1 * acc - r.joint_torque - r.joint1_reaction_torque
    assert np.abs(balance[2:-2]).max() < 1e-3 * np.abs(r.joint1_reaction_torque).max()
    assert np.allclose(r.joint_torque, case.K1 * (case.motion.theta1(r.t) - r.theta1), rtol=0, atol=1e-12)
    assert 0.5 * case.motion.amplitude < r.theta1[r.t >= 0.4].mean() < 1.5 * case.motion.amplitude


# --- FE against the linear modal model at small amplitude ---------------------------------------

@pytest.fixture(scope="module")
def comparisons():
    clamped, pinned, free = standard_slews(t_end=2.0)
    # the free joint over 1 s: its ~9 Hz mode's 32-element frequency error (2e-4) drifts in phase
    # and would eat most of the 1 % over 2 s (the 2 s run is the slow test below)
    free = dataclasses.replace(free, t_end=1.0)
    return {c.drive: compare_slew(c, step=5e-4, elements_per_link=32, n_modes=20) for c in (clamped, pinned, free)}


@pytest.mark.parametrize("drive", ["clamped", "pinned", "free"])
@pytest.mark.parametrize("output", COMPARED)
def test_small_slews_match_the_modal_model_within_1_percent(comparisons, drive, output):
    """0.05 rad in 0.4 s (clamped, servo K1 = 100) and a 1 N m, 0.1 s torque pulse (free joint),
    default arm, no damping, 32 elements per link, h = 0.5 ms, modal 20 modes + static correction."""
    r = comparisons[drive]
    assert r.errors[output] <= TIME_BOUND


@pytest.mark.parametrize("drive", ["clamped", "pinned", "free"])
def test_small_slews_move_the_tip_but_stay_linear(comparisons, drive):
    """The peak elastic tip deflection is mm-sized (1-5 % of the arm): a real test, in the linear range."""
    L = ArmParameters.preset("paper").L2 + ArmParameters.preset("paper").L3
    peak = comparisons[drive].peaks["tip_deflection_elastic"]
    assert 0.01 * L < peak < 0.05 * L


@pytest.mark.slow
def test_free_joint_over_2_s_at_64_elements():
    """The free joint over the full 2 s: with 64 elements (and h = 0.25 ms) the mesh's phase drift of
    the ~9 Hz mode is quartered and every output stays well inside 1 %."""
    r = compare_slew(standard_slews(t_end=2.0)[2], step=2.5e-4, elements_per_link=64, n_modes=20)
    for output in COMPARED:
        assert r.errors[output] <= TIME_BOUND / 2


@pytest.mark.parametrize("drive", ["clamped", "pinned", "free"])
def test_the_fmu_matches_the_fe_slews_within_1_percent(comparisons, drive):
    """The built FlexArmHorizontal FMU itself, driven as a host would drive it: a plain theta1 table
    (the prescribed angle or the servo reference, sampled at the FE's 0.5 ms steps; no rates), or
    tau1 held over each step (free joint). Elastic tip deflection and the torque of link 2 on the
    joint against the exudyn responses, within 1 % of their peaks."""
    from fmu.driver import Slave, built_fmu

    fe = comparisons[drive].fe
    case = fe.case
    t = fe.t
    dt = float(t[1] - t[0])
    sv = {"n_modes": 20, "damping_ratio": 0.0, "theta2": case.theta2, "theta3": case.theta3}
    if drive == "clamped":
        sv["joint"] = 0
    else:
        sv.update(joint=1, K1=case.K1 if drive == "pinned" else 0.0, root_twist=True)
    y = np.zeros((t.size, 2))
    with Slave(built_fmu(), sv) as s:
        for k in range(t.size - 1):
            if drive == "free":
                s.set(tau1=float(case.motion.torque(np.array([t[k] + 0.5 * dt]))[0]))
            else:
                s.set(theta1=float(case.motion.theta1(t[k])))
            s.step(dt)
            y[k + 1] = s.get("tip_deflection_elastic", "joint1_reaction_torque")
    for j, ref in enumerate((fe.tip_deflection_elastic, fe.joint1_reaction_torque)):
        peak = np.abs(ref).max()
        assert peak > 0
        assert np.abs(y[:, j] - ref).max() <= TIME_BOUND * peak
