"""modal.batch and modal.maps: batch roots equal to solve_modes, and MAC tracking through veerings."""

import dataclasses
import math

import numpy as np
import pytest

from modal import ArmParameters, Clamped, FrequencyEquation, PinnedSpring, solve_modes
from modal.batch import BatchFrequencyEquation, shape_vectors, solve_frequencies
from modal.calibrate import jc0_from_torsion_frequency
from modal.maps import mac_matrix, track_modes, workspace_map

P = ArmParameters.preset()
JOINTS = [(Clamped(), True), (PinnedSpring(K1=100.0), True), (PinnedSpring(K1=40.0, root_twist=True), True),
          (PinnedSpring(K1=0.0), True), (PinnedSpring(K1=300.0), False)]
IDS = ["clamped", "pinned", "root-twist", "free", "no-torsion"]


def _random_configs(n, seed):
    rng = np.random.default_rng(seed)
    return rng.uniform(0.2, math.pi - 0.2, n), rng.uniform(-math.pi, math.pi, n)


@pytest.mark.parametrize("joint, torsion", JOINTS, ids=IDS)
def test_batch_roots_equal_solve_modes(joint, torsion):
    th2, th3 = _random_configs(12, 7)
    r = solve_frequencies(P, th2, th3, joint=joint, n_modes=6, torsion=torsion)
    ref = np.array([solve_modes(P, theta2=a, theta3=b, joint=joint, n_modes=6, torsion=torsion).omega
                    for a, b in zip(th2, th3)])
    np.testing.assert_allclose(r.omega, ref, rtol=1e-10, atol=0.0)
    assert r.fallback.size == 0
    # the batch H and count are the single-configuration ones (H to 1e-11: FrequencyEquation's
    # probed map holds the w^2 coefficients as differences, e.g. (K1 - J1) - K1, the batch assembles directly)
    b = BatchFrequencyEquation(P, th2, th3, joint, torsion=torsion)
    w = np.linspace(3.0, 700.0, 12)
    for i in (0, 5, 11):
        eq = FrequencyEquation(P, th2[i], th3[i], joint, torsion=torsion)
        np.testing.assert_allclose(b.h_matrix(np.full(w.size, i), w), eq.h_matrix(w), rtol=0, atol=1e-11)
        np.testing.assert_array_equal(b.count(np.full(w.size, i), w), eq.count(w))


def test_seeded_batch_and_bad_seeds():
    th2, th3 = _random_configs(10, 3)
    joint = PinnedSpring(K1=100.0)
    cold = solve_frequencies(P, th2, th3, joint=joint, n_modes=5)
    good = solve_frequencies(P, th2, th3, joint=joint, n_modes=5, guess=cold.omega * (1 + 3e-3))
    np.testing.assert_allclose(good.omega, cold.omega, rtol=1e-12)
    assert good.seeded.size == th2.size
    bad_guess = cold.omega.copy()
    bad_guess[::2] *= 1.7  # wrong seeds: the count refuses them and the cold search is used
    bad = solve_frequencies(P, th2, th3, joint=joint, n_modes=5, guess=bad_guess)
    np.testing.assert_allclose(bad.omega, cold.omega, rtol=1e-12)
    assert set(bad.seeded.tolist()) == set(range(1, th2.size, 2))
    with pytest.raises(ValueError, match="guess has shape"):
        solve_frequencies(P, th2, th3, joint=joint, n_modes=5, guess=cold.omega[:, :3])
    with pytest.raises(ValueError, match="configuration 1: theta3"):
        solve_frequencies(P, [1.0, 1.0], [0.0, 4.0], joint=joint)
    with pytest.raises(ValueError, match="n_modes"):
        solve_frequencies(P, [1.0], [0.0], joint=joint, n_modes=0)


def test_workspace_map_roots_and_files(tmp_path):
    t2 = np.radians([40.0, 90.0, 140.0])
    t3 = np.radians(np.linspace(-90.0, 90.0, 9))
    joint = PinnedSpring(K1=100.0)
    wm = workspace_map(P, t2, t3, joint=joint, n_modes=3, guard=1, coarse=2)
    for i, a in enumerate(t2):
        for j, b in enumerate(t3):
            ref = solve_modes(P, theta2=a, theta3=b, joint=joint, n_modes=4).frequencies_hz
            np.testing.assert_allclose(wm.frequencies_hz[i, j], ref, rtol=1e-10)
    z = np.load(wm.save_npz(tmp_path / "map.npz"))
    assert z["tracked_hz"].shape == (3, 9, 3)
    rows = np.loadtxt(wm.save_csv(tmp_path / "map.csv"), delimiter=",", skiprows=1)
    assert rows.shape == (27, 2 + 3 + 3)
    np.testing.assert_allclose(rows[:, 0], np.repeat([40.0, 90.0, 140.0], 9))
    with pytest.raises(ValueError, match="theta3 must be strictly increasing"):
        workspace_map(P, t2, t3[::-1], joint=joint)
    with pytest.raises(ValueError, match="guard"):
        workspace_map(P, t2, t3, joint=joint, guard=-1)


def _veering_arm():
    """Jc0 tuned so that the elbow-twist mode (7.2 Hz, Jc_sin2 = 0) crosses a bending mode where
    they hardly couple: the plain sorted order swaps their shapes between 2-degree steps."""
    return dataclasses.replace(P, Jc0=jc0_from_torsion_frequency(P, 7.232), Jc_sin2=0.0)


def test_tracking_is_continuous_through_veerings():
    q = _veering_arm()
    th3 = np.radians(np.linspace(0.0, 180.0, 91))
    wm = workspace_map(q, [math.pi / 2], th3, joint=PinnedSpring(K1=100.0), n_modes=4, guard=2)
    n = wm.n_modes
    # the sorted order swaps shapes at a veering: its MAC between neighbours collapses there
    assert wm.sorted_mac_theta3[0, :, :n].min() < 0.1
    # the tracked branches stay continuous everywhere
    assert wm.mac_theta3[0, :, :n].min() >= 0.9
    loc = wm.veerings()
    assert loc.shape[0] >= 1
    # where the branches exchange order, the two frequencies are close (a sharp veering)
    assert np.all(loc[:, 3] < 0.05)
    # the tracked frequencies cross there: the branch that was lower is higher afterwards
    s = int(np.searchsorted(th3, loc[0, 1]))  # the step [th3[s - 1], th3[s]] holds the exchange
    k = int(loc[0, 2])
    before, after = wm.order[0, s - 1], wm.order[0, s]
    j = int(np.flatnonzero(before == k)[0])
    assert after[j] == k + 1
    # the same sweep of the shapes directly: MAC tracking of the raw vectors agrees
    b = BatchFrequencyEquation(q, math.pi / 2, th3, PinnedSpring(K1=100.0))
    V = shape_vectors(b, wm.frequencies_hz[0] * 2 * math.pi)
    order, mac = track_modes(V)
    np.testing.assert_array_equal(order, wm.order[0])
    np.testing.assert_allclose(mac_matrix(V[:1], V[:1])[0], np.abs(np.einsum("nd,md->nm", V[0], V[0])) ** 2)


def test_mac_vectors_approximate_the_mass_product():
    """The shape vectors' dot products are the Eq. (37) products of the exact modes (normalized)."""
    joint = PinnedSpring(K1=100.0)
    m1 = solve_modes(P, theta2=1.2, theta3=0.5, joint=joint, n_modes=4)  # theta2 leaves the weights as they are
    m2 = solve_modes(P, theta2=1.26, theta3=0.5, joint=joint, n_modes=4)
    b = BatchFrequencyEquation(P, [1.2, 1.26], [0.5, 0.5], joint)
    V = shape_vectors(b, np.stack([m1.omega, m2.omega]), n_points=32)
    exact = (m2.inner_product(m1) ** 2).T  # both mass-normalized: MAC = <a, b>^2
    np.testing.assert_allclose(mac_matrix(V[0], V[1]), exact, atol=2e-3)
