"""Wall time of the analytic mode solve against the exudyn FE build + eigen-solve (16/32/64 el), with errors.

Run: ``OMP_NUM_THREADS=1 python benchmarks/bench_fe_vs_analytic.py [--repeat N] [--json]``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from modal import ArmParameters, Clamped, PinnedSpring, solve_modes  # noqa: E402

from fe_reference import analytic_joint, build_arm_model, horizontal_system, solve_fe_modes  # noqa: E402
from fe_reference.modes import _eigen  # noqa: E402

__all__ = ["CONFIGS", "MESHES", "bench", "main"]

#: The benchmarked configurations (label, theta2, theta3, joint).
CONFIGS = (
    ("clamped th2=90 th3=45", math.radians(90), math.radians(45), Clamped()),
    ("pinned K1=100 th2=60 th3=30", math.radians(60), math.radians(30), PinnedSpring(100.0)),
)
#: Elements per link of the FE runs.
MESHES = (16, 32, 64)
N_MODES = 4


def _median_time(fn, repeat: int) -> tuple[float, object]:
    out = fn()  # warm-up (imports, caches)
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def bench(repeat: int = 7) -> list[dict]:
    """Median wall times [s] and max relative frequency errors of the first four modes.

    Returns
    -------
    list of dict
        One per configuration: ``analytic_s`` and per mesh ``fe_s`` (build + linearize +
        eigen-solve + self-check, i.e. :func:`solve_fe_modes`), ``build_s``, ``linearize_s``,
        ``eigen_s`` and ``max_error``.
    """
    p = ArmParameters.preset("paper")
    rows = []
    for label, t2, t3, joint in CONFIGS:
        aj = analytic_joint(joint, t2, True)
        t_an, an = _median_time(lambda: solve_modes(p, theta2=t2, theta3=t3, joint=aj, n_modes=N_MODES), repeat)
        row = {"config": label, "analytic_s": t_an, "f_hz": an.frequencies_hz.tolist(), "fe": []}
        for n in MESHES:
            t_fe, fe = _median_time(lambda: solve_fe_modes(p, theta2=t2, theta3=t3, joint=joint, n_modes=N_MODES,
                                                           elements_per_link=n), repeat)
            t_b, model = _median_time(lambda: build_arm_model(p, theta2=t2, theta3=t3, joint=joint,
                                                              elements_per_link=n), repeat)
            t_l, hs = _median_time(lambda: horizontal_system(model), repeat)
            t_e, _ = _median_time(lambda: _eigen(hs, N_MODES), repeat)
            err = float(np.abs(fe.frequencies_hz / an.frequencies_hz - 1).max())
            row["fe"].append({"elements_per_link": n, "fe_s": t_fe, "build_s": t_b, "linearize_s": t_l,
                              "eigen_s": t_e, "ratio": t_fe / t_an, "max_error": err,
                              "horizontal_dofs": int(hs.mass_matrix.shape[0])})
        rows.append(row)
    return rows


def main(argv: list[str] | None = None) -> int:
    """Print the benchmark table (or JSON)."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=7, help="timed repetitions per item (median reported)")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    if a.repeat < 1:
        raise SystemExit(f"--repeat = {a.repeat} is out of range: it must be >= 1")
    rows = bench(a.repeat)
    if a.json:
        print(json.dumps(rows, indent=1))
        return 0
    print(f"first {N_MODES} horizontal modes, preset 'paper', OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS')}, "
          f"median of {a.repeat}")
    for r in rows:
        print(f"\n{r['config']}: analytic solve_modes {1e3 * r['analytic_s']:.2f} ms")
        print(f"  {'el/link':>7s} {'dofs':>5s} {'FE total':>9s} {'build':>7s} {'linearize':>9s} {'eigen':>7s} "
              f"{'FE/analytic':>11s} {'max|f_FE/f-1|':>13s}")
        for f in r["fe"]:
            print(f"  {f['elements_per_link']:7d} {f['horizontal_dofs']:5d} {1e3 * f['fe_s']:7.1f}ms "
                  f"{1e3 * f['build_s']:5.1f}ms {1e3 * f['linearize_s']:7.1f}ms {1e3 * f['eigen_s']:5.1f}ms "
                  f"{f['ratio']:10.1f}x {f['max_error']:13.2e}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
