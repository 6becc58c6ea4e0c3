"""``flexarm fe-check --plane vertical``: the in-plane pulses (tau2, tau3, a tip force along n3) in the report, the
JSON record and the verdict (the in-plane time bound: within 1 % of the peak)."""

import argparse
import json

import pytest

from fe_reference import cli
from fe_reference.vertical import vertical_cases


def _args(*argv):
    p = argparse.ArgumentParser()
    cli.add_arguments(p)
    return p.parse_args(list(argv))


def _one_mode_case(monkeypatch):
    # the mode comparison is tested elsewhere: one case keeps these tests on the pulses
    monkeypatch.setattr(cli, "vertical_cases", lambda: vertical_cases()[:1])


@pytest.mark.slow
def test_vertical_fe_check_runs_the_inplane_pulses_within_one_percent(tmp_path, capsys, monkeypatch):
    _one_mode_case(monkeypatch)
    rc = cli.run(_args("--plane", "vertical", "--presets", "paper", "--out", str(tmp_path)))
    out = capsys.readouterr().out
    record = json.loads((tmp_path / "fe_check" / "fe_check.json").read_text())
    pulses = record["vertical_time_responses"]
    assert [p["load"] for p in pulses] == ["tau2", "tau3", "tip_force_normal"]
    for p in pulses:
        assert p["elements_per_link"] == 48 and p["step_s"] == 2e-4 and p["t_end_s"] == 0.6
        assert p["peak_m"] > 1e-4
        assert p["error"] < 0.01  # the in-plane time bound (measured 0.10-0.41 %)
        assert p["label"] in out
    assert record["time_responses"] == []  # no horizontal pulses with --plane vertical
    assert rc == 0 and record["failures"] == [] and "FAILED" not in out


def test_a_missed_pulse_bound_fails_the_verdict_and_is_named(tmp_path, capsys, monkeypatch):
    """A coarse mesh and step (8 elements, 2 ms over 0.1 s) cannot meet 1 %: every pulse is named, exit 1."""
    _one_mode_case(monkeypatch)
    original = cli.compare_vertical_pulse
    monkeypatch.setattr(cli, "compare_vertical_pulse",
                        lambda params, **kw: original(params, **dict(kw, elements_per_link=4, step=2e-3, t_end=0.1)))
    rc = cli.run(_args("--plane", "vertical", "--presets", "paper", "--out", str(tmp_path)))
    out = capsys.readouterr().out
    record = json.loads((tmp_path / "fe_check" / "fe_check.json").read_text())
    assert rc == 1
    assert record["failures"] == [["vertical pulse paper " + label, "time"] for label, _ in cli.vertical_pulses()]
    assert all(p["error"] > 0.01 for p in record["vertical_time_responses"])
    assert "FAILED: time in 3" in out


def test_quick_and_no_time_skip_the_inplane_pulses(tmp_path, capsys, monkeypatch):
    _one_mode_case(monkeypatch)
    for flag in ("--quick", "--no-time"):
        cli.run(_args("--plane", "vertical", "--presets", "paper", flag, "--out", str(tmp_path)))
        record = json.loads((tmp_path / "fe_check" / "fe_check.json").read_text())
        assert record["vertical_time_responses"] == []
    assert "In-plane pulse responses" not in capsys.readouterr().out
