"""``flexarm modes`` and ``flexarm sweep`` with ``--gravity G``: both planes, about the exact static sag.

The references are the modal solvers called with the same arguments (the CLI only passes them on),
docs/model.md 12.5's FE shift of the horizontal f1, the vertical spec's exudyn shifts, and a lever-arm
statics check of a servo shoulder's static turn.
"""

import json
import math

import numpy as np
import pytest

from flexarm.cli import main
from modal import ArmParameters, Clamped, SpringHinge, solve_modes, solve_vertical_modes

G = 9.81
PNG = b"\x89PNG\r\n\x1a\n"


def _json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


@pytest.fixture(scope="module")
def params():
    return ArmParameters.preset("paper")


# ------------------------------------------------------------------ the horizontal plane
def test_horizontal_modes_equal_the_solver_and_the_fe_shift(tmp_path, capsys, params):
    doc = _json(capsys, ["modes", "--joint", "clamped", "--theta2", "90", "--theta3", "0", "--n", "4", "--gravity",
                         "9.81", "--json", "--shapes", "5", "--out", str(tmp_path)])
    kw = dict(theta2=math.pi / 2, theta3=0.0, joint=Clamped(), n_modes=4)
    ref = solve_modes(params, **kw, gravity=G, sag=True, shoulder=Clamped(), elbow=Clamped())
    off = solve_modes(params, **kw)
    assert doc["frequencies_hz"] == pytest.approx(ref.frequencies_hz.tolist(), rel=1e-12, abs=0)
    assert doc["frequencies_hz_no_gravity"] == pytest.approx(off.frequencies_hz.tolist(), rel=1e-12, abs=0)
    # docs/model.md 12.5: the FE's shift of f1 at theta2 = 90, theta3 = 0, clamped, g = 9.81: +0.76 %
    assert doc["shift_pct"][0] == pytest.approx(0.76, abs=0.01)
    assert doc["configuration"]["gravity"] == G and doc["units"]["gravity"] == "m/s^2"
    assert doc["units"]["tip_drop"] == "m" and doc["units"]["shift_pct"] == "%"
    # rigid joints: the static angles are the commanded ones; the level arm's tip drops
    assert doc["sag"]["theta2_static"] == 90.0 and doc["sag"]["theta3_static"] == 0.0
    assert 0.0 < doc["sag"]["tip_drop"] < 0.5
    # shapes as without gravity: y2, y3, T2 of the mode set at N points
    x2 = np.linspace(0.0, params.L2, 5)
    assert np.allclose(doc["shapes"]["y2"], ref.phi(x2), rtol=0, atol=1e-12)
    assert np.allclose(doc["shapes"]["T2"], ref.eta(x2), rtol=0, atol=1e-12)
    png = tmp_path / "modes_clamped_t2_90_t3_0_g_9.81.png"
    assert png.read_bytes()[:8] == PNG and png.stat().st_size > 10000
    # the text form prints the same f1, its gravity-off value and the shift
    assert main(["modes", "--joint", "clamped", "--theta2", "90", "--theta3", "0", "--n", "2", "--gravity", "9.81",
                 "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    row = next(line.split() for line in out.splitlines() if line.split()[:1] == ["1"])
    assert float(row[1]) == pytest.approx(ref.frequencies_hz[0], abs=1e-6)
    assert float(row[2]) == pytest.approx(off.frequencies_hz[0], abs=1e-6)
    assert float(row[3]) == pytest.approx(0.76, abs=0.01)
    assert "tip drop" in out and "g = 9.81 m/s^2" in out


def test_horizontal_servo_shoulder_turns_by_the_weights_moment(tmp_path, capsys, params):
    doc = _json(capsys, ["modes", "--joint", "pinned", "--K1", "100", "--root-twist", "--theta2", "90", "--theta3",
                         "0", "--n", "3", "--gravity", "9.81", "--shoulder", "spring", "--K2", "1000", "--json",
                         "--out", str(tmp_path)])
    from modal import PinnedSpring

    ref = solve_modes(params, theta2=math.pi / 2, theta3=0.0, joint=PinnedSpring(K1=100.0, root_twist=True),
                      n_modes=3, gravity=G, sag=True, shoulder=SpringHinge(K=1000.0), elbow=Clamped())
    assert doc["frequencies_hz"] == pytest.approx(ref.frequencies_hz.tolist(), rel=1e-12, abs=0)
    assert doc["configuration"]["shoulder"] == {"model": "spring", "K": 1000.0}
    # statics of the level, nearly straight arm: M0 = g (rho2 L2^2/2 + Mc L2 + rho3 L3 (L2 + L3/2) + Mtip (L2 + L3));
    # the shoulder turns down (theta2 grows) by M0 / K2; the sag shortens the lever arms by ~1 % (cos 8 deg)
    p = params
    M0 = G * (p.rho2 * p.L2**2 / 2 + p.Mc * p.L2 + p.rho3 * p.L3 * (p.L2 + p.L3 / 2) + p.Mtip * (p.L2 + p.L3))
    turn = doc["sag"]["theta2_static"] - 90.0
    assert turn == pytest.approx(math.degrees(M0 / 1000.0), rel=0.03)
    assert doc["sag"]["theta3_static"] == 0.0


def test_horizontal_sweep_with_the_gravity_off_curve(tmp_path, capsys, params):
    doc = _json(capsys, ["sweep", "--joint", "clamped", "--theta2", "90", "--start", "0", "--stop", "90", "--steps",
                         "3", "--n", "3", "--gravity", "9.81", "--json", "--out", str(tmp_path)])
    assert doc["theta3_deg"] == [0.0, 45.0, 90.0] and doc["failed"] == [] and doc["gravity"] == G
    for th3, f, f0 in zip(doc["theta3_deg"], doc["frequencies_hz"], doc["frequencies_hz_no_gravity"]):
        kw = dict(theta2=math.pi / 2, theta3=math.radians(th3), joint=Clamped(), n_modes=3)
        assert f == pytest.approx(solve_modes(params, **kw, gravity=G, sag=True).frequencies_hz.tolist(),
                                  rel=1e-12, abs=0)
        assert f0 == pytest.approx(solve_modes(params, **kw).frequencies_hz.tolist(), rel=1e-12, abs=0)
    assert doc["shift_pct"][0][0] == pytest.approx(0.76, abs=0.01)
    assert (tmp_path / "sweep_theta3_clamped_g_9.81.png").read_bytes()[:8] == PNG


# ------------------------------------------------------------------ the vertical plane
def test_vertical_modes_equal_the_solver_and_the_exudyn_shifts(tmp_path, capsys, params):
    doc = _json(capsys, ["modes", "--plane", "vertical", "--theta2", "0", "--theta3", "90", "--n", "5", "--gravity",
                         "9.81", "--json", "--shapes", "4", "--out", str(tmp_path)])
    kw = dict(theta3=math.pi / 2, shoulder=Clamped(), elbow=Clamped(), n_modes=5)
    ref = solve_vertical_modes(params, **kw, gravity=G, theta2=0.0, sag=True)
    off = solve_vertical_modes(params, **kw)
    assert doc["frequencies_hz"] == pytest.approx(ref.frequencies_hz.tolist(), rel=1e-12, abs=0)
    assert doc["frequencies_hz_no_gravity"] == pytest.approx(off.frequencies_hz.tolist(), rel=1e-12, abs=0)
    # the vertical spec's exudyn rows: theta2 = 0, theta3 = 90, clamped/clamped, g = 9.81
    assert doc["shift_pct"] == pytest.approx([-2.18, -2.22, -0.51, -0.06, -0.54], abs=0.01)
    assert doc["configuration"]["theta2"] == 0.0 and doc["configuration"]["plane"] == "vertical"
    # shapes: u, w, psi per link, 5 modes x 4 points, from the mode set's fields
    x3 = np.linspace(0.0, params.L3, 4)
    assert np.allclose(doc["shapes"]["w3"], ref.fields(3, x3)[:, 1], rtol=0, atol=1e-12)
    assert np.array(doc["shapes"]["psi2"]).shape == (5, 4)
    png = tmp_path / "modes_vertical_clamped_clamped_t2_0_t3_90_g_9.81.png"
    assert png.read_bytes()[:8] == PNG and png.stat().st_size > 10000


def test_vertical_sweep_over_theta2_skips_the_unstable_points(tmp_path, capsys, params):
    # a soft shoulder (K2 = 5 N m/rad) cannot hold the standing arm, but holds it hanging or level
    argv = ["sweep", "--plane", "vertical", "--angle", "theta2", "--theta3", "30", "--shoulder", "spring", "--K2", "5",
            "--start", "0", "--stop", "180", "--steps", "3", "--n", "2", "--gravity", "9.81", "--json",
            "--out", str(tmp_path)]
    assert main(argv) == 1
    captured = capsys.readouterr()
    doc = json.loads(captured.out)
    assert [f["theta2_deg"] for f in doc["failed"]] == [0.0]
    assert "statically unstable" in doc["failed"][0]["error"]
    assert doc["frequencies_hz"][0] == [None, None]
    kw = dict(theta3=math.radians(30), shoulder=SpringHinge(K=5.0), elbow=Clamped(), n_modes=2)
    for th2, f in zip(doc["theta2_deg"][1:], doc["frequencies_hz"][1:]):
        ref = solve_vertical_modes(params, **kw, gravity=G, theta2=math.radians(th2), sag=True)
        assert f == pytest.approx(ref.frequencies_hz.tolist(), rel=1e-12, abs=0)
    # without gravity theta2 does not enter: the dashed curve is flat
    f0 = np.array(doc["frequencies_hz_no_gravity"])
    assert np.allclose(f0, f0[0], rtol=1e-12, atol=0)
    assert "theta2 = 0 deg" in captured.err and "1 of 3 points failed" in captured.err
    assert (tmp_path / "sweep_vertical_theta2_spring5_clamped_g_9.81.png").read_bytes()[:8] == PNG


# ------------------------------------------------------------------ gravity 0 is the model without gravity
@pytest.mark.parametrize("argv", [
    ["modes", "--joint", "clamped", "--n", "3"],
    ["modes", "--n", "2", "--json", "--shapes", "3"],
    ["modes", "--plane", "vertical", "--theta3", "60", "--n", "3"],
    ["sweep", "--start", "0", "--stop", "60", "--steps", "3", "--n", "2", "--json"],
    ["sweep", "--plane", "vertical", "--start", "0", "--stop", "60", "--steps", "2", "--n", "2"],
])
def test_gravity_zero_is_the_option_left_out(argv, tmp_path, capsys):
    outs = []
    for extra, folder in (([], "a"), (["--gravity", "0"], "b")):
        assert main(argv + extra + ["--out", str(tmp_path / folder)]) == 0
        captured = capsys.readouterr()
        outs.append((captured.out, captured.err.replace(str(tmp_path / folder), "OUT")))
    assert outs[0] == outs[1]
    assert sorted(p.name for p in (tmp_path / "a").iterdir()) == sorted(p.name for p in (tmp_path / "b").iterdir())


# ------------------------------------------------------------------ bad input
@pytest.mark.parametrize("argv, message", [
    (["modes", "--gravity", "-1"], "-1 m/s^2 is out of range: it must lie in [0, 100] m/s^2"),
    (["modes", "--gravity", "101"], "101 m/s^2 is out of range"),
    (["modes", "--gravity", "nan"], "nan m/s^2 is out of range"),
    (["sweep", "--gravity", "inf"], "inf m/s^2 is out of range"),
    (["modes", "--gravity", "g"], "'g' is not a number (m/s^2)"),
    (["modes", "--gravity", "9.81", "--no-torsion"], "--gravity = 9.81 m/s^2 and --no-torsion"),
    (["sweep", "--gravity", "9.81", "--no-torsion"], "--gravity = 9.81 m/s^2 and --no-torsion"),
    (["modes", "--shoulder", "spring"], "apply to --plane vertical only, or to the horizontal plane with --gravity"),
    (["modes", "--plane", "vertical", "--gravity", "9.81", "--theta2", "200"], "--theta2 = 200 deg"),
    # configurations gravity makes statically unstable (or neutral), reported with the angles as given
    (["modes", "--joint", "pinned", "--K1", "0", "--gravity", "9.81"],
     "--theta2 = 90 deg, --theta3 = 30 deg, --gravity = 9.81 m/s^2: "),
    (["modes", "--plane", "vertical", "--theta2", "0", "--shoulder", "spring", "--K2", "5", "--gravity", "9.81"],
     "statically unstable"),
])
def test_bad_gravity_input_exits_2(argv, message, tmp_path, capsys):
    try:      # a bad number is refused while parsing (argparse exits), a bad combination by the command
        rc = main(argv + ["--out", str(tmp_path)])
    except SystemExit as exc:
        rc = exc.code
    assert rc == 2
    assert message in capsys.readouterr().err
