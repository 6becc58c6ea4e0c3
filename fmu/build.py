"""Build the FlexArmHorizontal FMU with pythonfmu, bundling the model under a build-unique name.

The FMU's ``resources/`` hold a small slave script ``FlexArmHorizontal_<tag>.py`` and a package
``flexarm_fmu_<tag>`` with this package's run-time modules, a copy of ``modal`` and the resolved
variable table. ``<tag>`` is new for every build, so two FMU builds loaded in one process, or an
unrelated ``modal`` installed in the host, never share modules. The build runs pythonfmu in a
subprocess, so the calling process imports nothing of the bundle.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import uuid
from pathlib import Path

from . import variables as _vars
from . import variables3d as _v3

__all__ = ["build_fmu", "FMU_FILENAME", "RUNTIME_MODULES", "FMU_FILENAME_3D", "RUNTIME_MODULES_3D", "MODELS"]

#: File name of the built FMU.
FMU_FILENAME = f"{_vars.MODEL_NAME}.fmu"
#: Modules of this package that run inside the FMU.
RUNTIME_MODULES = ("engine.py", "slave.py", "variables.py")
#: File name of the 3-D FMU (``build_fmu(..., model="3d")``).
FMU_FILENAME_3D = f"{_v3.MODEL_NAME}.fmu"
#: Modules of this package that run inside the 3-D FMU (its slave derives from the horizontal one).
RUNTIME_MODULES_3D = ("engine.py", "engine3d.py", "slave.py", "slave3d.py", "variables.py", "variables3d.py")
#: The models ``build_fmu`` builds: ``model`` -> (model name, file name).
MODELS = {"horizontal": (_vars.MODEL_NAME, FMU_FILENAME), "3d": (_v3.MODEL_NAME, FMU_FILENAME_3D)}

_HERE = Path(__file__).resolve().parent

_SCRIPT = '''"""{model} co-simulation FMU, build {tag}: the model lives in the bundled package {pkg}."""

import ctypes as _ctypes

# pythonfmu 0.7's binary re-executes this file (with this module's dict as globals) on every
# fmi2Instantiate and then releases a reference to that dict it never owned: without this
# compensating reference, taken once per execution, the module's dict is freed after a few
# instances and the next fmi2Instantiate fails or crashes the host.
_ctypes.pythonapi.Py_IncRef(_ctypes.py_object(globals()))

# pythonfmu's binary takes the class with "Fmi2Slave" deepest in its MRO; the class statement
# below keeps the conventional "class <Name>(Fmi2Slave):" form, so the base class (which derives
# from pythonfmu's Fmi2Slave) is imported under that name.
try:
    from {pkg}.slave import FlexArmHorizontalBase as Fmi2Slave  # noqa: E402
except ImportError as _exc:  # e.g. a host Python without numpy: fmi2Instantiate fails with this message
    import sys as _sys

    raise ImportError(f"{model} needs {{_exc.name or 'a module'}} in the Python that runs it ({{_sys.executable}}, "
                      f"Python {{_sys.version.split()[0]}}): install numpy there or set PYTHONPATH to an environment "
                      f"that has it ({{_exc}})") from _exc


class {model}(Fmi2Slave):
    """{model}: see {pkg}.slave.FlexArmHorizontalBase."""
'''

_SCRIPT_3D = '''"""{model} co-simulation FMU, build {tag}: the model lives in the bundled package {pkg}."""

import ctypes as _ctypes

# pythonfmu 0.7's binary re-executes this file on every fmi2Instantiate and releases a reference to
# this module's dict it never owned (see the FlexArmHorizontal script): the compensating reference.
_ctypes.pythonapi.Py_IncRef(_ctypes.py_object(globals()))

# pythonfmu's binary takes the class with "Fmi2Slave" deepest in its MRO (see FlexArmHorizontal's script).
try:
    from {pkg}.slave3d import FlexArm3DBase as Fmi2Slave  # noqa: E402
except ImportError as _exc:  # e.g. a host Python without numpy (see FlexArmHorizontal's script)
    import sys as _sys

    raise ImportError(f"{model} needs {{_exc.name or 'a module'}} in the Python that runs it ({{_sys.executable}}, "
                      f"Python {{_sys.version.split()[0]}}): install numpy there or set PYTHONPATH to an environment "
                      f"that has it ({{_exc}})") from _exc


class {model}(Fmi2Slave):
    """{model}: see {pkg}.slave3d.FlexArm3DBase."""
'''

def _modal_door() -> str:
    """The FMU's ``_modal.py``: this package's :mod:`fmu._modal` (the one list of the modal names the run-time
    code uses) with its imports pointed at the copy of ``modal`` bundled beside it."""
    text = (_HERE / "_modal.py").read_text(encoding="utf-8")
    body = text[text.index("from modal"):]
    body = re.sub(r"^from modal(\.| )", lambda m: "from .modal" + m.group(1), body, flags=re.M)
    return '"""Where the FMU\'s run-time code finds the analytic model: the copy bundled in this FMU."""\n\n' + body


def _modal_dir() -> Path:
    import modal

    return Path(modal.__file__).resolve().parent


def _stage(stage: Path, tag: str, params, model: str = "horizontal") -> tuple[Path, Path]:
    three_d = model == "3d"
    name_ = _v3.MODEL_NAME if three_d else _vars.MODEL_NAME
    pkg = f"flexarm_fmu_{tag}"
    pdir = stage / pkg
    pdir.mkdir()
    (pdir / "__init__.py").write_text(
        f'"""Run-time code of the {name_} FMU, build {tag} (generated by fmu.build)."""\n',
        encoding="utf-8")
    for name in (RUNTIME_MODULES_3D if three_d else RUNTIME_MODULES):
        shutil.copy2(_HERE / name, pdir / name)
    (pdir / "_modal.py").write_text(_modal_door(), encoding="utf-8")
    mdst = pdir / "modal"
    src = _modal_dir()
    shutil.copytree(src, mdst, ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "tests"))
    # the FMU's own table (the 3-D one in FlexArm3D, read by fmu.slave3d; fmu.slave reads it too but is unused there)
    table = (_v3 if three_d else _vars).variable_table(params)
    (pdir / "variables.json").write_text(json.dumps(_vars.table_to_dicts(table), indent=1), encoding="utf-8")
    (pdir / "build_info.json").write_text(json.dumps({"tag": tag, "package": pkg, "model": name_},
                                                     indent=1), encoding="utf-8")
    script = stage / f"{name_}_{tag}.py"
    script.write_text((_SCRIPT_3D if three_d else _SCRIPT).format(model=name_, tag=tag, pkg=pkg), encoding="utf-8")
    return script, pdir


def build_fmu(out_dir: str | os.PathLike = "out", *, params=None, tag: str | None = None,
              timeout: float = 300.0, model: str = "horizontal", guard: bool = True) -> Path:
    """Build ``FlexArmHorizontal.fmu`` (or, with ``model="3d"``, ``FlexArm3D.fmu``) into ``out_dir``.

    Parameters
    ----------
    out_dir : path-like, optional
        Destination folder (created if needed), default ``out``.
    params : ArmParameters or dict, optional
        Start values of the arm parameters (default: ``modal``'s "paper" preset).
    tag : str, optional
        Build tag used in the bundled names (default: a fresh random hex string); must be a
        valid Python identifier suffix.
    timeout : float, optional
        Seconds allowed for pythonfmu.
    model : {"horizontal", "3d"}, optional
        ``"horizontal"`` (default): FlexArmHorizontal (:mod:`fmu.slave`); ``"3d"``: FlexArm3D, both planes,
        three joints and gravity (:mod:`fmu.slave3d`).
    guard : bool, optional
        Install :mod:`fmu.guard` as the linux64 binary (default; needs Linux and gcc): fmi2Error from the
        call that receives a refused value, error messages whatever ``loggingOn`` says, no crash after
        fmi2Fatal or at a C host's exit. ``False`` ships pythonfmu's binary as it is.

    Returns
    -------
    pathlib.Path
        The FMU file.

    Raises
    ------
    ValueError
        For a bad tag or model.
    RuntimeError
        If pythonfmu fails (its output is in the message), or the guard cannot be compiled.

    Examples
    --------
    >>> build_fmu("out", model="2d")
    Traceback (most recent call last):
    ...
    ValueError: model = '2d' is not allowed: it must be one of ['horizontal', '3d']
    """
    if model not in MODELS:
        raise ValueError(f"model = {model!r} is not allowed: it must be one of {list(MODELS)}")
    tag = uuid.uuid4().hex[:12] if tag is None else str(tag)
    if not tag.isidentifier() and not ("x" + tag).isidentifier():
        raise ValueError(f"tag = {tag!r} is not allowed: it must be letters, digits and underscores")
    out = Path(out_dir).resolve()
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="flexarm_fmu_") as tmp:
        stage = Path(tmp)
        script, pdir = _stage(stage, tag, params, model)
        env = dict(os.environ)
        env.setdefault("OMP_NUM_THREADS", "1")
        env["PYTHONDONTWRITEBYTECODE"] = "1"
        cmd = [sys.executable, "-m", "pythonfmu", "build", "-f", str(script), "-d", str(out),
               "--handle-state", "--serialize-state", str(pdir)]
        proc = subprocess.run(cmd, cwd=stage, env=env, capture_output=True, text=True, timeout=timeout)
        if proc.returncode != 0:
            raise RuntimeError(f"pythonfmu build failed ({proc.returncode}):\n{proc.stdout}\n{proc.stderr}")
    fmu = out / MODELS[model][1]
    if not fmu.is_file():
        raise RuntimeError(f"pythonfmu reported success but {fmu} is missing:\n{proc.stdout}\n{proc.stderr}")
    if guard:
        from .guard import install_guard

        install_guard(fmu, MODELS[model][0])
    return fmu
