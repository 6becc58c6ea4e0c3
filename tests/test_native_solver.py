"""The native FMU's C solver, called in its own binary, held to modal/ (the reference) and to invariants."""

import dataclasses
import math

import numpy as np
import pytest

from fmu.engine import step_coefficients as python_step_coefficients
from modal import ArmParameters, Clamped, PinnedSpring, solve_modes
from modal.calibrate import jc0_from_torsion_frequency
from modal.frequency import FrequencyEquation
from modal.modes import root_clusters
from modal.loads import (Load, forced_fields, generalized_force, rigid_inertia, rigid_rotation_field,
                         rigid_rotation_load)
from modal.response import (INPUT_NAMES, OUTPUT_NAMES, Gauges, ModalModel, input_loads, output_matrix,
                            static_deflection, static_gain)
from fmu.native.testing import N_INPUTS, N_OUTPUTS, NativeError, NativeSolver, config_struct, load_vector

P = ArmParameters.preset("paper")


@pytest.fixture(scope="module")
def native():
    return NativeSolver()


def random_case(rng):
    """A random arm, joint, configuration and mode count (parameters within x0.6..x1.6 of the preset)."""
    vals = {k: v * float(rng.uniform(0.6, 1.6)) for k, v in P.as_dict().items()}
    params = ArmParameters(**vals)
    kind = rng.integers(0, 4)
    torsion = bool(rng.random() < 0.85)
    if kind == 0:
        joint = Clamped()
    elif kind == 1 and torsion:
        joint = PinnedSpring(K1=float(rng.uniform(5.0, 400.0)), root_twist=True)
    elif kind == 2:
        joint = PinnedSpring(K1=0.0)
    else:
        joint = PinnedSpring(K1=float(rng.uniform(5.0, 400.0)))
    theta2 = float(rng.uniform(0.05, math.pi - 0.05))
    theta3 = float(rng.uniform(-math.pi, math.pi))
    n = int(rng.integers(3, 9))
    gauges = Gauges(x2=float(rng.uniform(0, params.L2)), r2=0.003, x3=float(rng.uniform(0, params.L3)), r3=0.002,
                    x2_shear=float(rng.uniform(0, params.L2)), r2_shear=0.003)
    return params, joint, theta2, theta3, n, torsion, gauges


CASES = [random_case(np.random.default_rng(seed)) for seed in range(24)] + [
    (P, Clamped(), math.pi / 2, 0.0, 6, True, Gauges()),  # theta3 = 0: link-2 torsion decouples exactly
    (P, PinnedSpring(K1=100.0), math.pi / 2, math.pi, 4, True, Gauges()),  # links folded back
    (P, PinnedSpring(K1=100.0), 1e-3 * 1.5, 0.3, 4, True, Gauges()),  # sin(theta2) near its lower limit
    (P, Clamped(), 0.0, 1.0, 5, False, Gauges()),  # clamped, link 2 vertical, no torsion
    (P, PinnedSpring(K1=100.0), math.pi / 2, 0.4, 30, True, Gauges()),  # the FMU's largest n_modes
]


def _scale(a, axis=None):
    return np.maximum(np.abs(a).max(axis=axis, keepdims=axis is not None), 1e-300)


@pytest.mark.parametrize("case", range(len(CASES)))
def test_modal_model_equals_python(native, case):
    """omega, B, C, D and eta(L2) of every mode (deterministic signs) as modal/ computes them."""
    params, joint, th2, th3, n, torsion, gauges = CASES[case]
    modes = solve_modes(params, theta2=th2, theta3=th3, joint=joint, n_modes=n, torsion=torsion)
    ref = ModalModel(modes, gauges=gauges)
    c = native.solve(config_struct(params, th2, th3, joint, n, torsion), gauges)
    assert (N_INPUTS, N_OUTPUTS) == (len(INPUT_NAMES), len(OUTPUT_NAMES))
    assert ref.B.shape == c["B"].shape and ref.C.shape == c["C"].shape and ref.D.shape == c["D"].shape
    np.testing.assert_allclose(c["omega"], modes.omega, rtol=1e-12, atol=1e-9)
    # per output row / input column, relative to the largest entry (a mode's shape is fixed to ~1e-13);
    # B's columns alpha1, coriolis2, coriolis3 are quadratures of the motion loads against the modes
    assert np.all(np.abs(c["B"] - ref.B) <= 1e-10 * _scale(ref.B, 0))
    assert np.all(np.abs(c["C"] - ref.C) <= 1e-10 * _scale(ref.C, 1) + 1e-300)
    eta = modes.eta([params.L2])[:, 0]
    assert np.all(np.abs(c["eta"] - eta) <= 1e-10 * _scale(eta))
    # D = G - C W^-2 B cancels most of G: hold each entry to its output's scale per unit input
    if ref.G is None:
        np.testing.assert_array_equal(c["D"], 0.0)
    else:
        per_input = np.outer(np.abs(ref.C).max(axis=1), (np.abs(ref.B) / modes.omega[:, None] ** 2).max(axis=0))
        assert np.all(np.abs(c["D"] - ref.D) <= 1e-10 * np.maximum(np.abs(ref.G), per_input))


def mode_scale(modes, x2, x3):
    """Each mode's size in metres: the largest of its fields and their derivatives times length^d."""
    p = modes.params
    parts = [np.abs(modes.phi(x2, derivative=d)).max(axis=1) * p.L2**d for d in range(4)]
    parts += [np.abs(modes.psi(x3, derivative=d)).max(axis=1) * p.L3**d for d in range(4)]
    parts += [np.abs(modes.eta(x2, derivative=d)).max(axis=1) * p.L2 ** (d + 1) for d in range(2)]
    return np.max(parts, axis=0)[:, None]


@pytest.mark.parametrize("case", [0, 3, 7, 11, 24, 27])
def test_mode_shapes_equal_python(native, case):
    params, joint, th2, th3, n, torsion, _ = CASES[case]
    modes = solve_modes(params, theta2=th2, theta3=th3, joint=joint, n_modes=n, torsion=torsion)
    cfg = config_struct(params, th2, th3, joint, n, torsion)
    x2 = np.linspace(0.0, params.L2, 7)
    x3 = np.linspace(0.0, params.L3, 7)
    size = mode_scale(modes, x2, x3)  # a rigid or a pure-torsion mode has bending parts at round-off
    for d in range(4):
        for which, x, ref, L in ((0, x2, modes.phi(x2, derivative=d), params.L2),
                                 (1, x3, modes.psi(x3, derivative=d), params.L3)):
            got = native.fields(cfg, which, x, d)
            assert np.all(np.abs(got - ref) * L**d <= 1e-10 * size)
    for d in range(2):
        got = native.fields(cfg, 2, x2, d)
        assert np.all(np.abs(got - modes.eta(x2, derivative=d)) * params.L2 ** (d + 1) <= 1e-10 * size)


def crossing_case(k, theta3):
    """The preset arm, clamped, with Jc0 calibrated so that the elbow twist's frequency equals the k-th
    no-torsion frequency at theta3 = 0 (where torsion decouples): a torsion mode crossing a bending mode,
    exactly at theta3 = 0, nearly for small theta3 (the roots split by ~theta3 relative)."""
    p = ArmParameters.preset()
    mb = solve_modes(p, theta2=math.pi / 2, theta3=0.0, joint=Clamped(), n_modes=4, torsion=False)
    q = dataclasses.replace(p, Jc0=jc0_from_torsion_frequency(p, mb.frequencies_hz[k]), Jc_sin2=0.0)
    return q, math.pi / 2, theta3, Clamped(), 4, True


CROSSINGS = [(k, th3) for k in (1, 2) for th3 in (0.0, 1e-12, 1e-8, 1e-7, 1e-5)]


@pytest.mark.parametrize("k, theta3", CROSSINGS)
def test_coincident_and_nearly_coincident_roots_equal_python(native, k, theta3):
    """Roots closer than modal.modes.CLUSTER_RTOL: the same frequencies, M-orthonormal shapes, the same model.

    Frequencies to 1e-12 as everywhere. Each single root's mode (B row, C column, eta(L2), the shapes at
    points) is compared directly, as in the tests above (relative to each quantity's largest entry over the
    modes, 1e-10, or 1e-12 / gap for a root a relative gap from its neighbour: the perturbation that moves
    the roots by 1e-12 mixes the null vectors of two roots by 1e-12 / gap; at theta3 = 1e-5 the two roots are
    8e-6 apart, a bound of 1.2e-7, measured 1.4e-10 on one processor and 6e-11 on another).
    Within a cluster the individual shapes are not determined beyond ~1e-8 (and not at all where the roots
    coincide exactly, at theta3 = 0): any orthogonal mix of the cluster's M-orthonormal modes is as good,
    so there the comparison is basis-independent: with F the cluster's modes' rows of all those quantities,
    F^T F (the projector onto the cluster's span, seen through the outputs) and F^T diag(1/omega^2) F (the
    cluster's part of the static compliance C W^-2 B) must agree; D, a sum over all modes, is compared as
    above."""
    params, th2, th3, joint, n, torsion = crossing_case(k, theta3)
    gauges = Gauges()
    modes = solve_modes(params, theta2=th2, theta3=th3, joint=joint, n_modes=n, torsion=torsion)
    ref = ModalModel(modes, gauges=gauges)
    cfg = config_struct(params, th2, th3, joint, n, torsion)
    c = native.solve(cfg, gauges)
    np.testing.assert_allclose(c["omega"], modes.omega, rtol=1e-12, atol=1e-9)
    M, K = native.products(cfg)
    np.testing.assert_allclose(M, np.eye(n), atol=1e-7)  # modal/ measures <= 2.4e-8 in such clusters
    np.testing.assert_allclose(K, np.diag(c["omega"] ** 2), atol=1e-7 * c["omega"].max() ** 2)
    x2 = np.linspace(0.0, params.L2, 7)
    x3 = np.linspace(0.0, params.L3, 7)
    cols_ref = [ref.B, ref.C.T, modes.eta([params.L2])]
    cols_c = [c["B"], c["C"].T, c["eta"][:, None]]
    for d in range(3):
        cols_ref += [modes.phi(x2, derivative=d), modes.psi(x3, derivative=d), modes.eta(x2, derivative=d)]
        cols_c += [native.fields(cfg, 0, x2, d), native.fields(cfg, 1, x3, d), native.fields(cfg, 2, x2, d)]
    # scales over the modes: per input (B), per output (C), of eta(L2), and per field and derivative (shapes)
    scale = np.concatenate([_scale(r, 0) if i < 3 else np.full((1, r.shape[1]), _scale(r))
                            for i, r in enumerate(cols_ref)], axis=1)
    Fr = np.concatenate(cols_ref, axis=1) / scale
    Fc = np.concatenate(cols_c, axis=1) / scale
    groups = root_clusters(modes.omega)
    if theta3 <= 1e-7:
        assert any(g.size == 2 for g in groups), "the crossing should form a cluster"
    w = modes.omega
    gap = np.minimum(np.abs(w / np.roll(w, 1) - 1), np.abs(np.roll(w, -1) / w - 1))  # to the nearest other root
    gap[0], gap[-1] = abs(w[1] / w[0] - 1), abs(w[-1] / w[-2] - 1)
    for g in groups:
        if g.size == 1:  # a shape is fixed to ~1e-12 / gap by roots that agree to 1e-12 (first-order perturbation)
            assert np.all(np.abs(Fc[g] - Fr[g]) <= max(1e-10, 1e-12 / gap[g[0]]))
        else:
            assert np.all(np.abs(Fc[g].T @ Fc[g] - Fr[g].T @ Fr[g]) <= 1e-10)
            w2 = modes.omega[g].min() ** 2  # the compliance in units of the cluster's 1/omega^2
            got = Fc[g].T @ (Fc[g] / c["omega"][g, None] ** 2) * w2
            want = Fr[g].T @ (Fr[g] / modes.omega[g, None] ** 2) * w2
            assert np.all(np.abs(got - want) <= 1e-10)
    # D = G - C W^-2 B: G's error plus the modes' through the sum, each mode's B row and C column held above to
    # tol_j of their scales over the modes: sum_j tol_j (sC_i |B_jk| + |C_ij| sB_k) / w_j^2
    tol_j = np.where([any(j in g and g.size > 1 for g in groups) for j in range(n)], 1e-10,
                     np.maximum(1e-10, 1e-12 / np.maximum(gap, 1e-300))) / modes.omega**2
    sB, sC = _scale(ref.B, 0), _scale(ref.C.T, 0)
    bound = 1e-10 * np.abs(ref.G) + sC.T * (tol_j @ np.abs(ref.B))[None, :] + (np.abs(ref.C) @ tol_j)[:, None] * sB
    assert np.all(np.abs(c["D"] - ref.D) <= bound)


@pytest.mark.parametrize("case", range(0, len(CASES), 3))
def test_wittrick_williams_count_equals_python(native, case):
    params, joint, th2, th3, n, torsion, _ = CASES[case]
    eq = FrequencyEquation(params, th2, th3, joint, torsion=torsion)
    w = eq.frequency_scale() * np.exp(np.random.default_rng(case).uniform(-5.0, 4.5, 200))
    np.testing.assert_array_equal(native.count(config_struct(params, th2, th3, joint, n, torsion), w), eq.count(w))


@pytest.mark.parametrize("case", range(len(CASES)))
def test_modes_are_orthonormal_in_eq37_and_their_stiffness_is_omega_squared(native, case):
    """Invariants the C side checks on itself (docs/model.md): <i,j> = delta_ij, stiffness = w_i^2 delta_ij."""
    params, joint, th2, th3, n, torsion, _ = CASES[case]
    cfg = config_struct(params, th2, th3, joint, n, torsion)
    w = native.solve(cfg)["omega"]
    M, K = native.products(cfg)
    np.testing.assert_allclose(M, np.eye(n), atol=1e-9)
    np.testing.assert_allclose(K, np.diag(w**2), atol=1e-8 * max(w.max() ** 2, 1.0))


@pytest.mark.parametrize("case", [1, 5, 9, 28])
def test_state_transfer_projection_equals_python(native, case):
    params, joint, th2, th3, n, torsion, _ = CASES[case]
    old = solve_modes(params, theta2=th2, theta3=th3, joint=joint, n_modes=n, torsion=torsion)
    t2n = min(max(th2 + 0.02, 0.01), math.pi - 0.01)
    t3n = th3 - 0.03 if th3 > 0 else th3 + 0.03
    new = solve_modes(params, theta2=t2n, theta3=t3n, joint=joint, n_modes=n, torsion=torsion)
    got = native.cross_product(config_struct(params, th2, th3, joint, n, torsion),
                               config_struct(params, t2n, t3n, joint, n, torsion))
    np.testing.assert_allclose(got, new.inner_product(old), atol=1e-10)


@pytest.mark.parametrize("theta2, theta3", [(math.pi / 2, 0.0), (math.pi / 2, 0.7), (1.1, -2.0), (2.9, 3.0)])
def test_static_rigid_turn_is_the_closed_form(native, theta2, theta3):
    """docs/model.md: under a constant tau1 the pinned arm turns rigidly (T2(0) = 0): no strain."""
    K1, tau1 = 80.0, 1.7
    y = native.static_outputs(config_struct(P, theta2, theta3, PinnedSpring(K1=K1)), tau1, 0.0)
    tip = tau1 * math.sin(theta2) * (P.L2 + P.L3 * math.cos(theta3)) / K1
    assert y[0] == pytest.approx(tip, rel=1e-12, abs=1e-15)
    assert y[1] == pytest.approx(tau1 / K1, rel=1e-12)
    assert np.all(np.abs(y[2:5]) < 1e-14)
    assert abs(y[6]) < 1e-12 * abs(tip) + 1e-16  # the turn is the rigid field: no elastic tip deflection
    ref = output_matrix(static_deflection(P, theta2=theta2, theta3=theta3, joint=PinnedSpring(K1=K1), tau1=tau1))
    np.testing.assert_allclose(y, ref[:, 0], rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("zeta", [0.0, 0.03, 0.9, 1.0, 2.0, 10.0])
@pytest.mark.parametrize("dt", [1e-4, 1e-3, 0.37])
def test_step_coefficients_equal_python(native, zeta, dt):
    w = np.array([0.0, 0.8, 7.9, 150.0, 2100.0, 9e4])
    got = native.step_coefficients(w, zeta, dt)
    ref = python_step_coefficients(w, zeta, dt)
    for g, r in zip(got, ref):
        np.testing.assert_allclose(g, r, rtol=1e-12, atol=1e-300)


@pytest.mark.parametrize("n", [1, 2, 7, 32, 36, 120])
def test_gauss_legendre_is_exact_for_its_polynomial_degree(native, n):
    t, w = native.gauss_legendre(n)
    for deg in range(0, 2 * n, 2):
        assert w @ t**deg == pytest.approx(2.0 / (deg + 1), rel=2e-13)
    np.testing.assert_allclose(t, -t[::-1], atol=1e-16)
    # numpy's leggauss (used by modal/) is itself accurate to ~1e-12 in the weights at n = 120
    tr, wr = np.polynomial.legendre.leggauss(n)
    np.testing.assert_allclose(t, tr, atol=2e-15)
    np.testing.assert_allclose(w, wr, rtol=5e-11)


@pytest.mark.parametrize("params, theta2, theta3, joint, n, torsion, words", [
    (P, 0.0, 0.1, PinnedSpring(K1=1.0), 4, True, ["theta2 = 0.0 rad", "sin(theta2)", "[0.001, 3.14059]"]),
    (P, 1.0, 3.5, Clamped(), 4, True, ["theta3 = 3.5 rad", "[-3.14159, 3.14159]"]),
    (P, 1.0, 0.1, PinnedSpring(K1=1.0, root_twist=True), 4, False, ["root_twist", "torsion"]),
    (P, 1.0, 0.1, Clamped(), 0, True, ["n_modes = 0", "[1, 60]"]),
])
def test_bad_configuration_is_rejected_with_a_message(native, params, theta2, theta3, joint, n, torsion, words):
    with pytest.raises(NativeError) as exc:
        native.solve(config_struct(params, theta2, theta3, joint, n, torsion))
    for w in words:
        assert w in str(exc.value)


def test_bad_parameters_are_rejected_naming_them(native):
    cfg = config_struct(P, 1.0, 0.1, Clamped())
    cfg.params[9] = -24.4  # EI2
    with pytest.raises(NativeError, match=r"EI2 = -24.4 is not allowed: it must be finite and > 0"):
        native.solve(cfg)
    cfg = config_struct(P, 1.0, 0.1, Clamped())
    cfg.params[14] = -1.0  # Jc_sin2 below -Jc0
    with pytest.raises(NativeError, match=r"Jc_sin2 = -1.0 is not allowed with Jc0"):
        native.solve(cfg)


# --- the loads of the joint motion (modal/loads.py) and exact statics under general loads ----------------------

def _static_cases():
    """Every configuration of CASES that has a static equilibrium (no free joint), with torsion on and off."""
    return [c for c in CASES if not (isinstance(c[1], PinnedSpring) and c[1].K1 == 0.0)]


STATIC_CASES = _static_cases()


@pytest.mark.parametrize("case", range(len(CASES)))
def test_input_loads_and_rigid_field_equal_python(native, case):
    """The unit load of each input (tau1, tip_force, the rigid-rotation load, the two Coriolis loads) and the
    rigid-rotation field: the same formulas, so equal to a few ulp."""
    params, joint, th2, th3, n, torsion, _ = CASES[case]
    loads, r = native.input_loads(config_struct(params, th2, th3, joint, n, torsion))
    ref = np.array([load_vector(ld) for ld in input_loads(params, theta2=th2, theta3=th3, joint=joint)])
    np.testing.assert_allclose(loads, ref, rtol=4e-16, atol=1e-300)
    rf = rigid_rotation_field(params, theta2=th2, theta3=th3, joint=joint)
    np.testing.assert_allclose(r, [rf.slope2, rf.twist2, rf.y3_root, rf.slope3, rf.tip], rtol=4e-16, atol=1e-300)


def random_load(rng, scale=1.0):
    """A load with every component random (distributed, elbow, tip, joint torque)."""
    u = lambda: float(rng.uniform(-scale, scale))
    return Load(q2=(u(), u()), q3=(u(), u()), m2=u(), elbow_force=u(), elbow_moment=u(), elbow_torque=u(),
                tip_force=u(), tip_moment=u(), tau1=u())


def _single_loads(rng):
    """Each component of a load alone (so that each path of the virtual work and the particular solutions is
    compared on its own), then a random mix."""
    names = ("q2", "q3", "m2", "elbow_force", "elbow_moment", "elbow_torque", "tip_force", "tip_moment", "tau1")
    out = []
    for nm in names:
        if nm in ("q2", "q3"):
            out += [Load(**{nm: (1.3, 0.0)}), Load(**{nm: (0.0, -2.1)})]
        else:
            out.append(Load(**{nm: 0.7}))
    return out + [random_load(rng) for _ in range(3)]


@pytest.mark.parametrize("case", range(0, len(CASES), 2))
def test_generalized_force_equals_python(native, case):
    """Virtual work of every kind of load on the modes (Gauss-Legendre quadrature of the distributed loads plus
    the point terms), relative to the load's largest modal force."""
    params, joint, th2, th3, n, torsion, _ = CASES[case]
    modes = solve_modes(params, theta2=th2, theta3=th3, joint=joint, n_modes=n, torsion=torsion)
    cfg = config_struct(params, th2, th3, joint, n, torsion)
    for ld in _single_loads(np.random.default_rng(100 + case)):
        ref = generalized_force(modes, ld)
        got = native.generalized_force(cfg, ld)
        assert np.all(np.abs(got - ref) <= 1e-10 * _scale(ref)), (ld, got, ref)


@pytest.mark.parametrize("case", range(len(STATIC_CASES)))
def test_static_solutions_under_general_loads_equal_python(native, case):
    """Exact statics (omega = 0) under each kind of load: homogeneous solution from H v = rhs with the polynomial
    particular solutions' boundary values taken off rhs, fields = basis part + polynomial part; all seven outputs
    to 1e-10 of each output's largest value over the loads."""
    params, joint, th2, th3, n, torsion, gauges = STATIC_CASES[case]
    loads = _single_loads(np.random.default_rng(200 + case))
    eq = FrequencyEquation(params, th2, th3, joint, torsion=torsion)
    ref = output_matrix(forced_fields(eq, 0.0, loads), gauges)
    got = native.static_load_outputs(config_struct(params, th2, th3, joint, n, torsion), loads, gauges)
    assert got.shape == ref.shape == (len(OUTPUT_NAMES), len(loads))
    assert np.all(np.abs(got - ref) <= 1e-10 * _scale(ref, 1) + 1e-300)


@pytest.mark.parametrize("case", range(len(STATIC_CASES)))
def test_static_gain_equals_python(native, case):
    """G (7 x 5), the exact static outputs per unit input, which D = G - C W^-2 B corrects with; and the static
    deflection under a constant alpha1 (static_deflection(alpha1=...)) equals its column."""
    params, joint, th2, th3, n, torsion, gauges = STATIC_CASES[case]
    modes = solve_modes(params, theta2=th2, theta3=th3, joint=joint, n_modes=n, torsion=torsion)
    ref = static_gain(modes, gauges)
    cfg = config_struct(params, th2, th3, joint, n, torsion)
    loads, _ = native.input_loads(cfg)
    got = native.static_load_outputs(cfg, loads, gauges)
    assert np.all(np.abs(got - ref) <= 1e-10 * _scale(ref, 1) + 1e-300)
    alpha1 = -1.7
    d = output_matrix(static_deflection(params, theta2=th2, theta3=th3, joint=joint, torsion=torsion, alpha1=alpha1),
                      gauges)[:, 0]
    c = native.static_load_outputs(cfg, [rigid_rotation_load(params, theta2=th2, theta3=th3, joint=joint)
                                         .scaled(alpha1)], gauges)[:, 0]
    assert np.all(np.abs(c - d) <= 1e-10 * np.abs(ref).max(axis=1) * abs(alpha1) + 1e-300)


def _uniform_arm(EI=3.0, rho=0.7, L=0.4):
    """Two equal links, no bodies: with theta3 = 0 the straight arm is one uniform beam of length 2L."""
    return ArmParameters(L2=L, L3=L, rho2=rho, rho3=rho, EI2=EI, EI3=EI, GJ2=1.0, b2=1e-6, Mc=0.0, Ic=0.0, Jc0=0.0,
                         Jc_sin2=0.0, Mtip=0.0, Itip=0.0, J1=0.0)


def _static_model_outputs(c, u):
    """The C modal model's static outputs under constant inputs u: C W^-2 B u + D u."""
    return c["C"] @ (c["B"] @ u / c["omega"] ** 2) + c["D"] @ u


def test_uniform_cantilever_under_alpha1_is_the_closed_form(native):
    """11 rho alpha1 L^5 / (120 EI) (tests/test_modal_motion.py's closed form) from the C statics, exactly, and
    from the C modal model with its static correction at 1 and 3 modes."""
    p = _uniform_arm()
    alpha1, L = 2.5, 2 * p.L2
    closed = -11.0 * p.rho2 * alpha1 * L**5 / (120.0 * p.EI2)
    ld = rigid_rotation_load(p, theta2=math.pi / 2, theta3=0.0, joint=Clamped()).scaled(alpha1)
    y = native.static_load_outputs(config_struct(p, math.pi / 2, 0.0, Clamped(), 3, False), [ld])[:, 0]
    assert y[0] == pytest.approx(closed, rel=1e-12)
    assert y[6] == y[0]  # clamped: the elastic tip deflection is the tip deflection
    u = np.zeros(N_INPUTS)
    u[INPUT_NAMES.index("alpha1")] = alpha1
    for n in (1, 3):
        c = native.solve(config_struct(p, math.pi / 2, 0.0, Clamped(), n, False))
        assert _static_model_outputs(c, u)[0] == pytest.approx(closed, rel=1e-9)
        raw = (c["C"] @ (c["B"] @ u / c["omega"] ** 2))[0]
        assert abs(raw / closed - 1) > 1e-6  # the correction is doing work


@pytest.mark.parametrize("theta2", [math.pi / 2, 1.0, 2.3])
def test_clamp_reacts_the_rigid_inertia_times_alpha1(native, theta2):
    """joint1_reaction_torque = -J alpha1 statically (J: modal.loads.rigid_inertia, a closed form), from the C
    statics and from the C modal model's static outputs."""
    theta3 = 0.7
    J = rigid_inertia(P, theta2=theta2, theta3=theta3, joint=Clamped())
    cfg = config_struct(P, theta2, theta3, Clamped(), 5)
    loads, _ = native.input_loads(cfg)
    y = native.static_load_outputs(cfg, [loads[INPUT_NAMES.index("alpha1")]])[:, 0]
    assert y[OUTPUT_NAMES.index("joint1_reaction_torque")] == pytest.approx(-J, rel=1e-10)
    u = np.zeros(N_INPUTS)
    u[INPUT_NAMES.index("alpha1")] = 1.0
    ys = _static_model_outputs(native.solve(cfg), u)
    assert ys[OUTPUT_NAMES.index("joint1_reaction_torque")] == pytest.approx(-J, rel=1e-9)


@pytest.mark.parametrize("joint, theta2", [(PinnedSpring(K1=80.0), math.pi / 2), (PinnedSpring(K1=80.0), 1.1),
                                           (PinnedSpring(K1=80.0, root_twist=True), 1.1)])
def test_servo_lag_and_reference_identity(native, joint, theta2):
    """Under a constant reference acceleration the joint lags by J alpha / K1; the modal alpha1 forces obey
    -<mode, r> = -K1 phi_j'(0)/(sin(theta2) w_j^2) (the servo reference's identity)."""
    J = rigid_inertia(P, theta2=theta2, theta3=0.4, joint=joint)
    cfg = config_struct(P, theta2, 0.4, joint, 8, True)
    ld = rigid_rotation_load(P, theta2=theta2, theta3=0.4, joint=joint).scaled(2.0)
    y = native.static_load_outputs(cfg, [ld])[:, 0]
    assert y[OUTPUT_NAMES.index("theta1_elastic")] == pytest.approx(-2.0 * J / joint.K1, rel=1e-10)
    c = native.solve(cfg)
    a = INPUT_NAMES.index("alpha1")
    np.testing.assert_allclose(c["B"][:, a], -joint.K1 * c["B"][:, 0] / c["omega"] ** 2, rtol=1e-10, atol=1e-13)


@pytest.mark.parametrize("joint, theta2", [(PinnedSpring(K1=0.0), math.pi / 2),
                                           (PinnedSpring(K1=0.0, root_twist=True), 1.0)])
def test_free_joint_rigid_mode_carries_no_elastic_deflection(native, joint, theta2):
    """K1 = 0: the C rigid mode is r / sqrt(J): no elastic tip deflection, alpha1 participation -sqrt(J); no
    static correction (D = 0)."""
    c = native.solve(config_struct(P, theta2, 0.6, joint, 4, True))
    J = rigid_inertia(P, theta2=theta2, theta3=0.6, joint=joint)
    assert c["omega"][0] == 0.0
    assert abs(c["B"][0, 0]) == pytest.approx(1.0 / math.sqrt(J), rel=1e-10)
    assert abs(c["C"][OUTPUT_NAMES.index("tip_deflection_elastic"), 0]) < 1e-12
    assert c["B"][0, INPUT_NAMES.index("alpha1")] * np.sign(c["B"][0, 0]) == pytest.approx(-math.sqrt(J), rel=1e-10)
    np.testing.assert_array_equal(c["D"], 0.0)


def test_static_load_rejects_non_finite_components(native):
    cfg = config_struct(P, 1.0, 0.1, Clamped())
    v = load_vector(Load(tip_force=1.0))
    v[5] = math.nan
    with pytest.raises(NativeError, match=r"elbow_force = nan is not allowed: it must be a finite number"):
        native.static_load_outputs(cfg, [v])
    with pytest.raises(NativeError, match=r"K1 = 0.0 is not allowed for a static deflection"):
        native.static_load_outputs(config_struct(P, 1.0, 0.1, PinnedSpring(K1=0.0)), [Load(tau1=1.0)])
