"""``flexarm fe-check``: the table, the JSON record, the PNGs and the exit status."""

import argparse
import json

import pytest

from fe_reference import cli
from fe_reference.compare import standard_cases


def _args(*argv):
    p = argparse.ArgumentParser()
    cli.add_arguments(p)
    return p.parse_args(list(argv))


def test_quick_run_writes_table_json_and_figures(tmp_path, capsys):
    # coarse figures / time responses to stay quick; the bounds are checked at 32 el elsewhere
    rc = cli.run(_args("--quick", "--out", str(tmp_path), "--elements", "8", "--step", "1e-3"))
    out = capsys.readouterr().out
    d = tmp_path / "fe_check"
    for name in ("fe_vs_analytic_frequencies.png", "fe_time_responses.png"):
        assert (d / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    record = json.loads((d / "fe_check.json").read_text())
    labels = [c.label for c in standard_cases(quick=True)]
    assert [c["label"] for c in record["cases"]] == labels
    for label in labels:
        assert label in out
    assert len(record["time_responses"]) == 2
    # the exit status is the verdict on every bound, and names what failed
    assert rc == (1 if record["failures"] else 0)
    for label, criterion in record["failures"]:
        assert criterion in ("freq32", "richardson", "mac_diag", "mac_off", "orth_off", "time")
    assert ("FAILED" in out) == bool(record["failures"])


@pytest.mark.parametrize("argv, name", [(["--theta2", "200"], "theta2"), (["--step", "0"], "step"),
                                        (["--theta3-step", "0.1"], "theta3-step")])
def test_bad_options_raise_value_error_naming_them(tmp_path, argv, name):
    with pytest.raises(ValueError, match=name):
        cli.run(_args("--quick", "--no-time", "--out", str(tmp_path), *argv))


def test_wired_into_flexarm(tmp_path):
    flexarm_cli = pytest.importorskip("flexarm.cli")
    with pytest.raises(SystemExit) as exc:
        flexarm_cli.main(["fe-check", "--help"])
    assert exc.value.code == 0
