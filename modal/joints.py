"""Joint-1 boundary models: a clamped joint, or a servo-controlled pinned-spring joint."""

from __future__ import annotations

import dataclasses
from typing import Union

from ._validation import check_bool, check_nonnegative

__all__ = ["Clamped", "PinnedSpring", "Joint"]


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


Joint = Union[Clamped, PinnedSpring]
