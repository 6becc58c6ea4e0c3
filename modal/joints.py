"""Joint models: a clamped joint, joint 1's servo-controlled pinned-spring joint, and the in-plane
joints' (2 and 3) servo-controlled spring hinge."""

from __future__ import annotations

import dataclasses
from typing import Union

from ._validation import check_bool, check_in_range, check_nonnegative

__all__ = ["Clamped", "PinnedSpring", "SpringHinge", "Joint", "PlanarJoint", "MAX_HINGE_STIFFNESS"]

#: Largest SpringHinge stiffness accepted [N m/rad]: beyond it the exact dynamic stiffness loses the
#: links' own stiffness to round-off (use Clamped()).
MAX_HINGE_STIFFNESS = 1e12


@dataclasses.dataclass(frozen=True)
class Clamped:
    """Joint 1 locked: y2(0) = y2'(0) = T2(0) = 0.

    >>> Clamped()
    Clamped()
    """

    @property
    def name(self) -> str:
        """Short name used in reports, ``"clamped"``."""
        return "clamped"


@dataclasses.dataclass(frozen=True)
class PinnedSpring:
    """Joint 1 free to turn about the vertical axis against a servo spring.

    Parameters
    ----------
    K1 : float
        Proportional servo gain [N m/rad], >= 0. ``K1 = 0`` is a free joint, whose rigid
        mode (0 Hz) is returned as the first mode.
    root_twist : bool, optional
        ``False`` (the paper's model): T2(0) = 0. ``True``: the complete joint kinematics,
        in which joint 1's rotation also twists link 2 at its root,
        ``T2(0) = cot(theta2) y2'(0)``, and link 2's root torque enters the joint balance.

    Raises
    ------
    ValueError
        If K1 is not finite or negative.

    Examples
    --------
    >>> PinnedSpring(K1=100.0)
    PinnedSpring(K1=100.0, root_twist=False)
    >>> PinnedSpring(K1=-1.0)
    Traceback (most recent call last):
    ...
    ValueError: K1 = -1.0 is not allowed: it must be finite and >= 0
    """

    K1: float
    root_twist: bool = False

    def __post_init__(self) -> None:
        check_nonnegative("K1", self.K1)
        check_bool("root_twist", self.root_twist)
        object.__setattr__(self, "K1", float(self.K1))

    @property
    def name(self) -> str:
        """Short name used in reports, ``"pinned"``."""
        return "pinned"


@dataclasses.dataclass(frozen=True)
class SpringHinge:
    """An in-plane joint (joint 2 at the shoulder or joint 3 at the elbow) turning against a servo spring.

    The hinge's axis is the normal to the arm's plane; a proportional servo holds it with
    ``tau = -K gamma`` (gamma the joint's deflection from its commanded angle). The hub/rotor
    inertia comes from the parameters: ``ArmParameters.J2`` (shoulder, turning with link 2's root)
    or ``J3`` (elbow rotor, turning with link 3's root).

    Parameters
    ----------
    K : float
        Proportional servo gain [N m/rad], in [0, 1e12]. ``K = 0`` is a free hinge, whose rigid
        mode (0 Hz) is returned among the first modes.

    Raises
    ------
    ValueError
        If K is not finite, negative or above :data:`MAX_HINGE_STIFFNESS` (use ``Clamped()``).

    Examples
    --------
    >>> SpringHinge(K=100.0)
    SpringHinge(K=100.0)
    >>> SpringHinge(K=1e13)
    Traceback (most recent call last):
    ...
    ValueError: K = 10000000000000.0 N m/rad is out of range: it must lie in [0, 1e+12] N m/rad
    """

    K: float

    def __post_init__(self) -> None:
        check_nonnegative("K", self.K)
        check_in_range("K", self.K, 0.0, MAX_HINGE_STIFFNESS, unit="N m/rad")
        object.__setattr__(self, "K", float(self.K))

    @property
    def name(self) -> str:
        """Short name used in reports, ``"spring"``."""
        return "spring"


Joint = Union[Clamped, PinnedSpring]
#: The in-plane joints' models (joint 2, joint 3).
PlanarJoint = Union[Clamped, SpringHinge]
