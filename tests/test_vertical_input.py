"""Vertical subsystem: the new ArmParameters fields, their defaults and validation; bad input."""

import dataclasses
import math

import pytest

from modal import ArmParameters, Clamped, PinnedSpring, SpringHinge, solve_vertical_modes
from modal.parameters import HORIZONTAL_FIELDS, VERTICAL_FIELDS
from modal.vertical import VerticalModalModel, vertical_static_deflection

P = ArmParameters.preset("paper")


def test_fields_are_the_horizontal_ones_then_the_vertical_ones():
    assert tuple(f.name for f in dataclasses.fields(ArmParameters)) == HORIZONTAL_FIELDS + VERTICAL_FIELDS
    assert ArmParameters.field_names() == HORIZONTAL_FIELDS and len(HORIZONTAL_FIELDS) == 15
    assert ArmParameters.field_names(vertical=True) == HORIZONTAL_FIELDS + VERTICAL_FIELDS
    assert set(P.as_dict()) == set(HORIZONTAL_FIELDS)


def test_documented_defaults_and_a_constructor_with_the_fifteen_fields_only():
    p = ArmParameters(**P.as_dict())            # how the FMUs build it
    assert p == P
    assert (p.EI2v, p.EI3v, p.EA2, p.EA3, p.Icv, p.Itipv, p.J2, p.J3) == (None, None, 1.121e7, 4.076e6, 0.00365,
                                                                         2.93e-5, 0.0531, 0.0)
    # EA = 200 GPa * rho / 7850 kg/m^3, rounded to four digits as documented
    assert p.EA2 == pytest.approx(200e9 * p.rho2 / 7850, rel=2e-4)
    assert p.EA3 == pytest.approx(200e9 * p.rho3 / 7850, rel=2e-4)
    assert p.in_plane_rigidities() == (p.EI2, p.EI3)
    q = dataclasses.replace(p, EI2=30.0)
    assert q.in_plane_rigidities() == (30.0, p.EI3)     # None follows EI2 (round section)
    assert dataclasses.replace(p, EI3v=5.0).in_plane_rigidities() == (p.EI2, 5.0)
    assert ArmParameters(**p.as_dict(vertical=True)) == p


@pytest.mark.parametrize("name", ["EI2v", "EI3v", "EA2", "EA3"])
@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf])
def test_positive_vertical_fields_reject_bad_values(name, bad):
    with pytest.raises(ValueError, match=name):
        dataclasses.replace(P, **{name: bad})


@pytest.mark.parametrize("name", ["Icv", "Itipv", "J2", "J3"])
@pytest.mark.parametrize("bad", [-1e-9, math.nan, -math.inf])
def test_nonnegative_vertical_fields_reject_bad_values(name, bad):
    with pytest.raises(ValueError, match=name):
        dataclasses.replace(P, **{name: bad})


def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match=r"theta3 = 4.0 rad is out of range"):
        solve_vertical_modes(P, theta3=4.0, shoulder=Clamped(), elbow=Clamped())
    with pytest.raises(TypeError, match="shoulder must be Clamped"):
        solve_vertical_modes(P, theta3=0.0, shoulder=PinnedSpring(K1=1.0), elbow=Clamped())
    with pytest.raises(TypeError, match="elbow must be Clamped"):
        solve_vertical_modes(P, theta3=0.0, shoulder=Clamped(), elbow=None)
    with pytest.raises(ValueError, match=r"n_modes = 0 is out of range"):
        solve_vertical_modes(P, theta3=0.0, shoulder=Clamped(), elbow=Clamped(), n_modes=0)
    with pytest.raises(ValueError, match=r"n_modes = 1 is out of range: both hinges are free"):
        solve_vertical_modes(P, theta3=0.0, shoulder=SpringHinge(K=0.0), elbow=SpringHinge(K=0.0), n_modes=1)
    with pytest.raises(ValueError, match=r"K = -1.0 is not allowed"):
        SpringHinge(K=-1.0)
    with pytest.raises(ValueError, match=r"K = 2000000000000.0 N m/rad is out of range"):
        SpringHinge(K=2e12)
    with pytest.raises(ValueError, match="free hinge has no static equilibrium"):
        vertical_static_deflection(P, theta3=0.0, shoulder=SpringHinge(K=0.0), elbow=Clamped(), tau2=1.0)
    with pytest.raises(ValueError, match="tau2 = nan"):
        vertical_static_deflection(P, theta3=0.0, shoulder=SpringHinge(K=1.0), elbow=Clamped(), tau2=math.nan)
    m = solve_vertical_modes(P, theta3=0.0, shoulder=Clamped(), elbow=Clamped())
    with pytest.raises(ValueError, match="damping_ratio = -0.1"):
        VerticalModalModel(m, damping_ratio=-0.1)
    with pytest.raises(ValueError, match=r"u has shape \(2,\)"):
        VerticalModalModel(m).static_outputs([1.0, 0.0])
    with pytest.raises(ValueError, match="x2 = 0.6 m is out of range"):
        m.w2([0.6])
    with pytest.raises(ValueError, match="link = 4 is not allowed"):
        m.strain(4, 0.1, 0.001)
