"""How exactly a plain theta1 table drives the FMU: a slew through ``fmpy.simulate_fmu`` against the exact response.

A 0.05 rad cycloidal joint-1 slew in 0.4 s on the default arm (paper preset, theta2 = 90 deg,
theta3 = 30 deg, 1 % damping, 10 modes), clamped and servo (K1 = 100 N m/rad), given to the
FlexArmHorizontal FMU as theta1 samples at every 1 ms communication point and nothing else. The
reference is the modal model's response to the exact cycloid (acceleration held over 0.05 ms
sub-steps at its mid-sub-step value). Prints ``max |FMU - exact| / peak`` for every output;
``tests/test_fmu_motion.py`` holds it below 1 %.

Run: ``python -m flexarm.validation.slew_accuracy``.
"""

from __future__ import annotations

import math
import os
import tempfile

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from fmu.build import build_fmu  # noqa: E402
from fmu.driver import input_table, run_simulate_fmu  # noqa: E402
from modal import ArmParameters, Clamped, PinnedSpring, solve_modes  # noqa: E402
from modal.loads import cycloidal_slew  # noqa: E402
from modal.response import INPUT_NAMES, OUTPUT_NAMES, ModalModel  # noqa: E402

ALPHA = INPUT_NAMES.index("alpha1")


def exact_slew(model: ModalModel, t: np.ndarray, *, amplitude: float, duration: float, sub: int = 20) -> np.ndarray:
    """The modal model's outputs at ``t`` under the exact cycloid (fine sub-steps, feedthrough at t)."""
    dt = float(t[1] - t[0]) / sub
    tf = np.arange((t.size - 1) * sub + 1) * dt
    u = np.zeros((tf.size, len(INPUT_NAMES)))
    u[:, ALPHA] = cycloidal_slew(tf + 0.5 * dt, amplitude=amplitude, duration=duration)[2]
    y, _ = model.simulate(tf, u)
    now = cycloidal_slew(tf, amplitude=amplitude, duration=duration)[2]
    y = y + np.outer(now - u[:, ALPHA], model.D[:, ALPHA])
    return y[::sub]


def main() -> dict:
    p = ArmParameters.preset("paper")
    dt, n, A, T = 1e-3, 2000, 0.05, 0.4
    t = np.arange(n + 1) * dt
    table = input_table(t, theta1=cycloidal_slew(t, amplitude=A, duration=T)[0])
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        fmu = build_fmu(tmp)
        for joint_id, joint in ((0, Clamped()), (1, PinnedSpring(K1=100.0))):
            _, Y = run_simulate_fmu(fmu, start_values={"joint": joint_id, "damping_ratio": 0.01, "n_modes": 10},
                                    dt=dt, n_steps=n, outputs=list(OUTPUT_NAMES), table=table)
            model = ModalModel(solve_modes(p, theta2=math.pi / 2, theta3=math.pi / 6, joint=joint, n_modes=10),
                               damping_ratio=0.01)
            ex = exact_slew(model, t, amplitude=A, duration=T)
            errs = {}
            for k, name in enumerate(OUTPUT_NAMES):
                peak = float(np.abs(ex[:, k]).max())
                if peak > 0.0:
                    errs[name] = float(np.abs(Y[:, k] - ex[:, k]).max()) / peak
            out[joint.name] = errs
            print(f"{joint.name}: " + ", ".join(f"{k} {v:.2e}" for k, v in errs.items()))
    return out


if __name__ == "__main__":
    main()
