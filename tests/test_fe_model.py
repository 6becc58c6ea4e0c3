"""The exudyn FE model on its own: input checks, geometry, mass, stiffness and textbook solutions."""

import dataclasses
import math

import numpy as np
import pytest

from modal import ArmParameters, Clamped, PinnedSpring
from modal.geometry import tip_position

from fe_reference import FEOptions, build_arm_model, horizontal_system, solve_fe_modes

P = ArmParameters.preset("paper")


def to_exudyn(v):
    """The base frame of modal.geometry -> exudyn's frame: x -> X, z -> Y (up), y -> -Z."""
    return np.array([v[0], v[2], -v[1]])


# --- bad input -----------------------------------------------------------------------------

@pytest.mark.parametrize("kwargs, name", [
    (dict(theta2=3.5), "theta2"),
    (dict(theta2=-0.1), "theta2"),
    (dict(theta3=4.0), "theta3"),
    (dict(theta3=float("nan")), "theta3"),
    (dict(elements_per_link=1), "elements_per_link"),
    (dict(elements_per_link=1000), "elements_per_link"),
    (dict(n_modes=0), "n_modes"),
    (dict(n_modes=61), "n_modes"),
])
def test_bad_arguments_raise_value_error_naming_them(kwargs, name):
    args = dict(theta2=math.pi / 2, theta3=0.0, joint=Clamped(), n_modes=2, elements_per_link=4)
    args.update(kwargs)
    with pytest.raises(ValueError, match=name) as exc:
        solve_fe_modes(P, **args)
    assert "range" in str(exc.value) or "allowed" in str(exc.value)


@pytest.mark.parametrize("kwargs", [dict(joint="clamped"), dict(torsion=1), dict(elements_per_link=4.0),
                                    dict(n_modes=2.0)])
def test_wrong_types_raise_type_error(kwargs):
    args = dict(theta2=math.pi / 2, theta3=0.0, joint=Clamped(), n_modes=2, elements_per_link=4)
    args.update(kwargs)
    with pytest.raises(TypeError):
        solve_fe_modes(P, **args)


@pytest.mark.parametrize("field, value", [("GA2", 0.0), ("GA3", -1.0), ("EA2", float("inf")), ("r3", -1e-3),
                                          ("rotary_inertia2", -1e-9), ("tip_axial_inertia", float("nan")),
                                          ("poisson_ratio", 0.5), ("torsion_off_factor", 0.5),
                                          ("youngs_modulus", 0.0)])
def test_fe_options_reject_bad_values_naming_them(field, value):
    with pytest.raises(ValueError, match=field):
        FEOptions(**{field: value})


def test_too_many_modes_for_a_coarse_mesh_is_a_value_error():
    with pytest.raises(ValueError, match="n_modes"):
        solve_fe_modes(P, theta2=math.pi / 2, theta3=0.0, joint=Clamped(), n_modes=40, elements_per_link=2)


# --- geometry and defaults -----------------------------------------------------------------

@pytest.mark.parametrize("theta2, theta3", [(90, 0), (90, 60), (30, -45), (60, 120), (150, 90)])
def test_nodes_follow_the_sign_convention_of_modal_geometry(theta2, theta3):
    t2, t3 = math.radians(theta2), math.radians(theta3)
    m = build_arm_model(P, theta2=t2, theta3=t3, joint=Clamped(), elements_per_link=4)
    tip = np.asarray(m.mbs.GetNodeOutput(m.nodes3[-1], _position()))
    elbow = np.asarray(m.mbs.GetNodeOutput(m.nodes2[-1], _position()))
    expected_tip = to_exudyn(tip_position(P.L2, P.L3, 0.0, t2, t3))
    np.testing.assert_allclose(tip, expected_tip, atol=1e-12)
    np.testing.assert_allclose(elbow, P.L2 * to_exudyn([math.sin(t2), 0.0, math.cos(t2)]), atol=1e-12)
    # the bending-rotation axes are n = e x y_hat (modal's y_hat is exudyn's -Z)
    y_hat = to_exudyn([0.0, 1.0, 0.0])
    np.testing.assert_allclose(m.n2, np.cross(m.e2, y_hat), atol=1e-15)
    np.testing.assert_allclose(m.n3, np.cross(m.e3, y_hat), atol=1e-15)


def _position():
    from fe_reference._exudyn import exu

    return exu.OutputVariableType.Position


def test_default_sections_are_steel_rods_and_rigid_in_shear():
    v = FEOptions().resolved(P)
    # solid round steel sections of the given EI: r = (4 EI / (pi E))^(1/4), about 3.5 and 2.5 mm
    assert v["r2"] == pytest.approx(3.49e-3, rel=2e-3)
    assert v["r3"] == pytest.approx(2.491e-3, rel=2e-3)
    assert v["EA2"] == pytest.approx(210e9 * math.pi * v["r2"] ** 2)
    assert v["GJ3"] == pytest.approx(P.EI3 / 1.3)
    # shear stiffness far above a steel rod's kappa G A (0.9 * 80 GPa * A ~ 2.8e6 N for link 2)
    assert v["GA2"] > 30 * 0.9 * 80e9 * math.pi * v["r2"] ** 2
    # Euler-Bernoulli: no bending rotary inertia, no link-3 polar inertia
    assert v["rotary_inertia2"] == v["rotary_inertia3"] == v["polar_inertia3"] == v["tip_axial_inertia"] == 0.0


# --- mass and stiffness against rigid-body closed forms ---------------------------------------

def _rigid_turn(model):
    """Coordinates of a rigid rotation of the whole arm by 1 rad about the vertical (exudyn Y)."""
    q = np.zeros(model.n_coordinates)
    for node in list(model.nodes2) + list(model.nodes3):
        idx = model.node_coordinates(node)
        r = np.asarray(model.mbs.GetNodeOutput(node, _position()))
        q[idx[:3]] = np.cross([0.0, 1.0, 0.0], r)
        q[idx[3:]] = [0.0, 1.0, 0.0]
    return q


@pytest.mark.parametrize("theta2, theta3", [(90, 0), (90, 50), (60, 30), (30, -60)])
def test_total_mass_and_inertia_about_the_joint_axis(theta2, theta3):
    """Translation: the arm's mass. Rigid turn about the vertical: its moment of inertia, by hand."""
    t2, t3 = math.radians(theta2), math.radians(theta3)
    K1 = 80.0
    m = build_arm_model(P, theta2=t2, theta3=t3, joint=PinnedSpring(K1), elements_per_link=8)
    hs = horizontal_system(m)
    uz = np.array([m.node_coordinates(n)[2] for n in list(m.nodes2) + list(m.nodes3)])
    total = P.rho2 * P.L2 + P.rho3 * P.L3 + P.Mc + P.Mtip
    assert hs.M[np.ix_(uz, uz)].sum() == pytest.approx(total, rel=1e-12)

    q = _rigid_turn(m)
    s2, a3 = math.sin(t2), t2 - t3  # link 3 makes the angle theta2 - theta3 with the vertical
    d_elbow = P.L2 * s2
    # distance of a link-3 point from the axis: L2 sin(theta2) + x3 sin(theta2 - theta3)
    def link3(x):
        return d_elbow + x * math.sin(a3)
    x = np.linspace(0.0, P.L3, 20001)
    J_link3 = P.rho3 * np.trapezoid(link3(x) ** 2, x)
    Jc = P.Jc(t3)
    n3_dot_up = math.sin(a3)  # link 3's in-plane normal projected on the vertical
    expected = (P.J1 + P.rho2 * P.L2**3 / 3 * s2**2 + P.b2 * P.L2 * math.cos(t2) ** 2 + J_link3
                + P.Mc * d_elbow**2 + P.Ic * s2**2 + Jc * math.cos(t2) ** 2
                + P.Mtip * link3(P.L3) ** 2 + P.Itip * n3_dot_up**2)
    assert q @ hs.M @ q == pytest.approx(expected, rel=1e-7)
    # a rigid turn strains nothing: only the servo spring resists it, and it satisfies the joints
    assert q @ hs.K @ q == pytest.approx(K1, rel=1e-6)
    assert np.abs(hs.C.T @ q).max() < 1e-12


def _static_solve(model, load):
    """Linear static solution of the horizontal subsystem for a full-coordinate load vector."""
    hs = horizontal_system(model)
    f = load[hs.oop] @ hs.null_space
    u = hs.null_space @ np.linalg.solve(hs.stiffness_matrix, f)
    q = np.zeros(model.n_coordinates)
    q[hs.oop] = u
    return model.fields(q)


def test_static_tip_force_on_the_straight_clamped_arm_matches_beam_theory():
    """Two-segment cantilever, tip force F: y = F [(L^3 - L3^3)/(3 EI2) + L3^3/(3 EI3)].

    The two-node element is second order: the error must fall 4x per halving, and the
    Richardson value must meet the closed form (shear adds only F L / GA ~ 1e-8 m).
    """
    F = 1.0
    L = P.L2 + P.L3
    expected = F * ((L**3 - P.L3**3) / (3 * P.EI2) + P.L3**3 / (3 * P.EI3))
    y = []
    for n in (16, 32):
        m = build_arm_model(P, theta2=math.pi / 2, theta3=0.0, joint=Clamped(), elements_per_link=n)
        load = np.zeros(m.n_coordinates)
        load[m.node_coordinates(m.nodes3[-1])[2]] = -F  # +y is exudyn's -Z
        y.append(_static_solve(m, load)["y3"][0, -1])
    e16, e32 = y[0] / expected - 1, y[1] / expected - 1
    assert abs(e32) < 2e-4
    assert e16 / e32 == pytest.approx(4.0, rel=0.02)
    assert (4 * y[1] - y[0]) / 3 == pytest.approx(expected, rel=1e-6)


@pytest.mark.parametrize("theta3", [0.0, 40.0, 90.0])
def test_static_joint_torque_turns_the_arm_rigidly(theta3):
    """docs/model.md's exact static check: y3(L3) = tau1 sin(theta2) (L2 + L3 cos(theta3)) / K1.

    The element reproduces a rigid turn exactly, so the only error is the linear solve's: relative to the
    solution, at most about eps cond(K) (cond(K) ~ 4e9 here, from the shear and axial penalties against the
    joint spring: a bound of ~1e-6; measured 1e-8, depending on the processor's BLAS and exudyn's build)."""
    t3 = math.radians(theta3)
    K1, tau1 = 120.0, 0.7
    m = build_arm_model(P, theta2=math.pi / 2, theta3=t3, joint=PinnedSpring(K1), elements_per_link=8)
    load = np.zeros(m.n_coordinates)
    load[m.node_coordinates(m.nodes2[0])[4]] = tau1  # torque about the vertical
    f = _static_solve(m, load)
    bound = np.finfo(float).eps * np.linalg.cond(horizontal_system(m).stiffness_matrix)
    assert 1e-9 < bound < 1e-5  # the stated conditioning
    assert f["y3"][0, -1] == pytest.approx(tau1 * (P.L2 + P.L3 * math.cos(t3)) / K1, rel=bound)
    assert f["theta1"][0] == pytest.approx(tau1 / K1, rel=bound)


# --- textbook eigenvalues ---------------------------------------------------------------------

def test_uniform_cantilever_converges_to_the_euler_bernoulli_roots():
    """No lumped bodies, equal links, theta3 = 0: a uniform cantilever of length 2 L2 (beta L tabulated)."""
    p = dataclasses.replace(P, rho3=P.rho2, EI3=P.EI2, Mc=0.0, Mtip=0.0, Ic=0.0, Itip=0.0, Jc0=0.0, Jc_sin2=0.0)
    beta_L = np.array([1.875104069, 4.694091133, 7.854757438])
    L = 2 * p.L2
    exact = beta_L**2 / L**2 * math.sqrt(p.EI2 / p.rho2) / (2 * math.pi)
    f = [solve_fe_modes(p, theta2=math.pi / 2, theta3=0.0, joint=Clamped(), n_modes=3, torsion=False,
                        elements_per_link=n).frequencies_hz for n in (16, 32)]
    e16, e32 = f[0] / exact - 1, f[1] / exact - 1
    assert np.all(e32 > 0)  # the element is stiff, and
    np.testing.assert_allclose(e16 / e32, 4.0, rtol=0.02)  # second order
    richardson = (4 * f[1] - f[0]) / 3
    np.testing.assert_allclose(richardson, exact, rtol=2e-5)


def test_clamped_straight_arm_has_a_pure_torsion_mode_of_link_2():
    """theta3 = 0: link-2 torsion decouples; GJ2 kappa cot(kappa L2) = w^2 Jc0, kappa = w sqrt(b2/GJ2)."""
    from scipy.optimize import brentq

    def g(w):
        k = w * math.sqrt(P.b2 / P.GJ2)
        return P.GJ2 * k / math.tan(k * P.L2) - w**2 * P.Jc0

    w0 = math.sqrt(P.GJ2 / (P.L2 * P.Jc0))  # massless shaft
    w = brentq(g, 0.9 * w0, 1.1 * w0, xtol=1e-14)
    fe = solve_fe_modes(P, theta2=math.pi / 2, theta3=0.0, joint=Clamped(), n_modes=4, elements_per_link=16)
    twist_share = np.abs(fe.T2[:, -1]) / np.sqrt(fe.T2[:, -1] ** 2 + fe.y3[:, -1] ** 2)
    k = int(np.argmax(twist_share))
    assert twist_share[k] == pytest.approx(1.0, abs=1e-9)
    assert np.abs(fe.y2[k]).max() < 1e-9 * np.abs(fe.T2[k]).max()
    assert fe.omega[k] == pytest.approx(w, rel=1e-8)


def test_modes_are_mass_normalized_and_out_of_plane():
    fe = solve_fe_modes(P, theta2=math.radians(60), theta3=math.radians(35), joint=PinnedSpring(100.0), n_modes=5,
                        elements_per_link=8)
    np.testing.assert_allclose(fe.modal_mass, np.eye(5), atol=1e-10)
    np.testing.assert_allclose(fe.modal_stiffness, np.diag(fe.omega**2), rtol=1e-8, atol=1e-8 * fe.omega.max() ** 2)
    ip = np.setdiff1d(np.arange(fe.coordinates.shape[1]), fe.system.oop)
    assert np.all(fe.coordinates[:, ip] == 0.0)
    assert np.all(fe.tip_deflection > 0)  # modal's sign rule


def test_the_out_of_plane_self_check_catches_a_wrong_mode():
    fe = solve_fe_modes(P, theta2=math.pi / 2, theta3=0.4, joint=Clamped(), n_modes=2, elements_per_link=4)
    fe.check_out_of_plane()
    bad = fe.coordinates.copy()
    bad[0] = bad[1]  # mode 2's shape with mode 1's frequency
    fe.coordinates = bad
    with pytest.raises(RuntimeError, match="mode 1"):
        fe.check_out_of_plane()


def test_free_joint_gives_a_rigid_mode_first():
    fe = solve_fe_modes(P, theta2=math.pi / 2, theta3=0.3, joint=PinnedSpring(0.0), n_modes=3, elements_per_link=8)
    assert fe.frequencies_hz[0] == pytest.approx(0.0, abs=1e-6)
    assert fe.frequencies_hz[1] > 1.0


def test_torsion_off_stiffens_only_link_2_torsion():
    on = solve_fe_modes(P, theta2=math.pi / 2, theta3=0.0, joint=Clamped(), n_modes=4, elements_per_link=8)
    off = solve_fe_modes(P, theta2=math.pi / 2, theta3=0.0, joint=Clamped(), n_modes=3, torsion=False,
                         elements_per_link=8)
    # at theta3 = 0 torsion decouples: the bending modes are unchanged, the torsion mode is gone
    bending = [0, 1, 3]
    np.testing.assert_allclose(off.frequencies_hz, on.frequencies_hz[bending], rtol=1e-9)
    assert np.abs(off.T2).max() < 1e-9
