"""The ``flexarm fe-check`` subcommand: FE-vs-analytic tables and figures (wired into ``flexarm.cli``)."""

from __future__ import annotations

import argparse
import json
import math
import pathlib
import time
from typing import Callable

import numpy as np

from modal import ArmParameters, Clamped, PinnedSpring, solve_modes

from .compare import BOUNDS, Case, CaseResult, analytic_joint, compare_case, standard_cases
from .modes import solve_fe_modes
from .transient import DEFAULT_STEP, PulseResponse, compare_pulse, simulate_fe_pulse, standard_pulses
from .vertical import (VERTICAL_BOUNDS, VerticalCaseResult, compare_vertical_case, simulate_fe_vertical_pulse,
                       simulate_modal_vertical_pulse, vertical_cases)

__all__ = ["add_arguments", "run", "format_table", "format_vertical_table", "TIME_BOUND", "PLANES",
           "VERTICAL_MESHES", "VERTICAL_N_MODES", "VERTICAL_PULSE_ELEMENTS", "VERTICAL_PULSE_STEP",
           "VERTICAL_PULSE_T_END", "vertical_pulses", "compare_vertical_pulse"]

#: The acceptance bound on the time responses: max |FE - analytic| over 2 s / peak tip deflection.
TIME_BOUND = 0.01
#: The subsystems ``--plane`` selects.
PLANES = ("horizontal", "vertical", "both")
#: Elements per link of the vertical comparison (that of :func:`fe_reference.vertical.compare_vertical_case`).
VERTICAL_MESHES = (16, 32, 64)
#: Modes compared per vertical case (the in-plane bound: Richardson on the first five).
VERTICAL_N_MODES = 5
#: Mesh, step and length of the in-plane pulse responses. The tau3 pulse excites the 51 Hz in-plane mode
#: strongly, and its phase drift sets the error: at 32 elements the mesh's stiffening alone gives 1.4 % of the
#: peak over 0.6 s (h = 0.1 ms), and generalized-alpha's period elongation at h = 0.5 ms gives about -2.4 %
#: (64 elements); the two partly cancel at 32 elements and 0.5 ms (1.2 %), neither is small. 48 elements and
#: 0.2 ms: 0.41 % (tau3), 0.10-0.41 % for all three.
VERTICAL_PULSE_ELEMENTS = 48
VERTICAL_PULSE_STEP = 2.0e-4
VERTICAL_PULSE_T_END = 0.6


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the ``fe-check`` options to ``parser``.

    Examples
    --------
    >>> p = argparse.ArgumentParser()
    >>> add_arguments(p)
    >>> a = p.parse_args(["--quick", "--out", "x"])
    >>> a.quick, a.out, a.theta2, a.step, a.plane
    (True, 'x', 90.0, 0.0005, 'both')
    """
    parser.add_argument("--quick", action="store_true",
                        help="a representative subset of the configurations, no step-size study (~30 s)")
    parser.add_argument("--out", default="out", help="output directory (default: out); files go to OUT/fe_check/")
    parser.add_argument("--presets", nargs="+", choices=ArmParameters.preset_names(), default=None,
                        help="parameter presets to compare (default: all; --quick: the first)")
    parser.add_argument("--theta2", type=float, default=90.0,
                        help="shoulder angle of the frequency-vs-theta3 figure [deg] (default 90)")
    parser.add_argument("--theta3-step", type=float, default=None,
                        help="theta3 spacing of the FE points in that figure [deg] (default 5; --quick 15)")
    parser.add_argument("--step", type=float, default=DEFAULT_STEP,
                        help=f"FE time step of the pulse responses [s] (default {DEFAULT_STEP:g})")
    parser.add_argument("--elements", type=int, default=32,
                        help="elements per link of the figures and time responses (default 32)")
    parser.add_argument("--no-time", action="store_true", help="skip the time-domain comparison")
    parser.add_argument("--plane", choices=PLANES, default="both",
                        help="subsystems compared (default both): horizontal (out-of-plane modes, figures, time "
                             "responses), vertical (the in-plane modes of fe_reference.vertical.vertical_cases: "
                             "frequencies on 16/32/64 elements, Richardson, observed order, MAC, orthogonality; and, "
                             "unless --quick or --no-time, the tau2 / tau3 / tip-force pulses against the modal "
                             "response at 48 elements, 0.2 ms), or both")


def vertical_pulses() -> list[tuple[str, dict]]:
    """The in-plane pulse cases: a 20 ms half-sine of 1 N m (tau2, tau3) or 1 N (tip force along n3).

    Examples
    --------
    >>> [kw["load"] for _, kw in vertical_pulses()]
    ['tau2', 'tau3', 'tip_force_normal']
    """
    from modal import SpringHinge

    r = math.radians
    return [("tau2 s/c th3=60", dict(load="tau2", theta3=r(60.0), shoulder=SpringHinge(K=100.0), elbow=Clamped())),
            ("tau3 c/s th3=30", dict(load="tau3", theta3=r(30.0), shoulder=Clamped(), elbow=SpringHinge(K=100.0))),
            ("tip force c/c th3=90", dict(load="tip_force_normal", theta3=r(90.0), shoulder=Clamped(),
                                          elbow=Clamped()))]


def compare_vertical_pulse(params: ArmParameters, *, label: str, elements_per_link: int = VERTICAL_PULSE_ELEMENTS,
                           step: float = VERTICAL_PULSE_STEP, t_end: float = VERTICAL_PULSE_T_END, **case) -> dict:
    """One in-plane pulse: :func:`fe_reference.vertical.simulate_fe_vertical_pulse` against the modal response.

    Parameters
    ----------
    params : ArmParameters
    label : str
    elements_per_link, step, t_end : optional
        FE mesh, time step [s] and length [s].
    **case
        ``load, theta3, shoulder, elbow`` (one entry of :func:`vertical_pulses`).

    Returns
    -------
    dict
        ``label, load, elements_per_link, step_s, t_end_s, peak_m`` (largest |modal tip displacement along
        n3|), ``error`` (``max |FE - modal| / peak``) and ``fe_seconds``.
    """
    t0 = time.perf_counter()
    t, fe = simulate_fe_vertical_pulse(params, t_end=t_end, step=step, elements_per_link=elements_per_link, **case)
    seconds = time.perf_counter() - t0
    modal = simulate_modal_vertical_pulse(params, t, **case)
    peak = float(np.abs(modal).max())
    return {"label": label, "load": case["load"], "elements_per_link": int(elements_per_link), "step_s": float(step),
            "t_end_s": float(t_end), "peak_m": peak, "error": float(np.abs(fe - modal).max() / peak),
            "fe_seconds": seconds}


def _fmt(x: float) -> str:
    return f"{x:9.2e}"


def format_table(results: list[CaseResult]) -> str:
    """The frequency/MAC/orthogonality comparison as a fixed-width text table.

    Columns: analytic f1..f4 [Hz]; f_FE/f - 1 at 32 elements per link for each mode; the
    largest |error| at 16 and 64; the largest |error| after Richardson extrapolation (32, 64);
    the smallest observed order; the smallest MAC diagonal and largest off-diagonal; the
    largest normalized orthogonality off-diagonal; and the failed criteria.

    Parameters
    ----------
    results : list of CaseResult

    Returns
    -------
    str

    Examples
    --------
    >>> r = compare_case(Case(math.pi / 2, 0.0, PinnedSpring(100.0)), n_modes=2, meshes=(8, 16, 32))
    >>> print(format_table([r]).splitlines()[2][:44].rstrip())
    paper pinned K1=100 th2=90 th3=0
    """
    n = results[0].f_analytic.size if results else 0
    head = (f"{'case':44s} {'f_analytic [Hz]':>{8 * n}s}  {'f_FE/f-1 at 32 el, per mode':>{10 * n}s}  "
            f"{'max|e|16':>9s} {'max|e|64':>9s} {'Richardson':>10s} {'order':>5s} {'MACdiag':>9s} "
            f"{'MACoff':>8s} {'orth_off':>8s}  failed")
    lines = [head, "-" * len(head)]
    for r in results:
        checks = r.checks()
        failed = ",".join(k for k, v in checks.items() if not v) or "-"
        if "freq32" in checks and not checks["freq32"]:
            modes = [str(i + 1) for i, e in enumerate(r.error_at(32)) if abs(e) > BOUNDS["freq32"]]
            failed = failed.replace("freq32", f"freq32(mode {'+'.join(modes)})")
        e16 = np.abs(r.errors[0]).max()
        e64 = np.abs(r.errors[-1]).max()
        lines.append(
            f"{r.case.label:44s} {''.join(f'{f:8.4f}' for f in r.f_analytic)}  "
            f"{''.join(f'{e:10.2e}' for e in r.error_at(32))}  {_fmt(e16)} {_fmt(e64)} "
            f"{np.abs(r.richardson_errors).max():10.2e} {np.nanmin(r.order):5.2f} {np.diag(r.mac).min():9.6f} "
            f"{r.mac_off_diagonal:8.1e} {r.orthogonality_off_diagonal:8.1e}  {failed}")
    return "\n".join(lines)


def _sweep(theta2: float, theta3_grid: np.ndarray, theta3_fine: np.ndarray, joint, elements: int,
           preset: str) -> dict[str, np.ndarray]:
    p = ArmParameters.preset(preset)
    aj = analytic_joint(joint, theta2, True)
    fine = np.array([solve_modes(p, theta2=theta2, theta3=t3, joint=aj, n_modes=4).frequencies_hz for t3 in theta3_fine])
    an = np.array([solve_modes(p, theta2=theta2, theta3=t3, joint=aj, n_modes=4).frequencies_hz for t3 in theta3_grid])
    fe = np.array([solve_fe_modes(p, theta2=theta2, theta3=t3, joint=joint, n_modes=4,
                                  elements_per_link=elements).frequencies_hz for t3 in theta3_grid])
    return {"theta3_fine": theta3_fine, "f_fine": fine, "theta3": theta3_grid, "f_analytic": an, "f_fe": fe}


def _plot_frequencies(sweeps: dict[str, dict], theta2_deg: float, elements: int, path: pathlib.Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, len(sweeps), figsize=(6.0 * len(sweeps), 7.5), sharex=True,
                             gridspec_kw={"height_ratios": [3, 2]}, squeeze=False)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for col, (title, s) in enumerate(sweeps.items()):
        ax, ax_e = axes[0, col], axes[1, col]
        for k in range(4):
            c = colors[k % len(colors)]
            ax.plot(np.degrees(s["theta3_fine"]), s["f_fine"][:, k], "-", color=c, lw=1.2,
                    label=f"f{k + 1} analytic" if col == 0 else None)
            ax.plot(np.degrees(s["theta3"]), s["f_fe"][:, k], "o", color=c, mfc="none", ms=6,
                    label=f"f{k + 1} FE ({elements} el/link)" if col == 0 else None)
            ax_e.plot(np.degrees(s["theta3"]), 1e4 * (s["f_fe"][:, k] / s["f_analytic"][:, k] - 1.0), "o-",
                      color=c, ms=4, label=f"mode {k + 1}")
        ax.set_title(f"{title}, theta2 = {theta2_deg:g} deg")
        ax.set_ylabel("natural frequency [Hz]")
        ax.grid(True, alpha=0.3)
        ax_e.axhline(1e4 * BOUNDS["freq32"], color="k", ls="--", lw=0.8)
        ax_e.axhline(-1e4 * BOUNDS["freq32"], color="k", ls="--", lw=0.8)
        ax_e.set_xlabel("elbow angle theta3 [deg]")
        ax_e.set_ylabel("f_FE / f_analytic - 1  [1e-4]")
        ax_e.grid(True, alpha=0.3)
        ax_e.legend(fontsize=8, ncol=4)
    axes[0, 0].legend(fontsize=8, ncol=2)
    fig.suptitle("Horizontal modes: exudyn FE model vs the analytic (exact) model")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _plot_time(responses: list[PulseResponse], path: pathlib.Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, len(responses), figsize=(6.5 * len(responses), 6.5), sharex=True,
                             gridspec_kw={"height_ratios": [3, 1.4]}, squeeze=False)
    for col, r in enumerate(responses):
        ax, ax_d = axes[0, col], axes[1, col]
        ax.plot(r.t, 1e3 * r.analytic, "-", lw=1.6, label="analytic modal (modal.response)")
        ax.plot(r.t, 1e3 * r.fe, "--", lw=1.0, label=f"exudyn FE, h = {r.step:g} s")
        ax.set_title(r.pulse.label, fontsize=10)
        ax.set_ylabel("tip deflection y3(L3) [mm]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        ax_d.plot(r.t, 100.0 * (r.fe - r.analytic) / r.peak, "-", lw=0.8, color="C3")
        ax_d.axhline(100 * TIME_BOUND, color="k", ls="--", lw=0.8)
        ax_d.axhline(-100 * TIME_BOUND, color="k", ls="--", lw=0.8)
        ax_d.set_ylabel("(FE - analytic) / peak [%]")
        ax_d.set_xlabel("time [s]")
        ax_d.grid(True, alpha=0.3)
    fig.suptitle("Half-sine pulses, zero damping: exudyn dynamic solver vs analytic modal response")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def run(args: argparse.Namespace, *, progress: Callable[[int, int], None] | None = None) -> int:
    """Run the comparison, print the tables, write ``OUT/fe_check/`` (text, JSON, PNGs).

    Parameters
    ----------
    args : argparse.Namespace
        Parsed by a parser given :func:`add_arguments` (angles in degrees, step in s). Its
        ``plane`` (``horizontal``, ``vertical`` or ``both``; ``both`` when absent) selects the
        subsystems compared.
    progress : callable, optional
        Called as ``progress(done, total)`` after each case, figure sweep and pulse response.

    Returns
    -------
    int
        0 if every case meets every bound (horizontal: :data:`compare.BOUNDS` and
        :data:`TIME_BOUND`, where a miss of only the 32-element frequency bound in modes that
        converge at second order onto the analytic value is reported as explained; vertical:
        :data:`fe_reference.vertical.VERTICAL_BOUNDS`), 1 otherwise (the failed criteria are listed).

    Raises
    ------
    ValueError
        For an option out of range, naming it.

    Examples
    --------
    >>> import tempfile
    >>> p = argparse.ArgumentParser()
    >>> add_arguments(p)
    >>> with tempfile.TemporaryDirectory() as d:                      # doctest: +SKIP
    ...     rc = run(p.parse_args(["--quick", "--no-time", "--out", d]))
    """
    t_start = time.perf_counter()
    plane = getattr(args, "plane", "both")
    if plane not in PLANES:
        raise ValueError(f"--plane = {plane!r} is not allowed: it must be one of {', '.join(PLANES)}")
    for name, v, lo, hi in (("--theta2", args.theta2, 0.0, 180.0),):
        if not (math.isfinite(v) and lo <= v <= hi):
            raise ValueError(f"{name} = {v!r} deg is out of range: it must lie in [{lo:g}, {hi:g}] deg")
    if not (isinstance(args.step, (int, float)) and math.isfinite(args.step) and 0.0 < args.step <= 0.01):
        raise ValueError(f"--step = {args.step!r} s is out of range: it must lie in (0, 0.01] s")
    theta3_step = args.theta3_step if args.theta3_step is not None else (15.0 if args.quick else 5.0)
    if not (math.isfinite(theta3_step) and 0.5 <= theta3_step <= 90.0):
        raise ValueError(f"--theta3-step = {theta3_step!r} deg is out of range: it must lie in [0.5, 90] deg")
    out = pathlib.Path(args.out) / "fe_check"
    out.mkdir(parents=True, exist_ok=True)
    presets = tuple(args.presets) if args.presets else None
    if args.quick and presets is None:
        presets = ArmParameters.preset_names()[:1]
    do_h, do_v = plane in ("horizontal", "both"), plane in ("vertical", "both")

    if not do_h:
        cases = ()
    elif args.quick:
        cases = tuple(c for name in presets for c in standard_cases(quick=True, presets=(name,)))
    else:
        cases = standard_cases(quick=False, presets=presets)
    v_cases = [(name, label, kw) for name in (presets or ArmParameters.preset_names())
               for label, kw in vertical_cases()] if do_v else []
    n_pulses = 0 if (args.no_time or not do_h) else len(standard_pulses())
    # the in-plane pulses: with the vertical plane, unless --no-time or --quick, on the first preset
    v_pulses = vertical_pulses() if (do_v and not args.no_time and not args.quick) else []
    total, done = len(cases) + (2 if do_h else 0) + n_pulses + len(v_cases) + len(v_pulses), 0

    def tick():
        nonlocal done
        done += 1
        if progress is not None:
            progress(done, total)

    results = []
    for c in cases:
        results.append(compare_case(c))
        tick()
    table = format_table(results) if do_h else ""
    files = []
    if do_h:
        print("FE (exudyn) vs analytic horizontal modes; meshes 16/32/64 elements per link; MAC and orthogonality at 32")
        print(table)

        # frequency-vs-theta3 figure
        theta2 = math.radians(args.theta2)
        grid = np.radians(np.arange(0.0, 90.0 + 1e-9, theta3_step))
        fine = np.radians(np.linspace(0.0, 90.0, 91))
        preset0 = (presets or ArmParameters.preset_names())[0]
        sweeps = {}
        for title, joint in (("clamped", Clamped()), ("pinned-spring K1 = 100 N m/rad", PinnedSpring(100.0))):
            sweeps[title] = _sweep(theta2, grid, fine, joint, args.elements, preset0)
            tick()
        fig_f = out / "fe_vs_analytic_frequencies.png"
        _plot_frequencies(sweeps, args.theta2, args.elements, fig_f)
        files.append(fig_f)

    # time domain
    responses: list[PulseResponse] = []
    step_study = []
    if do_h and not args.no_time:
        for pulse in standard_pulses():
            r = compare_pulse(pulse, step=args.step, elements_per_link=args.elements)
            responses.append(r)
            if not args.quick:
                _, y_half = simulate_fe_pulse(pulse, step=0.5 * args.step, elements_per_link=args.elements)
                step_study.append(float(np.abs(r.fe - y_half[::2]).max() / r.peak))
            tick()
        fig_t = out / "fe_time_responses.png"
        _plot_time(responses, fig_t)
        files.append(fig_t)
        print()
        print(f"Time responses over 2 s, {args.elements} elements per link, generalized-alpha h = {args.step:g} s, "
              "zero damping; analytic: modal.response.ModalModel, 20 modes, static correction")
        for k, r in enumerate(responses):
            extra = (f"; FE at h vs h/2: {100 * step_study[k]:.3f} % of peak" if step_study else "")
            print(f"  {r.pulse.label:60s} peak {1e3 * r.peak:7.4f} mm  max|FE-analytic| {100 * r.error:6.3f} % of peak"
                  f"  ({r.seconds:.1f} s){extra}")

    # the vertical (in-plane) subsystem
    v_results: list[VerticalCaseResult] = []
    for name, label, kw in v_cases:
        v_results.append(compare_vertical_case(ArmParameters.preset(name), n_modes=VERTICAL_N_MODES, meshes=VERTICAL_MESHES,
                                               label=f"{name} {label}", **kw))
        tick()
    v_table = format_vertical_table(v_results) if do_v else ""
    if do_v:
        if do_h:
            print()
        print(f"FE (exudyn) vs analytic vertical (in-plane) modes; meshes {'/'.join(map(str, VERTICAL_MESHES))} "
              f"elements per link; Richardson ({VERTICAL_MESHES[1]}, {VERTICAL_MESHES[2]}); MAC and orthogonality at "
              f"{VERTICAL_MESHES[2]}")
        print(v_table)
    v_responses = []
    if v_pulses:
        v_preset = (presets or ArmParameters.preset_names())[0]
        for label, kw in v_pulses:
            v_responses.append(compare_vertical_pulse(ArmParameters.preset(v_preset), label=f"{v_preset} {label}",
                                                      **kw))
            tick()
        print()
        print(f"In-plane pulse responses over {VERTICAL_PULSE_T_END:g} s, 20 ms half-sine of 1 N m / 1 N, "
              f"{VERTICAL_PULSE_ELEMENTS} elements per link, generalized-alpha h = {VERTICAL_PULSE_STEP:g} s, zero "
              "damping; analytic: modal.vertical.VerticalModalModel, 20 modes, static correction")
        for r in v_responses:
            print(f"  {r['label']:60s} peak {1e3 * r['peak_m']:7.4f} mm  max|FE-analytic| {100 * r['error']:6.3f} % "
                  f"of peak  ({r['fe_seconds']:.1f} s)")
    elif do_v and not args.no_time:
        print("(in-plane pulse responses skipped with --quick)")

    # verdict: a miss of the 32-element bound is a discretization shortfall, not a disagreement, when
    # the same case converges at second order onto the analytic value (Richardson bound met)
    failures, explained = [], []
    for r in results:
        checks = r.checks()
        for k, ok in checks.items():
            if ok:
                continue
            if k == "freq32" and checks["richardson"] and _second_order(r):
                explained.append(r.case.label)
            else:
                failures.append((r.case.label, k))
    for r in responses:
        if not r.error <= TIME_BOUND:
            failures.append((r.pulse.label, "time"))
    for r in v_results:
        failures.extend(("vertical " + r.label, k) for k, ok in r.checks().items() if not ok)
    for r in v_responses:
        if not r["error"] <= TIME_BOUND:
            failures.append(("vertical pulse " + r["label"], "time"))
    summary = {}
    for _, k in failures:
        summary[k] = summary.get(k, 0) + 1
    print()
    if do_h:
        print("Bounds: " + ", ".join(f"{k} {v:g}" for k, v in BOUNDS.items()) + f", time {TIME_BOUND:g}")
    if do_v:
        print("Vertical bounds: " + ", ".join(f"{k} {v:g}" for k, v in VERTICAL_BOUNDS.items())
              + " (Richardson on the first five modes)" + (f", time {TIME_BOUND:g}" if v_responses else ""))
    if explained:
        n_pairs = sum(int(np.sum(np.abs(r.error_at(32)) > BOUNDS["freq32"])) for r in results if 32 in r.meshes)
        print(f"freq32 missed in {n_pairs} (case, mode) pairs of {len(explained)} cases, all explained: those modes "
              "converge at order 2 onto the analytic frequency (Richardson bound met) and need a finer mesh than 32 "
              "elements per link (see fe_reference/README.md)")
    if failures:
        print("FAILED: " + ", ".join(f"{k} in {v}" for k, v in summary.items())
              + f" (of {len(results)} horizontal cases, {len(responses)} time responses, {len(v_results)} vertical cases"
              + (f", {len(v_responses)} in-plane pulses" if v_responses else "") + ")")
    else:
        print("No unexplained failure: the FE model confirms the analytic model.")

    text = "\n\n".join(t for t in (table, v_table) if t)
    (out / "fe_check.txt").write_text(text + "\n", encoding="utf-8")
    record = {
        "plane": plane,
        "bounds": dict(BOUNDS, time=TIME_BOUND),
        "cases": [{
            "label": r.case.label, "preset": r.case.preset, "theta2_deg": math.degrees(r.case.theta2),
            "theta3_deg": math.degrees(r.case.theta3), "joint": repr(r.case.joint), "torsion": r.case.torsion,
            "meshes": list(r.meshes), "f_analytic_hz": r.f_analytic.tolist(), "f_fe_hz": r.f_fe.tolist(),
            "errors": r.errors.tolist(), "richardson_errors": r.richardson_errors.tolist(),
            "order": r.order.tolist(), "mac": r.mac.tolist(), "orthogonality": r.orthogonality.tolist(),
            "checks": r.checks(),
        } for r in results],
        "time_responses": [{"label": r.pulse.label, "step_s": r.step, "peak_m": r.peak, "error": r.error,
                            "fe_seconds": r.seconds,
                            "step_halving_difference": step_study[k] if step_study else None}
                           for k, r in enumerate(responses)],
        "vertical_bounds": VERTICAL_BOUNDS,
        "vertical_cases": [{
            "label": r.label, "preset": name, "theta3_deg": math.degrees(kw["theta3"]),
            "shoulder": repr(kw["shoulder"]), "elbow": repr(kw["elbow"]), "meshes": list(VERTICAL_MESHES),
            "f_analytic_hz": r.analytic_hz.tolist(), "f_fe_hz": [r.fe_hz[m].tolist() for m in VERTICAL_MESHES],
            "errors": [r.errors[m].tolist() for m in VERTICAL_MESHES],
            "richardson_errors": r.richardson_error.tolist(), "order": r.order.tolist(), "mac": r.mac.tolist(),
            "orthogonality": r.orthogonality.tolist(), "checks": r.checks(),
        } for r, (name, _label, kw) in zip(v_results, v_cases)],
        "vertical_time_responses": v_responses,
        "failures": [list(f) for f in failures],
        "freq32_explained_by_discretization": explained,
        "seconds": time.perf_counter() - t_start,
    }
    (out / "fe_check.json").write_text(json.dumps(record, indent=1), encoding="utf-8")
    print(f"wrote {out / 'fe_check.txt'}, {out / 'fe_check.json'}" + "".join(f", {f}" for f in files)
          + f"  ({time.perf_counter() - t_start:.0f} s)")
    return 1 if failures else 0


def format_vertical_table(results: list[VerticalCaseResult]) -> str:
    """The vertical (in-plane) comparison as a fixed-width text table.

    Columns: analytic f1..fn [Hz]; f_FE/f - 1 at the middle mesh for each mode; the largest
    |error| after Richardson extrapolation of the two finest meshes; the smallest observed order;
    the smallest MAC diagonal and largest off-diagonal; the largest normalized orthogonality
    off-diagonal; and the failed criteria of :data:`fe_reference.vertical.VERTICAL_BOUNDS`.

    Parameters
    ----------
    results : list of VerticalCaseResult

    Returns
    -------
    str

    Examples
    --------
    >>> from modal import ArmParameters, Clamped
    >>> r = compare_vertical_case(ArmParameters.preset(), theta3=0.0, shoulder=Clamped(), elbow=Clamped(),
    ...                           n_modes=2, meshes=(8, 16, 32), label="c/c")
    >>> print(format_vertical_table([r]).splitlines()[2][:10].rstrip())
    c/c
    """
    n = results[0].analytic_hz.size if results else 0
    mid = sorted(results[0].errors)[1] if results else 32
    head = (f"{'case':34s} {'f_analytic [Hz]':>{9 * n}s}  {f'f_FE/f-1 at {mid} el, per mode':>{10 * n}s}  "
            f"{'Richardson':>10s} {'order':>5s} {'MACdiag':>9s} {'MACoff':>8s} {'orth_off':>8s}  failed")
    lines = [head, "-" * len(head)]
    for r in results:
        failed = ",".join(k for k, ok in r.checks().items() if not ok) or "-"
        lines.append(
            f"{r.label:34s} {''.join(f'{f:9.4f}' for f in r.analytic_hz)}  "
            f"{''.join(f'{e:10.2e}' for e in r.errors[mid])}  {np.abs(r.richardson_error).max():10.2e} "
            f"{np.nanmin(r.order):5.2f} {np.diag(r.mac).min():9.6f} {r.mac_off_diagonal:8.1e} "
            f"{r.orthogonality_off_diagonal:8.1e}  {failed}")
    return "\n".join(lines)


def _second_order(r: CaseResult) -> bool:
    """Whether every mode that misses the 32-element bound shows an observed order near 2."""
    miss = np.abs(r.error_at(32)) > BOUNDS["freq32"]
    order = np.asarray(r.order, dtype=float)
    return bool(order.shape == miss.shape and np.all((order[miss] > 1.8) & (order[miss] < 2.3)))


def main(argv: list[str] | None = None) -> int:
    """Stand-alone entry point: ``python -m fe_reference.cli [--quick] [--out DIR]``."""
    parser = argparse.ArgumentParser(prog="fe-check", description=__doc__)
    add_arguments(parser)
    return run(parser.parse_args(argv))


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
