"""Command-line pieces of the FMU: ``flexarm build-fmu [-o DIR] [--model 3d]`` and the main job's FMU run."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

__all__ = ["add_arguments", "run", "demo", "simulate_default_arm", "simulate_slew"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``build-fmu``."""
    parser.add_argument("-o", "--out", default="out", help="folder for the FMU (default: out)")
    parser.add_argument("--native", action="store_true",
                        help="build FlexArmHorizontalNative.fmu (with --model 3d: FlexArm3DNative.fmu) instead: "
                             "compiled C, no Python at run time")
    parser.add_argument("--fmi", type=int, choices=(2, 3), default=2,
                        help="with --native: FMI version, 2 (FlexArmHorizontalNative.fmu, default) or 3 "
                             "(FlexArmHorizontalNative3.fmu, with --model 3d FlexArm3DNative3.fmu: FMI 3.0 "
                             "co-simulation)")
    parser.add_argument("--model", choices=("horizontal", "3d"), default="horizontal",
                        help="horizontal (FlexArmHorizontal.fmu, default) or 3d (FlexArm3D.fmu: both vibration "
                             "planes, three joints, gravity; pythonfmu, FMI 2.0)")


def run(args) -> int:
    """``build-fmu``: build the FMU into ``args.out`` and validate it with fmpy; 0 on success."""
    model = getattr(args, "model", "horizontal")
    if getattr(args, "native", False):
        from .native.build import build_and_validate

        return int(build_and_validate(args.out, getattr(args, "fmi", 2), model))
    if getattr(args, "fmi", 2) != 2:
        print("--fmi 3 needs --native: the pythonfmu FMU is FMI 2.0 only", file=sys.stderr)
        return 2
    from fmpy.validation import validate_fmu

    from .build import build_fmu

    path = build_fmu(args.out, model=model)
    problems = validate_fmu(str(path))
    print(f"built {path}")
    for p in problems:
        print(f"  fmpy validation: {p}", file=sys.stderr)
    return 1 if problems else 0


def simulate_default_arm(fmu_path, *, load: str = "pulse", stop_time: float = 3.0, step: float = 1e-3,
                         damping_ratio: float = 0.01):
    """Simulate the FMU with ``fmpy.simulate_fmu`` on the default arm.

    Pinned-spring joint, K1 = 100 N m/rad, theta2 = 90 deg, theta3 = 30 deg (the FMU's start
    values), under a joint torque of 1 N m: a 50 ms pulse from t = 0.1 s (``load="pulse"``) or a
    step at t = 0.1 s (``load="step"``).

    Returns
    -------
    numpy.ndarray
        fmpy's structured result (time and every output).
    """
    import numpy as np
    from fmpy import simulate_fmu

    if load == "pulse":
        rows = [(0.0, 0.0), (0.1, 0.0), (0.1, 1.0), (0.15, 1.0), (0.15, 0.0), (stop_time, 0.0)]
    elif load == "step":
        rows = [(0.0, 0.0), (0.1, 0.0), (0.1, 1.0), (stop_time, 1.0)]
    else:
        raise ValueError(f"load = {load!r} is not allowed: it must be 'pulse' or 'step'")
    # every input gets a column (fmpy warns about inputs without one); the others keep the start values
    fixed = {"theta1": 0.0, "theta2": math.pi / 2, "theta3": math.pi / 6, "tip_force": 0.0, "omega1": 0.0,
             "alpha1": 0.0}
    inp = np.array([(t, *fixed.values(), tau) for t, tau in rows],
                   dtype=[("time", float)] + [(k, float) for k in fixed] + [("tau1", float)])
    return simulate_fmu(str(fmu_path), stop_time=stop_time, output_interval=step, input=inp,
                        start_values={"damping_ratio": damping_ratio})


def simulate_slew(fmu_path, *, joint: int = 0, amplitude: float = 0.05, duration: float = 0.4,
                  stop_time: float = 2.0, step: float = 1e-3, damping_ratio: float = 0.01):
    """A cycloidal joint-1 slew given to the FMU as a plain theta1 table through ``fmpy.simulate_fmu``.

    The default arm (theta2 = 90 deg, theta3 = 30 deg) with the clamped (``joint=0``, theta1
    prescribed) or the servo joint (``joint=1``, K1 = 100 N m/rad, theta1 its reference); the table
    holds theta1 sampled at every communication point, nothing else: the FMU takes rate and
    acceleration from the samples.

    Returns
    -------
    numpy.ndarray
        fmpy's structured result (time and every output).
    """
    import numpy as np
    from fmpy import simulate_fmu

    from modal.loads import cycloidal_slew

    t = np.arange(int(round(stop_time / step)) + 1) * step
    inp = np.zeros(t.size, dtype=[("time", float), ("theta1", float)])
    inp["time"] = t
    inp["theta1"] = cycloidal_slew(t, amplitude=amplitude, duration=duration)[0]
    # the other inputs keep their start values (fmpy names each one it finds no column for)
    import contextlib
    import io

    with contextlib.redirect_stdout(io.StringIO()):
        return simulate_fmu(str(fmu_path), stop_time=stop_time, output_interval=step, input=inp,
                            start_values={"damping_ratio": damping_ratio, "joint": joint})


def _plot_slew(runs: dict, amplitude: float, duration: float, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axs = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    for label, res in runs.items():
        t = res["time"]
        axs[0].plot(t, 1e3 * res["theta1_joint"], label=f"joint angle, {label}")
        axs[1].plot(t, 1e3 * res["tip_deflection_elastic"], label=f"elastic tip deflection, {label}")
        axs[2].plot(t, res["joint1_reaction_torque"], label=f"link 2 on joint 1, {label}")
    axs[0].set_ylabel("[mrad]")
    axs[1].set_ylabel("[mm]")
    axs[2].set_ylabel("torque [N m]")
    axs[2].set_xlabel("time [s]")
    for ax in axs:
        ax.axvspan(0.0, duration, color="0.9", zorder=0)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    axs[0].set_title(f"FlexArmHorizontal FMU through fmpy: a {amplitude:g} rad cycloidal joint-1 slew in {duration:g} s "
                     "(shaded)\ngiven as a plain theta1 table; default arm, theta2 = 90 deg, theta3 = 30 deg, "
                     "modal damping 1 %", fontsize=9)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _plot(res, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = res["time"]
    fig, axs = plt.subplots(3, 1, figsize=(8, 7.5), sharex=True)
    axs[0].plot(t, 1e3 * res["tip_deflection"], label="tip deflection y3(L3)")
    axs[0].set_ylabel("[mm]")
    axs[1].plot(t, 1e3 * res["theta1_elastic"], label="theta1 elastic")
    axs[1].set_ylabel("[mrad]")
    for name in ("strain_link2", "strain_link3", "shear_strain_link2"):
        axs[2].plot(t, 1e6 * res[name], label=name)
    axs[2].set_ylabel("[microstrain]")
    axs[2].set_xlabel("time [s]")
    for ax in axs:
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    axs[0].set_title("FlexArmHorizontal FMU through fmpy: tau1 = 1 N m for 50 ms from t = 0.1 s;\n"
                     "pinned joint K1 = 100 N m/rad, theta2 = 90 deg, theta3 = 30 deg, modal damping 1 %", fontsize=9)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def demo(out_dir="out") -> int:
    """The main job's FMU part: build the FMU into ``out_dir``, simulate it with fmpy, print a
    summary and write ``fmu_response.png``; 0 on success."""
    from fmpy.validation import validate_fmu

    from .build import build_fmu
    from .driver import closed_form_static_tip

    out = Path(out_dir)
    path = build_fmu(out)
    problems = validate_fmu(str(path))
    res = simulate_default_arm(path, load="pulse")
    png = _plot(res, out / "fmu_response.png")
    settle = simulate_default_arm(path, load="step", stop_time=10.0, step=0.01, damping_ratio=0.3)
    from modal import ArmParameters

    p = ArmParameters.preset("paper")
    static = closed_form_static_tip(1.0, 100.0, p.L2, p.L3, math.pi / 2, math.pi / 6)
    final = float(settle["tip_deflection"][-1])
    print(f"\nFMU: built {path} (fmpy validation: {len(problems)} problem(s))")
    print(f"  natural frequencies f1..f3 at the default arm: {res['f1'][-1]:.4f}, {res['f2'][-1]:.4f}, "
          f"{res['f3'][-1]:.4f} Hz")
    print(f"  1 N m pulse, 50 ms (fmpy.simulate_fmu, {res.size} samples): peak tip deflection "
          f"{1e3 * abs(res['tip_deflection']).max():.4f} mm, peak link-2 strain "
          f"{1e6 * abs(res['strain_link2']).max():.3f} microstrain")
    print(f"  1 N m step, 30 % damping, after 10 s: tip deflection {1e3 * final:.6f} mm; closed form "
          f"tau1 sin(theta2) (L2 + L3 cos(theta3)) / K1 = {1e3 * static:.6f} mm (rel. diff {abs(final / static - 1):.1e})")
    print(f"  wrote {png}")
    amplitude, duration = 0.05, 0.4
    runs = {"clamped": simulate_slew(path, joint=0, amplitude=amplitude, duration=duration),
            "servo K1 = 100": simulate_slew(path, joint=1, amplitude=amplitude, duration=duration)}
    print(f"  {amplitude:g} rad cycloidal slew of joint 1 in {duration:g} s, theta1 table only (fmpy.simulate_fmu):")
    for label, r in runs.items():
        after = r["time"] > duration + 0.5
        print(f"    {label:15s} peak elastic tip deflection {1e3 * abs(r['tip_deflection_elastic']).max():7.3f} mm, "
              f"residual vibration after 0.5 s {1e3 * abs(r['tip_deflection_elastic'][after]).max():6.3f} mm, "
              f"peak joint torque {abs(r['joint1_reaction_torque']).max():.3f} N m, "
              f"final joint angle {r['theta1_joint'][-1]:.5f} rad")
    png2 = _plot_slew(runs, amplitude, duration, out / "fmu_slew.png")
    print(f"  wrote {png2}")
    from .demo3d import demo3d

    status3 = demo3d(out)  # the 3-D arm: FlexArm3D, a coordinated move of all three joints
    return 1 if problems or status3 else 0
