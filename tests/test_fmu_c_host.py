"""The built FMU in a non-Python host: a minimal C program loads its binary, steps it and exits cleanly.

What such a host needs (toolchain.md): libpython preloaded (LD_PRELOAD) and PYTHONPATH pointing at
an environment with numpy; the FMU imports no scipy, so the interpreter shuts down without the
abort that scipy.linalg causes in pythonfmu's finalizer.
"""

import math
import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import numpy as np
import pytest

import fmpy
from fmu.driver import built_fmu, closed_form_static_tip, read_variables
from modal import ArmParameters

HOST_C = r"""
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    printf("LOG %d %s\n", (int)status, message);
}

#define LOAD(name) name##TYPE* name = (name##TYPE*)dlsym(lib, #name); if (!name) { printf("missing %s\n", #name); return 2; }

int main(int argc, char** argv) {
    if (argc != 6) { printf("usage: host LIB RESOURCE_URI GUID STEPS TAU1\n"); return 2; }
    void* lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) { printf("dlopen: %s\n", dlerror()); return 2; }
    LOAD(fmi2Instantiate) LOAD(fmi2SetupExperiment) LOAD(fmi2EnterInitializationMode)
    LOAD(fmi2ExitInitializationMode) LOAD(fmi2SetReal) LOAD(fmi2GetReal) LOAD(fmi2DoStep)
    LOAD(fmi2Terminate) LOAD(fmi2FreeInstance)
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c = fmi2Instantiate("arm", fmi2CoSimulation, argv[3], argv[2], &cb, fmi2False, fmi2True);
    if (!c) { printf("instantiate failed\n"); return 3; }
    if (fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) != fmi2OK) return 4;
    if (fmi2EnterInitializationMode(c) != fmi2OK) return 4;
    fmi2ValueReference vr_damp = %DAMP%, vr_tau = %TAU%, vr_tip = %TIP%, vr_f1 = %F1%;
    fmi2Real damp = 0.5, tau = atof(argv[5]);
    fmi2SetReal(c, &vr_damp, 1, &damp);
    if (fmi2ExitInitializationMode(c) != fmi2OK) return 4;
    fmi2SetReal(c, &vr_tau, 1, &tau);
    int n = atoi(argv[4]);
    fmi2Status st = fmi2OK;
    for (int k = 0; k < n && st == fmi2OK; k++) st = fmi2DoStep(c, k * 0.01, 0.01, fmi2True);
    fmi2Real tip, f1;
    fmi2GetReal(c, &vr_tip, 1, &tip);
    fmi2GetReal(c, &vr_f1, 1, &f1);
    printf("STATUS %d\nTIP %.17g\nF1 %.17g\n", (int)st, tip, f1);
    fmi2Terminate(c);
    fmi2FreeInstance(c);
    dlclose(lib);
    return 0;
}
"""


def _libpython():
    name = sysconfig.get_config_var("LDLIBRARY") or ""
    path = Path(sysconfig.get_config_var("LIBDIR") or "") / name
    return path if name.endswith(".so") and path.is_file() else None


@pytest.fixture(scope="module")
def host(tmp_path_factory):
    if shutil.which("gcc") is None or _libpython() is None or not sys.platform.startswith("linux"):
        pytest.skip("needs gcc and a shared libpython on Linux")
    fmu = built_fmu()
    V = read_variables(fmu)
    d = tmp_path_factory.mktemp("chost")
    src = HOST_C.replace("%DAMP%", str(V["damping_ratio"].valueReference)).replace("%F1%", str(V["f1"].valueReference))
    src = src.replace("%TAU%", str(V["tau1"].valueReference)).replace("%TIP%", str(V["tip_deflection"].valueReference))
    (d / "host.c").write_text(src)
    inc = Path(fmpy.__file__).parent / "c-code"
    subprocess.run(["gcc", "-O1", "-I", str(inc), "-o", str(d / "host"), str(d / "host.c"), "-ldl"], check=True)
    with zipfile.ZipFile(fmu) as z:
        z.extractall(d / "fmu")
    guid = [ln for ln in (d / "fmu" / "modelDescription.xml").read_text().split() if ln.startswith("guid=")][0]
    return d, guid.split('"')[1]


def _run(host, tau1: str, steps: int = 2000):
    d, guid = host
    site = sysconfig.get_paths()["purelib"]
    env = dict(os.environ, LD_PRELOAD=str(_libpython()), PYTHONPATH=site, OMP_NUM_THREADS="1")
    env.pop("PYTHONHOME", None)
    proc = subprocess.run([str(d / "host"), str(d / "fmu" / "binaries" / "linux64" / "FlexArmHorizontal.so"),
                           (d / "fmu" / "resources").as_uri(), guid, str(steps), tau1],
                          capture_output=True, text=True, timeout=300, env=env)
    return proc


def test_c_host_runs_the_fmu_and_exits_cleanly(host):
    proc = _run(host, "1.0")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    lines = dict(ln.split(" ", 1) for ln in proc.stdout.splitlines() if " " in ln)
    assert lines["STATUS"] == "0"
    p = ArmParameters.preset("paper")
    exact = closed_form_static_tip(1.0, 100.0, p.L2, p.L3, math.pi / 2, math.pi / 6)
    assert abs(float(lines["TIP"]) / exact - 1) < 1e-6


def test_c_host_gets_a_discard_and_a_message_for_bad_input(host):
    proc = _run(host, "nan", steps=3)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "STATUS 2" in proc.stdout
    assert any(ln.startswith("LOG") and "tau1 = nan" in ln for ln in proc.stdout.splitlines())


@pytest.fixture(scope="module")
def gravity_host(host):
    """The same host, with ``gravity = true`` set before initialization ends."""
    d, guid = host
    V = read_variables(built_fmu())
    src = (d / "host.c").read_text()
    src = src.replace("LOAD(fmi2Terminate)", "LOAD(fmi2Terminate) LOAD(fmi2SetBoolean)")
    src = src.replace("fmi2SetReal(c, &vr_damp, 1, &damp);",
                      "fmi2SetReal(c, &vr_damp, 1, &damp); { fmi2ValueReference vg = %d; fmi2Boolean on = fmi2True; "
                      "fmi2SetBoolean(c, &vg, 1, &on); }" % V["gravity"].valueReference)
    g = d / "gravity"
    g.mkdir(exist_ok=True)
    (g / "host.c").write_text(src)
    inc = Path(fmpy.__file__).parent / "c-code"
    subprocess.run(["gcc", "-O1", "-I", str(inc), "-o", str(g / "host"), str(g / "host.c"), "-ldl"], check=True)
    (g / "fmu").symlink_to(d / "fmu")
    return g, guid


def test_c_host_runs_the_gravity_fmu_and_exits_cleanly(gravity_host):
    """With gravity on (the modes about the sag and their exact static correction, numpy only: no scipy is imported,
    which would make a C host abort at exit) the host exits with 0 and the settled tip deflection under tau1 = 1 N m
    equals modal's exact gravity static solution (ModalModel's static correction: modal.gravity_statics) to 1e-6,
    which differs from the gravity-free closed form by more than 1e-3."""
    from modal import PinnedSpring, solve_modes
    from modal.response import ModalModel

    proc = _run(gravity_host, "1.0", steps=400)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    lines = dict(ln.split(" ", 1) for ln in proc.stdout.splitlines() if " " in ln)
    assert lines["STATUS"] == "0"
    p = ArmParameters.preset("paper")
    m = solve_modes(p, theta2=math.pi / 2, theta3=math.pi / 6, joint=PinnedSpring(K1=100.0), n_modes=4, gravity=9.81,
                    sag=True)
    exact = float(ModalModel(m).static_outputs(np.array([1.0, 0.0]))[0])
    assert abs(float(lines["TIP"]) / exact - 1) < 1e-6
    assert abs(exact / closed_form_static_tip(1.0, 100.0, p.L2, p.L3, math.pi / 2, math.pi / 6) - 1) > 1e-3
