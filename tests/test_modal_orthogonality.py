"""The modes' own invariants: Eq. (37) orthogonality, stiffness orthogonality, Rayleigh quotients."""

import math

import numpy as np
import pytest

from modal import ArmParameters, Clamped, PinnedSpring, solve_modes

P = ArmParameters.preset("paper")
CASES = [
    (Clamped(), 90, 0, True), (Clamped(), 90, 45, True), (Clamped(), 90, 90, True), (Clamped(), 90, 170, True),
    (Clamped(), 90, 60, False),
    (PinnedSpring(K1=100.0), 90, 30, True), (PinnedSpring(K1=50.0), 60, -120, True), (PinnedSpring(K1=300.0), 30, 90, False),
    (PinnedSpring(K1=0.0), 90, 60, True), (PinnedSpring(K1=100.0, root_twist=True), 30, 60, True),
    (PinnedSpring(K1=20.0, root_twist=True), 150, -80, True),
]


@pytest.mark.parametrize("joint, theta2, theta3, torsion", CASES)
@pytest.mark.parametrize("preset", ["paper", "table1"])
def test_mass_and_stiffness_orthogonality(joint, theta2, theta3, torsion, preset):
    p = ArmParameters.preset(preset)
    m = solve_modes(p, theta2=math.radians(theta2), theta3=math.radians(theta3), joint=joint, n_modes=8, torsion=torsion)
    assert np.all(np.diff(m.omega) > 0)
    np.testing.assert_allclose(m.mass_matrix, np.eye(8), atol=1e-9)
    K = m.stiffness_matrix
    np.testing.assert_allclose(K, np.diag(m.omega**2), atol=1e-9 * m.omega[-1] ** 2)
    # Rayleigh quotient of each mode is its own frequency (energy balance)
    np.testing.assert_allclose(np.diag(K), m.omega**2, rtol=1e-9, atol=1e-9)


def test_shapes_satisfy_boundary_conditions():
    """Spot-check docs/model.md's elbow and tip conditions on the returned shapes."""
    th3 = math.radians(50)
    m = solve_modes(P, theta2=math.pi / 2, theta3=th3, joint=PinnedSpring(K1=100.0), n_modes=5)
    c, s = math.cos(th3), math.sin(th3)
    L2, L3 = [P.L2], [P.L3]
    w2 = m.omega**2
    d = lambda f, x, k: f(x, derivative=k)[:, 0]
    scale = np.abs(d(m.phi, L2, 3)) * P.EI2 + 1e-30
    np.testing.assert_allclose(d(m.phi, L2, 0), d(m.psi, [0.0], 0), atol=1e-12)
    np.testing.assert_allclose(d(m.psi, [0.0], 1), c * d(m.phi, L2, 1) - s * d(m.eta, L2, 0), atol=1e-11)
    np.testing.assert_allclose(P.EI2 * d(m.phi, L2, 2), c * P.EI3 * d(m.psi, [0.0], 2) + w2 * P.Ic * d(m.phi, L2, 1),
                               atol=1e-9 * scale.max())
    np.testing.assert_allclose(P.GJ2 * d(m.eta, L2, 1), -s * P.EI3 * d(m.psi, [0.0], 2) + w2 * P.Jc(th3) * d(m.eta, L2, 0),
                               atol=1e-9 * scale.max())
    np.testing.assert_allclose(P.EI3 * d(m.psi, L3, 3), -w2 * P.Mtip * d(m.psi, L3, 0), atol=1e-9 * scale.max())
    np.testing.assert_allclose(P.EI2 * d(m.phi, [0.0], 2), (100.0 - w2 * P.J1) * d(m.phi, [0.0], 1), atol=1e-9 * scale.max())


def test_field_equations_hold_inside_links():
    m = solve_modes(P, theta2=math.pi / 2, theta3=1.0, joint=Clamped(), n_modes=6)
    x = np.linspace(0, P.L2, 11)
    lam4 = P.rho2 * m.omega**2 / P.EI2
    np.testing.assert_allclose(m.phi(x, derivative=4), lam4[:, None] * m.phi(x), rtol=1e-7,
                               atol=1e-9 * np.abs(lam4[:, None] * m.phi(x)).max())
    kap2 = P.b2 * m.omega**2 / P.GJ2
    np.testing.assert_allclose(np.gradient(m.eta(x, derivative=1), x, axis=1, edge_order=2)[:, 1:-1],
                               -kap2[:, None] * m.eta(x)[:, 1:-1], atol=1e-6)


def test_sign_convention_is_deterministic():
    a = solve_modes(P, theta2=math.pi / 2, theta3=0.5, joint=Clamped(), n_modes=4)
    b = solve_modes(P, theta2=math.pi / 2, theta3=0.5 + 1e-7, joint=Clamped(), n_modes=4)
    assert np.all(a.tip_deflection > 0)
    np.testing.assert_allclose(np.diag(a.inner_product(b)), 1.0, atol=1e-5)
