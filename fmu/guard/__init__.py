"""The guard in front of pythonfmu's binary: builds ``fmi2_guard.c`` and installs it into a built Python FMU.

pythonfmu 0.7's export library returns only fmi2OK, fmi2Discard or fmi2Fatal, forwards no message
unless logging is on, releases an instance's Python objects twice after fmi2Fatal and frees its
interpreter handle twice at process exit (an abort in C hosts). ``fmi2_guard.c`` is this project's
own thin FMI 2.0 layer that forwards every call to that library and mends those four things (its
opening comment says how); :func:`install_guard` compiles it with the system's C compiler and
rewrites the FMU so that ``binaries/linux64/<model>.so`` is the guard and pythonfmu's library
becomes ``binaries/linux64/<model>_pythonfmu.so``. The win64 binary stays pythonfmu's own.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import zipfile
from pathlib import Path

__all__ = ["GUARD_SOURCE", "INNER_SUFFIX", "compile_guard", "install_guard", "guard_supported", "runtime_description"]

#: The guard's C source.
GUARD_SOURCE = Path(__file__).resolve().parent / "fmi2_guard.c"
#: pythonfmu's library is renamed ``<model>`` + this inside the FMU.
INNER_SUFFIX = "_pythonfmu.so"


def guard_supported() -> bool:
    """Whether the guard can be built here: Linux with a C compiler (``cc`` or ``gcc``).

    Examples
    --------
    >>> isinstance(guard_supported(), bool)
    True
    """
    return sys.platform.startswith("linux") and _compiler() is not None


def _compiler() -> str | None:
    return shutil.which(os.environ.get("CC", "")) or shutil.which("gcc") or shutil.which("cc")


def _fmi_headers() -> Path:
    import fmpy

    return Path(fmpy.__file__).resolve().parent / "c-code"


def compile_guard(target: str | os.PathLike) -> Path:
    """Compile the guard into the shared library ``target`` (its name must be ``<model>.so``).

    Parameters
    ----------
    target : path-like
        The library to write.

    Returns
    -------
    pathlib.Path
        ``target``.

    Raises
    ------
    RuntimeError
        If there is no C compiler or the compilation fails (the compiler's output is in the message).
    """
    cc = _compiler()
    if cc is None or not sys.platform.startswith("linux"):
        raise RuntimeError("the Python FMU's guard needs Linux and a C compiler (gcc): install gcc, or build with "
                           "guard=False to ship pythonfmu's binary unguarded (see fmu/README.md, 'Hosts')")
    target = Path(target)
    cmd = [cc, "-shared", "-fPIC", "-O2", "-std=c99", "-Wall", "-Wextra", "-Wno-unused-parameter",
           f"-DGUARD_INNER_SUFFIX=\"{INNER_SUFFIX}\"", "-I", str(_fmi_headers()), str(GUARD_SOURCE),
           "-o", str(target), "-Wl,-z,nodelete", "-ldl", "-lpthread"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    if proc.returncode != 0 or not target.is_file():
        raise RuntimeError(f"compiling the guard failed ({proc.returncode}):\n{' '.join(cmd)}\n{proc.stderr}")
    return target


def _libpython() -> str:
    """The shared libpython of this interpreter ('' if it has none: a static build)."""
    name = sysconfig.get_config_var("LDLIBRARY") or ""
    path = Path(sysconfig.get_config_var("LIBDIR") or "") / name
    return str(path) if (name.endswith(".so") or ".so." in name) and path.is_file() else ""


def runtime_description() -> str:
    """The content of ``resources/python.txt``: this interpreter's libpython, home and package folders.

    The guard uses it only in a process that has no libpython of its own (a C host): it loads that
    library and sets PYTHONHOME and PYTHONPATH from it where the host has not.

    Examples
    --------
    >>> sorted(line.split("=", 1)[0] for line in runtime_description().splitlines())
    ['home', 'libpython', 'path']
    """
    paths = sysconfig.get_paths()
    folders = list(dict.fromkeys([paths["purelib"], paths["platlib"]]))
    return f"libpython={_libpython()}\nhome={sys.base_prefix}\npath={os.pathsep.join(folders)}\n"


def install_guard(fmu: str | os.PathLike, model: str) -> Path:
    """Rewrite the built FMU ``fmu`` (of model identifier ``model``) with the guard as its linux64 binary.

    ``binaries/linux64/<model>.so`` becomes ``<model>_pythonfmu.so``, the guard takes its name, and
    ``resources/python.txt`` (:func:`runtime_description`) names this interpreter (what the guard
    loads in a host that has none). Everything else is copied unchanged.

    Parameters
    ----------
    fmu : path-like
        The FMU file, rewritten in place.
    model : str
        Its model identifier (``FlexArmHorizontal`` or ``FlexArm3D``).

    Returns
    -------
    pathlib.Path
        ``fmu``.

    Raises
    ------
    ValueError
        If the FMU has no ``binaries/linux64/<model>.so`` or is guarded already.
    RuntimeError
        If the guard cannot be compiled.
    """
    fmu = Path(fmu)
    lib, innerlib = f"binaries/linux64/{model}.so", f"binaries/linux64/{model}{INNER_SUFFIX}"
    with zipfile.ZipFile(fmu) as z:
        names = z.namelist()
        if lib not in names:
            raise ValueError(f"fmu = {str(fmu)!r} has no {lib}: it is not a pythonfmu build of model {model!r}")
        if innerlib in names:
            raise ValueError(f"fmu = {str(fmu)!r} is guarded already ({innerlib} exists)")
    with tempfile.TemporaryDirectory(prefix="flexarm_guard_") as tmp:
        guard = compile_guard(Path(tmp) / f"{model}.so")
        out = Path(tmp) / fmu.name
        with zipfile.ZipFile(fmu) as zin, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as zout:
            for info in zin.infolist():
                data = zin.read(info.filename)
                name = innerlib if info.filename == lib else info.filename
                new = zipfile.ZipInfo(name, date_time=info.date_time)
                new.external_attr = info.external_attr
                zout.writestr(new, data, zipfile.ZIP_DEFLATED)
            zout.write(guard, lib)
            zout.writestr("resources/python.txt", runtime_description())
        shutil.move(str(out), str(fmu))
    return fmu
