"""The cost of the modes about the sag, as ratios to the gravity-free solves in the same process.

For a spread of configurations (theta2, theta3, joints) it times, best of ``--repeat`` interleaved rounds:

- horizontal: ``solve_modes`` without gravity (the baseline), with the preload alone (``gravity=``), with the
  coupling, and about the exact sag (``sag=True``), and the sag itself (``modal.gravity.SaggedState``);
- vertical: ``solve_vertical_modes`` without gravity (the baseline), with the preload alone, and about the exact
  sag (``sag=True``, ``modal.vertical_sag``).

Run:  python benchmarks/bench_gravity_modes.py [--n 4] [--repeat 3] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from modal import ArmParameters, Clamped, PinnedSpring, SpringHinge, solve_modes, solve_vertical_modes  # noqa: E402
from modal.gravity import SaggedState  # noqa: E402

G = 9.81
CONFIGS = [(math.pi / 2, 0.0), (math.pi / 2, 1.0), (1.2, -0.6), (2.2, 0.4)]


def _best(fn, repeat: int) -> float:
    out = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
    return min(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=4, help="modes per solve (default 4)")
    ap.add_argument("--repeat", type=int, default=3, help="rounds; the best is kept (default 3)")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    p = ArmParameters.preset()
    joint, sh, el = PinnedSpring(K1=100.0, root_twist=True), SpringHinge(K=100.0), Clamped()
    rows = []
    for th2, th3 in CONFIGS:
        h = dict(theta2=th2, theta3=th3, joint=joint, n_modes=a.n)
        v = dict(theta3=th3, shoulder=sh, elbow=el, n_modes=a.n)
        cases = {
            "horizontal, no gravity": lambda: solve_modes(p, **h),
            "horizontal, preload": lambda: solve_modes(p, gravity=G, **h),
            "horizontal, coupling": lambda: solve_modes(p, gravity=G, coupling=True, **h),
            "horizontal, about the sag": lambda: solve_modes(p, gravity=G, sag=True, **h),
            "the sag (SaggedState)": lambda: SaggedState(p, th2, th3, G),
            "vertical, no gravity": lambda: solve_vertical_modes(p, **v),
            "vertical, preload": lambda: solve_vertical_modes(p, gravity=G, theta2=th2, **v),
            "vertical, about the sag": lambda: solve_vertical_modes(p, gravity=G, theta2=th2, sag=True, **v),
        }
        t = {k: _best(f, a.repeat) for k, f in cases.items()}
        rows.append({"theta2_deg": math.degrees(th2), "theta3_deg": math.degrees(th3), "seconds": t})
    keys = list(rows[0]["seconds"])
    med = {k: float(np.median([r["seconds"][k] for r in rows])) for k in keys}
    base = {k: med["horizontal, no gravity"] if not k.startswith("vertical") else med["vertical, no gravity"]
            for k in keys}
    if a.json:
        print(json.dumps({"n_modes": a.n, "rows": rows, "median_s": med,
                          "ratio_to_gravity_free": {k: med[k] / base[k] for k in keys}}, indent=1))
        return 0
    print(f"{a.n} modes, pinned K1 = 100 (root twist), vertical: servo shoulder K2 = 100, clamped elbow; "
          f"median over {len(rows)} configurations of the best of {a.repeat}")
    print(f"{'solve':32s} {'ms':>9s}  ratio to the gravity-free solve of its plane")
    for k in keys:
        print(f"{k:32s} {1e3 * med[k]:9.2f}  {med[k] / base[k]:7.1f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
