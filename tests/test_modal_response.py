"""Forced response: exact step vs the matrix exponential, energy, FRF vs modal superposition, state transfer."""

import math

import numpy as np
import pytest
from scipy.linalg import expm

from modal import ArmParameters, Clamped, PinnedSpring, solve_modes
from modal.response import (INPUT_NAMES, ModalModel, input_loads, harmonic_response, output_matrix, static_gain, step_matrices,
                            transfer_state)

P = ArmParameters.preset()


@pytest.mark.parametrize("zeta", [0.0, 0.02, 0.7, 1.0, 2.5])
def test_step_matrices_equal_matrix_exponential(zeta):
    w = np.array([0.0, 0.5, 7.3, 140.0])
    dt = 2e-3
    Phi, Gam = step_matrices(w, zeta, dt)
    for j, wj in enumerate(w):
        A = np.array([[0.0, 1.0], [-wj**2, -2 * zeta * wj]])
        # augmented exponential gives the zero-order-hold input response
        M = np.zeros((3, 3))
        M[:2, :2], M[1, 2] = A, 1.0
        E = expm(M * dt)
        np.testing.assert_allclose(Phi[j], E[:2, :2], rtol=1e-10, atol=1e-14)
        np.testing.assert_allclose(Gam[j], E[:2, 2], rtol=1e-9, atol=1e-16)


def test_heavily_overdamped_step_does_not_overflow():
    """zeta = 2, w dt = 780: the hyperbolic terms must not be formed separately (they overflow)."""
    Phi, Gam = step_matrices(np.array([2100.0]), 2.0, 0.37)
    assert np.all(np.isfinite(Phi)) and np.all(np.isfinite(Gam))
    # after many time constants (the slow root decays as exp(-0.27 w dt) = exp(-208)) the mode sits
    # at its static deflection 1/w^2 with no velocity
    np.testing.assert_allclose(Gam[0], [1 / 2100.0**2, 0.0], rtol=1e-12, atol=1e-80)
    np.testing.assert_allclose(Phi[0], 0.0, atol=1e-80)


def test_undamped_free_vibration_keeps_energy():
    m = solve_modes(P, theta2=math.pi / 2, theta3=0.4, joint=PinnedSpring(K1=100.0), n_modes=6)
    model = ModalModel(m)
    Phi, _ = step_matrices(m.omega, 0.0, 1e-3)
    x = np.array([np.linspace(1e-3, 6e-3, 6), np.zeros(6)])
    e0 = model.energy(x[0], x[1])
    for _ in range(20000):
        x = np.einsum("nij,jn->in", Phi, x)
    assert abs(model.energy(x[0], x[1]) / e0 - 1) < 1e-11


@pytest.mark.parametrize("joint, theta2", [(Clamped(), math.pi / 2), (PinnedSpring(K1=100.0), math.pi / 2),
                                           (Clamped(), 1.0), (PinnedSpring(K1=100.0, root_twist=True), 1.0)])
def test_modal_frequency_response_converges_to_exact(joint, theta2):
    """Modal superposition plus the static correction against the exact harmonic solution, for every
    input: tau1, tip force, the rigid-rotation load of alpha1 and both Coriolis loads."""
    cfg = dict(theta2=theta2, theta3=0.8, joint=joint)
    m = solve_modes(P, **cfg, n_modes=6)
    model = ModalModel(m)
    loads = input_loads(P, **cfg)
    assert len(loads) == len(INPUT_NAMES) == model.B.shape[1]
    for frac in (0.3, 1.7, 4.1):
        w = frac * m.omega[0]
        for k, load in enumerate(loads):
            if isinstance(joint, Clamped) and k == 0:
                continue
            u = np.eye(len(INPUT_NAMES))[k]
            exact = output_matrix(harmonic_response(P, **cfg, omega=w, load=load))[:, 0]
            q = (model.B @ u) / (m.omega**2 - w**2)
            y = model.C @ q + model.D @ u
            assert np.abs(y - exact).max() < 2e-3 * np.abs(exact).max(), INPUT_NAMES[k]
            y_raw = model.C @ q  # without the correction the error is larger
            assert np.abs(y_raw - exact).max() > np.abs(y - exact).max()


def test_step_response_settles_at_exact_static():
    m = solve_modes(P, theta2=math.pi / 2, theta3=0.5, joint=PinnedSpring(K1=100.0), n_modes=4)
    model = ModalModel(m, damping_ratio=0.3)
    t = np.arange(0.0, 20.0, 1e-3)
    u = np.tile([1.5, 0.0], (t.size, 1))
    y, _ = model.simulate(t, u)
    closed = 1.5 * (P.L2 + P.L3 * math.cos(0.5)) / 100.0  # docs/model.md's rigid turn
    assert y[-1, 0] == pytest.approx(closed, rel=1e-6)


def test_transfer_state_keeps_the_fields():
    cfg = dict(theta2=math.pi / 2, joint=PinnedSpring(K1=100.0), n_modes=8)
    old = solve_modes(P, theta3=0.50, **cfg)
    new = solve_modes(P, theta3=0.51, **cfg)
    q = np.array([1e-3, -5e-4, 2e-4, 0, 0, 0, 0, 0])
    qn, vn = transfer_state(old, new, q, 0.5 * q)
    x2 = np.linspace(0, P.L2, 9)
    x3 = np.linspace(0, P.L3, 9)
    for f, x in ((lambda s: s.phi(x2), x2), (lambda s: s.psi(x3), x3), (lambda s: s.eta(x2), x2)):
        before = q @ f(old)
        after = qn @ f(new)
        assert np.abs(after - before).max() < 2e-3 * np.abs(before).max() + 1e-12
    # projection onto the same modes is the identity
    qi, _ = transfer_state(old, old, q, q)
    np.testing.assert_allclose(qi, q, atol=1e-12)


def test_static_gain_is_symmetric_in_the_dual_outputs():
    m = solve_modes(P, theta2=math.pi / 2, theta3=0.2, joint=PinnedSpring(K1=60.0), n_modes=2)
    G = static_gain(m)
    assert G[0, 0] == pytest.approx(G[1, 1], rel=1e-10)
