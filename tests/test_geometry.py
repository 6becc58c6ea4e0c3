"""Rigid geometry and the sign convention tying it to docs/model.md's kinematic conditions."""

import math

import numpy as np
import pytest

from modal.geometry import horizontal_normal, link_directions, tip_position


@pytest.mark.parametrize("theta2, theta3", [(math.pi / 2, 0.3), (0.5, 1.1), (2.5, -0.7)])
def test_joint_rotation_splits_into_slope_and_twist(theta2, theta3):
    """A small theta1 turns link 2's axis by sin(theta2) theta1 about its in-plane normal and twists it by
    cos(theta2) theta1; link 3's slope is then cos(theta3) y2' - sin(theta3) T2 (docs/model.md's (17'))."""
    e2, e3 = link_directions(0.0, theta2, theta3)
    y = horizontal_normal(0.0)
    z = np.array([0.0, 0.0, 1.0])
    n2, n3 = np.cross(e2, y), np.cross(e3, y)
    slope2, twist2 = z @ n2, z @ e2
    assert slope2 == pytest.approx(math.sin(theta2)) and twist2 == pytest.approx(math.cos(theta2))
    # a rotation vector r = y2' n2 + T2 e2 at the elbow; its component about n3 is link 3's slope
    for y2p, t2 in ((1.0, 0.0), (0.0, 1.0), (0.3, -0.8)):
        r = y2p * n2 + t2 * e2
        assert r @ n3 == pytest.approx(math.cos(theta3) * y2p - math.sin(theta3) * t2)


def test_tip_position():
    L2, L3 = 0.52, 0.4
    p = tip_position(L2, L3, math.pi / 2, math.pi / 2, 0.0, 0.01)
    np.testing.assert_allclose(p, [-0.01, L2 + L3, 0.0], atol=1e-15)
    p = tip_position(L2, L3, 0.0, math.pi / 2, math.pi / 2)
    np.testing.assert_allclose(p, [L2, 0.0, L3], atol=1e-15)


def test_tip_position_rejects_nan():
    with pytest.raises(ValueError, match="theta1"):
        tip_position(1.0, 1.0, math.nan, 0.0, 0.0)
