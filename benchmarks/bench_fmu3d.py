"""Cost per communication step of the FlexArm3D FMU against the FlexArmHorizontal FMU, measured in one process.

Both FMUs run in an fmpy ``FMU2Slave`` host loop (setReal of every input, doStep, getReal of every
output but the frequencies), dt = 1 ms, 4 modes per plane (FlexArm3D: 4 horizontal + 4 vertical),
the default arm (pinned joint 1, K1 = 100 N m/rad; FlexArm3D: servo joints 2 and 3, K = 100 N m/rad),
theta2 = 90 deg, theta3 = 30 deg; the loads vary every step. Cases:

- ``constant``: joints at rest (FlexArm3D: gravity off, then on);
- ``slew``: joint 1 oscillating (0.05 rad, 0.8 s period) given as theta1 samples, so every step has a
  rate jump and, in FlexArm3D, the inter-plane coupling's implicit step;
- ``ramp``: theta3 30 -> 60 deg over the run (grid nodes warm: the same run done once before).

The result is the ratio FlexArm3D / FlexArmHorizontal per case (the baseline is measured in the same
run, since the machines are noisy); no timing is asserted anywhere.

Run: ``python benchmarks/bench_fmu3d.py [--steps N] [--json]``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import tempfile
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from fmu import variables as hv  # noqa: E402
from fmu import variables3d as v3  # noqa: E402
from fmu.build import build_fmu  # noqa: E402
from fmu.driver import Slave  # noqa: E402

__all__ = ["main", "host_loop", "inputs_for"]

DT = 1e-3
TH2, TH3_A, TH3_B = math.pi / 2, math.radians(30.0), math.radians(60.0)
H_OUT = [n for n in hv.OUTPUTS if not n.startswith("f")]
D_OUT = list(v3.OUTPUTS_3D)


def inputs_for(names, n: int, case: str) -> np.ndarray:
    """Inputs (rows per step, columns ``names``) of a case: joint angles and varying loads."""
    k = np.arange(n)
    cols = {name: np.zeros(n) for name in names}
    cols["theta2"] = np.full(n, TH2)
    cols["theta3"] = TH3_A + (TH3_B - TH3_A) * (k + 1) / n if case == "ramp" else np.full(n, TH3_A)
    if case == "slew":
        cols["theta1"] = 0.05 * np.sin(2 * math.pi * k * DT / 0.8)
    cols["tau1"] = np.where(k < 50, 1.0, 0.0)
    for name in ("tip_force", "tip_force_y", "tip_force_z", "tau2", "tau3"):
        if name in cols:
            cols[name] = 0.1 * np.sin(0.01 * k)
    return np.stack([cols[name] for name in names], axis=1)


def host_loop(fmu, unzipdir, start: dict, inputs, outputs, u: np.ndarray) -> float:
    """Seconds per step of ``setReal(inputs); doStep; getReal(outputs)``."""
    with Slave(fmu, start, unzipdir=unzipdir) as s:
        f = s.fmu
        ivr = [s.vr(n) for n in inputs]
        ovr = [s.vr(n) for n in outputs]
        rows = u.tolist()
        t = 0.0
        t0 = time.perf_counter()
        for row in rows:
            f.setReal(ivr, row)
            f.doStep(currentCommunicationPoint=t, communicationStepSize=DT)
            f.getReal(ovr)
            t += DT
        return (time.perf_counter() - t0) / len(rows)


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    from fmpy import extract

    tmp = tempfile.mkdtemp(prefix="bench_fmu3d_")
    fh, f3 = build_fmu(tmp), build_fmu(tmp, model="3d")
    uh, u3 = extract(str(fh)), extract(str(f3))
    n = args.steps
    results = {}
    cases = [("constant", {}, {}), ("constant, gravity on", {}, {"gravity": True}), ("slew", {}, {}),
             ("ramp", {}, {})]
    for label, sv_h, sv_3 in cases:
        case = label.split(",")[0]
        a = inputs_for(hv.INPUTS, n, case)
        b = inputs_for(v3.INPUTS, n, case)
        if case == "ramp":  # warm the grid nodes the ramp crosses (shared per process)
            host_loop(fh, uh, {"n_modes": 4, **sv_h}, hv.INPUTS, H_OUT, a)
            host_loop(f3, u3, {"n_modes": 4, "n_modes_vertical": 4, **sv_3}, v3.INPUTS, D_OUT, b)
        th = t3 = math.inf
        for _ in range(args.repeat):  # interleaved, so that a burst of load on the machine hits both
            th = min(th, host_loop(fh, uh, {"n_modes": 4, **sv_h}, hv.INPUTS, H_OUT, a))
            t3 = min(t3, host_loop(f3, u3, {"n_modes": 4, "n_modes_vertical": 4, **sv_3}, v3.INPUTS, D_OUT, b))
        results[label] = {"horizontal_us": 1e6 * th, "3d_us": 1e6 * t3, "ratio": t3 / th}
    if args.json:
        print(json.dumps(results, indent=1))
    else:
        print(f"FMU2Slave host loop, {n} steps of {DT * 1e3:g} ms, best of {args.repeat}, 4 modes per plane")
        print(f"{'case':24s} {'FlexArmHorizontal [us]':>24s} {'FlexArm3D [us]':>16s} {'ratio':>7s}")
        for label, r in results.items():
            print(f"{label:24s} {r['horizontal_us']:24.1f} {r['3d_us']:16.1f} {r['ratio']:7.2f}")
    return results


if __name__ == "__main__":
    main()
