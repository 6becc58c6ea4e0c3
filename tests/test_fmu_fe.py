"""The built FMU against the finite-element reference (exudyn) on a joint-torque pulse."""

import math

import numpy as np
import pytest

from fmu.driver import Slave, built_fmu
from modal import PinnedSpring

transient = pytest.importorskip("fe_reference.transient")


def test_tau1_pulse_matches_the_fe_response():
    """A 20 ms, 1 N m half-sine on the default arm (pinned, K1 = 100, theta2 = 90, theta3 = 30 deg).

    The FE model (16 elements per link, generalized-alpha at 0.5 ms) is independent of the modal
    solution; fe_reference reports it within 0.2 % of a 20-mode modal response at this resolution.
    """
    pulse = transient.Pulse("tau1", 1.0, 0.02, math.radians(90), math.radians(30), PinnedSpring(100.0), t_end=0.5)
    dt = 5e-4
    t, y_fe = transient.simulate_fe_pulse(pulse, step=dt, elements_per_link=16)
    y = np.zeros_like(t)
    with Slave(built_fmu(), {"n_modes": 10, "theta2": pulse.theta2, "theta3": pulse.theta3}) as s:
        for k in range(t.size - 1):
            # the torque held over each step: its value at the step's midpoint (second order)
            s.set(tau1=float(transient.half_sine(np.array([t[k] + 0.5 * dt]), 1.0, 0.02)[0]))
            s.step(dt)
            y[k + 1] = s.get("tip_deflection")
    peak = np.abs(y_fe).max()
    assert peak > 1e-3
    assert np.abs(y - y_fe).max() < 0.01 * peak  # the FE-vs-analytic acceptance criterion
