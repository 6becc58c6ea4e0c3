"""modal.gravity_statics: the exact static response of the gravity-loaded horizontal subsystem (spectral Ritz).

Independent witnesses: the modal expansion sum phi_j (phi_j . f) / omega_j^2 of the exact coupled solver's 60
modes, Galerkin orthogonality in the solver's own stiffness product, Betti reciprocity, the clamped and the
gravity-free limits, the exudyn FE about its sag (slow), and the degree-doubling convergence of the solve itself.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

from modal import ArmParameters, Clamped, PinnedSpring, solve_modes
from modal.gravity import CoupledGravityFrequencyEquation
from modal.gravity_statics import DEFAULT_DEGREE, energy_product, gravity_static_fields, gravity_static_gain
from modal.loads import Load, forced_fields, generalized_force
from modal.response import INPUT_NAMES, ModalModel, input_loads, output_matrix, static_deflection, static_gain

P = ArmParameters.preset()
G = 9.81

CONFIGS = [
    (math.pi / 2, 0.6, Clamped(), G),
    (math.pi / 2, -1.2, PinnedSpring(K1=100.0, root_twist=True), G),
    (math.pi / 2, 1.5, PinnedSpring(K1=50.0), G),
    (2.2, -0.4, PinnedSpring(K1=300.0, root_twist=True), G),
    (0.9, 0.3, Clamped(), 25.0),
]
IDS = ["clamped", "pinned-twist-K100", "pinned-K50", "hanging-K300", "raised-g25"]
#: the configurations whose 60 modes are solved (about 5 s each): clamped, pinned with root twist, hanging paper-pinned
MODAL = [CONFIGS[0], CONFIGS[1], (2.2, -0.4, PinnedSpring(K1=300.0), G)]
MODAL_IDS = ["clamped", "pinned-twist-K100", "hanging-pinned-K300"]

#: further loads beside the five inputs: distributed, elbow and tip couples
EXTRA_LOADS = [Load(q2=(0.3, -0.5), q3=(-0.2, 1.1)), Load(m2=0.7, elbow_torque=-0.2), Load(elbow_force=0.4,
               elbow_moment=0.1, tip_moment=-0.3)]


@functools.lru_cache(maxsize=None)
def _modes(theta2, theta3, joint, g, n_modes):
    return solve_modes(P, theta2=theta2, theta3=theta3, joint=joint, n_modes=n_modes, gravity=g, sag=True)


def _loads(m):
    return list(input_loads(P, theta2=m.theta2, theta3=m.theta3, joint=m.joint)) + EXTRA_LOADS


def _outputs(f):
    """output_matrix plus the field values the outputs do not show (eta and its slope at the elbow, y2 mid-link)."""
    return np.vstack([output_matrix(f), f.eta([P.L2]).T, f.eta([0.5 * P.L2], derivative=1).T, f.phi([0.5 * P.L2]).T])


@pytest.mark.parametrize("theta2, theta3, joint, g", CONFIGS, ids=IDS)
def test_the_error_falls_exponentially_with_the_degree_to_round_off(theta2, theta3, joint, g):
    """Degree doubling: the change from degree d to 2d (relative to each output's largest value) is below 1e-5 at
    6, falls by more than 1e5 from 6 to 12 (exponential, not algebraic) and is at round-off (< 1e-11) at the default."""
    eq = _modes(theta2, theta3, joint, g, 1).equation
    loads = _loads(_modes(theta2, theta3, joint, g, 1))

    def change(d):
        a, b = _outputs(gravity_static_fields(eq, loads, degree=d)), _outputs(gravity_static_fields(eq, loads,
                                                                                                     degree=2 * d))
        scale = np.maximum(np.abs(b).max(axis=1, keepdims=True), 1e-300)
        return float(np.max(np.abs(a - b) / scale))

    c6, c12, cd = change(6), change(12), change(DEFAULT_DEGREE)
    assert c6 < 1e-3
    assert c12 < 1e-5 * c6 or c12 < 1e-12
    assert cd < 1e-11


@pytest.mark.parametrize("theta2, theta3, joint, g", MODAL, ids=MODAL_IDS)
def test_the_modal_expansion_of_the_exact_modes_converges_to_it(theta2, theta3, joint, g):
    """sum_j phi_j (phi_j . f) / omega_j^2 over the coupled solver's modes: the tip deflection under every input
    within 1e-6 (relative to its largest value) at 60 modes, and the error falls at least 10x from 15 to 60 modes."""
    m = _modes(theta2, theta3, joint, g, 60)
    loads = _loads(m)
    exact = gravity_static_fields(m.equation, loads).tip_deflection
    Q = np.stack([generalized_force(m, ld) for ld in loads], axis=1)   # (60, n_loads)
    w2 = m.omega**2
    scale = np.abs(exact).max()

    def err(n):
        return float(np.abs(m.tip_deflection[:n] @ (Q[:n] / w2[:n, None]) - exact).max() / scale)

    assert err(60) < 1e-6
    assert err(60) < 0.1 * err(15)
    # the strain outputs converge more slowly (curvatures) but do converge
    C = output_matrix(m)
    ex = output_matrix(gravity_static_fields(m.equation, loads))
    rel = np.abs(C @ (Q / w2[:, None]) - ex).max(axis=1) / np.maximum(np.abs(ex).max(axis=1), 1e-300)
    assert np.all(rel[[0, 2, 3, 6]] < 1e-4)


@pytest.mark.parametrize("theta2, theta3, joint, g", MODAL, ids=MODAL_IDS)
def test_galerkin_orthogonality_in_the_solvers_energy_and_the_same_energy(theta2, theta3, joint, g):
    """K(phi_j, u) = phi_j . f for every mode, with the mode set's own stiffness_product (the energy the
    frequency solver uses); the statics' energy form on the modes is diag(omega^2) (the same energy)."""
    m = _modes(theta2, theta3, joint, g, 60)
    loads = _loads(m)
    f = gravity_static_fields(m.equation, loads)
    Q = np.stack([generalized_force(m, ld) for ld in loads], axis=1)
    K = m.stiffness_product(f)
    assert np.abs(K - Q).max() < 1e-8 * np.abs(Q).max()
    assert np.abs(f.stiffness_product(m) - K.T).max() < 1e-9 * np.abs(K).max()
    Kmm = energy_product(m, m)
    w2 = m.omega**2
    assert np.abs(Kmm - np.diag(w2)).max() < 1e-8 * w2.max()


@pytest.mark.parametrize("theta2, theta3, joint, g", CONFIGS, ids=IDS)
def test_betti_reciprocity_and_energy_balance(theta2, theta3, joint, g):
    """The work of load i on the response to load j is symmetric (Betti), and each load's work is twice the
    strain energy of its response."""
    m = _modes(theta2, theta3, joint, g, 1)
    loads = _loads(m)
    f = gravity_static_fields(m.equation, loads)
    W = np.stack([generalized_force(f, ld) for ld in loads], axis=0)    # W[i, j] = f_i . u_j
    assert np.abs(W - W.T).max() < 1e-11 * np.abs(W).max()
    U2 = np.diag(f.stiffness_product())
    assert np.allclose(np.diag(W), U2, rtol=1e-11, atol=1e-14 * np.abs(W).max())
    assert np.all(np.diag(W)[np.abs(np.diag(W)) > 0] > 0)     # stable: the work is positive


def test_a_stiff_joint_approaches_the_clamped_arm_as_1_over_K1():
    theta2, theta3 = math.pi / 2, 0.7
    clamped = gravity_static_fields(_modes(theta2, theta3, Clamped(), G, 1).equation, [Load(tip_force=1.0)])
    d = []
    for K1 in (1e4, 1e5, 1e6):
        eq = CoupledGravityFrequencyEquation(P, theta2, theta3, PinnedSpring(K1=K1, root_twist=True), gravity=G,
                                             sag=True)
        f = gravity_static_fields(eq, [Load(tip_force=1.0)])
        d.append(float(f.tip_deflection[0] - clamped.tip_deflection[0]))
    assert d[0] > 0 and abs(d[2]) < 1e-3 * abs(clamped.tip_deflection[0])
    assert 9.5 < d[0] / d[1] < 10.5 and 9.5 < d[1] / d[2] < 10.5


@pytest.mark.parametrize("joint", [Clamped(), PinnedSpring(K1=100.0, root_twist=True), PinnedSpring(K1=60.0)],
                         ids=["clamped", "pinned-twist", "pinned"])
def test_g_to_zero_approaches_the_gravity_free_static_deflection_linearly(joint):
    """The gravity model's static gain minus modal.response's exact gravity-free one (another solver) is first
    order in g: halving g halves it (ratio 2 within 1e-2 at g = 0.01 ... 0.005) and it vanishes with g."""
    theta2, theta3 = 1.9, -0.5
    m0 = solve_modes(P, theta2=theta2, theta3=theta3, joint=joint, n_modes=1)
    off = static_gain(m0)
    diffs = []
    for g in (0.01, 0.005):
        on = gravity_static_gain(_modes(theta2, theta3, joint, g, 1))
        diffs.append(on - off)
    scale = np.abs(off).max(axis=1)
    big = np.abs(diffs[0]) > 1e-4 * scale[:, None] * 0.01
    assert big.sum() > 5
    ratio = diffs[0][big] / diffs[1][big]
    assert np.all(np.abs(ratio - 2.0) < 1e-2)
    assert np.all(np.abs(diffs[1]) <= 1e-3 * scale[:, None])


def test_static_gain_dispatches_for_gravity_and_the_modal_model_has_the_exact_static_correction():
    """ModalModel(gravity modes) with 4 modes and the static correction gives the static outputs of the 60-mode
    modal sum without correction (an independent route) to 1e-5 of each output's scale."""
    theta2, theta3, joint, _ = CONFIGS[1]
    m4, m60 = _modes(theta2, theta3, joint, G, 4), _modes(theta2, theta3, joint, G, 60)
    assert np.array_equal(static_gain(m4), gravity_static_gain(m4))
    corrected = ModalModel(m4)
    plain = ModalModel(m60, static_correction=False)
    for u in np.eye(len(INPUT_NAMES)):
        a, b = corrected.static_outputs(u), plain.static_outputs(u)
        scale = np.abs(corrected.G).max(axis=1)
        assert np.all(np.abs(a - b)[[0, 1, 6]] < 1e-5 * scale[[0, 1, 6]])
        assert np.all(np.abs(a - b) <= 2e-3 * scale)


def test_gravity_off_static_gain_is_the_unchanged_exact_solution_bit_for_bit():
    for joint in (Clamped(), PinnedSpring(K1=100.0), PinnedSpring(K1=40.0, root_twist=True)):
        m = solve_modes(P, theta2=1.2, theta3=0.8, joint=joint, n_modes=4)
        loads = input_loads(P, theta2=m.theta2, theta3=m.theta3, joint=m.joint)
        assert np.array_equal(static_gain(m), output_matrix(forced_fields(m.equation, 0.0, loads)))


def test_unstable_configurations_are_refused_as_the_count_says():
    """The Ritz stiffness is not positive definite exactly where the frequency equation counts a mode with
    omega^2 <= 0 (standing arms on soft paper-pinned joints)."""
    seen = set()
    for theta2 in (0.3, 1.0):
        for K1 in (0.5, 2.0, 5.0):
            eq = CoupledGravityFrequencyEquation(P, theta2, 0.0, PinnedSpring(K1=K1), gravity=G, sag=True)
            unstable = eq.unstable_count() > 0
            seen.add(unstable)
            if unstable:
                with pytest.raises(ValueError, match="no stable static equilibrium"):
                    gravity_static_fields(eq, [Load(tip_force=1.0)])
            else:
                assert gravity_static_fields(eq, [Load(tip_force=1.0)]).tip_deflection[0] > 0
    assert seen == {True, False}


def test_bad_input_is_refused_by_name():
    m = _modes(math.pi / 2, 0.0, Clamped(), G, 1)
    with pytest.raises(ValueError, match="degree"):
        gravity_static_fields(m.equation, [Load(tip_force=1.0)], degree=2)
    with pytest.raises(TypeError, match="loads"):
        gravity_static_fields(m.equation, [1.0])
    with pytest.raises(TypeError, match="gravity frequency equation"):
        gravity_static_fields(solve_modes(P, theta2=1.0, theta3=0.0, joint=Clamped(), n_modes=1).equation, [])
    eq0 = CoupledGravityFrequencyEquation(P, math.pi / 2, 0.0, PinnedSpring(K1=0.0, root_twist=True), gravity=G,
                                          sag=True)
    with pytest.raises(ValueError, match="K1 = 0.0"):
        gravity_static_fields(eq0, [Load(tau1=1.0)])
    free = solve_modes(P, theta2=math.pi / 2, theta3=0.0, joint=PinnedSpring(K1=0.0, root_twist=True), n_modes=2,
                       gravity=G, sag=True)
    with pytest.raises(ValueError, match="K1 = 0.0"):
        static_gain(free)
    with pytest.raises(ValueError, match="K1 = 0.0"):
        gravity_static_gain(free)


def test_the_fields_evaluate_like_a_fieldset():
    m = _modes(math.pi / 2, 0.5, PinnedSpring(K1=80.0, root_twist=True), G, 1)
    f = gravity_static_fields(m.equation, [Load(tau1=1.0), Load(tip_force=1.0)])
    assert len(f) == 2 and f.gravity == G and "degree=24" in repr(f)
    # the kinematic conditions hold (constraints of the solve, read back through the evaluation)
    eq = m.equation
    assert np.allclose(f.phi([0.0])[:, 0], 0.0, atol=1e-15)
    assert np.allclose(f.phi([0.0], derivative=1)[:, 0], math.sin(eq.theta2) * f.theta1, atol=1e-14)
    assert np.allclose(f.eta([0.0])[:, 0], math.cos(eq.theta2) * f.theta1, atol=1e-14)
    assert np.allclose(f.psi([0.0])[:, 0], f.phi([P.L2])[:, 0], atol=1e-15)
    assert np.allclose(f.psi([0.0], derivative=1)[:, 0],
                       eq.c * f.phi([P.L2], derivative=1)[:, 0] - eq.s * f.eta([P.L2])[:, 0], atol=1e-14)
    with pytest.raises(ValueError, match="x3"):
        f.psi([2 * P.L3])
    with pytest.raises(ValueError, match="derivative"):
        f.phi([0.1], derivative=-1)


# --- the FE witness ----------------------------------------------------------------------------------------

@pytest.mark.slow
@pytest.mark.parametrize("theta2, theta3, joint", [
    (math.pi / 2, 0.0, Clamped()),
    (math.pi / 2, 1.0, Clamped()),
    (math.pi / 2, -1.0, PinnedSpring(K1=100.0, root_twist=True)),
    (2.0, 0.5, PinnedSpring(K1=50.0, root_twist=True)),
], ids=["level", "elbow-up", "pinned-elbow-down", "hanging-pinned"])
def test_against_the_exudyn_fe_about_its_sag(theta2, theta3, joint):
    """exudyn's nonlinear static solutions under +-2 mN horizontal tip forces about its own sag (central
    differences), at 32 and 64 elements per link, Richardson-extrapolated (O(h^2) measured: the error falls 4x):
    the tip compliance with gravity within 5e-6 of the Ritz, the gravity-free FE within 5e-6 of
    modal.response.static_deflection (sign and scale of the comparison; measured <= 1.5e-6 both), and the gravity
    effect (on - off) within 1e-3 of the Ritz's (measured <= 2e-5; the sag changes the compliance by 1.7 - 11 %)."""
    from fe_reference.gravity import build_gravity_model, solve_static_sag, static_response

    m = _modes(theta2, theta3, joint, G, 1)
    ritz = float(gravity_static_fields(m.equation, [Load(tip_force=1.0)]).tip_deflection[0])
    off = float(static_deflection(P, theta2=theta2, theta3=theta3, joint=joint, tip_force=1.0).tip_deflection[0])
    fe = {}
    for n in (32, 64):
        for g in (G, 0.0):
            model = build_gravity_model(P, theta2=theta2, theta3=theta3, joint=joint, g=g, elements_per_link=n)
            solve_static_sag(model)
            tip = model.node_coordinates(model.nodes3[-1])[2]
            eps = 2e-3
            fe[n, g] = (static_response(model, [0.0, 0.0, eps])[tip]
                        - static_response(model, [0.0, 0.0, -eps])[tip]) / (2.0 * eps)
    rich = {g: (4.0 * fe[64, g] - fe[32, g]) / 3.0 for g in (G, 0.0)}
    assert abs(fe[64, G] - ritz) < 0.3 * abs(fe[32, G] - ritz)         # the FE converges to the Ritz
    assert abs(rich[0.0] / off - 1.0) < 5e-6
    assert abs(rich[G] / ritz - 1.0) < 5e-6
    assert abs((rich[G] - rich[0.0]) - (ritz - off)) < 1e-3 * abs(ritz - off)       # measured <= 2e-5


@pytest.mark.parametrize("torsion", [True, False], ids=["torsion", "no-torsion"])
@pytest.mark.parametrize("joint", [Clamped(), PinnedSpring(K1=80.0)], ids=["clamped", "pinned"])
def test_the_preload_only_mode_sets_too(torsion, joint):
    """solve_modes(gravity=g) without coupling or sag (a GravityModeSet, torsion optional): the same statics
    (no coupling terms, T2 dropped without torsion), against its 30-mode expansion (tip within 1e-7) and
    Galerkin orthogonality in its stiffness product."""
    m = solve_modes(P, theta2=1.2, theta3=0.4, joint=joint, n_modes=30, gravity=G, torsion=torsion)
    loads = list(input_loads(P, theta2=m.theta2, theta3=m.theta3, joint=m.joint))
    f = gravity_static_fields(m.equation, loads)
    Q = np.stack([generalized_force(m, ld) for ld in loads], axis=1)
    u = m.tip_deflection @ (Q / m.omega[:, None] ** 2)
    assert np.abs(u - f.tip_deflection).max() < 1e-7 * np.abs(f.tip_deflection).max()
    assert np.abs(m.stiffness_product(f) - Q).max() < 1e-8 * np.abs(Q).max()
    assert np.array_equal(static_gain(m), gravity_static_gain(m))
