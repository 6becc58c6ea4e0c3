"""The built FMU through three importers (fmpy FMU2Slave loop, fmpy simulate_fmu, libcosim):
closed-form statics, agreement with modal's own response, energy, a moving arm, the published trends."""

import math

import numpy as np
import pytest

from fmu.driver import RUNNERS, Slave, closed_form_static_tip, input_table
from modal import ArmParameters, Clamped, PinnedSpring, load_paper_tables, solve_modes
from modal.geometry import tip_position
from modal.response import Gauges, ModalModel

P = ArmParameters.preset("paper")
R = math.radians
OUT6 = ["tip_deflection", "theta1_elastic", "strain_link2", "strain_link3", "shear_strain_link2",
        "joint1_reaction_torque"]
ALL_OUT = OUT6 + ["tip_x", "tip_y", "tip_z", "f1", "f2", "f3"]


@pytest.mark.parametrize("runner", list(RUNNERS))
@pytest.mark.parametrize("th2_deg, th3_deg", [(90, 30), (60, -45)])
def test_tau1_step_settles_at_the_closed_form_static_deflection(fmu_file, runner, th2_deg, th3_deg):
    K1, tau1 = 100.0, 2.0
    sv = {"theta2": R(th2_deg), "theta3": R(th3_deg), "K1": K1, "damping_ratio": 0.5, "tau1": tau1}
    _, Y = RUNNERS[runner](fmu_file, start_values=sv, dt=0.01, n_steps=2000,
                           outputs=["tip_deflection", "theta1_elastic", "strain_link2", "strain_link3",
                                    "shear_strain_link2"])
    tip, th1, *strains = Y[-1]
    exact = closed_form_static_tip(tau1, K1, P.L2, P.L3, R(th2_deg), R(th3_deg))
    assert abs(tip / exact - 1) < 1e-6
    assert abs(th1 / (tau1 / K1) - 1) < 1e-6  # y2'(0)/sin(theta2) = tau1/K1
    strain_scale = Gauges().r2 * tau1 / P.EI2  # a bending strain of the size this torque could cause
    assert np.abs(strains).max() < 1e-6 * strain_scale  # the arm turns rigidly: no strain


def test_without_the_static_correction_the_four_mode_static_deflection_is_off(fmu_file):
    """The 1e-6 above is the static correction's doing: four modes alone miss the statics visibly."""
    sv = {"theta2": R(90), "theta3": R(30), "damping_ratio": 0.5, "tau1": 1.0, "static_correction": False}
    _, Y = RUNNERS["fmpy_loop"](fmu_file, start_values=sv, dt=0.01, n_steps=2000, outputs=["strain_link2"])
    assert abs(Y[-1, 0]) > 1e-3 * Gauges().r2 / P.EI2


def _pulse_table():
    # tau1 rectangle for 50 ms, then a tip-force step at 0.1 s; edges on communication points
    return input_table([0.0, 0.05, 0.05, 0.1, 0.1, 1.0], tau1=[1.0, 1.0, 0.0, 0.0, 0.0, 0.0],
                       tip_force=[0.0, 0.0, 0.0, 0.0, 0.5, 0.5])


@pytest.mark.parametrize("runner", list(RUNNERS))
def test_pulse_response_is_modals_own_response(fmu_file, runner):
    th1, th2, th3, zeta, dt, n = 0.3, R(90), R(30), 0.02, 1e-3, 600
    _, Y = RUNNERS[runner](fmu_file, start_values={"theta1": th1, "theta2": th2, "theta3": th3,
                                                   "damping_ratio": zeta},
                           dt=dt, n_steps=n, outputs=ALL_OUT, table=_pulse_table())
    m = solve_modes(P, theta2=th2, theta3=th3, joint=PinnedSpring(K1=100.0), n_modes=4)
    model = ModalModel(m, damping_ratio=zeta)
    t = np.arange(n + 1) * dt
    u = np.zeros((n + 1, 2))
    u[t < 0.05 - 1e-9, 0] = 1.0
    u[t > 0.1 - 1e-9, 1] = 0.5
    _, q = model.simulate(t, u)
    # an FMU reports after each step, with the feedthrough of the inputs held over that step
    expected = (q[1:] @ model.C.T + u[:-1] @ model.D[:, :2].T)[:, :6]
    got = Y[1:, :6]
    err = np.abs(got - expected).max(0) / np.abs(expected).max(0)
    assert err.max() < 1e-9, dict(zip(OUT6, err))
    assert np.allclose(Y[1:, 9:12], m.frequencies_hz[:3], rtol=1e-14, atol=0)
    k = 321
    exact_tip = tip_position(P.L2, P.L3, th1, th2, th3, expected[k - 1, 0])
    assert np.allclose(Y[k, 6:9], exact_tip, rtol=0, atol=1e-12)


def test_undamped_free_vibration_keeps_its_energy_for_a_million_steps(fmu_file):
    with Slave(fmu_file, start_values={"damping_ratio": 0.0}) as s:
        s.set(tau1=1.0, tip_force=0.3)
        for _ in range(30):
            s.step(1e-3)
        s.set(tau1=0.0, tip_force=0.0)
        s.step(1e-3)
        e0 = s.get("energy")
        fmu, t, dt = s.fmu, s.time, 1e-3
        for k in range(1_000_000):
            fmu.doStep(currentCommunicationPoint=t + k * dt, communicationStepSize=dt)
        e1 = s.get("energy")
    assert e0 > 1e-6
    assert abs(e1 / e0 - 1) < 1e-9


def _jump_ratio(Y):
    """Per column, the largest departure of a step's change from the mean of its neighbours'
    changes, relative to the largest change per step. A jump J in one step departs by J; smooth
    motion by about (omega dt)^2 / 2 of the change per step. A jump as large as the largest
    change per step gives at least 0.5."""
    d = np.diff(Y, axis=0)
    e = np.abs(d[1:-1] - 0.5 * (d[:-2] + d[2:])).max(0)
    dmax = np.abs(d).max(0)
    return e / np.where(dmax > 0, dmax, np.inf)


RAMP_T0, RAMP_T1, DT = 0.3, 10.3, 1e-3


def _ramp_run(fmu_file, runner, joint):
    if joint == "pinned":
        sv, table = {"joint": 1, "K1": 100.0}, input_table(
            [0.0, 0.05, 0.05, RAMP_T0, RAMP_T1, RAMP_T1 + 1], tau1=[1, 1, 0, 0, 0, 0],
            theta3=[0, 0, 0, 0, math.pi / 2, math.pi / 2])
    else:
        sv, table = {"joint": 0}, input_table(
            [0.0, 0.05, 0.05, RAMP_T0, RAMP_T1, RAMP_T1 + 1], tip_force=[1, 1, 0, 0, 0, 0],
            theta3=[0, 0, 0, 0, math.pi / 2, math.pi / 2])
    sv.update(theta2=R(90), theta3=0.0)
    n = int(round((RAMP_T1 + 0.2) / DT))
    return RUNNERS[runner](fmu_file, start_values=sv, dt=DT, n_steps=n, outputs=ALL_OUT, table=table)


@pytest.mark.parametrize("runner", ["simulate_fmu", "libcosim"])
@pytest.mark.parametrize("joint", ["pinned", "clamped"])
def test_slow_theta3_ramp_on_a_vibrating_arm_has_no_jumps_and_follows_the_tables(fmu_file, runner, joint):
    t, Y = _ramp_run(fmu_file, runner, joint)
    inside = (t > RAMP_T0 + 2.5 * DT) & (t < RAMP_T1 - 2.5 * DT)  # away from the ramp's kinks
    Yr = Y[inside]
    assert np.abs(Yr[:, 0]).max() > 1e-4  # the arm does vibrate during the ramp
    ratio = _jump_ratio(Yr)
    assert ratio.max() < 0.1, dict(zip(ALL_OUT, ratio.round(4)))
    # the detector sees a jump as large as the largest change per step
    for c in range(Yr.shape[1]):
        if not np.ptp(Yr[:, c]) > 0:  # e.g. theta1_elastic of a clamped joint
            continue
        bumped = Yr[:, c].copy()
        bumped[len(bumped) // 2:] += np.abs(np.diff(Yr[:, c])).max()
        assert _jump_ratio(bumped[:, None])[0] >= 0.5
    # f1..f3 against the published tables at theta3 = 0, 10, ..., 90 deg (theta2 = 90 deg)
    tables = load_paper_tables()
    rows = np.array(tables["table4"]["K1"]["100"] if joint == "pinned" else tables["table2"]["rows"])
    angles = np.radians(np.arange(0, 91, 10))
    th3 = np.interp(t - DT, [RAMP_T0, RAMP_T1], [0.0, math.pi / 2])  # outputs at t: theta3 of the step before
    f = np.array([np.interp(a, th3[inside | (t <= RAMP_T0)], Y[inside | (t <= RAMP_T0), 9 + j])
                  for a in angles for j in range(3)]).reshape(10, 3)
    assert np.abs(f / rows - 1).max() < 0.035  # docs/model.md: every published f1..f3 within ~3.5 %
    assert np.array_equal(np.sign(np.diff(f, axis=0)), np.sign(np.diff(rows, axis=0)))  # the same trend
    # between the grid nodes (spacing config_grid_step = 1 deg from the initial theta3 = 0) the
    # frequencies are the linear interpolation of exact solves at the two nodes, whose error
    # against a fresh solve is bounded by h^2/8 |f''|
    jt = PinnedSpring(K1=100.0) if joint == "pinned" else Clamped()
    h = R(1)

    def exact(a):
        return solve_modes(P, theta2=R(90), theta3=a, joint=jt, n_modes=4).frequencies_hz[:3]

    for k in np.linspace(0, Yr.shape[0] - 1, 5).astype(int):
        a = float(th3[inside][k])
        j = math.floor(a / h)
        fa, fb, fm, fp = exact(j * h), exact((j + 1) * h), exact((j - 1) * h), exact((j + 2) * h)
        s = (a - j * h) / h
        assert np.allclose(Yr[k, 9:12], (1 - s) * fa + s * fb, rtol=1e-12, atol=0)
        f2nd = np.maximum(np.abs(fm - 2 * fa + fb), np.abs(fa - 2 * fb + fp))  # h^2 f''
        assert np.all(np.abs(Yr[k, 9:12] - exact(a)) <= 1.25 * f2nd / 8 + 1e-12)


def test_the_importers_agree_on_the_ramp(fmu_file):
    _, a = _ramp_run(fmu_file, "fmpy_loop", "pinned")
    _, b = _ramp_run(fmu_file, "simulate_fmu", "pinned")
    _, c = _ramp_run(fmu_file, "libcosim", "pinned")
    assert np.array_equal(a[1:], b[1:])  # same inputs, same step sizes: bit-identical
    # libcosim's step is 1e6 ns exactly, fmpy's jitters by ~1e-16 relative
    assert (np.abs(a[1:] - c[1:]).max(0) <= 1e-9 * np.abs(a[1:]).max(0)).all()


def test_undamped_free_vibration_keeps_its_energy_in_libcosim(fmu_file):
    """The same through libcosim's C++ engine, 10^5 steps in one call (its observer reads every
    variable after every step, about 60 us per step here; the million steps run above)."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    from fmu.driver import read_variables

    log_output_level(CosimLogLevel.ERROR)
    V = {k: v.valueReference for k, v in read_variables(fmu_file).items()}
    ex = CosimExecution.from_step_size(1_000_000)  # 1 ms
    i = ex.add_local_slave(CosimLocalSlave(fmu_path=str(fmu_file), instance_name="arm"))
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    man = CosimManipulator.create_override()
    ex.add_manipulator(man)
    assert ex.real_initial_value(i, V["damping_ratio"], 0.0)
    man.slave_real_values(i, [V["tau1"], V["tip_force"]], [1.0, 0.3])
    assert ex.step(30)
    man.slave_real_values(i, [V["tau1"], V["tip_force"]], [0.0, 0.0])
    assert ex.step(1)
    e0 = obs.last_real_values(i, [V["energy"]])[0]
    assert ex.step(100_000)
    e1 = obs.last_real_values(i, [V["energy"]])[0]
    assert e0 > 1e-6
    assert abs(e1 / e0 - 1) < 1e-9
