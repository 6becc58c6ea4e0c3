"""The cost of gravity = true in FlexArmHorizontal: per communication step and per node solve, ratio gravity on/off.

Per step: an fmpy ``FMU2Slave`` loop (setReal of the seven inputs, doStep, getReal of the outputs) of the built
FMU at a constant configuration (the same model every step: only the exact modal step), and with theta3 ramping
by 2 deg over the run (1 deg grid: 2-3 cells, their nodes solved during the run, "cold"; or cached by a first run
over the same angles, "warm"). Per node: ``fmu.engine.ModelSpec.solve_node`` (the modes, the ModalModel with its static correction,
packed), split into the mode solve and the static gain (``modal.response.static_gain``: the gravity-free exact
solution, or modal.gravity_statics' Ritz). Rounds are interleaved on/off and the median is reported, as ratios to
numbers measured in the same run (the machines are noisy).

Run: ``python benchmarks/bench_fmu_gravity.py [--steps N] [--rounds R] [--json]``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import tempfile
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

from fmu import variables as fmu_variables  # noqa: E402
from fmu.build import build_fmu  # noqa: E402
from fmu.engine import ModelSpec  # noqa: E402
from fmu.driver import Slave  # noqa: E402
from modal import ArmParameters, PinnedSpring, solve_modes  # noqa: E402
from modal.response import static_gain  # noqa: E402

INPUTS = list(fmu_variables.INPUTS)
OUTPUTS = list(fmu_variables.OUTPUTS)
DT = 1e-3
TH2, TH3 = math.pi / 2, math.radians(30.0)
P = ArmParameters.preset("paper")


def step_loop(fmu, unzipdir, gravity: bool, n: int, ramp: bool, *, warm: bool = False, th3: float = TH3) -> float:
    """Seconds per step; with ``warm`` the ramp runs twice in one instance and the second run is timed.

    ``th3`` [rad] is the start (the grid's origin): a value no earlier run used makes every node of the ramp
    new to the FMU's process-wide grid cache ("cold")."""
    with Slave(fmu, {"gravity": gravity, "joint": 1, "K1": 100.0, "theta3": th3}, unzipdir=unzipdir) as s:
        f = s.fmu
        ivr, ovr = [s.vr(k) for k in INPUTS], [s.vr(k) for k in OUTPUTS]
        rows = [[0.0, TH2, th3 + (math.radians(2.0) * (k + 1) / n if ramp else 0.0), 1.0 if k < 50 else 0.0,
                 0.1 * math.sin(0.01 * k), 0.0, 0.0] for k in range(n)]
        t = 0.0
        for _ in range(2 if warm else 1):
            if warm:  # back to the start of the ramp (its nodes stay cached)
                f.setReal(ivr, [0.0, TH2, th3, 0.0, 0.0, 0.0, 0.0])
                f.doStep(currentCommunicationPoint=t, communicationStepSize=DT)
                t += DT
            t0 = time.perf_counter()
            for r in rows:
                f.setReal(ivr, r)
                f.doStep(currentCommunicationPoint=t, communicationStepSize=DT)
                f.getReal(ovr)
                t += DT
            dt = time.perf_counter() - t0
        return dt / n


def node_costs(gravity: bool, k: int) -> dict:
    """Seconds of one node solve and of its parts at a configuration new to every cache."""
    th3 = TH3 + 0.0123 * (k + 1)
    joint = PinnedSpring(K1=100.0)
    spec = ModelSpec(P, joint, gravity=9.81 if gravity else 0.0)
    t0 = time.perf_counter()
    spec.solve_node(TH2, th3)
    t1 = time.perf_counter()
    kw = dict(theta2=TH2, theta3=th3 + 1e-4, joint=joint, n_modes=4)
    m = solve_modes(P, **kw, gravity=9.81, sag=True) if gravity else solve_modes(P, **kw)
    t2 = time.perf_counter()
    static_gain(m)
    t3 = time.perf_counter()
    return {"node": t1 - t0, "modes": t2 - t1, "static_gain": t3 - t2}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000, help="steps per timed run (default 2000)")
    ap.add_argument("--rounds", type=int, default=5, help="interleaved rounds (default 5)")
    ap.add_argument("--json", action="store_true", help="print the numbers as JSON")
    a = ap.parse_args(argv)
    from fmpy import extract

    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        fmu = build_fmu(tmp)
        unz = extract(str(fmu), os.path.join(tmp, "x"))
        res = {key: [] for key in ("rest", "ramp_cold", "ramp_warm", "node", "modes", "static_gain")}
        res = {g: {k: [] for k in res} for g in (False, True)}
        for r in range(a.rounds):
            for g in (False, True):
                res[g]["rest"].append(step_loop(fmu, unz, g, a.steps, False))
                res[g]["ramp_cold"].append(step_loop(fmu, unz, g, a.steps, True, th3=TH3 + 0.0371 * (r + 1)))
                res[g]["ramp_warm"].append(step_loop(fmu, unz, g, a.steps, True, warm=True, th3=TH3 - 0.0371 * (r + 1)))
                for k, v in node_costs(g, r).items():
                    res[g][k].append(v)
        for key in res[False]:
            off, on = statistics.median(res[False][key]), statistics.median(res[True][key])
            out[key] = {"off_s": off, "on_s": on, "ratio": on / off}
    if a.json:
        print(json.dumps(out, indent=1))
    else:
        print(f"{'':14s} {'gravity off':>12s} {'gravity on':>12s} {'ratio':>8s}   (medians of {a.rounds} rounds)")
        for key, v in out.items():
            unit, f = ("us/step", 1e6) if key.startswith(("rest", "ramp")) else ("ms", 1e3)
            print(f"{key:14s} {v['off_s'] * f:9.1f} {unit[:2]:2s} {v['on_s'] * f:9.1f} {unit[:2]:2s} {v['ratio']:8.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
