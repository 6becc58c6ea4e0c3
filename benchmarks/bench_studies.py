"""Scaling of flexarm.studies from 1 to 2 dask workers: the same studies, wall time per worker count, the ratio.

Three studies, each run serially in this process, then on a LocalCluster of 1 and of 2 worker processes
(one thread each; the cluster started before the clock starts, so the time is the study's own: chunks,
scheduling, the client writing the chunk files and assembling the results):

- a Monte-Carlo of the frequencies (3000 samples, EI2, EI3, Mc, Mtip, K1 drawn; 20 chunks of 150),
- a workspace map (81 x 181 theta2 x theta3, 4 + 2 modes; the default 11 rows = 1991 configurations per chunk),
- a Monte-Carlo of the FMU slew peaks (120 samples, a 0.1 rad cycloidal joint-1 slew in 0.5 s + 0.3 s,
  1 ms steps, pythonfmu FlexArmHorizontal through fmpy; 6 chunks of 20).

The workers are warmed (imports, the FMU extracted) by a small study of each kind; each configuration
then runs twice and the better time is kept. What two processes can give on this machine at all is
measured first: the same fixed CPU work (solve_modes calls) in one process alone, then in two processes
at once; the throughput ratio is the ceiling for 2 workers (on a shared machine the second worker
competes with everything else running; the load average is printed).

Run: ``python benchmarks/bench_studies.py``.
"""

from __future__ import annotations

import math
import os
import sys
import tempfile
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from flexarm.studies import (LogNormal, Manoeuvre, MapStudy, MonteCarloStudy, Normal, Uniform,  # noqa: E402
                             run_map, run_montecarlo)

DISTS = {"EI2": Normal(24.4, 1.2), "EI3": LogNormal(6.35, 0.05), "Mc": Uniform(1.50, 1.66),
         "Mtip": Uniform(0.25, 0.33), "K1": LogNormal(100.0, 0.1)}


def studies(fmu):
    man = Manoeuvre(amplitude=0.1, duration=0.5, settle=0.3, dt=1e-3, damping_ratio=0.02, n_modes=6)
    fmu_dists = {"Mtip": Uniform(0.2, 0.4), "K1": LogNormal(100.0, 0.2)}
    return [
        ("Monte-Carlo frequencies, 3000 samples", "montecarlo",
         MonteCarloStudy(DISTS, n_samples=3000, seed=1, chunk_size=150), {},
         MonteCarloStudy(DISTS, n_samples=40, seed=9, chunk_size=10)),
        ("workspace map 81 x 181", "map",
         MapStudy(np.radians(np.linspace(30, 150, 81)), np.radians(np.linspace(0, 180, 181))), {},
         MapStudy(np.radians(np.linspace(30, 150, 4)), np.radians(np.linspace(0, 180, 10)), rows_per_chunk=1)),
        ("Monte-Carlo FMU slew peaks, 120 samples", "montecarlo",
         MonteCarloStudy(fmu_dists, n_samples=120, seed=2, manoeuvre=man, chunk_size=20), {"fmu": fmu},
         MonteCarloStudy(fmu_dists, n_samples=4, seed=9, manoeuvre=man, chunk_size=1)),
    ]


_WORK = ("import math, time, dataclasses; from modal import ArmParameters, PinnedSpring, solve_modes; "
         "p = ArmParameters.preset('paper'); t = time.perf_counter(); "
         "[solve_modes(dataclasses.replace(p, EI2=24.4 * (1 + 1e-4 * i)), theta2=math.pi / 2, theta3=0.5, "
         "joint=PinnedSpring(K1=100.0), n_modes=3) for i in range(600)]; print(time.perf_counter() - t)")


def machine_ceiling() -> float:
    """Throughput of two processes running the same fixed work at once, relative to one alone."""
    import subprocess

    def launch():
        return subprocess.Popen([sys.executable, "-c", _WORK], stdout=subprocess.PIPE, text=True,
                                env=dict(os.environ, OMP_NUM_THREADS="1"))

    one = float(launch().communicate()[0])
    a, b = launch(), launch()
    two = max(float(a.communicate()[0]), float(b.communicate()[0]))
    return 2.0 * one / two


def _run(kind, study, extra, **engine) -> float:
    with tempfile.TemporaryDirectory() as d:
        t = time.perf_counter()
        if kind == "map":
            run_map(study, d, progress=False, **engine)
        else:
            run_montecarlo(study, d, progress=False, **extra, **engine)
        return time.perf_counter() - t


def main() -> dict:
    from distributed import Client, LocalCluster

    from fmu.build import build_fmu

    tmp = tempfile.mkdtemp(prefix="bench_studies_")
    fmu = build_fmu(tmp)
    print(f"load average before: {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs", file=sys.stderr)
    results = {}
    clusters = {}
    for n in (1, 2):
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0")
        client = Client(cluster)
        client.wait_for_workers(n)
        clusters[n] = (cluster, client)
    try:
        ceiling = machine_ceiling()
        print(f"this machine: two processes of fixed work at once give {ceiling:.2f}x one alone")
        results["ceiling"] = ceiling
        for label, kind, study, extra, warm in studies(fmu):
            for n, (_, client) in clusters.items():
                _run(kind, warm, extra, client=client)
            times = {"serial": min(_run(kind, study, extra, serial=True) for _ in range(2))}
            for n, (_, client) in clusters.items():
                times[n] = min(_run(kind, study, extra, client=client) for _ in range(2))
            results[label] = times
            print(f"{label}: serial {times['serial']:.2f} s, 1 worker {times[1]:.2f} s, 2 workers {times[2]:.2f} s; "
                  f"speed-up 1 -> 2 workers {times[1] / times[2]:.2f}x")
    finally:
        for cluster, client in clusters.values():
            client.close()
            cluster.close()
    print(f"load average after: {os.getloadavg()[0]:.2f}", file=sys.stderr)
    return results


if __name__ == "__main__":
    main()
