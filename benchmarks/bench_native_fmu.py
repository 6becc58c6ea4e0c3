"""Microseconds per communication step of FlexArmHorizontalNative (C) beside the pythonfmu FlexArmHorizontal.

Both FMUs are built in this run. Measured, for 4 and 10 modes, at a constant configuration and
with theta3 ramping 30 -> 60 deg over the run (first run "cold": the grid nodes it crosses are
solved; the ramp back "warm": they are cached):

- the native FMU in the plain C host (no Python in the process): ``fmi2DoStep`` alone, and a
  host step (setReal of the five inputs, doStep, getReal of the twelve outputs);
- both FMUs in an fmpy ``FMU2Slave`` loop (the same host step, driven from Python);
- one grid-node solve (modes, B, C, D with the exact static correction) by the C solver, called
  through ctypes, against ``modal.solve_modes`` + ``ModalModel`` (what the pythonfmu FMU does).

Speed is reported as ratios to the pythonfmu FMU measured in the same run (the machines are
noisy); the C host at 4 modes and constant configuration aims at <= 1 us per step.

Run: ``python benchmarks/bench_native_fmu.py [--steps N] [--json]``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import tempfile
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

from fmpy import extract  # noqa: E402

from fmu import variables as fmu_variables  # noqa: E402
from fmu.build import build_fmu  # noqa: E402
from fmu.native import testing as nt  # noqa: E402
from fmu.testing import Slave, read_variables  # noqa: E402

INPUTS = list(fmu_variables.INPUTS)
OUTPUTS = list(fmu_variables.OUTPUTS)
DT = 1e-3
TH2, TH3_A, TH3_B = math.pi / 2, math.radians(30.0), math.radians(60.0)


def fmu2slave_loop(fmu, unzipdir, n_modes: int, n: int, ramp: bool) -> tuple[float, float]:
    """Seconds per host step in an FMU2Slave loop: (constant or cold ramp, warm ramp back or nan)."""
    with Slave(fmu, {"n_modes": n_modes, "theta3": TH3_A}, unzipdir=unzipdir) as s:
        f = s.fmu
        ivr = [s.vr(k) for k in INPUTS]
        ovr = [s.vr(k) for k in OUTPUTS]

        def run(a, b, k0):
            rows = [[0.1, TH2, (a + (b - a) * (k + 1) / n) if ramp else a, 1.0, 0.1] for k in range(n)]
            t0 = time.perf_counter()
            for k, row in enumerate(rows):
                f.setReal(ivr, row)
                f.doStep(currentCommunicationPoint=(k0 + k) * DT, communicationStepSize=DT)
                f.getReal(ovr)
            return (time.perf_counter() - t0) / n

        first = run(TH3_A, TH3_B, 0)
        second = run(TH3_B, TH3_A, n) if ramp else float("nan")
        return first, second


def c_host(n_modes: int, n_const: int, n_ramp: int) -> dict:
    """Nanoseconds per step in the C host: doStep only, host step, cold ramp, warm ramp."""
    V = read_variables(nt.native_fmu())
    base = nt.host_script(V, start_values={"n_modes": n_modes, "theta3": TH3_A}, inputs=INPUTS, outputs=OUTPUTS,
                          steps=[[0.1, TH2, TH3_A, 1.0, 0.1]], dt=DT)
    const = base + [f"BENCH {n_const} {DT!r} 0", f"BENCH {n_const} {DT!r} 1"]
    ramp = base + [f"BENCHRAMP {n_ramp} {DT!r} 2 {TH3_A!r} {TH3_B!r}",
                   f"BENCHRAMP {n_ramp} {DT!r} 2 {TH3_B!r} {TH3_A!r}"]
    out = {}
    for name, cmds in (("const", const), ("ramp", ramp)):
        r = nt.run_c_host(cmds, timeout=600)
        if r["returncode"] != 0 or r["libpython"] is not False:
            raise RuntimeError(f"C host failed ({r['returncode']}): {r['stderr']}")
        out[name] = r["bench"]
    return {"do_step": out["const"][0], "host_step": out["const"][1], "ramp_cold": out["ramp"][0],
            "ramp_warm": out["ramp"][1]}


def node_solve(n_modes: int, repeat: int = 5) -> tuple[float, float]:
    """Seconds per grid-node solve (cold, 10 configurations): C solver, Python solver."""
    from modal import ArmParameters, PinnedSpring, solve_modes
    from modal.response import ModalModel

    p, joint = ArmParameters.preset("paper"), PinnedSpring(K1=100.0)
    th3s = [math.radians(d) for d in range(5, 180, 17)]
    solver = nt.NativeSolver()
    cfgs = [nt.config_struct(p, TH2, th3, joint, n_modes) for th3 in th3s]

    def c_run():
        for cfg in cfgs:
            solver.solve(cfg)

    def py_run():
        for th3 in th3s:
            ModalModel(solve_modes(p, theta2=TH2, theta3=th3, joint=joint, n_modes=n_modes))

    best = []
    for fn in (c_run, py_run):
        times = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            fn()
            times.append((time.perf_counter() - t0) / len(th3s))
        best.append(min(times))
    return best[0], best[1]


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=3000, help="steps per FMU2Slave run and per C-host ramp")
    ap.add_argument("--host-steps", type=int, default=1_000_000, help="steps per constant C-host run")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="bench_native_") as tmp:
        py_fmu = build_fmu(tmp)
        nat_fmu = nt.native_fmu()
        py_dir, nat_dir = extract(str(py_fmu)), extract(str(nat_fmu))
        results = {}
        for n_modes in (4, 10):
            host = c_host(n_modes, args.host_steps, args.steps)
            py_const, _ = fmu2slave_loop(py_fmu, py_dir, n_modes, args.steps, False)
            nat_const, _ = fmu2slave_loop(nat_fmu, nat_dir, n_modes, args.steps, False)
            py_cold, py_warm = fmu2slave_loop(py_fmu, py_dir, n_modes, args.steps, True)
            nat_cold, nat_warm = fmu2slave_loop(nat_fmu, nat_dir, n_modes, args.steps, True)
            c_solve, py_solve = node_solve(n_modes)
            us = 1e6
            r = {
                "node_solve_c_us": c_solve * us,
                "node_solve_python_us": py_solve * us,
                "c_host_do_step_us": host["do_step"] * 1e-3,
                "c_host_step_us": host["host_step"] * 1e-3,
                "c_host_ramp_cold_us": host["ramp_cold"] * 1e-3,
                "c_host_ramp_warm_us": host["ramp_warm"] * 1e-3,
                "fmpy_native_const_us": nat_const * us,
                "fmpy_native_ramp_cold_us": nat_cold * us,
                "fmpy_native_ramp_warm_us": nat_warm * us,
                "fmpy_python_const_us": py_const * us,
                "fmpy_python_ramp_cold_us": py_cold * us,
                "fmpy_python_ramp_warm_us": py_warm * us,
            }
            r["ratio_node_solve_c_over_python"] = c_solve / py_solve
            r["ratio_c_host_step_over_python_fmpy_const"] = r["c_host_step_us"] / r["fmpy_python_const_us"]
            r["ratio_native_over_python_fmpy_const"] = nat_const / py_const
            r["ratio_native_over_python_fmpy_ramp_cold"] = nat_cold / py_cold
            r["ratio_native_over_python_fmpy_ramp_warm"] = nat_warm / py_warm
            r["ratio_c_host_over_native_fmpy_const"] = r["c_host_step_us"] / r["fmpy_native_const_us"]
            results[f"{n_modes} modes"] = r
    results["target_c_host_4_modes_const_us"] = 1.0
    results["target_met"] = results["4 modes"]["c_host_step_us"] <= 1.0
    if args.json:
        print(json.dumps(results, indent=1))
    else:
        print(f"{'microseconds per step':34s} {'4 modes':>12s} {'10 modes':>12s}")
        for key in results["4 modes"]:
            a, b = results["4 modes"][key], results["10 modes"][key]
            print(f"{key:34s} {a:12.4g} {b:12.4g}")
        print(f"C host, 4 modes, constant configuration: {results['4 modes']['c_host_step_us']:.3g} us per step "
              f"(target <= 1 us: {'met' if results['target_met'] else 'NOT met'})")
    return results


if __name__ == "__main__":
    main()
