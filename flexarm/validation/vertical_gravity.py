"""Gravity's axial preload in the vertical subsystem: the frequency shift table, and the cost of a gravity solve.

Prints, for link 2 standing (theta2 = 0) and hanging (theta2 = 180 deg), link 3 horizontal
(theta3 = 90 deg), K = 100 N m/rad, g = 9.81 m/s^2, the shift of f1..f5 of each joint set against
the gravity-off model (the spec's K_G rows are the standing ones), the first-order estimate of f1
(``d(w^2) = sum int N w'^2`` of the gravity-off modes), and the time of a cold
``solve_vertical_modes`` with gravity against one without (best of ``--repeat``; 5 and 30 modes).
Run: ``python -m flexarm.validation.vertical_gravity [--json]``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import timeit

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from modal import ArmParameters, Clamped, SpringHinge, solve_vertical_modes  # noqa: E402
from modal.vertical import PreloadedVerticalFrequencyEquation  # noqa: E402

G = 9.81
JOINTS = {"clamped/clamped": (Clamped(), Clamped()), "spring/clamped": (SpringHinge(K=100.0), Clamped()),
          "clamped/spring": (Clamped(), SpringHinge(K=100.0)), "spring/spring": (SpringHinge(K=100.0), SpringHinge(K=100.0))}


def first_order_f1(p, theta2, theta3, sh, el) -> float:
    """First-order relative shift of f1 [%]: d(w^2) / (2 w^2) with d(w^2) = sum int N (w')^2."""
    m = solve_vertical_modes(p, theta3=theta3, shoulder=sh, elbow=el, n_modes=1)
    eq = PreloadedVerticalFrequencyEquation(p, theta3, sh, el, gravity=G, theta2=theta2)
    t, wq = np.polynomial.legendre.leggauss(160)
    u = 0.5 * (t + 1.0)
    d = (0.5 * p.L2 * (m.w2(u * p.L2, derivative=1) ** 2 * eq.member2.N(u * p.L2)) @ wq
         + 0.5 * p.L3 * (m.w3(u * p.L3, derivative=1) ** 2 * eq.member3.N(u * p.L3)) @ wq)
    return float(100.0 * 0.5 * d[0] / m.omega[0] ** 2)


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    p = ArmParameters.preset("paper")
    th3 = math.radians(90.0)
    out = {"g": G, "theta3_deg": 90.0, "K": 100.0, "rows": [], "timing": []}
    for theta2, label in ((0.0, "standing"), (math.pi, "hanging")):
        for name, (sh, el) in JOINTS.items():
            off = solve_vertical_modes(p, theta3=th3, shoulder=sh, elbow=el, n_modes=5)
            on = solve_vertical_modes(p, theta3=th3, shoulder=sh, elbow=el, n_modes=5, gravity=G, theta2=theta2)
            shift = 100.0 * (on.frequencies_hz / off.frequencies_hz - 1.0)
            out["rows"].append({"link2": label, "joints": name, "f_off_hz": off.frequencies_hz.tolist(),
                                "shift_percent": shift.tolist(),
                                "first_order_f1_percent": first_order_f1(p, theta2, th3, sh, el)})
    for n in (5, 30):
        for name, (sh, el) in JOINTS.items():
            def off(sh=sh, el=el, n=n):
                solve_vertical_modes(p, theta3=th3, shoulder=sh, elbow=el, n_modes=n)

            def on(sh=sh, el=el, n=n):
                solve_vertical_modes(p, theta3=th3, shoulder=sh, elbow=el, n_modes=n, gravity=G, theta2=0.3)

            t_off = min(timeit.repeat(off, number=3, repeat=args.repeat)) / 3
            t_on = min(timeit.repeat(on, number=1, repeat=args.repeat))
            out["timing"].append({"n_modes": n, "joints": name, "off_s": t_off, "gravity_s": t_on,
                                  "ratio": t_on / t_off})
    if args.json:
        print(json.dumps(out, indent=2))
        return out
    print(f"Frequency shift with gravity's axial preload (g = {G}, theta3 = 90 deg, K = 100 N m/rad), % of the "
          "gravity-off frequency")
    print(f"{'link 2':9s} {'joints':16s} " + " ".join(f"{'f' + str(k):>7s}" for k in range(1, 6))
          + "   f1 first order")
    for r in out["rows"]:
        print(f"{r['link2']:9s} {r['joints']:16s} " + " ".join(f"{v:7.2f}" for v in r["shift_percent"])
              + f"   {r['first_order_f1_percent']:7.2f}")
    print("\nCost of a cold solve (theta3 = 90 deg; gravity: theta2 = 0.3 rad)")
    print(f"{'n_modes':>7s} {'joints':16s} {'off [ms]':>9s} {'gravity [ms]':>13s} {'ratio':>6s}")
    for t in out["timing"]:
        print(f"{t['n_modes']:7d} {t['joints']:16s} {1e3 * t['off_s']:9.2f} {1e3 * t['gravity_s']:13.1f} "
              f"{t['ratio']:6.1f}")
    return out


if __name__ == "__main__":
    main()
