"""fe_reference.harmonic and ``flexarm bode --fe``: the FE frequency response against the FE's own solves, the exact
static solution and the analytic damped frequency response."""

import math

import numpy as np
import pytest

from flexarm.cli import main
from fe_reference.harmonic import FE_INPUT_NAMES, FE_OUTPUT_NAMES, harmonic_system
from fe_reference import solve_fe_modes
from modal import ArmParameters, Clamped, PinnedSpring, solve_modes
from modal.linear import frequency_response
from modal.response import OUTPUT_NAMES, ModalModel, static_gain

P = ArmParameters.preset()
# (FE joint, analytic joint, theta2, theta3): the FE has the complete root kinematics
CASES = [
    (PinnedSpring(100.0), PinnedSpring(100.0), math.pi / 2, math.radians(30)),
    (Clamped(), Clamped(), math.pi / 2, math.radians(45)),
    (PinnedSpring(100.0), PinnedSpring(100.0, root_twist=True), math.radians(60), math.radians(60)),
]
STATIC_OUTPUTS = FE_OUTPUT_NAMES[:4]  # velocity and acceleration vanish statically
# Round-off floor of the FE solves: the shear penalty (GA = 1e8 N) makes K ill-conditioned; the modal sum and
# the direct solve of the same system differ by 1e-7 .. 2.6e-6 (32 and 64 elements), so 1e-5 bounds it.
ROUND_OFF = 1e-5


def _pairs(joint):
    for o in STATIC_OUTPUTS:
        for i in FE_INPUT_NAMES:
            if i == "tau1" and isinstance(joint, Clamped):
                continue
            yield o, i


@pytest.mark.parametrize("fe_joint, an_joint, theta2, theta3", CASES)
def test_zero_frequency_is_the_fe_static_solve(fe_joint, an_joint, theta2, theta3):
    hs = harmonic_system(P, theta2=theta2, theta3=theta3, joint=fe_joint, elements_per_link=32)
    r = hs.response([0.0], damping_ratio=0.05)
    static = hs.static_solve()  # K x = f, an independent (LU) solve
    for o, i in _pairs(fe_joint):
        a, b = static[FE_OUTPUT_NAMES.index(o), FE_INPUT_NAMES.index(i)], r.response(o, i)[0]
        scale = max(abs(a), np.abs(static[FE_OUTPUT_NAMES.index(o)]).max())  # the output's size under unit loads
        assert abs(b.imag) <= ROUND_OFF * scale
        assert abs(b.real - a) <= ROUND_OFF * scale, (o, i, a, b)
    # the modal sum over all FE modes, undamped, is the FE's own harmonic solve (K - w^2 M) x = f
    f = np.array([0.3, 2.0, 7.0, 30.0])
    m, d = hs.response(f, damping_ratio=0.0), hs.direct_response(f, damping_ratio=0.0)
    assert np.abs(m.H[:, :4].imag).max() == 0.0  # (velocity and acceleration are i w, -w^2 times the tip)
    for k in range(len(FE_OUTPUT_NAMES)):
        for j in range(len(FE_INPUT_NAMES)):
            ref = np.abs(d.H[:, k, j]).max()
            assert np.abs(m.H[:, k, j] - d.H[:, k, j]).max() <= ROUND_OFF * max(ref, 1e-300) or ref < 1e-12
    # damped: C = M Phi diag(2 zeta w) Phi^T M in a complex solve gives the same as the sum
    m, d = hs.response(f, damping_ratio=0.05), hs.direct_response(f, damping_ratio=0.05)
    assert np.abs(m.H - d.H).max(axis=0).max() <= ROUND_OFF * np.abs(d.H).max()
    assert hs.n_mass_modes < hs.n_dof  # the massless rotations exist and are carried statically


@pytest.mark.parametrize("fe_joint, an_joint, theta2, theta3", CASES)
def test_static_response_converges_onto_the_exact_static_solution(fe_joint, an_joint, theta2, theta3):
    exact_m = solve_modes(P, theta2=theta2, theta3=theta3, joint=an_joint, n_modes=4)
    exact = static_gain(exact_m)  # the exact static boundary-value solve (7 outputs x 5 inputs)
    col = {"tau1": 0, "tip_force": 1, "alpha1": 2}
    got, freq_err = {}, {}
    for ne in (32, 64):
        hs = harmonic_system(P, theta2=theta2, theta3=theta3, joint=fe_joint, elements_per_link=ne)
        got[ne] = hs.response([0.0], damping_ratio=0.0).H[0].real
        fe = solve_fe_modes(P, theta2=theta2, theta3=theta3, joint=fe_joint, n_modes=4, elements_per_link=ne)
        freq_err[ne] = fe.frequencies_hz / exact_m.frequencies_hz - 1.0
    # the FE's static flexibility sum_j phi_j^2 / w_j^2 is dominated by f1..f4, whose w^2 it misses by about
    # 2 df/f: bound = twice the largest measured frequency error of f1..f4 on the same mesh (plus round-off);
    # Richardson (order 2, 32/64): twice the Richardson frequency error plus 2x the round-off floor
    rich_f = (4.0 * freq_err[64] - freq_err[32]) / 3.0
    bound64 = 2.0 * np.abs(freq_err[64]).max() + ROUND_OFF
    bound_r = 2.0 * np.abs(rich_f).max() + 2.0 * ROUND_OFF
    for o, i in _pairs(fe_joint):
        ex = exact[OUTPUT_NAMES.index(o), col[i]]
        scale = np.abs(exact[OUTPUT_NAMES.index(o), :3]).max()  # the output's size under unit loads
        y64 = got[64][FE_OUTPUT_NAMES.index(o), FE_INPUT_NAMES.index(i)]
        y32 = got[32][FE_OUTPUT_NAMES.index(o), FE_INPUT_NAMES.index(i)]
        if scale == 0.0:  # theta1_elastic of the clamped joint
            assert y64 == 0.0
            continue
        if abs(ex) < 1e-9 * scale:  # e.g. tau1 -> the root section moment at a pinned joint (the spring holds it)
            assert abs(y64) <= ROUND_OFF * scale
            continue
        rich = (4.0 * y64 - y32) / 3.0
        assert abs(y64 / ex - 1.0) <= bound64, (o, i, y64 / ex - 1.0, bound64)
        assert abs(rich / ex - 1.0) <= bound_r, (o, i, rich / ex - 1.0, bound_r)


@pytest.mark.parametrize("fe_joint, an_joint, theta2, theta3", CASES)
def test_damped_response_matches_the_analytic_one_away_from_resonances(fe_joint, an_joint, theta2, theta3):
    m = solve_modes(P, theta2=theta2, theta3=theta3, joint=an_joint, n_modes=20)
    # 0.1 .. 20 Hz: the band where 32 elements meet 2e-4 in frequency; points >= 10 % from every resonance
    f = np.geomspace(0.1, 20.0, 60)
    f = f[np.all(np.abs(f[:, None] / m.frequencies_hz[None, :] - 1.0) > 0.1, axis=1)]
    assert f.size > 40
    an = frequency_response(ModalModel(m, damping_ratio=0.02), f)
    fe = harmonic_system(P, theta2=theta2, theta3=theta3, joint=fe_joint,
                         elements_per_link=32).response(f, damping_ratio=0.02)
    for o in FE_OUTPUT_NAMES:
        for i in FE_INPUT_NAMES:
            a, b = an.response(o, i), fe.response(o, i)
            if np.abs(a).max() < 1e-12:  # clamped: theta1_elastic, and tau1 does not reach the arm
                assert np.abs(b).max() < 1e-9
                continue
            err = np.abs(b - a) / np.abs(a)
            assert err.max() <= 0.01, (o, i, f[err.argmax()], err.max())


def _marker_pixels(path):
    import matplotlib.image

    img = matplotlib.image.imread(str(path))[..., :3]
    c3 = np.array([0xD6, 0x27, 0x28]) / 255.0  # matplotlib's C3, the FE markers' colour
    return int(np.sum(np.all(np.abs(img - c3) < 0.08, axis=-1)))


def test_cli_bode_fe_overlay(tmp_path, capsys):
    plain, over = tmp_path / "plain", tmp_path / "fe"
    assert main(["bode", "--n", "20", "--points", "200", "--out", str(plain)]) == 0
    capsys.readouterr()
    assert main(["bode", "--n", "20", "--points", "200", "--fe-freqs", "0.5,2.4,7", "--out", str(over)]) == 0
    out = capsys.readouterr().out
    assert _marker_pixels(plain / "bode_pinned.png") == 0
    assert _marker_pixels(over / "bode_pinned.png") > 100
    assert "32 elements per link" in out
    rows = [line.split() for line in out.splitlines() if line.strip()[:1].isdigit() and len(line.split()) == 5]
    table = np.array([[float(x) for x in r] for r in rows[:6]])  # two pairs x three frequencies
    np.testing.assert_allclose(table[:, 0], [0.5, 2.4, 7.0] * 2)
    # the printed FE magnitudes are the library's, and the relative differences are within 1 %
    fe = harmonic_system(P, theta2=math.pi / 2, theta3=math.radians(30), joint=PinnedSpring(100.0)).response(
        [0.5, 2.4, 7.0], damping_ratio=0.02)
    np.testing.assert_allclose(table[:3, 2], fe.magnitude("tip_deflection", "tau1"), rtol=1e-5)
    np.testing.assert_allclose(table[3:, 2], fe.magnitude("tip_acceleration", "tip_force"), rtol=1e-5)
    assert np.all(table[:, 3] < 0.01)
    assert main(["bode", "--fe", "3", "--n", "4", "--out", str(over)]) == 0  # log-spaced over the band
    assert "f [Hz]" in capsys.readouterr().out


@pytest.mark.parametrize("argv, message", [
    (["--fe", "0"], "--fe = 0 is out of range"),
    (["--fe", "3", "--fe-freqs", "1,2"], "--fe and --fe-freqs are not allowed together"),
    (["--fe-freqs", "1,x"], "--fe-freqs = '1,x' is not allowed"),
    (["--fe-freqs", "1,-2"], "--fe-freqs = '1,-2' is out of range"),
    (["--fe", "2", "--fe-elements", "1"], "--fe-elements = 1 is out of range"),
])
def test_cli_bode_fe_bad_input(tmp_path, capsys, argv, message):
    assert main(["bode", "--n", "3", "--points", "20", "--out", str(tmp_path)] + argv) == 2
    assert message in capsys.readouterr().err


def test_bad_damping_and_frequency():
    hs = harmonic_system(P, theta2=math.pi / 2, theta3=0.0, joint=Clamped(), elements_per_link=4)
    with pytest.raises(ValueError, match="damping_ratio = -0.1 is out of range"):
        hs.response([1.0], damping_ratio=-0.1)
    with pytest.raises(ValueError, match="f_hz = -1.0 Hz is out of range"):
        hs.response([-1.0], damping_ratio=0.0)
    free = harmonic_system(P, theta2=math.pi / 2, theta3=0.0, joint=PinnedSpring(0.0), elements_per_link=4)
    with pytest.raises(ValueError, match="natural frequency of FE mode 1"):
        free.response([0.0], damping_ratio=0.0)
    with pytest.raises(ValueError, match="K1 = 0.0 is not allowed"):
        free.static_solve()
