"""The native FMU's C in-plane (vertical) solver, called in its own binary, held to modal.vertical (the reference),
to closed forms and to invariants."""

import dataclasses
import math

import numpy as np
import pytest

from modal import ArmParameters, Clamped, SpringHinge
from modal.modes import root_clusters
from modal.response import Gauges
from modal.vertical import (VERTICAL_INPUT_NAMES, VERTICAL_OUTPUT_NAMES, VerticalFrequencyEquation,
                            VerticalModalModel, solve_vertical_modes, vertical_static_deflection)
from fmu.native.testing import (N_VERTICAL_INPUTS, N_VERTICAL_OUTPUTS, VERTICAL_FIELDS, NativeError,
                                NativeVerticalSolver, vertical_config_struct)

P = ArmParameters.preset()
TOL = 1e-12


@pytest.fixture(scope="module")
def native():
    return NativeVerticalSolver()


def _joint(rng):
    return Clamped() if rng.random() < 0.3 else SpringHinge(K=float(np.exp(rng.uniform(math.log(5.0), math.log(2000.0)))))


def random_case(rng):
    """A random arm (every field x0.6..1.6 of the preset, EI2v/EI3v half the time their own), J3 in {0, 0.005},
    joints clamped or spring-held (K 5..2000), theta3 in [-pi, pi], 3..30 modes, random gauges."""
    vals = {k: v * float(rng.uniform(0.6, 1.6)) for k, v in P.as_dict(vertical=True).items() if v is not None}
    for name, base in (("EI2v", P.EI2), ("EI3v", P.EI3)):
        if rng.random() < 0.5:
            vals[name] = base * float(rng.uniform(0.6, 1.6))
    vals["J3"] = float(rng.choice([0.0, 0.005]))
    params = ArmParameters(**vals)
    gauges = Gauges(x2=float(rng.uniform(0, params.L2)), r2=0.0035, x3=float(rng.uniform(0, params.L3)), r3=0.0025)
    return (params, float(rng.uniform(-math.pi, math.pi)), _joint(rng), _joint(rng), int(rng.integers(3, 31)), gauges)


def crossing_params(k):
    """The preset with both EA scaled so that the first axial mode of the straight arm (theta3 = 0, where the axial
    and bending motions decouple exactly, and an axial frequency scales as sqrt(EA)) lands on bending root k: an
    exact double root at theta3 = 0, split about linearly in theta3 (a cluster below theta3 ~ 1e-7)."""
    m = solve_vertical_modes(P, theta3=0.0, shoulder=Clamped(), elbow=Clamped(), n_modes=12)
    tip = m.tip_displacement
    axial = np.abs(tip[:, 0]) > 1e-6 * np.abs(tip).max(axis=1)
    s = (m.omega[k] / m.omega[axial][0]) ** 2
    return dataclasses.replace(P, EA2=P.EA2 * s, EA3=P.EA3 * s)


# docs/model.md 10.7 / the in-plane spec's nearly coincident pair (f4, f5 2e-7 apart with this J2)
CONICAL = (dataclasses.replace(P, J2=0.0531035), math.radians(71.9085), SpringHinge(K=2421.86),
           SpringHinge(K=0.3191), 6, Gauges())

CASES = [random_case(np.random.default_rng(seed)) for seed in range(24)] + [
    (P, 0.0, Clamped(), Clamped(), 6, Gauges()),  # straight arm: axial and bending decouple
    (P, math.pi, SpringHinge(K=100.0), SpringHinge(K=100.0), 8, Gauges()),  # folded back
    (P, -math.pi, Clamped(), SpringHinge(K=40.0), 5, Gauges()),
    (P, 0.7, SpringHinge(K=0.0), SpringHinge(K=60.0), 5, Gauges()),  # free shoulder: a rigid mode at 0
    (P, -1.2, Clamped(), SpringHinge(K=0.0), 5, Gauges()),  # free elbow
    (P, 2.0, SpringHinge(K=0.0), SpringHinge(K=0.0), 6, Gauges()),  # both free: a double rigid mode at 0
    CONICAL,
    (crossing_params(1), 0.0, Clamped(), Clamped(), 5, Gauges()),  # exact double root
    (crossing_params(1), 1e-9, Clamped(), Clamped(), 5, Gauges()),  # a cluster (4e-10 apart)
    (crossing_params(2), 1e-5, Clamped(), Clamped(), 5, Gauges()),  # 5e-7 apart: no cluster, ill-determined pair
    (dataclasses.replace(P, J3=0.005), 1.3, SpringHinge(K=2000.0), SpringHinge(K=5.0), 30, Gauges()),
    (P, 0.4, SpringHinge(K=300.0), Clamped(), 60, Gauges()),  # the largest n_modes
]


def _struct(case):
    params, th3, sh, el, n, _ = case
    return vertical_config_struct(params, th3, sh, el, n)


def _python(case):
    params, th3, sh, el, n, gauges = case
    modes = solve_vertical_modes(params, theta3=th3, shoulder=sh, elbow=el, n_modes=n)
    return modes, VerticalModalModel(modes, gauges=gauges)


def _row_factors(params):
    """Metres per unit of each output (and of the joint-torque inputs' participations): tip displacements 1,
    joint angles and strains times their link's length, torques times L^2 / EI."""
    EI2, EI3 = params.in_plane_rigidities()
    return np.array([1.0, 1.0, params.L2, params.L3, params.L2, params.L3, params.L2**2 / EI2, params.L3**2 / EI3])


def _range_scale(A):
    """Per entry, the larger of its row's and its column's largest magnitude (an output's range over the loads, a
    load's response over the outputs)."""
    A = np.abs(A)
    return np.maximum(A.max(axis=1, keepdims=True), A.max(axis=0, keepdims=True))


def _points(params):
    return np.linspace(0.0, params.L2, 6), np.linspace(0.0, params.L3, 6)


def _python_quantities(modes, model, params):
    """Every per-mode quantity in metres, shape (n, q): B (its tau columns times the link lengths), C (times
    :func:`_row_factors`), and w2, u2, w3, u3 with derivatives 0..3 at six points (times L^d)."""
    x2, x3 = _points(params)
    parts = [model.B * np.array([params.L2, params.L3, 1.0, 1.0]), (model.C * _row_factors(params)[:, None]).T]
    for name, x, L in (("w2", x2, params.L2), ("u2", x2, params.L2), ("w3", x3, params.L3), ("u3", x3, params.L3)):
        for d in range(4):
            parts.append(getattr(modes, name)(x, derivative=d) * L**d)
    return np.concatenate(parts, axis=1)


def _native_quantities(native, cfg, c, params):
    x2, x3 = _points(params)
    parts = [c["B"] * np.array([params.L2, params.L3, 1.0, 1.0]), (c["C"] * _row_factors(params)[:, None]).T]
    for name, x, L in (("w2", x2, params.L2), ("u2", x2, params.L2), ("w3", x3, params.L3), ("u3", x3, params.L3)):
        for d in range(4):
            parts.append(native.fields(cfg, name, x, d) * L**d)
    return np.concatenate(parts, axis=1)


def _groups(omega):
    """Consecutive roots closer than 1e-4 relative (modal.modes.root_clusters): a pair that close has its
    individual null vectors fixed only to about eps / gap (2e-7 apart: ~1e-9), while the pair's span is well
    determined."""
    return root_clusters(omega, 1e-4)


def _defects(modes):
    """The reference's own accuracy, per mode: its orthonormality defect max_k |<j,k> - delta_jk| and its stiffness
    defect max_k |[j,k] - w_j^2 delta_jk| / (w_j w_k) (frequencies below 1 rad/s counted as 1)."""
    n = modes.n_modes
    w = np.maximum(modes.omega, 1.0)
    dM = np.abs(modes.mass_matrix - np.eye(n)).max(axis=1)
    dK = (np.abs(modes.stiffness_matrix - np.diag(modes.omega**2)) / np.outer(w, w)).max(axis=1)
    return dM, dK


def _span(F):
    """Orthogonal projector onto the row space of F (the span of a group's modes, seen through the quantities)."""
    _, _, vt = np.linalg.svd(F, full_matrices=False)
    return vt.T @ vt


@pytest.mark.parametrize("case", range(len(CASES)))
def test_modal_model_and_shapes_equal_python(native, case):
    """omega to 1e-12 relative; each mode's B row, C column and shapes (w2, u2, w3, u3, derivatives 0..3 at points)
    to 1e-12 of that mode's range (the largest of those quantities in metres), plus twice the reference's own
    orthonormality defect for that mode where modal.vertical's modes are orthonormal only to worse than that (a free
    hinge's rigid mode: 1.4e-12; the C side's is 3e-14). Near-degenerate groups (roots closer than 1e-4: clusters,
    the rigid pair at 0, the 2e-7 pair), whose individual modes are fixed only to about eps / gap: their span (the
    orthogonal projector onto it) to 1e-12, and for clusters (Rayleigh-Ritz, M-orthonormal) also F^T F and the
    static compliance F^T W^-2 F, to 1e-12 of the group's range. D (outputs in metres, inputs per newton: the
    torques times their link's length) to 1e-12 of G's output and input ranges plus what the modes' own
    tolerance gives through the modal sum C W^-2 B (see below)."""
    params, th3, sh, el, n, gauges = CASES[case]
    modes, ref = _python(CASES[case])
    cfg = _struct(CASES[case])
    c = native.solve(cfg, gauges)
    assert c["B"].shape == ref.B.shape == (n, len(VERTICAL_INPUT_NAMES))
    assert c["C"].shape == ref.C.shape == (len(VERTICAL_OUTPUT_NAMES), n)
    rigid = modes.omega == 0.0
    np.testing.assert_array_equal(c["omega"][rigid], 0.0)
    assert np.all(np.abs(c["omega"] - modes.omega) <= TOL * modes.omega)
    Fr = _python_quantities(modes, ref, params)
    Fc = _native_quantities(native, cfg, c, params)
    size = np.abs(Fr).max(axis=1)
    tol = TOL + 2.0 * _defects(modes)[0]
    clusters = [set(g.tolist()) for g in root_clusters(modes.omega) if g.size > 1]
    for g in _groups(modes.omega):
        if g.size == 1:
            assert np.all(np.abs(Fc[g] - Fr[g]) <= tol[g, None] * size[g, None])
            continue
        s = size[g].max()
        assert np.all(np.abs(_span(Fc[g] / s) - _span(Fr[g] / s)) <= TOL)
        if set(g.tolist()) in clusters:
            assert np.all(np.abs(Fc[g].T @ Fc[g] - Fr[g].T @ Fr[g]) <= TOL * s**2)
            if not rigid[g].any():
                w2 = modes.omega[g].min() ** 2  # in units of the group's 1/omega^2
                got = Fc[g].T @ (Fc[g] / c["omega"][g, None] ** 2) * w2
                want = Fr[g].T @ (Fr[g] / modes.omega[g, None] ** 2) * w2
                assert np.all(np.abs(got - want) <= TOL * s**2)
    if ref.G is None:  # (D, a sum over the modes, to 1e-12 plus twice the reference's worst orthonormality defect)
        assert rigid.any()
        np.testing.assert_array_equal(c["D"], 0.0)
    else:
        # D = G - sum_j C_:j B_j: / w_j^2: its error is G's (to TOL of G's output and input ranges) plus what the
        # modes' own errors give through the sum, each mode's B row and C column being held above to TOL of that
        # mode's range size_j: sum_j size_j (|C_ij| f_i + |B_jk| L_k) / w_j^2. (An entry that is zero by symmetry,
        # e.g. the shoulder torque of an axial tip force on the folded arm, is then round-off of that size, 1e-17
        # apart between two correct codes; the ranges of the result alone put its bound at 1e-27.)
        rows, cols = _row_factors(params), np.array([params.L2, params.L3, 1.0, 1.0])
        f = rows[:, None] * cols
        size_w2 = size / modes.omega**2
        through_modes = (np.abs(ref.C) * rows[:, None]) @ np.outer(size_w2, np.ones(cols.size)) \
            + np.outer(np.ones(rows.size), size_w2) @ (np.abs(ref.B) * cols)
        scale = _range_scale(ref.G * f) + through_modes
        assert np.all(np.abs(c["D"] - ref.D) * f <= (TOL + 2.0 * _defects(modes)[0].max()) * scale + 1e-300)


def test_the_edge_cases_are_what_they_claim():
    """The hand-made cases: a double rigid mode, an exact double root and a cluster, the conical pair."""
    w = [_python(CASES[24 + i])[0].omega for i in range(12)]
    assert np.count_nonzero(w[3] == 0.0) == 1 and np.count_nonzero(w[4] == 0.0) == 1
    assert np.count_nonzero(w[5] == 0.0) == 2
    gap = lambda om: np.min(np.diff(om) / om[1:])
    assert 1e-7 < gap(w[6]) < 1e-6  # the conical pair: no cluster, 2e-7 apart
    assert gap(w[7]) < 1e-14 and any(g.size == 2 for g in root_clusters(w[7]))
    assert gap(w[8]) < 1e-7 and any(g.size == 2 for g in root_clusters(w[8]))
    assert 1e-7 < gap(w[9]) < 1e-5


@pytest.mark.parametrize("case", range(len(CASES)))
def test_modes_are_orthonormal_and_their_stiffness_is_omega_squared(native, case):
    """Invariants of the C side's own products (docs/model.md 10.4): <i,j> = delta_ij and [i,j] = w_i^2 delta_ij
    (relative to w_i w_j) to 1e-11 (measured: at most 3e-12, at 60 modes), or no worse than 3 times
    modal.vertical's own defect of modes i and j where that is larger: near-degenerate modes (separate null vectors
    of roots 2e-7 apart are orthogonal only to ~eps / gap, 1e-9; a cluster's Ritz vectors at its mean frequency,
    also against the other modes, to ~1e-10)."""
    cfg = _struct(CASES[case])
    modes = _python(CASES[case])[0]
    w = native.solve(cfg)["omega"]
    M, K = native.products(cfg)
    n = cfg.n_modes
    wm = np.maximum(w, 1.0)
    dM, dK = _defects(modes)
    bound = lambda d: 1e-11 + 3.0 * np.maximum(d[:, None], d[None, :])
    assert np.all(np.abs(M - np.eye(n)) <= bound(dM))
    assert np.all(np.abs(K - np.diag(w**2)) / np.outer(wm, wm) <= bound(dK))


@pytest.mark.parametrize("case", [0, 3, 5, 8, 13, 21, 25, 28, 34])
def test_cross_products_between_configurations_equal_python(native, case):
    """<new_i, old_j> and [new_i, old_j] with the new configuration's weights (the FMU's state transfer), to 1e-12
    (the stiffness relative to w_i w_j) plus the reference's own defects of those two modes (:func:`_defects`: its
    stiffness products are K-orthogonal only to 1e-12..2e-11 of w_i w_j, the C side's to 2e-12)."""
    params, th3, sh, el, n, _ = CASES[case]
    new_th3 = th3 - 0.03 if th3 > 0 else th3 + 0.03
    old = solve_vertical_modes(params, theta3=th3, shoulder=sh, elbow=el, n_modes=n)
    new = solve_vertical_modes(params, theta3=new_th3, shoulder=sh, elbow=el, n_modes=n)
    for m in (old, new):
        assert all(g.size == 1 for g in _groups(m.omega)), "cross products are compared mode by mode"
    M, K = native.cross_products(_struct(CASES[case]), vertical_config_struct(params, new_th3, sh, el, n))
    (mn, kn), (mo, ko) = _defects(new), _defects(old)
    assert np.all(np.abs(M - new.inner_product(old)) <= TOL + mn[:, None] + mo[None, :])
    scale = np.outer(np.maximum(new.omega, 1.0), np.maximum(old.omega, 1.0))
    assert np.all(np.abs(K - new.stiffness_product(old)) <= (TOL + kn[:, None] + ko[None, :]) * scale)


@pytest.mark.parametrize("case", range(0, len(CASES), 4))
def test_wittrick_williams_count_equals_python(native, case):
    params, th3, sh, el, n, _ = CASES[case]
    eq = VerticalFrequencyEquation(params, th3, sh, el)
    w = eq.frequency_scale() * np.exp(np.random.default_rng(case).uniform(-5.0, 6.0, 300))
    np.testing.assert_array_equal(native.count(_struct(CASES[case]), w), eq.count(w))


STATIC_CASES = [c for c in CASES if not (isinstance(c[2], SpringHinge) and c[2].K == 0.0)
                and not (isinstance(c[3], SpringHinge) and c[3].K == 0.0)]


@pytest.mark.parametrize("case", range(len(STATIC_CASES)))
def test_static_outputs_equal_python(native, case):
    """The exact static solve under point loads (the unit inputs, then random mixes), all eight outputs in metres, to
    1e-12 of the larger of the output's range over the loads and the load's response over the outputs."""
    params, th3, sh, el, n, gauges = STATIC_CASES[case]
    rng = np.random.default_rng(300 + case)
    U = np.concatenate([np.eye(N_VERTICAL_INPUTS), rng.uniform(-2.0, 2.0, (3, N_VERTICAL_INPUTS))])
    ref = np.stack([vertical_static_deflection(params, theta3=th3, shoulder=sh, elbow=el, tau2=u[0], tau3=u[1],
                                               tip_force_axial=u[2], tip_force_normal=u[3]).outputs(gauges)[:, 0]
                    for u in U], axis=1)
    got = native.static_outputs(_struct(STATIC_CASES[case]), U, gauges)
    f = _row_factors(params)[:, None]
    assert np.all(np.abs(got - ref) * f <= TOL * _range_scale(ref * f) + 1e-300)


@pytest.mark.parametrize("theta3", [0.0, 0.9, -2.4, math.pi])
def test_static_joint_torques_turn_the_arm_rigidly(native, theta3):
    """docs/model.md 10.4: tau2 turns the whole arm by tau2 / K2 (tip (L2 sin, L2 cos + L3) per radian in link 3's
    axes), tau3 turns link 3 by tau3 / K3 and leaves link 2 unloaded; no strain either way."""
    K2, K3, tau2, tau3 = 150.0, 40.0, 1.3, -0.7
    cfg = vertical_config_struct(P, theta3, SpringHinge(K=K2), SpringHinge(K=K3), 4)
    y = native.static_outputs(cfg, [[tau2, 0.0, 0.0, 0.0], [0.0, tau3, 0.0, 0.0]])
    a2, a3 = tau2 / K2, tau3 / K3
    L = P.L2 + P.L3
    np.testing.assert_allclose(y[:, 0], [a2 * P.L2 * math.sin(theta3), a2 * (P.L2 * math.cos(theta3) + P.L3), a2, 0.0,
                                         0.0, 0.0, 0.0, 0.0], rtol=0, atol=1e-13 * abs(a2) * L)
    np.testing.assert_allclose(y[:, 1], [0.0, a3 * P.L3, 0.0, a3, 0.0, 0.0, 0.0, 0.0], rtol=0,
                               atol=1e-13 * abs(a3) * L)


@pytest.mark.parametrize("elbow", [Clamped(), SpringHinge(K=80.0)])
@pytest.mark.parametrize("theta3", [0.0, 1.1, -2.7])
def test_static_tip_force_moments_are_the_lever_arms(native, elbow, theta3):
    """Shoulder clamped, tip force F = Fa e3 + Fn n3: EI2 w2''(0) = (r_tip x F) . e_z = L2 (Fa sin + Fn cos) + L3 Fn
    and EI3 w3''(0) = L3 Fn (statics of the whole arm and of link 3)."""
    Fa, Fn = 2.5, -1.5
    y = native.static_outputs(vertical_config_struct(P, theta3, Clamped(), elbow, 4), [[0.0, 0.0, Fa, Fn]])[:, 0]
    shoulder = P.L2 * (Fa * math.sin(theta3) + Fn * math.cos(theta3)) + P.L3 * Fn
    scale = (P.L2 + P.L3) * math.hypot(Fa, Fn)
    assert abs(y[VERTICAL_OUTPUT_NAMES.index("shoulder_torque")] - shoulder) <= 1e-12 * scale
    assert abs(y[VERTICAL_OUTPUT_NAMES.index("elbow_torque")] - P.L3 * Fn) <= 1e-12 * scale


def test_reference_frequencies(native):
    """docs/model.md 10.6's table (to its printed 0.5e-5 Hz), clamped/clamped and spring/spring K = 100 with
    J2 = 0.0531035, at theta3 = 0 and 90 degrees."""
    q = dataclasses.replace(P, J2=0.0531035)
    table = {(0.0, False): [1.68394, 5.00051, 34.15589, 60.61341], (90.0, False): [1.99866, 3.86732, 34.05611, 60.16915],
             (0.0, True): [1.20211, 3.78071, 10.99132, 34.55896], (90.0, True): [1.41007, 2.97966, 10.89225, 34.45466]}
    for (deg, spring), hz in table.items():
        j = SpringHinge(K=100.0) if spring else Clamped()
        w = native.solve(vertical_config_struct(q, math.radians(deg), j, j, 4))["omega"]
        np.testing.assert_allclose(w / (2 * math.pi), hz, rtol=0, atol=0.5e-5)


def test_modal_statics_with_the_correction_are_exact(native):
    """C W^-2 B u + D u, the modal model's static outputs, equal the exact static solve for any number of modes."""
    case = (P, 0.8, SpringHinge(K=120.0), SpringHinge(K=35.0), 3, Gauges())
    u = np.array([0.4, -0.9, 1.7, 2.2])
    exact = native.static_outputs(_struct(case), [u])[:, 0]
    for n in (1, 3, 9):
        c = native.solve(vertical_config_struct(P, 0.8, case[2], case[3], n))
        y = c["C"] @ (c["B"] @ u / c["omega"] ** 2) + c["D"] @ u
        f = _row_factors(P)
        assert np.all(np.abs(y - exact) * f <= 1e-11 * np.abs(exact * f).max())


# --- bad input: an error code and a message, never NaN ----------------------------------------------------------

def _bad(**changes):
    cfg = vertical_config_struct(P, 0.3, SpringHinge(K=10.0), SpringHinge(K=20.0), 4)
    for k, v in changes.items():
        if k.startswith("param"):
            cfg.params[int(k[5:])] = v
        else:
            setattr(cfg, k, v)
    return cfg


@pytest.mark.parametrize("changes, words", [
    ({"theta3": 3.5}, ["theta3 = 3.5 rad is out of range", "[-3.14159, 3.14159]"]),
    ({"theta3": math.nan}, ["theta3 = nan rad is out of range"]),
    ({"K2": -1.0}, ["K2 = -1.0 is not allowed: it must be finite and >= 0"]),
    ({"K3": 1e13}, ["K3 = 10000000000000.0 N m/rad is out of range", "1e+12"]),
    ({"spring2": 2}, ["spring2 = 2 is not allowed"]),
    ({"n_modes": 0}, ["n_modes = 0 is out of range", "[1, 60]"]),
    ({"n_modes": 61}, ["n_modes = 61 is out of range"]),
    ({"K2": 0.0, "K3": 0.0, "n_modes": 1}, ["both hinges are free", "at least 2"]),
    ({"param17": -4.0}, ["EA2 = -4.0 is not allowed: it must be finite and > 0"]),
    ({"param15": 0.0}, ["EI2v = 0.0 is not allowed"]),
    ({"param22": math.inf}, ["J3 = inf is not allowed"]),
    ({"param0": math.nan}, ["L2 = nan is not allowed"]),
])
def test_bad_configuration_is_rejected_with_a_message(native, changes, words):
    cfg = _bad(**changes)
    for call in (lambda: native.solve(cfg), lambda: native.products(cfg), lambda: native.fields(cfg, "w2", [0.1])):
        with pytest.raises(NativeError) as exc:
            call()
        for w in words:
            assert w in str(exc.value)


def test_bad_calls_are_rejected_with_a_message(native):
    cfg = _bad()
    with pytest.raises(NativeError, match=r"x2 = 0.6 m is out of range: points must be finite and lie in \[0, 0.52\] m"):
        native.fields(cfg, "u2", [0.1, 0.6])
    with pytest.raises(NativeError, match=r"derivative = 5 is out of range"):
        native.fields(cfg, "w3", [0.1], 5)
    with pytest.raises(NativeError, match=r"x3 = 0.9 m is out of range"):
        native.solve(cfg, Gauges(x3=0.9))
    with pytest.raises(NativeError, match=r"tip_force_normal = nan is not allowed: it must be a finite number"):
        native.static_outputs(cfg, [[0.0, 0.0, 1.0, math.nan]])
    with pytest.raises(NativeError, match=r"K = 0.0 is not allowed for a static deflection"):
        native.static_outputs(_bad(K3=0.0), [[1.0, 0.0, 0.0, 0.0]])
    assert VERTICAL_FIELDS == ("w2", "u2", "w3", "u3")
    assert (N_VERTICAL_INPUTS, N_VERTICAL_OUTPUTS) == (len(VERTICAL_INPUT_NAMES), len(VERTICAL_OUTPUT_NAMES))


# --- general in-plane loads (modal.vertical_loads): unit loads, exact statics, virtual work -----------------------

from modal.vertical_loads import (UNIT_LOAD_NAMES, VerticalLoad, inplane_rigid_inertia, inplane_unit_loads,  # noqa: E402
                                  vertical_forced_fields, vertical_generalized_force)
from fmu.native.testing import VERTICAL_LOAD_FIELDS, vertical_load_vector  # noqa: E402

_PAIR_FIELDS = ("p2", "p3", "a2", "a3", "elbow_force", "tip_force")
_SCALAR_FIELDS = ("elbow_moment", "rotor3_moment", "hub2_moment", "tip_moment", "tau2", "tau3")


def _single_loads(rng):
    """Each component of a VerticalLoad alone (every path of the particular solutions and the right-hand side on
    its own), then three random mixes."""
    out = []
    for nm in _PAIR_FIELDS:
        out += [VerticalLoad(**{nm: (1.3, 0.0)}), VerticalLoad(**{nm: (0.0, -2.1)})]
    out += [VerticalLoad(**{nm: 0.7}) for nm in _SCALAR_FIELDS]
    u = lambda: float(rng.uniform(-1.0, 1.0))
    for _ in range(3):
        out.append(VerticalLoad(**{nm: (u(), u()) for nm in _PAIR_FIELDS}, **{nm: u() for nm in _SCALAR_FIELDS}))
    return out


def _newtons(ld, params):
    """A load's size in newtons: distributed values times the link length, slopes times its square, couples and
    torques over a link length."""
    L2, L3 = params.L2, params.L3
    sizes = [abs(ld.p2[0]) * L2, abs(ld.p2[1]) * L2**2, abs(ld.a2[0]) * L2, abs(ld.a2[1]) * L2**2,
             abs(ld.p3[0]) * L3, abs(ld.p3[1]) * L3**2, abs(ld.a3[0]) * L3, abs(ld.a3[1]) * L3**2,
             *map(abs, ld.elbow_force), *map(abs, ld.tip_force)]
    sizes += [abs(getattr(ld, nm)) / min(L2, L3) for nm in _SCALAR_FIELDS]
    return max(sizes)


def _load_quantities(fields, params, gauges, x2, x3):
    """Outputs (in metres, :func:`_row_factors`) and w2, u2, w3, u3 with derivatives 0..3 at points (times L^d) of
    each field, shape (n, q)."""
    parts = [(fields.outputs(gauges) * _row_factors(params)[:, None]).T]
    for name, x, L in (("w2", x2, params.L2), ("u2", x2, params.L2), ("w3", x3, params.L3), ("u3", x3, params.L3)):
        for d in range(4):
            parts.append(getattr(fields, name)(x, derivative=d) * L**d)
    return np.concatenate(parts, axis=1)


def _native_load_quantities(native, cfg, loads, params, gauges, x2, x3, omega):
    parts = [(native.load_outputs(cfg, loads, omega=omega, gauges=gauges) * _row_factors(params)[:, None]).T]
    for name, x, L in (("w2", x2, params.L2), ("u2", x2, params.L2), ("w3", x3, params.L3), ("u3", x3, params.L3)):
        for d in range(4):
            parts.append(native.load_fields(cfg, loads, name, x, d, omega=omega) * L**d)
    return np.concatenate(parts, axis=1)


@pytest.mark.parametrize("case", range(len(CASES)))
def test_unit_loads_equal_python(native, case):
    """inplane_unit_loads: the same formulas, so equal to an ulp."""
    params, th3, sh, el, n, _ = CASES[case]
    ref = inplane_unit_loads(params, theta3=th3, shoulder=sh, elbow=el)
    got = native.unit_loads(_struct(CASES[case]))
    want = np.array([vertical_load_vector(ref[k]) for k in UNIT_LOAD_NAMES])
    assert got.shape == (len(UNIT_LOAD_NAMES), len(VERTICAL_LOAD_FIELDS))
    np.testing.assert_allclose(got, want, rtol=2.3e-16, atol=1e-300)


@pytest.mark.parametrize("case", range(len(STATIC_CASES)))
def test_static_solutions_under_general_loads_equal_python(native, case):
    """Exact statics under each kind of load (each component alone, random mixes, the nine unit loads): the eight
    outputs and the fields w2, u2, w3, u3 with derivatives 0..3 at points, in metres, each load scaled to 1 N
    (:func:`_newtons`), to 1e-12 of the larger of the quantity's range over the loads and the load's range over the
    quantities."""
    params, th3, sh, el, n, gauges = STATIC_CASES[case]
    unit = inplane_unit_loads(params, theta3=th3, shoulder=sh, elbow=el)
    loads = _single_loads(np.random.default_rng(400 + case)) + [unit[k] for k in UNIT_LOAD_NAMES]
    loads = [ld.scaled(1.0 / _newtons(ld, params)) for ld in loads if _newtons(ld, params) > 0.0]
    eq = VerticalFrequencyEquation(params, th3, sh, el)
    x2, x3 = _points(params)
    ref = _load_quantities(vertical_forced_fields(eq, 0.0, loads), params, gauges, x2, x3)
    got = _native_load_quantities(native, _struct(STATIC_CASES[case]), loads, params, gauges, x2, x3, 0.0)
    assert got.shape == ref.shape
    assert np.all(np.abs(got - ref) <= TOL * _range_scale(ref) + 1e-300)


@pytest.mark.parametrize("case", [0, 6, 12, 24, 25, 27, 29])
def test_harmonic_solutions_under_general_loads_equal_python(native, case):
    """Undamped amplitudes at a forcing frequency halfway (geometrically) between the first two elastic natural
    frequencies, free hinges included: as the statics, to 1e-12 of the range times the amplification
    max(w1, w2)^2 / min |w_k^2 - omega^2| (the forced problem's conditioning near a resonance). Without distributed
    axial loads: their dynamic particular solution -(a + b x)/(rho w^2) exceeds the rod's actual response by
    1/(k L)^2 ~ 1e8 at these frequencies, so both implementations lose ~8 digits to the cancellation (they differ
    there by up to 3e-10 of the response)."""
    params, th3, sh, el, n, gauges = CASES[case]
    modes = solve_vertical_modes(params, theta3=th3, shoulder=sh, elbow=el, n_modes=4)
    w = modes.omega[modes.omega > 0.0]
    omega = math.sqrt(w[0] * w[1])
    amp = w[1] ** 2 / np.min(np.abs(modes.omega**2 - omega**2))
    loads = [ld for ld in _single_loads(np.random.default_rng(500 + case)) if ld.a2 == ld.a3 == (0.0, 0.0)]
    loads = [ld.scaled(1.0 / _newtons(ld, params)) for ld in loads]
    eq = VerticalFrequencyEquation(params, th3, sh, el)
    x2, x3 = _points(params)
    ref = _load_quantities(vertical_forced_fields(eq, omega, loads), params, gauges, x2, x3)
    got = _native_load_quantities(native, _struct(CASES[case]), loads, params, gauges, x2, x3, omega)
    assert np.all(np.abs(got - ref) <= TOL * amp * _range_scale(ref) + 1e-300)


@pytest.mark.parametrize("case", range(0, len(CASES), 3))
def test_generalized_force_equals_python(native, case):
    """Virtual work of every kind of load on the modes, to 1e-12 (plus twice the reference's orthonormality defect
    of the mode) of the load's size in newtons (:func:`_newtons`) times the mode's range in metres (as in
    :func:`test_modal_model_and_shapes_equal_python`); a group of near-degenerate modes through the norm of its
    works (basis-independent)."""
    params, th3, sh, el, n, gauges = CASES[case]
    modes, model = _python(CASES[case])
    size = np.abs(_python_quantities(modes, model, params)).max(axis=1)
    tol = TOL + 2.0 * _defects(modes)[0]
    cfg = _struct(CASES[case])
    unit = inplane_unit_loads(params, theta3=th3, shoulder=sh, elbow=el)
    near = np.zeros(n, dtype=bool)
    for g in _groups(modes.omega):
        near[g] = g.size > 1
    for ld in _single_loads(np.random.default_rng(600 + case)) + [unit[k] for k in UNIT_LOAD_NAMES]:
        ref = vertical_generalized_force(modes, ld)
        got = native.generalized_force(cfg, ld)
        scale = size * _newtons(ld, params)
        assert np.all((np.abs(got - ref) <= tol * scale)[~near]), ld
        for g in _groups(modes.omega):
            if g.size > 1:
                assert abs(np.linalg.norm(got[g]) - np.linalg.norm(ref[g])) <= tol[g].max() * scale[g].max()


@pytest.mark.parametrize("elbow", [Clamped(), SpringHinge(K=80.0)])
@pytest.mark.parametrize("theta3", [0.0, 0.8, -2.5])
def test_static_distributed_loads_give_the_moments_of_statics(native, elbow, theta3):
    """Shoulder clamped, linear distributed loads on both links: EI2 w2''(0) is their moment about the shoulder,
    int x2 p2 + int p3 (L2 cos(theta3) + x3) + int a3 L2 sin(theta3), and EI3 w3''(0) = int x3 p3 (statics of the
    whole arm and of link 3; a2 has no arm about the shoulder)."""
    L2, L3 = P.L2, P.L3
    ld = VerticalLoad(p2=(0.8, -1.1), p3=(-0.6, 2.0), a2=(1.5, 0.7), a3=(0.9, -1.3))
    y = native.load_outputs(vertical_config_struct(P, theta3, Clamped(), elbow, 4), [ld])[:, 0]
    m1 = lambda c, L: c[0] * L**2 / 2 + c[1] * L**3 / 3   # int_0^L x (c0 + c1 x)
    m0 = lambda c, L: c[0] * L + c[1] * L**2 / 2          # int_0^L (c0 + c1 x)
    shoulder = m1(ld.p2, L2) + L2 * math.cos(theta3) * m0(ld.p3, L3) + m1(ld.p3, L3) + L2 * math.sin(theta3) * m0(ld.a3, L3)
    scale = 3.0 * (L2 + L3) ** 2
    assert abs(y[VERTICAL_OUTPUT_NAMES.index("shoulder_torque")] - shoulder) <= 1e-12 * scale
    assert abs(y[VERTICAL_OUTPUT_NAMES.index("elbow_torque")] - m1(ld.p3, L3)) <= 1e-12 * scale


def test_straight_arm_under_a_uniform_axial_load_is_the_closed_form(native):
    """1 N/m along a clamped straight arm: u_tip = int_0^L2 (L - x)/EA2 + int_0^L3 (L3 - x)/EA3, no bending."""
    ld = VerticalLoad(a2=(1.0, 0.0), a3=(1.0, 0.0))
    y = native.load_outputs(vertical_config_struct(P, 0.0, Clamped(), Clamped(), 3), [ld])[:, 0]
    L = P.L2 + P.L3
    ref = (L * P.L2 - P.L2**2 / 2) / P.EA2 + P.L3**2 / 2 / P.EA3
    assert y[0] == pytest.approx(ref, rel=1e-12)
    assert np.all(np.abs(y[[1, 6, 7]]) <= 1e-12 * np.array([ref, L * L, L * L]))


@pytest.mark.parametrize("theta3", [0.0, 1.0, -2.2])
def test_rotation_loads_are_reacted_by_the_springs(native, theta3):
    """Statics under the rigid-rotation loads (d'Alembert, per rad/s^2): K2 w2'(0) = -I_shoulder (rotation2) and
    K3 gamma = -I_elbow (rotation3), I from inplane_rigid_inertia's closed forms."""
    K2, K3 = 150.0, 40.0
    sh, el = SpringHinge(K=K2), SpringHinge(K=K3)
    cfg = vertical_config_struct(P, theta3, sh, el, 4)
    u = native.unit_loads(cfg)
    y = native.load_outputs(cfg, u[:2])
    Is, Ie = inplane_rigid_inertia(P, theta3=theta3, shoulder=sh, elbow=el)
    assert K2 * y[VERTICAL_OUTPUT_NAMES.index("theta2_elastic"), 0] == pytest.approx(-Is, rel=1e-12)
    assert K3 * y[VERTICAL_OUTPUT_NAMES.index("theta3_elastic"), 1] == pytest.approx(-Ie, rel=1e-12)


def test_bad_loads_are_rejected_with_a_message(native):
    cfg = _bad()
    v = vertical_load_vector(VerticalLoad(tip_force=(0.0, 1.0)))
    v[VERTICAL_LOAD_FIELDS.index("a3[1]")] = math.inf
    with pytest.raises(NativeError, match=r"a3\[1\] = inf is not allowed: it must be a finite number"):
        native.load_outputs(cfg, [v])
    with pytest.raises(NativeError, match=r"omega = -1.0 rad/s is not allowed: it must be >= 0"):
        native.load_outputs(cfg, [VerticalLoad(tau2=1.0)], omega=-1.0)
    with pytest.raises(NativeError, match=r"omega = 0.0 with K = 0.0 is not allowed: the shoulder and the elbow"):
        native.load_outputs(_bad(K2=0.0, K3=0.0), [VerticalLoad(tau2=1.0)])
    w = native.solve(cfg)["omega"]
    with pytest.raises(NativeError, match=r"is \(numerically\) a natural frequency"):
        native.load_fields(cfg, [VerticalLoad(tau2=1.0)], "w2", [0.1], omega=float(w[1]))
    with pytest.raises(NativeError, match=r"load\[0\] = nan is not allowed"):
        native.generalized_force(cfg, np.full(len(VERTICAL_LOAD_FIELDS), math.nan))
