"""Issue 14's acceptance: the horizontal modes linearized about the exact sag (``solve_modes(..., gravity=g,
sag=True)``) against the exudyn arm linearized about its own solved sag (fe_reference.gravity), the independent
witness: dead loads on every node and body, a nonlinear static solve in load steps, ComputeLinearizedSystem about
the copied static state; Richardson-extrapolated from 32 and 64 elements per link (the shift converges to about
7e-4 percentage point there).

The issue asks f1..f4 within 0.1 % of the FE over theta3 = 0..90 deg (both orientations of link 3), clamped and
pinned K1 = 50, 100, 300. ``benchmarks/horizontal_gravity.py`` runs the whole grid (about 4 minutes) and measures
at most 1e-4 percentage point on every shift; this test takes a spread of 11 of those configurations and holds
the frequencies to the issue's 0.1 % and the shifts (the gravity effect itself, up to 4.6 %) to 0.02 point,
about 0.5 % of the largest shift and 4x the FE's own extrapolation uncertainty."""

import math

import numpy as np
import pytest

pytest.importorskip("exudyn")

from modal import ArmParameters, Clamped, PinnedSpring, solve_modes  # noqa: E402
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
    np.testing.assert_allclose(on, fe_on, rtol=1e-3)                        # the 0.1 %
    shift, shift_fe = 100 * (on / off - 1), 100 * (fe_on / fe_off - 1)
    assert np.abs(shift - shift_fe).max() < 0.02, (shift, shift_fe)
    assert np.abs(shift_fe).max() > 0.2                                       # the effect is there to be missed
