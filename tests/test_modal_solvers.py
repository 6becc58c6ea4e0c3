"""modal.solvers, the public solvers above the planes and gravity, and the deprecated old paths that pass their
calls on to it: the same objects' numbers bit for bit (the same code on the same data), with a warning."""

import math
import warnings

import numpy as np
import pytest

import modal
from modal import ArmParameters, Clamped, PinnedSpring, SpringHinge
from modal import modes as horizontal
from modal import vertical
from modal.linear import state_space
from modal.response import ModalModel
from modal.solvers import solve_modes, solve_vertical_modes

P = ArmParameters.preset("paper")


def test_the_public_face_is_the_dispatcher():
    assert modal.solve_modes is solve_modes and modal.solve_vertical_modes is solve_vertical_modes


def test_without_gravity_the_dispatcher_is_the_planes_solver():
    kw = dict(theta2=math.pi / 2, theta3=0.4, joint=PinnedSpring(K1=100.0), n_modes=5)
    np.testing.assert_array_equal(solve_modes(P, **kw).omega, horizontal.solve_modes(P, **kw).omega)
    kv = dict(theta3=0.4, shoulder=SpringHinge(K=100.0), elbow=Clamped(), n_modes=4)
    np.testing.assert_array_equal(solve_vertical_modes(P, **kv).omega, vertical.solve_vertical_modes(P, **kv).omega)


def test_the_old_gravity_path_warns_and_passes_the_call_on():
    kw = dict(theta2=math.pi / 2, theta3=0.4, joint=PinnedSpring(K1=100.0), n_modes=3, gravity=9.81, sag=True)
    with pytest.warns(DeprecationWarning, match="modal.solve_modes"):
        old = horizontal.solve_modes(P, **kw)
    new = solve_modes(P, **kw)
    assert type(old) is type(new)
    np.testing.assert_array_equal(old.omega, new.omega)


def test_the_old_sag_path_warns_and_passes_the_call_on():
    kw = dict(theta3=0.4, shoulder=SpringHinge(K=100.0), elbow=Clamped(), n_modes=3, gravity=9.81, theta2=1.2,
              sag=True)
    with pytest.warns(DeprecationWarning, match="modal.solve_vertical_modes"):
        old = vertical.solve_vertical_modes(P, **kw)
    np.testing.assert_array_equal(old.omega, solve_vertical_modes(P, **kw).omega)


def test_the_state_space_method_warns_and_is_the_function():
    m = solve_modes(P, theta2=math.pi / 2, theta3=0.0, joint=Clamped(), n_modes=3)
    model = ModalModel(m, damping_ratio=0.02)
    with pytest.warns(DeprecationWarning, match="modal.linear.state_space"):
        old = model.state_space()
    new = state_space(model)
    for name in ("A", "B", "C", "D"):
        np.testing.assert_array_equal(getattr(old, name), getattr(new, name))


def test_the_gravity_free_paths_do_not_warn():
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        horizontal.solve_modes(P, theta2=math.pi / 2, theta3=0.0, joint=Clamped(), n_modes=2)
        vertical.solve_vertical_modes(P, theta3=0.0, shoulder=Clamped(), elbow=Clamped(), n_modes=2, gravity=9.81,
                                      theta2=1.0)


@pytest.mark.parametrize("kwargs, words", [
    (dict(gravity=-1.0), ["gravity = -1.0"]),
    (dict(sag=True), ["sag = True", "only with gravity > 0"]),
    (dict(n_modes=0), ["n_modes = 0"]),
])
def test_the_dispatcher_refuses_by_name(kwargs, words):
    kw = {**dict(theta2=math.pi / 2, theta3=0.0, joint=Clamped(), n_modes=2), **kwargs}
    with pytest.raises(ValueError) as exc:
        solve_modes(P, **kw)
    assert all(w in str(exc.value) for w in words), str(exc.value)
