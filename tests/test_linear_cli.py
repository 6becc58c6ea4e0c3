"""flexarm linearize / bode / map: files written, numbers that match the library."""

import math

import numpy as np

from flexarm.cli import main
from modal import ArmParameters, PinnedSpring, solve_modes
from modal.linear import load_state_space
from modal.response import static_gain


def test_linearize_bode_map(tmp_path, capsys):
    assert main(["linearize", "--theta3", "20", "--n", "3", "--out", str(tmp_path)]) == 0
    ss = load_state_space(tmp_path / "linear_pinned.mat")
    m = solve_modes(ArmParameters.preset(), theta2=math.pi / 2, theta3=math.radians(20), joint=PinnedSpring(K1=100.0),
                    n_modes=3)
    np.testing.assert_allclose(ss.dcgain()[:7], static_gain(m), rtol=1e-9, atol=1e-15)
    assert (tmp_path / "linear_pinned.npz").exists()
    assert main(["bode", "--n", "3", "--points", "20", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "bode_pinned.png").stat().st_size > 10000
    assert main(["bode", "--pair", "tip/tau1", "--out", str(tmp_path)]) == 2
    assert "--pair = 'tip/tau1' is not allowed" in capsys.readouterr().err
    assert main(["map", "--theta2", "60", "120", "3", "--theta3", "0", "90", "4", "--out", str(tmp_path)]) == 0
    for name in ("map_pinned.png", "map_pinned_campbell.png", "map_pinned.csv", "map_pinned.npz"):
        assert (tmp_path / name).stat().st_size > 0
    rows = np.loadtxt(tmp_path / "map_pinned.csv", delimiter=",", skiprows=1)
    ref = solve_modes(ArmParameters.preset(), theta2=math.radians(120), theta3=math.radians(90),
                      joint=PinnedSpring(K1=100.0), n_modes=4).frequencies_hz
    np.testing.assert_allclose(rows[-1, 2:6], ref, rtol=1e-10)
    assert main(["map", "--theta3", "0", "200", "4", "--out", str(tmp_path)]) == 2
    assert "--theta3 = 200 deg is out of range" in capsys.readouterr().err
