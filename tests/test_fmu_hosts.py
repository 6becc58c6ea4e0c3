"""Both Python FMUs in hosts other than fmpy, through their guard (fmu/guard/fmi2_guard.c): a plain C host with
no Python of its own, run many times to its exit; a host Python without numpy; a NULL resource location; the
statuses and messages of a refused parameter with logging off; the guard's source compiling without a warning."""

import os
import shutil
import subprocess
import sys
import zipfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

import fmpy
from fmu.build import build_fmu
from fmu.guard import GUARD_SOURCE, INNER_SUFFIX
from fmu.native.testing import c_host, host_script, run_c_host
from fmu.driver import read_variables

MODELS = {"FlexArmHorizontal": "horizontal", "FlexArm3D": "3d"}
RUNS = 20  # per FMU and gravity setting


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    if not sys.platform.startswith("linux") or shutil.which("gcc") is None:
        pytest.skip("the guard is the linux64 binary: needs Linux and gcc")
    out = {}
    for name, model in MODELS.items():
        d = tmp_path_factory.mktemp(name)
        fmu = build_fmu(d, model=model)
        with zipfile.ZipFile(fmu) as z:
            z.extractall(d / "x")
        out[name] = (fmu, d / "x", read_variables(fmu))
    c_host()  # compiled once here: the runs below share it from two threads
    return out


def _script(variables, name, *, gravity, steps=20, extra=None):
    start = {"gravity": gravity, "damping_ratio": 0.05, **(extra or {})}
    if name == "FlexArm3D":
        inputs, outputs = ["tau1", "tau2"], ["tip_horizontal", "tip_vertical", "f1"]
    else:
        inputs, outputs = ["tau1"], ["tip_deflection", "f1"]
    return host_script(variables, start_values=start, inputs=inputs, outputs=outputs,
                       steps=np.full((steps, len(inputs)), 0.5), dt=1e-3)


def _host(fmus, name, commands):
    _, udir, _ = fmus[name]
    return run_c_host(commands, library=udir / "binaries" / "linux64" / f"{name}.so", unzipdir=udir, timeout=300)


@pytest.mark.parametrize("gravity", [False, True])
@pytest.mark.parametrize("name", list(MODELS))
def test_the_c_host_runs_each_python_fmu_and_exits_cleanly_every_time(fmus, name, gravity):
    """A plain C host (no Python, nothing preloaded, PATH only: the guard loads the build's libpython and sets
    PYTHONHOME/PYTHONPATH) runs 20 steps and exits: status 0 in all of 20 runs, every step fmi2OK, finite
    outputs that move, and the same outputs every run (the same code on the same data). pythonfmu's binary alone
    aborted FlexArm3D's host at exit (a use-after-free in its interpreter finalizer), 1 run in 5 here."""
    cmds = _script(fmus[name][2], name, gravity=gravity)
    with ThreadPoolExecutor(max_workers=2) as pool:
        results = list(pool.map(lambda _: _host(fmus, name, cmds), range(RUNS)))
    codes = [r["returncode"] for r in results]
    assert codes == [0] * RUNS, [r["stderr"][-2000:] for r in results if r["returncode"]]
    for r in results:
        assert r["status"] == [] and r["libpython"] is True
        assert r["rows"].shape[0] == 21  # after INIT and after each of the 20 steps
        assert np.isfinite(r["rows"]).all() and np.ptp(r["rows"][:, 1]) > 0.0
        np.testing.assert_array_equal(r["rows"], results[0]["rows"])


def test_a_c_host_with_libpython_preloaded_keeps_its_own_environment(fmus):
    """The documented set-up of earlier releases (LD_PRELOAD and PYTHONPATH) still works, and then the guard loads
    nothing itself (no 'loaded' warning)."""
    import sysconfig

    from fmu.guard import runtime_description

    lib = dict(line.split("=", 1) for line in runtime_description().splitlines())["libpython"]
    if not lib:
        pytest.skip("this interpreter has no shared libpython")
    name = "FlexArmHorizontal"
    _, udir, V = fmus[name]
    env = {"PATH": os.environ.get("PATH", "/usr/bin:/bin"), "LD_PRELOAD": lib,
           "PYTHONPATH": sysconfig.get_paths()["purelib"]}
    script = udir.parent / "preload.txt"
    script.write_text("\n".join(_script(V, name, gravity=False)) + "\n")
    out = udir.parent / "preload_out.txt"
    proc = subprocess.run([str(c_host()), str(udir / "binaries" / "linux64" / f"{name}.so"),
                           fmpy.read_model_description(str(udir)).guid, (udir / "resources").as_uri(), str(script),
                           str(out)], capture_output=True, text=True, timeout=300, env=env)
    assert proc.returncode == 0, proc.stderr
    assert "status" not in out.read_text() and "loaded" not in proc.stderr


@pytest.mark.parametrize("name", list(MODELS))
def test_a_refused_parameter_is_fmi2error_with_its_message_in_a_c_host_with_logging_off(fmus, name):
    """L2 = -1: fmi2Error from the set and from fmi2ExitInitializationMode (the host ORs them: 3), the message naming
    the parameter reaches the host's logger although the host instantiated with loggingOn = false, every step is
    fmi2Discard, the outputs stay finite (0.0), and the host exits with 0."""
    V = fmus[name][2]
    r = _host(fmus, name, _script(V, name, gravity=False, steps=3, extra={"L2": -1.0}))
    assert r["returncode"] == 0, r["stderr"]
    assert r["status"][0] == "status init 3" and r["status"][1:] == ["status 2"] * 3
    assert "L2 = -1.0 m is not allowed" in r["stderr"] and " 3 logStatusError" in r["stderr"]
    assert np.isfinite(r["rows"]).all()


def test_with_logging_off_every_message_but_ok_ones_reaches_the_host(fmus):
    """As in the native FMU: with loggingOn = false a good run logs only the guard's warning that it loaded the
    build's libpython (this host has none); a bad input (theta3 = 10 rad, beyond pi) is logged at once as an
    error and discards the next step only (an error of category logStatusDiscard leaves the set at fmi2OK, as
    in the native FMU), with the discard's own message."""
    name = "FlexArmHorizontal"
    V = fmus[name][2]
    good = _host(fmus, name, _script(V, name, gravity=False, steps=5))
    assert good["returncode"] == 0 and good["status"] == []
    lines = good["stderr"].splitlines()
    assert len(lines) == 1 and " 1 logStatusWarning: this process had no libpython" in lines[0], lines
    cmds = host_script(V, start_values={}, inputs=["theta3"], outputs=["f1"], steps=np.array([[0.5], [10.0], [0.5]]))
    bad = _host(fmus, name, cmds)
    assert bad["returncode"] == 0 and bad["status"] == ["status 2"]
    assert "theta3 = 10.0" in bad["stderr"] and " 3 logStatusDiscard" in bad["stderr"]
    assert " 2 logStatusDiscard: step discarded: theta3 = 10.0" in bad["stderr"]


_CTYPES_HOST = r'''
import ctypes, sys
lib, uri, guid = sys.argv[1], sys.argv[2], sys.argv[3]
dll = ctypes.CDLL(lib)
LOGGER = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p)
log = LOGGER(lambda env, name, status, cat, msg: print("LOG", status, msg.decode(), flush=True))
class CB(ctypes.Structure):
    _fields_ = [("logger", LOGGER), ("allocateMemory", ctypes.c_void_p), ("freeMemory", ctypes.c_void_p),
                ("stepFinished", ctypes.c_void_p), ("componentEnvironment", ctypes.c_void_p)]
libc = ctypes.CDLL(None)
cb = CB(log, ctypes.cast(libc.calloc, ctypes.c_void_p), ctypes.cast(libc.free, ctypes.c_void_p), None, None)
dll.fmi2Instantiate.restype = ctypes.c_void_p
c = dll.fmi2Instantiate(b"arm", 1, guid.encode(), None if uri == "NULL" else uri.encode(), ctypes.byref(cb), 0, 0)
print("INSTANCE", "NULL" if not c else "ok", flush=True)
if c:
    dll.fmi2FreeInstance(ctypes.c_void_p(c))
print("SURVIVED", flush=True)
'''


@pytest.fixture(scope="module")
def bare_python(tmp_path_factory):
    """A Python of the same version with nothing installed (a venv without pip or site packages)."""
    d = tmp_path_factory.mktemp("bare")
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(d / "venv")], check=True, timeout=120)
    py = d / "venv" / "bin" / "python"
    assert subprocess.run([str(py), "-c", "import numpy"], capture_output=True).returncode != 0
    (d / "host.py").write_text(_CTYPES_HOST)
    return py, d / "host.py"


@pytest.mark.parametrize("name", list(MODELS))
def test_a_host_python_without_numpy_gets_a_message_and_null(fmus, bare_python, name):
    py, host = bare_python
    _, udir, _ = fmus[name]
    guid = fmpy.read_model_description(str(udir)).guid
    proc = subprocess.run([str(py), str(host), str(udir / "binaries" / "linux64" / f"{name}.so"),
                           (udir / "resources").as_uri(), guid], capture_output=True, text=True, timeout=300,
                          env={"PATH": os.environ.get("PATH", "/usr/bin:/bin")})
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "INSTANCE NULL" in proc.stdout and "SURVIVED" in proc.stdout
    assert f"{name} needs numpy" in proc.stdout and "LOG 4" in proc.stdout  # fmi2Fatal, logging off


def test_a_null_resource_location_gets_a_message_and_null_not_a_dead_host(fmus, bare_python):
    """pythonfmu's binary alone throws a C++ exception across the C interface here (std::logic_error from a
    std::string of NULL: the host is terminated)."""
    py, host = bare_python
    _, udir, _ = fmus["FlexArm3D"]
    proc = subprocess.run([str(py), str(host), str(udir / "binaries" / "linux64" / "FlexArm3D.so"), "NULL", "x"],
                          capture_output=True, text=True, timeout=120, env={"PATH": "/usr/bin:/bin"})
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "INSTANCE NULL" in proc.stdout and "fmuResourceLocation is NULL" in proc.stdout


def test_the_fmu_holds_pythonfmus_library_beside_the_guard(fmus):
    for name, (fmu, udir, _) in fmus.items():
        libs = sorted(p.name for p in (udir / "binaries" / "linux64").iterdir())
        assert libs == [f"{name}.so", f"{name}{INNER_SUFFIX}"]
        assert (udir / "resources" / "python.txt").is_file()
        assert (udir / "binaries" / "win64" / f"{name}.dll").is_file()  # pythonfmu's own, unguarded


def test_the_guard_compiles_without_a_warning(tmp_path):
    inc = Path(fmpy.__file__).parent / "c-code"
    proc = subprocess.run(["gcc", "-shared", "-fPIC", "-O2", "-std=c99", "-Wall", "-Wextra", "-Wno-unused-parameter",
                           "-Wformat=2", "-Werror", "-I", str(inc), str(GUARD_SOURCE), "-o", str(tmp_path / "g.so"),
                           "-ldl", "-lpthread"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr


@pytest.mark.skipif(shutil.which("valgrind") is None and not os.environ.get("FLEXARM_CI"),
                    reason="needs valgrind (.ci/run installs it)")
def test_the_c_host_exit_is_clean_under_valgrind(fmus):
    """The exit path under valgrind: no invalid read or free in pythonfmu's library (its finalizer read freed memory
    at every exit before the guard released the interpreter handle first). Invalid reads inside the dynamic
    loader's string routines (ld.so's SSE strncmp over-reading RPATH strings, a known valgrind false positive)
    are not the FMU's."""
    name = "FlexArm3D"
    _, udir, V = fmus[name]
    script = udir.parent / "vg.txt"
    script.write_text("\n".join(_script(V, name, gravity=False, steps=2)) + "\n")
    proc = subprocess.run(["valgrind", "--error-limit=no", "--num-callers=40", str(c_host()),
                           str(udir / "binaries" / "linux64" / f"{name}.so"), fmpy.read_model_description(str(udir)).guid,
                           (udir / "resources").as_uri(), str(script), str(udir.parent / "vg_out.txt")],
                          capture_output=True, text=True, timeout=900, env={"PATH": "/usr/bin:/bin"})
    assert proc.returncode == 0, proc.stderr[-3000:]
    records, current = [], []
    for line in proc.stderr.splitlines():  # "==PID== text"; a record ends at a line with no text
        text = line.split("== ", 1)[1] if "== " in line else ""
        if text.strip():
            current.append(text)
        elif current:
            records.append("\n".join(current))
            current = []
    invalid = [r for r in records if r.startswith("Invalid ")]
    bad = [r for r in invalid if INNER_SUFFIX in r or "finalizePythonInterpreter" in r or r.startswith("Invalid free")]
    assert not bad, bad[:2]
    assert all("ld-linux" in r or "dl-" in r for r in invalid), invalid[:2]  # only the loader's, if any
