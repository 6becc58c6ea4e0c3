"""Builds from source anywhere: a copy of the native FMU without binaries, rebuilt by ``fmpy compile``
(fmpy's CMakeLists from the model description's SourceFiles, no options from us), validates, depends on
libm itself and runs in the plain C host (no libpython) exactly like the shipped binary; the shipped
``sources/CMakeLists.txt`` builds the same library with plain CMake.
"""

import math
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from fmu import variables as _vars
from fmu.native.build import C_SOURCES, LINK_SOURCE, MODEL_NAME
from fmu.native.testing import host_script, native_fmu, run_c_host
from fmu.driver import read_variables

if not sys.platform.startswith("linux") or any(shutil.which(t) is None for t in ("cmake", "readelf", "nm", "g++")):
    if os.environ.get("FLEXARM_CI") and sys.platform.startswith("linux"):
        raise RuntimeError("FLEXARM_CI is set but cmake, g++ or binutils is missing: .ci/run installs them")
    pytest.skip("needs Linux, cmake, g++ and binutils (readelf, nm)", allow_module_level=True)

R = math.radians
INPUTS = list(_vars.INPUTS)
OUTPUTS = list(_vars.OUTPUTS) + ["energy"]
LIB = f"binaries/linux64/{MODEL_NAME}.so"


def _needed(lib: Path) -> list[str]:
    dump = subprocess.run(["readelf", "-d", str(lib)], capture_output=True, text=True, check=True).stdout
    return sorted(ln.split("[")[1].split("]")[0] for ln in dump.splitlines() if "(NEEDED)" in ln)


def _undefined(lib: Path) -> set[str]:
    dump = subprocess.run(["nm", "-D", "--undefined-only", str(lib)], capture_output=True, text=True,
                          check=True).stdout
    return {ln.split()[-1].split("@")[0] for ln in dump.splitlines() if ln.strip()}


@pytest.fixture(scope="module")
def rebuilt(tmp_path_factory):
    """The native FMU copied, its binaries deleted, rebuilt by ``python -m fmpy compile`` (in place)."""
    d = tmp_path_factory.mktemp("fmpy_compile")
    src, fmu = native_fmu(), d / f"{MODEL_NAME}.fmu"
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            if not item.filename.startswith("binaries/"):
                zout.writestr(item, zin.read(item.filename))
    assert not [n for n in zipfile.ZipFile(fmu).namelist() if n.startswith("binaries/")]
    proc = subprocess.run([sys.executable, "-m", "fmpy", "compile", str(fmu)], capture_output=True, text=True,
                          timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    unzip = d / "unzipped"
    with zipfile.ZipFile(fmu) as zf:
        zf.extractall(unzip)
    return fmu, unzip


def test_the_model_description_lists_the_sources_and_the_link_unit():
    from fmpy import read_model_description

    md = read_model_description(str(native_fmu()))
    files = md.buildConfigurations[0].sourceFileSets[0].sourceFiles
    assert files == list(C_SOURCES) + [LINK_SOURCE]
    names = zipfile.ZipFile(native_fmu()).namelist()
    assert all(f"sources/{f}" in names for f in files)


def test_fmpy_compile_rebuilds_a_library_that_links_libm_and_validates(rebuilt):
    from fmpy.validation import validate_fmu

    fmu, unzip = rebuilt
    lib = unzip / LIB
    assert lib.is_file()
    assert validate_fmu(str(fmu)) == []
    needed = _needed(lib)
    assert "libm.so.6" in needed and "libc.so.6" in needed, needed
    assert not [n for n in needed if "python" in n], needed
    # the library does call libm (sincos is what the compiler emits for sin and cos of one angle)
    assert {"sincos", "exp", "sqrt", "cosh"} <= _undefined(lib)


def test_without_the_link_unit_fmpy_links_no_libm(tmp_path):
    """The failure the link unit fixes, reproduced: the same sources with the C files only."""
    from fmpy.build import build_platform_binary

    unzip = tmp_path / "fmu"
    with zipfile.ZipFile(native_fmu()) as zf:
        zf.extractall(unzip)
    shutil.rmtree(unzip / "binaries")
    md = (unzip / "modelDescription.xml").read_text(encoding="utf-8")
    line = f'<File name="{LINK_SOURCE}" />'
    assert line in md
    (unzip / "modelDescription.xml").write_text(md.replace(line, ""), encoding="utf-8")
    (tmp_path / "build").mkdir()
    build_platform_binary(unzip, build_dir=tmp_path / "build")
    needed = _needed(unzip / LIB)
    assert "libm.so.6" not in needed and "sincos" in _undefined(unzip / LIB), needed


def _scenario(kind, n=600, dt=1e-3):
    t = np.arange(1, n + 1) * dt
    u = np.zeros((n, len(INPUTS)))
    u[:, 1], u[:, 2] = R(90), R(30)
    if kind == "pulse":
        u[:, 3] = np.where((t > 0.1) & (t <= 0.15), 1.0, 0.0)
    elif kind == "moving":
        u[:, 1] = R(90) + R(25) * np.sin(2 * np.pi * 1.3 * t)
        u[:, 2] = R(30) + R(60) * (1 - np.cos(2 * np.pi * 0.8 * t)) / 2
        u[:, 3] = 0.5 * np.sin(2 * np.pi * 3.0 * t)
        u[:, 4] = 0.2 * np.cos(2 * np.pi * 5.0 * t)
    elif kind == "slew":
        s = np.clip(t / 0.3, 0.0, 1.0)
        u[:, 0] = 0.6 * (s - np.sin(2 * np.pi * s) / (2 * np.pi))
    return u


@pytest.mark.parametrize("kind, start", [("pulse", {"damping_ratio": 0.01}),
                                         ("moving", {"damping_ratio": 0.02, "n_modes": 6}),
                                         ("slew", {"K1": 300.0, "root_twist": True})])
def test_the_rebuilt_library_runs_in_the_plain_c_host_like_the_shipped_binary(rebuilt, kind, start):
    fmu, unzip = rebuilt
    V = read_variables(native_fmu())
    cmds = host_script(V, start_values=start, inputs=INPUTS, outputs=OUTPUTS, steps=_scenario(kind))
    ship = run_c_host(cmds)
    new = run_c_host(cmds, library=unzip / LIB)
    assert ship["returncode"] == new["returncode"] == 0, new["stderr"]
    assert new["libpython"] is False and new["status"] == ship["status"] == []
    assert new["rows"].shape == ship["rows"].shape == (601, 1 + len(OUTPUTS))
    rng = np.ptp(ship["rows"][:, 1:], axis=0)
    assert (rng[[0, 2, 3, 4, 5, 6]] > 0).all()
    scale = np.where(rng > 0, rng, 1.0)
    err = (np.abs(new["rows"][:, 1:] - ship["rows"][:, 1:]) / scale).max()
    assert np.isfinite(new["rows"]).all() and err <= 1e-12, err
    print(f"{kind}: max |fmpy compile - shipped| / range = {err:.2e}")


def test_the_shipped_cmakelists_builds_a_library_that_links_libm(tmp_path):
    with zipfile.ZipFile(native_fmu()) as zf:
        zf.extractall(tmp_path / "fmu")
    src, b = tmp_path / "fmu" / "sources", tmp_path / "build"
    for cmd in (["cmake", "-S", str(src), "-B", str(b), "-DCMAKE_BUILD_TYPE=Release"],
                ["cmake", "--build", str(b), "--config", "Release"]):
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
        assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    lib = b / f"{MODEL_NAME}.so"
    assert "libm.so.6" in _needed(lib)
    V = read_variables(native_fmu())
    cmds = host_script(V, start_values={}, inputs=INPUTS, outputs=OUTPUTS, steps=_scenario("pulse", n=200))
    ship, new = run_c_host(cmds), run_c_host(cmds, library=lib)
    assert new["returncode"] == 0 and new["libpython"] is False, new["stderr"]
    rng = np.ptp(ship["rows"][:, 1:], axis=0)
    err = (np.abs(new["rows"][:, 1:] - ship["rows"][:, 1:]) / np.where(rng > 0, rng, 1.0)).max()
    assert err <= 1e-12, err
