"""The gravity acceptance: the horizontal modes linearized about the exact sag (``solve_modes(..., gravity=g,
sag=True)``) against the exudyn arm linearized about its own solved sag (fe_reference.gravity), the independent
witness: dead loads on every node and body, a nonlinear static solve in load steps, ComputeLinearizedSystem about
the copied static state; Richardson-extrapolated from 32 and 64 elements per link (the shift converges to about
7e-4 percentage point there).

The target: f1..f4 within 0.1 % of the FE over theta3 = 0..90 deg (both orientations of link 3), clamped and
pinned K1 = 50, 100, 300. ``flexarm/validation/horizontal_gravity.py`` runs the whole grid (about 4 minutes) and measures
at most 1e-4 percentage point on every shift; this test takes a spread of 11 of those configurations and holds
the frequencies to that 0.1 % and the shifts (the gravity effect itself, up to 4.6 %) to 0.02 point,
about 0.5 % of the largest shift and 4x the FE's own extrapolation uncertainty."""

import math

import numpy as np
import pytest

pytest.importorskip("exudyn")

from modal import ArmParameters, Clamped, PinnedSpring, SpringHinge, solve_modes  # noqa: E402
from fe_reference.compare import richardson  # noqa: E402
from fe_reference.gravity import solve_fe_gravity_modes  # noqa: E402

P = ArmParameters.preset()
G = 9.81
CASES = [  # joint 1, theta3 [deg] (positive: link 3 turned up)
    (Clamped(), 0), (Clamped(), 40), (Clamped(), 90), (Clamped(), -90),
    (PinnedSpring(50.0), 0), (PinnedSpring(50.0), -20), (PinnedSpring(50.0), 90),
    (PinnedSpring(100.0), 50), (PinnedSpring(100.0), -70),
    (PinnedSpring(300.0), 30), (PinnedSpring(300.0), -90),
]


def _fe(joint, theta3, g):
    f = [solve_fe_gravity_modes(P, theta2=math.pi / 2, theta3=theta3, joint=joint, n_modes=4, g=g,
                                elements_per_link=m).frequencies_hz for m in (32, 64)]
    return richardson(f[0], f[1], ratio=2.0)


@pytest.mark.slow
@pytest.mark.parametrize("joint, theta3_deg", CASES, ids=[f"{j!r}-{d}" for j, d in CASES])
def test_modes_about_the_sag_match_the_fe(joint, theta3_deg):
    th3 = math.radians(theta3_deg)
    fe_on, fe_off = _fe(joint, th3, G), _fe(joint, th3, 0.0)
    kw = dict(theta2=math.pi / 2, theta3=th3, joint=joint, n_modes=4)
    on = solve_modes(P, gravity=G, sag=True, **kw).frequencies_hz
    off = solve_modes(P, **kw).frequencies_hz
    np.testing.assert_allclose(on, fe_on, rtol=1e-3)                        # the 0.1 % target
    shift, shift_fe = 100 * (on / off - 1), 100 * (fe_on / fe_off - 1)
    assert np.abs(shift - shift_fe).max() < 0.02, (shift, shift_fe)
    assert np.abs(shift_fe).max() > 0.2                                       # the effect is there to be missed


SPRING_CASES = [  # joint 1, shoulder, elbow, theta3 [deg]
    (Clamped(), SpringHinge(K=100.0), Clamped(), 60),
    (Clamped(), SpringHinge(K=300.0), SpringHinge(K=50.0), -60),
    (PinnedSpring(100.0, root_twist=True), SpringHinge(K=100.0), SpringHinge(K=100.0), 0),
    (PinnedSpring(100.0, root_twist=True), SpringHinge(K=300.0), SpringHinge(K=50.0), 60),
]


@pytest.mark.slow
@pytest.mark.parametrize("joint, shoulder, elbow, theta3_deg", SPRING_CASES,
                         ids=[f"{j!r}-{s!r}-{e!r}-{d}" for j, s, e, d in SPRING_CASES])
def test_servo_joints_turn_statically_and_the_modes_follow(joint, shoulder, elbow, theta3_deg):
    """Servo joints 2 and 3 (SpringHinge K in the plane) turn statically by the weights' moment over K (here up to
    6.8 deg at the shoulder): ``solve_modes(..., sag=True, shoulder=, elbow=)`` linearizes at the turned angles.
    Against the FE with the same joints (Richardson 32/64), shifts within 0.02 point (measured 1e-4).

    Like with like: the FE fixes the elbow body's inertia Jc(theta3) to link 2's end at the commanded theta3, the
    model evaluates it at the static angle (the elbow's hardware on link 3's side turns with the servo). That
    difference alone is up to 0.09 point on f3 (K3 = 50, theta3 = 60 deg), so the model here gets the FE's Jc
    (Jc0 moved by Jc_sin2 (sin^2 theta3 - sin^2 theta3_static)); the gravity-free reference is the plain model."""
    import dataclasses

    from modal.gravity import SaggedState

    th3 = math.radians(theta3_deg)
    kw = dict(theta2=math.pi / 2, theta3=th3, joint=joint, n_modes=4)
    f = {g: richardson(*[solve_fe_gravity_modes(P, g=g, shoulder=shoulder, elbow=elbow, elements_per_link=m,
                                                **kw).frequencies_hz for m in (32, 64)], ratio=2.0) for g in (0.0, G)}
    st = SaggedState(P, math.pi / 2, th3, G, shoulder=shoulder, elbow=elbow)
    assert abs(st.theta2_static - math.pi / 2) > 0.01 or abs(st.theta3_static - th3) > 0.005   # the joints do turn
    pj = dataclasses.replace(P, Jc0=P.Jc0 + P.Jc_sin2 * (math.sin(th3) ** 2 - math.sin(st.theta3_static) ** 2))
    on = solve_modes(pj, gravity=G, sag=True, shoulder=shoulder, elbow=elbow, **kw).frequencies_hz
    off = solve_modes(P, **kw).frequencies_hz
    np.testing.assert_allclose(on, f[G], rtol=1e-3)
    shift, shift_fe = 100 * (on / off - 1), 100 * (f[G] / f[0.0] - 1)
    assert np.abs(shift - shift_fe).max() < 0.02, (shift, shift_fe)
    rigid = solve_modes(P, gravity=G, sag=True, **kw).frequencies_hz     # the joints' turn matters
    assert np.abs(100 * (rigid / off - 1) - shift_fe).max() > 0.1
