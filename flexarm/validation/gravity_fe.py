"""The in-plane modes and statics about the sag, and FlexArm3D's static sag, against the exudyn arm about its own sag.

Run:  .venv/bin/python -m flexarm.validation.gravity_fe      (about 2 minutes)

1. ``solve_vertical_modes(..., gravity=9.81, theta2=, sag=True)`` (docs/model.md 12.6) against the exudyn arm's
   in-plane modes about its sag (``fe_reference.gravity.solve_fe_gravity_modes(plane="vertical")``, Richardson
   32/64): the shift of f1..f5 in % for both, and model - FE in percentage points; the preload alone beside it.
2. ``SaggedVerticalEquation.static_response``'s in-plane tip compliance against exudyn's nonlinear static
   solutions about its sag (central differences under +-2 mN), at 32 and 64 elements.
3. FlexArm3D's static sag (``fmu.engine3d.Arm3DStepper``, gravity's stiffness on: the exact elastica; off: the
   linear sag about the unloaded arm) against ``fe_reference.arm3d.fe_gravity_sag`` (32 elements), g/10 and g.
4. tau2 / tau3 pulses about the sag against the exudyn arm (flexarm/validation/arm3d_fe.py's cases), g/10 and g.
"""

from __future__ import annotations

import math
import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from fe_reference.arm3d import fe_gravity_sag  # noqa: E402
from fe_reference.compare import richardson  # noqa: E402
from fe_reference.gravity import solve_fe_gravity_modes, static_response  # noqa: E402
from fmu.engine3d import Arm3DStepper, Spec3D  # noqa: E402
from modal import ArmParameters, Clamped, SpringHinge, solve_vertical_modes  # noqa: E402
from modal.vertical_sag import SaggedVerticalEquation  # noqa: E402

P = ArmParameters.preset()
G = 9.81
S = SpringHinge
MODES = [(math.pi / 2, 60, S(K=100.0), S(K=100.0)), (math.pi / 2, 30, S(K=100.0), S(K=100.0)),
         (0.0, 90, Clamped(), Clamped()), (math.pi / 2, 0, Clamped(), Clamped()), (1.2, 46, S(K=100.0), Clamped()),
         (0.0, 90, S(K=100.0), S(K=100.0)), (2.6, -23, Clamped(), S(K=50.0))]
COMPLIANCE = [(math.pi / 2, 0.5, S(K=200.0), S(K=100.0)), (1.2, 0.8, S(K=100.0), Clamped()),
              (0.4, 1.3, Clamped(), Clamped())]
SAG = [(1.2, 0.8, S(K=100.0), Clamped()), (2.0, -0.6, Clamped(), S(K=100.0)), (1.2, 0.8, S(K=100.0), S(K=100.0))]


def _fmt(v, w=7, d=3):
    return " ".join(f"{x:+{w}.{d}f}" for x in v)


def main() -> int:
    print("1. in-plane modes about the sag, shift of f1..f5 [%] (FE Richardson 32/64) and model - FE [pp]")
    worst = worst_pre = 0.0
    for th2, th3_deg, sh, el in MODES:
        kw = dict(theta3=math.radians(th3_deg), shoulder=sh, elbow=el, n_modes=5)
        fe = {g: richardson(*[solve_fe_gravity_modes(P, theta2=th2, plane="vertical", g=g, elements_per_link=m,
                                                     **kw).frequencies_hz for m in (32, 64)], ratio=2.0)
              for g in (0.0, G)}
        off = solve_vertical_modes(P, **kw).frequencies_hz
        sag = 100 * (solve_vertical_modes(P, gravity=G, theta2=th2, sag=True, **kw).frequencies_hz / off - 1)
        pre = 100 * (solve_vertical_modes(P, gravity=G, theta2=th2, **kw).frequencies_hz / off - 1)
        shift = 100 * (fe[G] / fe[0.0] - 1)
        worst, worst_pre = max(worst, np.abs(sag - shift).max()), max(worst_pre, np.abs(pre - shift).max())
        print(f"theta2 {math.degrees(th2):5.1f}, theta3 {th3_deg:+4d}, {sh!r}/{el!r}\n  FE {_fmt(shift)}\n"
              f"  model - FE {_fmt(sag - shift, 8, 4)} | preload alone - FE {_fmt(pre - shift)}")
    print(f"largest |model - FE| {worst:.4f} pp (the preload alone: {worst_pre:.2f} pp)\n")
    print("2. in-plane tip compliance about the sag (outward/up): largest |model - FE| / largest entry")
    for th2, th3, sh, el in COMPLIANCE:
        eq = SaggedVerticalEquation(P, th2, th3, sh, el, gravity=G)
        C = np.array([eq.static_response(tip_force=e)["tip"] for e in np.eye(2)]).T
        errs = []
        for m in (32, 64):
            r = solve_fe_gravity_modes(P, theta2=th2, theta3=th3, joint=Clamped(), shoulder=sh, elbow=el, n_modes=1,
                                       elements_per_link=m, plane="vertical")
            mod = r.model
            tip = mod.node_coordinates(mod.nodes3[-1])[:3]
            Cf = np.zeros((2, 2))
            for k, d in enumerate(np.eye(3)[:2]):
                Cf[:, k] = ((static_response(mod, 2e-3 * d) - static_response(mod, -2e-3 * d)) / 4e-3)[tip][:2]
            errs.append(np.abs(C - Cf).max() / np.abs(C).max())
        print(f"theta2 {th2:.2f}, theta3 {th3:+.2f}: 32 el {errs[0]:.2e}, 64 el {errs[1]:.2e}")
    print("\n3. FlexArm3D's static sag against the exudyn sag (32 el): |model - FE| / |FE| [%]")
    for th2, th3, sh, el in SAG:
        for g in (G / 10, G):
            fe = fe_gravity_sag(P, theta2=th2, theta3=th3, shoulder=sh, elbow=el, g=g).tip_displacement
            row = []
            for gs in (g, 0.0):
                s = Arm3DStepper(Spec3D(P, Clamped(), sh, el, n_horizontal=4, n_vertical=12, gravity=gs), 0.0, th2,
                                 th3, g=g, shared=False)
                y = s.outputs()
                row.append(100 * np.linalg.norm(np.array([y["sag_x"], y["sag_y"], y["sag_z"]]) - fe) / np.linalg.norm(fe))
            print(f"theta2 {th2:.2f}, theta3 {th3:+.2f}, {sh!r}/{el!r}, g = {g:.3g}: gravity stiffness (exact sag) "
                  f"{row[0]:.4f} %, linear sag {row[1]:.3f} %")
    print("\n4. joint pulses about the sag: 3-D tip error of the FE's peak [%]")
    from . import arm3d_fe

    for name in ("tau2 pulse", "tau3 pulse"):
        for g in (G / 10, G):
            e = arm3d_fe.pulse_errors_about_the_sag(name, g)
            print(f"{name}, g = {g:.3g}: gravity stiffness {100 * e[g]:.2f} %, linear sag {100 * e[0.0]:.2f} %")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
