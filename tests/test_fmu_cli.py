"""``flexarm build-fmu`` and the main job's FMU run."""

import argparse
import math

from fmpy.validation import validate_fmu

from fmu import cli
from fmu.driver import closed_form_static_tip
from modal import ArmParameters


def test_build_fmu_command_builds_a_valid_fmu(tmp_path, capsys):
    parser = argparse.ArgumentParser()
    cli.add_arguments(parser)
    args = parser.parse_args(["-o", str(tmp_path / "o")])
    assert cli.run(args) == 0
    fmu = tmp_path / "o" / "FlexArmHorizontal.fmu"
    assert fmu.is_file() and validate_fmu(str(fmu)) == []
    assert str(fmu) in capsys.readouterr().out
    assert parser.parse_args([]).out == "out"


def test_demo_simulates_the_default_arm_and_writes_a_png(tmp_path, capsys):
    assert cli.demo(tmp_path) == 0
    text = capsys.readouterr().out
    png = tmp_path / "fmu_response.png"
    assert png.is_file() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    p = ArmParameters.preset("paper")
    static = closed_form_static_tip(1.0, 100.0, p.L2, p.L3, math.pi / 2, math.pi / 6)
    assert f"{1e3 * static:.6f} mm" in text
    assert "Warning" not in text
    slew = tmp_path / "fmu_slew.png"  # the slew and its residual vibration
    assert slew.is_file() and slew.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    line = next(ln for ln in text.splitlines() if ln.strip().startswith("clamped"))
    peak = float(line.split("peak elastic tip deflection")[1].split("mm")[0])
    assert peak > 1.0  # a 0.05 rad slew of this soft arm bends the tip by centimetres, never 0
    move = tmp_path / "arm3d_move.png"  # the 3-D part: FlexArm3D, a coordinated 3-joint move under gravity
    assert move.is_file() and move.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "FlexArm3D.fmu (fmpy validation: 0 problem(s))" in text
    sag = float(text.split("gravity sag at the start: tip")[1].split("mm")[0])
    assert -200.0 < sag < -50.0  # this soft arm droops by about a tenth of its length under its own weight
