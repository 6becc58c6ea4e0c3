"""What the guard in front of pythonfmu's binary costs per communication step (fmu/guard/fmi2_guard.c).

The same FlexArmHorizontal FMU built twice, with the guard (the default) and without (``guard=False``),
runs the same fmpy ``FMU2Slave`` loop (setReal of the inputs, doStep, getReal of the outputs) in
alternating rounds in this process; the result is the ratio guarded / unguarded of the best round
of each (the machines are noisy: never an absolute time).

Run: ``python benchmarks/bench_guard.py [--steps N] [--rounds R] [--json]``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import tempfile
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

from fmu import variables as fmu_variables  # noqa: E402
from fmu.build import build_fmu  # noqa: E402
from fmu.driver import Slave  # noqa: E402

INPUTS = list(fmu_variables.INPUTS)
OUTPUTS = list(fmu_variables.OUTPUTS)


def seconds_per_step(fmu, steps: int) -> float:
    with Slave(fmu, {"n_modes": 10}) as s:
        f = s.fmu
        ivr = [s.vr(n) for n in INPUTS]
        ovr = [s.vr(n) for n in OUTPUTS]
        u = [0.0, math.pi / 2, math.pi / 6, 0.0, 0.0, 0.0, 0.0]
        t, dt = 0.0, 1e-3
        t0 = time.perf_counter()
        for k in range(steps):
            u[3] = 1.0 if k < 50 else 0.0
            f.setReal(ivr, u)
            f.doStep(currentCommunicationPoint=t, communicationStepSize=dt)
            f.getReal(ovr)
            t += dt
        return (time.perf_counter() - t0) / steps


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=5000)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as d:
        guarded = build_fmu(os.path.join(d, "g"))
        plain = build_fmu(os.path.join(d, "p"), guard=False)
        best = {"guarded": math.inf, "unguarded": math.inf}
        for _ in range(args.rounds):
            best["guarded"] = min(best["guarded"], seconds_per_step(guarded, args.steps))
            best["unguarded"] = min(best["unguarded"], seconds_per_step(plain, args.steps))
    ratio = best["guarded"] / best["unguarded"]
    if args.json:
        print(json.dumps({"ratio_guarded_over_unguarded": ratio, "steps": args.steps, "rounds": args.rounds}))
    else:
        print(f"FlexArmHorizontal, 10 modes, FMU2Slave loop (set 7 inputs, doStep, get {len(OUTPUTS)} outputs), "
              f"best of {args.rounds} rounds of {args.steps} steps: guarded / unguarded = {ratio:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
