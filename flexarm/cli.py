"""The ``flexarm`` command line: modes, paper tables, calibration, sweeps, FE check, FMU build, demo.

Angles are degrees here (and only here); ``modal`` takes radians. Commands whose package needs
heavy or optional libraries (``fe-check``: exudyn; ``build-fmu``: pythonfmu, fmpy) are imported only
when they run, so every other command, and ``--help``, works without them.
"""

from __future__ import annotations

import argparse
import contextlib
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


#: The largest --gravity [m/s^2] (modal's MAX_GRAVITY; the solvers accept 0 < g <= 100).
MAX_GRAVITY = 100.0


def _gravity_value(text: str) -> float:
    """``--gravity``: a finite number of m/s^2 in [0, MAX_GRAVITY] (0: off)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number (m/s^2)") from None
    if not (math.isfinite(value) and 0.0 <= value <= MAX_GRAVITY):
        raise argparse.ArgumentTypeError(f"{text} m/s^2 is out of range: it must lie in [0, {MAX_GRAVITY:g}] m/s^2 "
                                         "(0: no gravity)")
    return value


def _gravity(args) -> float:
    """The ``--gravity`` of ``args`` [m/s^2] (0 when the command has no such option)."""
    return float(getattr(args, "gravity", 0.0) or 0.0)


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
                        "theta2 only sets the drawing unless --gravity is given; --joint is not used)")
    for k, where in ((2, "shoulder"), (3, "elbow")):
        p.add_argument(f"--{where}", choices=("clamped", "spring"), default="clamped",
                       help=f"vertical plane: joint-{k} ({where}) model, clamped or a spring hinge with K{k}")
        p.add_argument(f"--K{k}", type=_finite_float, default=None,
                       help=f"vertical plane, spring {where} only: servo gain K{k} [N m/rad] (default 100)")


def _add_gravity(p: argparse.ArgumentParser) -> None:
    p.add_argument("--gravity", type=_gravity_value, default=0.0, metavar="G",
                   help="gravitational acceleration [m/s^2], 0..100 (default 0: off, the model without gravity); "
                        "above 0 the modes about the exact static sag, beside the gravity-off ones (theta2 from the "
                        "upward vertical; --shoulder/--elbow then also set the horizontal plane's servo turns)")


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


def _planar_joints(args) -> tuple:
    """Joints 2 and 3 from --shoulder/--elbow/--K2/--K3: Clamped() or SpringHinge(K) (K default 100)."""
    from modal import Clamped, SpringHinge

    out = []
    for where, k, K in (("shoulder", 2, args.K2), ("elbow", 3, args.K3)):
        if getattr(args, where) == "clamped":
            if K is not None:
                raise ValueError(f"--K{k} applies to a spring {where} only: add --{where} spring, or leave it out")
            out.append(Clamped())
        else:
            out.append(SpringHinge(K=100.0 if K is None else K))
    return tuple(out)


def _vertical_joints(args):
    """The vertical plane's joints 2 and 3, or None for the horizontal plane (options checked for the plane)."""
    g = _gravity(args)
    if getattr(args, "plane", "horizontal") != "vertical":
        if g > 0.0:
            if args.no_torsion:
                raise ValueError(f"--gravity = {g:g} m/s^2 and --no-torsion cannot be combined on the horizontal "
                                 "plane: gravity's in-plane moment couples link 2's bending with its twist, so the "
                                 "modes about the sag need torsion (leave out --no-torsion, or --gravity)")
            return None
        given = [o for o, v in (("--K2", args.K2), ("--K3", args.K3)) if v is not None]
        given += [o for o, v in (("--shoulder", args.shoulder), ("--elbow", args.elbow)) if v != "clamped"]
        if given:
            raise ValueError(f"{', '.join(given)}: the joint-2/3 options apply to --plane vertical only, or to the "
                             "horizontal plane with --gravity (the servo joints' static turns)")
        return None
    given = [o for o, v in (("--K1", args.K1), ("--root-twist", args.root_twist), ("--no-torsion", args.no_torsion))
             if v not in (None, False)]
    if given:
        raise ValueError(f"{', '.join(given)}: the joint-1 and torsion options apply to the horizontal plane only")
    return _planar_joints(args)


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


# ------------------------------------------------------------------ gravity (--gravity G > 0)
#: Units of the sag's fields in the JSON documents.
SAG_UNITS = {"gravity": "m/s^2", "frequencies_hz_no_gravity": "Hz", "shift_pct": "%", "elbow_turn": "deg",
             "tip_turn": "deg", "tip_drop": "m", "theta2_static": "deg", "theta3_static": "deg"}


def _shift_pct(hz: np.ndarray, hz0: np.ndarray) -> np.ndarray:
    """``100 (f / f0 - 1)`` [%], NaN where the gravity-off frequency is 0 (a rigid mode) or missing."""
    hz, hz0 = np.asarray(hz, dtype=float), np.asarray(hz0, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(hz0 > 0.0, 100.0 * (hz / hz0 - 1.0), np.nan)


def _nan_to_none(values) -> list:
    """A (nested) list with NaN as None, for JSON."""
    arr = np.asarray(values, dtype=float)
    if arr.ndim == 0:
        return None if math.isnan(float(arr)) else float(arr)
    return [_nan_to_none(v) for v in arr]


def _sag_record(st) -> dict:
    """The static sag of a :class:`modal.gravity.SaggedState` in the CLI's units (degrees, metres)."""
    return {"elbow_turn": math.degrees(st.elbow_turn), "tip_turn": math.degrees(st.tip_turn), "tip_drop": st.tip_drop,
            "theta2_static": math.degrees(st.theta2_static), "theta3_static": math.degrees(st.theta3_static)}


def _sag_text(st, g: float, joints) -> str:
    text = (f"static sag under g = {g:g} m/s^2: elbow turn {math.degrees(st.elbow_turn):+.4f} deg, tip turn "
            f"{math.degrees(st.tip_turn):+.4f} deg (tangent turns from the upward vertical, positive: down for a link reaching along +x), tip drop {1e3 * st.tip_drop:.3f} mm")
    if any(j.name == "spring" for j in joints):
        text += (f"; the servo joints turn: static theta2 = {math.degrees(st.theta2_static):.4f} deg, theta3 = "
                 f"{math.degrees(st.theta3_static):.4f} deg")
    return text


def _jrec(j) -> dict:
    return {"model": j.name, "K": j.K if j.name == "spring" else None}


def _joints_text(joints) -> str:
    """``shoulder clamped, elbow spring K3 = 50 N m/rad``."""
    return ", ".join(f"{where} " + (f"spring K{k} = {j.K:g} N m/rad" if j.name == "spring" else "clamped")
                     for where, k, j in (("shoulder", 2, joints[0]), ("elbow", 3, joints[1])))


def _joints_tag(joints) -> str:
    return "_".join(j.name + (f"{j.K:g}" if j.name == "spring" else "") for j in joints)


def _gravity_columns(hz, hz0) -> tuple[str, list[str]]:
    """Header cells and per-mode cells: f, f at g = 0, shift %."""
    head = f"{'f [Hz]':>12} {'f g=0 [Hz]':>12} {'shift [%]':>10}"
    shift = _shift_pct(hz, hz0)
    cells = [f"{f:>12.6f} {f0:>12.6f} " + (f"{s:>+10.4f}" if math.isfinite(s) else f"{'-':>10}")
             for f, f0, s in zip(hz, hz0, shift)]
    return head, cells


@contextlib.contextmanager
def _in_degrees(args):
    """Re-raise a solver's ValueError with the configuration as given (degrees, m/s^2) in front of it."""
    try:
        yield
    except ValueError as exc:
        raise ValueError(f"--theta2 = {args.theta2:g} deg, --theta3 = {args.theta3:g} deg, --gravity = "
                         f"{_gravity(args):g} m/s^2: {exc}") from None


def _solve_horizontal_gravity(args):
    """The horizontal modes about the sag and the gravity-off ones at the commanded angles, and joints 2, 3."""
    from modal import solve_modes

    params, joint = _config(args)
    _check_theta2("--theta2", args.theta2, args.joint)
    _check_angle("--theta3", args.theta3, -180.0, 180.0)
    joints = _planar_joints(args)
    kw = dict(theta2=math.radians(args.theta2), theta3=math.radians(args.theta3), joint=joint, n_modes=args.n)
    with _in_degrees(args):
        m = solve_modes(params, **kw, gravity=_gravity(args), sag=True, shoulder=joints[0], elbow=joints[1])
    m0 = solve_modes(params, **kw)
    if joint.name == "pinned" and not joint.root_twist:
        print("flexarm: note: with gravity the pinned joint's complete kinematics is --root-twist (theta1 also "
              "twists link 2)", file=sys.stderr)
    return m, m0, joints


def _cmd_modes_gravity(args) -> int:
    """``modes --gravity G`` on the horizontal plane: the modes about the exact static sag."""
    from . import figures

    g = _gravity(args)
    m, m0, joints = _solve_horizontal_gravity(args)
    st = m.equation.sagged
    if args.json:
        rec = _modes_record(args, m)
        rec["configuration"].update(gravity=g, shoulder=_jrec(joints[0]), elbow=_jrec(joints[1]))
        rec["frequencies_hz_no_gravity"] = m0.frequencies_hz.tolist()
        rec["shift_pct"] = _nan_to_none(_shift_pct(m.frequencies_hz, m0.frequencies_hz))
        rec["sag"] = _sag_record(st)
        rec["units"].update(SAG_UNITS, K="N m/rad")
        rec["normalization"] += "; the modes about the static sag (gravity's preload, moment coupling and curvature)"
        print(json.dumps(rec, indent=1))
    else:
        print(f"Horizontal system modes ({args.preset} preset) with gravity g = {g:g} m/s^2 about the exact static "
              f"sag: {figures._describe(m0)}; {_joints_text(joints)}")
        print(_sag_text(st, g, joints))
        print("(shapes mass-normalized by Eq. (37); f g=0: the same arm without gravity at the commanded angles)")
        head, cells = _gravity_columns(m.frequencies_hz, m0.frequencies_hz)
        print(f"{'mode':>4} {head} {'omega [rad/s]':>14} {'tip y3(L3)':>12} {'theta1':>10} {'T2(L2)':>10}")
        tip, th1, tw = m.tip_deflection, m.theta1, m.eta([m.params.L2])[:, 0]
        for j in range(m.n_modes):
            print(f"{j + 1:>4} {cells[j]} {m.omega[j]:>14.6f} {tip[j]:>12.5f} {th1[j]:>10.5f} {tw[j]:>10.5f}")
    path = figures.plot_mode_shapes(m, Path(args.out) / f"modes_{args.joint}_t2_{args.theta2:g}_t3_{args.theta3:g}"
                                                       f"_g_{g:g}.png", note=f"gravity g = {g:g} m/s^2 (about the static sag)")
    print(f"wrote {path}", file=sys.stderr)
    return 0


def _solve_vertical_gravity(args, joints):
    """The in-plane modes about the sag and the gravity-off ones (same joints, commanded theta3)."""
    from modal import ArmParameters, solve_vertical_modes

    _check_angle("--theta2", args.theta2, 0.0, 180.0)
    _check_angle("--theta3", args.theta3, -180.0, 180.0)
    params = ArmParameters.preset(args.preset)
    kw = dict(theta3=math.radians(args.theta3), shoulder=joints[0], elbow=joints[1], n_modes=args.n)
    with _in_degrees(args):
        m = solve_vertical_modes(params, **kw, gravity=_gravity(args), theta2=math.radians(args.theta2), sag=True)
    return m, solve_vertical_modes(params, **kw)


def _cmd_modes_vertical_gravity(args, joints) -> int:
    """``modes --plane vertical --gravity G``: the in-plane modes about the exact static sag."""
    from . import figures
    from .figures import describe_vertical

    g = _gravity(args)
    m, m0 = _solve_vertical_gravity(args, joints)
    st = m.equation.sagged
    p = m.params
    tip = m.fields(3, [p.L3])[:, :, 0]             # (u, w, psi) at the tip, link 3's sagged frame
    if args.json:
        rec = {
            "configuration": {"plane": "vertical", "preset": args.preset, "shoulder": _jrec(joints[0]),
                              "elbow": _jrec(joints[1]), "theta2": args.theta2, "theta3": args.theta3, "gravity": g},
            "n_modes": m.n_modes,
            "frequencies_hz": m.frequencies_hz.tolist(),
            "omega": m.omega.tolist(),
            "frequencies_hz_no_gravity": m0.frequencies_hz.tolist(),
            "shift_pct": _nan_to_none(_shift_pct(m.frequencies_hz, m0.frequencies_hz)),
            "sag": _sag_record(st),
            "tip_displacement_axial": tip[:, 0].tolist(),
            "tip_displacement_normal": tip[:, 1].tolist(),
            "units": {"K": "N m/rad", "theta2": "deg", "theta3": "deg", "frequencies_hz": "Hz", "omega": "rad/s",
                      "tip_displacement_axial": "m", "tip_displacement_normal": "m", "x2": "m", "x3": "m",
                      "u2": "m", "w2": "m", "psi2": "rad", "u3": "m", "w3": "m", "psi3": "rad", **SAG_UNITS},
            "normalization": "in-plane kinetic-energy inner product, modal mass 1; shapes per unit modal coordinate, "
                             "u along and w normal to each link's sagged tangent (t0 = (sin theta, cos theta), "
                             "n0 = (cos theta, -sin theta) in (x outward, z up)), psi the section's rotation",
        }
        if args.shapes:
            x2, x3 = np.linspace(0.0, p.L2, args.shapes), np.linspace(0.0, p.L3, args.shapes)
            f2, f3 = m.fields(2, x2), m.fields(3, x3)
            rec["shapes"] = {"x2": x2.tolist(), "x3": x3.tolist(),
                             "u2": f2[:, 0].tolist(), "w2": f2[:, 1].tolist(), "psi2": f2[:, 2].tolist(),
                             "u3": f3[:, 0].tolist(), "w3": f3[:, 1].tolist(), "psi3": f3[:, 2].tolist()}
        print(json.dumps(rec, indent=1))
    else:
        print(f"Vertical (in-plane) system modes ({args.preset} preset) with gravity g = {g:g} m/s^2 about the exact "
              f"static sag: {describe_vertical(m0)}, theta2 = {args.theta2:g} deg")
        print(_sag_text(st, g, joints))
        print("(shapes mass-normalized; tip displacement along link 3's sagged normal and tangent; f g=0: the same "
              "arm without gravity)")
        head, cells = _gravity_columns(m.frequencies_hz, m0.frequencies_hz)
        print(f"{'mode':>4} {head} {'omega [rad/s]':>14} {'tip w3(L3)':>12} {'tip u3(L3)':>12}")
        for j in range(m.n_modes):
            print(f"{j + 1:>4} {cells[j]} {m.omega[j]:>14.6f} {tip[j, 1]:>12.5f} {tip[j, 0]:>12.5f}")
    title = (f"Vertical (in-plane) modes about the static sag, g = {g:g} m/s^2:\n{describe_vertical(m0)}, "
             f"theta2 = {args.theta2:g} deg")
    name = f"modes_vertical_{_joints_tag(joints)}_t2_{args.theta2:g}_t3_{args.theta3:g}_g_{g:g}.png"
    path = figures.plot_vertical_sag_modes(m, Path(args.out) / name, title=title)
    print(f"wrote {path}", file=sys.stderr)
    return 0


def _plot_sweep_gravity(angles, hz, hz0, path: Path, *, xlabel: str, title: str) -> Path:
    """Frequencies against the swept angle with gravity (solid) and without (dashed, same colour)."""
    from .figures import _plain_log_ticks, _pyplot, _save

    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    for k in range(hz.shape[1]):
        ax.plot(angles, hz[:, k], color=f"C{k % 10}", label=f"f{k + 1}")
        ax.plot(angles, hz0[:, k], "--", color=f"C{k % 10}", lw=1, label="without gravity" if k == 0 else None)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("Hz")
    ax.set_yscale("log")
    _plain_log_ticks(ax.yaxis)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    ax.set_title(title, fontsize=9)
    return _save(fig, path)


def _sweep_gravity(args, joints, *, plane: str) -> int:
    """``sweep --gravity G``: the frequencies about the sag against theta3 or theta2, and the gravity-off ones."""
    from modal import ArmParameters, solve_modes, solve_vertical_modes

    from .figures import _describe, describe_vertical

    g = _gravity(args)
    skipped: list[float] = []
    if plane == "horizontal":
        params, joint = _config(args)
        angles, skipped = _sweep_angles(args)
        _note_skipped(skipped, angles.size)
    else:
        params = ArmParameters.preset(args.preset)
        lo, hi = (0.0, 180.0) if args.angle == "theta2" else (-180.0, 180.0)
        for opt, v in (("--start", args.start), ("--stop", args.stop)):
            _check_angle(opt, v, lo, hi)
        _check_angle("--theta2", args.theta2, 0.0, 180.0)
        _check_angle("--theta3", args.theta3, -180.0, 180.0)
        angles = np.linspace(args.start, args.stop, args.steps)
    sags: dict[float, object] = {}

    def solve(deg, guess, with_gravity):
        th2 = math.radians(deg) if args.angle == "theta2" else math.radians(args.theta2)
        th3 = math.radians(deg) if args.angle == "theta3" else math.radians(args.theta3)
        if plane == "horizontal":
            kw = dict(theta2=th2, theta3=th3, joint=joint, n_modes=args.n, guess=guess)
            m = (solve_modes(params, **kw, gravity=g, sag=True, shoulder=joints[0], elbow=joints[1]) if with_gravity
                 else solve_modes(params, **kw))
        else:
            kw = dict(theta3=th3, shoulder=joints[0], elbow=joints[1], n_modes=args.n)
            m = (solve_vertical_modes(params, **kw, gravity=g, theta2=th2, sag=True) if with_gravity
                 else solve_vertical_modes(params, **kw, guess=guess))
        if with_gravity:
            sags[deg] = m.equation.sagged
        return m

    hz, failures, last = _sweep_points(angles, args.n, lambda deg, guess: solve(deg, guess, True))
    hz0, failures0, last0 = _sweep_points(angles, args.n, lambda deg, guess: solve(deg, guess, False))
    key = args.angle + "_deg"
    drop = [sags[float(a)].tip_drop if float(a) in sags else None for a in angles]
    turn = [math.degrees(sags[float(a)].elbow_turn) if float(a) in sags else None for a in angles]
    if args.json:
        doc = ({key: angles.tolist()} if plane == "horizontal" else
               {"plane": "vertical", "preset": args.preset, "shoulder": _jrec(joints[0]), "elbow": _jrec(joints[1]),
                key: angles.tolist()})
        doc.update({
            "gravity": g,
            "frequencies_hz": _nan_to_none(hz),
            "frequencies_hz_no_gravity": _nan_to_none(hz0),
            "shift_pct": _nan_to_none(_shift_pct(hz, hz0)),
            "tip_drop": drop, "elbow_turn": turn,
            "skipped_deg": skipped,
            "failed": [{key: a, "gravity": g, "error": e} for a, e in failures]
                      + [{key: a, "gravity": 0.0, "error": e} for a, e in failures0],
            "units": {key: "deg", "frequencies_hz": "Hz", "K": "N m/rad", **SAG_UNITS},
        })
        print(json.dumps(doc))
    else:
        n = args.n
        print(f"{args.angle + ' [deg]':>13} " + " ".join(f"{'f%d [Hz]' % (k + 1):>11}" for k in range(n)) + " "
              + " ".join(f"{'f%d g=0' % (k + 1):>11}" for k in range(n)) + f" {'drop [mm]':>10}")
        for a, row, row0, dr in zip(angles, hz, hz0, drop):
            failed = " ".join([f"{'(failed)':>11}"] + [" " * 11] * (n - 1))
            cells = " ".join(f"{v:>11.5f}" for v in row) if np.all(np.isfinite(row)) else failed
            cells0 = " ".join(f"{v:>11.5f}" for v in row0) if np.all(np.isfinite(row0)) else failed
            print(f"{a:>13.3f} {cells} {cells0} " + (f"{1e3 * dr:>10.3f}" if dr is not None else f"{'-':>10}"))
    for a, e in failures:
        print(f"flexarm: error at {args.angle} = {a:g} deg with gravity g = {g:g} m/s^2 (point skipped): {e}",
              file=sys.stderr)
    for a, e in failures0:
        print(f"flexarm: error at {args.angle} = {a:g} deg without gravity: {e}", file=sys.stderr)
    if last0 is not None:
        if plane == "horizontal":
            title = _describe(last0).split(", theta")[0]
            name = f"sweep_{args.angle}_{args.joint}_g_{g:g}.png"
        else:
            title = "Vertical (in-plane): " + describe_vertical(last0).split(", theta3")[0]
            name = f"sweep_vertical_{args.angle}_{_joints_tag(joints)}_g_{g:g}.png"
        fixed = f"theta3 = {args.theta3:g}" if args.angle == "theta2" else f"theta2 = {args.theta2:g}"
        title += f", {fixed} deg\n({args.preset} preset) g = {g:g} m/s^2 about the sag (solid), without gravity (dashed)"
        path = _plot_sweep_gravity(angles, hz, hz0, Path(args.out) / name, xlabel=f"{args.angle} [deg]", title=title)
        print(f"wrote {path}", file=sys.stderr)
    bad = len({a for a, _ in failures} | {a for a, _ in failures0})
    if bad:
        print(f"flexarm: {bad} of {angles.size} points failed; the others are above", file=sys.stderr)
        return 1
    return 0


# ------------------------------------------------------------------ commands
def cmd_modes(args) -> int:
    from .figures import _describe, plot_mode_shapes

    if args.shapes and not args.json:
        raise ValueError(f"--shapes = {args.shapes} is part of the --json output: add --json")
    joints = _vertical_joints(args)
    if joints is not None:
        return _cmd_modes_vertical(args, joints)
    if _gravity(args) > 0.0:
        return _cmd_modes_gravity(args)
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

    if _gravity(args) > 0.0:
        return _cmd_modes_vertical_gravity(args, joints)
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
    from modal.calibrate import CALIBRATION_RTOL, calibrate, write_presets

    prog = _Progress("calibrate: modal solves")
    cal = calibrate(progress=prog)
    prog.finish()
    print(cal.report())
    same = cal.agrees_with_presets()
    print(f"\nshipped presets {'equal' if same else 'DIFFER FROM'} this calibration (to the fits' precision, "
          f"{CALIBRATION_RTOL:g} relative)")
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


def _note_skipped(skipped: list[float], n_kept: int) -> None:
    """The note on stderr for the theta2 the pinned joint refuses (nothing when none was skipped)."""
    if skipped:
        lo, hi = _pinned_theta2_range_deg()
        shown = ", ".join(f"{a:g}" for a in skipped[:6]) + (", ..." if len(skipped) > 6 else "")
        print(f"flexarm: note: skipped theta2 = {shown} deg ({len(skipped)} of {len(skipped) + n_kept} points): "
              f"the pinned-spring joint needs theta2 in [{lo!r}, {hi!r}] deg (sin(theta2) >= 0.001)", file=sys.stderr)


def _sweep_vertical(args, joints) -> int:
    """``sweep --plane vertical``: the in-plane frequencies against theta3 (theta2 does not enter)."""
    from modal import ArmParameters, solve_vertical_modes

    from .figures import describe_vertical, plot_frequency_sweep

    if _gravity(args) > 0.0:
        return _sweep_gravity(args, joints, plane="vertical")
    if args.angle != "theta3":
        raise ValueError(f"--angle = {args.angle}: the vertical (in-plane) modes do not depend on theta2 "
                         "(no gravity); sweep --angle theta3, or add --gravity G")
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
    if _gravity(args) > 0.0:
        return _sweep_gravity(args, _planar_joints(args), plane="horizontal")
    params, joint = _config(args)
    angles, skipped = _sweep_angles(args)
    _note_skipped(skipped, angles.size)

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
    _add_gravity(p)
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
    _add_gravity(p)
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
