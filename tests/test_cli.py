"""The flexarm command line: modes, tables, calibrate, sweep, errors."""

import json

import pytest

from flexarm.cli import main


def test_modes_prints_frequencies_and_writes_png(tmp_path, capsys):
    rc = main(["modes", "--joint", "pinned", "--theta3", "30", "--theta2", "90", "--K1", "100", "--n", "4",
               "--out", str(tmp_path)])
    assert rc == 0
    text = capsys.readouterr().out
    assert "pinned-spring K1 = 100" in text and text.count("\n") >= 6
    pngs = list(tmp_path.glob("*.png"))
    assert len(pngs) == 1 and pngs[0].stat().st_size > 10_000


def test_modes_json(tmp_path, capsys):
    assert main(["modes", "--joint", "clamped", "--theta3", "0", "--n", "3", "--json", "--out", str(tmp_path)]) == 0
    data = json.loads(capsys.readouterr().out)
    assert len(data["frequencies_hz"]) == 3 and data["frequencies_hz"][0] == pytest.approx(1.7089, rel=0.03)


def test_tables_json_and_figures(tmp_path, capsys):
    assert main(["tables", "--json", "--out", str(tmp_path)]) == 0
    data = json.loads(capsys.readouterr().out)
    assert [t["key"] for t in data["tables"]] == ["table2", "table3", "table4_K1=50", "table4_K1=100", "table4_K1=300"]
    assert max(abs(e) for t in data["tables"] for row in t["error_pct"] for e in row) < 4.0
    assert sorted(p.name for p in tmp_path.glob("table*.png")) == [
        "table2.png", "table3.png", "table4_K1_100.png", "table4_K1_300.png", "table4_K1_50.png"]


def test_sweep(tmp_path, capsys):
    assert main(["sweep", "--joint", "clamped", "--start", "0", "--stop", "90", "--steps", "7", "--n", "3",
                 "--json", "--out", str(tmp_path)]) == 0
    data = json.loads(capsys.readouterr().out)
    assert len(data["frequencies_hz"]) == 7
    assert (tmp_path / "sweep_theta3_clamped.png").exists()


@pytest.mark.parametrize("argv, pattern", [
    (["modes", "--joint", "pinned", "--theta2", "0"], "sin\\(theta2\\)"),
    (["modes", "--n", "0"], "n_modes = 0"),
    (["modes", "--K1", "-5", "--joint", "pinned"], "K1 = -5.0"),
    (["modes", "--preset", "nope"], "preset = 'nope'"),
    (["modes", "--theta3", "200"], "--theta3 = 200 deg"),
])
def test_bad_input_exits_2_with_a_message(argv, pattern, capsys, tmp_path):
    import re

    assert main(argv + ["--out", str(tmp_path)]) == 2
    assert re.search(pattern, capsys.readouterr().err)
