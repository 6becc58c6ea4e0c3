"""The main job's 3-D part: a coordinated move of all three joints through the FlexArm3D FMU (fmpy), as a figure.

:func:`demo3d` builds ``FlexArm3D.fmu``, drives it with plain joint-angle tables (cycloidal moves of the
three joints at once, under gravity, servo joints), prints a summary and writes ``arm3d_move.png``: the
joint angles, the tip's deflection from the rigid arm in the arm's frame (horizontal, outward, up), the
same as a 3-D path, and the three joint torques.
"""

from __future__ import annotations

import contextlib
import io
import math
from pathlib import Path

import numpy as np

__all__ = ["MOVE", "simulate_move", "plot_move", "demo3d"]

#: The demo's move: start angles [rad], changes [rad] and duration [s] of a cycloidal move of each joint.
MOVE = {"theta1": (0.0, 0.2), "theta2": (math.radians(80.0), math.radians(-5.0)),
        "theta3": (math.radians(20.0), math.radians(15.0)), "duration": 1.0, "stop_time": 3.0, "step": 1e-3}


def _cycloid(t, amplitude, duration):
    s = np.clip(t / duration, 0.0, 1.0)
    return amplitude * (s - np.sin(2.0 * math.pi * s) / (2.0 * math.pi))


def simulate_move(fmu_path, *, move=None, start_values=None):
    """Run the coordinated move through ``fmpy.simulate_fmu`` (angles as tables; other inputs at their starts).

    Parameters
    ----------
    fmu_path : path-like
        FlexArm3D.fmu.
    move : dict, optional
        As :data:`MOVE`.
    start_values : dict, optional
        FMU start values (default: the joint angles prescribed (clamped joints), gravity on, 1 % damping,
        12 + 12 modes).

    Returns
    -------
    numpy structured array
        fmpy's result.
    """
    from fmpy import simulate_fmu

    m = dict(MOVE if move is None else move)
    t = np.arange(int(round(m["stop_time"] / m["step"])) + 1) * m["step"]
    inp = np.zeros(t.size, dtype=[("time", float), ("theta1", float), ("theta2", float), ("theta3", float)])
    inp["time"] = t
    for name in ("theta1", "theta2", "theta3"):
        start, change = m[name]
        inp[name] = start + _cycloid(t, change, m["duration"])
    sv = {"joint1": 0, "joint2": 0, "joint3": 0, "gravity": True,
          "damping_ratio": 0.01, "n_modes": 12, "n_modes_vertical": 12,
          "theta1": m["theta1"][0], "theta2": m["theta2"][0], "theta3": m["theta3"][0]}
    sv.update(start_values or {})
    with contextlib.redirect_stdout(io.StringIO()):
        return simulate_fmu(str(fmu_path), stop_time=m["stop_time"], output_interval=m["step"], input=inp,
                            start_values=sv)


def plot_move(res, path, *, move=None) -> Path:
    """The figure of :func:`simulate_move`'s result (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    m = dict(MOVE if move is None else move)
    t = res["time"]
    fig = plt.figure(figsize=(11, 8))
    ax1 = fig.add_subplot(2, 2, 1)
    for name in ("theta1_joint", "theta2_joint", "theta3_joint"):
        ax1.plot(t, np.degrees(res[name]), label=name)
    ax1.set_ylabel("joint angle [deg]")
    ax2 = fig.add_subplot(2, 2, 2)
    for name, label in (("tip_horizontal", "horizontal"), ("tip_outward", "outward"), ("tip_vertical", "up")):
        ax2.plot(t, 1e3 * (res[name] - res[name][0]), label=f"{label} (change from the sag at t = 0)")
    ax2.set_ylabel("tip deflection from the rigid arm [mm]")
    ax3 = fig.add_subplot(2, 2, 3)
    for k, name in enumerate(("joint1_reaction_torque", "joint2_reaction_torque", "joint3_reaction_torque")):
        ax3.plot(t, res[name], label=name)
    ax3.set_ylabel("torque [N m]")
    ax3.set_xlabel("time [s]")
    ax4 = fig.add_subplot(2, 2, 4, projection="3d")
    ax4.plot(1e3 * res["tip_x"], 1e3 * res["tip_y"], 1e3 * res["tip_z"], lw=1)
    ax4.scatter([1e3 * res["tip_x"][0]], [1e3 * res["tip_y"][0]], [1e3 * res["tip_z"][0]], color="k", s=12)
    ax4.set_xlabel("x [mm]")
    ax4.set_ylabel("y [mm]")
    ax4.set_zlabel("z [mm]")
    ax4.set_title("tip deflection, base frame (dot: t = 0, in the sag)", fontsize=9)
    for ax in (ax1, ax2, ax3):
        ax.axvspan(0.0, m["duration"], color="0.9", zorder=0)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    fig.suptitle("FlexArm3D FMU through fmpy: joints 1, 2, 3 move together (prescribed cycloids, shaded) under "
                 "gravity; modal damping 1 %", fontsize=10)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def demo3d(out_dir="out") -> int:
    """Build FlexArm3D.fmu into ``out_dir``, run the coordinated move, print a summary, write ``arm3d_move.png``;
    0 on success."""
    from fmpy.validation import validate_fmu

    from .build import build_fmu

    out = Path(out_dir)
    path = build_fmu(out, model="3d")
    problems = validate_fmu(str(path))
    res = simulate_move(path)
    png = plot_move(res, out / "arm3d_move.png")
    m = MOVE
    moving = res["time"] <= m["duration"] + 0.5
    after = res["time"] > m["duration"] + 0.5
    d = np.stack([res[k] - res[k][0] for k in ("tip_horizontal", "tip_outward", "tip_vertical")], axis=1)
    print(f"\nFMU: built {path} (fmpy validation: {len(problems)} problem(s))")
    print(f"  f1..f3 horizontal {res['f1'][0]:.3f}, {res['f2'][0]:.3f}, {res['f3'][0]:.3f} Hz; vertical "
          f"{res['fv1'][0]:.3f}, {res['fv2'][0]:.3f}, {res['fv3'][0]:.3f} Hz at the start")
    print(f"  gravity sag at the start: tip {1e3 * res['sag_z'][0]:.2f} mm vertical, {1e3 * res['sag_x'][0]:.2f} mm x")
    print(f"  coordinated move (theta1 +{math.degrees(m['theta1'][1]):.0f}, theta2 {math.degrees(m['theta2'][1]):+.0f}, "
          f"theta3 +{math.degrees(m['theta3'][1]):.0f} deg in {m['duration']:g} s): peak 3-D tip deflection from the "
          f"sag {1e3 * np.linalg.norm(d[moving], axis=1).max():.2f} mm (horizontal "
          f"{1e3 * np.abs(d[:, 0]).max():.2f}, outward {1e3 * np.abs(d[:, 1]).max():.2f}, up "
          f"{1e3 * np.abs(d[:, 2]).max():.2f}); residual vibration 0.5 s after it (half peak to peak) "
          f"{1e3 * 0.5 * np.ptp(d[after], axis=0).max():.2f} mm")
    print(f"  wrote {png}")
    return 1 if problems else 0
