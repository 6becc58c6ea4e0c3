"""The 3-D exudyn witness (fe_reference.arm3d): gravity sag against the closed-form cantilever, servo joints under
gravity, prescribed joint-2/joint-3 slews of a stiff arm against rigid-body dynamics, joint 1 against the
joint-1 witness (fe_reference.slew), and the inter-plane case (joint 1 spinning while the elbow moves)."""

import dataclasses
import math

import numpy as np
import pytest
import scipy.integrate

from modal import ArmParameters, Clamped, SpringHinge

from fe_reference.arm3d import (
    Free,
    Prescribed,
    Servo,
    SpinUp,
    default_options,
    fe_gravity_sag,
    simulate_arm3d,
    to_base,
    to_exudyn,
)
from fe_reference.slew import Slew, simulate_fe_slew, standard_slews

P = ArmParameters.preset("paper")
G_SMALL = 0.981  # g / 10: the default arm sags by 14.7 cm tip deflection at full g (14 % of its length)


def _moment(p, x, g):
    """Bending moment at x (0 <= x <= L2 + L3 along the straight horizontal arm) of the weights beyond x [N m]."""
    L2, L = p.L2, p.L2 + p.L3

    def rod(rho, a, b):  # int_a^b rho (xi - x) dxi over the part of [a, b] beyond x
        a = max(a, x)
        return rho * ((b - x) ** 2 - (a - x) ** 2) / 2.0 if b > a else 0.0

    return g * (rod(p.rho2, 0.0, L2) + rod(p.rho3, L2, L) + (p.Mc * (L2 - x) if x < L2 else 0.0) + p.Mtip * (L - x))


def _cantilever_tip_sag(p, g):
    """Tip deflection of the two-segment cantilever: int M(x) (L - x) / EI(x) dx (unit-load method)."""
    EI2v, EI3v = p.in_plane_rigidities()
    L2, L = p.L2, p.L2 + p.L3
    a = scipy.integrate.quad(lambda x: _moment(p, x, g) * (L - x) / EI2v, 0.0, L2, epsabs=0.0, epsrel=1e-13)[0]
    b = scipy.integrate.quad(lambda x: _moment(p, x, g) * (L - x) / EI3v, L2, L, epsabs=0.0, epsrel=1e-13)[0]
    return a + b


def _large_ea(p):
    return dataclasses.replace(default_options(p), EA2=1e3 * p.EA2, EA3=1e3 * p.EA3)


# --- frames -------------------------------------------------------------------------------------

def test_frame_maps_are_a_right_handed_relabelling():
    E = np.eye(3)
    B = to_base(E)  # exudyn X, Y, Z in the base frame
    assert np.array_equal(B, [[0, 0, 1], [1, 0, 0], [0, 1, 0]])
    assert np.allclose(np.cross(B[0], B[1]), B[2])
    assert np.array_equal(to_exudyn(B), E)


def test_bad_input_is_rejected_by_name():
    with pytest.raises(TypeError, match="joint2"):
        simulate_arm3d(P, theta2=1.0, theta3=0.0, joint2=Clamped())
    with pytest.raises(ValueError, match="theta2"):
        simulate_arm3d(P, theta2=4.0, theta3=0.0)
    with pytest.raises(ValueError, match="K"):
        Servo(-1.0)
    with pytest.raises(TypeError, match="motion"):
        Prescribed(0.3)
    with pytest.raises(TypeError, match="shoulder"):
        fe_gravity_sag(P, theta2=1.0, theta3=0.0, shoulder=Servo(10.0), elbow=Clamped())


def test_spin_up_profile_derivatives():
    s = SpinUp(1.0, 2.0, start=0.5)
    t = np.linspace(0.0, 4.0, 40001)
    h = t[1] - t[0]
    for f, df in ((s.theta1, s.omega1), (s.omega1, s.alpha1)):
        assert np.abs(np.gradient(f(t), h)[1:-1] - df(t)[1:-1]).max() < 1e-6
    assert float(s.theta1(4.0)) == pytest.approx(1.0 + 1.5, abs=1e-14)  # rate rise / 2 + rate (4 - 0.5 - 2)


# --- gravity -------------------------------------------------------------------------------------

def test_gravity_sag_of_the_straight_arm_matches_the_cantilever():
    """theta2 = 90, theta3 = 0, both in-plane joints clamped, EA x 1000, g / 10 (tip sag 1.4 % of L). Measured at 32
    elements: tip -2.5e-4 (of which 1.6e-4 is the geometric nonlinearity at this g), root moment -6.8e-5; the brief's
    1 % bound is tightened to 1e-3."""
    s = fe_gravity_sag(P, theta2=math.pi / 2, theta3=0.0, shoulder=Clamped(), elbow=Clamped(), g=G_SMALL,
                       options=_large_ea(P))
    delta = _cantilever_tip_sag(P, G_SMALL)
    assert -s.tip_displacement[2] == pytest.approx(delta, rel=1e-3)
    assert abs(s.tip_displacement[1]) < 1e-12  # no out-of-plane sag
    # the weight pushes link 2 down (+theta2) on the shoulder and link 3 down (-theta3) on the elbow
    assert s.reaction_torque[0] == pytest.approx(_moment(P, 0.0, G_SMALL), rel=1e-3)
    assert s.reaction_torque[1] == pytest.approx(-_moment(P, P.L2, G_SMALL), rel=1e-3)
    assert np.array_equal(s.joint_deflection, [0.0, 0.0])


def test_gravity_sag_is_linear_in_g_to_the_stated_amount():
    """The sag at g against 10 x the sag at g / 10 (straight arm, clamped). The default arm sags by 14.5 cm at g
    (14 % of its length): the vertical sag is 1.6 % short of linear (README), the radial foreshortening quadratic."""
    full = fe_gravity_sag(P, theta2=math.pi / 2, theta3=0.0, shoulder=Clamped(), elbow=Clamped(), g=9.81)
    tenth = fe_gravity_sag(P, theta2=math.pi / 2, theta3=0.0, shoulder=Clamped(), elbow=Clamped(), g=0.981)
    dev = abs(full.tip_displacement[2] / (10.0 * tenth.tip_displacement[2]) - 1.0)
    quad = full.tip_displacement[0] / tenth.tip_displacement[0]
    print(f"sag at g {full.tip_displacement}, at g/10 {tenth.tip_displacement}: vertical {dev:.3%} from linear, "
          f"radial ratio {quad:.2f}")
    assert 0.005 < dev < 0.02
    assert quad == pytest.approx(100.0, rel=0.1)  # foreshortening ~ (sag)^2 / L


@pytest.mark.parametrize("which", ["shoulder", "elbow"])
def test_servo_joint_deflects_by_gravity_moment_over_K(which):
    K = 100.0
    joints = {"shoulder": Clamped(), "elbow": Clamped(), which: SpringHinge(K=K)}
    s = fe_gravity_sag(P, theta2=math.pi / 2, theta3=0.0, g=G_SMALL, **joints)
    if which == "shoulder":
        expected, k = _moment(P, 0.0, G_SMALL) / K, 0  # link 2 droops: theta2 grows
    else:
        expected, k = -_moment(P, P.L2, G_SMALL) / K, 1  # link 3 droops: theta3 falls
    assert s.joint_deflection[k] == pytest.approx(expected, rel=1e-3)  # first order (measured 2-3e-4)
    assert s.joint_deflection[1 - k] == 0.0
    assert s.reaction_torque[k] == pytest.approx(K * expected, rel=1e-3)


def test_dynamic_run_starts_from_the_sagged_equilibrium():
    r = simulate_arm3d(P, theta2=math.radians(60), theta3=math.radians(45), joint2=Servo(200.0), gravity=True,
                       g=G_SMALL, t_end=0.05, step=5e-4, elements_per_link=8)
    s = fe_gravity_sag(P, theta2=math.radians(60), theta3=math.radians(45), shoulder=SpringHinge(K=200.0),
                       elbow=Clamped(), g=G_SMALL, elements_per_link=8)
    assert np.abs(r.tip_deflection - s.tip_displacement[None, :]).max() < 1e-9
    assert np.abs(r.theta[:, 1] - r.theta_ref[:, 1] - s.joint_deflection[0]).max() < 1e-9
    assert np.abs(r.reaction_torque[:, 1] - s.reaction_torque[0]).max() < 1e-7


# --- prescribed in-plane slews of a stiff arm: rigid-body dynamics --------------------------------

def _stiff(p, factor):
    return dataclasses.replace(p, EI2=factor * p.EI2, EI3=factor * p.EI3, GJ2=factor * p.GJ2)


def _rigid_torques(p, which, theta3, r, slew):
    """Drive torques of joints 2 and 3 of the rigid arm (link 2 fixed or turning about the fixed shoulder)."""
    L2, L3 = p.L2, p.L3
    a, w = slew.alpha1(r.t), slew.omega1(r.t)
    I_elbow = p.rho3 * L3**3 / 3 + p.Mtip * L3**2 + p.Itipv
    S = p.rho3 * L3**2 / 2 + p.Mtip * L3  # link 3's first moment about the elbow
    c3, s3 = np.cos(r.theta[:, 2]), np.sin(r.theta[:, 2])
    if which == 2:
        c = math.cos(theta3)
        # the rigid arm's inertia about the shoulder, J2 = J3 = 0 (prescribed joints carry no hubs)
        I_shoulder = (p.rho2 * L2**3 / 3 + p.Mc * L2**2 + p.Icv + p.rho3 * (L2**2 * L3 + c * L2 * L3**2 + L3**3 / 3)
                      + p.Mtip * (L2**2 + 2 * c * L2 * L3 + L3**2) + p.Itipv)
        tau2 = I_shoulder * a
        # link 3 about its moving pivot: I_elbow alpha + S e3 x a_elbow, a_elbow = L2 (alpha t2 - omega^2 e2)
        tau3 = -(I_elbow * a + S * L2 * (a * c3 - w**2 * s3))
    else:
        tau3 = I_elbow * a
        # d/dt of link 3's angular momentum about the shoulder, (I_elbow + S L2 cos theta3) (-theta3')
        tau2 = -(I_elbow + S * L2 * c3) * a + S * L2 * s3 * w**2
    return tau2, tau3


@pytest.mark.parametrize("which", [2, 3])
@pytest.mark.parametrize("factor, n_el, bound", [(1e4, 32, 0.02), (1e6, 16, 0.004)])
def test_prescribed_inplane_slew_of_a_stiff_arm_is_rigid(which, factor, n_el, bound):
    """A 0.5 rad cycloidal slew in 1 s of joint 2 or 3 (theta3 = 30 deg): the tip follows the rigid kinematics and
    the drive torques are the rigid arm's. What is left is the stiff arm's own vibration, which falls as it stiffens
    (measured: 0.8-1.5 % of the peak at EI x 1e4, 0.19-0.24 % at x 1e6)."""
    theta3 = math.radians(30.0)
    slew = Slew(-0.5, 1.0, start=0.05)
    r = simulate_arm3d(_stiff(P, factor), theta2=math.pi / 2, theta3=theta3, t_end=1.1, elements_per_link=n_el,
                       **{f"joint{which}": Prescribed(slew)})
    assert np.abs(r.theta - r.theta_ref).max() < 1e-9
    assert r.theta[-1, which - 1] == pytest.approx(r.theta[0, which - 1] - 0.5, abs=1e-9)
    assert np.abs(r.tip_deflection).max() < 10.0 / factor * 1.04 * 0.5  # (measured 3e-6 m at x 1e4)
    tau2, tau3 = _rigid_torques(P, which, theta3, r, slew)
    for k, expected in ((1, tau2), (2, tau3)):
        assert np.abs(r.drive_torque[:, k] - expected).max() < bound * np.abs(expected).max()
        assert np.array_equal(r.reaction_torque[:, k], -r.drive_torque[:, k])
    assert np.abs(r.drive_torque[:, 0]).max() < 1e-6 * np.abs(tau2).max()  # no moment about the vertical


# --- joint 1: the joint-1 witness's standard slews -------------------------------------------------

@pytest.mark.parametrize("drive", ["clamped", "pinned"])
def test_joint1_reproduces_the_joint1_witness(drive):
    """The standard slews of fe_reference.slew (1 s), with its section data (FEOptions()): to 1e-6 of the peaks."""
    from fe_reference.model import FEOptions

    case = {c.drive: c for c in standard_slews(t_end=1.0)}[drive]
    ref = simulate_fe_slew(case)
    joint1 = Prescribed(case.motion) if drive == "clamped" else Servo(case.K1, case.motion)
    r = simulate_arm3d(case.arm, theta2=case.theta2, theta3=case.theta3, joint1=joint1, t_end=case.t_end,
                       options=FEOptions())
    for mine, theirs in ((r.tip_horizontal, ref.tip_deflection), (r.theta[:, 0], ref.theta1),
                         (r.drive_torque[:, 0], ref.joint_torque), (r.reaction_torque[:, 0], ref.joint1_reaction_torque)):
        assert np.abs(mine - theirs).max() < 1e-6 * np.abs(theirs).max()
    # from the rigid arm at the actual joint angle: p . n(theta1)
    elastic = -r.tip_position[:, 0] * np.sin(r.theta[:, 0]) + r.tip_position[:, 1] * np.cos(r.theta[:, 0])
    assert np.abs(elastic - ref.tip_deflection_elastic).max() < 1e-6 * np.abs(ref.tip_deflection_elastic).max()


def test_free_joint1_keeps_the_torque_impulse():
    """Free joint 1 under a half-sine torque: the joint's rate times the rigid inertia ~ the impulse (stiff arm)."""
    from fe_reference.transient import half_sine

    p = _stiff(P, 1e4)
    r = simulate_arm3d(p, theta2=math.pi / 2, theta3=0.0, joint1=Free(lambda t: float(half_sine(t, 1.0, 0.1))),
                       t_end=0.3, elements_per_link=8)
    L = p.L2 + p.L3
    J = (p.J1 + p.rho2 * p.L2**3 / 3 + p.rho3 * (L**3 - p.L2**3) / 3 + p.Mc * p.L2**2 + p.Ic + p.Mtip * L**2
         + p.Itip)
    impulse = 2 * 1.0 * 0.1 / math.pi
    omega = np.gradient(r.theta[:, 0], r.t)
    assert omega[-50:].mean() * J == pytest.approx(impulse, rel=2e-4)  # (measured 2.2e-5)


# --- the inter-plane case ---------------------------------------------------------------------------

@pytest.mark.slow
def test_interplane_case_spinning_joint1_with_the_elbow_moving(interplane_fe):
    """Joint 1 prescribed: a cycloidal spin-up to 1 rad/s in 2 s, then constant; theta3 0 -> 60 deg in 1 s from
    t = 2 s; joints 2 and 3 clamped otherwise, theta2 = 90 deg, no gravity, 4 s. Isotropic section against the
    in-plane bending stiffened x100. Reported (README), not compared with the analytic model."""
    start, elbow = 2.0, Slew(math.radians(60.0), 1.0, start=2.0)
    runs = {}
    for label, factor, e in (("spin only", 1.0, None), ("isotropic", 1.0, elbow), ("in-plane x100", 100.0, elbow)):
        if label == "isotropic":   # the session's shared run of this very case (conftest)
            runs[label] = interplane_fe
            continue
        opts = dataclasses.replace(default_options(P), inplane_bending_factor=factor)
        runs[label] = simulate_arm3d(P, theta2=math.pi / 2, theta3=0.0, joint1=Prescribed(SpinUp(1.0, 2.0)),
                                     joint3=Prescribed(e), t_end=4.0, options=opts)
    base = runs["spin only"]
    assert base.theta[-1, 0] == pytest.approx(3.0, abs=1e-9)  # turned past 90 deg: the frame stays regular
    post = base.t >= start
    lines = []
    for label, r in runs.items():
        assert np.abs(r.theta - r.theta_ref).max() < 1e-9
        induced = r.tip_horizontal - base.tip_horizontal
        inplane = np.hypot(r.tip_radial, r.tip_vertical)
        lines.append(f"{label}: horizontal peak {1e3 * np.abs(r.tip_horizontal[post]).max():.2f} mm after {start} s, "
                     f"elbow-induced {1e3 * np.abs(induced).max():.2f} mm; in-plane peak {1e3 * inplane.max():.2f} mm "
                     f"(vertical {1e3 * np.abs(r.tip_vertical).max():.2f}, radial {1e3 * np.abs(r.tip_radial).max():.2f}); "
                     f"joint-1 reaction peak {np.abs(r.reaction_torque[:, 0]).max():.3f} N m, {r.seconds:.0f} s")
    iso, stiff = runs["isotropic"], runs["in-plane x100"]
    through_inplane = np.abs(iso.tip_horizontal - stiff.tip_horizontal).max()
    lines.append(f"horizontal: isotropic - in-plane x100 peak {1e3 * through_inplane:.2f} mm")
    print("\n".join(lines))
    # the stiffened arm has (almost) no in-plane vibration, the isotropic one does
    assert np.hypot(stiff.tip_radial, stiff.tip_vertical).max() < 0.02 * np.hypot(iso.tip_radial, iso.tip_vertical).max()
    # the elbow's move during the spin loads the horizontal plane in both
    assert np.abs(stiff.tip_horizontal - base.tip_horizontal).max() > 1e-3
