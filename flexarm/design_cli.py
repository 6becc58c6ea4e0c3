"""``flexarm linearize``, ``flexarm bode`` and ``flexarm map``: the controls engineer's and the design study's commands.

Loaded by :mod:`flexarm.cli` as plugin commands (``add_arguments(parser)`` and ``run(args)`` per
command, selected by ``args.design_command``). Angles are degrees here.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

__all__ = ["add_arguments", "run", "plot_bode", "plot_map", "plot_campbell"]


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _model(args):
    from modal.response import ModalModel

    from .cli import _solve

    if not (0.0 <= args.damping <= 10.0):
        raise ValueError(f"--damping = {args.damping:g} is out of range: it must lie in [0, 10]")
    m = _solve(args)
    return m, ModalModel(m, damping_ratio=args.damping, static_correction=not args.no_static_correction)


def plot_bode(resp, pairs, path, *, title: str = "", fe_points=None) -> Path:
    """Magnitude and phase of the (output, input) ``pairs`` of a :class:`modal.linear.FrequencyResponse` as a PNG.

    ``fe_points``: an FE response at a few frequencies (:func:`fe_reference.harmonic.fe_frequency_response`),
    drawn as markers over the pairs it has; its phase is put on the branch of the unwrapped line.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from modal.linear import FrequencyResponse
    >>> r = FrequencyResponse(np.array([1.0, 2.0]), np.ones((2, 1, 1), complex), ("tip_deflection",), ("tau1",))
    >>> with tempfile.TemporaryDirectory() as d:
    ...     plot_bode(r, [("tip_deflection", "tau1")], pathlib.Path(d) / "b.png").name
    'b.png'
    """
    from modal.linear import INPUT_UNITS, OUTPUT_UNITS

    plt = _pyplot()
    fig, axes = plt.subplots(2, len(pairs), figsize=(4.2 * len(pairs), 5.6), sharex=True, squeeze=False)
    for c, (o, i) in enumerate(pairs):
        axes[0, c].loglog(resp.f_hz, resp.magnitude(o, i), lw=1.2)
        axes[0, c].set_title(f"{o} / {i}", fontsize=9)
        axes[0, c].set_ylabel(f"[{OUTPUT_UNITS[o]} / {INPUT_UNITS[i]}]")
        axes[1, c].semilogx(resp.f_hz, resp.phase_deg(o, i), lw=1.2)
        if fe_points is not None and o in fe_points.output_names and i in fe_points.input_names:
            h = fe_points.response(o, i)
            axes[0, c].loglog(fe_points.f_hz, np.abs(h), "o", mfc="none", color="C3", ms=6,
                              label=f"FE, {fe_points.elements_per_link} el/link")
            axes[1, c].semilogx(fe_points.f_hz, _phase_on_branch(resp, o, i, fe_points.f_hz, h), "o", mfc="none",
                                color="C3", ms=6)
            axes[0, c].legend(fontsize=7)
        axes[1, c].set_ylabel("phase [deg]")
        axes[1, c].set_xlabel("frequency [Hz]")
        for ax in axes[:, c]:
            ax.grid(True, which="both", alpha=0.3)
    if title:
        fig.suptitle(title, fontsize=9)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _phase_on_branch(resp, o, i, f, h) -> np.ndarray:
    """Phases [deg] of the complex values ``h`` at ``f``, on the branch of ``resp``'s unwrapped phase there."""
    base = np.interp(np.log(f), np.log(np.maximum(resp.f_hz, 1e-300)), np.radians(resp.phase_deg(o, i)))
    return np.degrees(base + np.angle(h * np.exp(-1j * base)))


def _fe_frequencies(args) -> np.ndarray | None:
    if args.fe is not None and args.fe_freqs is not None:
        raise ValueError("--fe and --fe-freqs are not allowed together: give the number of FE frequencies or the list")
    if args.fe is not None:
        if not 1 <= args.fe <= 200:
            raise ValueError(f"--fe = {args.fe} is out of range: it must be an integer in [1, 200]")
        return np.geomspace(args.fmin, args.fmax, args.fe)
    if args.fe_freqs is None:
        return None
    try:
        f = np.array([float(t) for t in args.fe_freqs.split(",") if t.strip()])
    except ValueError:
        raise ValueError(f"--fe-freqs = {args.fe_freqs!r} is not allowed: it must be comma-separated frequencies "
                         "[Hz], e.g. 0.5,2,7") from None
    if f.size == 0 or f.size > 200 or not np.all(np.isfinite(f) & (f > 0.0)):
        raise ValueError(f"--fe-freqs = {args.fe_freqs!r} is out of range: 1..200 finite frequencies > 0 Hz")
    return np.sort(f)


def _fe_overlay(args, m, f_fe, pairs):
    """The FE response at ``f_fe`` (exudyn imported here) and the printed comparison table."""
    from modal.linear import frequency_response

    from fe_reference.harmonic import fe_frequency_response

    from .cli import _config

    if not 2 <= args.fe_elements <= 512:
        raise ValueError(f"--fe-elements = {args.fe_elements} is out of range: it must be an integer in [2, 512]")
    params, joint = _config(args)
    fe = fe_frequency_response(params, f_fe, theta2=m.theta2, theta3=m.theta3, joint=joint,
                               damping_ratio=args.damping, torsion=not args.no_torsion,
                               elements_per_link=args.fe_elements)
    _, model = _model(args)
    an = frequency_response(model, f_fe)
    print(f"FE (exudyn, {fe.elements_per_link} elements per link, {fe.n_dof} horizontal DOFs, all {fe.n_mass_modes} "
          f"modes with mass damped at zeta = {args.damping:g}, the massless ones static): f1..f3 = "
          + ", ".join(f"{x:.5g}" for x in fe.mode_frequencies_hz[:3]) + " Hz")
    if joint.name == "pinned" and abs(m.theta2 - math.pi / 2) > 1e-12 and not joint.root_twist:
        print("  note: the FE model has the complete root kinematics; compare with --root-twist at theta2 != 90 deg")
    for o, i in pairs:
        if o not in fe.output_names or i not in fe.input_names:
            print(f"  {o}/{i}: no FE value (FE outputs {', '.join(fe.output_names)}; inputs {', '.join(fe.input_names)})")
            continue
        a, h = an.response(o, i), fe.response(o, i)
        print(f"  {o}/{i}")
        print(f"  {'f [Hz]':>10} {'|H| analytic':>14} {'|H| FE':>14} {'|FE - an|/|an|':>15} {'phase FE - an [deg]':>20}")
        for k in range(f_fe.size):
            rel = abs(h[k] - a[k]) / abs(a[k]) if a[k] != 0 else float("nan")
            dph = math.degrees(np.angle(h[k] / a[k])) if a[k] != 0 else float("nan")
            print(f"  {f_fe[k]:>10.4g} {abs(a[k]):>14.6g} {abs(h[k]):>14.6g} {rel:>15.2e} {dph:>20.4f}")
    return fe


def plot_map(wm, path, *, title: str = "") -> Path:
    """Heat maps of the sorted f1..f4 over theta2 x theta3 with the veering locus marked; PNG."""
    plt = _pyplot()
    n = min(4, wm.n_modes)
    fig, axes = plt.subplots(1, n, figsize=(4.0 * n, 3.6), squeeze=False)
    t2, t3 = np.degrees(wm.theta2), np.degrees(wm.theta3)
    loc = wm.veerings()
    for k in range(n):
        ax = axes[0, k]
        im = ax.pcolormesh(t3, t2, wm.frequencies_hz[:, :, k], shading="auto", cmap="viridis")
        fig.colorbar(im, ax=ax, label=f"f{k + 1} [Hz]")
        sel = loc[(loc[:, 2] == k) | (loc[:, 2] == k - 1)] if loc.size else loc
        if sel.size:
            ax.plot(np.degrees(sel[:, 1]), np.degrees(sel[:, 0]), "r.", ms=4, label="veering (branches exchange order)")
            ax.legend(fontsize=6, loc="upper right")
        ax.set_xlabel("theta3 [deg]")
        ax.set_ylabel("theta2 [deg]")
        ax.set_title(f"f{k + 1} (sorted)", fontsize=9)
    if title:
        fig.suptitle(title, fontsize=9)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_campbell(wm, row: int, path, *, title: str = "") -> Path:
    """Campbell-style lines: the tracked branches against theta3 at ``theta2[row]`` (sorted order dotted); PNG."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    t3 = np.degrees(wm.theta3)
    tracked = wm.tracked_hz[row]
    for k in range(wm.n_modes):
        ax.plot(t3, tracked[:, k], lw=1.6, label=f"branch {k + 1}")
        ax.plot(t3, wm.frequencies_hz[row, :, k], "k:", lw=0.8)
    ax.set_yscale("log")
    ax.set_xlabel("theta3 [deg]")
    ax.set_ylabel("frequency [Hz]")
    ax.set_title(title or f"theta2 = {math.degrees(wm.theta2[row]):.4g} deg", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(True, which="both", alpha=0.3)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _cmd_linearize(args) -> int:
    from modal.linear import state_space

    from .figures import _describe

    m, model = _model(args)
    ss = state_space(model)
    out = Path(args.out)
    stem = f"linear_{args.joint}"
    paths = [ss.save_npz(out / f"{stem}.npz"), ss.save_mat(out / f"{stem}.mat")]
    print(f"State-space model ({args.preset} preset): {_describe(m)}, damping ratio {args.damping:g}, "
          f"static correction {'on' if model.static_correction else 'off'}")
    print(f"  {ss.A.shape[0]} states ({', '.join(ss.state_names[:3])}, ...), inputs {', '.join(ss.input_names)}")
    print(f"  outputs {', '.join(ss.output_names)}")
    if not np.any(m.omega == 0.0):
        G = ss.dcgain()
        print(f"  DC gain tip_deflection: {G[0, 0]:.6g} m/(N m) from tau1, {G[0, 1]:.6g} m/N from tip_force")
    try:
        import control  # noqa: F401
    except ImportError:
        print("  python-control is not installed: StateSpace.to_control() needs pip install 'flexarm[control]'")
    else:
        print("  python-control: modal.linear.load_state_space(path).to_control() gives the named control.StateSpace")
    for p in paths:
        print(f"wrote {p}", file=sys.stderr)
    return 0


def _cmd_bode(args) -> int:
    from modal.linear import STATE_SPACE_OUTPUT_NAMES, frequency_response
    from modal.response import INPUT_NAMES

    from .figures import _describe

    if not (0.0 < args.fmin < args.fmax):
        raise ValueError(f"--fmin = {args.fmin:g}, --fmax = {args.fmax:g} Hz: they must satisfy 0 < fmin < fmax")
    pairs = []
    for text in args.pair:
        o, _, i = text.partition("/")
        if o not in STATE_SPACE_OUTPUT_NAMES or i not in INPUT_NAMES:
            raise ValueError(f"--pair = {text!r} is not allowed: it must be OUTPUT/INPUT with OUTPUT in "
                             f"{', '.join(STATE_SPACE_OUTPUT_NAMES)} and INPUT in {', '.join(INPUT_NAMES)}")
        pairs.append((o, i))
    f_fe = _fe_frequencies(args)
    m, model = _model(args)
    f = np.geomspace(args.fmin, args.fmax, args.points)
    resp = frequency_response(model, f)
    fe = None if f_fe is None else _fe_overlay(args, m, f_fe, pairs)
    path = plot_bode(resp, pairs, Path(args.out) / f"bode_{args.joint}.png",
                     title=f"{_describe(m)}, zeta = {args.damping:g}, {m.n_modes} modes + exact static correction",
                     fe_points=fe)
    print(f"wrote {path}", file=sys.stderr)
    print(f"{'f [Hz]':>10} " + " ".join(f"{o + '/' + i:>30}" for o, i in pairs))
    for k in np.linspace(0, f.size - 1, min(f.size, 12)).astype(int):
        print(f"{f[k]:>10.4g} " + " ".join(f"{resp.magnitude(o, i)[k]:>30.6g}" for o, i in pairs))
    return 0


def _grid(option: str, spec, low: float, high: float) -> np.ndarray:
    start, stop, n = spec
    for v in (start, stop):
        if not (math.isfinite(v) and low <= v <= high):
            raise ValueError(f"{option} = {v:g} deg is out of range: it must lie in [{low:g}, {high:g}] deg")
    count = int(n)
    if count != n or count < 1 or count > 2000:
        raise ValueError(f"{option} count = {n:g} is not allowed: it must be an integer in [1, 2000]")
    if count > 1 and not stop > start:
        raise ValueError(f"{option} = {start:g} {stop:g}: STOP must be greater than START")
    return np.linspace(start, stop, count)


def _cmd_map(args) -> int:
    import time

    from modal.maps import workspace_map

    from .cli import _config, _pinned_admits

    params, joint = _config(args)
    t2 = _grid("--theta2", args.theta2 or (30.0, 150.0, 25.0), 0.0, 180.0)
    t3 = _grid("--theta3", args.theta3 or (0.0, 180.0, 46.0), -180.0, 180.0)
    if args.joint == "pinned":
        bad = [a for a in t2 if not _pinned_admits(float(a))]
        if bad:
            raise ValueError(f"--theta2 = {bad[0]:g} deg is not allowed with the pinned-spring joint: "
                             "sin(theta2) must be >= 0.001")
    t = time.perf_counter()
    wm = workspace_map(params, np.radians(t2), np.radians(t3), joint=joint, n_modes=args.n, guard=args.guard,
                       torsion=not args.no_torsion)
    dt = time.perf_counter() - t
    out = Path(args.out)
    stem = f"map_{args.joint}"
    paths = [wm.save_csv(out / f"{stem}.csv"), wm.save_npz(out / f"{stem}.npz"),
             plot_map(wm, out / f"{stem}.png", title=f"{args.preset} preset, {args.joint} joint"),
             plot_campbell(wm, t2.size // 2, out / f"{stem}_campbell.png")]
    loc = wm.veerings()
    n = wm.n_modes
    print(f"{t2.size} x {t3.size} map, {n} tracked modes (+{args.guard} guard) in {dt:.2f} s "
          f"({dt / t2.size / t3.size * 1e6:.0f} us per configuration); {wm.fallback} configurations solved one by one")
    print(f"  tracked MAC between theta3 neighbours: min {wm.mac_theta3[..., :n].min():.4f} "
          f"(sorted order: min {wm.sorted_mac_theta3[..., :n].min():.4f})")
    print(f"  veering locus: {loc.shape[0]} steps where branches exchange their sorted order")
    for k in range(min(4, n)):
        f = wm.frequencies_hz[..., k]
        print(f"  f{k + 1}: {f.min():.4f} .. {f.max():.4f} Hz")
    for p in paths:
        print(f"wrote {p}", file=sys.stderr)
    return 0


def add_arguments(p) -> None:
    """Add the options of the command whose parser ``p`` is (``p.prog`` ends with its name)."""
    from .cli import DEFAULT_CONFIG, _add_config, _finite_float, _int_at_least

    name = p.prog.split()[-1]
    if name in ("linearize", "bode"):
        _add_config(p, defaults=DEFAULT_CONFIG)
        p.add_argument("--damping", type=_finite_float, default=0.02, help="modal damping ratio of every mode, 0..10")
        p.add_argument("--no-static-correction", action="store_true",
                       help="leave out the exact static correction (D = 0)")
        p.add_argument("--out", default="out", help="folder for the files")
    if name == "bode":
        p.add_argument("--fmin", type=_finite_float, default=0.1, help="lowest frequency [Hz]")
        p.add_argument("--fmax", type=_finite_float, default=100.0, help="highest frequency [Hz]")
        p.add_argument("--points", type=_int_at_least(2), default=600, help="frequencies, log-spaced")
        p.add_argument("--pair", action="append", default=None, metavar="OUTPUT/INPUT",
                       help="a response to draw (repeatable; default tip_deflection/tau1, tip_acceleration/tip_force)")
        p.add_argument("--fe", type=int, default=None, metavar="N",
                       help="overlay the exudyn FE response at N log-spaced frequencies of the band (1..200; "
                            "default: none)")
        p.add_argument("--fe-freqs", default=None, metavar="F1,F2,...",
                       help="overlay the FE response at these frequencies [Hz] instead (default: none)")
        p.add_argument("--fe-elements", type=int, default=32, help="FE beam elements per link for --fe, 2..512")
    if name == "map":
        from modal import ArmParameters

        p.add_argument("--preset", default="paper", help=f"parameter preset ({', '.join(ArmParameters.preset_names())})")
        p.add_argument("--joint", choices=("clamped", "pinned"), default="pinned", help="joint-1 model")
        p.add_argument("--K1", type=_finite_float, default=None, help="servo gain K1 [N m/rad], pinned only (default 100)")
        p.add_argument("--root-twist", action="store_true", help="pinned only: complete joint kinematics")
        p.add_argument("--no-torsion", action="store_true", help="neglect link-2 torsion")
        p.add_argument("--theta2", type=_finite_float, nargs=3, default=None,
                       metavar=("START", "STOP", "N"), help="shoulder angles [deg]: START STOP COUNT (default 30 150 25)")
        p.add_argument("--theta3", type=_finite_float, nargs=3, default=None,
                       metavar=("START", "STOP", "N"), help="elbow angles [deg]: START STOP COUNT (default 0 180 46)")
        p.add_argument("--n", type=int, default=4, help="tracked modes (1..40)")
        p.add_argument("--guard", type=int, default=2, help="extra modes solved and tracked above them (0..20)")
        p.add_argument("--out", default="out", help="folder for the PNGs, CSV and NPZ")
    p.set_defaults(design_command=name)


def run(args) -> int:
    """Run the command ``args.design_command``."""
    if args.design_command == "bode" and args.pair is None:
        args.pair = ["tip_deflection/tau1" if args.joint == "pinned" else "tip_deflection/alpha1",
                     "tip_acceleration/tip_force"]
    return {"linearize": _cmd_linearize, "bode": _cmd_bode, "map": _cmd_map}[args.design_command](args)
