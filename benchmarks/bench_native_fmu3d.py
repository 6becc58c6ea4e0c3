"""Per-step cost of FlexArm3DNative (the native 3-D FMU) against FlexArmHorizontalNative, in one process.

A small C program (compiled here with gcc; it links only libdl) loads both FMUs' linux64 binaries into the
same process and times ``fmi2DoStep`` (inputs set once before each timed block) in interleaved rounds, so that
the machine's load hits both alike; the ratio native 3-D / native horizontal is the median over the rounds.
Both FMUs at their defaults (4 horizontal modes; the 3-D FMU 4 + 4 in-plane modes, three spring joints, gravity
off). Scenarios:

- ``rest``: constant inputs (joint torques held): the exact uncoupled step of each plane;
- ``slew``: theta1 from cycloidal samples (0 -> 1.2 rad over the block, a new rate every step): the horizontal
  FMU's late impulse and alpha1 load; the 3-D FMU's coupled implicit-trapezoid step (a 2n x 2n solve) besides;
- ``ramp``: theta3 ramping 30 -> 31 deg and back, warm (the grid's nodes cached): the state transport
  and bilinear model each step.

Run: ``python benchmarks/bench_native_fmu3d.py [--steps N] [--rounds R] [--against OLD.fmu] [--json]``
(``--against``: another build of the 3-D FMU timed in the same rounds, for before / after comparisons).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import tempfile
import zipfile
from pathlib import Path

from fmu.native.build import MODEL_NAME, MODEL_NAME_3D
from fmu.native.testing import native_fmu, native_fmu3d

HARNESS = r"""
#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "fmi2Functions.h"

typedef struct {
    void *h;
    fmi2Component c;
    fmi2InstantiateTYPE *inst;
    fmi2SetupExperimentTYPE *setup;
    fmi2EnterInitializationModeTYPE *enter;
    fmi2ExitInitializationModeTYPE *exit_;
    fmi2SetRealTYPE *setReal;
    fmi2DoStepTYPE *doStep;
    double t;
} fmu;

static void logger(fmi2ComponentEnvironment e, fmi2String n, fmi2Status s, fmi2String c, fmi2String m, ...)
{
    (void)e; (void)n; (void)s; (void)c; (void)m;
}

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static int load(fmu *f, const char *lib, const char *guid)
{
    static fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    f->h = dlopen(lib, RTLD_NOW | RTLD_LOCAL);
    if (!f->h) return -1;
    f->inst = (fmi2InstantiateTYPE *)dlsym(f->h, "fmi2Instantiate");
    f->setup = (fmi2SetupExperimentTYPE *)dlsym(f->h, "fmi2SetupExperiment");
    f->enter = (fmi2EnterInitializationModeTYPE *)dlsym(f->h, "fmi2EnterInitializationMode");
    f->exit_ = (fmi2ExitInitializationModeTYPE *)dlsym(f->h, "fmi2ExitInitializationMode");
    f->setReal = (fmi2SetRealTYPE *)dlsym(f->h, "fmi2SetReal");
    f->doStep = (fmi2DoStepTYPE *)dlsym(f->h, "fmi2DoStep");
    f->c = f->inst("bench", fmi2CoSimulation, guid, "", &cb, fmi2False, fmi2False);
    if (!f->c) return -2;
    f->setup(f->c, fmi2False, 0.0, 0.0, fmi2False, 0.0);
    f->enter(f->c);
    f->exit_(f->c);
    f->t = 0.0;
    return 0;
}

/* n steps of one scenario; returns seconds per step */
static double block(fmu *f, int kind, int n, int round)
{
    const double dt = 1e-3, pi = 3.14159265358979323846;
    fmi2ValueReference vr[2] = {0, 2}; /* theta1, theta3 in both FMUs */
    double v[2] = {0.1, pi / 6}, t0, t1;
    int k;
    if (kind == 0) f->setReal(f->c, vr, 2, v);
    t0 = now();
    for (k = 0; k < n; k++) {
        if (kind == 1) { /* theta1: cycloidal 0 -> 1.2 rad over the block */
            double s = (k + 1.0) / n;
            v[0] = 1.2 * (s - sin(2 * pi * s) / (2 * pi)) + 1.2 * round;
            f->setReal(f->c, vr, 1, v);
        } else if (kind == 2) { /* theta3: 30 -> 31 deg and back */
            double s = (k + 1.0) / n;
            v[1] = pi / 6 + (pi / 180) * (round % 2 ? 1.0 - s : s);
            f->setReal(f->c, vr + 1, 1, v + 1);
        }
        if (f->doStep(f->c, f->t, dt, fmi2True) != fmi2OK) return -1.0;
        f->t += dt;
    }
    t1 = now();
    return (t1 - t0) / n;
}

/* argv: steps rounds (library guid)...: the horizontal FMU first, then the 3-D one(s) */
int main(int argc, char **argv)
{
    fmu f[4];
    int n = atoi(argv[1]), rounds = atoi(argv[2]), nf = (argc - 3) / 2, kind, r, i;
    if (nf < 2 || nf > 4) return 2;
    for (i = 0; i < nf; i++)
        if (load(&f[i], argv[3 + 2 * i], argv[4 + 2 * i])) {
            fprintf(stderr, "cannot load %s\n", argv[3 + 2 * i]);
            return 1;
        }
    for (kind = 0; kind < 3; kind++) {
        for (i = 0; i < nf; i++) block(&f[i], kind, n, 0); /* warm-up: caches, grid nodes */
        for (i = 0; i < nf; i++) block(&f[i], kind, n, 1);
        for (r = 0; r < rounds; r++) {
            printf("%d", kind);
            for (i = 0; i < nf; i++) printf(" %.6e", block(&f[i], kind, n, r));
            printf("\n");
        }
    }
    return 0;
}
"""

KINDS = ("rest", "slew", "ramp")


def _guid(fmu: Path) -> str:
    from fmpy import read_model_description

    return read_model_description(str(fmu)).guid


def _library(fmu: Path, name: str, folder: Path) -> Path:
    with zipfile.ZipFile(fmu) as zf:
        zf.extract(f"binaries/linux64/{name}.so", folder)
        if not (folder / "sources").is_dir():
            zf.extractall(folder, [m for m in zf.namelist() if m.startswith("sources/fmi2")])
    return folder / "binaries" / "linux64" / f"{name}.so"


def _median(xs):
    xs = sorted(xs)
    return xs[len(xs) // 2]


def measure(steps: int = 20000, rounds: int = 15, against: str | os.PathLike | None = None) -> dict:
    """Microseconds per fmi2DoStep of both FMUs and their ratio (median over interleaved rounds) per scenario.

    With ``against`` (another FlexArm3DNative .fmu, e.g. a build of an earlier revision), that FMU is timed in
    the same rounds too: ``against_us``, its ratio to the horizontal FMU, and ``speedup`` = its time / this one's
    (medians of the per-round ratios).
    """
    h_fmu, d_fmu = native_fmu(), native_fmu3d()
    with tempfile.TemporaryDirectory(prefix="bench_native3d_") as tmp:
        tmp = Path(tmp)
        h_lib = _library(h_fmu, MODEL_NAME, tmp / "h")
        d_lib = _library(d_fmu, MODEL_NAME_3D, tmp / "d")
        libs = [(h_lib, _guid(h_fmu)), (d_lib, _guid(d_fmu))]
        if against is not None:
            libs.append((_library(Path(against), MODEL_NAME_3D, tmp / "a"), _guid(Path(against))))
        src, exe = tmp / "bench.c", tmp / "bench"
        src.write_text(HARNESS, encoding="utf-8")
        subprocess.run(["gcc", "-O2", "-std=gnu99", "-I", str(tmp / "h" / "sources"), str(src), "-o", str(exe),
                        "-ldl", "-lm"], check=True, capture_output=True, text=True)
        proc = subprocess.run([str(exe), str(steps), str(rounds)] + [str(x) for lg in libs for x in lg],
                              capture_output=True, text=True, check=True, timeout=1200,
                              env={**os.environ, "OMP_NUM_THREADS": "1"})
    rows: dict[str, list[list[float]]] = {k: [] for k in KINDS}
    for line in proc.stdout.splitlines():
        kind, *ts = line.split()
        rows[KINDS[int(kind)]].append([float(t) for t in ts])
    out = {}
    for kind, times in rows.items():
        if any(t < 0 for ts in times for t in ts):
            raise RuntimeError(f"a step of the {kind} scenario was not fmi2OK")
        ratios = sorted(ts[1] / ts[0] for ts in times)
        r = {"horizontal_us": 1e6 * _median(ts[0] for ts in times),
             "native3d_us": 1e6 * _median(ts[1] for ts in times),
             "ratio": _median(ratios), "ratio_range": [ratios[0], ratios[-1]]}
        if against is not None:
            r["against_us"] = 1e6 * _median(ts[2] for ts in times)
            r["against_ratio"] = _median(ts[2] / ts[0] for ts in times)
            r["speedup"] = _median(ts[2] / ts[1] for ts in times)
        out[kind] = r
    return out


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=20000, help="steps per timed block")
    ap.add_argument("--rounds", type=int, default=15, help="interleaved rounds per scenario")
    ap.add_argument("--against", metavar="FMU", help="another FlexArm3DNative .fmu to time in the same rounds "
                    "(before / after a change)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    res = measure(args.steps, args.rounds, args.against)
    if args.json:
        print(json.dumps(res, indent=2))
    else:
        extra = f" {'against us':>11} {'its ratio':>9} {'speedup':>8}" if args.against else ""
        print(f"{'scenario':8} {'horizontal us':>14} {'3-D us':>10} {'ratio 3-D / horizontal':>24}" + extra)
        for kind, r in res.items():
            lo, hi = r["ratio_range"]
            line = (f"{kind:8} {r['horizontal_us']:14.3f} {r['native3d_us']:10.3f} {r['ratio']:10.1f} "
                    f"({lo:.1f}..{hi:.1f})")
            if args.against:
                line += f" {r['against_us']:11.3f} {r['against_ratio']:9.1f} {r['speedup']:8.2f}"
            print(line)
    return res


if __name__ == "__main__":
    main()
