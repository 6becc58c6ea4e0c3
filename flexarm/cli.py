"""The ``flexarm`` command line: modes, paper tables, calibration, sweeps, FE check, FMU build, demo.

Angles are degrees here (and only here); ``modal`` takes radians. Commands whose package needs
heavy or optional libraries (``fe-check``: exudyn; ``build-fmu``: pythonfmu, fmpy) are imported only
when they run, so every other command, and ``--help``, works without them.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path

import numpy as np

from . import __version__

__all__ = ["main", "build_parser"]

DEFAULT_CONFIG = {"joint": "pinned", "K1": 100.0, "theta2": 90.0, "theta3": 30.0, "n": 4}

#: Commands that live in other packages: name -> (module, one-line help).
PLUGINS = {
    "fe-check": ("fe_reference.cli", "the exudyn finite-element model against the analytic modes (needs exudyn)"),
    "build-fmu": ("fmu.cli", "build the FMI 2.0 co-simulation FMU (pythonfmu) or its native C twin, validated with fmpy"),
    "linearize": ("flexarm.design_cli", "the state-space model at one configuration (named A, B, C, D; static correction as "
                                        "feed-through; tip velocity and acceleration) written as .npz and .mat"),
    "bode": ("flexarm.design_cli", "damped frequency responses with the exact static correction, drawn as a Bode PNG"),
    "map": ("flexarm.design_cli", "a theta2 x theta3 workspace map with MAC-tracked modes: heat-map and Campbell PNGs, "
                                  "the veering locus, CSV and NPZ"),
    "study": ("flexarm.studies", "studies on Dask (a LocalCluster, or --scheduler ADDRESS): 'study montecarlo' over "
                                 "parameter distributions (frequencies, FMU slew peaks), 'study map'; resumable"),
}


class _HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Shows each option's default, unless its help text already states one or it is a plain flag."""

    def _get_help_string(self, action):
        text = action.help or ""
        if "default" in text or action.nargs == 0:
            return text
        return super()._get_help_string(action)


class _Progress:
    """A one-line progress counter on stderr, shown only when stderr is a terminal.

    Called as ``progress(done, total)``; ``total`` may be None when it is not known in advance.
    """

    def __init__(self, label: str, stream=None):
        self.label = label
        self.stream = sys.stderr if stream is None else stream
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._open = False

    def __call__(self, done: int, total: int | None = None) -> None:
        if not self.tty:
            return
        counter = f"{done}/{total}" if total else f"{done}"
        print(f"\r[{self.label}] {counter}", end="", file=self.stream, flush=True)
        self._open = True
        if total and done >= total:
            self.finish()

    def finish(self) -> None:
        """End the progress line (if one was drawn)."""
        if self._open:
            print(file=self.stream, flush=True)
            self._open = False


def _int_at_least(low: int):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"{value} is out of range: it must be an integer >= {low}")
        return value

    parse.__name__ = f"integer >= {low}"
    return parse


def _finite_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not allowed: it must be a finite number")
    return value


# ------------------------------------------------------------------ angles in degrees
def _pinned_theta2_range_deg() -> tuple[float, float]:
    """The pinned joint's admitted theta2 range [deg], rounded inwards to 1e-6 deg."""
    from modal import SIN_THETA2_MIN

    lo = math.degrees(math.asin(SIN_THETA2_MIN))
    return math.ceil(lo * 1e6) / 1e6, math.floor((180.0 - lo) * 1e6) / 1e6


def _pinned_admits(theta2_deg: float) -> bool:
    from modal import SIN_THETA2_MIN

    return math.sin(math.radians(theta2_deg)) >= SIN_THETA2_MIN


def _check_angle(option: str, deg: float, low: float, high: float) -> None:
    if not (math.isfinite(deg) and low <= deg <= high):
        raise ValueError(f"{option} = {deg:g} deg is out of range: it must lie in [{low:g}, {high:g}] deg")


def _check_theta2(option: str, deg: float, joint: str) -> None:
    _check_angle(option, deg, 0.0, 180.0)
    if joint == "pinned" and not _pinned_admits(deg):
        lo, hi = _pinned_theta2_range_deg()
        raise ValueError(f"{option} = {deg:g} deg is not allowed with the pinned-spring joint: it must lie in "
                         f"[{lo!r}, {hi!r}] deg (sin(theta2) >= 0.001; the joint moment is EI2 sin(theta2) y2''(0))")


# ------------------------------------------------------------------ configuration options
def _add_config(p: argparse.ArgumentParser, *, defaults: dict) -> None:
    from modal import ArmParameters

    names = ", ".join(ArmParameters.preset_names())
    p.add_argument("--preset", default="paper", help=f"parameter preset ({names})")
    p.add_argument("--joint", choices=("clamped", "pinned"), default=defaults["joint"],
                   help="joint-1 model: clamped, or pinned with the servo spring K1")
    p.add_argument("--K1", type=_finite_float, default=None,
                   help=f"servo gain K1 [N m/rad], pinned joint only (default {defaults['K1']:g})")
    p.add_argument("--root-twist", action="store_true",
                   help="pinned joint only: complete joint kinematics, theta1 also twists link 2 "
                        "(T2(0) = cot(theta2) y2'(0))")
    p.add_argument("--theta2", type=_finite_float, default=defaults["theta2"],
                   help="shoulder angle from the vertical [deg], 0..180")
    p.add_argument("--theta3", type=_finite_float, default=defaults["theta3"],
                   help="elbow angle [deg], -180..180 (0 = links collinear)")
    p.add_argument("--no-torsion", action="store_true", help="neglect link-2 torsion (the paper's Table 3)")
    p.add_argument("--n", type=int, default=defaults["n"], help="number of modes (1..60)")


def _add_vertical(p: argparse.ArgumentParser) -> None:
    p.add_argument("--plane", choices=("horizontal", "vertical"), default="horizontal",
                   help="subsystem: horizontal (out-of-plane, joint 1) or vertical (in-plane, joints 2 and 3; "
                        "theta2 only sets the drawing, --joint is not used)")
    for k, where in ((2, "shoulder"), (3, "elbow")):
        p.add_argument(f"--{where}", choices=("clamped", "spring"), default="clamped",
                       help=f"vertical plane: joint-{k} ({where}) model, clamped or a spring hinge with K{k}")
        p.add_argument(f"--K{k}", type=_finite_float, default=None,
                       help=f"vertical plane, spring {where} only: servo gain K{k} [N m/rad] (default 100)")


def _config(args):
    from modal import ArmParameters, Clamped, PinnedSpring

    if args.joint == "clamped":
        given = [opt for opt, v in (("--K1", args.K1), ("--root-twist", args.root_twist)) if v not in (None, False)]
        if given:
            raise ValueError(f"{' and '.join(given)} {'apply' if len(given) > 1 else 'applies'} to the pinned-spring "
                             "joint only: with --joint clamped leave "
                             f"{'them' if len(given) > 1 else 'it'} out, or use --joint pinned")
    params = ArmParameters.preset(args.preset)
    if args.joint == "clamped":
        return params, Clamped()
    K1 = DEFAULT_CONFIG["K1"] if args.K1 is None else args.K1
    return params, PinnedSpring(K1=K1, root_twist=args.root_twist)


def _modes_table(m) -> str:
    lines = [f"{'mode':>4} {'f [Hz]':>12} {'omega [rad/s]':>14} {'tip y3(L3)':>12} {'theta1':>10} {'T2(L2)':>10}"]
    tip, th1, tw = m.tip_deflection, m.theta1, m.eta([m.params.L2])[:, 0]
    for j in range(m.n_modes):
        lines.append(f"{j + 1:>4} {m.frequencies_hz[j]:>12.6f} {m.omega[j]:>14.6f} {tip[j]:>12.5f} {th1[j]:>10.5f} {tw[j]:>10.5f}")
    return "\n".join(lines)


def _vertical_joints(args):
    from modal import Clamped, SpringHinge

    if getattr(args, "plane", "horizontal") != "vertical":
        given = [o for o, v in (("--K2", args.K2), ("--K3", args.K3)) if v is not None]
        given += [o for o, v in (("--shoulder", args.shoulder), ("--elbow", args.elbow)) if v != "clamped"]
        if given:
            raise ValueError(f"{', '.join(given)}: the joint-2/3 options apply to --plane vertical only")
        return None
    given = [o for o, v in (("--K1", args.K1), ("--root-twist", args.root_twist), ("--no-torsion", args.no_torsion))
             if v not in (None, False)]
    if given:
        raise ValueError(f"{', '.join(given)}: the joint-1 and torsion options apply to the horizontal plane only")
    out = []
    for where, k, K in (("shoulder", 2, args.K2), ("elbow", 3, args.K3)):
        if getattr(args, where) == "clamped":
            if K is not None:
                raise ValueError(f"--K{k} applies to a spring {where} only: add --{where} spring, or leave it out")
            out.append(Clamped())
        else:
            out.append(SpringHinge(K=100.0 if K is None else K))
    return tuple(out)


def _solve_vertical(args, joints):
    from modal import ArmParameters, solve_vertical_modes

    _check_angle("--theta2", args.theta2, 0.0, 180.0)
    _check_angle("--theta3", args.theta3, -180.0, 180.0)
    return solve_vertical_modes(ArmParameters.preset(args.preset), theta3=math.radians(args.theta3),
                                shoulder=joints[0], elbow=joints[1], n_modes=args.n)


def _vertical_table(m) -> str:
    lines = [f"{'mode':>4} {'f [Hz]':>12} {'omega [rad/s]':>14} {'tip w3(L3)':>12} {'tip u3(L3)':>12} "
             f"{'theta2_el':>10} {'theta3_el':>10}"]
    tip, t2, t3 = m.tip_displacement, m.theta2_elastic, m.theta3_elastic
    for j in range(m.n_modes):
        lines.append(f"{j + 1:>4} {m.frequencies_hz[j]:>12.6f} {m.omega[j]:>14.6f} {tip[j, 1]:>12.5f} "
                     f"{tip[j, 0]:>12.5f} {t2[j]:>10.5f} {t3[j]:>10.5f}")
    return "\n".join(lines)


def _vertical_record(args, m) -> dict:
    def jrec(j):
        return {"model": j.name, "K": j.K if j.name == "spring" else None}

    rec = {
        "configuration": {"plane": "vertical", "preset": args.preset, "shoulder": jrec(m.shoulder),
                          "elbow": jrec(m.elbow), "theta3": args.theta3},
        "n_modes": m.n_modes,
        "frequencies_hz": m.frequencies_hz.tolist(),
        "omega": m.omega.tolist(),
        "tip_displacement_axial": m.tip_displacement[:, 0].tolist(),
        "tip_displacement_normal": m.tip_displacement[:, 1].tolist(),
        "theta2_elastic": m.theta2_elastic.tolist(),
        "theta3_elastic": m.theta3_elastic.tolist(),
        "units": {"K": "N m/rad", "theta3": "deg", "frequencies_hz": "Hz", "omega": "rad/s",
                  "tip_displacement_axial": "m", "tip_displacement_normal": "m", "theta2_elastic": "rad",
                  "theta3_elastic": "rad", "x2": "m", "x3": "m", "w2": "m", "w3": "m", "u2": "m", "u3": "m"},
        "normalization": "in-plane kinetic-energy inner product, modal mass 1; shapes per unit modal coordinate",
    }
    if args.shapes:
        p = m.params
        x2, x3 = np.linspace(0.0, p.L2, args.shapes), np.linspace(0.0, p.L3, args.shapes)
        rec["shapes"] = {"x2": x2.tolist(), "x3": x3.tolist(), "w2": m.w2(x2).tolist(), "w3": m.w3(x3).tolist(),
                         "u2": m.u2(x2).tolist(), "u3": m.u3(x3).tolist()}
    return rec


def _solve(args):
    from modal import solve_modes

    params, joint = _config(args)
    _check_theta2("--theta2", args.theta2, args.joint)
    _check_angle("--theta3", args.theta3, -180.0, 180.0)
    return solve_modes(params, theta2=math.radians(args.theta2), theta3=math.radians(args.theta3), joint=joint,
                       n_modes=args.n, torsion=not args.no_torsion)


def _configuration_record(args, m) -> dict:
    j = m.joint
    return {"preset": args.preset, "joint": j.name, "K1": j.K1 if j.name == "pinned" else None,
            "root_twist": bool(j.name == "pinned" and j.root_twist), "theta2": args.theta2, "theta3": args.theta3,
            "torsion": m.torsion}


def _modes_record(args, m) -> dict:
    """The ``modes --json`` document: configuration fields with units, frequencies, shapes on request."""
    rec = {
        "configuration": _configuration_record(args, m),
        "n_modes": m.n_modes,
        "frequencies_hz": m.frequencies_hz.tolist(),
        "omega": m.omega.tolist(),
        "tip_deflection": m.tip_deflection.tolist(),
        "theta1": m.theta1.tolist(),
        "units": {"K1": "N m/rad", "theta2": "deg", "theta3": "deg", "frequencies_hz": "Hz", "omega": "rad/s",
                  "tip_deflection": "m", "theta1": "rad", "x2": "m", "x3": "m", "y2": "m", "y3": "m", "T2": "rad"},
        "normalization": "Eq. (37) modal mass 1 (kg m^2 units of the inner product); shapes per unit modal coordinate",
    }
    if args.shapes:
        p = m.params
        x2, x3 = np.linspace(0.0, p.L2, args.shapes), np.linspace(0.0, p.L3, args.shapes)
        rec["shapes"] = {"x2": x2.tolist(), "x3": x3.tolist(), "y2": m.phi(x2).tolist(), "y3": m.psi(x3).tolist(),
                         "T2": m.eta(x2).tolist()}
    return rec


# ------------------------------------------------------------------ commands
def cmd_modes(args) -> int:
    from .figures import _describe, plot_mode_shapes

    if args.shapes and not args.json:
        raise ValueError(f"--shapes = {args.shapes} is part of the --json output: add --json")
    joints = _vertical_joints(args)
    if joints is not None:
        return _cmd_modes_vertical(args, joints)
    m = _solve(args)
    if args.json:
        print(json.dumps(_modes_record(args, m), indent=1))
    else:
        print(f"Horizontal system modes ({args.preset} preset): {_describe(m)}")
        print("(shapes mass-normalized by Eq. (37); columns: tip deflection, joint angle, elbow twist)")
        print(_modes_table(m))
    path = plot_mode_shapes(m, Path(args.out) / f"modes_{args.joint}_t2_{args.theta2:g}_t3_{args.theta3:g}.png")
    print(f"wrote {path}", file=sys.stderr)
    return 0


def _cmd_modes_vertical(args, joints) -> int:
    from .figures import describe_vertical, plot_vertical_mode_shapes

    m = _solve_vertical(args, joints)
    if args.json:
        print(json.dumps(_vertical_record(args, m), indent=1))
    else:
        print(f"Vertical (in-plane) system modes ({args.preset} preset): {describe_vertical(m)}")
        print("(shapes mass-normalized; columns: tip displacement along n3 and e3, joint-2 and joint-3 deflections)")
        print(_vertical_table(m))
    tag = "_".join(j.name + (f"{j.K:g}" if j.name == "spring" else "") for j in joints)
    path = plot_vertical_mode_shapes(m, Path(args.out) / f"modes_vertical_{tag}_t3_{args.theta3:g}.png",
                                     theta2=math.radians(args.theta2))
    print(f"wrote {path}", file=sys.stderr)
    return 0


#: the vertical reference table's hub inertia: docs/model.md, "Vertical (in-plane) subsystem"
VERTICAL_TABLE_J2 = 0.0531035


def cmd_vertical_table(args) -> int:
    """The vertical reference table of docs/model.md: clamped/clamped and spring/spring K = 100."""
    import dataclasses

    from modal import ArmParameters, Clamped, SpringHinge, solve_vertical_modes

    p = ArmParameters.preset(args.preset)
    ps = dataclasses.replace(p, J2=args.J2)
    angles = [0.0, 30.0, 60.0, 90.0, 120.0]
    rows = []
    for th in angles:
        cc = solve_vertical_modes(p, theta3=math.radians(th), shoulder=Clamped(), elbow=Clamped(), n_modes=4)
        ss = solve_vertical_modes(ps, theta3=math.radians(th), shoulder=SpringHinge(K=args.K),
                                  elbow=SpringHinge(K=args.K), n_modes=4)
        rows.append((th, cc.frequencies_hz.tolist(), ss.frequencies_hz.tolist()))
    if args.json:
        print(json.dumps({"preset": args.preset, "J2_spring": args.J2, "K": args.K, "units": {"f": "Hz", "theta3": "deg",
                          "K": "N m/rad", "J2_spring": "kg m^2"},
                          "rows": [{"theta3": th, "clamped_clamped": cc, "spring_spring": ss} for th, cc, ss in rows]},
                         indent=1))
        return 0
    print(f"Vertical reference frequencies [Hz] ({args.preset} preset; spring/spring K2 = K3 = {args.K:g} N m/rad, "
          f"J2 = {args.J2:g} kg m^2, J3 = {p.J3:g})")
    print(f"{'theta3':>6} | {'c/c f1':>9} {'f2':>9} {'f3':>9} {'f4':>9} | {'s/s f1':>9} {'f2':>9} {'f3':>9} {'f4':>9}")
    for th, cc, ss in rows:
        print(f"{th:>6g} | " + " ".join(f"{f:>9.5f}" for f in cc) + " | " + " ".join(f"{f:>9.5f}" for f in ss))
    return 0


def _table_png_name(key: str) -> str:
    """``table4_K1=50`` -> ``table4_K1_50.png``."""
    return key.replace("=", "_") + ".png"


def cmd_tables(args) -> int:
    from modal import ArmParameters, solve_modes
    from modal.tables import paper_table_cases, reproduce_tables

    from .figures import plot_table

    params = ArmParameters.preset(args.preset)
    prog = _Progress("tables")
    tables = reproduce_tables(params, progress=prog)
    prog.finish()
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
        path = plot_table(table, Path(args.out) / _table_png_name(key), sweep_deg=sweep, sweep_hz=np.array(hz))
        prog(n_case + 1, len(cases))
        print(f"wrote {path}", file=sys.stderr)
    return 0


def cmd_calibrate(args) -> int:
    from modal import ArmParameters
    from modal.calibrate import calibrate, write_presets

    prog = _Progress("calibrate: modal solves")
    cal = calibrate(progress=prog)
    prog.finish()
    print(cal.report())
    same = cal.paper == ArmParameters.preset("paper") and cal.table1 == ArmParameters.preset("table1")
    print(f"\nshipped presets {'equal' if same else 'DIFFER FROM'} this calibration")
    if args.write is not None:
        print(f"wrote {write_presets(cal, args.write)}")
    return 0


def _sweep_angles(args) -> tuple[np.ndarray, list[float]]:
    """The sweep's angles [deg] and those the pinned joint refuses (skipped, with a note)."""
    if args.angle == "theta2":
        for opt, v in (("--start", args.start), ("--stop", args.stop)):
            _check_angle(opt, v, 0.0, 180.0)
        _check_angle("--theta3", args.theta3, -180.0, 180.0)
    else:
        for opt, v in (("--start", args.start), ("--stop", args.stop)):
            _check_angle(opt, v, -180.0, 180.0)
        _check_theta2("--theta2", args.theta2, args.joint)
    angles = np.linspace(args.start, args.stop, args.steps)
    skipped: list[float] = []
    if args.angle == "theta2" and args.joint == "pinned":
        keep = np.array([_pinned_admits(float(a)) for a in angles], dtype=bool)
        skipped = [float(a) for a in angles[~keep]]
        angles = angles[keep]
        if angles.size == 0:
            lo, hi = _pinned_theta2_range_deg()
            raise ValueError(f"--start = {args.start:g}, --stop = {args.stop:g} deg: every theta2 of the sweep is refused "
                             f"by the pinned-spring joint, which needs theta2 in [{lo!r}, {hi!r}] deg (sin(theta2) >= 0.001)")
    return angles, skipped


def _sweep_vertical(args, joints) -> int:
    """``sweep --plane vertical``: the in-plane frequencies against theta3 (theta2 does not enter)."""
    from modal import ArmParameters, solve_vertical_modes

    from .figures import describe_vertical, plot_frequency_sweep

    if args.angle != "theta3":
        raise ValueError(f"--angle = {args.angle}: the vertical (in-plane) modes do not depend on theta2 "
                         "(no gravity); sweep --angle theta3")
    for opt, v in (("--start", args.start), ("--stop", args.stop)):
        _check_angle(opt, v, -180.0, 180.0)
    _check_angle("--theta2", args.theta2, 0.0, 180.0)
    params = ArmParameters.preset(args.preset)
    angles = np.linspace(args.start, args.stop, args.steps)
    hz, failures, last = _sweep_points(angles, args.n, lambda deg, guess: solve_vertical_modes(
        params, theta3=math.radians(deg), shoulder=joints[0], elbow=joints[1], n_modes=args.n, guess=guess))

    def jrec(j):
        return {"model": j.name, "K": j.K if j.name == "spring" else None}

    if args.json:
        print(json.dumps({"plane": "vertical", "preset": args.preset, "shoulder": jrec(joints[0]),
                          "elbow": jrec(joints[1]), "theta3_deg": angles.tolist(),
                          "frequencies_hz": [[None if math.isnan(v) else v for v in row] for row in hz.tolist()],
                          "failed": [{"theta3_deg": a, "error": e} for a, e in failures],
                          "units": {"theta3_deg": "deg", "frequencies_hz": "Hz", "K": "N m/rad"}}))
    else:
        print(f"{'theta3 [deg]':>13} " + " ".join(f"{'f%d [Hz]' % (k + 1):>11}" for k in range(args.n)))
        for a, row in zip(angles, hz):
            cells = " ".join(f"{v:>11.5f}" for v in row) if np.all(np.isfinite(row)) else f"{'(failed)':>11}"
            print(f"{a:>13.3f} {cells}")
    for a, e in failures:
        print(f"flexarm: error at theta3 = {a:g} deg: {e}", file=sys.stderr)
    if last is not None:
        title = "Vertical (in-plane): " + describe_vertical(last).split(", theta3")[0] + f" ({args.preset} preset)"
        tag = "_".join(j.name + (f"{j.K:g}" if j.name == "spring" else "") for j in joints)
        path = plot_frequency_sweep(angles, hz, Path(args.out) / f"sweep_vertical_theta3_{tag}.png",
                                    xlabel="theta3 [deg]", title=title)
        print(f"wrote {path}", file=sys.stderr)
    if failures:
        print(f"flexarm: {len(failures)} of {angles.size} points failed; the others are above", file=sys.stderr)
        return 1
    return 0


def _sweep_points(angles, n: int, solve):
    """Solve ``solve(deg, guess)`` at every angle, each seeded with the previous point's frequencies.

    A point that fails is recorded and the sweep goes on. Returns the frequencies [Hz] (NaN where
    a point failed), the failures ``(deg, message)`` and the last mode set solved.
    """
    prog = _Progress("sweep")
    hz = np.full((angles.size, n), np.nan)
    failures: list[tuple[float, str]] = []
    guess, last = None, None
    for i, deg in enumerate(angles):
        try:
            m = solve(float(deg), guess)
        except (ValueError, ArithmeticError) as exc:  # keep every point computed so far and go on
            failures.append((float(deg), f"{type(exc).__name__}: {exc}"))
            guess = None
        else:
            hz[i] = m.frequencies_hz
            guess, last = m.omega, m
        prog(i + 1, angles.size)
    prog.finish()
    return hz, failures, last


def cmd_sweep(args) -> int:
    from modal import solve_modes

    from .figures import _describe, plot_frequency_sweep

    joints = _vertical_joints(args)
    if joints is not None:
        return _sweep_vertical(args, joints)
    params, joint = _config(args)
    angles, skipped = _sweep_angles(args)
    if skipped:
        lo, hi = _pinned_theta2_range_deg()
        shown = ", ".join(f"{a:g}" for a in skipped[:6]) + (", ..." if len(skipped) > 6 else "")
        print(f"flexarm: note: skipped theta2 = {shown} deg ({len(skipped)} of {len(skipped) + angles.size} points): "
              f"the pinned-spring joint needs theta2 in [{lo!r}, {hi!r}] deg (sin(theta2) >= 0.001)", file=sys.stderr)

    def solve(deg, guess):
        th2 = math.radians(deg) if args.angle == "theta2" else math.radians(args.theta2)
        th3 = math.radians(deg) if args.angle == "theta3" else math.radians(args.theta3)
        return solve_modes(params, theta2=th2, theta3=th3, joint=joint, n_modes=args.n, torsion=not args.no_torsion,
                           guess=guess)

    hz, failures, last = _sweep_points(angles, args.n, solve)
    if args.json:
        print(json.dumps({args.angle + "_deg": angles.tolist(),
                          "frequencies_hz": [[None if math.isnan(v) else v for v in row] for row in hz.tolist()],
                          "skipped_deg": skipped,
                          "failed": [{args.angle + "_deg": a, "error": e} for a, e in failures]}))
    else:
        print(f"{args.angle + ' [deg]':>13} " + " ".join(f"{'f%d [Hz]' % (k + 1):>11}" for k in range(args.n)))
        for a, row in zip(angles, hz):
            cells = " ".join(f"{v:>11.5f}" for v in row) if np.all(np.isfinite(row)) else f"{'(failed)':>11}"
            print(f"{a:>13.3f} {cells}")
    for a, e in failures:
        print(f"flexarm: error at {args.angle} = {a:g} deg: {e}", file=sys.stderr)
    if last is not None:
        title = _describe(last).split(", theta")[0] + f" ({args.preset} preset)"
        path = plot_frequency_sweep(angles, hz, Path(args.out) / f"sweep_{args.angle}_{args.joint}.png",
                                    xlabel=f"{args.angle} [deg]", title=title)
        print(f"wrote {path}", file=sys.stderr)
    if failures:
        print(f"flexarm: {len(failures)} of {angles.size} points failed; the others are above", file=sys.stderr)
        return 1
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
    except ImportError as exc:
        print(f"flexarm: the demo's FMU run is skipped: importing fmu failed: {type(exc).__name__}: {exc}",
              file=sys.stderr)
        return 1
    return int(fmu_cli.demo(out))


# ------------------------------------------------------------------ parser
def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``flexarm`` (angles in degrees at the command line).

    The options of ``fe-check`` and ``build-fmu`` are added by :func:`main` when one of them is
    the command, so that building the parser imports neither exudyn nor pythonfmu.

    Examples
    --------
    >>> ap = build_parser()
    >>> ap.parse_args(["modes", "--theta3", "45"]).theta3
    45.0
    """
    ap = argparse.ArgumentParser(
        prog="flexarm", formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Exact horizontal system modes of a two-link flexible arm: modes, the paper's tables, calibration,\n"
                    "sweeps, the FE check and the FMU build. Angles are in degrees; 'flexarm COMMAND --help' shows\n"
                    "each command's options and defaults.")
    ap.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")
    commands = {}

    def add(name, help_text):
        p = sub.add_parser(name, help=help_text, description=help_text[0].upper() + help_text[1:] + ".",
                           formatter_class=_HelpFormatter)
        commands[name] = p
        return p

    p = add("demo", "the main job on the default arm: modal tables and mode-shape PNGs, then the FMU built and simulated")
    p.add_argument("--out", default="out", help="folder for the figures and the FMU")
    p.set_defaults(func=cmd_demo)

    p = add("modes", "natural frequencies at one configuration, and a PNG of the mode shapes")
    _add_config(p, defaults=DEFAULT_CONFIG)
    p.add_argument("--json", action="store_true",
                   help="print a JSON document (configuration with units, frequencies) instead of the table")
    p.add_argument("--shapes", type=_int_at_least(2), default=0, metavar="N",
                   help="with --json: add the mode shapes y2, y3, T2 at N evenly spaced points per link (0: none)")
    _add_vertical(p)
    p.add_argument("--out", default="out", help="folder for the PNG")
    p.set_defaults(func=cmd_modes)

    p = add("vertical-table", "the vertical (in-plane) reference table of docs/model.md: clamped/clamped and "
                              "spring/spring frequencies at theta3 = 0..120 deg")
    p.add_argument("--preset", default="paper", help="parameter preset")
    p.add_argument("--J2", type=_finite_float, default=VERTICAL_TABLE_J2,
                   help="shoulder hub inertia of the spring/spring columns [kg m^2] (the table's; the "
                        "ArmParameters default is 0.0531)")
    p.add_argument("--K", type=_finite_float, default=100.0, help="K2 = K3 of the spring/spring columns [N m/rad]")
    p.add_argument("--json", action="store_true", help="print the table as JSON")
    p.set_defaults(func=cmd_vertical_table)

    p = add("tables", "the paper's Tables 2-4 beside the model with percent errors, and PNGs of f1..f3 against theta3")
    p.add_argument("--preset", default="paper", help="parameter preset")
    p.add_argument("--json", action="store_true", help="print the tables as JSON instead of text")
    p.add_argument("--out", default="out", help="folder for the PNGs")
    p.set_defaults(func=cmd_tables)

    p = add("calibrate", "derive the 'paper' preset's Jc0, Jc_sin2 and J1 from the published tables and print the fit")
    p.add_argument("--write", metavar="PATH", default=None,
                   help="also write the presets JSON to PATH (in a source checkout: modal/data/presets.json); "
                        "by default nothing is written")
    p.set_defaults(func=cmd_calibrate)

    p = add("sweep", "natural frequencies against theta3 or theta2, as a table and a PNG")
    _add_config(p, defaults=DEFAULT_CONFIG)
    p.add_argument("--angle", choices=("theta3", "theta2"), default="theta3",
                   help="the angle swept; the other stays at its --theta2/--theta3 value")
    p.add_argument("--start", type=_finite_float, default=0.0, help="first angle [deg]")
    p.add_argument("--stop", type=_finite_float, default=180.0, help="last angle [deg]")
    p.add_argument("--steps", type=_int_at_least(1), default=181, help="number of angles from --start to --stop")
    p.add_argument("--json", action="store_true", help="print the sweep as JSON instead of a table")
    _add_vertical(p)
    p.add_argument("--out", default="out", help="folder for the PNG")
    p.set_defaults(func=cmd_sweep)

    for name, (module, help_text) in PLUGINS.items():
        p = add(name, help_text)
        p.set_defaults(module=module, func=None)
    ap.set_defaults(_commands=commands)
    return ap


def _load_plugin(ap: argparse.ArgumentParser, name: str) -> int:
    """Import command ``name``'s module and add its options; 0, or 2 with the real import error shown."""
    module, _ = PLUGINS[name]
    sub = ap.get_default("_commands")[name]
    try:
        mod = __import__(module, fromlist=["add_arguments", "run"])
    except ImportError as exc:
        print(f"flexarm: {name} is unavailable: importing {module} failed with\n"
              f"  {type(exc).__name__}: {exc}", file=sys.stderr)
        return 2
    mod.add_arguments(sub)
    run = mod.run
    if name == "fe-check":
        sub.set_defaults(func=lambda a: run(a, progress=_Progress("fe-check")))
    else:
        sub.set_defaults(func=run)
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``flexarm`` console script.

    Returns
    -------
    int
        0 on success, 1 when the command ran but something failed (reported), 2 for bad input.
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    ap = build_parser()
    command = next((a for a in argv if not a.startswith("-")), None)
    if command in PLUGINS:
        rc = _load_plugin(ap, command)
        if rc:
            return rc
    try:
        args = ap.parse_args(argv)
        try:
            return int(args.func(args) or 0)
        except (ValueError, TypeError) as exc:
            print(f"flexarm: error: {exc}", file=sys.stderr)
            return 2
    except BrokenPipeError:
        # the reader went away (e.g. `flexarm modes | head -2`): stop quietly, and keep the
        # interpreter's final flush from raising again
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
        except (OSError, ValueError, AttributeError):
            pass
        return 1


if __name__ == "__main__":
    sys.exit(main())
