"""Error messages print plain numbers and exact bounds; ModeSet's repr; the package version."""

import dataclasses
import math
import re
import tomllib
from pathlib import Path

import numpy as np
import pytest

import flexarm
import modal
from modal import ArmParameters, Clamped, PinnedSpring, solve_modes

P = ArmParameters.preset()


@pytest.mark.parametrize("call, shown", [
    (lambda: solve_modes(P, theta2=np.float64(7.72), theta3=0.0, joint=Clamped()), "theta2 = 7.72 rad"),
    (lambda: solve_modes(P, theta2=np.float64(1e-5), theta3=0.0, joint=PinnedSpring(1.0)), "theta2 = 1e-05 rad"),
    (lambda: solve_modes(P, theta2=1.0, theta3=np.float64(4.5), joint=Clamped()), "theta3 = 4.5 rad"),
    (lambda: solve_modes(P, theta2=1.0, theta3=0.0, joint=Clamped(), n_modes=np.int64(0)), "n_modes = 0 "),
    (lambda: dataclasses.replace(P, Jc_sin2=np.float64(-1.0)), "Jc_sin2 = -1.0 "),
    (lambda: dataclasses.replace(P, EI2=np.float64(-7.72)), "EI2 = -7.72 "),
    (lambda: PinnedSpring(K1=np.float64(-7.72)), "K1 = -7.72 "),
    (lambda: solve_modes(P, theta2=1.0, theta3=0.0, joint=Clamped(), n_modes=1).phi(np.float64(7.72)), "x2 = 7.72 m"),
    (lambda: solve_modes(P, theta2=1.0, theta3=0.0, joint=Clamped(), n_modes=1).bending_strain(np.int64(4), 0.1, 0.1),
     "link = 4 "),
])
def test_messages_print_plain_numbers(call, shown):
    with pytest.raises(ValueError) as info:
        call()
    text = str(info.value)
    assert "np." not in text and "array(" not in text
    assert shown in text


def _pinned_refusal(theta2: float) -> str:
    with pytest.raises(ValueError) as info:
        solve_modes(P, theta2=theta2, theta3=0.0, joint=PinnedSpring(100.0))
    return str(info.value)


def test_sin_theta2_message_is_not_a_rounding_artefact():
    # sin(0.001) = 0.001 - 1e-9/6 < 1e-3: refused, and the message must show a value below the bound
    text = _pinned_refusal(0.001)
    shown = float(re.search(r"sin\(theta2\) = (\S+) must be >= (\S+)", text).group(1))
    assert shown < 1e-3
    assert shown == pytest.approx(0.001 - 0.001**3 / 6, rel=1e-11)


def test_sin_theta2_message_states_a_range_that_is_accepted():
    text = _pinned_refusal(0.0)
    lo, hi = (float(v) for v in re.search(r"theta2 in \[(\S+), (\S+)\] rad", text).groups())
    assert lo == pytest.approx(1e-3 + 1e-9 / 6, rel=1e-11)          # asin(x) = x + x^3/6 + ...
    assert hi == pytest.approx(math.pi - lo, rel=1e-11)
    for theta2 in (lo, hi):                                          # the stated ends are admitted
        assert solve_modes(P, theta2=theta2, theta3=0.0, joint=PinnedSpring(100.0), n_modes=1).n_modes == 1


def test_modeset_repr_names_configuration_and_frequencies():
    m = solve_modes(P, theta2=math.pi / 2, theta3=math.radians(30), joint=PinnedSpring(K1=100.0), n_modes=3)
    text = repr(m)
    assert text.startswith("ModeSet(") and "PinnedSpring(K1=100.0, root_twist=False)" in text
    assert "theta2=1.5708" in text and "theta3=0.523599" in text and "n_modes=3" in text
    shown = [float(v) for v in re.search(r"frequencies_hz=\[(.*)\]", text).group(1).split(",")]
    assert np.allclose(shown, m.frequencies_hz, rtol=1e-5)


def test_version_is_the_projects():
    meta = tomllib.loads((Path(__file__).resolve().parents[1] / "pyproject.toml").read_text())
    assert modal.__version__ == flexarm.__version__ == meta["project"]["version"]
