"""The native FMU's win64 binary, for real: a Windows build of the plain C host (LoadLibrary /
GetProcAddress) runs the DLL under wine and agrees with the linux64 binary in the linux C host.

Skipped only where the tools are absent (mingw-w64, wine) AND FLEXARM_CI is not set: .ci/run
installs them and sets it, so in CI this test always runs.
"""

import math
import os
import subprocess
import zipfile

import numpy as np
import pytest

from fmu import variables as _vars
from fmu.native.build import MODEL_NAME, cross_compiler, fmu_platforms
from fmu.native.testing import host_script, native_fmu, native_unzipdir, run_c_host, run_wine_host, wine_available
from fmu.driver import read_variables

if not wine_available():
    if os.environ.get("FLEXARM_CI"):
        raise RuntimeError("FLEXARM_CI is set but x86_64-w64-mingw32-gcc or wine is missing: .ci/run installs "
                           "gcc-mingw-w64-x86-64, wine and wine64")
    pytest.skip("mingw-w64 or wine not installed (apt-get install gcc-mingw-w64-x86-64 wine wine64)",
                allow_module_level=True)

R = math.radians
INPUTS = list(_vars.INPUTS)  # theta1, theta2, theta3, tau1, tip_force, omega1, alpha1
OUTPUTS = list(_vars.OUTPUTS) + ["energy"]


def _scenario(kind, n=600, dt=1e-3):
    t = np.arange(1, n + 1) * dt
    u = np.zeros((n, len(INPUTS)))
    u[:, 1], u[:, 2] = R(90), R(30)
    if kind == "pulse":  # a 1 N m joint-torque pulse of 50 ms, then free vibration
        u[:, 3] = np.where((t > 0.1) & (t <= 0.15), 1.0, 0.0)
    elif kind == "moving":  # theta2 and theta3 move (modes follow the grid), a torque and a tip force
        u[:, 1] = R(90) + R(25) * np.sin(2 * np.pi * 1.3 * t)
        u[:, 2] = R(30) + R(60) * (1 - np.cos(2 * np.pi * 0.8 * t)) / 2
        u[:, 3] = 0.5 * np.sin(2 * np.pi * 3.0 * t)
        u[:, 4] = 0.2 * np.cos(2 * np.pi * 5.0 * t)
    elif kind == "slew":  # a cycloidal 0.6 rad theta1 slew in 0.3 s, ten revolutions from the origin
        T, A = 0.3, 0.6
        s = np.clip(t / T, 0.0, 1.0)
        u[:, 0] = 20 * np.pi + A * (s - np.sin(2 * np.pi * s) / (2 * np.pi))
    return u


@pytest.fixture(scope="module")
def fmu():
    return native_fmu()


def test_the_fmu_has_linux64_and_win64_binaries_and_the_dll_imports_only_system_dlls(fmu):
    assert fmu_platforms(fmu) == ["linux64", "win64"]
    assert f"binaries/win64/{MODEL_NAME}.dll" in zipfile.ZipFile(fmu).namelist()
    objdump = cross_compiler().replace("gcc", "objdump")
    dump = subprocess.run([objdump, "-p", str(native_unzipdir() / "binaries" / "win64" / f"{MODEL_NAME}.dll")],
                          capture_output=True, text=True, check=True).stdout
    dlls = sorted({ln.split(":")[1].strip().lower() for ln in dump.splitlines() if "DLL Name" in ln})
    assert dlls == ["kernel32.dll", "msvcrt.dll"], dlls  # static libgcc: no libgcc_s / libwinpthread
    for name in ("fmi2Instantiate", "fmi2DoStep", "fmi2GetFMUstate", "fmi2SetRealInputDerivatives"):
        assert f"] {name}\n" in dump, name


@pytest.mark.parametrize("kind, start", [("pulse", {"damping_ratio": 0.01}),
                                         ("moving", {"damping_ratio": 0.02, "n_modes": 6}),
                                         ("slew", {"joint": 0, "theta1": 20 * math.pi}),
                                         ("slew", {"K1": 300.0, "root_twist": True, "theta1": 20 * math.pi})])
def test_wine_runs_the_win64_dll_like_the_linux64_binary(fmu, kind, start):
    """Every output to 1e-12 of its range over the run: the two builds differ only in libm (glibc vs
    mingw/msvcrt sin, cos, exp, sqrt: each correctly rounded or within an ulp), so the agreement is
    round-off; measured in the 1e-15 .. 1e-13 range."""
    V = read_variables(fmu)
    cmds = host_script(V, start_values=start, inputs=INPUTS, outputs=OUTPUTS, steps=_scenario(kind))
    lin = run_c_host(cmds)
    win = run_wine_host(cmds)
    assert lin["returncode"] == 0, lin["stderr"]
    assert win["returncode"] == 0, win["stderr"][-2000:]
    assert win["libpython"] is False and lin["libpython"] is False
    assert win["status"] == lin["status"] == []
    Yl, Yw = lin["rows"], win["rows"]
    assert Yl.shape == Yw.shape == (601, 1 + len(OUTPUTS))
    np.testing.assert_array_equal(Yw[:, 0], Yl[:, 0])  # the same communication points
    rng = np.ptp(Yl[:, 1:], axis=0)
    assert (rng[[0, 2, 3, 4, 5, 6]] > 0).all()  # a real response in the modal outputs (theta1_elastic: 0 if clamped)
    scale = np.where(rng > 0, rng, np.maximum(np.abs(Yl[:, 1:]).max(axis=0), 1e-300))
    err = (np.abs(Yw[:, 1:] - Yl[:, 1:]) / scale).max(axis=0)
    assert np.isfinite(Yw).all()
    assert err.max() <= 1e-12, dict(zip(OUTPUTS, err))
    print(f"{kind}: max |win64 - linux64| / range = {err.max():.2e}")
