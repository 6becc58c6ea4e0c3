"""Bad input gets a clear error naming the argument, its value and the accepted range."""

import math

import numpy as np
import pytest

from modal import ArmParameters, Clamped, PinnedSpring, solve_modes
from modal.response import Gauges, ModalModel, harmonic_response, static_deflection, step_matrices

P = ArmParameters.preset()
OK = dict(theta2=math.pi / 2, theta3=0.3, joint=PinnedSpring(K1=100.0), n_modes=4)


def solve(**kw):
    args = dict(OK)
    args.update(kw)
    return solve_modes(P, **args)


@pytest.mark.parametrize("name, value, exc, pattern", [
    ("theta2", math.nan, ValueError, r"theta2 = nan rad is out of range: it must lie in \[0, 3.14159\] rad"),
    ("theta2", math.inf, ValueError, "theta2 = inf"),
    ("theta2", -0.1, ValueError, "theta2 = -0.1"),
    ("theta2", 3.2, ValueError, "theta2 = 3.2"),
    ("theta2", 0.0, ValueError, "sin\\(theta2\\)"),
    ("theta2", math.pi, ValueError, "sin\\(theta2\\)"),
    ("theta2", 0.0009, ValueError, "sin\\(theta2\\)"),
    ("theta2", "1.5", TypeError, "theta2 must be a real number"),
    ("theta3", math.nan, ValueError, r"theta3 = nan rad is out of range: it must lie in \[-3.14159, 3.14159\] rad"),
    ("theta3", 3.5, ValueError, "theta3 = 3.5"),
    ("theta3", -math.inf, ValueError, "theta3 = -inf"),
    ("theta3", None, TypeError, "theta3 must be a real number"),
    ("n_modes", 0, ValueError, r"n_modes = 0 is out of range: it must be an integer in \[1, 60\]"),
    ("n_modes", 61, ValueError, "n_modes = 61"),
    ("n_modes", -3, ValueError, "n_modes = -3"),
    ("n_modes", 2.0, TypeError, "n_modes must be an integer"),
    ("n_modes", True, TypeError, "n_modes must be an integer"),
    ("torsion", 1, TypeError, "torsion must be True or False"),
    ("joint", "clamped", TypeError, "joint must be Clamped"),
    ("joint", None, TypeError, "joint must be Clamped"),
])
def test_solve_modes_rejects(name, value, exc, pattern):
    with pytest.raises(exc, match=pattern):
        solve(**{name: value})


def test_params_must_be_arm_parameters():
    with pytest.raises(TypeError, match="params must be an ArmParameters"):
        solve_modes({"L2": 1.0}, **OK)


def test_clamped_accepts_theta2_zero():
    assert solve(theta2=0.0, joint=Clamped()).n_modes == 4


def test_root_twist_needs_torsion():
    with pytest.raises(ValueError, match="root_twist=True.*torsion=True"):
        solve(joint=PinnedSpring(K1=10.0, root_twist=True), torsion=False)


def test_points_out_of_range():
    m = solve()
    with pytest.raises(ValueError, match=r"x2 = .* out of range.*\[0, 0.52\] m"):
        m.phi([0.6])
    with pytest.raises(ValueError, match="x3"):
        m.psi([math.nan])
    with pytest.raises(ValueError, match="link = 4"):
        m.bending_strain(4, 0.1, 0.001)


@pytest.mark.parametrize("bad", [-0.1, math.nan, 11.0])
def test_damping_ratio(bad):
    with pytest.raises(ValueError, match="damping_ratio"):
        ModalModel(solve(), damping_ratio=bad)


@pytest.mark.parametrize("bad", [0.0, -1e-3, math.inf, math.nan])
def test_step_size(bad):
    with pytest.raises(ValueError, match="dt"):
        step_matrices(np.array([1.0]), 0.0, bad)


def test_gauges():
    with pytest.raises(ValueError, match="r2 = -0.001"):
        Gauges(r2=-0.001)
    with pytest.raises(ValueError, match=r"x3 = 0.7 m is out of range"):
        ModalModel(solve(), gauges=Gauges(x3=0.7))


def test_static_needs_a_spring():
    with pytest.raises(ValueError, match="K1 = 0.0"):
        static_deflection(P, theta2=math.pi / 2, theta3=0.0, joint=PinnedSpring(K1=0.0), tau1=1.0)


def test_static_outputs_of_a_free_joint():
    m = solve(joint=PinnedSpring(K1=0.0))
    model = ModalModel(m)
    assert not model.static_correction and np.all(model.D == 0.0)
    with pytest.raises(ValueError, match="K1 = 0.0"):
        model.static_outputs(np.array([1.0, 0.0]))


def test_loads_must_be_finite():
    with pytest.raises(ValueError, match="tau1 = nan"):
        static_deflection(P, theta2=math.pi / 2, theta3=0.0, joint=PinnedSpring(K1=1.0), tau1=math.nan)
    with pytest.raises(ValueError, match="tip_force = inf"):
        static_deflection(P, theta2=math.pi / 2, theta3=0.0, joint=Clamped(), tip_force=math.inf)


def test_harmonic_response_at_resonance():
    m = solve(joint=Clamped())
    with pytest.raises(ValueError, match="natural frequency"):
        harmonic_response(P, theta2=math.pi / 2, theta3=0.3, joint=Clamped(), omega=float(m.omega[1]), tip_force=1.0)
    with pytest.raises(ValueError, match="omega = -1.0"):
        harmonic_response(P, theta2=math.pi / 2, theta3=0.3, joint=Clamped(), omega=-1.0, tip_force=1.0)
