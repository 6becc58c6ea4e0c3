"""Exact statics of the gravity-preloaded in-plane subsystem (modal.vertical_loads.vertical_forced_fields on a
PreloadedVerticalFrequencyEquation): the field equation EI w'''' - (N w')' = p and every boundary row, the modal
expansion over 60 preloaded modes converging to it, reciprocity and energy with the preload's int N w'^2,
g -> 0 joining the unpreloaded statics, a standing / hanging / tilted column against an independent scipy
solve_bvp of the beam-column, the harmonic solution against the modal sum, and gravity off unchanged."""

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_bvp

from modal import ArmParameters, Clamped, SpringHinge, solve_vertical_modes
from modal.arm3d import VERTICAL_INPUTS, VerticalLoadModel, _input_loads, vertical_inputs
from modal.vertical import PreloadedVerticalFrequencyEquation, VerticalFrequencyEquation
from modal.vertical_loads import (PreloadedVerticalLoadedFieldSet, VerticalLoad, VerticalLoadedFieldSet,
                                  gravity_load, inplane_unit_loads, vertical_forced_fields,
                                  vertical_generalized_force)

P = dataclasses.replace(ArmParameters.preset(), J3=0.004)
C, S = Clamped(), SpringHinge
G0 = 9.81
CONFIGS = [(0.0, math.pi / 2, S(K=100.0), S(K=100.0)), (math.pi / 2, 0.3, C, C), (2.5, -0.7, S(K=100.0), C),
           (math.pi, 0.0, C, S(K=40.0))]
CID = ["stand-s/s", "level-c/c", "tilt-s/c", "hang-c/s"]
MIXED = VerticalLoad(p2=(0.3, -2.0), p3=(1.0, 4.0), a2=(-5.0, 8.0), a3=(7.0, 3.0), elbow_force=(3.0, -2.0),
                     elbow_moment=0.7, rotor3_moment=-0.4, hub2_moment=0.3, tip_force=(5.0, 1.0), tip_moment=0.2,
                     tau2=1.0, tau3=-0.5)


def _eq(theta2, theta3, sh, el, g=G0):
    return PreloadedVerticalFrequencyEquation(P, theta3, sh, el, gravity=g, theta2=theta2)


def _all_loads(theta3, sh, el):
    return list(inplane_unit_loads(P, theta3=theta3, shoulder=sh, elbow=el).values()) + [MIXED]


@pytest.mark.parametrize("config", CONFIGS, ids=CID)
def test_static_fields_solve_the_beam_column_equation_and_the_preloaded_shear_rows(config):
    """EI w'''' - N w'' - N' w' = p on both links (w'''' from the fields themselves), EA u'' = -a, and the
    elbow's and tip's transverse balances with the shear EI w''' - N w' (docs/model.md 10.9)."""
    th2, th3, sh, el = config
    eq = _eq(*config)
    loads = _all_loads(th3, sh, el)
    f = vertical_forced_fields(eq, 0.0, loads)
    assert isinstance(f, PreloadedVerticalLoadedFieldSet)
    EI2, EI3 = P.in_plane_rigidities()
    c, s = math.cos(th3), math.sin(th3)
    for k, ld in enumerate(loads):
        for link, EI, EA, L, mem, pq, aq in ((2, EI2, P.EA2, P.L2, eq.member2, ld.p2, ld.a2),
                                             (3, EI3, P.EA3, P.L3, eq.member3, ld.p3, ld.a3)):
            x = np.linspace(0.0, L, 11)
            w = lambda d: getattr(f, f"w{link}")(x, derivative=d)[k]
            terms = [EI * w(4), -mem.N(x) * w(2), -mem.N1 * w(1), -(pq[0] + pq[1] * x)]
            scale = max(np.abs(np.stack(terms)).max(), 1e-300)
            assert np.abs(sum(terms)).max() < 1e-9 * scale, (k, link)
            u2 = getattr(f, f"u{link}")(x, derivative=2)[k]
            ta = [EA * u2, aq[0] + aq[1] * x]
            assert np.abs(sum(ta)).max() < 1e-9 * max(np.abs(np.stack(ta)).max(), 1e-300), (k, link)
        # elbow n2 balance: -(EI2 w2''' - N2(L2) w2') + c (EI3 w3''' - N3(0) w3') - s EA3 u3'(0) = F_n2;
        # tip: EI3 w3'''(L3) - N3(L3) w3'(L3) = -F_normal
        V2 = EI2 * f.w2([P.L2], derivative=3)[k, 0] - eq.N2[1] * f.w2([P.L2], derivative=1)[k, 0]
        V3 = EI3 * f.w3([0.0], derivative=3)[k, 0] - eq.N3[0] * f.w3([0.0], derivative=1)[k, 0]
        ax = P.EA3 * f.u3([0.0], derivative=1)[k, 0]
        row = [-V2, c * V3, -s * ax, -ld.elbow_force[1]]
        assert abs(sum(row)) < 1e-9 * max(max(abs(t) for t in row), 1e-6), k   # loads of O(1) N
        Vt = EI3 * f.w3([P.L3], derivative=3)[k, 0] - eq.N3[1] * f.w3([P.L3], derivative=1)[k, 0]
        assert abs(Vt + ld.tip_force[1]) < 1e-9 * max(abs(Vt), abs(ld.tip_force[1]), 1e-6), k


@pytest.mark.parametrize("config", CONFIGS, ids=CID)
def test_modal_expansion_over_60_preloaded_modes_converges_to_the_exact_static_gain(config):
    """sum_j C_j B_j / w_j^2 over n preloaded modes -> the exact static outputs, for all 13 inputs of
    VerticalLoadModel. Displacement outputs (tip, theta2_elastic); measured at 60 modes: <= 4.4e-6 of each
    row's largest gain (most entries below 1e-10), falling at least tenfold from 10 to 60 modes (the exact solve does not use the modes)."""
    th2, th3, sh, el = config
    m = solve_vertical_modes(P, theta3=th3, shoulder=sh, elbow=el, n_modes=60, gravity=G0, theta2=th2)
    loads = _input_loads(m)
    G = vertical_forced_fields(m.equation, 0.0, loads).outputs()[:3]
    B = np.stack([vertical_generalized_force(m, ld) for ld in loads], axis=1)
    Cm = m.outputs()[:3]
    errs = []
    for n in (10, 60):
        approx = Cm[:, :n] @ (B[:n] / m.omega[:n, None] ** 2)
        scale = np.abs(G).max(axis=1, keepdims=True) + 1e-300
        errs.append(np.abs(approx - G)[scale[:, 0] > 1e-12] / scale[scale[:, 0] > 1e-12])
    assert errs[1].max() < 1e-5, errs[1].max()   # the slowest: tip_force_axial -> tip_normal, 4.4e-6
    assert errs[1].max() < 0.1 * errs[0].max()


def test_reciprocity_and_energy_with_the_preload():
    """Maxwell-Betti and Clapeyron for the preloaded statics: W[a, b] (field a, load b) is symmetric and equals
    the stiffness product [x_a, x_b] that includes int N w_a' w_b' (positive definite: a stable configuration)."""
    th2, th3, sh, el = 0.4, 1.2, S(K=100.0), S(K=40.0)
    eq = _eq(th2, th3, sh, el, g=15.0)
    loads = _all_loads(th3, sh, el) + [VerticalLoad(tau3=1.0), VerticalLoad(tip_force=(0.0, 2.0)),
                                       VerticalLoad(p3=(0.0, 3.0))]
    f = vertical_forced_fields(eq, 0.0, loads)
    W = np.stack([vertical_generalized_force(f, ld) for ld in loads], axis=1)
    K = f.stiffness_product()
    scale = np.sqrt(np.outer(np.diag(K), np.diag(K)))
    assert np.all(np.diag(K) > 0)
    np.testing.assert_allclose(W / scale, W.T / scale, rtol=0, atol=1e-10)
    np.testing.assert_allclose(K / scale, W / scale, rtol=0, atol=1e-10)
    # the preload's share is not negligible here (else the test would not see it)
    plain = VerticalFrequencyEquation(P, th3, sh, el)
    f0 = vertical_forced_fields(plain, 0.0, loads)
    assert np.abs(f0.outputs()[1] / f.outputs()[1] - 1.0)[np.abs(f.outputs()[1]) > 1e-9].max() > 1e-3


@pytest.mark.parametrize("config", CONFIGS, ids=CID)
def test_gravity_to_zero_joins_the_unpreloaded_statics(config):
    th2, th3, sh, el = config
    loads = _all_loads(th3, sh, el)
    ref = vertical_forced_fields(VerticalFrequencyEquation(P, th3, sh, el), 0.0, loads).outputs()
    scale = np.abs(ref).max(axis=1, keepdims=True) + 1e-300
    ok = scale[:, 0] > 1e-12
    d = [np.abs(vertical_forced_fields(_eq(th2, th3, sh, el, g=g), 0.0, loads).outputs() - ref)[ok] / scale[ok]
         for g in (1e-6, 1e-3)]
    assert d[0].max() < 1e-7 and d[1].max() < 1e-4     # measured 2e-8 .. 6e-8 at g = 1e-6
    assert 500 < d[1].max() / d[0].max() < 2000        # linear in g: it is the preload, not round-off


def _column_bvp(theta2, g, tip_normal, transverse):
    """Independent witness: the straight arm (theta3 = 0, both joints clamped) as one beam-column on [0, L2 + L3],
    EI(x) w'''' - (N(x) w')' = p(x) by scipy's solve_bvp (states w, w', M = EI w'', V = EI w''' - N w'), with
    N the weight beyond x (the bodies Mc, Mtip as jumps) and p the weights' transverse component if asked."""
    EI2, EI3 = P.in_plane_rigidities()
    L2, L3 = P.L2, P.L3
    cg, sg = math.cos(theta2), math.sin(theta2)

    def seg(x, link):
        if link == 2:
            N = -g * cg * (P.rho2 * (L2 - x) + P.Mc + P.rho3 * L3 + P.Mtip)
            return EI2, N, (-g * sg * P.rho2 if transverse else 0.0)
        N = -g * cg * (P.rho3 * (L3 - x) + P.Mtip)
        return EI3, N, (-g * sg * P.rho3 if transverse else 0.0)

    # two segments on t in [0, 1]: y = (w, w', M, V) of link 2 at x = t L2 and of link 3 at x = t L3
    def rhs(t, y):
        out = np.empty_like(y)
        for i, (link, L) in enumerate(((2, L2), (3, L3))):
            EI, N, p = seg(t * L, link)
            w, wx, M, V = y[4 * i:4 * i + 4]
            # w' = wx, wx' = M/EI, M' = EI w''' = V + N w', V' = EI w'''' - N' w' - N w'' = p - N' w' + N' w' ... :
            # (EI w''' - N w')' = EI w'''' - N' w' - N w'' = p - N' w' + N' w' = p  (from EI w'''' - (N w')' = p)
            out[4 * i:4 * i + 4] = L * np.array([wx, M / EI, V + N * wx, np.full_like(w, p)])
        return out

    Fe = -g * sg * P.Mc if transverse else 0.0
    Ft = tip_normal + (-g * sg * P.Mtip if transverse else 0.0)

    def bc(ya, yb):
        # root clamped; elbow: w, w', M continuous, V3(0) - V2(L2) = F_e (the body's transverse load, row V7);
        # tip: M = 0, V = -F_tip
        return np.array([ya[0], ya[1], yb[0] - ya[4], yb[1] - ya[5], yb[2] - ya[6], ya[7] - yb[3] - Fe,
                         yb[6], yb[7] + Ft])

    t = np.linspace(0.0, 1.0, 41)
    sol = solve_bvp(rhs, bc, t, np.zeros((8, t.size)), tol=1e-10, max_nodes=100000)
    assert sol.success
    return sol.sol(1.0)[4], sol.sol(1.0)[5]   # tip w3(L3), w3'(L3)


@pytest.mark.parametrize("theta2, transverse", [(0.0, False), (math.pi, False), (0.5, True), (2.4, True)],
                         ids=["standing", "hanging", "tilted-up", "tilted-down"])
def test_straight_column_tip_deflection_equals_an_independent_beam_column_solve(theta2, transverse):
    """Clamped straight arm (theta3 = 0) under a tip normal force, standing and hanging (N linear in x, the body
    weights as jumps), and tilted under its own weight's transverse part as well (the distributed particular
    solution): the tip deflection and slope equal scipy's solve_bvp to its 1e-10 tolerance (1e-7 asked)."""
    g, F = 30.0, 2.0
    eq = _eq(theta2, 0.0, C, C, g=g)
    ld = VerticalLoad(tip_force=(0.0, F))
    if transverse:
        ld = ld + gravity_load(P, theta2=theta2, theta3=0.0, shoulder=C, elbow=C, g=g)
    f = vertical_forced_fields(eq, 0.0, [ld])
    w_ref, wx_ref = _column_bvp(theta2, g, F, transverse)
    assert abs(f.w3([P.L3])[0, 0] / w_ref - 1.0) < 1e-7
    assert abs(f.w3([P.L3], derivative=1)[0, 0] / wx_ref - 1.0) < 1e-7
    # and the preload matters at this g (standing softens, hanging stiffens)
    w0 = vertical_forced_fields(VerticalFrequencyEquation(P, 0.0, C, C), 0.0, [ld]).w3([P.L3])[0, 0]
    assert abs(w_ref / w0 - 1.0) > 0.01
    if not transverse:
        assert (w_ref / w0 > 1.0) == (theta2 < math.pi / 2)


def test_harmonic_preloaded_solution_equals_the_modal_sum_with_static_correction():
    """At omega > 0 (the closed-form particular solution): x(w) = x_static + sum_j phi_j Q_j [1/(w_j^2 - w^2)
    - 1/w_j^2] converges to the exact preloaded harmonic field (measured 4e-11 at 24 modes)."""
    th2, th3, omega = 0.3, 0.8, 2 * math.pi * 2.5
    sh, el = S(K=100.0), S(K=40.0)
    eq = _eq(th2, th3, sh, el)
    u = inplane_unit_loads(P, theta3=th3, shoulder=sh, elbow=el)
    ld = u["rotation2"] + u["uniform_n2"].scaled(-3.0) + VerticalLoad(tip_force=(2.0, 1.0), tau3=0.4,
                                                                        p2=(1.0, 5.0), p3=(-2.0, 3.0))
    exact = vertical_forced_fields(eq, omega, [ld]).outputs()[:, 0]
    static = vertical_forced_fields(eq, 0.0, [ld]).outputs()[:, 0]
    m = solve_vertical_modes(P, theta3=th3, shoulder=sh, elbow=el, n_modes=24, gravity=G0, theta2=th2)
    Q = vertical_generalized_force(m, ld)
    Y = m.outputs()
    errs = []
    for n in (2, 6, 12, 24):
        wj2 = m.omega[:n] ** 2
        approx = static + Y[:, :n] @ (Q[:n] * (1.0 / (wj2 - omega**2) - 1.0 / wj2))
        errs.append(np.max(np.abs(approx - exact) / np.abs(exact)))
    assert errs[-1] < 1e-8 and all(b < 1e-1 * a for a, b in zip(errs, errs[1:])), errs


def test_load_model_static_outputs_with_the_preload_are_the_exact_sag_and_gravity_off_is_unchanged():
    """VerticalLoadModel on preloaded modes: its static outputs under gravity equal the exact preloaded solve
    for 2 modes as for 20 (the static correction is exact with the preload); gravity off: a
    VerticalLoadedFieldSet, bit for bit the unpreloaded solve."""
    th2, th3, sh, el = 0.2, 1.0, S(K=100.0), S(K=100.0)
    u = vertical_inputs(theta2=th2, g=G0, tau3=0.3, alpha2=2.0)
    eq = _eq(th2, th3, sh, el)
    ld = (gravity_load(P, theta2=th2, theta3=th3, shoulder=sh, elbow=el, g=G0) + VerticalLoad(tau3=0.3)
          + inplane_unit_loads(P, theta3=th3, shoulder=sh, elbow=el)["rotation2"].scaled(-2.0))
    ref = vertical_forced_fields(eq, 0.0, [ld]).outputs()[:, 0]
    for n in (2, 20):
        m = solve_vertical_modes(P, theta3=th3, shoulder=sh, elbow=el, n_modes=n, gravity=G0, theta2=th2)
        np.testing.assert_allclose(VerticalLoadModel(m).static_outputs(u), ref, rtol=1e-10, atol=1e-14)
    plain = VerticalFrequencyEquation(P, th3, sh, el)
    f = vertical_forced_fields(plain, 0.0, [ld])
    assert type(f) is VerticalLoadedFieldSet
    assert len(VERTICAL_INPUTS) == 13


@pytest.mark.slow
@pytest.mark.parametrize("theta2, theta3, shoulder, elbow", [(0.0, 0.5, S(K=100.0), S(K=100.0)),
                                                              (2.8, -0.4, S(K=100.0), C)], ids=["stand-s/s", "hang-s/c"])
def test_tip_compliance_with_the_preload_equals_the_exudyn_preloaded_arm(theta2, theta3, shoulder, elbow):
    """The exudyn arm loaded only along its links (fe_reference.gravity.build_gravity_model(preload_only=True): the
    axial preload of 10.9 and no bending, 32 elements) under a small extra tip force (0.01 N along the outward
    horizontal and along the vertical, one Newton solve each from the preloaded state): its 2 x 2 tip compliance
    in the plane equals the exact preloaded statics. Measured 3.1e-4 (standing) and 1.6e-4 (hanging) against 22 %
    and 21 % for the unpreloaded statics; the FE's own spread: 16 vs 32 elements 5e-5, the asymmetry of its
    compliance 2e-4 (the tip force's nonlinearity), hence 1e-3. (About the real sag, the weights bending the arm,
    the same compliance is 7-8 % off the FE's at g, the unpreloaded 22 %: the sagged geometry, not modelled.)"""
    from fe_reference.gravity import build_gravity_model, solve_static_sag, static_response
    from modal.arm3d import tip_in_plane

    p = ArmParameters.preset()
    m = build_gravity_model(p, theta2=theta2, theta3=theta3, shoulder=shoulder, elbow=elbow, g=G0, preload_only=True,
                            elements_per_link=32, plane="vertical")
    solve_static_sag(m)
    q0 = m.static_state[0]
    F = 0.01
    idx = m.node_coordinates(m.nodes3[-1])
    fe = np.array([(static_response(m, f) - q0)[idx][:2] for f in ([F, 0.0, 0.0], [0.0, F, 0.0])])
    b3 = theta2 - theta3
    sb, cb = math.sin(b3), math.cos(b3)
    got = {}
    for name, eq in (("preloaded", PreloadedVerticalFrequencyEquation(p, theta3, shoulder, elbow, gravity=G0,
                                                                       theta2=theta2)),
                     ("plain", VerticalFrequencyEquation(p, theta3, shoulder, elbow))):
        loads = [VerticalLoad(tip_force=(fr * sb + fz * cb, -fr * cb + fz * sb)) for fr, fz in ((F, 0.0), (0.0, F))]
        tips = vertical_forced_fields(eq, 0.0, loads).tip_displacement
        got[name] = np.array([tip_in_plane(theta2, theta3, u, w) for u, w in tips])
    err = {k: np.linalg.norm(v - fe) / np.linalg.norm(fe) for k, v in got.items()}
    assert err["preloaded"] < 1e-3, err
    assert err["plain"] > 0.1, err
