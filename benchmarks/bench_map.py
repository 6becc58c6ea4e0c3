"""The batch solver of a workspace map against solve_modes one by one, in the same process.

A 50 x 50 theta2 x theta3 map (pinned joint, K1 = 100, 4 modes + 2 guard modes): the whole map
with ``modal.maps.workspace_map`` (batch roots, shape vectors, MAC tracking) per configuration,
against ``solve_modes`` (cold, and seeded with the previous point's roots as ``flexarm sweep`` does)
on a random sample of the same configurations with the same number of modes. Prints the
per-configuration ratios and the largest root difference.

    OMP_NUM_THREADS=1 python benchmarks/bench_map.py [--n 50] [--sample 100]
"""

import argparse
import math
import time

import numpy as np

from modal import ArmParameters, PinnedSpring, solve_modes
from modal.maps import workspace_map


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=50, help="grid points per angle")
    ap.add_argument("--sample", type=int, default=100, help="configurations solved one by one")
    args = ap.parse_args()
    p, joint = ArmParameters.preset(), PinnedSpring(K1=100.0)
    t2 = np.radians(np.linspace(30.0, 150.0, args.n))
    t3 = np.radians(np.linspace(0.0, 180.0, args.n))
    workspace_map(p, t2[:3], t3[:3], joint=joint)  # warm-up (imports, caches)
    t = time.perf_counter()
    wm = workspace_map(p, t2, t3, joint=joint, n_modes=4, guard=2)
    t_batch = (time.perf_counter() - t) / t2.size / t3.size
    T2, T3 = np.meshgrid(t2, t3, indexing="ij")
    idx = np.sort(np.random.default_rng(1).choice(T2.size, args.sample, replace=False))
    t = time.perf_counter()
    ref = np.array([solve_modes(p, theta2=T2.flat[i], theta3=T3.flat[i], joint=joint, n_modes=6).omega for i in idx])
    t_cold = (time.perf_counter() - t) / idx.size
    row = T3[0]  # one theta3 row, seeded one by one
    t = time.perf_counter()
    guess = None
    for th3 in row:
        guess = solve_modes(p, theta2=t2[0], theta3=th3, joint=joint, n_modes=6, guess=guess).omega
    t_seeded = (time.perf_counter() - t) / row.size
    err = np.abs(wm.frequencies_hz.reshape(-1, 6)[idx] * 2 * math.pi - ref) / ref
    print(f"{args.n} x {args.n} map, 6 modes per configuration (4 tracked + 2 guard), fallbacks {wm.fallback}")
    print(f"  workspace_map          {t_batch * 1e6:8.0f} us per configuration (roots, shapes, tracking)")
    print(f"  solve_modes, cold      {t_cold * 1e6:8.0f} us   ratio {t_cold / t_batch:5.1f}x")
    print(f"  solve_modes, seeded    {t_seeded * 1e6:8.0f} us   ratio {t_seeded / t_batch:5.1f}x")
    print(f"  largest relative root difference over {idx.size} configurations: {err.max():.1e}")


if __name__ == "__main__":
    main()
