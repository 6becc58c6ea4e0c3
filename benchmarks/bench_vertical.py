"""Cost of a vertical (in-plane) solve against a horizontal one, measured in the same process.

Times ``solve_vertical_modes`` and ``solve_modes`` (4 modes) cold (a fresh search at each of 10 elbow
angles) and warm (a theta3 sweep in 1 degree steps, each solve seeded with the previous
frequencies), best of ``--repeat``, and reports the ratio of each vertical configuration to the
horizontal clamped and pinned (K1 = 100) solves. Run: ``python benchmarks/bench_vertical.py``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import timeit

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from modal import ArmParameters, Clamped, PinnedSpring, SpringHinge, solve_modes, solve_vertical_modes  # noqa: E402


def best(fn, number, repeat):
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    p = ArmParameters.preset("paper")
    sweep = [float(a) for a in np.radians(np.linspace(0.0, 90.0, 91))]
    cold_angles = sweep[::10]

    def timings(solve):
        def cold():
            for th3 in cold_angles:
                solve(th3, None)

        def warm():
            guess = None
            for th3 in sweep:
                guess = solve(th3, guess).omega

        return best(cold, 3, args.repeat) / len(cold_angles), best(warm, 1, args.repeat) / len(sweep)

    horizontal = {
        "clamped": lambda th3, g: solve_modes(p, theta2=math.pi / 2, theta3=th3, joint=Clamped(), n_modes=4, guess=g),
        "pinned K1=100": lambda th3, g: solve_modes(p, theta2=math.pi / 2, theta3=th3, joint=PinnedSpring(K1=100.0),
                                                    n_modes=4, guess=g),
    }
    S = SpringHinge(K=100.0)
    vertical = {
        "clamped/clamped": (Clamped(), Clamped()),
        "spring/clamped K=100": (S, Clamped()),
        "spring/spring K=100": (S, S),
    }
    res = {"horizontal": {}, "vertical": {}}
    for name, fn in horizontal.items():
        c, w = timings(fn)
        res["horizontal"][name] = {"cold_ms": c * 1e3, "warm_ms": w * 1e3}
    h_cold = min(v["cold_ms"] for v in res["horizontal"].values())
    h_warm = min(v["warm_ms"] for v in res["horizontal"].values())
    for name, (sh, el) in vertical.items():
        c, w = timings(lambda th3, g, sh=sh, el=el: solve_vertical_modes(p, theta3=th3, shoulder=sh, elbow=el,
                                                                          n_modes=4, guess=g))
        res["vertical"][name] = {"cold_ms": c * 1e3, "warm_ms": w * 1e3, "cold_over_horizontal": c * 1e3 / h_cold,
                                 "warm_over_horizontal": w * 1e3 / h_warm}
    if args.json:
        print(json.dumps(res, indent=1))
        return res
    print(f"{'configuration':34s} {'cold [ms]':>10} {'warm [ms]':>10} {'cold/H':>8} {'warm/H':>8}")
    for name, v in res["horizontal"].items():
        print(f"{'horizontal ' + name:34s} {v['cold_ms']:>10.2f} {v['warm_ms']:>10.2f}")
    for name, v in res["vertical"].items():
        print(f"{'vertical ' + name:34s} {v['cold_ms']:>10.2f} {v['warm_ms']:>10.2f} "
              f"{v['cold_over_horizontal']:>8.2f} {v['warm_over_horizontal']:>8.2f}")
    print("(ratios to the faster horizontal configuration of the same kind, cold or warm)")
    return res


if __name__ == "__main__":
    main()
