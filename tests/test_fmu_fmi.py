"""The built FMU as an FMU: model description, state, instances, reset, unique bundles, host isolation."""

import json
import math
import os
import subprocess
import sys
import textwrap
import zipfile

import numpy as np
from fmpy.validation import validate_fmu

from fmu.build import build_fmu
from fmu.driver import Slave
from modal import ArmParameters, PinnedSpring, solve_modes

P = ArmParameters.preset("paper")
R = math.radians
INPUTS = ["theta1", "theta2", "theta3", "tau1", "tip_force", "omega1", "alpha1"]
OUTPUTS = ["tip_deflection", "theta1_elastic", "strain_link2", "strain_link3", "shear_strain_link2",
           "joint1_reaction_torque", "tip_deflection_elastic", "theta1_joint", "omega1_joint", "tip_x", "tip_y",
           "tip_z", "tip_velocity", "tip_acceleration"] + [f"f{k}" for k in range(1, 31)]
PARAMS = (["joint", "K1", "joint1_motion"] + list(ArmParameters.field_names())
          + ["n_modes", "damping_ratio", "gauge_x2", "gauge_r2", "gauge_x3", "gauge_r3", "gauge_x2_shear",
             "gauge_r2_shear", "static_correction", "torsion", "root_twist", "config_grid_step", "gravity", "g"])
SI_UNITS = {"1", "rad", "rad/s", "rad/s2", "m", "m/s", "m/s2", "N", "N.m", "N.m/rad", "N.m2", "Hz", "J", "kg",
            "kg/m", "kg.m", "kg.m2"}


def test_fmpy_validation_finds_no_problem(fmu_file):
    assert validate_fmu(str(fmu_file)) == []


def test_variables_are_exactly_the_issues_with_si_units(fmu_file):
    from fmpy import read_model_description

    md = read_model_description(str(fmu_file))
    by = {}
    for v in md.modelVariables:
        by.setdefault(v.causality, []).append(v.name)
    assert by["input"] == INPUTS
    assert by["output"] == OUTPUTS
    assert by["parameter"] == PARAMS
    assert by["local"] == ["energy"]
    units = {u.name for u in md.unitDefinitions}
    assert units <= SI_UNITS
    for v in md.modelVariables:
        assert v.description, v.name
        if v.type == "Real":
            assert v.unit in units, v.name
    V = {v.name: v for v in md.modelVariables}
    assert V["joint"].type == "Integer" and (V["joint"].min, V["joint"].max) == ("0", "1")
    assert V["tau1"].unit == "N.m" and V["tip_force"].unit == "N" and V["f1"].unit == "Hz"
    assert float(V["theta2"].min) == 0.0 and float(V["theta2"].max) == math.pi
    for name in ArmParameters.field_names():  # start values: the "paper" preset
        assert float(V[name].start) == getattr(P, name), name
    assert [u.variable.name for u in md.initialUnknowns] == OUTPUTS
    assert [u.variable.name for u in md.outputs] == OUTPUTS
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate


def _drive(s, n, k0=0, dt=1e-3):
    """A pulse, a moving configuration and a tip force: exercises every part of the state."""
    out = []
    for k in range(k0, k0 + n):
        s.set(tau1=1.0 if k < 20 else 0.0, tip_force=0.2 * math.sin(0.01 * k),
              theta3=R(30) + R(8) * math.sin(0.002 * k), theta2=R(90) - R(3) * math.sin(0.003 * k),
              theta1=0.001 * k)
        s.step(dt)
        out.append([s.get(n_) for n_ in OUTPUTS + ["energy"]])
    return np.array(out)


def test_state_round_trips_are_bit_exact(fmu_file, unzipped):
    with Slave(fmu_file, {"damping_ratio": 0.01}, unzipdir=unzipped) as s:
        _drive(s, 400)
        st = s.fmu.getFMUstate()
        t_saved = s.time
        a = _drive(s, 600, 400)
        # get/set
        s.fmu.setFMUstate(st)
        s.time = t_saved
        b = _drive(s, 600, 400)
        # serialize/deserialize, into the same and into a fresh instance
        blob = s.fmu.serializeFMUstate(st)
        s.fmu.freeFMUstate(st)
        st2 = s.fmu.deSerializeFMUstate(blob)
        s.fmu.setFMUstate(st2)
        s.time = t_saved
        c = _drive(s, 600, 400)
        with Slave(fmu_file, unzipdir=unzipped, instance_name="fresh") as fresh:
            fresh.fmu.setFMUstate(fresh.fmu.deSerializeFMUstate(blob))
            fresh.time = t_saved
            assert fresh.get("damping_ratio") == 0.01  # parameters travel with the state
            d = _drive(fresh, 600, 400)
    assert np.array_equal(a, b) and np.array_equal(a, c) and np.array_equal(a, d)
    assert np.abs(a[:, 0]).max() > 0  # the arm moved


def test_serialized_state_continues_bit_exactly_in_another_process(fmu_file, unzipped, tmp_path):
    with Slave(fmu_file, {"damping_ratio": 0.01}, unzipdir=unzipped) as s:
        _drive(s, 400)
        st = s.fmu.getFMUstate()
        blob = bytes(s.fmu.serializeFMUstate(st))
        t_saved = s.time
        a = _drive(s, 300, 400)
    (tmp_path / "state.bin").write_bytes(blob)
    script = textwrap.dedent(f"""
        import math, sys, numpy as np
        sys.path.insert(0, {os.path.dirname(__file__)!r})
        from fmu.driver import Slave
        from test_fmu_fmi import _drive
        with Slave({str(fmu_file)!r}) as s:
            s.fmu.setFMUstate(s.fmu.deSerializeFMUstate(open({str(tmp_path / 'state.bin')!r}, 'rb').read()))
            s.time = {t_saved!r}
            np.save({str(tmp_path / 'b.npy')!r}, _drive(s, 300, 400))
    """)
    subprocess.run([sys.executable, "-c", script], check=True, timeout=300,
                   env=dict(os.environ, OMP_NUM_THREADS="1"))
    assert np.array_equal(a, np.load(tmp_path / "b.npy"))


def test_instances_in_one_process_are_independent(fmu_file, unzipped):
    def alone(sv, n, tau):
        with Slave(fmu_file, sv, unzipdir=unzipped, instance_name="alone") as s:
            s.set(tau1=tau)
            for _ in range(n):
                s.step(1e-3)
            return s.get(*OUTPUTS)

    sa, sb = {"K1": 100.0, "theta3": R(30)}, {"K1": 60.0, "theta3": R(50), "n_modes": 6}
    ref_a, ref_b = alone(sa, 300, 1.0), alone(sb, 300, -0.5)
    with Slave(fmu_file, sa, unzipdir=unzipped, instance_name="a") as a, \
            Slave(fmu_file, sb, unzipdir=unzipped, instance_name="b") as b:
        a.set(tau1=1.0)
        b.set(tau1=-0.5)
        for _ in range(300):
            a.step(1e-3)
            b.step(1e-3)
        assert a.get(*OUTPUTS) == ref_a and b.get(*OUTPUTS) == ref_b
    assert ref_a != ref_b


def test_reset_restarts_from_the_start_values(fmu_file, unzipped):
    with Slave(fmu_file, unzipdir=unzipped, instance_name="fresh") as fresh:
        fresh.set(tau1=1.0)
        for _ in range(100):
            fresh.step(1e-3)
        want = fresh.get(*OUTPUTS)
    with Slave(fmu_file, {"K1": 40.0, "theta3": R(70)}, unzipdir=unzipped) as s:
        s.set(tau1=2.0)
        for _ in range(50):
            s.step(1e-3)
        s.fmu.reset()
        assert s.get("K1") == 100.0 and s.get("theta3") == R(30) and s.get("tip_deflection") == 0.0
        s.initialize()
        s.set(tau1=1.0)
        for _ in range(100):
            s.step(1e-3)
        assert s.get(*OUTPUTS) == want


def test_two_builds_in_one_process_keep_their_own_code_and_data(fmu_file, tmp_path):
    stiff = ArmParameters(**{**P.as_dict(), "EI3": 2 * P.EI3})
    other = build_fmu(tmp_path, params=stiff)
    names = []
    for f in (fmu_file, other):
        with zipfile.ZipFile(f) as z:
            names.append({n.split("/")[1] for n in z.namelist() if n.startswith("resources/flexarm_fmu_")})
    assert len(names[0]) == len(names[1]) == 1 and names[0] != names[1]
    with Slave(fmu_file, instance_name="one") as a, Slave(other, instance_name="two") as b:
        fa, fb = a.get("f1"), b.get("f1")
        assert b.get("EI3") == 2 * P.EI3 and a.get("EI3") == P.EI3
    joint = PinnedSpring(K1=100.0)
    assert fa == solve_modes(P, theta2=R(90), theta3=R(30), joint=joint).frequencies_hz[0]
    assert fb == solve_modes(stiff, theta2=R(90), theta3=R(30), joint=joint).frequencies_hz[0]


def _run_in_clean_process(code: str, tmp_path, extra_path=None) -> dict:
    env = dict(os.environ, OMP_NUM_THREADS="1")
    if extra_path is not None:
        env["PYTHONPATH"] = os.pathsep.join([str(extra_path), env.get("PYTHONPATH", "")])
    out = tmp_path / "result.json"
    subprocess.run([sys.executable, "-c", code.replace("@OUT@", repr(str(out)))], check=True, timeout=300,
                   env=env, cwd=tmp_path)
    return json.loads(out.read_text())


def test_an_unrelated_modal_package_in_the_host_does_not_collide(fmu_file, tmp_path):
    fake = tmp_path / "site"
    (fake / "modal").mkdir(parents=True)
    (fake / "modal" / "__init__.py").write_text('"""Not the arm model."""\nsolve_modes = None\nARM = "fake"\n')
    code = textwrap.dedent(f"""
        import json, modal
        assert modal.ARM == "fake"
        from fmpy import simulate_fmu
        r = simulate_fmu({str(fmu_file)!r}, stop_time=0.1, output=["f1"])
        json.dump({{"f1": float(r["f1"][-1]), "modal": modal.ARM}}, open(@OUT@, "w"))
    """)
    res = _run_in_clean_process(code, tmp_path, extra_path=fake)
    want = solve_modes(P, theta2=R(90), theta3=R(30), joint=PinnedSpring(K1=100.0)).frequencies_hz[0]
    assert res == {"f1": want, "modal": "fake"}


def test_the_fmu_imports_no_scipy(fmu_file, tmp_path):
    """C hosts abort at exit when scipy.linalg was imported inside the FMU (toolchain.md)."""
    code = textwrap.dedent(f"""
        import json, sys, numpy as np
        from fmpy import simulate_fmu
        inp = np.array([(0.0, 0.0), (1.0, 1.0)], dtype=[("time", float), ("theta3", float)])
        r = simulate_fmu({str(fmu_file)!r}, stop_time=1.0, input=inp, output=["f1"],
                         start_values={{"damping_ratio": 1.5, "n_modes": 5}})
        json.dump({{"scipy": sorted(m for m in sys.modules if m.split(".")[0] == "scipy")}}, open(@OUT@, "w"))
    """)
    assert _run_in_clean_process(code, tmp_path) == {"scipy": []}


def test_many_runs_in_one_process(fmu_file, tmp_path):
    """pythonfmu 0.7 re-executes the slave script at each instantiation and over-releases its
    module dictionary, and fmpy deletes each run's extracted copy: repeated runs must still work."""
    code = textwrap.dedent(f"""
        import json
        from fmpy import simulate_fmu
        f1 = [float(simulate_fmu({str(fmu_file)!r}, stop_time=0.01, output=["f1"])["f1"][-1]) for _ in range(25)]
        json.dump({{"f1": f1}}, open(@OUT@, "w"))
    """)
    f1 = _run_in_clean_process(code, tmp_path)["f1"]
    assert len(f1) == 25 and len(set(f1)) == 1 and f1[0] > 0
