"""The exudyn FE witness of the vertical subsystem: its in-plane modes against modal.vertical."""

import dataclasses
import json
import math

import numpy as np
import pytest

pytest.importorskip("exudyn")

from modal import ArmParameters, Clamped, SpringHinge  # noqa: E402
from fe_reference.vertical import compare_vertical_case, vertical_cases  # noqa: E402

P = dataclasses.replace(ArmParameters.preset("paper"), J3=0.005)
CASES = dict(vertical_cases())


@pytest.mark.parametrize("label", ["c/c th3=90", "c/s th3=-120", "s/s th3=150 K2=2000 K3=5"])
def test_fe_in_plane_modes_converge_onto_the_analytic_ones(label):
    r = compare_vertical_case(P, n_modes=5, meshes=(16, 32, 64), label=label, **CASES[label])
    # the two-node beam element is second order; a mode whose discretization error is already
    # within a few 1e-6 (a spring-dominated f1) shows the shear penalty's round-off instead
    assert np.all(np.abs(r.errors[64]) < np.abs(r.errors[32]))
    clear = np.abs(r.errors[32]) > 3e-5
    np.testing.assert_allclose(r.order[clear], 2.0, atol=0.05)
    # the in-plane bound: Richardson (32, 64) within 2e-5 of the exact frequencies for the first five modes
    assert np.all(np.abs(r.richardson_error) < 2e-5), r.richardson_error
    # MAC in the FE mass metric: the same shapes, and no other
    assert np.diag(r.mac).min() > 0.99999
    assert (r.mac - np.diag(np.diag(r.mac))).max() < 1e-5
    # the analytic modes, sampled at the nodes, orthogonal in the FE mass matrix to its
    # discretization error (the FE mass of a 64-element mesh: ~1e-4)
    assert np.abs(r.orthogonality - np.eye(5)).max() < 2e-4


def test_fe_in_plane_modes_do_not_depend_on_theta2():
    """Without gravity theta2 does not enter the in-plane modes (checked on the 3-D model)."""
    from fe_reference.vertical import solve_fe_vertical_modes

    kw = dict(theta3=math.radians(40), shoulder=SpringHinge(K=100.0), elbow=Clamped(), n_modes=4, elements_per_link=8)
    a = solve_fe_vertical_modes(P, theta2=math.radians(35), **kw).frequencies_hz
    b = solve_fe_vertical_modes(P, theta2=math.radians(170), **kw).frequencies_hz
    # to the linearization's round-off (the shear penalty GA / h; docs/model.md quotes 1e-6)
    np.testing.assert_allclose(a, b, rtol=1e-6)


@pytest.mark.slow
@pytest.mark.parametrize("load, shoulder, elbow, theta3_deg", [
    ("tau2", SpringHinge(K=100.0), Clamped(), 60.0),
    ("tau3", Clamped(), SpringHinge(K=100.0), 30.0),
    ("tip_force_normal", Clamped(), Clamped(), 90.0),
])
def test_fe_pulse_response_matches_the_modal_model(load, shoulder, elbow, theta3_deg):
    """A 20 ms half-sine (1 N m or 1 N) on the undamped arm, 0.6 s: FE against VerticalModalModel (20 modes,
    static correction). The FE's own error is the phase drift of the modes its mesh and time step
    get slightly wrong (the elbow torque excites the 51 Hz mode strongly; at 32 elements and 0.5 ms
    it drifts by 1.2% of the peak in 0.6 s), hence 48 elements and 0.2 ms here."""
    from fe_reference.vertical import simulate_fe_vertical_pulse, simulate_modal_vertical_pulse

    th = math.radians(theta3_deg)
    t, fe = simulate_fe_vertical_pulse(P, theta3=th, shoulder=shoulder, elbow=elbow, load=load, t_end=0.6,
                                       step=2e-4, elements_per_link=48)
    modal = simulate_modal_vertical_pulse(P, t, theta3=th, shoulder=shoulder, elbow=elbow, load=load)
    peak = np.abs(modal).max()
    assert peak > 1e-4
    assert np.abs(fe - modal).max() < 0.01 * peak          # the in-plane time bound: within 1% of the peak


def _fe_check_args(*argv):
    import argparse

    from fe_reference import cli

    p = argparse.ArgumentParser()
    cli.add_arguments(p)
    return p.parse_args(list(argv))


def test_fe_check_plane_vertical_table_json_and_verdict(tmp_path, capsys):
    from fe_reference import cli

    # --no-time: the in-plane pulses it would add are tests/test_fe_vertical_pulses_cli.py's
    rc = cli.run(_fe_check_args("--plane", "vertical", "--presets", "paper", "--no-time", "--out", str(tmp_path)))
    out = capsys.readouterr().out
    record = json.loads((tmp_path / "fe_check" / "fe_check.json").read_text())
    labels = ["paper " + label for label, _ in vertical_cases()]
    assert [c["label"] for c in record["vertical_cases"]] == labels
    assert record["plane"] == "vertical" and record["cases"] == [] and record["time_responses"] == []
    for label in labels:
        assert label in out
    assert "horizontal modes" not in out
    c90 = next(c for c in record["vertical_cases"] if c["label"] == "paper c/c th3=90")
    # the analytic column is docs/model.md's reference table (theta3 = 90 deg, clamped/clamped)
    np.testing.assert_allclose(c90["f_analytic_hz"][:4], [1.99866, 3.86732, 34.05611, 60.16915], atol=0.5e-5)
    for c in record["vertical_cases"]:
        assert c["meshes"] == [16, 32, 64] and len(c["f_fe_hz"]) == 3
        # the in-plane bound: Richardson (32, 64) within 2e-5 of the exact frequencies, first five modes
        assert np.abs(c["richardson_errors"]).max() < 2e-5
        assert all(c["checks"].values())
        # FE frequencies converge from above (a stiffer discretization) onto the exact ones
        assert np.all(np.array(c["f_fe_hz"][0]) > np.array(c["f_fe_hz"][2]))
        assert np.all(np.array(c["f_fe_hz"][2]) > np.array(c["f_analytic_hz"]))
    assert rc == 0 and record["failures"] == [] and "FAILED" not in out
    assert "paper s/s th3=150 K2=2000 K3=5" in (tmp_path / "fe_check" / "fe_check.txt").read_text()


def test_fe_check_vertical_reports_a_missed_bound(tmp_path, capsys, monkeypatch):
    """The verdict can fail: with a Richardson bound no mesh can meet, every case is named."""
    from fe_reference import cli, vertical

    monkeypatch.setitem(vertical.VERTICAL_BOUNDS, "richardson", 1e-12)
    rc = cli.run(_fe_check_args("--plane", "vertical", "--presets", "paper", "--no-time", "--out", str(tmp_path)))
    out = capsys.readouterr().out
    record = json.loads((tmp_path / "fe_check" / "fe_check.json").read_text())
    assert rc == 1
    assert record["failures"] == [["vertical paper " + label, "richardson"] for label, _ in vertical_cases()]
    assert "FAILED: richardson in 6" in out


def test_fe_check_plane_horizontal_has_no_vertical_cases(tmp_path, capsys):
    from fe_reference import cli

    cli.run(_fe_check_args("--plane", "horizontal", "--quick", "--no-time", "--elements", "8", "--out",
                           str(tmp_path)))
    record = json.loads((tmp_path / "fe_check" / "fe_check.json").read_text())
    assert record["vertical_cases"] == [] and record["cases"]
    assert "vertical (in-plane)" not in capsys.readouterr().out


def test_fe_check_bad_plane_names_the_option(tmp_path):
    from fe_reference import cli

    args = _fe_check_args("--out", str(tmp_path))
    args.plane = "sideways"
    with pytest.raises(ValueError, match="--plane = 'sideways' is not allowed: it must be one of horizontal, "
                                         "vertical, both"):
        cli.run(args)
