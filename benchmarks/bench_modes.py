"""Time per solve_modes call (4 modes): cold, and along a theta3 sweep seeded by the previous step.

Reported as microseconds per call and as ratios to a baseline measured in the same process (a
dense 11x11 determinant batch, the unit of work of one polishing iteration), since the
machines are noisy. Run: ``python benchmarks/bench_modes.py [--repeat N]``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import timeit

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from modal import ArmParameters, Clamped, PinnedSpring, solve_modes  # noqa: E402


def best(fn, number, repeat):
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    p = ArmParameters.preset("paper")
    H = np.random.default_rng(0).normal(size=(4, 11, 11))
    baseline = best(lambda: np.linalg.det(H), 2000, args.repeat)
    results = {"baseline_det_batch_us": baseline * 1e6}
    sweep = np.radians(np.linspace(0.0, 90.0, 91))
    for label, joint in (("clamped", Clamped()), ("pinned K1=100", PinnedSpring(K1=100.0)),
                         ("pinned K1=100 root twist, theta2=60", PinnedSpring(K1=100.0, root_twist=True))):
        th2 = math.radians(60.0) if "twist" in label else math.pi / 2

        def cold():
            for th3 in sweep[::10]:
                solve_modes(p, theta2=th2, theta3=float(th3), joint=joint, n_modes=4)

        def warm():
            guess = None
            for th3 in sweep:
                guess = solve_modes(p, theta2=th2, theta3=float(th3), joint=joint, n_modes=4, guess=guess).omega

        t_cold = best(cold, 3, args.repeat) / len(sweep[::10])
        t_warm = best(warm, 1, args.repeat) / len(sweep)
        results[label] = {"cold_us": t_cold * 1e6, "warm_us": t_warm * 1e6,
                          "cold_over_baseline": t_cold / baseline, "warm_over_baseline": t_warm / baseline}
    if args.json:
        print(json.dumps(results, indent=1))
    else:
        print(f"baseline (np.linalg.det of 4 x 11 x 11): {baseline * 1e6:.1f} us")
        print(f"{'configuration':38s} {'cold [us]':>10} {'warm [us]':>10} {'cold/base':>10} {'warm/base':>10}")
        for k, v in results.items():
            if isinstance(v, dict):
                print(f"{k:38s} {v['cold_us']:>10.0f} {v['warm_us']:>10.0f} {v['cold_over_baseline']:>10.0f} "
                      f"{v['warm_over_baseline']:>10.0f}")
    return results


if __name__ == "__main__":
    main()
