"""The published Tables 2-4 within the accuracy docs/model.md predicts, and the paper's qualitative claims."""

import math

import numpy as np
import pytest

from modal import ArmParameters, Clamped, PinnedSpring, solve_modes
from modal.tables import reproduce_tables


@pytest.fixture(scope="module")
def tables():
    return {t.key: t for t in reproduce_tables()}


def test_every_published_entry_within_4_percent(tables):
    for t in tables.values():
        worst = np.abs(t.error_pct).max()
        assert worst < 4.0, f"{t.key}: {worst:.2f}%"


def test_clamped_f1_f2_below_the_tables(tables):
    """docs/model.md: clamped f1 and f2 come out 1.5-2% below Tables 2 and 3 (a bias Table 1 cannot explain)."""
    for key in ("table2", "table3"):
        e = tables[key].error_pct[:, :2]
        assert np.all(e < 0.0) and np.all(e > -3.5)
        assert -2.1 < np.median(e) < -1.0


def test_torsion_lowers_the_frequencies(tables):
    """The paper: 'torsional moment lowers the natural frequencies', most clearly near theta3 = 90 deg."""
    with_t, without = tables["table2"].model_hz, tables["table3"].model_hz
    assert np.all(with_t[1:, :2] < without[1:, :2])
    gap = 1 - with_t[:, 1] / without[:, 1]
    assert np.argmax(gap) >= 7


def test_f1_f2_veer_apart_with_theta3(tables):
    """Clamped: f1 rises and f2 falls as theta3 grows (Table 2's trend)."""
    hz = tables["table2"].model_hz
    assert np.all(np.diff(hz[:, 0]) > 0) and np.all(np.diff(hz[:, 1]) < 0)


def test_frequencies_grow_with_k1_towards_clamped(tables):
    p = ArmParameters.preset()
    for th3 in (0.0, math.pi / 4, math.pi / 2):
        f = [solve_modes(p, theta2=math.pi / 2, theta3=th3, joint=PinnedSpring(K1=k), n_modes=3).frequencies_hz
             for k in (50.0, 100.0, 300.0)]
        fc = solve_modes(p, theta2=math.pi / 2, theta3=th3, joint=Clamped(), n_modes=3).frequencies_hz
        assert np.all(f[0] < f[1]) and np.all(f[1] < f[2]) and np.all(f[2][:2] < fc[:2])


def test_table_dict_is_json_ready(tables):
    import json

    d = tables["table2"].as_dict()
    assert json.loads(json.dumps(d))["key"] == "table2" and len(d["error_pct"]) == 10
