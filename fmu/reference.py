"""The FMU's reference files (FMI cross-check layout) and the independent computation behind them.

``fmu/reference/FlexArmHorizontal/`` holds ``FlexArmHorizontal_in.csv`` (inputs),
``FlexArmHorizontal_ref.csv`` (reference outputs), ``FlexArmHorizontal_ref.opt`` (start and stop
time, step size), ``FlexArmHorizontal_start_values.json`` (the parameter start values the
reference was computed with) and a readme. Regenerate them with::

    python -m fmu.reference --write

The reference outputs are **not** FMU output: they are the closed-form solution of the modal
equations for piecewise-constant inputs (each mode's exact step response, superposed over the
input jumps, evaluated at every output time), plus the static correction's feedthrough and the
rigid tip kinematics. The modes, B, C and D come from ``modal`` at the one fixed configuration;
nothing of the FMU (its time stepping, configuration grid, state handling or FMI layer) is used.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

__all__ = [
    "REFERENCE_DIR",
    "SCENARIO",
    "reference_inputs",
    "reference_outputs",
    "write_reference",
    "read_reference",
    "main",
]

#: Folder of the reference files.
REFERENCE_DIR = Path(__file__).resolve().parent / "reference" / "FlexArmHorizontal"
_NAME = "FlexArmHorizontal"

#: The reference run: a joint-torque pulse, then a tip-force step, on the default arm (pinned
#: joint, K1 = 100 N m/rad, theta2 = 90 deg, theta3 = 30 deg) turned by theta1 = 0.2 rad.
SCENARIO = {
    "start_time": 0.0,
    "stop_time": 1.5,
    "step_size": 1e-3,
    "theta1": 0.2,
    "theta2": math.pi / 2,
    "theta3": math.pi / 6,
    "tau1_pulse": (0.1, 0.15, 1.0),  # from, to [s], value [N m]
    "tip_force_step": (1.0, 0.5),  # from [s], value [N]
    "start_values": {"joint": 1, "K1": 100.0, "n_modes": 4, "damping_ratio": 0.02, "static_correction": True},
}
INPUT_COLUMNS = ("theta1", "theta2", "theta3", "tau1", "tip_force")
OUTPUT_COLUMNS = ("tip_deflection", "theta1_elastic", "strain_link2", "strain_link3", "shear_strain_link2",
                  "joint1_reaction_torque", "tip_x", "tip_y", "tip_z", "f1", "f2", "f3")


def reference_inputs(scenario=None) -> np.ndarray:
    """The input table (structured array; a repeated time is a step, the later row applies).

    Examples
    --------
    >>> reference_inputs()["time"][:3].tolist()
    [0.0, 0.1, 0.1]
    """
    s = SCENARIO if scenario is None else scenario
    a, b, tau = s["tau1_pulse"]
    tf, force = s["tip_force_step"]
    times = [s["start_time"], a, a, b, b, tf, tf, s["stop_time"]]
    tau1 = [0.0, 0.0, tau, tau, 0.0, 0.0, 0.0, 0.0]
    tip = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, force, force]
    out = np.zeros(len(times), dtype=[("time", float)] + [(c, float) for c in INPUT_COLUMNS])
    out["time"] = times
    out["theta1"], out["theta2"], out["theta3"] = s["theta1"], s["theta2"], s["theta3"]
    out["tau1"], out["tip_force"] = tau1, tip
    return out


def _step_response(w: np.ndarray, zeta: float, tau: np.ndarray) -> np.ndarray:
    """Unit-step response of q'' + 2 zeta w q' + w^2 q = 1 from rest, for tau >= 0 (else 0); (n, T)."""
    tau = np.asarray(tau, dtype=float)
    on = tau >= 0.0
    tt = np.where(on, tau, 0.0)[None, :]
    w = w[:, None]
    wd = w * math.sqrt(1.0 - zeta * zeta)
    e = np.exp(-zeta * w * tt)
    s = (1.0 - e * (np.cos(wd * tt) + (zeta * w / wd) * np.sin(wd * tt))) / w**2
    return np.where(on[None, :], s, 0.0)


def reference_outputs(params=None, scenario=None) -> np.ndarray:
    """The reference outputs at every communication point, from the closed-form modal solution.

    An output at time t_k is reported at the end of the step [t_(k-1), t_k], so its
    feedthrough ``D u`` uses the input held over that step (at t_0: the initial input).

    Parameters
    ----------
    params : ArmParameters, optional
        Default: the "paper" preset.

    Returns
    -------
    numpy.ndarray
        Structured array, ``time`` then :data:`OUTPUT_COLUMNS`.
    """
    from modal import ArmParameters, PinnedSpring, solve_modes
    from modal.geometry import tip_position
    from modal.response import ModalModel

    s = SCENARIO if scenario is None else scenario
    p = ArmParameters.preset("paper") if params is None else params
    sv = s["start_values"]
    if sv["joint"] != 1:
        raise ValueError("the reference scenario is written for the pinned-spring joint (joint = 1)")
    zeta = float(sv["damping_ratio"])
    if not 0.0 <= zeta < 1.0:
        raise ValueError(f"damping_ratio = {zeta!r} is out of range: the closed form here needs 0 <= zeta < 1")
    modes = solve_modes(p, theta2=s["theta2"], theta3=s["theta3"], joint=PinnedSpring(K1=float(sv["K1"])),
                        n_modes=int(sv["n_modes"]))
    model = ModalModel(modes, damping_ratio=zeta, static_correction=bool(sv["static_correction"]))
    n = int(round((s["stop_time"] - s["start_time"]) / s["step_size"]))
    t = s["start_time"] + np.arange(n + 1) * s["step_size"]
    a, b, tau = s["tau1_pulse"]
    tf, force = s["tip_force_step"]
    # input jumps: (time, delta u)
    jumps = [(a, np.array([tau, 0.0])), (b, np.array([-tau, 0.0])), (tf, np.array([0.0, force]))]
    q = np.zeros((modes.n_modes, t.size))
    for te, du in jumps:
        q += (model.B[:, :2] @ du)[:, None] * _step_response(modes.omega, zeta, t - te)
    # input held over the step that ends at t_k
    t_held = np.concatenate([[t[0]], t[:-1]])
    u = np.zeros((t.size, 2))
    u[(t_held >= a - 1e-12) & (t_held < b - 1e-12), 0] = tau
    u[t_held >= tf - 1e-12, 1] = force
    y6 = (model.C @ q).T + u @ model.D[:, :2].T  # inputs tau1, tip_force
    tip = np.array([tip_position(p.L2, p.L3, s["theta1"], s["theta2"], s["theta3"], d) for d in y6[:, 0]])
    out = np.zeros(t.size, dtype=[("time", float)] + [(c, float) for c in OUTPUT_COLUMNS])
    out["time"] = t
    for k, c in enumerate(OUTPUT_COLUMNS[:6]):
        out[c] = y6[:, k]
    out["tip_x"], out["tip_y"], out["tip_z"] = tip[:, 0], tip[:, 1], tip[:, 2]
    f = modes.frequencies_hz
    out["f1"], out["f2"], out["f3"] = f[0], f[1], f[2]
    return out


def _write_csv(path: Path, table: np.ndarray) -> None:
    names = table.dtype.names
    lines = [",".join(f'"{n}"' for n in names)]
    for row in table:
        lines.append(",".join(repr(float(row[n])) for n in names))
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def _read_csv(path: Path) -> np.ndarray:
    lines = path.read_text(encoding="utf-8").strip().splitlines()
    names = [n.strip().strip('"') for n in lines[0].split(",")]
    data = np.array([[float(x) for x in ln.split(",")] for ln in lines[1:]])
    out = np.zeros(data.shape[0], dtype=[(n, float) for n in names])
    for k, n in enumerate(names):
        out[n] = data[:, k]
    return out


_README = """# FlexArmHorizontal reference run

Files in the FMI cross-check layout:

- `FlexArmHorizontal_in.csv`: inputs (a repeated time is a step; the later row applies from then on):
  a joint-1 torque pulse `tau1` = {tau} N m from {a} s to {b} s, then a tip-force step `tip_force` =
  {force} N from {tf} s on; `theta1` = {th1} rad, `theta2` = {th2_deg:g} deg, `theta3` = {th3_deg:g} deg throughout.
- `FlexArmHorizontal_ref.opt`: start time, stop time, communication step size (and the RelTol field
  of the layout, which an exact co-simulation FMU does not use).
- `FlexArmHorizontal_start_values.json`: the parameter start values the reference was computed
  with (the arm: the "paper" preset at generation time; plus {extra}). Set them when simulating, so
  the reference stays valid if the presets change.
- `FlexArmHorizontal_ref.csv`: reference outputs at every communication point. An output at time t
  is the value reported at the end of the step that ends at t (so at an input step its feedthrough
  still uses the input of the step before).

How the reference is computed (independently of the FMU): the closed-form solution of the modal
equations `q'' + 2 zeta w q' + w^2 q = B u` for piecewise-constant inputs (each mode's exact step
response superposed over the input jumps and evaluated at each output time, no time stepping),
outputs `C q + D u` with the static correction's feedthrough D, and the rigid tip kinematics of
`modal.geometry.tip_position`. Modes, B, C, D come from `modal` at the fixed configuration. None
of the FMU's code (its exact step, configuration grid, state transfer, FMI layer) is involved.

Check: `tests/test_fmu_reference.py` builds the FMU, simulates it with `fmpy.simulate_fmu` on
these inputs and start values, and compares every output with the reference (strictly, to 1e-9 of
each output's peak, and with fmpy's cross-check band test).

Regenerate: `python -m fmu.reference --write` (from the repository root).
"""


def write_reference(folder: Path | str | None = None, params=None) -> Path:
    """Write the reference files into ``folder`` (default :data:`REFERENCE_DIR`); return the folder."""
    from modal import ArmParameters

    folder = REFERENCE_DIR if folder is None else Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    p = ArmParameters.preset("paper") if params is None else params
    s = SCENARIO
    _write_csv(folder / f"{_NAME}_in.csv", reference_inputs())
    _write_csv(folder / f"{_NAME}_ref.csv", reference_outputs(p))
    (folder / f"{_NAME}_ref.opt").write_text(
        f"StepSize,{s['step_size']!r}\nStartTime,{s['start_time']!r}\nStopTime,{s['stop_time']!r}\nRelTol,1e-06\n",
        encoding="utf-8")
    start = {**p.as_dict(), **s["start_values"]}
    (folder / f"{_NAME}_start_values.json").write_text(json.dumps(start, indent=1) + "\n", encoding="utf-8")
    a, b, tau = s["tau1_pulse"]
    tf, force = s["tip_force_step"]
    extra = ", ".join(f"{k} = {v!r}" for k, v in s["start_values"].items())
    (folder / "README.md").write_text(_README.format(tau=tau, a=a, b=b, force=force, tf=tf, th1=s["theta1"],
                                                     th2_deg=math.degrees(s["theta2"]),
                                                     th3_deg=math.degrees(s["theta3"]), extra=extra),
                                      encoding="utf-8")
    return folder


def read_reference(folder: Path | str | None = None) -> dict:
    """The reference files: ``{"inputs", "reference", "options", "start_values"}``."""
    from fmpy.util import read_ref_opt_file

    folder = REFERENCE_DIR if folder is None else Path(folder)
    return {
        "inputs": _read_csv(folder / f"{_NAME}_in.csv"),
        "reference": _read_csv(folder / f"{_NAME}_ref.csv"),
        "options": read_ref_opt_file(str(folder / f"{_NAME}_ref.opt")),
        "start_values": json.loads((folder / f"{_NAME}_start_values.json").read_text(encoding="utf-8")),
    }


def main(argv=None) -> int:
    """``python -m fmu.reference [--write] [--dir DIR]``: (re)write or check the reference files."""
    ap = argparse.ArgumentParser(prog="python -m fmu.reference", description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="write the files (default: compare with a recomputation)")
    ap.add_argument("--dir", default=None, help=f"folder (default {REFERENCE_DIR})")
    args = ap.parse_args(argv)
    if args.write:
        print(f"wrote {write_reference(args.dir)}")
        return 0
    from modal import ArmParameters

    ref = read_reference(args.dir)
    params = ArmParameters(**{k: ref["start_values"][k] for k in ArmParameters.field_names()})
    fresh = reference_outputs(params)
    worst = max(float(np.abs(fresh[c] - ref["reference"][c]).max() / max(np.abs(fresh[c]).max(), 1e-300))
                for c in OUTPUT_COLUMNS)
    print(f"largest difference between the stored and a recomputed reference: {worst:.3g} of the peak")
    return 0 if worst < 1e-12 else 1


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
