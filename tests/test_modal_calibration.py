"""The shipped presets are what the calibration of docs/model.md produces from the tables (to the fits' precision)."""

import dataclasses
import math

import numpy as np
import pytest

from modal import ArmParameters, Clamped, PinnedSpring, solve_modes
from modal.calibrate import CALIBRATION_RTOL, calibrate, jc0_from_torsion_frequency
from modal.parameters import load_paper_tables


@pytest.fixture(scope="module")
def cal():
    return calibrate()


def test_presets_equal_calibration(cal):
    """The shipped presets are this calibration's, to the precision the fits fix them on any machine
    (CALIBRATION_RTOL, 1e-9: the stationary points are fixed to ~1e-11, see modal.calibrate)."""
    for name, fitted in (("paper", cal.paper), ("table1", cal.table1)):
        shipped = ArmParameters.preset(name).as_dict()
        for k, v in fitted.as_dict().items():
            assert shipped[k] == pytest.approx(v, rel=CALIBRATION_RTOL, abs=0.0), (name, k)
    assert cal.agrees_with_presets()
    assert not dataclasses.replace(cal, paper=dataclasses.replace(cal.paper, J1=cal.J1 * (1 + 1e-8))).agrees_with_presets()


def test_the_fits_are_stationary_points(cal):
    """The fitted Jc_sin2 and J1 zero the gradient of their fits' squared residuals, measured by central
    differences independent of the fit's own (step 1e-5 relative: truncation ~1e-10, rounding ~1e-11 of x):
    the first-order distance |g| / (J^T J) to the stationary point is within CALIBRATION_RTOL."""
    from modal.calibrate import _f3

    t = load_paper_tables()
    th = np.array(t["table2"]["theta3_deg"], float)
    f3 = np.array(t["table2"]["rows"])[:, 2]
    res2 = lambda x: _f3(dataclasses.replace(cal.paper, Jc_sin2=x), Clamped(), th) - f3  # noqa: E731
    th4 = np.array(t["table4"]["theta3_deg"], float)
    cols = [(float(k), np.array(r)[:, 2]) for k, r in t["table4"]["K1"].items()]
    res4 = lambda x: np.concatenate([_f3(dataclasses.replace(cal.paper, J1=x), PinnedSpring(K1=k), th4) - c  # noqa: E731
                                     for k, c in cols])
    for res, x in ((res2, cal.Jc_sin2), (res4, cal.J1)):
        h = 1e-5 * x
        J = (res(x + h) - res(x - h)) / (2 * h)
        assert abs(J @ res(x)) / (J @ J) <= CALIBRATION_RTOL * abs(x)


def test_jc0_reproduces_table2_f3_at_theta3_zero(cal):
    """At theta3 = 0 the torsion mode decouples; Jc0 puts it exactly on the published f3."""
    f3 = load_paper_tables()["table2"]["rows"][0][2]
    m = solve_modes(cal.paper, theta2=math.pi / 2, theta3=0.0, joint=Clamped(), n_modes=3)
    assert m.frequencies_hz[2] == pytest.approx(f3, rel=1e-9)


def test_least_squares_are_minima(cal):
    """The fitted Jc_sin2 and J1 are stationary points: nudging them raises the squared residual."""
    import dataclasses

    from modal.calibrate import _f3
    from modal import PinnedSpring

    t = load_paper_tables()
    th = np.array(t["table2"]["theta3_deg"], float)
    f3 = np.array(t["table2"]["rows"])[:, 2]

    def sse2(x):
        return float(np.sum((_f3(dataclasses.replace(cal.paper, Jc_sin2=x), Clamped(), th) - f3) ** 2))

    base = sse2(cal.Jc_sin2)
    for d in (0.05, -0.05):
        assert sse2(cal.Jc_sin2 * (1 + d)) > base
    rows = t["table4"]["K1"]["100"]
    f3_4 = np.array(rows)[:, 2]

    def sse4(j1):
        p = dataclasses.replace(cal.paper, J1=j1)
        return sum(float(np.sum((_f3(p, PinnedSpring(K1=float(k)), th) - np.array(r)[:, 2]) ** 2))
                   for k, r in t["table4"]["K1"].items())

    b4 = sse4(cal.J1)
    for d in (0.05, -0.05):
        assert sse4(cal.J1 * (1 + d)) > b4
    assert f3_4.size == 10


def test_jc0_closed_form_limits():
    p = ArmParameters.preset()
    # b2 -> 0: link 2 is a massless torsion spring GJ2/L2 against Jc0
    import dataclasses

    q = dataclasses.replace(p, b2=0.0)
    w = 2 * math.pi * 17.0
    assert jc0_from_torsion_frequency(q, 17.0) == pytest.approx(q.GJ2 / q.L2 / w**2, rel=1e-12)
    kL2 = (w * math.sqrt(p.b2 / p.GJ2) * p.L2) ** 2  # kappa cot(kappa L) = (1 - (kappa L)^2 / 3 - ...) / L
    assert jc0_from_torsion_frequency(p, 17.0) == pytest.approx(q.GJ2 / q.L2 / w**2 * (1 - kL2 / 3), rel=1e-7)


def test_report_mentions_every_fit(cal):
    text = cal.report()
    for key in ("Jc0", "Jc_sin2", "J1", "Table 2", "Table 4"):
        assert key in text
