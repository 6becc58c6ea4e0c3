"""The ``flexarm`` command line: modes, paper tables, calibration, sweeps, FE check, FMU build, demo."""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

__all__ = ["main", "build_parser"]

DEFAULT_CONFIG = {"joint": "pinned", "K1": 100.0, "theta2": 90.0, "theta3": 30.0, "n": 4}


class _Progress:
    """A one-line progress counter on stderr (silent when stderr is not a terminal, except at the end)."""

    def __init__(self, label: str):
        self.label = label
        self.tty = sys.stderr.isatty()

    def __call__(self, done: int, total: int) -> None:
        if self.tty:
            print(f"\r[{self.label}] {done}/{total}", end="", file=sys.stderr, flush=True)
        elif done == total or done % max(1, total // 5) == 0:
            print(f"[{self.label}] {done}/{total}", file=sys.stderr, flush=True)
        if done == total and self.tty:
            print(file=sys.stderr)


def _add_config(p: argparse.ArgumentParser, *, defaults: dict) -> None:
    p.add_argument("--preset", default="paper", help="parameter preset: paper (default) or table1")
    p.add_argument("--joint", choices=("clamped", "pinned"), default=defaults["joint"], help="joint-1 model")
    p.add_argument("--K1", type=float, default=defaults["K1"], help="servo gain K1 [N m/rad] (pinned joint)")
    p.add_argument("--root-twist", action="store_true",
                   help="complete joint kinematics: theta1 also twists link 2 (T2(0) = cot(theta2) y2'(0))")
    p.add_argument("--theta2", type=float, default=defaults["theta2"], help="shoulder angle from the vertical [deg]")
    p.add_argument("--theta3", type=float, default=defaults["theta3"], help="elbow angle [deg] (0 = collinear)")
    p.add_argument("--no-torsion", action="store_true", help="neglect link-2 torsion (the paper's Table 3)")
    p.add_argument("--n", type=int, default=defaults["n"], help="number of modes")


def _config(args):
    from modal import ArmParameters, Clamped, PinnedSpring

    params = ArmParameters.preset(args.preset)
    joint = Clamped() if args.joint == "clamped" else PinnedSpring(K1=args.K1, root_twist=args.root_twist)
    return params, joint


def _modes_table(m) -> str:
    lines = [f"{'mode':>4} {'f [Hz]':>12} {'omega [rad/s]':>14} {'tip y3(L3)':>12} {'theta1':>10} {'T2(L2)':>10}"]
    tip, th1, tw = m.tip_deflection, m.theta1, m.eta([m.params.L2])[:, 0]
    for j in range(m.n_modes):
        lines.append(f"{j + 1:>4} {m.frequencies_hz[j]:>12.6f} {m.omega[j]:>14.6f} {tip[j]:>12.5f} {th1[j]:>10.5f} {tw[j]:>10.5f}")
    return "\n".join(lines)


def _solve(args):
    from modal import solve_modes

    params, joint = _config(args)
    return solve_modes(params, theta2=math.radians(args.theta2), theta3=math.radians(args.theta3), joint=joint,
                       n_modes=args.n, torsion=not args.no_torsion)


def cmd_modes(args) -> int:
    from .figures import _describe, plot_mode_shapes

    m = _solve(args)
    if args.json:
        print(json.dumps({"frequencies_hz": m.frequencies_hz.tolist(), "omega": m.omega.tolist(),
                          "configuration": _describe(m)}, indent=1))
    else:
        print(f"Horizontal system modes ({args.preset} preset): {_describe(m)}")
        print("(shapes mass-normalized by Eq. (37); columns: tip deflection, joint angle, elbow twist)")
        print(_modes_table(m))
    path = plot_mode_shapes(m, Path(args.out) / f"modes_{args.joint}_t2_{args.theta2:g}_t3_{args.theta3:g}.png")
    print(f"wrote {path}", file=sys.stderr)
    return 0


def cmd_tables(args) -> int:
    from modal import ArmParameters, solve_modes
    from modal.tables import paper_table_cases, reproduce_tables

    from .figures import plot_table

    params = ArmParameters.preset(args.preset)
    tables = reproduce_tables(params, progress=_Progress("tables"))
    if args.json:
        print(json.dumps({"preset": args.preset, "tables": [t.as_dict() for t in tables]}, indent=1))
    else:
        for t in tables:
            print(f"\n{t.key}: {t.title} ({args.preset} preset; theta2 = 90 deg)")
            print(f"{'theta3':>6} | " + " | ".join(f"{'f%d paper' % (k + 1):>9} {'model':>8} {'err%':>6}" for k in range(3)))
            for i, deg in enumerate(t.theta3_deg):
                cells = " | ".join(f"{t.paper_hz[i, k]:>9.4f} {t.model_hz[i, k]:>8.4f} {t.error_pct[i, k]:>+6.2f}"
                                   for k in range(3))
                print(f"{deg:>6.0f} | {cells}")
        worst = max(float(np.abs(t.error_pct).max()) for t in tables)
        print(f"\nlargest |error| over all published entries: {worst:.2f}%")
    sweep = np.linspace(0.0, 90.0, 91)
    prog = _Progress("figures")
    cases = list(paper_table_cases())
    for n_case, ((key, _title, joint, torsion, _th, _paper), table) in enumerate(zip(cases, tables)):
        hz, guess = [], None
        for deg in sweep:
            m = solve_modes(params, theta2=math.pi / 2, theta3=math.radians(deg), joint=joint, n_modes=3,
                            torsion=torsion, guess=guess)
            hz.append(m.frequencies_hz)
            guess = m.omega
        path = plot_table(table, Path(args.out) / f"{key.replace('=', '')}.png", sweep_deg=sweep, sweep_hz=np.array(hz))
        prog(n_case + 1, len(cases))
        print(f"wrote {path}", file=sys.stderr)
    return 0


def cmd_calibrate(args) -> int:
    from modal import ArmParameters
    from modal.calibrate import calibrate, write_presets

    cal = calibrate()
    print(cal.report())
    same = cal.paper == ArmParameters.preset("paper") and cal.table1 == ArmParameters.preset("table1")
    print(f"\nshipped presets {'equal' if same else 'DIFFER FROM'} this calibration")
    if args.write:
        print(f"wrote {write_presets(cal)}")
    return 0


def cmd_sweep(args) -> int:
    from modal import solve_modes

    from .figures import _describe, plot_frequency_sweep

    params, joint = _config(args)
    angles = np.linspace(args.start, args.stop, args.steps)
    prog = _Progress("sweep")
    hz, guess = [], None
    for i, deg in enumerate(angles):
        th2 = math.radians(deg) if args.angle == "theta2" else math.radians(args.theta2)
        th3 = math.radians(deg) if args.angle == "theta3" else math.radians(args.theta3)
        m = solve_modes(params, theta2=th2, theta3=th3, joint=joint, n_modes=args.n, torsion=not args.no_torsion,
                        guess=guess)
        hz.append(m.frequencies_hz)
        guess = m.omega
        prog(i + 1, len(angles))
    hz = np.array(hz)
    if args.json:
        print(json.dumps({args.angle + "_deg": angles.tolist(), "frequencies_hz": hz.tolist()}))
    else:
        print(f"{args.angle + ' [deg]':>13} " + " ".join(f"{'f%d [Hz]' % (k + 1):>11}" for k in range(args.n)))
        for a, row in zip(angles, hz):
            print(f"{a:>13.3f} " + " ".join(f"{v:>11.5f}" for v in row))
    title = _describe(m).split(", theta")[0] + f" ({args.preset} preset)"
    path = plot_frequency_sweep(angles, hz, Path(args.out) / f"sweep_{args.angle}_{args.joint}.png",
                                xlabel=f"{args.angle} [deg]", title=title)
    print(f"wrote {path}", file=sys.stderr)
    return 0


def cmd_demo(args) -> int:
    """The main job on the built-in default arm."""
    from modal import ArmParameters, Clamped, PinnedSpring, solve_modes

    from .figures import _describe, plot_mode_shapes

    out = Path(args.out)
    p = ArmParameters.preset("paper")
    d = DEFAULT_CONFIG
    for joint in (Clamped(), PinnedSpring(K1=d["K1"])):
        m = solve_modes(p, theta2=math.radians(d["theta2"]), theta3=math.radians(d["theta3"]), joint=joint,
                        n_modes=d["n"])
        print(f"\nDefault arm ('paper' preset), {_describe(m)}")
        print(_modes_table(m))
        path = plot_mode_shapes(m, out / f"demo_modes_{joint.name}.png")
        print(f"wrote {path}")
    try:
        from fmu import cli as fmu_cli
    except ImportError:  # the FMU package is optional for the modal demo
        fmu_cli = None
    if fmu_cli is not None and hasattr(fmu_cli, "demo"):
        return int(fmu_cli.demo(out))
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``flexarm`` (angles in degrees at the command line)."""
    ap = argparse.ArgumentParser(prog="flexarm", description=__doc__)
    sub = ap.add_subparsers(dest="command", required=True)

    p = sub.add_parser("demo", help="the main job on the default arm: modal table, mode shapes, FMU run")
    p.add_argument("--out", default="out", help="folder for figures and files (default: out)")
    p.set_defaults(func=cmd_demo)

    p = sub.add_parser("modes", help="natural frequencies and a PNG of the mode shapes at one configuration")
    _add_config(p, defaults=DEFAULT_CONFIG)
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.add_argument("--out", default="out")
    p.set_defaults(func=cmd_modes)

    p = sub.add_parser("tables", help="the paper's Tables 2-4 beside the model, with PNGs of f1..f3 against theta3")
    p.add_argument("--preset", default="paper")
    p.add_argument("--json", action="store_true")
    p.add_argument("--out", default="out")
    p.set_defaults(func=cmd_tables)

    p = sub.add_parser("calibrate", help="derive the 'paper' preset's Jc0, Jc_sin2, J1 from the published tables")
    p.add_argument("--write", action="store_true", help="write modal/data/presets.json")
    p.set_defaults(func=cmd_calibrate)

    p = sub.add_parser("sweep", help="natural frequencies against theta3 (or theta2), with a PNG")
    _add_config(p, defaults=DEFAULT_CONFIG)
    p.add_argument("--angle", choices=("theta3", "theta2"), default="theta3")
    p.add_argument("--start", type=float, default=0.0, help="first angle [deg]")
    p.add_argument("--stop", type=float, default=180.0, help="last angle [deg]")
    p.add_argument("--steps", type=int, default=181)
    p.add_argument("--json", action="store_true")
    p.add_argument("--out", default="out")
    p.set_defaults(func=cmd_sweep)

    for name, module, help_text in (("fe-check", "fe_reference.cli", "exudyn FE model against the analytic modes"),
                                    ("build-fmu", "fmu.cli", "build the FMI 2.0 co-simulation FMU")):
        p = sub.add_parser(name, help=help_text)
        p.set_defaults(module=module)
        try:
            mod = __import__(module, fromlist=["add_arguments", "run"])
        except ImportError:
            mod = None
        if mod is not None and hasattr(mod, "add_arguments"):
            mod.add_arguments(p)
            p.set_defaults(func=mod.run)
        else:
            p.set_defaults(func=lambda a, _n=name: (print(f"flexarm: {_n} is not available in this build", file=sys.stderr), 2)[1])
    return ap


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``flexarm`` console script."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (ValueError, TypeError) as exc:
        print(f"flexarm: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
