"""The exudyn witness of the arm's modes about its sag under its own weight (fe_reference.gravity)."""

import math

import numpy as np
import pytest

pytest.importorskip("exudyn")

from scipy.integrate import solve_ivp  # noqa: E402
from scipy.optimize import brentq  # noqa: E402

from modal import ArmParameters, Clamped, PinnedSpring, SpringHinge, solve_vertical_modes  # noqa: E402
from fe_reference.compare import richardson  # noqa: E402
from fe_reference.gravity import (  # noqa: E402
    horizontal_shift_table,
    solve_fe_gravity_modes,
    static_response,
)
from fe_reference.modes import solve_fe_modes  # noqa: E402
from fe_reference.vertical import solve_fe_vertical_modes  # noqa: E402

P = ArmParameters.preset()
G = 9.81
S = SpringHinge


# --- gravity off: the current witnesses, bit for bit ---------------------------------------------

@pytest.mark.parametrize("theta2, theta3, joint", [
    (math.pi / 2, 0.3, Clamped()),
    (math.pi / 3, -1.0, PinnedSpring(100.0)),
    (math.pi / 2, math.pi / 2, PinnedSpring(50.0)),
])
def test_without_gravity_the_horizontal_frequencies_are_solve_fe_modes_bit_for_bit(theta2, theta3, joint):
    kw = dict(theta2=theta2, theta3=theta3, joint=joint, n_modes=6, elements_per_link=16)
    a = solve_fe_gravity_modes(P, g=0.0, **kw).frequencies_hz
    b = solve_fe_modes(P, **kw).frequencies_hz
    assert np.array_equal(a, b), a / b - 1.0


@pytest.mark.parametrize("theta3, shoulder, elbow", [
    (0.0, Clamped(), Clamped()),
    (1.0, S(K=100.0), Clamped()),
    (-2.0, Clamped(), S(K=100.0)),
    (0.5, S(K=100.0), S(K=5.0)),
])
def test_without_gravity_the_vertical_frequencies_are_solve_fe_vertical_modes_bit_for_bit(theta3, shoulder, elbow):
    kw = dict(theta3=theta3, shoulder=shoulder, elbow=elbow, n_modes=6, elements_per_link=16)
    a = solve_fe_gravity_modes(P, theta2=math.pi / 2, plane="vertical", g=0.0, **kw).frequencies_hz
    b = solve_fe_vertical_modes(P, **kw).frequencies_hz
    assert np.array_equal(a, b), a / b - 1.0


def test_the_linearization_needs_the_static_state_copied():
    """The trap: without the copy exudyn linearizes about the undeformed arm (gravity-free numbers)."""
    kw = dict(theta2=math.pi / 2, theta3=math.pi / 2, n_modes=4, elements_per_link=16)
    off = solve_fe_gravity_modes(P, g=0.0, **kw).frequencies_hz
    not_copied = solve_fe_gravity_modes(P, copy_static_state=False, **kw)
    on = solve_fe_gravity_modes(P, **kw).frequencies_hz
    assert not_copied.sag.tip_displacement[2] < -0.04          # the sag was solved (43 mm tip drop) ...
    np.testing.assert_allclose(not_copied.frequencies_hz, off, rtol=1e-13)   # ... and ignored
    assert on[0] / off[0] - 1.0 < -0.04                          # the quoted estimate: -4.6 % on f1


# --- the planes about the sag ---------------------------------------------------------------------

@pytest.mark.parametrize("plane, theta2, theta3, joint, shoulder, elbow", [
    ("horizontal", math.pi / 2, math.pi / 2, Clamped(), None, None),
    ("horizontal", math.pi / 4, -1.0, PinnedSpring(100.0), S(K=200.0), S(K=100.0)),
    ("vertical", 2.0, 0.5, Clamped(), S(K=300.0), Clamped()),
])
def test_the_sag_does_not_couple_the_planes(plane, theta2, theta3, joint, shoulder, elbow):
    """Gravity and the sag lie in the arm's plane and the Rxyz nodes are mirror-equivariant: the cross blocks
    of the tangent stiffness, the mass matrix and the constraints stay exactly zero, although the sag
    turns the elbow by degrees."""
    r = solve_fe_gravity_modes(P, theta2=theta2, theta3=theta3, joint=joint, shoulder=shoulder, elbow=elbow,
                               n_modes=2, elements_per_link=8, plane=plane)
    assert abs(r.sag.elbow_rotation) > math.radians(1.0)
    assert r.sag.tip_displacement[1] == 0.0 and r.sag.elbow_displacement[1] == 0.0
    assert max(r.coupling.values()) == 0.0, r.coupling


# --- the tangent stiffness against the nonlinear static response -------------------------------------

def _null_space_solve(K, C, f):
    _, s, vh = np.linalg.svd(C.T)
    N = vh[int(np.sum(s > 1e-10 * s.max())):].T
    return N @ np.linalg.solve(N.T @ K @ N, N.T @ f)


@pytest.mark.parametrize("theta2, theta3, joint, shoulder, elbow", [
    (math.pi / 4, -math.pi / 3, Clamped(), None, None),
    (math.pi / 2, math.pi / 2, PinnedSpring(100.0), None, None),
    (math.pi / 2, 0.5, PinnedSpring(50.0), S(K=200.0), S(K=100.0)),
])
def test_the_tangent_stiffness_is_the_derivative_of_the_static_response(theta2, theta3, joint, shoulder, elbow):
    """Central differences of exudyn's nonlinear static solutions under +-2 mN tip forces (three directions)
    about the sag, against the linear response of the linearized K on its constraints' null space. The
    differences' own error is O(eps^2) (measured: 1e-4 at 0.4 N, 1.6e-6 at 50 mN, 6e-9 at 3 mN); the
    gravity-free K misses by 3 % to 170 %, so the geometric stiffness and the multiplier terms are in."""
    kw = dict(theta2=theta2, theta3=theta3, joint=joint, shoulder=shoulder, elbow=elbow, n_modes=1,
              elements_per_link=16)
    r = solve_fe_gravity_modes(P, **kw)
    r0 = solve_fe_gravity_modes(P, g=0.0, **kw)
    m = r.model
    tip = m.node_coordinates(m.nodes3[-1])[:3]
    eps = 2e-3
    for d in np.eye(3):
        fd = (static_response(m, eps * d) - static_response(m, -eps * d)) / (2.0 * eps)
        f = np.zeros(fd.size)
        f[tip] = d
        lin = _null_space_solve(r.K, r.C, f)
        free = _null_space_solve(r0.K, r0.C, f)
        assert np.linalg.norm(lin - fd) < 1e-6 * np.linalg.norm(fd)
        assert np.linalg.norm(free[tip] - fd[tip]) > 2e-2 * np.linalg.norm(fd[tip])


# --- a vertical straight arm against the beam-column equation ---------------------------------------

def _column_frequencies(p, cos_theta2, g, EI2, EI3, Ic, Itip, n_roots=2):
    """EI w'''' - (N w')' = rho w^2 w on the straight vertical arm, clamped at the shoulder, with the elbow body
    (Mc, Ic) and the tip body (Mtip, Itip), by shooting: w' = t, t' = m/EI, m' = Q + N t, Q' = rho w^2 w,
    the bodies as jumps (m+ = m- - w^2 I t, Q+ = Q- + w^2 M w) and tip conditions (m = w^2 Itip t,
    Q = -w^2 Mtip w); N = -g cos(theta2) (weight beyond the section), tension positive. Roots of the
    2x2 tip determinant [Hz]."""
    L2, L3 = p.L2, p.L3

    def N(x):
        if x <= L2:
            return -g * cos_theta2 * (p.rho2 * (L2 - x) + p.Mc + p.rho3 * L3 + p.Mtip)
        return -g * cos_theta2 * (p.rho3 * (L2 + L3 - x) + p.Mtip)

    def rhs(x, y, w2, EI, rho):
        w, t, m, Q = y.reshape(4, 2)
        return np.concatenate([t, m / EI, Q + N(x) * t, rho * w2 * w])

    def det(om):
        w2 = om * om
        y = np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]).ravel()
        y = solve_ivp(rhs, (0.0, L2), y, args=(w2, EI2, p.rho2), method="DOP853", rtol=1e-12, atol=1e-14).y[:, -1]
        y = y.reshape(4, 2).copy()
        y[2] -= w2 * Ic * y[1]
        y[3] += w2 * p.Mc * y[0]
        y = solve_ivp(rhs, (L2, L2 + L3), y.ravel(), args=(w2, EI3, p.rho3), method="DOP853", rtol=1e-12,
                      atol=1e-14).y[:, -1].reshape(4, 2)
        r1, r2 = y[2] - w2 * Itip * y[1], y[3] + w2 * p.Mtip * y[0]
        return r1[0] * r2[1] - r1[1] * r2[0]

    roots, om, d0 = [], 1.0, det(1.0)
    while len(roots) < n_roots:
        om2 = 1.05 * om
        d1 = det(om2)
        if np.sign(d1) != np.sign(d0):
            roots.append(brentq(det, om, om2, xtol=1e-13, rtol=1e-14))
        om, d0 = om2, d1
    return np.array(roots) / (2.0 * math.pi)


@pytest.mark.parametrize("plane", ["horizontal", "vertical"])
def test_vertical_straight_arm_against_the_beam_column_solution(plane):
    """theta3 = 0, joint 1 clamped, standing (theta2 = 0) and hanging (pi): f1, f2 of the FE (Richardson 32/64)
    against the shooting solution; measured within 3e-6. Quoted: standing -7.1 %, hanging +6.6 % on f1."""
    if plane == "horizontal":
        EI, I = (P.EI2, P.EI3), (P.Ic, P.Itip)
    else:
        EI, I = P.in_plane_rigidities(), (P.Icv, P.Itipv)
    f_off = _column_frequencies(P, 1.0, 0.0, *EI, *I)
    shifts = {}
    for theta2, c in ((0.0, 1.0), (math.pi, -1.0)):
        exact = _column_frequencies(P, c, G, *EI, *I)
        fe = {n: solve_fe_gravity_modes(P, theta2=theta2, theta3=0.0, n_modes=2, elements_per_link=n,
                                        plane=plane).frequencies_hz for n in (32, 64)}
        np.testing.assert_allclose(richardson(fe[32], fe[64]), exact, rtol=1e-5)
        shifts[theta2] = 100.0 * (exact[0] / f_off[0] - 1.0)
    assert abs(shifts[0.0] - (-7.1)) < 0.05 and abs(shifts[math.pi] - 6.6) < 0.05, shifts


# --- the vertical plane against modal.vertical's exact preloaded modes --------------------------------

_PRELOAD_CASES = [
    (0.0, 90.0, Clamped(), Clamped()),
    (0.0, 90.0, S(K=100.0), S(K=100.0)),
    (math.pi, 90.0, Clamped(), Clamped()),
    (math.pi / 4, -60.0, S(K=100.0), Clamped()),
    (2.0, 30.0, Clamped(), S(K=50.0)),
]


@pytest.mark.parametrize("theta2, theta3_deg, shoulder, elbow", _PRELOAD_CASES)
def test_vertical_preload_without_the_sag_matches_modal(theta2, theta3_deg, shoulder, elbow):
    """``preload_only``: modal.vertical's N(x) along the links and no bending (docs/model.md 10.9). FE Richardson
    (32, 64) against solve_vertical_modes(gravity=9.81): the frequencies within 2e-5 (the FE's own
    error, 1e-5 on f5 without gravity) and the shift within 5e-6 of the frequency (measured <= 1.5e-6)."""
    th3 = math.radians(theta3_deg)
    kw = dict(theta3=th3, shoulder=shoulder, elbow=elbow, n_modes=5)
    a0 = solve_vertical_modes(P, **kw).frequencies_hz
    a = solve_vertical_modes(P, gravity=G, theta2=theta2, **kw).frequencies_hz
    fe = {}
    for g in (0.0, G):
        f = {n: solve_fe_gravity_modes(P, theta2=theta2, plane="vertical", g=g, preload_only=True, elements_per_link=n,
                                       **kw).frequencies_hz for n in (32, 64)}
        fe[g] = richardson(f[32], f[64])
    np.testing.assert_allclose(fe[G], a, rtol=2e-5)
    np.testing.assert_allclose((fe[G] / fe[0.0]) / (a / a0), 1.0, atol=5e-6)


def test_vertical_full_sag_rows_of_the_spec():
    """With the sag (the real weights): the vertical spec's two "full (exudyn: static sag + tangent)" rows,
    theta2 = 0, theta3 = 90 deg, K = 100, to their printed 0.01 percentage point."""
    rows = {"c/c": ((Clamped(), Clamped()), [-2.18, -2.22, -0.51, -0.06, -0.54]),
            "s/s": ((S(K=100.0), S(K=100.0)), [-7.25, -1.96, -0.51, -0.47, -0.17])}
    for (shoulder, elbow), expected in rows.values():
        kw = dict(theta2=0.0, theta3=math.pi / 2, shoulder=shoulder, elbow=elbow, n_modes=5, plane="vertical",
                  elements_per_link=32)
        on = solve_fe_gravity_modes(P, **kw).frequencies_hz
        off = solve_fe_gravity_modes(P, g=0.0, **kw).frequencies_hz
        np.testing.assert_allclose(100.0 * (on / off - 1.0), expected, atol=0.01)


# --- the horizontal gravity shifts ----------------------------------------------------------------------

def test_horizontal_shift_table_clamped_rows_of_issue_14():
    """Clamped, theta2 = 90 deg: f1 +0.76 % at theta3 = 0, -4.6 % at 90 deg up, +4.5 % down (Richardson 32/64),
    and the shift converged: 32 -> 64 elements moves it by < 1e-3 percentage points (quoted: 7e-4); the sag
    (elbow 37-47 mm down, turned 6-8 deg; the tip up to 145 mm at theta3 = 0)."""
    t = horizontal_shift_table(theta3_deg=(0, 90), joints=(("clamped", Clamped()),), meshes=(32, 64), n_modes=4)
    s = t.shift_richardson[0, :, :, 0]          # (orientation, theta3)
    assert abs(s[0, 0] - 0.76) < 0.005 and abs(s[1, 0] - 0.76) < 0.005
    assert abs(s[0, 1] - (-4.6)) < 0.05 and abs(s[1, 1] - 4.5) < 0.05
    assert np.abs(t.shift[64] - t.shift[32]).max() < 1e-3
    assert np.all((-0.048 < t.elbow_drop) & (t.elbow_drop < -0.037))
    assert np.all((math.radians(-8.5) < t.elbow_turn) & (t.elbow_turn < math.radians(-6.0)))
    assert abs(t.tip_drop[0, 0] + 0.145) < 0.001


# --- bad input ----------------------------------------------------------------------------------------

def test_bad_arguments_are_refused_by_name():
    kw = dict(theta2=math.pi / 2, theta3=0.0, n_modes=2, elements_per_link=4)
    with pytest.raises(ValueError, match="plane"):
        solve_fe_gravity_modes(P, plane="diagonal", **kw)
    with pytest.raises(ValueError, match="g = -1.0"):
        solve_fe_gravity_modes(P, g=-1.0, **kw)
    with pytest.raises(ValueError, match="n_modes"):
        solve_fe_gravity_modes(P, **{**kw, "n_modes": 0})
    with pytest.raises(TypeError, match="shoulder"):
        solve_fe_gravity_modes(P, shoulder=PinnedSpring(1.0), **kw)
    with pytest.raises(TypeError, match="preload_only"):
        solve_fe_gravity_modes(P, preload_only=1, **kw)


def test_a_spring_shoulder_too_soft_to_hold_the_standing_arm_is_refused():
    """Standing, gravity's 'inverted pendulum' stiffness is about -10.5 N m/rad: K2 = 5 cannot hold it."""
    with pytest.raises(ValueError, match="unstable"):
        solve_fe_gravity_modes(P, theta2=0.0, theta3=0.0, shoulder=S(K=5.0), n_modes=2, elements_per_link=8,
                               plane="vertical")
    r = solve_fe_gravity_modes(P, theta2=0.0, theta3=0.0, shoulder=S(K=50.0), n_modes=2, elements_per_link=8,
                               plane="vertical")
    assert r.frequencies_hz[0] > 0.0
