"""The command line without rough edges: help, version, sweeps, errors in degrees,
structured JSON, progress, broken pipes, lazy imports, where calibrate writes."""

import io
import json
import math
import os
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from flexarm import cli
from flexarm.cli import main
from modal.calibrate import CALIBRATION_RTOL

ROOT = Path(__file__).resolve().parents[1]
COMMANDS = ("demo", "modes", "vertical-table", "tables", "calibrate", "sweep", "fe-check", "build-fmu", "linearize", "bode",
            "map", "study")


def _run_python(code: str, *, env_extra: dict | None = None, **kw) -> subprocess.CompletedProcess:
    env = dict(os.environ, OMP_NUM_THREADS="1", **(env_extra or {}))
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120, **kw)


# ------------------------------------------------------------------ help and version
def test_help_lists_every_command_with_a_one_line_description(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--help"])
    assert exc.value.code == 0
    text = capsys.readouterr().out
    sub = next(a for a in cli.build_parser()._actions if a.__class__.__name__ == "_SubParsersAction")
    described = {a.dest: a.help for a in sub._choices_actions}
    assert set(described) == set(COMMANDS)
    for name in COMMANDS:
        assert len(described[name]) > 20, name
        assert re.search(rf"^\s+{re.escape(name)}\s", text, re.M), name
        assert described[name].split()[0] in text


@pytest.mark.parametrize("name", COMMANDS)
def test_every_option_has_help_and_its_default_shown(name, capsys):
    ap = cli.build_parser()
    if name in cli.PLUGINS:
        assert cli._load_plugin(ap, name) == 0
    sub = ap.get_default("_commands")[name]
    with pytest.raises(SystemExit):
        main([name, "--help"])
    text = " ".join(capsys.readouterr().out.split())
    text = text[text.index("options:"):]
    for action in sub._actions:
        if action.dest == "help":
            continue
        assert action.help and action.help.strip(), f"{name} {action.option_strings} has no help text"
        if action.nargs != 0 and action.default is not None:
            shown = str(action.default) if not isinstance(action.default, list) else " ".join(action.default)
            opt = action.option_strings[-1]
            after = text[text.index(opt + " "):]
            assert "default" in after[:400], f"{name} {opt}: no default shown"
            if "default" not in action.help:
                assert f"(default: {shown})" in after[:400], f"{name} {opt}"


def test_version(capsys):
    version = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"flexarm {version}"


# ------------------------------------------------------------------ sweeps
def test_theta2_sweep_over_the_default_range_skips_what_the_pinned_joint_refuses(tmp_path, capsys):
    rc = main(["sweep", "--angle", "theta2", "--n", "2", "--steps", "5", "--json", "--out", str(tmp_path)])
    cap = capsys.readouterr()
    assert rc == 0
    data = json.loads(cap.out)
    assert data["theta2_deg"] == [45.0, 90.0, 135.0] and data["skipped_deg"] == [0.0, 180.0]
    assert "skipped theta2 = 0, 180 deg" in cap.err and "sin(theta2) >= 0.001" in cap.err
    f = np.array(data["frequencies_hz"])
    # the paper's joint sees theta2 only through sin^2(theta2): 45 and 135 deg are the same arm
    assert np.allclose(f[0], f[2], rtol=1e-10)
    assert (tmp_path / "sweep_theta2_pinned.png").is_file()


def test_theta2_sweep_up_to_180_keeps_the_computed_points(tmp_path, capsys):
    rc = main(["sweep", "--angle", "theta2", "--start", "10", "--stop", "180", "--steps", "5", "--n", "2",
               "--out", str(tmp_path)])
    cap = capsys.readouterr()
    assert rc == 0
    rows = [line for line in cap.out.splitlines()[1:] if line.strip()]
    assert [float(r.split()[0]) for r in rows] == [10.0, 52.5, 95.0, 137.5]
    assert (tmp_path / "sweep_theta2_pinned.png").is_file()


def test_a_failure_at_one_point_keeps_the_others(tmp_path, capsys, monkeypatch):
    import modal

    real = modal.solve_modes

    def flaky(params, **kw):
        if abs(kw["theta3"] - math.radians(40.0)) < 1e-9:
            raise FloatingPointError("root isolation failed (injected)")
        return real(params, **kw)

    monkeypatch.setattr(modal, "solve_modes", flaky)
    rc = main(["sweep", "--joint", "clamped", "--start", "0", "--stop", "80", "--steps", "5", "--n", "2", "--json",
               "--out", str(tmp_path)])
    cap = capsys.readouterr()
    assert rc == 1
    data = json.loads(cap.out)
    assert data["theta3_deg"] == [0.0, 20.0, 40.0, 60.0, 80.0]
    assert data["frequencies_hz"][2] == [None, None]
    assert all(v is not None for i, row in enumerate(data["frequencies_hz"]) if i != 2 for v in row)
    assert data["failed"] == [{"theta3_deg": 40.0, "error": "FloatingPointError: root isolation failed (injected)"}]
    assert "theta3 = 40 deg" in cap.err and "1 of 5 points failed" in cap.err
    assert (tmp_path / "sweep_theta3_clamped.png").is_file()


@pytest.mark.parametrize("steps", ["0", "-3", "two"])
def test_bad_steps_is_an_argparse_error(steps, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["sweep", "--steps", steps])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "argument --steps" in err and steps in err and "Traceback" not in err


def test_sweep_png_has_plain_tick_labels(tmp_path, monkeypatch):
    from flexarm import figures

    seen = []
    real_save = figures._save

    def keep(fig, path):
        fig.canvas.draw()
        ax = fig.axes[0]
        seen.extend(t.get_text() for t in ax.get_yticklabels() + ax.get_yticklabels(minor=True))
        return real_save(fig, path)

    monkeypatch.setattr(figures, "_save", keep)
    theta = np.linspace(0.0, 90.0, 10)
    hz = np.column_stack([np.linspace(1.5, 2.0, 10), np.linspace(5.0, 3.0, 10), np.linspace(17.0, 22.0, 10)])
    figures.plot_frequency_sweep(theta, hz, tmp_path / "s.png", xlabel="theta3 [deg]", title="t")
    labels = [s for s in seen if s]
    assert labels, "no tick labels"
    for s in labels:
        assert "times" not in s and "^" not in s and "$" not in s, s
        float(s)
    assert {"2", "5", "10", "20"} <= set(labels)


# ------------------------------------------------------------------ errors in the user's units
@pytest.mark.parametrize("argv, message", [
    (["modes", "--theta2", "1e-3"], "--theta2 = 0.001 deg is not allowed with the pinned-spring joint"),
    (["modes", "--theta2", "190", "--joint", "clamped"], "--theta2 = 190 deg is out of range"),
    (["modes", "--theta3", "-200"], "--theta3 = -200 deg is out of range: it must lie in [-180, 180] deg"),
    (["sweep", "--angle", "theta2", "--start", "-10"], "--start = -10 deg is out of range"),
    (["sweep", "--stop", "270"], "--stop = 270 deg is out of range"),
    (["sweep", "--theta2", "0", "--steps", "3"], "--theta2 = 0 deg is not allowed with the pinned-spring joint"),
])
def test_degree_inputs_are_reported_in_degrees(argv, message, tmp_path, capsys):
    assert main(argv + ["--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert message in err and " rad" not in err


def test_the_pinned_range_stated_in_degrees_is_admitted(tmp_path, capsys):
    main(["modes", "--theta2", "0", "--out", str(tmp_path)])
    lo, hi = (float(v) for v in re.search(r"\[(\S+), (\S+)\] deg", capsys.readouterr().err).groups())
    assert lo == pytest.approx(math.degrees(1e-3), rel=1e-5) and hi == pytest.approx(180 - lo, rel=1e-8)
    for deg in (lo, hi):
        assert main(["modes", "--theta2", repr(deg), "--n", "1", "--json", "--out", str(tmp_path)]) == 0


@pytest.mark.parametrize("extra, named", [(["--K1", "50"], ["--K1"]), (["--root-twist"], ["--root-twist"]),
                                          (["--K1", "50", "--root-twist"], ["--K1", "--root-twist"])])
def test_clamped_joint_refuses_pinned_options(extra, named, tmp_path, capsys):
    for cmd in ("modes", "sweep"):
        assert main([cmd, "--joint", "clamped", *extra, "--steps" if cmd == "sweep" else "--n", "2",
                     "--out", str(tmp_path)]) == 2
        err = capsys.readouterr().err
        assert all(opt in err for opt in named) and "--joint clamped" in err


# ------------------------------------------------------------------ structured output
def test_modes_json_is_structured_with_shapes_on_request(tmp_path, capsys):
    assert main(["modes", "--joint", "pinned", "--K1", "50", "--theta2", "60", "--theta3", "45", "--n", "3",
                 "--json", "--shapes", "21", "--out", str(tmp_path)]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["configuration"] == {"preset": "paper", "joint": "pinned", "K1": 50.0, "root_twist": False,
                                  "theta2": 60.0, "theta3": 45.0, "torsion": True}
    assert d["units"]["theta2"] == "deg" and d["units"]["K1"] == "N m/rad" and d["units"]["frequencies_hz"] == "Hz"
    assert d["n_modes"] == 3 and np.allclose(2 * np.pi * np.array(d["frequencies_hz"]), d["omega"])
    s = d["shapes"]
    y2, y3, t2 = np.array(s["y2"]), np.array(s["y3"]), np.array(s["T2"])
    assert y2.shape == y3.shape == t2.shape == (3, 21) and len(s["x2"]) == len(s["x3"]) == 21
    assert s["x2"][0] == 0.0 and s["x2"][-1] == pytest.approx(0.52) and s["x3"][-1] == pytest.approx(0.52)
    scale = np.abs(y3).max()
    assert np.allclose(y2[:, 0], 0.0, atol=1e-10 * scale)               # pinned: y2(0) = 0
    assert np.allclose(t2[:, 0], 0.0, atol=1e-10 * np.abs(t2).max())    # paper's root: T2(0) = 0
    assert np.allclose(y2[:, -1], y3[:, 0], atol=1e-10 * scale)         # (16): the elbow is one point
    assert np.allclose(y3[:, -1], d["tip_deflection"], rtol=1e-12)


def test_modes_json_without_shapes_has_none(tmp_path, capsys):
    assert main(["modes", "--json", "--n", "2", "--out", str(tmp_path)]) == 0
    assert "shapes" not in json.loads(capsys.readouterr().out)
    assert main(["modes", "--shapes", "5", "--out", str(tmp_path)]) == 2
    assert "--json" in capsys.readouterr().err


def test_broken_pipe_ends_quietly(tmp_path):
    code = ("import sys; from flexarm.cli import main; "
            f"sys.exit(main(['modes', '--n', '8', '--out', {str(tmp_path)!r}]))")
    env = dict(os.environ, OMP_NUM_THREADS="1")
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    proc.stdout.close()                     # the reader is gone before anything is written (`| head -0`)
    err = proc.stderr.read().decode()
    proc.wait(timeout=120)
    assert "Traceback" not in err and "BrokenPipeError" not in err
    assert proc.returncode == 1


# ------------------------------------------------------------------ progress
class _Stream(io.StringIO):
    def __init__(self, tty):
        super().__init__()
        self._tty = tty

    def isatty(self):
        return self._tty


def test_progress_only_on_a_terminal():
    quiet, shown = _Stream(False), _Stream(True)
    for stream in (quiet, shown):
        p = cli._Progress("sweep", stream=stream)
        for k in range(1, 4):
            p(k, 3)
        q = cli._Progress("calibrate", stream=stream)
        q(7)
        q.finish()
    assert quiet.getvalue() == ""
    assert shown.getvalue() == "\r[sweep] 1/3\r[sweep] 2/3\r[sweep] 3/3\n\r[calibrate] 7\n"


def test_long_commands_report_progress_on_a_terminal(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    assert main(["sweep", "--joint", "clamped", "--steps", "3", "--n", "2", "--out", str(tmp_path)]) == 0
    assert "[sweep] 3/3" in capsys.readouterr().err
    monkeypatch.setattr(sys.stderr, "isatty", lambda: False, raising=False)
    assert main(["sweep", "--joint", "clamped", "--steps", "3", "--n", "2", "--out", str(tmp_path)]) == 0
    assert "[sweep]" not in capsys.readouterr().err


def test_fe_check_is_given_a_progress_display():
    ap = cli.build_parser()
    assert cli._load_plugin(ap, "fe-check") == 0
    import inspect

    from fe_reference import cli as fe_cli
    assert "progress" in inspect.signature(fe_cli.run).parameters


# ------------------------------------------------------------------ imports
def test_help_and_modal_commands_do_not_import_exudyn(tmp_path):
    code = ("import sys; from flexarm.cli import main\n"
            "try:\n    main(['--help'])\nexcept SystemExit:\n    pass\n"
            f"main(['modes', '--n', '1', '--out', {str(tmp_path)!r}])\n"
            "print('EXUDYN' if 'exudyn' in sys.modules else 'CLEAN', 'PYTHONFMU' if 'pythonfmu' in sys.modules else '')")
    r = _run_python(code)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().splitlines()[-1].strip() == "CLEAN"


def test_a_broken_exudyn_shows_its_real_import_error(tmp_path):
    fake = tmp_path / "fake" / "exudyn"
    fake.mkdir(parents=True)
    (fake / "__init__.py").write_text('raise ImportError("libGL.so.1: cannot open shared object file")\n')
    env = {"PYTHONPATH": str(tmp_path / "fake")}
    for argv in (["fe-check", "--quick"], ["fe-check"]):
        r = _run_python(f"import sys; from flexarm.cli import main; sys.exit(main({argv!r}))", env_extra=env)
        assert r.returncode == 2
        assert "libGL.so.1: cannot open shared object file" in r.stderr
        assert "unrecognized arguments" not in r.stderr and "not available in this build" not in r.stderr
    out = tmp_path / "o"
    r = _run_python(f"import sys; from flexarm.cli import main; sys.exit(main(['modes', '--n', '1', '--out', {str(out)!r}]))",
                    env_extra=env)
    assert r.returncode == 0, r.stderr                       # the analytic commands do not need exudyn


# ------------------------------------------------------------------ calibrate --write
def test_calibrate_writes_where_it_is_told(tmp_path, capsys):
    import modal

    shipped = Path(modal.__file__).with_name("data") / "presets.json"
    before = shipped.read_bytes()
    target = tmp_path / "presets.json"
    assert main(["calibrate", "--write", str(target)]) == 0
    assert f"wrote {target}" in capsys.readouterr().out
    assert shipped.read_bytes() == before
    written, shipped_doc = json.loads(target.read_text())["presets"], json.loads(before)["presets"]
    assert written.keys() == shipped_doc.keys()
    for name in written:  # equal to the fits' precision on any machine (modal.calibrate.CALIBRATION_RTOL)
        assert written[name] == pytest.approx(shipped_doc[name], rel=CALIBRATION_RTOL, abs=0.0), name
    assert main(["calibrate", "--write", str(tmp_path / "missing" / "p.json")]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_calibrate_write_needs_a_path(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["calibrate", "--write"])
    assert exc.value.code == 2 and "PATH" in capsys.readouterr().err
