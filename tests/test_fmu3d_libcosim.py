"""The 3-D FMUs in a second importer: FlexArm3D.fmu (pythonfmu) and FlexArm3DNative.fmu (C) run by libcosim (DNV's
C++ co-simulation engine, through libcosimpy) give fmpy's outputs to 1e-12 of each output's range, over a coordinated
3-joint move with gravity and torques and over joint 1 spinning while theta3 moves. Skipped if libcosimpy is not
importable."""

from __future__ import annotations

import math
import shutil
import tempfile

import numpy as np
import pytest

pytest.importorskip("libcosimpy")

from fmu import variables3d as v3  # noqa: E402
from fmu.native.testing import native_fmu3d  # noqa: E402
from fmu.driver import input_table, run_fmpy_loop, run_libcosim  # noqa: E402

OUT = list(v3.OUTPUTS) + ["energy"]
DT, N = 1e-3, 300
TOL = 1e-12  # of each output's range over the run


@pytest.fixture(scope="module")
def fmus():
    from fmu.build import build_fmu

    tmp = tempfile.mkdtemp(prefix="flexarm_fmu3d_libcosim_")
    try:
        yield {"pythonfmu": build_fmu(tmp, model="3d"), "native": native_fmu3d()}
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _cyclo(t, T, A):
    s = np.clip(t / T, 0.0, 1.0)
    return A * (s - np.sin(2 * np.pi * s) / (2 * np.pi))


def _table(moves, T, spin=0.0):
    """Inputs at every communication point: cycloidal joint moves (name: (start, amplitude)), theta1 also turning at
    ``spin``; joint-torque pulses and a 3-D tip force (both runners apply the same values at each step's start)."""
    t = np.arange(N + 1) * DT
    cols = {name: a + _cyclo(t, T, A) for name, (a, A) in moves.items()}
    cols["theta1"] = cols["theta1"] + spin * t
    cols.update(tau1=np.where((t >= 0.05) & (t < 0.1), 0.5, 0.0), tau2=np.where((t >= 0.1) & (t < 0.15), 1.0, 0.0),
                tau3=np.where((t >= 0.12) & (t < 0.2), -0.4, 0.0), tip_force_x=np.where(t >= 0.2, 0.3, 0.0),
                tip_force_z=0.5 * np.sin(20 * t))
    return input_table(t, **cols)


CASES = {
    "move_gravity": ({"joint1": 1, "K1": 100.0, "joint2": 1, "K2": 300.0, "joint3": 1, "K3": 150.0, "gravity": True,
                      "gravity_stiffness": False, "n_modes": 4, "n_modes_vertical": 4, "damping_ratio": 0.02},
                     dict(moves={"theta1": (0.3, 0.2), "theta2": (1.2, 0.15), "theta3": (0.5, -0.2)}, T=0.25)),
    "spin": ({"joint1": 0, "joint2": 1, "K2": 300.0, "joint3": 1, "K3": 100.0, "damping_ratio": 0.005, "n_modes": 4,
              "n_modes_vertical": 4},
             dict(moves={"theta1": (0.0, 0.0), "theta2": (math.pi / 2, 0.0), "theta3": (0.3, 0.6)}, T=0.4, spin=1.0)),
}


@pytest.mark.parametrize("case", list(CASES))
@pytest.mark.parametrize("which", ["pythonfmu", "native"])
def test_libcosim_gives_fmpys_outputs(fmus, which, case):
    start, kw = CASES[case]
    table = _table(**kw)
    run = dict(start_values=start, dt=DT, n_steps=N, outputs=OUT, table=table)
    _, ref = run_fmpy_loop(fmus[which], **run)
    _, Y = run_libcosim(fmus[which], **run)
    ref, Y = ref[1:], Y[1:]  # libcosim initialises the slave in its first step: the outputs before it are not seen
    rng = np.ptp(ref, axis=0)
    big = np.abs(ref).max(axis=0)
    scale = np.where(rng > 1e-9 * big, rng, big)
    err = np.abs(Y - ref).max(axis=0) / np.where(scale > 0, scale, 1.0)
    y = dict(zip(OUT, ref.T))
    for name in ("tip_horizontal", "tip_vertical", "strain_link2_h", "strain_link2_v", "f1", "fv1"):
        assert np.ptp(y[name]) > 0, name  # both planes respond, the configuration moves
    if case == "spin":
        assert y["theta1_joint"][-1] == pytest.approx(N * DT, abs=1e-12)
    assert np.isfinite(Y).all() and err.max() <= TOL, (OUT[int(np.argmax(err))], err.max())
    print(f"{which} {case}: max |libcosim - fmpy| / range = {err.max():.2e}")
