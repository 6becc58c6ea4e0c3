"""Microseconds per communication step of the FlexArmHorizontal FMU, beside a plain numpy loop of the same math.

For 4 and 10 modes, at a constant configuration, with theta3 ramping (30 -> 60 deg over the
run) and with joint 1 moving (theta1 an oscillating slew given as samples: the rate jumps of the
piecewise-linear theta1 applied every step), the FMU runs in an fmpy ``FMU2Slave`` loop (setReal
of the seven inputs, doStep, getReal of the fifteen outputs per step) and through ``fmpy.simulate_fmu``; the baseline is a plain numpy
loop of the same math in this process (exact modal step and outputs; for the ramp also the
bilinear interpolation of the model between two grid nodes and the state transfer), with the
node data precomputed. A ramp's first run solves the grid nodes it crosses ("cold"); a second
run over the same angles finds them cached ("warm"). Speed is reported as ratios to numbers
measured in the same run, since the machines are noisy.

Run: ``python benchmarks/bench_fmu.py [--steps N] [--json]``.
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

from fmu import variables as fmu_variables  # noqa: E402
from fmu.build import build_fmu  # noqa: E402
from fmu.engine import step_coefficients  # noqa: E402
from fmu.driver import Slave, read_variables  # noqa: E402
from modal import ArmParameters, PinnedSpring, solve_modes  # noqa: E402
from modal.response import ModalModel  # noqa: E402

INPUTS = list(fmu_variables.INPUTS)
OUTPUTS = list(fmu_variables.OUTPUTS)
DT = 1e-3
TH2, TH3_A, TH3_B = math.pi / 2, math.radians(30.0), math.radians(60.0)


def _inputs(n: int, ramp: bool, a: float = TH3_A, b: float = TH3_B, *, slew: bool = False) -> np.ndarray:
    k = np.arange(n)
    u = np.zeros((n, len(INPUTS)))
    if slew:  # 0.05 rad back and forth with a 0.8 s period: theta1's slope changes at every sample
        u[:, 0] = 0.05 * np.sin(2 * math.pi * k * DT / 0.8)
    u[:, 1] = TH2
    u[:, 2] = a + (b - a) * (k + 1) / n if ramp else a
    u[:, 3] = np.where(k < 50, 1.0, 0.0)
    u[:, 4] = 0.1 * np.sin(0.01 * k)
    return u


def fmu2slave_loop(fmu, unzipdir, n_modes: int, u: np.ndarray) -> float:
    """Seconds per step of a host loop: setReal(inputs), doStep, getReal(outputs)."""
    with Slave(fmu, {"n_modes": n_modes}, unzipdir=unzipdir) as s:
        f = s.fmu
        ivr = [s.vr(n) for n in INPUTS]
        ovr = [s.vr(n) for n in OUTPUTS]
        rows = u.tolist()
        t0 = time.perf_counter()
        for k, row in enumerate(rows):
            f.setReal(ivr, row)
            f.doStep(currentCommunicationPoint=k * DT, communicationStepSize=DT)
            f.getReal(ovr)
        return (time.perf_counter() - t0) / len(rows)


def simulate(fmu, n_modes: int, n: int, ramp: bool, with_inputs: bool = True) -> float:
    """Seconds per step through fmpy.simulate_fmu (one output row per step).

    With ``with_inputs`` every input has a column in the input table (theta3 ramping or not), so
    fmpy sets all five inputs at every step, as a host would; without, no input table at all.
    """
    from fmpy import simulate_fmu

    table = None
    if with_inputs:
        table = np.zeros(2, dtype=[("time", float)] + [(k, float) for k in INPUTS])
        table["time"] = [0.0, n * DT]
        table["theta2"] = TH2
        table["theta3"] = [TH3_A, TH3_B] if ramp else TH3_A
    t0 = time.perf_counter()
    simulate_fmu(str(fmu), stop_time=n * DT, output_interval=DT, input=table, output=OUTPUTS,
                 start_values={"n_modes": n_modes, "theta3": TH3_A})
    return (time.perf_counter() - t0) / n


def _node(p, th3, n):
    m = solve_modes(p, theta2=TH2, theta3=th3, joint=PinnedSpring(K1=100.0), n_modes=n)
    mm = ModalModel(m)
    return m, np.concatenate([m.omega, mm.B.ravel(), mm.C.ravel(), mm.D.ravel()])


def numpy_loop(n_modes: int, u: np.ndarray, ramp: bool) -> float:
    """Seconds per step of the same math in a plain numpy loop (no FMI, no grid bookkeeping)."""
    p = ArmParameters.preset("paper")
    n = n_modes
    h = math.radians(1.0)
    m0, v0 = _node(p, TH3_A, n)
    m1, v1 = _node(p, TH3_A + h, n)
    P = m1.inner_product(m0)
    P = np.sign(np.diag(P))[:, None] * P
    S = -(P - P.T) / (2 * h)
    dv = v1 - v0
    sl = np.cumsum([0, n, 5 * n, 7 * n, 35])
    q, v = np.zeros(n), np.zeros(n)
    rows = u.tolist()
    cb, sb = math.cos(TH2), math.sin(TH2)
    t0 = time.perf_counter()
    th3_old = TH3_A
    c = step_coefficients(v0[:n], 0.0, DT)
    vec = v0
    for th1, th2, th3, tau, F, _w1, _a1 in rows:
        if ramp:
            s = ((th3 - TH3_A) / h) % 1.0  # stays within one cell's worth of interpolation work
            vec = v0 + s * dv
            X = (th3 - th3_old) * S
            Y = np.stack([q, v])
            XY = Y @ X.T
            Y = Y - XY + 0.5 * (XY @ X.T)
            q, v = Y[0], Y[1]
            th3_old = th3
            c = step_coefficients(vec[:n], 0.0, DT)
        B = vec[sl[1]:sl[2]].reshape(n, 5)
        C = vec[sl[2]:sl[3]].reshape(7, n)
        D = vec[sl[3]:sl[4]].reshape(7, 5)
        Q = B[:, 0] * tau + B[:, 1] * F
        q, v = c[0] * q + c[1] * v + c[4] * Q, c[2] * q + c[3] * v + c[5] * Q
        y = C @ q + D[:, 0] * tau + D[:, 1] * F
        r = p.L2 * sb + p.L3 * math.sin(th2 - th3)
        _ = (y.tolist(), r * math.cos(th1) - y[0] * math.sin(th1), p.L2 * cb + p.L3 * math.cos(th2 - th3))
    return (time.perf_counter() - t0) / len(rows)


def _best(fn, repeat: int) -> float:
    return min(fn() for _ in range(repeat))


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20000, help="communication steps per run (default 20000)")
    ap.add_argument("--repeat", type=int, default=3, help="runs per measurement, the best is kept (default 3)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    from fmpy import extract

    n, rep = args.steps, args.repeat
    results = {"steps": n, "dt": DT, "ramp_deg": [30.0, 60.0], "repeat": rep}
    with tempfile.TemporaryDirectory() as tmp:
        fmu = build_fmu(tmp)
        unzip = extract(str(fmu), os.path.join(tmp, "x"))
        for n_modes in (4, 10):
            r = {}
            r["numpy_constant_us"] = 1e6 * _best(lambda: numpy_loop(n_modes, _inputs(n, False), False), rep)
            r["numpy_ramp_us"] = 1e6 * _best(lambda: numpy_loop(n_modes, _inputs(n, True), True), rep)
            r["fmu2slave_constant_us"] = 1e6 * _best(lambda: fmu2slave_loop(fmu, unzip, n_modes, _inputs(n, False)), rep)
            r["fmu2slave_slew_us"] = 1e6 * _best(lambda: fmu2slave_loop(fmu, unzip, n_modes, _inputs(n, False, slew=True)),
                                                 rep)
            r["fmu2slave_ramp_cold_us"] = 1e6 * fmu2slave_loop(fmu, unzip, n_modes, _inputs(n, True))
            r["fmu2slave_ramp_warm_us"] = 1e6 * _best(lambda: fmu2slave_loop(fmu, unzip, n_modes, _inputs(n, True)), rep)
            # the tests' ramp: 0 -> 90 deg in 10 s at 1 ms (91 grid nodes in 10^4 steps)
            fast = _inputs(10000, True, 0.0, math.pi / 2)
            r["fmu2slave_fast_ramp_cold_us"] = 1e6 * fmu2slave_loop(fmu, unzip, n_modes, fast)
            r["fmu2slave_fast_ramp_warm_us"] = 1e6 * _best(lambda: fmu2slave_loop(fmu, unzip, n_modes, fast), rep)
            r["simulate_fmu_constant_no_input_us"] = 1e6 * _best(lambda: simulate(fmu, n_modes, n, False, False), rep)
            r["simulate_fmu_constant_us"] = 1e6 * _best(lambda: simulate(fmu, n_modes, n, False), rep)
            r["simulate_fmu_ramp_warm_us"] = 1e6 * _best(lambda: simulate(fmu, n_modes, n, True), rep)
            r["fmu2slave_over_numpy_constant"] = r["fmu2slave_constant_us"] / r["numpy_constant_us"]
            r["slew_over_constant"] = r["fmu2slave_slew_us"] / r["fmu2slave_constant_us"]
            r["fmu2slave_over_numpy_ramp_warm"] = r["fmu2slave_ramp_warm_us"] / r["numpy_ramp_us"]
            r["ramp_cold_over_constant"] = r["fmu2slave_ramp_cold_us"] / r["fmu2slave_constant_us"]
            r["ramp_warm_over_constant"] = r["fmu2slave_ramp_warm_us"] / r["fmu2slave_constant_us"]
            r["fast_ramp_cold_over_constant"] = r["fmu2slave_fast_ramp_cold_us"] / r["fmu2slave_constant_us"]
            r["simulate_fmu_ramp_over_constant"] = r["simulate_fmu_ramp_warm_us"] / r["simulate_fmu_constant_us"]
            r["simulate_fmu_steps_per_s_constant"] = 1e6 / r["simulate_fmu_constant_us"]
            results[f"{n_modes}_modes"] = r
    if args.json:
        print(json.dumps(results, indent=1))
    else:
        print(f"{n} steps of {DT:g} s, best of {rep}; ramp: theta3 30 -> 60 deg over the run (1 deg grid: 31 nodes); "
              "fast ramp: 0 -> 90 deg in 10^4 steps")
        for key in ("4_modes", "10_modes"):
            r = results[key]
            print(f"\n{key.replace('_', ' ')}:")
            for k, v in r.items():
                print(f"  {k:38s} {v:10.2f}")
    return results


if __name__ == "__main__":
    main()
