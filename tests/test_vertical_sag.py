"""The in-plane modes about the exact static sag (modal.vertical_sag; solve_vertical_modes(..., sag=True)).

Independent witnesses: the gravity-free exact vertical solver (modal.vertical: boundary rows on the link bases, a
different construction from this module's assembled transfer-matrix stiffness), the vertical spec's exudyn "full"
rows (printed to 0.01 point), the exudyn arm linearized about its own sag (fe_reference.gravity, Richardson
32/64), and invariants (mass orthonormality of the fields, the fields' own kinematic equation)."""

import math

import numpy as np
import pytest

from modal import ArmParameters, Clamped, SpringHinge, solve_vertical_modes
from modal.vertical_sag import SaggedVerticalEquation, SaggedVerticalModeSet, solve_vertical_sag_modes

P = ArmParameters.preset()
PJ3 = ArmParameters(**{**P.as_dict(vertical=True), "J3": 0.005})   # a rotor on link 3's root too
G = 9.81
S = SpringHinge


@pytest.mark.parametrize("params, theta3, shoulder, elbow", [
    (P, 0.0, Clamped(), Clamped()), (P, 1.0, S(K=100.0), S(K=100.0)), (PJ3, -0.7, S(K=50.0), S(K=300.0)),
    (PJ3, 2.4, Clamped(), S(K=20.0))])
def test_vanishing_gravity_joins_the_exact_vertical_solver(params, theta3, shoulder, elbow):
    """g = 1e-9: the sag is nil and the assembled stiffness's roots equal modal.vertical's to 1e-10 (8 modes; the
    weights' own effect at 1e-9 m/s^2 is below 1e-11, and the roots, polished on the eigenvalue of K that crosses
    zero, are good to a few 1e-11 with the axial rigidity's spread in K)."""
    m = solve_vertical_sag_modes(params, theta2=1.3, theta3=theta3, shoulder=shoulder, elbow=elbow, gravity=1e-9,
                                 n_modes=8)
    r = solve_vertical_modes(params, theta3=theta3, shoulder=shoulder, elbow=elbow, n_modes=8)
    np.testing.assert_allclose(m.omega, r.omega, rtol=1e-10)


@pytest.mark.parametrize("shoulder, elbow", [(Clamped(), Clamped()), (S(K=100.0), S(K=100.0))])
def test_fields_are_mass_orthonormal_and_satisfy_the_kinematics(shoulder, elbow):
    """8 modes at theta2 = 1.2, theta3 = 0.8 (J3 = 0.005): the fields' mass products (quadrature of rho (u u + w w)
    plus the bodies and hubs, evaluated from the fields alone) are the identity to 1e-10, and the fields satisfy
    w' = psi - k0 u (central differences, 1e-7)."""
    m = solve_vertical_sag_modes(PJ3, theta2=1.2, theta3=0.8, shoulder=shoulder, elbow=elbow, gravity=G, n_modes=8)
    np.testing.assert_allclose(m.mass_matrix, np.eye(8), atol=1e-10)
    x, h = np.linspace(0.01, PJ3.L2 - 0.01, 9), 1e-6
    f0, d = m.fields(2, x), (m.fields(2, x + h) - m.fields(2, x - h)) / (2 * h)
    k0 = np.polynomial.polynomial.polyval(x, m.equation.links[0]["k0"])
    assert np.abs(d[:, 1] - (f0[:, 2] - k0 * f0[:, 0])).max() < 1e-7 * np.abs(f0[:, 2]).max()


def test_the_vertical_specs_full_rows():
    """theta2 = 0 (link 2 standing), theta3 = 90 deg: the spec's exudyn "static sag + tangent" rows, c/c and s/s
    (K = 100), to their printed 0.01 point; the preload alone (solve_vertical_modes(gravity=)) misses them by up
    to 3.5 points."""
    rows = {"c/c": ((Clamped(), Clamped()), [-2.18, -2.22, -0.51, -0.06, -0.54]),
            "s/s": ((S(K=100.0), S(K=100.0)), [-7.25, -1.96, -0.51, -0.47, -0.17])}
    for (shoulder, elbow), expected in rows.values():
        kw = dict(theta3=math.pi / 2, shoulder=shoulder, elbow=elbow, n_modes=5)
        off = solve_vertical_modes(P, **kw).frequencies_hz
        on = solve_vertical_modes(P, gravity=G, theta2=0.0, sag=True, **kw).frequencies_hz
        np.testing.assert_allclose(100 * (on / off - 1), expected, atol=0.0051)
        pre = solve_vertical_modes(P, gravity=G, theta2=0.0, **kw).frequencies_hz
        assert np.abs(100 * (pre / off - 1) - expected).max() > 1.0


def test_count_and_roots_agree():
    """Just below / above each root the count is j - 1 / j."""
    eq = SaggedVerticalEquation(P, 1.0, 0.6, S(K=100.0), Clamped(), gravity=G)
    w = eq.roots(6)
    np.testing.assert_array_equal(eq.count(w * (1 - 1e-9)), np.arange(6))
    np.testing.assert_array_equal(eq.count(w * (1 + 1e-9)), np.arange(1, 7))


CASES = [(math.pi / 2, 60, S(K=100.0), S(K=100.0)), (math.pi / 2, 0, Clamped(), Clamped()),
         (1.2, 46, S(K=100.0), Clamped()), (2.6, -23, Clamped(), S(K=50.0)), (0.4, 75, S(K=300.0), S(K=300.0))]


@pytest.mark.slow
@pytest.mark.parametrize("theta2, theta3_deg, shoulder, elbow", CASES)
def test_against_the_fe_about_its_sag(theta2, theta3_deg, shoulder, elbow):
    """The exudyn arm's in-plane modes about its sag (Richardson 32/64): f1..f5 within 0.1 %, the shift within 0.02
    point (measured at most 5e-4 on seven configurations; the preload alone is up to 5.2 points off, on f5)."""
    pytest.importorskip("exudyn")
    from fe_reference.compare import richardson
    from fe_reference.gravity import solve_fe_gravity_modes

    kw = dict(theta3=math.radians(theta3_deg), shoulder=shoulder, elbow=elbow, n_modes=5)
    fe = {g: richardson(*[solve_fe_gravity_modes(P, theta2=theta2, plane="vertical", g=g, elements_per_link=m,
                                                 **kw).frequencies_hz for m in (32, 64)], ratio=2.0) for g in (0.0, G)}
    off = solve_vertical_modes(P, **kw).frequencies_hz
    on = solve_vertical_modes(P, gravity=G, theta2=theta2, sag=True, **kw).frequencies_hz
    np.testing.assert_allclose(on, fe[G], rtol=1e-3)
    assert np.abs(100 * (on / off - 1) - 100 * (fe[G] / fe[0.0] - 1)).max() < 0.02


def test_bad_input_is_refused_by_name():
    with pytest.raises(ValueError, match="sag=True needs gravity"):
        solve_vertical_modes(P, theta3=0.0, shoulder=Clamped(), elbow=Clamped(), sag=True)
    with pytest.raises(TypeError, match="sag"):
        solve_vertical_modes(P, theta3=0.0, shoulder=Clamped(), elbow=Clamped(), gravity=G, theta2=1.0, sag=1)
    with pytest.raises(ValueError, match="free hinge"):
        solve_vertical_sag_modes(P, theta2=1.0, theta3=0.0, shoulder=S(K=0.0), elbow=Clamped(), gravity=G)
    with pytest.raises(ValueError, match="statically unstable"):
        solve_vertical_sag_modes(P, theta2=0.0, theta3=0.0, shoulder=S(K=8.0), elbow=Clamped(), gravity=G)
    with pytest.raises(TypeError, match="elbow"):
        SaggedVerticalEquation(P, 1.0, 0.0, Clamped(), 3.0, gravity=G)
    with pytest.raises(ValueError, match="gravity"):
        SaggedVerticalEquation(P, 1.0, 0.0, Clamped(), Clamped(), gravity=0.0)
    assert isinstance(solve_vertical_modes(P, theta3=0.0, shoulder=Clamped(), elbow=Clamped(), gravity=G, theta2=1.0,
                                           sag=True, n_modes=1), SaggedVerticalModeSet)


@pytest.mark.parametrize("theta2", [0.0, math.pi])
@pytest.mark.parametrize("shoulder, elbow", [(Clamped(), Clamped()), (S(K=100.0), S(K=300.0))])
def test_a_straight_column_does_not_sag_and_equals_the_preloaded_solver(theta2, shoulder, elbow):
    """Standing or hanging straight (theta3 = 0) the weights bend nothing: the modes about the sag are the
    preloaded ones of modal.vertical (10.9, a different construction), 6 modes to 1e-11."""
    kw = dict(theta3=0.0, shoulder=shoulder, elbow=elbow, gravity=G, theta2=theta2, n_modes=6)
    np.testing.assert_allclose(solve_vertical_modes(P, sag=True, **kw).omega, solve_vertical_modes(P, **kw).omega,
                               rtol=1e-11)


def _plane(u, w, b3):
    """(u, w) along link 3's e3, n3 -> (outward, up), link 3 at b3 from the upward vertical."""
    return np.array([u * math.sin(b3) - w * math.cos(b3), u * math.cos(b3) + w * math.sin(b3)])


@pytest.mark.parametrize("theta2, theta3, shoulder, elbow", [(1.3, 0.4, S(K=100.0), S(K=300.0)),
                                                             (0.6, -1.1, Clamped(), S(K=50.0))])
def test_static_response_joins_the_gravity_free_statics_and_is_reciprocal(theta2, theta3, shoulder, elbow):
    """g = 1e-9: the static response about the sag to each of tau2, tau3 and the two tip-force directions equals
    modal.vertical's exact gravity-free statics (vertical_static_deflection; its tau2 is the opposite sense) to
    1e-8; at g the tip compliance is symmetric (Maxwell-Betti) to 1e-11 and differs from the gravity-free one."""
    from modal.vertical import vertical_static_deflection

    b3 = theta2 - theta3
    e3, n3 = np.array([math.sin(b3), math.cos(b3)]), np.array([-math.cos(b3), math.sin(b3)])
    eq = SaggedVerticalEquation(P, theta2, theta3, shoulder, elbow, gravity=1e-9)
    kw = dict(theta3=theta3, shoulder=shoulder, elbow=elbow)
    for load, ref in (({"tip_force": (1.0, 0.0)}, dict(tip_force_axial=e3[0], tip_force_normal=n3[0])),
                      ({"tip_force": (0.0, 1.0)}, dict(tip_force_axial=e3[1], tip_force_normal=n3[1])),
                      ({"tau2": 1.0}, dict(tau2=-1.0)), ({"tau3": 1.0}, dict(tau3=1.0))):
        if ("tau2" in load and isinstance(shoulder, Clamped)) or ("tau3" in load and isinstance(elbow, Clamped)):
            continue
        got = np.array(eq.static_response(**load)["tip"])
        f = vertical_static_deflection(P, **kw, **ref)
        want = _plane(*f.tip_displacement[0], b3)
        np.testing.assert_allclose(got, want, rtol=1e-8, atol=1e-12 * np.abs(want).max())
    eqg = SaggedVerticalEquation(P, theta2, theta3, shoulder, elbow, gravity=G)
    C = np.array([eqg.static_response(tip_force=e)["tip"] for e in np.eye(2)]).T
    assert abs(C[0, 1] - C[1, 0]) < 1e-11 * np.abs(C).max()
    C0 = np.array([eq.static_response(tip_force=e)["tip"] for e in np.eye(2)]).T
    assert np.abs(C - C0).max() > 1e-3 * np.abs(C0).max()


@pytest.mark.slow
@pytest.mark.parametrize("theta2, theta3, shoulder, elbow", [(math.pi / 2, 0.5, S(K=200.0), S(K=100.0)),
                                                             (1.2, 0.8, S(K=100.0), Clamped()),
                                                             (0.4, 1.3, Clamped(), Clamped())])
def test_static_tip_compliance_about_the_sag_against_the_fe(theta2, theta3, shoulder, elbow):
    """The in-plane tip compliance about the sag (2 x 2, outward/up) against exudyn's: central differences of its
    nonlinear static solutions under +-2 mN about its sag (fe_reference.gravity.static_response), at 32 and 64
    elements converging as h^2 (measured 8e-5, 2e-5), Richardson-extrapolated within 5e-6 of the largest entry."""
    pytest.importorskip("exudyn")
    from fe_reference.compare import richardson
    from fe_reference.gravity import solve_fe_gravity_modes, static_response

    eq = SaggedVerticalEquation(P, theta2, theta3, shoulder, elbow, gravity=G)
    C = np.array([eq.static_response(tip_force=e)["tip"] for e in np.eye(2)]).T
    fe = []
    for m in (32, 64):
        r = solve_fe_gravity_modes(P, theta2=theta2, theta3=theta3, joint=Clamped(), shoulder=shoulder, elbow=elbow,
                                   n_modes=1, elements_per_link=m, plane="vertical")
        mod = r.model
        tip = mod.node_coordinates(mod.nodes3[-1])[:3]
        Cf = np.zeros((2, 2))
        for k, d in enumerate(np.eye(3)[:2]):   # exudyn X outward, Y up
            Cf[:, k] = ((static_response(mod, 2e-3 * d) - static_response(mod, -2e-3 * d)) / 4e-3)[tip][:2]
        fe.append(Cf)
    assert np.abs(C - richardson(fe[0], fe[1], ratio=2.0)).max() < 5e-6 * np.abs(C).max()
