"""ArmParameters, joints and presets: validation of every field, preset provenance."""

import dataclasses
import math

import pytest

from modal import ArmParameters, Clamped, PinnedSpring
from modal.parameters import load_paper_tables, table1_parameters

FIELDS = ArmParameters.field_names()
POSITIVE = {"L2", "L3", "rho2", "rho3", "EI2", "EI3", "GJ2"}


def test_fields_are_the_documented_ones():
    assert FIELDS == ("L2", "L3", "rho2", "rho3", "Mc", "Mtip", "Ic", "Itip", "J1", "EI2", "EI3", "GJ2", "b2",
                      "Jc0", "Jc_sin2")


def test_paper_preset_is_table1_read_as_mass_per_length():
    t1 = load_paper_tables()["table1"]
    p = ArmParameters.preset("paper")
    assert p.rho2 == t1["m2"]["value"] and p.rho3 == t1["m3"]["value"]
    for ours, theirs in (("L2", "L2"), ("L3", "L3"), ("Mc", "Mc"), ("Mtip", "Mtip"), ("Ic", "Ic"), ("Itip", "Itip"),
                         ("EI2", "EI2"), ("EI3", "EI3"), ("GJ2", "GJ2")):
        assert getattr(p, ours) == t1[theirs]["value"]
    # b2 of a solid steel section with this GJ2 (rho 7850, G 80 GPa), docs/model.md: ~1.7e-6 kg m
    assert p.b2 == pytest.approx(7850 * 17.23 / 80e9, rel=1e-12)
    assert ArmParameters.preset("table1").J1 == t1["J1"]["value"]
    assert dataclasses.replace(ArmParameters.preset("table1"), J1=p.J1) == p


def test_packaged_tables_hold_the_printed_values():
    """Spot checks against the paper's printed tables, misprints included (read off the paper)."""
    t = load_paper_tables()
    assert t["table1"]["J1"]["value"] == 0.00932 and t["table1"]["Itip"]["value"] == 2.93e-5
    assert t["table1"]["GJ2"]["value"] == 17.23 and t["table1"]["m3"]["value"] == 0.16
    assert t["table2"]["theta3_deg"] == list(range(0, 91, 10))
    assert t["table2"]["rows"][5] == [1.8299, 3.9878, 20.1884]      # the out-of-line f1 at 50 deg
    assert t["table3"]["rows"][-1] == [2.3952, 3.9782, 34.0191]
    k50 = t["table4"]["K1"]["50"]
    assert k50[6][0] == 1.10101 and k50[8][1] == 2.679                # printed so
    assert t["table4"]["K1"]["300"][0] == [1.4997, 4.6402, 14.4143]
    assert {(e["table"], e["theta3_deg"]) for e in t["suspect_entries"]} >= {("table2", 50)}


def test_jc_law():
    p = ArmParameters.preset()
    assert p.Jc(math.pi / 2) == pytest.approx(p.Jc0 + p.Jc_sin2)
    assert p.Jc(-0.3) == pytest.approx(p.Jc(0.3))


@pytest.mark.parametrize("name", FIELDS)
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, -1.0])
def test_every_field_rejects_bad_values(name, bad):
    p = ArmParameters.preset()
    if name == "Jc_sin2" and bad == -1.0:
        bad = -(p.Jc0 + 1e-6)  # Jc_sin2 may be negative only while Jc0 + Jc_sin2 >= 0
    with pytest.raises(ValueError, match=name):
        dataclasses.replace(p, **{name: bad})


@pytest.mark.parametrize("name", sorted(POSITIVE))
def test_positive_fields_reject_zero(name):
    with pytest.raises(ValueError, match=rf"{name} = 0.0 .*> 0"):
        dataclasses.replace(ArmParameters.preset(), **{name: 0.0})


@pytest.mark.parametrize("name", sorted(set(FIELDS) - POSITIVE - {"Jc_sin2"}))
def test_inertias_accept_zero(name):
    assert getattr(dataclasses.replace(ArmParameters.preset(), **{name: 0.0}), name) == 0.0


@pytest.mark.parametrize("bad", ["1.0", None, True, 1j])
def test_fields_reject_non_numbers(bad):
    with pytest.raises(TypeError, match="EI2"):
        dataclasses.replace(ArmParameters.preset(), EI2=bad)


def test_unknown_preset():
    with pytest.raises(ValueError, match="preset = 'nope'.*paper"):
        ArmParameters.preset("nope")


def test_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        ArmParameters.preset().EI2 = 1.0


@pytest.mark.parametrize("bad", [-1.0, math.nan, math.inf])
def test_k1_validation(bad):
    with pytest.raises(ValueError, match="K1"):
        PinnedSpring(K1=bad)


def test_root_twist_must_be_bool():
    with pytest.raises(TypeError, match="root_twist"):
        PinnedSpring(K1=1.0, root_twist=1)


def test_joint_names():
    assert Clamped().name == "clamped" and PinnedSpring(K1=0.0).name == "pinned"


def test_table1_parameters_defaults():
    p = table1_parameters()
    assert p.Jc0 == 0.0 and p.J1 == 0.00932
