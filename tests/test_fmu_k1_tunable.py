"""K1 tuned during a run, both FMUs: the change takes effect at the next step with new modes at the current
configuration and the modal state carried by the Eq. (37) projection onto them; against fmu.engine restarted
from the saved state with the new K1 and the projection computed here from modal's modes; the two FMUs agree
with each other on a moving arm; K1 = 0 (the free joint) is refused during a run."""

import math

import numpy as np
import pytest

from fmu import variables as _vars
from fmu.engine import ModalEngine, ModelSpec
from fmu.native.testing import native_fmu
from fmu.driver import Slave, built_fmu
from modal import ArmParameters, PinnedSpring, solve_modes
from modal.response import Gauges

P = ArmParameters.preset("paper")
OUTPUTS = list(_vars.OUTPUTS)
TH2, TH3 = math.pi / 2, math.pi / 6


@pytest.fixture(scope="module", params=["pythonfmu", "native"])
def fmu(request):
    return (request.param, built_fmu() if request.param == "pythonfmu" else native_fmu())


def test_k1_is_declared_tunable():
    v = {x.name: x for x in _vars.variable_table()}
    assert v["K1"].variability == "tunable" and v["L2"].variability == "fixed"


@pytest.mark.parametrize("K1b", [300.0, 20.0])
def test_k1_changed_mid_run_against_a_restart_with_the_projected_state(fmu, K1b):
    kind, path = fmu
    dt, n1, n2, K1a, zeta = 1e-3, 150, 300, 100.0, 0.02
    tau = lambda k: 1.0 if k < 50 else 0.0  # noqa: E731
    with Slave(path, {"damping_ratio": zeta, "theta3": TH3}) as s:
        Y = []
        for k in range(n1 + n2):
            if k == n1:
                s.set(K1=K1b)
                assert s.get("K1") == K1b
            s.set(tau1=tau(k))
            s.step(dt)
            Y.append(s.get(*OUTPUTS))
        assert s.errors() == []
    Y = np.array(Y)
    # the reference: fmu.engine with K1a, its state saved at the change, projected here onto modal's modes for K1b
    spec = lambda K1: ModelSpec(P, PinnedSpring(K1=K1), 4, True, Gauges(), True)  # noqa: E731
    a = ModalEngine(spec(K1a), TH2, TH3, damping_ratio=zeta, shared=False)
    ref = [a.advance(dt, (tau(k), 0.0, 0.0, 0.0, 0.0)).copy() for k in range(n1)]
    ma = solve_modes(P, theta2=TH2, theta3=TH3, joint=PinnedSpring(K1=K1a), n_modes=4)
    mb = solve_modes(P, theta2=TH2, theta3=TH3, joint=PinnedSpring(K1=K1b), n_modes=4)
    Pab = mb.inner_product(ma)  # <b_j, a_i> in the Eq. (37) inner product (K1 does not enter it)
    b = ModalEngine(spec(K1b), TH2, TH3, damping_ratio=zeta, shared=False)
    x = np.array(a.get_state()["x"]).reshape(2, 4)
    b.x = (x @ Pab.T).ravel()
    ref += [b.advance(dt, (tau(k), 0.0, 0.0, 0.0, 0.0)).copy() for k in range(n1, n1 + n2)]
    ref = np.array(ref)
    rng = np.ptp(ref, axis=0)
    err = np.abs(Y[:, :7] - ref).max(axis=0) / np.where(rng > 0, rng, 1.0)
    assert err.max() < 1e-9, err
    # it took effect: the frequencies are the new K1's (exact, from modal), the response differs from K1a's
    f = dict(zip(OUTPUTS, Y.T))
    np.testing.assert_allclose(f["f1"][n1:], mb.omega[0] / (2 * math.pi), rtol=1e-10)
    np.testing.assert_allclose(f["f1"][:n1], ma.omega[0] / (2 * math.pi), rtol=1e-10)
    assert abs(mb.omega[0] - ma.omega[0]) > 0.05 * ma.omega[0]
    c = ModalEngine(spec(K1a), TH2, TH3, damping_ratio=zeta, shared=False)
    yc = np.array([c.advance(dt, (tau(k), 0.0, 0.0, 0.0, 0.0)).copy() for k in range(n1 + n2)])
    assert np.abs(yc[n1:, 0] - Y[n1:, 0]).max() > 0.1 * rng[0]
    # the projection keeps the displacement field where the new modes span it: the mass-weighted norm of q
    qa = x[0]
    qb = Pab @ qa
    assert np.linalg.norm(qb) == pytest.approx(np.linalg.norm(qa), rel=0.05)


def test_both_fmus_agree_when_k1_changes_on_a_moving_arm():
    dt, n = 1e-3, 500
    t = np.arange(1, n + 1) * dt
    th2 = TH2 + math.radians(20) * np.sin(2 * np.pi * 1.2 * t)
    th3 = TH3 + math.radians(40) * (1 - np.cos(2 * np.pi * 0.9 * t)) / 2
    runs = []
    for path in (built_fmu(), native_fmu()):
        with Slave(path, {"damping_ratio": 0.01, "n_modes": 5}) as s:
            Y = []
            for k in range(n):
                if k in (130, 333):
                    s.set(K1={130: 250.0, 333: 60.0}[k])
                s.set(theta2=th2[k], theta3=th3[k], tau1=0.5 * math.sin(2 * np.pi * 4 * t[k]))
                s.step(dt)
                Y.append(s.get(*OUTPUTS))
            assert s.errors() == []
        runs.append(np.array(Y))
    rng = np.ptp(runs[0], axis=0)
    err = (np.abs(runs[1] - runs[0]) / np.where(rng > 0, rng, 1.0)).max()
    assert np.isfinite(runs[1]).all() and err < 1e-9, err
    print(f"K1 changed twice on a moving arm: max |native - pythonfmu| / range = {err:.2e}")


def test_k1_zero_during_a_run_is_refused_once_and_the_model_keeps_its_k1(fmu):
    from fmpy.fmi1 import FMICallException

    kind, path = fmu
    with Slave(path, {"theta3": TH3}) as s:
        s.step(1e-3)
        f1 = s.get("f1")
        with pytest.raises(FMICallException):  # fmi2Error from both (the pythonfmu FMU's through fmu.guard)
            s.set(K1=0.0)
        assert s.get("K1") == 100.0
        msg = [m for m in s.errors() if "K1 = 0.0" in m]
        assert msg and "free joint" in msg[0] and "keeps K1 = 100.0" in msg[0], s.errors()
        with pytest.raises(FMICallException):  # the next step is discarded once, with the reason
            s.step(1e-3)
        s.time -= 1e-3
        s.step(1e-3)
        assert s.get("f1") == f1
