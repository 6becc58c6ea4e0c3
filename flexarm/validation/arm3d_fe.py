"""The 3-D arm's linear model (fmu.engine3d.Arm3DStepper, which the FlexArm3D FMU runs) against the exudyn 3-D witness.

Cases: in-plane pulses (tau2, tau3), a joint-2 slew, a coordinated slew of all three joints, the
inter-plane Coriolis case (joint 1 spinning at 1 rad/s while theta3 moves 0 -> 60 deg in 1 s), with
the horizontal-only model beside it; and the gravity sag. Errors are per output, relative to the
output's peak. ``python -m flexarm.validation.arm3d_fe`` prints the table and writes ``out/arm3d_fe.png``.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from fe_reference.arm3d import Prescribed, Servo, SpinUp, fe_gravity_sag, simulate_arm3d
from fe_reference.slew import Slew
from fe_reference.transient import half_sine
from fmu.engine import Joint1Motion, ModalEngine, ModelSpec
from fmu.engine3d import Arm3DStepper, Spec3D
from modal import ArmParameters, Clamped, SpringHinge

P = ArmParameters.preset()
STEP = 5e-4
COMPARED = ("tip_horizontal", "tip_outward", "tip_vertical")


@dataclasses.dataclass(frozen=True)
class Case:
    """One comparison: the FE drives and the same inputs for the linear model."""

    name: str
    theta2: float
    theta3: float
    t_end: float
    joint1: object = None  # FE drives (fe_reference.arm3d)
    joint2: object = None
    joint3: object = None
    shoulder: object = Clamped()  # the linear model's joints 2 and 3
    elbow: object = Clamped()
    tau2: object = None  # callables of t for the linear model (the FE has them in its Servo drives)
    tau3: object = None
    gravity: bool = False


def _angle(drive, t):
    if drive is None or getattr(drive, "motion", None) is None:
        return np.zeros_like(t)
    return drive.motion.theta1(t)


def cases() -> dict[str, Case]:
    pulse = lambda t: half_sine(t, 1.0, 0.02)  # noqa: E731
    return {
        "tau2 pulse": Case("tau2 pulse", math.pi / 2, math.radians(60.0), 0.6, joint2=Servo(100.0, torque=pulse),
                           shoulder=SpringHinge(K=100.0), tau2=pulse),
        "tau3 pulse": Case("tau3 pulse", math.pi / 2, math.radians(30.0), 0.6, joint3=Servo(100.0, torque=pulse),
                           elbow=SpringHinge(K=100.0), tau3=pulse),
        "joint-2 slew": Case("joint-2 slew", math.radians(80.0), math.radians(30.0), 1.2,
                             joint2=Prescribed(Slew(0.05, 0.4))),
        "3-joint slew": Case("3-joint slew", math.radians(80.0), math.radians(20.0), 1.2,
                             joint1=Prescribed(Slew(0.05, 0.4)), joint2=Prescribed(Slew(-0.04, 0.4)),
                             joint3=Prescribed(Slew(0.06, 0.4))),
        "inter-plane": Case("inter-plane", math.pi / 2, 0.0, 4.0, joint1=Prescribed(SpinUp(1.0, 2.0)),
                            joint3=Prescribed(Slew(math.radians(60.0), 1.0, start=2.0))),
    }


def run_fe(case: Case, *, elements_per_link: int = 32, options=None, step: float = STEP):
    return simulate_arm3d(P, theta2=case.theta2, theta3=case.theta3, joint1=case.joint1, joint2=case.joint2,
                          joint3=case.joint3, gravity=case.gravity, t_end=case.t_end, step=step,
                          elements_per_link=elements_per_link, options=options)


def run_linear(case: Case, t: np.ndarray, *, n_modes: int = 20, coupling: bool = True) -> dict[str, np.ndarray]:
    """The linear model on the FE's time grid (joint angles as samples). ``coupling=False``: the
    horizontal-only model (fmu.engine.ModalEngine, what FlexArmHorizontal runs) for the horizontal output."""
    th1 = _angle(case.joint1, t)
    th2 = case.theta2 + _angle(case.joint2, t)
    th3 = case.theta3 + _angle(case.joint3, t)
    tau2 = np.zeros_like(t) if case.tau2 is None else np.array([case.tau2(x) for x in t], dtype=float).ravel()
    tau3 = np.zeros_like(t) if case.tau3 is None else np.array([case.tau3(x) for x in t], dtype=float).ravel()
    dt = t[1] - t[0]
    if not coupling:
        eng = ModalEngine(ModelSpec(P, Clamped(), n_modes), th2[0], th3[0])
        m = Joint1Motion(th1[0], th2[0], th3[0])
        out = [0.0]
        for k in range(t.size - 1):
            ld = m.samples(th1[k], th2[k], th3[k], dt)
            if ld.impulse:
                eng.impulse(ld.impulse, ld.elapsed)
            eng.set_configuration(th2[k], th3[k])
            y = eng.advance(dt, (0.0, 0.0, ld.alpha1, ld.coriolis2, ld.coriolis3), ld.alpha1_feedthrough)
            out.append(float(y[0]))
        return {"tip_horizontal": np.array(out)}
    spec = Spec3D(P, Clamped(), case.shoulder, case.elbow, n_horizontal=n_modes, n_vertical=n_modes)
    s = Arm3DStepper(spec, th1[0], th2[0], th3[0], g=9.81 if case.gravity else 0.0)
    rows = [s.outputs()]
    for k in range(t.size - 1):
        rows.append(s.step(dt, theta1=th1[k], theta2=th2[k], theta3=th3[k], tau2=tau2[k], tau3=tau3[k]))
    return {name: np.array([r[name] for r in rows]) for name in rows[0]}


def errors(fe, lin: dict) -> dict[str, float]:
    ref = {"tip_horizontal": fe.tip_horizontal, "tip_outward": fe.tip_radial, "tip_vertical": fe.tip_vertical}
    out = {}
    for name in COMPARED:
        if name in lin:
            peak = np.abs(ref[name]).max()
            out[name] = float(np.abs(lin[name] - ref[name]).max() / peak) if peak > 0 else 0.0
    d3 = np.stack([fe.tip_horizontal, fe.tip_radial, fe.tip_vertical], axis=1)
    l3 = np.stack([lin["tip_horizontal"], lin["tip_outward"], lin["tip_vertical"]], axis=1) \
        if "tip_outward" in lin else None
    if l3 is not None:
        out["tip_3d"] = float(np.linalg.norm(l3 - d3, axis=1).max() / np.linalg.norm(d3, axis=1).max())
    return out


def gravity_sag(theta2: float, theta3: float, shoulder, elbow, g: float = 0.981, n_modes: int = 12):
    """Linear sag (the FMU's ``sag_*``) and the FE static sag at a small g; the FE's sag at g scales from it."""
    fe = fe_gravity_sag(P, theta2=theta2, theta3=theta3, shoulder=shoulder, elbow=elbow, g=g)
    s = Arm3DStepper(Spec3D(P, Clamped(), shoulder, elbow, n_horizontal=4, n_vertical=n_modes), 0.0, theta2, theta3,
                     g=g, shared=False)
    y = s.outputs()
    return np.array([y["sag_x"], y["sag_y"], y["sag_z"]]), fe.tip_displacement


def pulse_errors_about_the_sag(name: str, g: float, *, elements_per_link: int = 32) -> dict[float, float]:
    """|3-D tip (dynamic part) - FE| / FE peak for the tau2 / tau3 pulse about the sag, keyed by the modes' gravity:
    0 (the linear sag about the unloaded arm) and g (gravity's stiffness); the FE (simulate_arm3d with gravity)
    starts at rest in its static sag, 20 + 20 modes, the case's step."""
    case = cases()[name]
    fe = simulate_arm3d(P, theta2=case.theta2, theta3=case.theta3, joint2=case.joint2, joint3=case.joint3,
                        gravity=True, g=g, t_end=case.t_end, step=STEP, elements_per_link=elements_per_link)
    t = fe.t
    dt = t[1] - t[0]
    tau2 = np.zeros_like(t) if case.tau2 is None else np.array([case.tau2(x) for x in t], dtype=float).ravel()
    tau3 = np.zeros_like(t) if case.tau3 is None else np.array([case.tau3(x) for x in t], dtype=float).ravel()
    ref = np.stack([fe.tip_horizontal, fe.tip_radial, fe.tip_vertical], axis=1)
    ref = ref - ref[0]
    out = {}
    for gs in (0.0, g):
        s = Arm3DStepper(Spec3D(P, Clamped(), case.shoulder, case.elbow, n_horizontal=20, n_vertical=20, gravity=gs),
                         0.0, case.theta2, case.theta3, g=g, shared=False)
        rows = [s.outputs()]
        for k in range(t.size - 1):
            rows.append(s.step(dt, theta1=0.0, theta2=case.theta2, theta3=case.theta3, tau2=tau2[k], tau3=tau3[k]))
        lin = np.array([[r["tip_horizontal"], r["tip_outward"], r["tip_vertical"]] for r in rows])
        lin = lin - lin[0]
        out[gs] = float(np.linalg.norm(lin - ref, axis=1).max() / np.linalg.norm(ref, axis=1).max())
    return out


def main() -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path("out")
    out.mkdir(exist_ok=True)
    rows = []
    ip = None
    for name, case in cases().items():
        fe = run_fe(case)
        lin = run_linear(case, fe.t)
        e = errors(fe, lin)
        rows.append((name, e, fe))
        if name == "inter-plane":
            ip = (fe, lin, run_linear(case, fe.t, coupling=False))
        print(f"{name:14s} " + "  ".join(f"{k} {100 * v:6.3f} %" for k, v in e.items())
              + f"   (FE peak 3-D {1e3 * np.linalg.norm(np.stack([fe.tip_horizontal, fe.tip_radial, fe.tip_vertical]), axis=0).max():.3f} mm)")
    fe, lin, honly = ip
    post = fe.t >= 2.0
    peak = np.abs(fe.tip_horizontal[post]).max()
    print(f"inter-plane, after t = 2 s: FE horizontal peak {1e3 * peak:.2f} mm; 3-D model "
          f"{1e3 * np.abs(lin['tip_horizontal'][post]).max():.2f} mm (max error "
          f"{100 * np.abs(lin['tip_horizontal'] - fe.tip_horizontal)[post].max() / peak:.2f} % of peak); horizontal-only "
          f"{1e3 * np.abs(honly['tip_horizontal'][post]).max():.2f} mm (max error "
          f"{100 * np.abs(honly['tip_horizontal'] - fe.tip_horizontal)[post].max() / peak:.2f} % of peak)")
    for th2, th3, sh, el in ((math.pi / 2, 0.0, Clamped(), Clamped()), (1.2, 0.8, SpringHinge(K=100.0), Clamped()),
                             (2.0, -0.6, Clamped(), SpringHinge(K=100.0))):
        lin_s, fe_s = gravity_sag(th2, th3, sh, el)
        print(f"gravity sag (g = 0.981) theta2 {math.degrees(th2):.0f} deg theta3 {math.degrees(th3):.0f} deg: linear "
              f"{np.round(1e3 * lin_s, 4)} mm, FE {np.round(1e3 * fe_s, 4)} mm, difference "
              f"{100 * np.linalg.norm(lin_s - fe_s) / np.linalg.norm(fe_s):.3f} %")
    fig, axs = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    axs[0].plot(fe.t, 1e3 * fe.tip_horizontal, "k", lw=2, label="exudyn FE (geometrically exact)")
    axs[0].plot(fe.t, 1e3 * lin["tip_horizontal"], "C0--", label="3-D model (FlexArm3D)")
    axs[0].plot(fe.t, 1e3 * honly["tip_horizontal"], "C3:", label="horizontal-only model (FlexArmHorizontal)")
    axs[0].set_ylabel("horizontal [mm]")
    axs[1].plot(fe.t, 1e3 * fe.tip_vertical, "k", lw=2, label="FE")
    axs[1].plot(fe.t, 1e3 * lin["tip_vertical"], "C0--", label="3-D model")
    axs[1].set_ylabel("vertical [mm]")
    axs[2].plot(fe.t, 1e3 * fe.tip_radial, "k", lw=2, label="FE")
    axs[2].plot(fe.t, 1e3 * lin["tip_outward"], "C0--", label="3-D model")
    axs[2].set_ylabel("outward [mm]")
    axs[2].set_xlabel("time [s]")
    for ax in axs:
        ax.axvspan(2.0, 3.0, color="0.9", zorder=0)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="upper left")
    axs[0].set_title("Joint 1 spun up to 1 rad/s in 2 s, then theta3 0 -> 60 deg in 1 s (shaded); clamped joints,\n"
                     "theta2 = 90 deg: tip deflection from the rigid arm", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "arm3d_fe.png", dpi=110)
    print(f"wrote {out / 'arm3d_fe.png'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
