"""Time domain: exudyn's dynamic solver on half-sine pulses against the analytic modal response."""

import math

import numpy as np
import pytest

from modal import Clamped, PinnedSpring

from fe_reference.transient import (
    DEFAULT_STEP,
    Pulse,
    compare_pulse,
    half_sine,
    simulate_fe_pulse,
    simulate_modal_pulse,
    standard_pulses,
)

TIME_BOUND = 0.01  # within 1 % of the peak tip deflection over 2 s (the acceptance bound)


@pytest.mark.parametrize("pulse", standard_pulses(), ids=lambda p: p.load)
def test_pulse_response_matches_the_modal_response_over_2_s(pulse):
    """(a) tau1 at the pinned-spring joint, (b) tip force at the clamped joint; 32 el, h = 0.5 ms."""
    assert pulse.t_end == 2.0
    r = compare_pulse(pulse, step=DEFAULT_STEP, elements_per_link=32)
    assert r.peak > 1e-3  # the pulse really moves the tip (mm), yet stays small (linear regime)
    assert r.peak < 1e-2
    assert r.error <= TIME_BOUND


def test_modal_reference_is_converged_in_modes_and_substeps():
    """The analytic side is not the error source: 20 vs 40 modes and 10 vs 20 substeps agree."""
    pulse = standard_pulses()[0]
    t = np.arange(2001) * 1e-3
    a = simulate_modal_pulse(pulse, t, n_modes=20, substeps=10)
    b = simulate_modal_pulse(pulse, t, n_modes=40, substeps=20)
    assert np.abs(a - b).max() < 1e-4 * np.abs(a).max()


def test_joint_torque_gives_the_non_minimum_phase_tip_response_of_a_flexible_arm():
    """A torque at the hub of a flexible arm first moves the tip the other way (the non-collocated,
    non-minimum-phase response, Cannon & Schmitz 1984) before the arm follows the torque."""
    pulse = Pulse("tau1", 1.0, 0.02, math.pi / 2, 0.0, PinnedSpring(100.0), t_end=0.2)
    t, y = simulate_fe_pulse(pulse, step=5e-4, elements_per_link=8)
    early = t <= 0.08
    assert y[early].min() < -0.05 * np.abs(y).max()
    assert y.max() > 0.5 * np.abs(y).max()
    assert t[np.argmax(y)] > t[np.argmin(y[early])]


@pytest.mark.parametrize("kwargs, name", [
    (dict(load="force"), "load"),
    (dict(duration=0.0), "duration"),
    (dict(t_end=0.01), "t_end"),
    (dict(amplitude=float("nan")), "amplitude"),
])
def test_bad_pulses_raise_value_error_naming_the_field(kwargs, name):
    args = dict(load="tip_force", amplitude=1.0, duration=0.02, theta2=math.pi / 2, theta3=0.0, joint=Clamped())
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        Pulse(**args)


def test_joint_torque_needs_a_pinned_joint():
    with pytest.raises(ValueError, match="load"):
        Pulse("tau1", 1.0, 0.02, math.pi / 2, 0.0, Clamped())


@pytest.mark.parametrize("step", [0.0, -1e-3, 3e-4, float("inf")])
def test_bad_step_raises_value_error(step):
    pulse = Pulse("tip_force", 1.0, 0.02, math.pi / 2, 0.0, Clamped(), t_end=0.1)
    with pytest.raises(ValueError, match="step"):
        simulate_fe_pulse(pulse, step=step, elements_per_link=4)


def test_half_sine_pulse_shape():
    t = np.linspace(-0.01, 0.05, 601)
    u = half_sine(t, 2.0, 0.02)
    assert u.max() == pytest.approx(2.0, rel=1e-9)
    assert np.all(u[(t < 0) | (t > 0.02)] == 0.0)
    assert np.trapezoid(u, t) == pytest.approx(2.0 * 0.02 * 2 / math.pi, rel=1e-4)


@pytest.mark.slow
@pytest.mark.parametrize("pulse", standard_pulses(), ids=lambda p: p.load)
def test_step_size_study(pulse):
    """Generalized-alpha is second order: halving h from 1 ms quarters the FE-FE difference, and at
    the default 0.5 ms the integration error (h vs h/2) is a small part of the 1 % budget.
    16 elements per link: the integration error depends on the frequencies, which 16 and 32
    elements give alike to < 1e-3."""
    t1, y1 = simulate_fe_pulse(pulse, step=2 * DEFAULT_STEP, elements_per_link=16)
    t2, y2 = simulate_fe_pulse(pulse, step=DEFAULT_STEP, elements_per_link=16)
    t3, y3 = simulate_fe_pulse(pulse, step=DEFAULT_STEP / 2, elements_per_link=16)
    peak = np.abs(y3).max()
    d12 = np.abs(y1 - y2[::2]).max() / peak
    d23 = np.abs(y2 - y3[::2]).max() / peak
    assert 2.5 < d12 / d23 < 6.0
    assert d23 < 0.25 * TIME_BOUND
