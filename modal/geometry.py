"""The arm's rigid geometry and the sign conventions shared by the model, the FMU and the FE model.

Base frame: z up along joint 1's axis; at theta1 = 0 the arm lies in the x-z plane with link 2
leaning towards +x. The horizontal deflections y2, y3 point along the out-of-plane unit vector
``n_y = (-sin theta1, cos theta1, 0)``, i.e. the way a point of the arm moves when theta1 grows.
T2 is link 2's twist, right-handed about link 2's outward axis e2. With these conventions the
joint-1 rotation splits into ``y2'(0) = sin(theta2) theta1`` and ``T2(0) = cos(theta2) theta1``
and the elbow condition ``y3'(0) = cos(theta3) y2'(L2) - sin(theta3) T2(L2)`` of docs/model.md holds
exactly when link 3 makes the angle ``theta2 - theta3`` with the upward vertical: a positive
elbow angle turns link 3 up, towards the vertical (at theta2 = 90 deg the sign of theta3 changes
no frequency; with the complete root kinematics it does).
"""

from __future__ import annotations

import math

import numpy as np

from ._validation import check_finite

__all__ = ["link_directions", "elbow_position", "tip_position", "horizontal_normal"]


def link_directions(theta1: float, theta2: float, theta3: float) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors along link 2 and link 3 in the base frame.

    Parameters
    ----------
    theta1, theta2, theta3 : float
        Joint angles [rad]: joint 1 about the vertical, shoulder angle from the vertical,
        relative elbow angle (0 = links collinear).

    Returns
    -------
    e2, e3 : numpy.ndarray, shape (3,)

    Examples
    --------
    >>> e2, e3 = link_directions(0.0, math.pi / 2, math.pi / 2)
    >>> np.round(e2, 12).tolist(), np.round(e3, 12).tolist()
    ([1.0, 0.0, 0.0], [0.0, 0.0, 1.0])
    """
    for name, v in (("theta1", theta1), ("theta2", theta2), ("theta3", theta3)):
        check_finite(name, v)
    c1, s1 = math.cos(theta1), math.sin(theta1)
    a2, a3 = theta2, theta2 - theta3
    e2 = np.array([math.sin(a2) * c1, math.sin(a2) * s1, math.cos(a2)])
    e3 = np.array([math.sin(a3) * c1, math.sin(a3) * s1, math.cos(a3)])
    return e2, e3


def horizontal_normal(theta1: float) -> np.ndarray:
    """Unit vector of positive horizontal deflection, ``(-sin theta1, cos theta1, 0)``.

    >>> horizontal_normal(0.0).tolist()
    [-0.0, 1.0, 0.0]
    """
    check_finite("theta1", theta1)
    return np.array([-math.sin(theta1), math.cos(theta1), 0.0])


def elbow_position(L2: float, theta1: float, theta2: float, theta3: float = 0.0) -> np.ndarray:
    """Position of the elbow (end of link 2) in the base frame [m].

    >>> np.round(elbow_position(0.52, 0.0, math.pi / 2), 12).tolist()
    [0.52, 0.0, 0.0]
    """
    e2, _ = link_directions(theta1, theta2, theta3)
    return L2 * e2


def tip_position(
    L2: float, L3: float, theta1: float, theta2: float, theta3: float, tip_deflection: float = 0.0
) -> np.ndarray:
    """Tip position in the base frame [m]: rigid kinematics plus the horizontal deflection.

    Parameters
    ----------
    L2, L3 : float
        Link lengths [m].
    theta1, theta2, theta3 : float
        Joint angles [rad].
    tip_deflection : float, optional
        Horizontal tip deflection y3(L3) [m] along :func:`horizontal_normal`.

    Returns
    -------
    numpy.ndarray, shape (3,)

    Examples
    --------
    >>> np.round(tip_position(0.52, 0.52, 0.0, math.pi / 2, 0.0, 0.01), 12).tolist()
    [1.04, 0.01, 0.0]
    """
    check_finite("tip_deflection", tip_deflection)
    e2, e3 = link_directions(theta1, theta2, theta3)
    return L2 * e2 + L3 * e3 + tip_deflection * horizontal_normal(theta1)
