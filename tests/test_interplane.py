"""The inter-plane coupling (modal.interplane): Gamma against an independent integration, and the coupled reference's invariants."""

import math

import numpy as np
import pytest
from scipy.integrate import simpson

from modal import ArmParameters, Clamped, PinnedSpring, SpringHinge, solve_modes, solve_vertical_modes
from modal.interplane import CoupledModalModel, interplane_coupling, outward_components
from modal.response import ModalModel
from modal.vertical import VerticalModalModel

P = ArmParameters.preset()


def gamma_by_simpson(h, v, theta2, n=4001):
    """Gamma from the public field evaluators, composite Simpson on n points per link (not the Gauss samples)."""
    p = h.params
    b3 = theta2 - h.theta3
    x2, x3 = np.linspace(0.0, p.L2, n), np.linspace(0.0, p.L3, n)
    r2 = math.sin(theta2) * v.u2(x2) - math.cos(theta2) * v.w2(x2)
    r3 = math.sin(b3) * v.u3(x3) - math.cos(b3) * v.w3(x3)
    y2, y3 = h.phi(x2), h.psi(x3)
    G = p.rho2 * simpson(y2[:, None, :] * r2[None, :, :], x=x2, axis=-1)
    G += p.rho3 * simpson(y3[:, None, :] * r3[None, :, :], x=x3, axis=-1)
    G += p.Mc * np.outer(y2[:, -1], r2[:, -1]) + p.Mtip * np.outer(y3[:, -1], r3[:, -1])
    return G


@pytest.mark.parametrize("theta2, theta3, joint, shoulder, elbow", [
    (math.pi / 2, 0.6, Clamped(), Clamped(), Clamped()),
    (1.1, -1.3, PinnedSpring(K1=100.0), SpringHinge(K=100.0), Clamped()),
    (2.3, 2.5, PinnedSpring(K1=50.0), SpringHinge(K=300.0), SpringHinge(K=80.0)),
    (0.4, 0.0, Clamped(), Clamped(), SpringHinge(K=100.0)),
])
def test_gamma_equals_an_independent_integration(theta2, theta3, joint, shoulder, elbow):
    h = solve_modes(P, theta2=theta2, theta3=theta3, joint=joint, n_modes=5)
    v = solve_vertical_modes(P, theta3=theta3, shoulder=shoulder, elbow=elbow, n_modes=5)
    G = interplane_coupling(h, v, theta2=theta2)
    ref = gamma_by_simpson(h, v, theta2)
    assert np.abs(G - ref).max() < 1e-9 * np.abs(ref).max()


def test_straight_horizontal_arm_couples_only_through_axial_motion():
    # theta2 = 90 deg, theta3 = 0: the outward horizontal is the links' axis, so only u (axial) couples;
    # the axial modes of the clamped arm start at ~490 Hz, far above the bending modes
    h = solve_modes(P, theta2=math.pi / 2, theta3=0.0, joint=Clamped(), n_modes=4)
    v = solve_vertical_modes(P, theta3=0.0, shoulder=Clamped(), elbow=Clamped(), n_modes=4)
    assert np.abs(interplane_coupling(h, v, theta2=math.pi / 2)).max() < 1e-12
    # a bent arm couples: link 3's bending has an outward component
    v3 = solve_vertical_modes(P, theta3=1.0, shoulder=Clamped(), elbow=Clamped(), n_modes=4)
    h3 = solve_modes(P, theta2=math.pi / 2, theta3=1.0, joint=Clamped(), n_modes=4)
    assert np.abs(interplane_coupling(h3, v3, theta2=math.pi / 2)).max() > 1e-2


def test_outward_direction_is_horizontal():
    for theta2, theta3 in ((0.3, 1.2), (2.0, -0.7)):
        (a, b), (c, d) = outward_components(theta2, theta3)
        # e2 = (sin th2, cos th2), n2 = (-cos th2, sin th2) in (outward, up): r = a e2 + b n2 must be (1, 0)
        r = a * np.array([math.sin(theta2), math.cos(theta2)]) + b * np.array([-math.cos(theta2), math.sin(theta2)])
        assert np.allclose(r, [1.0, 0.0], atol=1e-15)
        b3 = theta2 - theta3
        r3 = c * np.array([math.sin(b3), math.cos(b3)]) + d * np.array([-math.cos(b3), math.sin(b3)])
        assert np.allclose(r3, [1.0, 0.0], atol=1e-15)


def _coupled(theta2=1.2, theta3=0.8, zeta=0.0):
    h = solve_modes(P, theta2=theta2, theta3=theta3, joint=PinnedSpring(K1=100.0), n_modes=4)
    v = solve_vertical_modes(P, theta3=theta3, shoulder=SpringHinge(K=100.0), elbow=Clamped(), n_modes=4)
    hm, vm = ModalModel(h, damping_ratio=zeta), VerticalModalModel(v, damping_ratio=zeta)
    return hm, vm, CoupledModalModel(hm, vm, interplane_coupling(h, v, theta2=theta2), damping_ratio=zeta)


def test_uncoupled_when_joint1_does_not_turn():
    hm, vm, m = _coupled(zeta=0.02)
    t = np.linspace(0.0, 0.3, 301)
    rng = np.random.default_rng(3)
    uh, uv = rng.normal(size=(301, 5)), rng.normal(size=(301, 4))
    y, _ = m.simulate(t, np.hstack([uh, uv]))
    yh, _ = hm.simulate(t, uh)
    yv, _ = vm.simulate(t, uv)
    ref = np.hstack([yh, yv])
    assert np.abs(y - ref).max() < 1e-10 * np.abs(ref).max()


def test_gyroscopic_coupling_conserves_energy_and_transfers_it():
    _, _, m = _coupled()
    t = np.linspace(0.0, 2.0, 401)
    q0 = np.zeros(m.n)
    q0[m.n_h] = 1e-3  # the first vertical mode displaced, the horizontal plane at rest
    _, x = m.simulate(t, np.zeros((401, m.n_inputs)), omega1=np.full(401, 1.0), q0=q0)
    e = np.array([m.energy(xk) for xk in x])
    assert np.abs(e - e[0]).max() < 1e-10 * e[0]
    eh = 0.5 * (x[:, m.n:m.n + m.n_h] ** 2).sum(axis=1)
    assert eh.max() > 1e-6 * e[0]  # the turning joint feeds the horizontal plane


def test_coupling_antisymmetry_under_reversed_rate():
    # reversing omega1 reverses the coupling: the horizontal response flips sign, the vertical one is unchanged
    _, _, m = _coupled()
    t = np.linspace(0.0, 1.0, 201)
    q0 = np.zeros(m.n)
    q0[m.n_h + 1] = 1e-3
    _, xp = m.simulate(t, np.zeros((201, m.n_inputs)), omega1=np.full(201, 0.7), q0=q0)
    _, xm = m.simulate(t, np.zeros((201, m.n_inputs)), omega1=np.full(201, -0.7), q0=q0)
    nh = m.n_h
    assert np.allclose(xp[:, :nh], -xm[:, :nh], atol=1e-15, rtol=1e-10)
    assert np.allclose(xp[:, nh:m.n], xm[:, nh:m.n], atol=1e-15, rtol=1e-10)


def test_bad_input():
    h = solve_modes(P, theta2=1.0, theta3=0.5, joint=Clamped(), n_modes=2)
    v = solve_vertical_modes(P, theta3=0.4, shoulder=Clamped(), elbow=Clamped(), n_modes=2)
    with pytest.raises(ValueError, match="theta3"):
        interplane_coupling(h, v, theta2=1.0)
    with pytest.raises(TypeError, match="vertical"):
        interplane_coupling(h, h, theta2=1.0)
    v5 = solve_vertical_modes(P, theta3=0.5, shoulder=Clamped(), elbow=Clamped(), n_modes=2)
    with pytest.raises(ValueError, match="theta2"):
        interplane_coupling(h, v5, theta2=float("nan"))
