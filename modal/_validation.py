"""Small ``check_*`` functions that only raise, naming the parameter, its value and the rule.

Values are printed as plain Python numbers (``7.72``, never ``np.float64(7.72)``), whatever
numeric type the caller passed.
"""

from __future__ import annotations

import math
import numbers

__all__ = [
    "check_finite",
    "check_positive",
    "check_nonnegative",
    "check_in_range",
    "check_int_in_range",
    "check_bool",
]


def _as_real(name: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {value!r} ({type(value).__name__})")
    return float(value)


def check_finite(name: str, value: object) -> None:
    """Raise ``ValueError`` unless ``value`` is a finite real number.

    >>> check_finite("L2", 0.52)
    >>> check_finite("L2", float("nan"))
    Traceback (most recent call last):
    ...
    ValueError: L2 = nan is not allowed: it must be a finite number
    """
    x = _as_real(name, value)
    if not math.isfinite(x):
        raise ValueError(f"{name} = {x!r} is not allowed: it must be a finite number")


def check_positive(name: str, value: object) -> None:
    """Raise ``ValueError`` unless ``value`` is finite and > 0.

    >>> check_positive("EI2", -1.0)
    Traceback (most recent call last):
    ...
    ValueError: EI2 = -1.0 is not allowed: it must be finite and > 0
    """
    x = _as_real(name, value)
    if not (math.isfinite(x) and x > 0.0):
        raise ValueError(f"{name} = {x!r} is not allowed: it must be finite and > 0")


def check_nonnegative(name: str, value: object) -> None:
    """Raise ``ValueError`` unless ``value`` is finite and >= 0.

    >>> check_nonnegative("Mc", 0.0)
    >>> check_nonnegative("Mc", -0.1)
    Traceback (most recent call last):
    ...
    ValueError: Mc = -0.1 is not allowed: it must be finite and >= 0
    """
    x = _as_real(name, value)
    if not (math.isfinite(x) and x >= 0.0):
        raise ValueError(f"{name} = {x!r} is not allowed: it must be finite and >= 0")


def check_in_range(name: str, value: object, low: float, high: float, *, unit: str = "") -> None:
    """Raise ``ValueError`` unless ``low <= value <= high`` (and finite).

    >>> check_in_range("theta3", 4.0, -3.14159, 3.14159, unit="rad")
    Traceback (most recent call last):
    ...
    ValueError: theta3 = 4.0 rad is out of range: it must lie in [-3.14159, 3.14159] rad
    """
    x = _as_real(name, value)
    u = f" {unit}" if unit else ""
    if not (math.isfinite(x) and low <= x <= high):
        raise ValueError(f"{name} = {x!r}{u} is out of range: it must lie in [{low:.6g}, {high:.6g}]{u}")


def check_int_in_range(name: str, value: object, low: int, high: int) -> None:
    """Raise unless ``value`` is an integer with ``low <= value <= high``.

    >>> check_int_in_range("n_modes", 0, 1, 50)
    Traceback (most recent call last):
    ...
    ValueError: n_modes = 0 is out of range: it must be an integer in [1, 50]
    >>> import numpy as np
    >>> check_int_in_range("n_modes", np.int64(99), 1, 50)
    Traceback (most recent call last):
    ...
    ValueError: n_modes = 99 is out of range: it must be an integer in [1, 50]
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be an integer, got {value!r} ({type(value).__name__})")
    if not (low <= int(value) <= high):
        raise ValueError(f"{name} = {int(value)!r} is out of range: it must be an integer in [{low}, {high}]")


def check_bool(name: str, value: object) -> None:
    """Raise ``TypeError`` unless ``value`` is a bool.

    >>> check_bool("torsion", 1)
    Traceback (most recent call last):
    ...
    TypeError: torsion must be True or False, got 1 (int)
    """
    if not isinstance(value, bool):
        raise TypeError(f"{name} must be True or False, got {value!r} ({type(value).__name__})")
