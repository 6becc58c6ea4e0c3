"""The command line's vertical plane: ``modes --plane vertical`` and ``vertical-table``."""

import json

import pytest

from flexarm.cli import main

# docs/model.md's reference table, theta3 = 90 deg: clamped/clamped and spring/spring K = 100
REF_90 = ([1.99866, 3.86732, 34.05611, 60.16915], [1.41007, 2.97966, 10.89225, 34.45466])


def test_vertical_table_reproduces_the_reference_table(capsys):
    assert main(["vertical-table", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    row = next(r for r in doc["rows"] if r["theta3"] == 90.0)
    assert row["clamped_clamped"] == pytest.approx(REF_90[0], abs=0.5e-5)
    assert row["spring_spring"] == pytest.approx(REF_90[1], abs=0.5e-5)
    assert main(["vertical-table"]) == 0
    text = capsys.readouterr().out
    assert "1.99866   3.86732  34.05611  60.16915 |   1.41007   2.97966  10.89225  34.45466" in text


def test_modes_plane_vertical_json_and_png(tmp_path, capsys):
    rc = main(["modes", "--plane", "vertical", "--theta3", "90", "--n", "4", "--json", "--shapes", "5",
               "--out", str(tmp_path)])
    assert rc == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["configuration"]["plane"] == "vertical" and doc["configuration"]["shoulder"]["model"] == "clamped"
    assert doc["frequencies_hz"] == pytest.approx(REF_90[0], abs=0.5e-5)
    assert len(doc["shapes"]["u3"]) == 4 and len(doc["shapes"]["w2"][0]) == 5
    assert (tmp_path / "modes_vertical_clamped_clamped_t3_90.png").stat().st_size > 10000
    rc = main(["modes", "--plane", "vertical", "--shoulder", "spring", "--K2", "50", "--elbow", "spring",
               "--theta3", "-30", "--n", "3", "--out", str(tmp_path)])
    assert rc == 0
    out = capsys.readouterr().out
    assert "shoulder spring K2 = 50 N m/rad, elbow spring K3 = 100 N m/rad, theta3 = -30 deg" in out
    assert (tmp_path / "modes_vertical_spring50_spring100_t3_-30.png").exists()


@pytest.mark.parametrize("argv, message", [
    (["modes", "--plane", "vertical", "--K1", "5"], "--K1: the joint-1 and torsion options apply to the horizontal"),
    (["modes", "--plane", "vertical", "--no-torsion"], "--no-torsion"),
    (["modes", "--plane", "vertical", "--K2", "5"], "--K2 applies to a spring shoulder only"),
    (["modes", "--K3", "5"], "--K3: the joint-2/3 options apply to --plane vertical only"),
    (["modes", "--elbow", "spring"], "--elbow"),
    (["modes", "--plane", "vertical", "--theta3", "200"], "--theta3 = 200 deg"),
    (["modes", "--plane", "vertical", "--shoulder", "spring", "--K2", "-1"], "K = -1.0"),
])
def test_vertical_bad_input_exits_2(argv, message, capsys, tmp_path):
    assert main(argv + ["--out", str(tmp_path)]) == 2
    assert message in capsys.readouterr().err


def test_sweep_plane_vertical_table_json_and_png(tmp_path, capsys):
    rc = main(["sweep", "--plane", "vertical", "--start", "-90", "--stop", "90", "--steps", "3", "--n", "4", "--json",
               "--out", str(tmp_path)])
    assert rc == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["plane"] == "vertical" and doc["theta3_deg"] == [-90.0, 0.0, 90.0]
    assert doc["shoulder"] == {"model": "clamped", "K": None} and doc["failed"] == []
    f = doc["frequencies_hz"]
    # the reference table at 90 deg, and the +-theta3 symmetry of the in-plane spectrum
    assert f[2] == pytest.approx(REF_90[0], abs=0.5e-5)
    assert f[0] == pytest.approx(f[2], rel=1e-9)
    # collinear links differ from the bent arm (the sweep is not one configuration repeated)
    assert abs(f[1][0] - f[2][0]) > 0.1
    assert (tmp_path / "sweep_vertical_theta3_clamped_clamped.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # the table form, with joint options: a softer shoulder spring lowers f1 at every angle
    rc = main(["sweep", "--plane", "vertical", "--shoulder", "spring", "--K2", "20", "--start", "0", "--stop", "60",
               "--steps", "3", "--n", "2", "--out", str(tmp_path)])
    assert rc == 0
    captured = capsys.readouterr()
    rows = [line.split() for line in captured.out.splitlines()[1:]]
    assert [float(r[0]) for r in rows] == [0.0, 30.0, 60.0]
    assert all(float(r[1]) < 1.5 for r in rows)
    assert "sweep_vertical_theta3_spring20_clamped.png" in captured.err
    stiff = main(["sweep", "--plane", "vertical", "--shoulder", "spring", "--K2", "2000", "--start", "0", "--stop",
                  "60", "--steps", "3", "--n", "2", "--json", "--out", str(tmp_path)])
    assert stiff == 0
    f_stiff = json.loads(capsys.readouterr().out)["frequencies_hz"]
    assert all(float(r[1]) < fs[0] for r, fs in zip(rows, f_stiff))


@pytest.mark.parametrize("argv, message", [
    (["sweep", "--plane", "vertical", "--angle", "theta2"], "--angle = theta2: the vertical (in-plane) modes do not"),
    (["sweep", "--plane", "vertical", "--stop", "200"], "--stop = 200 deg is out of range"),
    (["sweep", "--plane", "vertical", "--K1", "5"], "--K1: the joint-1 and torsion options apply to the horizontal"),
    (["sweep", "--plane", "vertical", "--elbow", "spring", "--K3", "-1"], "K = -1.0"),
    (["sweep", "--K2", "5"], "--K2: the joint-2/3 options apply to --plane vertical only"),
    (["sweep", "--plane", "vertical", "--K3", "5"], "--K3 applies to a spring elbow only"),
])
def test_sweep_vertical_bad_input_exits_2(argv, message, capsys, tmp_path):
    assert main(argv + ["--out", str(tmp_path)]) == 2
    assert message in capsys.readouterr().err
