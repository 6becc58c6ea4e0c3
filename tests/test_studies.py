"""Studies on Dask (flexarm.studies): a 10,000-sample Monte-Carlo on a 2-worker LocalCluster equals a serial run
bit for bit, survives a worker killed mid-run, resumes after an interruption; the chunked map equals one
workspace_map call; the FMU slew peaks match the modal model's exact slew; bad input is refused clearly.

Why bit for bit (not only to round-off): sample i's parameters come from its own counter-based stream
position (seed, parameter name, i), whatever the chunk it falls in; its frequencies are the same
deterministic solve_modes call on the same floats in every process (single-threaded BLAS in the test
process and in dask's workers, whose nanny sets OMP_NUM_THREADS=1); the statistics are computed from the
assembled arrays in sample order. So no sum is ever reordered, and the two runs must agree exactly.
"""

import dataclasses
import math
import os
import re

import numpy as np
import pytest

from flexarm import studies
from flexarm.studies import (LogNormal, Manoeuvre, MapStudy, MonteCarloStudy, Normal, Uniform, parse_distribution,
                             run_map, run_montecarlo, sample_parameters)

distributed = pytest.importorskip("distributed")

DISTS = {"EI2": Normal(24.4, 1.2), "EI3": LogNormal(6.35, 0.05), "Mc": Uniform(1.50, 1.66),
         "Mtip": Uniform(0.25, 0.33), "K1": LogNormal(100.0, 0.1)}
N = 10_000


class _Stop(Exception):
    pass


async def _die():
    os._exit(1)  # the worker process ends at once, its running and queued tasks with it


@pytest.fixture(scope="module")
def client():
    from distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0")
    c = Client(cluster)
    c.wait_for_workers(2, timeout=60)
    yield c
    c.close()
    cluster.close()


@pytest.fixture(scope="module")
def serial_10k(tmp_path_factory):
    """The serial reference, run as an interrupted run (4 of 10 chunks) then resumed, one chunk file corrupted."""
    out = tmp_path_factory.mktemp("mc_serial")
    study = MonteCarloStudy(DISTS, n_samples=N, seed=2024, chunk_size=1000)

    def stop_after_4(k, done, total):
        if done == 4:
            raise _Stop

    with pytest.raises(_Stop):
        run_montecarlo(study, out, serial=True, progress=False, on_chunk=stop_after_4)
    files = sorted((out / "chunks").glob("*.npz"))
    mtimes = {p.name: p.stat().st_mtime_ns for p in files}
    files[1].write_bytes(b"truncated by a crash")  # a damaged chunk is recomputed, not trusted
    r = run_montecarlo(study, out, serial=True, progress=False)
    return study, r, len(files), mtimes, files[1].name


# ------------------------------------------------------------------ sampling
def test_samples_do_not_depend_on_the_chunking_and_follow_their_distributions():
    a = MonteCarloStudy(DISTS, n_samples=N, seed=2024, chunk_size=1000)
    b = dataclasses.replace(a, chunk_size=333)
    Xa = sample_parameters(a)
    Xb = np.concatenate([sample_parameters(b, *b.chunk_range(k)) for k in range(b.n_chunks)])
    assert np.array_equal(Xa, Xb)
    names = a.parameter_names
    # the distributions' own moments (closed forms), to 5 standard errors
    for j, name in enumerate(names):
        x = Xa[:, j]
        d = DISTS[name]
        if isinstance(d, Normal):
            mean, std = d.mean, d.std
        elif isinstance(d, Uniform):
            mean, std = 0.5 * (d.low + d.high), (d.high - d.low) / math.sqrt(12.0)
            assert d.low <= x.min() and x.max() <= d.high
        else:
            mean = d.median * math.exp(0.5 * d.sigma**2)
            std = mean * math.sqrt(math.expm1(d.sigma**2))
            assert abs(np.median(np.log(x)) - math.log(d.median)) < 5 * d.sigma * 1.2533 / math.sqrt(N)
        assert abs(x.mean() - mean) < 5 * std / math.sqrt(N), name
        assert abs(x.std(ddof=1) / std - 1.0) < 5 * math.sqrt(2.0 / N) * 1.5, name
    # independent streams: no correlation between parameters beyond 5 / sqrt(N)
    C = np.corrcoef(Xa.T)
    assert np.abs(C - np.eye(len(names))).max() < 5 / math.sqrt(N)
    # another seed gives other samples
    assert not np.array_equal(Xa, sample_parameters(dataclasses.replace(a, seed=2025)))


# ------------------------------------------------------------------ the serial reference and resuming
def test_an_interrupted_run_resumes_skipping_the_chunks_written(serial_10k):
    study, r, n_before, mtimes, damaged = serial_10k
    assert n_before == 4
    assert r.chunks_skipped == 3 and r.chunks_computed == 7  # the damaged chunk is among those computed
    for p in sorted((r.path / "chunks").glob("*.npz")):
        if p.name in mtimes and p.name != damaged:
            assert p.stat().st_mtime_ns == mtimes[p.name], f"{p.name} was rewritten"
    assert r.frequencies_hz.shape == (N, 3)
    # spot checks against solve_modes called directly with the sample's parameters
    from modal import ArmParameters, PinnedSpring, solve_modes

    base = ArmParameters.preset("paper")
    for i in (0, 1234, 9999):
        v = dict(zip(study.parameter_names, r.samples[i].tolist()))
        K1 = v.pop("K1")
        m = solve_modes(dataclasses.replace(base, **v), theta2=math.pi / 2, theta3=math.pi / 6,
                        joint=PinnedSpring(K1=K1), n_modes=3)
        # cold-isolated here, from the nominal arm's seeded brackets in the study: the same roots to the polish
        np.testing.assert_allclose(r.frequencies_hz[i], m.frequencies_hz, rtol=1e-12, atol=0.0)
    # stiffer servo and links raise f1; a heavier tip lowers it (sign of the correlations)
    corr = r.statistics["correlation"]
    assert corr["K1"]["f1_hz"] > 0.1 and corr["EI2"]["f1_hz"] > 0 and corr["Mtip"]["f1_hz"] < -0.1
    s = r.statistics["f1_hz"]
    assert s["p05"] < s["p50"] < s["p95"] and s["min"] <= s["p05"] and s["p95"] <= s["max"]


# ------------------------------------------------------------------ the distributed run
def test_10k_monte_carlo_on_two_workers_with_one_killed_equals_the_serial_run(serial_10k, client, tmp_path):
    _, ref, _, _, _ = serial_10k
    study = MonteCarloStudy(DISTS, n_samples=N, seed=2024, chunk_size=250)  # other chunking than the reference
    killed = {}

    def kill_one_worker(k, done, total):
        if done != 3 or killed:
            return
        processing = {w: list(keys) for w, keys in client.processing().items() if keys}
        addr = sorted(processing)[0]
        killed["address"] = addr
        killed["chunks"] = [int(str(key).rsplit("-", 1)[1]) for key in processing[addr]]
        client.run(_die, workers=[addr], wait=False)

    r = run_montecarlo(study, tmp_path, client=client, progress=False, on_chunk=kill_one_worker)
    assert killed and killed["chunks"], "no worker was killed mid-run"
    assert r.chunks_computed == 40 and r.chunks_skipped == 0
    # the tasks that were running (or queued) on the killed worker were redone by another one
    for k in killed["chunks"]:
        assert r.workers[k] != killed["address"], k
    assert killed["address"] not in client.scheduler_info()["workers"]
    assert len(set(r.workers)) >= 2
    # the same samples, frequencies and statistics as the serial run, bit for bit
    assert np.array_equal(r.samples, ref.samples)
    assert np.array_equal(r.frequencies_hz, ref.frequencies_hz)
    assert r.statistics == ref.statistics


# ------------------------------------------------------------------ the map
def test_chunked_map_on_dask_equals_one_workspace_map_call(client, tmp_path):
    from modal import ArmParameters, PinnedSpring
    from modal.maps import workspace_map

    t2 = np.radians(np.linspace(30.0, 150.0, 7))
    t3 = np.radians(np.linspace(0.0, 180.0, 37))
    study = MapStudy(t2, t3, n_modes=4, guard=2, rows_per_chunk=2)
    r = run_map(study, tmp_path, client=client, progress=False)
    one = workspace_map(ArmParameters.preset("paper"), t2, t3, joint=PinnedSpring(K1=100.0), n_modes=4, guard=2)
    assert r.chunks_computed == 4
    np.testing.assert_allclose(r.map.frequencies_hz, one.frequencies_hz, rtol=1e-12, atol=0.0)
    assert np.array_equal(r.map.order, one.order)
    np.testing.assert_allclose(r.map.mac_theta3, one.mac_theta3, rtol=0.0, atol=1e-9)
    assert np.array_equal(r.map.veerings()[:, :3], one.veerings()[:, :3])
    assert (tmp_path / "map.npz").is_file() and (tmp_path / "map.csv").is_file()
    again = run_map(study, tmp_path, client=client, progress=False)
    assert again.chunks_skipped == 4 and again.chunks_computed == 0


# ------------------------------------------------------------------ the FMU manoeuvre
def _exact_slew_peaks(params, K1, man: Manoeuvre, theta2, theta3) -> tuple[float, float]:
    """The modal model's response to the exact cycloid (acceleration at mid-sub-steps of dt/20)."""
    from modal import PinnedSpring, solve_modes
    from modal.loads import cycloidal_slew
    from modal.response import INPUT_NAMES, OUTPUT_NAMES, ModalModel

    model = ModalModel(solve_modes(params, theta2=theta2, theta3=theta3, joint=PinnedSpring(K1=K1),
                                   n_modes=man.n_modes), damping_ratio=man.damping_ratio)
    sub = 20
    h = man.dt / sub
    tf = np.arange(man.n_steps * sub + 1) * h
    u = np.zeros((tf.size, len(INPUT_NAMES)))
    a = INPUT_NAMES.index("alpha1")
    u[:, a] = cycloidal_slew(tf + 0.5 * h, amplitude=man.amplitude, duration=man.duration)[2]
    y, _ = model.simulate(tf, u)
    now = cycloidal_slew(tf, amplitude=man.amplitude, duration=man.duration)[2]
    y = y + np.outer(now - u[:, a], model.D[:, a])
    i, e = OUTPUT_NAMES.index("tip_deflection"), OUTPUT_NAMES.index("tip_deflection_elastic")
    return float(np.abs(y[:, i]).max()), float(np.abs(y[:, e]).max())


def test_fmu_slew_peaks_on_dask_match_the_modal_models_exact_slew(client, fmu_file, tmp_path):
    from modal import ArmParameters

    man = Manoeuvre(amplitude=0.1, duration=0.5, settle=0.3, dt=1e-3, damping_ratio=0.02, n_modes=6)
    study = MonteCarloStudy({"Mtip": Uniform(0.2, 0.4), "K1": LogNormal(100.0, 0.2)}, n_samples=4, seed=3,
                            manoeuvre=man, chunk_size=2)
    r = run_montecarlo(study, tmp_path, client=client, fmu=fmu_file, progress=False)
    assert r.peak_tip_deflection.shape == (4,)
    base = ArmParameters.preset("paper")
    for i in range(4):
        v = dict(zip(study.parameter_names, r.samples[i].tolist()))
        K1 = v.pop("K1")
        ref, ref_el = _exact_slew_peaks(dataclasses.replace(base, **v), K1, man, study.theta2, study.theta3)
        assert abs(r.peak_tip_deflection[i] / ref - 1.0) < 0.01, (i, r.peak_tip_deflection[i], ref)
        assert abs(r.peak_tip_deflection_elastic[i] / ref_el - 1.0) < 0.01, (i, r.peak_tip_deflection_elastic[i], ref_el)
    s = r.statistics["peak_tip_deflection_m"]
    assert s["min"] > 0 and s["max"] < man.amplitude * (base.L2 + base.L3)
    # the same chunks serially: the same peaks (the FMU is deterministic too)
    again = run_montecarlo(study, tmp_path / "serial", serial=True, fmu=fmu_file, progress=False)
    assert np.array_equal(again.peak_tip_deflection, r.peak_tip_deflection)


# ------------------------------------------------------------------ bad input
@pytest.mark.parametrize("make, message", [
    (lambda: parse_distribution("beta:1,2"), "its kind must be one of normal, uniform, lognormal"),
    (lambda: parse_distribution("normal:1"), "normal takes 2 values"),
    (lambda: parse_distribution("uniform:a,b"), "its values must be numbers"),
    (lambda: Normal(1.0, -1.0), "Normal std = -1.0 is out of range"),
    (lambda: Uniform(2.0, 1.0), "high must be greater than low"),
    (lambda: LogNormal(0.0, 0.1), "LogNormal median = 0.0 is out of range"),
    (lambda: MonteCarloStudy({"EI9": Normal(1.0, 0.1)}, n_samples=10), "parameter 'EI9' is not allowed"),
    (lambda: MonteCarloStudy({"EI2": Normal(24.4, 3.0)}, n_samples=10), "EI2 must be > 0"),
    (lambda: MonteCarloStudy({"Mtip": Uniform(-0.1, 0.1)}, n_samples=10), "Mtip must be >= 0"),
    (lambda: MonteCarloStudy({"Jc_sin2": Uniform(-0.01, 0.0)}, n_samples=10), "Jc0 + Jc_sin2 must be >= 0"),
    (lambda: MonteCarloStudy({"K1": Uniform(50, 150)}, n_samples=10, joint="clamped"), "pinned-spring joint only"),
    (lambda: MonteCarloStudy({"EI2": Normal(24.4, 1.0)}, n_samples=0), "n_samples = 0 is out of range"),
    (lambda: MonteCarloStudy({"EI2": Normal(24.4, 1.0)}, n_samples=10, chunk_size=0), "chunk_size = 0"),
    (lambda: MonteCarloStudy({"EI2": Normal(24.4, 1.0)}, n_samples=10, theta2=0.0), "sin(theta2) must be >= 0.001"),
    (lambda: MonteCarloStudy({"EI2": Normal(24.4, 1.0)}, n_samples=10, preset="nope"), "preset = 'nope'"),
    (lambda: Manoeuvre(dt=0.2, duration=0.5), "Manoeuvre dt = 0.2 s is out of range"),
    (lambda: MapStudy([1.0, 0.5], [0.0]), "theta2 must be strictly increasing"),
    (lambda: MapStudy([1.0], [0.0], n_modes=0), "n_modes = 0 is out of range"),
])
def test_bad_studies_are_refused_with_the_parameter_named(make, message):
    with pytest.raises((ValueError, TypeError)) as exc:
        make()
    assert message in str(exc.value)


def test_a_different_study_in_the_same_folder_is_refused_unless_overwritten(tmp_path):
    a = MonteCarloStudy({"EI2": Normal(24.4, 1.0)}, n_samples=4, seed=1, chunk_size=2)
    run_montecarlo(a, tmp_path, serial=True, progress=False)
    b = dataclasses.replace(a, seed=2)
    with pytest.raises(ValueError, match="holds a different study"):
        run_montecarlo(b, tmp_path, serial=True, progress=False)
    r = run_montecarlo(b, tmp_path, serial=True, progress=False, overwrite=True)
    assert r.chunks_computed == 2 and np.array_equal(r.samples, sample_parameters(b))


def test_a_failing_sample_is_named(tmp_path, monkeypatch):
    import modal

    real = modal.solve_modes

    def fails_on_heavy_tip(params, **kw):
        if params.Mtip > 0.35:
            raise ValueError("synthetic failure")
        return real(params, **kw)

    monkeypatch.setattr(modal, "solve_modes", fails_on_heavy_tip)
    s = MonteCarloStudy({"Mtip": Uniform(0.2, 0.4)}, n_samples=20, seed=5, chunk_size=10)
    with pytest.raises(RuntimeError, match=r"sample \d+ \(Mtip = 0\.3[5-9]\d*.*\) failed: synthetic failure"):
        run_montecarlo(s, tmp_path, serial=True, progress=False)


def test_cli_montecarlo_and_map_serial(tmp_path, capsys):
    from flexarm.cli import main

    out = tmp_path / "mc"
    rc = main(["study", "montecarlo", "--param", "EI2=normal:24.4,1.2", "--param", "K1=lognormal:100,0.1",
               "--samples", "30", "--chunk", "10", "--serial", "--no-progress", "--out", str(out)])
    text = capsys.readouterr()
    assert rc == 0, text.err
    assert "3 chunks of 10: 3 computed, 0 already written" in text.out and "f1_hz" in text.out
    assert (out / "summary.json").is_file() and (out / "results.npz").is_file()
    rc = main(["study", "montecarlo", "--param", "EI2=normal:24.4,1.2", "--param", "K1=lognormal:100,0.1",
               "--samples", "30", "--chunk", "10", "--serial", "--no-progress", "--out", str(out)])
    assert rc == 0 and "0 computed, 3 already written" in capsys.readouterr().out
    assert main(["study", "montecarlo", "--param", "EI2=beta:1,2", "--serial", "--out", str(out)]) == 2
    assert "its kind must be one of normal, uniform, lognormal" in capsys.readouterr().err
    assert main(["study", "montecarlo", "--param", "EI2=normal:24.4,1", "--serial", "--workers", "2"]) == 2
    assert "--serial runs in this process" in capsys.readouterr().err
    rc = main(["study", "map", "--theta2", "60", "120", "3", "--theta3", "0", "90", "10", "--rows", "2", "--serial",
               "--no-progress", "--out", str(tmp_path / "map")])
    text = capsys.readouterr()
    assert rc == 0, text.err
    assert "3 x 10 map in 2 chunks of 2 theta2 rows" in text.out
    assert (tmp_path / "map" / "map.png").is_file()


def test_module_hygiene():
    assert set(studies.__all__) <= set(dir(studies))
    src = open(studies.__file__).read()
    # dask only when a study runs on it: no module-level import
    assert not re.search(r"^(import|from)\s+(dask|distributed)\b", src, re.M)
    modal_dir = os.path.join(os.path.dirname(studies.__file__), "..", "modal")
    for name in os.listdir(modal_dir):
        if name.endswith(".py"):
            text = open(os.path.join(modal_dir, name)).read()
            assert not re.search(r"^\s*(import|from)\s+(dask|distributed)\b", text, re.M), name
