"""Microseconds per communication step of FlexArmHorizontalNative (C) beside the pythonfmu FlexArmHorizontal.

Both FMUs are built in this run. Measured, for 4 and 10 modes, at a constant configuration, with
theta3 ramping 30 -> 60 deg over the run (first run "cold": the grid nodes it crosses are solved;
the ramp back "warm": they are cached), and with joint motion: theta1 slewing 0 -> 1.2 rad
(cycloidal, given as samples: every step has a new rate, so every step applies the late rate-jump
impulse, the alpha1 load and its feed-through) against theta1 held constant:

- the native FMU in the plain C host (no Python in the process): ``fmi2DoStep`` alone, and a
  host step (setReal of the seven inputs, doStep, getReal of the fifteen outputs), constant,
  theta3 ramp, theta1 slew;
- both FMUs in an fmpy ``FMU2Slave`` loop (the same host step, driven from Python), and the FMI 3.0
  variant in an fmpy ``FMU3Slave`` loop;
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
from fmu.driver import Slave, read_variables  # noqa: E402

INPUTS = list(fmu_variables.INPUTS)
OUTPUTS = list(fmu_variables.OUTPUTS)
DT = 1e-3
TH2, TH3_A, TH3_B = math.pi / 2, math.radians(30.0), math.radians(60.0)
SLEW = 1.2  # rad, theta1 slew over the run


def _row(theta1=0.1, theta3=TH3_A) -> list[float]:
    """The seven inputs: theta1, theta2, theta3, tau1, tip_force, omega1, alpha1."""
    assert INPUTS == ["theta1", "theta2", "theta3", "tau1", "tip_force", "omega1", "alpha1"], INPUTS
    return [theta1, TH2, theta3, 1.0, 0.1, 0.0, 0.0]


def slew_samples(n: int) -> list[float]:
    """theta1 at the end of each of n steps: a cycloidal 0 -> SLEW rad slew over the n steps."""
    out = []
    for k in range(n):
        s = (k + 1) / n
        out.append(SLEW * (s - math.sin(2 * math.pi * s) / (2 * math.pi)))
    return out


def fmu2slave_loop(fmu, unzipdir, n_modes: int, n: int, kind: str) -> tuple[float, float]:
    """Seconds per host step in an FMU2Slave loop, kind "const", "ramp" (theta3: cold ramp, warm ramp back)
    or "slew" (theta1 samples, theta1 starting at 0); (first run, second run or nan)."""
    start = {"n_modes": n_modes, "theta3": TH3_A, **({"theta1": 0.0} if kind == "slew" else {"theta1": 0.1})}
    with Slave(fmu, start, unzipdir=unzipdir) as s:
        f = s.fmu
        ivr = [s.vr(k) for k in INPUTS]
        ovr = [s.vr(k) for k in OUTPUTS]

        def run(a, b, k0):
            if kind == "slew":
                rows = [_row(theta1=x) for x in slew_samples(n)]
            else:
                rows = [_row(theta3=(a + (b - a) * (k + 1) / n) if kind == "ramp" else a) for k in range(n)]
            t0 = time.perf_counter()
            for k, row in enumerate(rows):
                f.setReal(ivr, row)
                f.doStep(currentCommunicationPoint=(k0 + k) * DT, communicationStepSize=DT)
                f.getReal(ovr)
            return (time.perf_counter() - t0) / n

        first = run(TH3_A, TH3_B, 0)
        second = run(TH3_B, TH3_A, n) if kind == "ramp" else float("nan")
        return first, second


def fmu3slave_loop(fmu, unzipdir, n_modes: int, n: int) -> float:
    """Seconds per host step of the FMI 3.0 variant in an fmpy FMU3Slave loop, constant configuration."""
    from fmpy.fmi3 import FMU3Slave
    from fmpy import read_model_description

    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    f = FMU3Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName="bench")
    f.instantiate()
    f.enterInitializationMode()
    f.setInt32([vr["n_modes"]], [n_modes])
    f.setFloat64([vr["theta3"]], [TH3_A])
    f.exitInitializationMode()
    ivr = [vr[k] for k in INPUTS]
    ovr = [vr[k] for k in OUTPUTS]
    row = _row()
    t0 = time.perf_counter()
    for k in range(n):
        f.setFloat64(ivr, row)
        f.doStep(currentCommunicationPoint=k * DT, communicationStepSize=DT)
        f.getFloat64(ovr)
    sec = (time.perf_counter() - t0) / n
    f.terminate()
    f.freeInstance()
    return sec


def c_host(n_modes: int, n_const: int, n_ramp: int) -> dict:
    """Nanoseconds per step in the C host: doStep only, host step, cold ramp, warm ramp."""
    V = read_variables(nt.native_fmu())
    base = nt.host_script(V, start_values={"n_modes": n_modes, "theta3": TH3_A}, inputs=INPUTS, outputs=OUTPUTS,
                          steps=[_row()], dt=DT)
    const = base + [f"BENCH {n_const} {DT!r} 0", f"BENCH {n_const} {DT!r} 1"]
    ramp = base + [f"BENCHRAMP {n_ramp} {DT!r} 2 {TH3_A!r} {TH3_B!r}",
                   f"BENCHRAMP {n_ramp} {DT!r} 2 {TH3_B!r} {TH3_A!r}"]
    # joint motion: theta1 from samples; the same number of steps at constant theta1 for the ratio
    slew_base = nt.host_script(V, start_values={"n_modes": n_modes, "theta3": TH3_A, "theta1": 0.0}, inputs=INPUTS,
                               outputs=OUTPUTS, steps=[_row(theta1=0.0)], dt=DT)
    samples = slew_samples(n_const)
    slew = slew_base + [f"BENCH {n_const} {DT!r} 1", f"BENCHTABLE {n_const} {DT!r} 0"] + [repr(x) for x in samples]
    out = {}
    for name, cmds in (("const", const), ("ramp", ramp), ("slew", slew)):
        r = nt.run_c_host(cmds, timeout=600)
        if r["returncode"] != 0 or r["libpython"] is not False:
            raise RuntimeError(f"C host failed ({r['returncode']}): {r['stderr']}")
        out[name] = r["bench"]
    return {"do_step": out["const"][0], "host_step": out["const"][1], "ramp_cold": out["ramp"][0],
            "ramp_warm": out["ramp"][1], "slew_const": out["slew"][0], "slew": out["slew"][1]}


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
    ap.add_argument("--host-steps", type=int, default=1_000_000,
                    help="steps per constant C-host run and per C-host theta1 slew")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="bench_native_") as tmp:
        py_fmu = build_fmu(tmp)
        nat_fmu = nt.native_fmu()
        nat3_fmu = nt.native_fmu3()
        py_dir, nat_dir, nat3_dir = extract(str(py_fmu)), extract(str(nat_fmu)), extract(str(nat3_fmu))
        results = {}
        for n_modes in (4, 10):
            host = c_host(n_modes, args.host_steps, args.steps)
            py_const, _ = fmu2slave_loop(py_fmu, py_dir, n_modes, args.steps, "const")
            nat_const, _ = fmu2slave_loop(nat_fmu, nat_dir, n_modes, args.steps, "const")
            nat3_const = fmu3slave_loop(nat3_fmu, nat3_dir, n_modes, args.steps)
            py_cold, py_warm = fmu2slave_loop(py_fmu, py_dir, n_modes, args.steps, "ramp")
            nat_cold, nat_warm = fmu2slave_loop(nat_fmu, nat_dir, n_modes, args.steps, "ramp")
            py_slew, _ = fmu2slave_loop(py_fmu, py_dir, n_modes, args.steps, "slew")
            nat_slew, _ = fmu2slave_loop(nat_fmu, nat_dir, n_modes, args.steps, "slew")
            c_solve, py_solve = node_solve(n_modes)
            us = 1e6
            r = {
                "node_solve_c_us": c_solve * us,
                "node_solve_python_us": py_solve * us,
                "c_host_do_step_us": host["do_step"] * 1e-3,
                "c_host_step_us": host["host_step"] * 1e-3,
                "c_host_ramp_cold_us": host["ramp_cold"] * 1e-3,
                "c_host_ramp_warm_us": host["ramp_warm"] * 1e-3,
                "c_host_theta1_const_us": host["slew_const"] * 1e-3,
                "c_host_theta1_slew_us": host["slew"] * 1e-3,
                "fmpy_native_const_us": nat_const * us,
                "fmpy_native_ramp_cold_us": nat_cold * us,
                "fmpy_native_ramp_warm_us": nat_warm * us,
                "fmpy_python_const_us": py_const * us,
                "fmpy_python_ramp_cold_us": py_cold * us,
                "fmpy_python_ramp_warm_us": py_warm * us,
                "fmpy_native_theta1_slew_us": nat_slew * us,
                "fmpy_python_theta1_slew_us": py_slew * us,
                "fmpy3_native_const_us": nat3_const * us,
            }
            r["ratio_c_host_slew_over_const"] = host["slew"] / host["slew_const"]
            r["ratio_fmpy_native_slew_over_const"] = nat_slew / nat_const
            r["ratio_fmpy_python_slew_over_const"] = py_slew / py_const
            r["ratio_fmi3_over_fmi2_fmpy_const"] = nat3_const / nat_const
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
