"""Combined slew: joint 1 turning while the elbow angle theta3 moves, the FMU against the exudyn FE witness.

joint 1 follows a cycloidal slew (clamped, prescribed) while theta3 follows a cycloidal move
(30 -> 60 deg in 1 s), both from t = 0, on the default arm (paper preset, theta2 = 90 deg). The
linear model is the FMU (``FlexArmHorizontal``, clamped, zero damping, 10 modes): its modes follow
theta3 on its configuration grid and the moving elbow loads them through the Coriolis term
omega1 theta3' (docs/model.md section 9.5). The witness is ``fe_reference.slew`` with the elbow
prescribed by the kink joint's offset (``SlewCase(elbow=...)``), in two versions:

- (a) ``inplane_bending_factor = 100``: the FE beams 100 times stiffer in the arm's plane than out
  of it, so the elbow's motion sets off (almost) no in-plane vibration: what remains is the
  horizontal physics the FMU models (moving modes, Coriolis load);
- (b) the real, isotropic round section: the elbow's motion also sets off in-plane (vertical)
  vibration, whose radial velocity joint 1's rate turns into a horizontal Coriolis load: the
  horizontal-only model cannot have it.

For reference: the theta1 slew alone (theta3 held at 30 deg) and the theta3 move alone (joint 1 at
rest: no horizontal response at all in either model; its in-plane vibration is reported); the
theta1 slew once the elbow has arrived (the arm still vibrating in its plane); and the elbow moving
(from 0.5 s) during a slow 0.2 rad turn in 2 s, where the elbow's share of the response is large.

The elbow body's inertia about link 2's axis is held at Jc(30 deg) in both models (``Jc_sin2 = 0``,
``Jc0 = Jc(30 deg)``): the FE's elbow body rides on link 2 and does not change with theta3, and
the comparison is of the coupling, not of the calibrated Jc(theta3) law.

The numbers are ``max |FE - FMU| / max |FMU|`` over 2 s of the tip deflection from the rigid arm
(``tip_deflection_elastic``) and of the section moment at link 2's root (``joint1_reaction_torque``).
This file imports both ``fe_reference`` and ``fmu`` (which never import each other);
``tests/test_fe_combined_slew.py`` loads it.

Run: ``python -m flexarm.validation.combined_slew [--study] [--json PATH]`` (``--study``: also the mesh and
step halving of the FE and the FMU's step and grid halving; minutes).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from fe_reference.model import FEOptions  # noqa: E402
from fe_reference.slew import Slew, SlewCase, simulate_fe_slew  # noqa: E402
from modal import ArmParameters  # noqa: E402

R = math.radians
TH2, TH3 = R(90.0), R(30.0)
COMPARED = ("tip_deflection_elastic", "joint1_reaction_torque")
#: The FE's in-plane bending rigidity over the out-of-plane one in case (a).
STIFF_INPLANE = 100.0


def arm() -> ArmParameters:
    """The paper preset with the elbow inertia Jc held at its theta3 = 30 deg value."""
    p = ArmParameters.preset("paper")
    return dataclasses.replace(p, Jc0=p.Jc(TH3), Jc_sin2=0.0)


def cases(amplitude: float = 0.05, duration: float = 0.4, *, elbow_move: float = R(30.0),
          elbow_duration: float = 1.0, t_end: float = 2.0) -> dict[str, SlewCase]:
    """The combined slew and its two parts, clamped, on :func:`arm`."""
    p = arm()
    slew, elbow = Slew(amplitude, duration), Slew(elbow_move, elbow_duration)
    return {
        "combined": SlewCase("clamped", slew, theta2=TH2, theta3=TH3, t_end=t_end, params=p, elbow=elbow),
        "theta1 alone": SlewCase("clamped", slew, theta2=TH2, theta3=TH3, t_end=t_end, params=p),
        "theta3 alone": SlewCase("clamped", Slew(0.0, duration), theta2=TH2, theta3=TH3, t_end=t_end, params=p,
                                 elbow=elbow),
        # the same theta1 slew once the elbow has arrived, while the arm still vibrates in its plane
        "theta1 after theta3": SlewCase("clamped", Slew(amplitude, duration, start=elbow.end), theta2=TH2, theta3=TH3,
                                        t_end=t_end, params=p, elbow=elbow),
        # the elbow moving while joint 1 turns slowly at speed (0.2 rad in 2 s, omega1 up to 0.2 rad/s,
        # alpha1 small): the slew's own response is small and the elbow's share large
        "elbow during a slow turn": SlewCase("clamped", Slew(0.2, 2.0), theta2=TH2, theta3=TH3, t_end=t_end, params=p,
                                             elbow=Slew(elbow_move, elbow_duration, start=0.5)),
    }


def fe_options(stiff_inplane: bool) -> FEOptions:
    """Case (a) (in-plane bending 100x stiffer) or (b) (the isotropic section)."""
    return FEOptions(inplane_bending_factor=STIFF_INPLANE if stiff_inplane else 1.0)


def fmu_response(case: SlewCase, fmu=None, *, dt: float = 5e-4, n_modes: int = 10,
                 grid_step: float = R(0.25)) -> dict[str, np.ndarray]:
    """The FMU's response to ``case`` on the grid ``0, dt, ..., t_end``.

    theta1 and theta3 are given as tables sampled at the step points (``fmu.driver.run_fmpy_loop``):
    theta1 with its exact rate omega1 and its acceleration alpha1 at the step's midpoint
    (``joint1_motion = 1``: alpha1 held over the step, so the rate is second-order exact),
    theta3 as plain samples (the FMU takes its rate from them). Clamped joint, zero damping.
    """
    from fmu.driver import built_fmu, input_table, run_fmpy_loop

    fmu = built_fmu() if fmu is None else fmu
    p = case.arm
    n = int(round(case.t_end / dt))
    t = np.arange(n + 1) * dt
    m = case.motion
    table = input_table(t, theta1=m.theta1(t), omega1=m.omega1(t), alpha1=m.alpha1(t + 0.5 * dt),
                        theta3=case.elbow_angle(t))
    sv = {"joint": 0, "n_modes": n_modes, "damping_ratio": 0.0, "joint1_motion": 1, "config_grid_step": grid_step,
          "theta2": case.theta2, "Jc0": p.Jc0, "Jc_sin2": p.Jc_sin2}
    _, Y = run_fmpy_loop(fmu, start_values=sv, dt=dt, n_steps=n, outputs=list(COMPARED), table=table)
    return {"t": t, **{k: Y[:, i] for i, k in enumerate(COMPARED)}}


def deviation(fe, lin: dict) -> dict[str, float]:
    """``max |FE - linear| / max |linear|`` per compared output (the linear model on its own grid)."""
    out = {}
    for k in COMPARED:
        ref = np.interp(fe.t, lin["t"], lin[k])
        out[k] = float(np.abs(getattr(fe, k) - ref).max() / np.abs(ref).max())
    return out


def fe_run(case: SlewCase, *, stiff_inplane: bool, elements_per_link: int = 32, step: float = 5e-4):
    """:func:`fe_reference.slew.simulate_fe_slew` of ``case`` in version (a) or (b)."""
    return simulate_fe_slew(case, step=step, elements_per_link=elements_per_link,
                            options=fe_options(stiff_inplane))


def _peak(x) -> float:
    return float(np.abs(x).max())


def measure(elements_per_link: int = 32, step: float = 5e-4, fmu_dt: float = 5e-4, progress=print) -> dict:
    """Every number of the README's table: FE (a), (b) and the FMU for the three cases."""
    cs = cases()
    res = {"elements_per_link": elements_per_link, "step": step, "fmu_dt": fmu_dt, "cases": {}}
    lin_parts = {}
    fe_parts = {}
    for name, case in cs.items():
        lin = None if name == "theta3 alone" else fmu_response(case, dt=fmu_dt)
        lin_parts[name] = lin
        row = {"label": case.label}
        if lin is not None:
            row["fmu_peak"] = {k: _peak(lin[k]) for k in COMPARED}
        for stiff in (True, False):
            key = "a" if stiff else "b"
            if name == "theta1 alone" and not stiff:
                continue  # nothing moves in the plane: (a) and (b) are the same arm here
            t0 = time.perf_counter()
            fe = fe_run(case, stiff_inplane=stiff, elements_per_link=elements_per_link, step=step)
            fe_parts[(name, key)] = fe
            row[key] = {"fe_peak": {k: _peak(getattr(fe, k)) for k in COMPARED},
                        "inplane_peak": _peak(fe.tip_deflection_inplane),
                        "inplane_residual": _peak(fe.tip_deflection_inplane[fe.t > case.elbow.end]
                                                  if case.elbow is not None else 0.0),
                        "seconds": time.perf_counter() - t0}
            if lin is not None:
                row[key]["deviation"] = deviation(fe, lin)
            progress(f"{name} ({key}): {row[key]}")
        res["cases"][name] = row
    # the part of the combined response the elbow's motion adds (combined minus theta1 alone)
    lin_c, lin_1 = lin_parts["combined"], lin_parts["theta1 alone"]
    fe_1 = fe_parts[("theta1 alone", "a")]
    added = {"fmu_peak": {k: _peak(lin_c[k] - np.interp(lin_c["t"], lin_1["t"], lin_1[k])) for k in COMPARED}}
    for key in ("a", "b"):
        fe_c = fe_parts[("combined", key)]
        added[key] = {k: _peak(getattr(fe_c, k) - getattr(fe_1, k)) for k in COMPARED}
    res["added_by_elbow"] = added
    # what the in-plane vibration feeds into the horizontal plane: FE (b) - FE (a)
    res["vertical_feedback"] = {}
    for name in ("combined", "theta1 after theta3", "elbow during a slow turn"):
        a, b = fe_parts[(name, "a")], fe_parts[(name, "b")]
        res["vertical_feedback"][name] = {k: _peak(getattr(b, k) - getattr(a, k)) / _peak(getattr(a, k))
                                          for k in COMPARED}
    return res


def study(progress=print) -> dict:
    """Discretization of case (a): FE mesh and step halving, FMU step and grid halving."""
    case = cases()["combined"]
    out = {}
    lin = fmu_response(case)
    lin2 = fmu_response(case, dt=2.5e-4, grid_step=R(0.125))
    out["fmu_halving"] = {k: float(np.abs(lin[k] - np.interp(lin["t"], lin2["t"], lin2[k])).max() / _peak(lin2[k]))
                          for k in COMPARED}
    progress(f"FMU dt and grid halved: {out['fmu_halving']}")
    lin20 = fmu_response(case, n_modes=20)
    out["fmu_modes_20"] = {k: float(np.abs(lin[k] - lin20[k]).max() / _peak(lin20[k])) for k in COMPARED}
    progress(f"FMU 10 -> 20 modes: {out['fmu_modes_20']}")
    runs = {}
    for ne, h in ((16, 5e-4), (32, 5e-4), (32, 2.5e-4), (64, 2.5e-4)):
        fe = fe_run(case, stiff_inplane=True, elements_per_link=ne, step=h)
        runs[(ne, h)] = fe
        out[f"{ne} el, h = {h * 1e3:g} ms"] = {"deviation": deviation(fe, lin2), "seconds": fe.seconds}
        progress(f"{ne} el, h = {h * 1e3:g} ms: {out[f'{ne} el, h = {h * 1e3:g} ms']}")

    def diff(a, b):
        return {k: float(np.abs(getattr(a, k) - np.interp(a.t, b.t, getattr(b, k))).max() / _peak(getattr(b, k)))
                for k in COMPARED}

    out["FE step halving (32 el)"] = diff(runs[(32, 5e-4)], runs[(32, 2.5e-4)])
    out["FE mesh halving (32 -> 64 el)"] = diff(runs[(32, 2.5e-4)], runs[(64, 2.5e-4)])
    out["FE mesh halving (16 -> 32 el)"] = diff(runs[(16, 5e-4)], runs[(32, 5e-4)])
    progress({k: v for k, v in out.items() if k.startswith("FE")})
    return out


def format_table(res: dict) -> str:
    """The measurement as a Markdown table."""
    lines = ["| case | FE arm | FE peak tip [mm] | FMU peak tip [mm] | tip deviation | FE peak moment [N m] | "
             "FMU peak moment [N m] | moment deviation | FE in-plane tip peak / after the move [mm] |",
             "|---|---|---|---|---|---|---|---|---|"]
    names = {"a": "(a) in-plane x100", "b": "(b) isotropic"}
    for name, row in res["cases"].items():
        for key in ("a", "b"):
            if key not in row:
                continue
            r = row[key]
            fmu = row.get("fmu_peak")
            dev = r.get("deviation")
            lines.append(
                f"| {name} | {names[key]} | {1e3 * r['fe_peak']['tip_deflection_elastic']:.3f} | "
                + (f"{1e3 * fmu['tip_deflection_elastic']:.3f}" if fmu else "0") + " | "
                + (f"{100 * dev['tip_deflection_elastic']:.2f} %" if dev else "-") + " | "
                f"{r['fe_peak']['joint1_reaction_torque']:.4f} | "
                + (f"{fmu['joint1_reaction_torque']:.4f}" if fmu else "0") + " | "
                + (f"{100 * dev['joint1_reaction_torque']:.2f} %" if dev else "-") + " | "
                f"{1e3 * r['inplane_peak']:.3f} / {1e3 * r['inplane_residual']:.3f} |")
    a = res["added_by_elbow"]
    lines += ["", "| added by the elbow's motion (combined minus theta1 alone), peak | tip [mm] | moment [N m] |",
              "|---|---|---|"]
    for key, label in (("fmu_peak", "FMU"), ("a", "FE (a)"), ("b", "FE (b)")):
        v = a[key]
        lines.append(f"| {label} | {1e3 * v['tip_deflection_elastic']:.3f} | {v['joint1_reaction_torque']:.4f} |")
    lines += ["", "| max \\|FE (b) - FE (a)\\| / peak of FE (a) | tip | moment |", "|---|---|---|"]
    for name, v in res["vertical_feedback"].items():
        lines.append(f"| {name} | {100 * v['tip_deflection_elastic']:.2f} % | {100 * v['joint1_reaction_torque']:.2f} % |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", action="store_true", help="also the discretization study of case (a) (minutes)")
    ap.add_argument("--elements", type=int, default=32)
    ap.add_argument("--json", default=None, help="write the numbers to this JSON file")
    args = ap.parse_args(argv)
    res = measure(elements_per_link=args.elements)
    print(format_table(res))
    if args.study:
        res["study"] = study()
        print(json.dumps(res["study"], indent=1))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(res, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
