"""Build FlexArmHorizontalNative.fmu (and FlexArm3DNative.fmu, both also as FMI 3.0): the FMU's C sources, a model description and a
header generated from fmu.variables' (fmu.variables3d's) table, compiled with gcc through fmpy's CMake helper; no
Python inside the FMU.

The FMU ships its sources (``sources/``: the C files, the FMI 2.0 headers, the generated
``flexarm_model.h`` and a ``CMakeLists.txt``), so it can be compiled for another platform:
``cmake -S sources -B build && cmake --build build``, then copy the library into
``binaries/<platform>/`` (see ``sources/README.txt``).
"""

from __future__ import annotations

import datetime
import os
import shutil
import subprocess
import tempfile
import uuid
import zipfile
from pathlib import Path
from xml.etree.ElementTree import Element, SubElement, tostring

from .. import variables as _vars
from .. import variables3d as _v3

__all__ = [
    "MODEL_NAME",
    "FMU_FILENAME",
    "MODEL_NAME3",
    "FMU_FILENAME3",
    "C_SOURCES3",
    "model_description3",
    "build_description3",
    "MODEL_NAME_3D",
    "FMU_FILENAME_3D",
    "C_SOURCES_3D",
    "model_header_3d",
    "model_description_3d",
    "MODEL_NAME_3D3",
    "FMU_FILENAME_3D3",
    "C_SOURCES_3D3",
    "model_description3_3d",
    "C_SOURCES",
    "build_native_fmu",
    "build_and_validate",
    "stage_native_fmu",
    "compile_binary",
    "compile_win64",
    "cross_compiler",
    "fmu_platforms",
    "model_header",
    "model_description",
    "source_dir",
]

#: Model name and model identifier of the native FMU.
MODEL_NAME = f"{_vars.MODEL_NAME}Native"
#: File name of the built FMU.
FMU_FILENAME = f"{MODEL_NAME}.fmu"
#: Model name and model identifier of the FMI 3.0 variant (its own archive: one model description per FMU).
MODEL_NAME3 = f"{MODEL_NAME}3"
#: File name of the FMI 3.0 FMU.
FMU_FILENAME3 = f"{MODEL_NAME3}.fmu"
#: The C translation units, in compilation (and link) order: the FMI 2.0 unit last, so that the engine's and the
#: solver's code keep their place (and alignment) in the library whatever the FMI code's size (measured: placing
#: them 32 bytes off their old alignment cost 10 % of the warm theta3 ramp's step).
C_SOURCES = ("flexarm_engine.c", "flexarm_modal.c", "flexarm_api.c", "flexarm_vertical.c", "fmi2_flexarm.c")
#: The FMI 3.0 variant's translation units: fmi3_flexarm.c includes fmi2_flexarm.c (entry points renamed).
C_SOURCES3 = ("fmi3_flexarm.c", "flexarm_engine.c", "flexarm_modal.c", "flexarm_api.c", "flexarm_vertical.c")
#: Model name and model identifier of the native 3-D FMU (FlexArm3D's C port, FMI 2.0).
MODEL_NAME_3D = f"{_v3.MODEL_NAME}Native"
#: File name of the native 3-D FMU.
FMU_FILENAME_3D = f"{MODEL_NAME_3D}.fmu"
#: The 3-D FMU's translation units (fmi2_flexarm3d.c and flexarm_engine3d.c on the horizontal and vertical solvers and
#: the generic engine).
C_SOURCES_3D = ("flexarm_engine3d.c", "flexarm_engine.c", "flexarm_modal.c", "flexarm_api.c", "flexarm_vertical.c",
                "fmi2_flexarm3d.c")  # the FMI 2.0 unit last, as in C_SOURCES
#: Model name and model identifier of the native 3-D FMU's FMI 3.0 variant.
MODEL_NAME_3D3 = f"{MODEL_NAME_3D}3"
#: File name of the native 3-D FMI 3.0 FMU.
FMU_FILENAME_3D3 = f"{MODEL_NAME_3D3}.fmu"
#: Its translation units: fmi3_flexarm3d.c includes fmi2_flexarm3d.c (entry points renamed) and fmi3_layer.h.
C_SOURCES_3D3 = ("fmi3_flexarm3d.c",) + C_SOURCES_3D[:-1]
#: A C++ unit with no code, listed in ``SourceFiles`` after the C sources (not in ``C_SOURCES``): importers that
#: build the FMU from its model description (``fmpy compile``: fmpy's CMakeLists takes no link options and
#: links no libm) then link with the C++ driver, which links libm, so the library depends on libm itself.
LINK_SOURCE = "flexarm_link_libm.cpp"
_LINK_SOURCE_TEXT = """\
/* No code. Listed last in the model description's SourceFiles so that a build from that list (fmpy compile:
   its CMakeLists links no libm and takes no link options from the FMU) links with the C++ driver, which links
   libm: the library then depends on libm itself and loads in a host that does not have libm (otherwise:
   "undefined symbol: sincos"). Valid C and C++; sources/CMakeLists.txt does not need it. */
"""
#: Headers of this package shipped with the sources (fmi2_layer.h: the FMI 2.0 layer that fmi2_flexarm.c and
#: fmi2_flexarm3d.c include).
C_HEADERS = ("fmi2_layer.h", "flexarm_modal.h", "flexarm_engine.h", "flexarm_api.h", "flexarm_linalg.h",
             "flexarm_vertical.h")
#: Headers of the 3-D FMU.
C_HEADERS_3D = C_HEADERS + ("flexarm_engine3d.h",)
#: The FMI 3.0 variants' shared headers: the fmi2* -> fa2_* renames and the FMI 3.0 layer on the fa2_* functions.
C_HEADERS_FMI3 = ("fmi3_rename.h", "fmi3_layer.h")
#: The FMI 2.0 headers, copied from fmpy's c-code folder (2-clause BSD, Modelica Association).
FMI_HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")
#: The FMI 3.0 headers (the FMI 3.0 variant needs both sets).
FMI3_HEADERS = ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h")
#: Variable names that fmi2_flexarm.c implements; the table must have exactly these.
IMPLEMENTED = frozenset(
    _vars.INPUTS + _vars.OUTPUTS + _vars.ARM_PARAMETER_FIELDS
    + ("joint", "K1", "n_modes", "damping_ratio", "gauge_x2", "gauge_r2", "gauge_x3", "gauge_r3", "gauge_x2_shear",
       "gauge_r2_shear", "static_correction", "torsion", "root_twist", "config_grid_step", "energy",
       "joint1_motion", "gravity", "g"))
#: Variable names that fmi2_flexarm3d.c implements; the 3-D table must have exactly these.
IMPLEMENTED_3D = frozenset(
    _v3.INPUTS + _v3.OUTPUTS + _v3.ARM_PARAMETER_FIELDS
    + ("joint1", "K1", "joint2", "K2", "joint3", "K3", "joint_motion", "gravity", "g", "gravity_stiffness", "n_modes", "n_modes_vertical",
       "damping_ratio", "gauge_x2", "gauge_r2", "gauge_x3", "gauge_r3", "gauge_x2_shear", "gauge_r2_shear",
       "static_correction", "torsion", "tip_second_order", "config_grid_step", "energy"))
#: The seven modal outputs (modal.response.OUTPUT_NAMES), which the C code writes as one consecutive block.
MODAL_OUTPUTS = ("tip_deflection", "theta1_elastic", "strain_link2", "strain_link3", "shear_strain_link2",
                 "joint1_reaction_torque", "tip_deflection_elastic")

_HERE = Path(__file__).resolve().parent
_TYPES = {"Real": "FA_T_REAL", "Integer": "FA_T_INTEGER", "Boolean": "FA_T_BOOLEAN"}
_CAUSALITY = {"input": "FA_C_INPUT", "output": "FA_C_OUTPUT", "parameter": "FA_C_PARAMETER", "local": "FA_C_LOCAL"}

_CMAKELISTS = """\
# Builds the FlexArmHorizontalNative FMU's shared library from these sources (C99, libm only).
cmake_minimum_required(VERSION 3.10)
project(FlexArmHorizontalNative C)
add_library(FlexArmHorizontalNative SHARED {sources})
set_target_properties(FlexArmHorizontalNative PROPERTIES PREFIX "" C_STANDARD 99 C_VISIBILITY_PRESET hidden)
target_include_directories(FlexArmHorizontalNative PRIVATE ${{CMAKE_CURRENT_SOURCE_DIR}})
if(NOT WIN32)
  target_link_libraries(FlexArmHorizontalNative PRIVATE m)
endif()
"""

_README = """\
FlexArmHorizontalNative: sources of the FMU's binary (C99, no dependency but libm).

Build for your platform and put the library where FMI 2.0 expects it:

    cmake -S sources -B build -DCMAKE_BUILD_TYPE=Release
    cmake --build build --config Release
    # Linux:   build/FlexArmHorizontalNative.so   -> binaries/linux64/
    # Windows: build/Release/FlexArmHorizontalNative.dll -> binaries/win64/
    # macOS:   build/FlexArmHorizontalNative.dylib (rename to .dylib) -> binaries/darwin64/

or with gcc directly:

    gcc -O2 -std=c99 -shared -fPIC -fvisibility=hidden -Isources sources/*.c -lm -o FlexArmHorizontalNative.so

fmpy can do the same: `fmpy compile FlexArmHorizontalNative.fmu` (or
fmpy.build.build_platform_binary(<extracted FMU folder>)) reads the file list from the model
description's SourceFiles: the C files and flexarm_link_libm.cpp, a C++ unit without code
that makes CMake link with the C++ driver, which links libm (fmpy's CMakeLists links no libm
and takes no link options from the FMU). It needs a C++ compiler, as fmpy's CMakeLists does anyway. flexarm_model.h is generated from the model's variable table and holds the GUID
of this build: a binary only loads with the modelDescription.xml of the same build.
"""


def source_dir() -> Path:
    """Folder of the C sources in this package."""
    return _HERE / "src"


def _fmpy_c_code() -> Path:
    import fmpy

    return Path(fmpy.__file__).resolve().parent / "c-code"


def _check_table(table) -> None:
    names = [v.name for v in table]
    if len(set(names)) != len(names):
        raise ValueError("the variable table has duplicate names")
    if set(names) != IMPLEMENTED:
        missing, extra = sorted(IMPLEMENTED - set(names)), sorted(set(names) - IMPLEMENTED)
        raise ValueError(f"the variable table (fmu/variables.py) no longer matches the native FMU's C code: missing "
                         f"{missing}, new {extra}; update fmu/native/src/fmi2_flexarm.c and IMPLEMENTED")
    idx = {n: k for k, n in enumerate(names)}
    if [idx[n] for n in MODAL_OUTPUTS] != list(range(idx[MODAL_OUTPUTS[0]], idx[MODAL_OUTPUTS[0]] + len(MODAL_OUTPUTS))):
        raise ValueError(f"the outputs {MODAL_OUTPUTS} must have consecutive value references")
    outs = [idx[n] for n in _vars.OUTPUTS]
    last = _vars.OUTPUTS[-1]
    if outs != list(range(idx["tip_deflection"], idx[last] + 1)):
        raise ValueError(f"the outputs must have consecutive value references from tip_deflection to {last}")
    freqs = [idx[f"f{k}"] for k in range(1, _vars.MAX_MODES + 1)]
    if freqs != list(range(freqs[0], freqs[0] + _vars.MAX_MODES)):
        raise ValueError(f"the outputs f1..f{_vars.MAX_MODES} must have consecutive value references")


def _c_double(x) -> str:
    x = float(x)
    if x != x or x in (float("inf"), float("-inf")):
        raise ValueError(f"a table value {x!r} cannot be a C constant")
    return repr(x)


def _c_string(s: str | None) -> str:
    if s is None:
        return '""'
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def model_header(table, guid: str, model_name: str = MODEL_NAME) -> str:
    """Text of ``flexarm_model.h``: the GUID, the variable table and one ``FA_VR_<name>`` per variable."""
    _check_table(table)
    return _header_text(table, guid, model_name, "fmu/variables.py", _vars.OUTPUTS[-1],
                        f"#define FA_N_FREQS {_vars.MAX_MODES} /* outputs f1..f{_vars.MAX_MODES}, consecutive */")


def _check_table_3d(table) -> None:
    names = [v.name for v in table]
    if len(set(names)) != len(names):
        raise ValueError("the variable table has duplicate names")
    if set(names) != IMPLEMENTED_3D:
        missing, extra = sorted(IMPLEMENTED_3D - set(names)), sorted(set(names) - IMPLEMENTED_3D)
        raise ValueError(f"the variable table (fmu/variables3d.py) no longer matches the native 3-D FMU's C code: "
                         f"missing {missing}, new {extra}; update fmu/native/src/fmi2_flexarm3d.c and IMPLEMENTED_3D")
    idx = {n: k for k, n in enumerate(names)}
    outs = [idx[n] for n in _v3.OUTPUTS]
    if outs != list(range(outs[0], outs[0] + len(outs))) or names[outs[0]] != "tip_x":
        raise ValueError("the outputs must have consecutive value references from tip_x (OUTPUTS_3D, f1.., fv..)")
    inputs = [idx[n] for n in _v3.INPUTS]
    if inputs != list(range(len(inputs))):
        raise ValueError("the inputs must come first, in fmu.variables3d.INPUTS' order")


def model_header_3d(table, guid: str, model_name: str = MODEL_NAME_3D) -> str:
    """Text of the 3-D FMU's ``flexarm_model.h`` (from :func:`fmu.variables3d.variable_table`)."""
    _check_table_3d(table)
    return _header_text(table, guid, model_name, "fmu/variables3d.py", _v3.OUTPUTS[-1],
                        f"#define FA_N_FREQS {2 * _v3.MAX_MODES} /* outputs f1..f{_v3.MAX_MODES}, "
                        f"fv1..fv{_v3.MAX_MODES}, consecutive */")


def _header_text(table, guid: str, model_name: str, source: str, last_output: str, freqs: str) -> str:
    lines = [
        f"/* Generated by fmu/native/build.py from {source}: this build's GUID and variable table. Do not edit. */",
        "#ifndef FLEXARM_MODEL_H",
        "#define FLEXARM_MODEL_H",
        "",
        f'#define FA_MODEL_IDENTIFIER "{model_name}"',
        f'#define FA_GUID "{guid}"',
        f"#define FA_N_VARS {len(table)}",
        "#define FA_T_REAL 0",
        "#define FA_T_INTEGER 1",
        "#define FA_T_BOOLEAN 2",
        "#define FA_C_INPUT 0",
        "#define FA_C_OUTPUT 1",
        "#define FA_C_PARAMETER 2",
        "#define FA_C_LOCAL 3",
        "",
        "typedef struct {",
        "    const char *name;",
        "    int type, causality;",
        "    double start;",
        "    int has_min;",
        "    double min;",
        "    int has_max;",
        "    double max;",
        "    const char *unit;",
        "} fa_variable;",
        "",
    ]
    for k, v in enumerate(table):
        lines.append(f"#define FA_VR_{v.name} {k}")
    lines.append(f"#define FA_VR_LAST_OUTPUT FA_VR_{last_output}")
    lines.append(freqs)
    lines += ["", "static const fa_variable FA_VARIABLES[FA_N_VARS] = {"]
    for v in table:
        if v.start is None:
            start = "0.0"
        elif isinstance(v.start, bool):
            start = "1.0" if v.start else "0.0"
        else:
            start = _c_double(v.start)
        lo = (1, _c_double(v.min)) if v.min is not None else (0, "0.0")
        hi = (1, _c_double(v.max)) if v.max is not None else (0, "0.0")
        lines.append(f"    {{{_c_string(v.name)}, {_TYPES[v.type]}, {_CAUSALITY[v.causality]}, {start}, {lo[0]}, {lo[1]}, "
                     f"{hi[0]}, {hi[1]}, {_c_string(v.unit)}}},")
    lines += ["};", "", "#endif", ""]
    return "\n".join(lines)


def _fmt_start(v) -> str:
    if isinstance(v.start, bool):
        return "true" if v.start else "false"
    if v.type == "Integer":
        return str(int(v.start))
    return repr(float(v.start))


def model_description(table, guid: str) -> bytes:
    """``modelDescription.xml`` of the native FMU, with units, bounds and initial unknowns from the table."""
    _check_table(table)
    return _description(table, guid, MODEL_NAME,
                        "Horizontal (out-of-plane) bending-torsion vibration of a two-link flexible arm: exact "
                        "system modes, exact modal steps, static correction, modes following theta2/theta3 "
                        "(native C, no Python at run time)", C_SOURCES, True)


def model_description_3d(table, guid: str) -> bytes:
    """``modelDescription.xml`` of the native 3-D FMU (FMI 2.0), from :func:`fmu.variables3d.variable_table`."""
    _check_table_3d(table)
    return _description(table, guid, MODEL_NAME_3D,
                        "3-D vibration of a two-link flexible arm: horizontal (bending-torsion) and vertical "
                        "(in-plane) exact system modes, coupled by joint 1's rotation; three joints, joint motion, "
                        "gravity (native C, no Python at run time)", C_SOURCES_3D, False)


def _description(table, guid: str, model_name: str, description: str, sources, interpolate: bool) -> bytes:
    now = datetime.datetime.now(datetime.timezone.utc).replace(microsecond=0).isoformat().replace("+00:00", "Z")
    root = Element("fmiModelDescription", {
        "fmiVersion": "2.0",
        "modelName": model_name,
        "guid": guid,
        "description": description,
        "author": "flexarm",
        "version": "0.1.0",
        "license": "MIT",
        "generationTool": "flexarm fmu.native.build",
        "generationDateAndTime": now,
        "variableNamingConvention": "structured",
        "numberOfEventIndicators": "0",
    })
    cs = SubElement(root, "CoSimulation", {
        "modelIdentifier": model_name,
        "needsExecutionTool": "false",
        "canHandleVariableCommunicationStepSize": "true",
        # the horizontal FMU: fmi2SetRealInputDerivatives on theta1 (rate, acceleration)
        "canInterpolateInputs": "true" if interpolate else "false",
        "maxOutputDerivativeOrder": "0",
        "canRunAsynchronuously": "false",
        "canBeInstantiatedOnlyOncePerProcess": "false",
        "canNotUseMemoryManagementFunctions": "true",
        "canGetAndSetFMUstate": "true",
        "canSerializeFMUstate": "true",
        "providesDirectionalDerivative": "false",
    })
    files = SubElement(cs, "SourceFiles")
    for name in tuple(sources) + (LINK_SOURCE,):
        SubElement(files, "File", name=name)
    cats = SubElement(root, "LogCategories")
    for name, desc in (("logStatusWarning", "Log messages with fmi2Warning status."),
                       ("logStatusDiscard", "Log messages with fmi2Discard status."),
                       ("logStatusError", "Log messages with fmi2Error status."),
                       ("logStatusFatal", "Log messages with fmi2Fatal status."),
                       ("logAll", "Log all messages.")):
        SubElement(cats, "Category", name=name, description=desc)
    SubElement(root, "DefaultExperiment", startTime="0.0", stopTime="2.0", stepSize="0.001")
    mv = SubElement(root, "ModelVariables")
    for k, v in enumerate(table):
        attrs = {"name": v.name, "valueReference": str(k), "causality": v.causality, "variability": v.variability}
        if v.initial:
            attrs["initial"] = v.initial
        sv = SubElement(mv, "ScalarVariable", attrs)
        typed = SubElement(sv, v.type)
        if v.start is not None and v.initial != "calculated":
            typed.set("start", _fmt_start(v))
    ms = SubElement(root, "ModelStructure")
    outs = SubElement(ms, "Outputs")
    for k, v in enumerate(table):
        if v.causality == "output":
            SubElement(outs, "Unknown", index=str(k + 1))
    _vars.annotate_model_description(root, table)
    _indent(root)
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + tostring(root, encoding="utf-8")


_TYPES3 = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean"}
_LOG_CATEGORIES = (("logStatusWarning", "Log messages with status Warning."),
                   ("logStatusDiscard", "Log messages with status Discard."),
                   ("logStatusError", "Log messages with status Error."),
                   ("logStatusFatal", "Log messages with status Fatal."),
                   ("logAll", "Log all messages."))


def model_description3(table, token: str) -> bytes:
    """``modelDescription.xml`` of the FMI 3.0 variant: the same table as :func:`model_description` (value
    references 0..n-1 in table order, Real -> Float64, Integer -> Int32), the independent variable ``time``
    (value reference n), units, bounds, ModelStructure Outputs and InitialUnknowns."""
    _check_table(table)
    return _description3(table, token, MODEL_NAME3,
                         "Horizontal (out-of-plane) bending-torsion vibration of a two-link flexible arm: exact "
                         "system modes, exact modal steps, static correction, modes following theta2/theta3 "
                         "(native C, FMI 3.0, no Python at run time)")


def model_description3_3d(table, token: str) -> bytes:
    """``modelDescription.xml`` of the native 3-D FMU's FMI 3.0 variant (``FlexArm3DNative3``), from
    :func:`fmu.variables3d.variable_table` as :func:`model_description3` is from the horizontal table."""
    _check_table_3d(table)
    return _description3(table, token, MODEL_NAME_3D3,
                         "3-D vibration of a two-link flexible arm: horizontal (bending-torsion) and vertical "
                         "(in-plane) exact system modes, coupled by joint 1's rotation; three joints, joint motion, "
                         "gravity (native C, FMI 3.0, no Python at run time)")


def _description3(table, token: str, model_name: str, description: str) -> bytes:
    now = datetime.datetime.now(datetime.timezone.utc).replace(microsecond=0).isoformat().replace("+00:00", "Z")
    root = Element("fmiModelDescription", {
        "fmiVersion": "3.0",
        "modelName": model_name,
        "instantiationToken": token,
        "description": description,
        "author": "flexarm",
        "version": "0.1.0",
        "license": "MIT",
        "generationTool": "flexarm fmu.native.build",
        "generationDateAndTime": now,
        "variableNamingConvention": "structured",
    })
    SubElement(root, "CoSimulation", {
        "modelIdentifier": model_name,
        "needsExecutionTool": "false",
        "canBeInstantiatedOnlyOncePerProcess": "false",
        "canGetAndSetFMUState": "true",
        "canSerializeFMUState": "true",
        "providesDirectionalDerivatives": "false",
        "providesAdjointDerivatives": "false",
        "providesPerElementDependencies": "false",
        "canHandleVariableCommunicationStepSize": "true",
        "maxOutputDerivativeOrder": "0",
        "providesIntermediateUpdate": "false",
        "mightReturnEarlyFromDoStep": "false",
        "canReturnEarlyAfterIntermediateUpdate": "false",
        "hasEventMode": "false",
        "providesEvaluateDiscreteStates": "false",
    })
    units = SubElement(root, "UnitDefinitions")
    for name in sorted({v.unit for v in table if v.unit is not None} | {"s"}):
        u = SubElement(units, "Unit", name=name)
        SubElement(u, "BaseUnit", {k: str(e) for k, e in _vars._UNITS.get(name, {"s": 1}).items()})
        for dname, factor in _vars._DISPLAY_UNITS.get(name, ()):
            SubElement(u, "DisplayUnit", name=dname, factor=_vars._fmt(factor))
    cats = SubElement(root, "LogCategories")
    for name, desc in _LOG_CATEGORIES:
        SubElement(cats, "Category", name=name, description=desc)
    SubElement(root, "DefaultExperiment", startTime="0.0", stopTime="2.0", stepSize="0.001")
    mv = SubElement(root, "ModelVariables")
    SubElement(mv, "Float64", name="time", valueReference=str(len(table)), causality="independent",
               variability="continuous", description="Simulation time", unit="s")
    for k, v in enumerate(table):
        attrs = {"name": v.name, "valueReference": str(k), "description": v.description, "causality": v.causality,
                 "variability": v.variability}
        if v.initial:
            attrs["initial"] = v.initial
        if v.unit is not None:
            attrs["unit"] = v.unit
        if v.min is not None:
            attrs["min"] = _vars._fmt(v.min) if v.type == "Real" else str(int(v.min))
        if v.max is not None:
            attrs["max"] = _vars._fmt(v.max) if v.type == "Real" else str(int(v.max))
        if v.start is not None and v.initial != "calculated":
            attrs["start"] = _vars._fmt(v.start) if v.type == "Real" else _fmt_start(v)
        SubElement(mv, _TYPES3[v.type], attrs)
    ms = SubElement(root, "ModelStructure")
    for k, v in enumerate(table):
        if v.causality == "output":
            SubElement(ms, "Output", valueReference=str(k))
    for k, v in enumerate(table):
        if v.causality == "output":
            SubElement(ms, "InitialUnknown", valueReference=str(k))
    _indent(root)
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + tostring(root, encoding="utf-8")


def build_description3(model: str = "horizontal") -> bytes:
    """``sources/buildDescription.xml`` of an FMI 3.0 variant (where FMI 3.0 lists the source files);
    ``model="3d"``: FlexArm3DNative3's."""
    name_, sources = (MODEL_NAME_3D3, C_SOURCES_3D3) if model == "3d" else (MODEL_NAME3, C_SOURCES3)
    root = Element("fmiBuildDescription", fmiVersion="3.0")
    cfg = SubElement(root, "BuildConfiguration", modelIdentifier=name_)
    files = SubElement(cfg, "SourceFileSet")
    for name in sources + (LINK_SOURCE,):
        SubElement(files, "SourceFile", name=name)
    _indent(root)
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + tostring(root, encoding="utf-8")


def _indent(elem, level: int = 0) -> None:
    pad = "\n" + "  " * level
    if len(elem):
        if not (elem.text or "").strip():
            elem.text = pad + "  "
        for child in elem:
            _indent(child, level + 1)
        if not (child.tail or "").strip():
            child.tail = pad
    if level and not (elem.tail or "").strip():
        elem.tail = pad


def stage_native_fmu(unzipdir: str | os.PathLike, *, params=None, guid: str | None = None,
                     fmi_version: int = 2, model: str = "horizontal") -> Path:
    """Write the FMU's folder tree (model description and ``sources/``) into ``unzipdir``, without binaries.

    Parameters
    ----------
    unzipdir : path-like
        An empty or new folder.
    params : ArmParameters or dict, optional
        Start values of the arm parameters (default: ``modal``'s "paper" preset).
    guid : str, optional
        The build's GUID (FMI 3.0: instantiation token; default: a new one).
    fmi_version : {2, 3}
        FMI 2.0 (``FlexArmHorizontalNative``) or the FMI 3.0 variant (``FlexArmHorizontalNative3``).
    model : {"horizontal", "3d"}
        ``"3d"``: ``FlexArm3DNative`` (FMI 2.0) or ``FlexArm3DNative3`` (FMI 3.0), from :mod:`fmu.variables3d`'s
        table.

    Returns
    -------
    pathlib.Path
        ``unzipdir``.
    """
    root = Path(unzipdir)
    guid = guid or "{" + str(uuid.uuid4()) + "}"
    if fmi_version not in (2, 3):
        raise ValueError(f"fmi_version = {fmi_version!r} is not supported: it must be 2 or 3")
    if model not in ("horizontal", "3d"):
        raise ValueError(f"model = {model!r} is not supported: it must be 'horizontal' or '3d'")
    if model == "3d":
        return _stage_3d(root, params, guid, fmi_version == 3)
    table = _vars.variable_table(params)
    src = root / "sources"
    src.mkdir(parents=True, exist_ok=True)
    three = fmi_version == 3
    name_, sources = (MODEL_NAME3, C_SOURCES3) if three else (MODEL_NAME, C_SOURCES)
    for name in sorted(set(C_SOURCES + sources + C_HEADERS + (C_HEADERS_FMI3 if three else ()))):
        shutil.copy2(source_dir() / name, src / name)
    for name in FMI_HEADERS + (FMI3_HEADERS if three else ()):
        shutil.copy2(_fmpy_c_code() / name, src / name)
    (src / "flexarm_model.h").write_text(model_header(table, guid, name_), encoding="utf-8")
    (src / LINK_SOURCE).write_text(_LINK_SOURCE_TEXT, encoding="utf-8")
    cmake = _CMAKELISTS.format(sources=" ".join(sources)).replace(MODEL_NAME, name_)
    (src / "CMakeLists.txt").write_text(cmake, encoding="utf-8")
    readme = _README
    if three:
        readme = (readme.replace(MODEL_NAME, name_).replace("FMI 2.0", "FMI 3.0")
                  .replace("binaries/linux64/", "binaries/x86_64-linux/")
                  .replace("binaries/win64/", "binaries/x86_64-windows/")
                  .replace("binaries/darwin64/", "binaries/x86_64-darwin/ or aarch64-darwin/")
                  .replace("the model\ndescription's SourceFiles", "sources/buildDescription.xml")
                  .replace("fmi2_flexarm.c", "fmi3_flexarm.c (it includes fmi2_flexarm.c)")
                  .replace("sources/*.c", " ".join(f"sources/{n}" for n in sources))
                  .replace("modelDescription.xml of the same build", "modelDescription.xml of the same build "
                           "(instantiationToken)"))
        (src / "buildDescription.xml").write_bytes(build_description3())
        (root / "modelDescription.xml").write_bytes(model_description3(table, guid))
    else:
        (root / "modelDescription.xml").write_bytes(model_description(table, guid))
    (src / "README.txt").write_text(readme, encoding="utf-8")
    return root


def _stage_3d(root: Path, params, guid: str, three: bool) -> Path:
    table = _v3.variable_table(params)
    src = root / "sources"
    src.mkdir(parents=True, exist_ok=True)
    name_, sources = (MODEL_NAME_3D3, C_SOURCES_3D3) if three else (MODEL_NAME_3D, C_SOURCES_3D)
    for name in sorted(set(C_SOURCES_3D + sources + C_HEADERS_3D + (C_HEADERS_FMI3 if three else ()))):
        shutil.copy2(source_dir() / name, src / name)
    for name in FMI_HEADERS + (FMI3_HEADERS if three else ()):
        shutil.copy2(_fmpy_c_code() / name, src / name)
    (src / "flexarm_model.h").write_text(model_header_3d(table, guid, name_), encoding="utf-8")
    (src / LINK_SOURCE).write_text(_LINK_SOURCE_TEXT, encoding="utf-8")
    cmake = _CMAKELISTS.format(sources=" ".join(sources)).replace(MODEL_NAME, name_)
    (src / "CMakeLists.txt").write_text(cmake, encoding="utf-8")
    readme = _README.replace(MODEL_NAME, name_).replace("sources/*.c", " ".join(f"sources/{n}" for n in sources))
    if three:
        readme = (readme.replace("FMI 2.0", "FMI 3.0")
                  .replace("binaries/linux64/", "binaries/x86_64-linux/")
                  .replace("binaries/win64/", "binaries/x86_64-windows/")
                  .replace("binaries/darwin64/", "binaries/x86_64-darwin/ or aarch64-darwin/")
                  .replace("the model\ndescription's SourceFiles", "sources/buildDescription.xml")
                  .replace("modelDescription.xml of the same build", "modelDescription.xml of the same build "
                           "(instantiationToken)"))
        (src / "buildDescription.xml").write_bytes(build_description3("3d"))
        (root / "modelDescription.xml").write_bytes(model_description3_3d(table, guid))
    else:
        (root / "modelDescription.xml").write_bytes(model_description_3d(table, guid))
    (src / "README.txt").write_text(readme, encoding="utf-8")
    return root


def _staged_model(unzipdir: Path) -> tuple[str, tuple[str, ...], bool]:
    """(model identifier, C sources, FMI 3.0?) of a staged FMU folder."""
    src = unzipdir / "sources"
    if (src / "fmi3_flexarm3d.c").is_file():
        return MODEL_NAME_3D3, C_SOURCES_3D3, True
    if (src / "fmi2_flexarm3d.c").is_file():
        return MODEL_NAME_3D, C_SOURCES_3D, False
    if (src / "buildDescription.xml").is_file():
        return MODEL_NAME3, C_SOURCES3, True
    return MODEL_NAME, C_SOURCES, False


def compile_binary(unzipdir: str | os.PathLike, *, build_dir: str | os.PathLike | None = None,
                   timeout: float = 300.0) -> Path:
    """Compile the staged sources into ``binaries/<platform>/`` with fmpy's CMake helper (gcc here).

    Returns
    -------
    pathlib.Path
        The shared library.

    Raises
    ------
    RuntimeError
        If CMake or the compiler fails (their output is in the message).
    """
    import fmpy
    from fmpy.build import create_cmake_settings

    unzipdir = Path(unzipdir)
    with tempfile.TemporaryDirectory(prefix="flexarm_native_build_") as tmp:
        bdir = Path(build_dir) if build_dir is not None else Path(tmp)
        bdir.mkdir(parents=True, exist_ok=True)
        options = {}
        if fmpy.system != "windows":
            options["CMAKE_C_STANDARD_LIBRARIES"] = "-lm"  # fmpy's CMakeLists does not link libm
            options["CMAKE_C_FLAGS"] = "-std=c99 -fvisibility=hidden"  # export only fmi2* and flexarm_*
        create_cmake_settings(unzipdir, bdir, configuration="Release", cmake_options=options)
        source = _fmpy_c_code().as_posix()
        for cmd in (["cmake", "-S", source, "-B", str(bdir)],
                    ["cmake", "--build", str(bdir), "--target", "install", "--config", "Release"]):
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
            if proc.returncode != 0:
                raise RuntimeError(f"{' '.join(cmd)} failed ({proc.returncode}):\n{proc.stdout}\n{proc.stderr}")
    suffix = {"linux": ".so", "darwin": ".dylib", "windows": ".dll"}[fmpy.system]
    name, _, three = _staged_model(unzipdir)
    lib = unzipdir / "binaries" / (fmpy.platform_tuple if three else fmpy.platform) / f"{name}{suffix}"
    if not lib.is_file():
        raise RuntimeError(f"the build reported success but {lib} is missing")
    return lib


#: Debian's mingw-w64 cross compiler (package gcc-mingw-w64-x86-64) for the win64 binary.
MINGW_CC = "x86_64-w64-mingw32-gcc"


def cross_compiler() -> str | None:
    """Path of the mingw-w64 cross compiler, or None when it is not installed."""
    return shutil.which(MINGW_CC)


def compile_win64(unzipdir: str | os.PathLike, *, timeout: float = 300.0) -> Path:
    """Cross-compile the staged sources into ``binaries/win64/<model>.dll`` with mingw-w64.

    libgcc is linked statically and printf/strtod are mingw's C99 ones (``__USE_MINGW_ANSI_STDIO``,
    also static), so the DLL imports only KERNEL32.dll and msvcrt.dll, present on every Windows.

    Raises
    ------
    RuntimeError
        If the cross compiler is missing or fails.
    """
    cc = cross_compiler()
    if cc is None:
        raise RuntimeError(f"{MINGW_CC} not found: install Debian's gcc-mingw-w64-x86-64 to build the win64 binary")
    unzipdir = Path(unzipdir)
    src = unzipdir / "sources"
    name, sources, three = _staged_model(unzipdir)
    out = unzipdir / "binaries" / ("x86_64-windows" if three else "win64") / f"{name}.dll"
    out.parent.mkdir(parents=True, exist_ok=True)
    cmd = [cc, "-O2", "-std=c99", "-shared", "-static-libgcc", "-D__USE_MINGW_ANSI_STDIO=1", "-I", str(src),
           *[str(src / n) for n in sources], "-o", str(out), "-Wl,--no-insert-timestamp"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    if proc.returncode != 0 or not out.is_file():
        raise RuntimeError(f"{' '.join(cmd)} failed ({proc.returncode}):\n{proc.stdout}\n{proc.stderr}")
    return out


def fmu_platforms(fmu: str | os.PathLike) -> list[str]:
    """The platforms an FMU has binaries for (the folders under ``binaries/``)."""
    with zipfile.ZipFile(fmu) as zf:
        return sorted({n.split("/")[1] for n in zf.namelist() if n.startswith("binaries/") and n.count("/") >= 2
                       and not n.endswith("/")})


def _zip(unzipdir: Path, fmu: Path) -> None:
    tmp = fmu.with_name(fmu.name + ".part")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zf:
        for path in sorted(unzipdir.rglob("*")):
            if path.is_file():
                zf.write(path, path.relative_to(unzipdir).as_posix())
    os.replace(tmp, fmu)


def build_native_fmu(out_dir: str | os.PathLike = "out", *, params=None, guid: str | None = None,
                     win64: bool | None = None, fmi_version: int = 2, model: str = "horizontal") -> Path:
    """Build ``FlexArmHorizontalNative.fmu`` into ``out_dir``: compiled C, no Python at run time.

    Parameters
    ----------
    out_dir : path-like, optional
        Destination folder (created if needed), default ``out``.
    params : ArmParameters or dict, optional
        Start values of the arm parameters (default: ``modal``'s "paper" preset); all
        parameters stay settable in the FMU.
    guid : str, optional
        GUID of the build (default: a new one).
    win64 : bool, optional
        Add ``binaries/win64`` (cross-compiled with mingw-w64). Default: when the cross compiler
        is installed. True without the compiler raises.
    fmi_version : {2, 3}
        2: ``FlexArmHorizontalNative.fmu`` (FMI 2.0); 3: ``FlexArmHorizontalNative3.fmu`` (FMI 3.0, binaries in
        ``x86_64-linux`` / ``x86_64-windows``).
    model : {"horizontal", "3d"}
        ``"3d"``: ``FlexArm3DNative.fmu`` (the C port of the pythonfmu FlexArm3D; with ``fmi_version=3``
        ``FlexArm3DNative3.fmu``).

    Returns
    -------
    pathlib.Path
        The FMU file.

    Raises
    ------
    RuntimeError
        If compiling fails.
    ValueError
        If the variable table no longer matches the C code.
    """
    out = Path(out_dir).resolve()
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="flexarm_native_fmu_") as tmp:
        unzipdir = stage_native_fmu(Path(tmp) / "fmu", params=params, guid=guid, fmi_version=fmi_version,
                                    model=model)
        compile_binary(unzipdir)
        if win64 or (win64 is None and cross_compiler() is not None):
            compile_win64(unzipdir)
        if model == "3d":
            fmu = out / (FMU_FILENAME_3D3 if fmi_version == 3 else FMU_FILENAME_3D)
        else:
            fmu = out / (FMU_FILENAME3 if fmi_version == 3 else FMU_FILENAME)
        _zip(unzipdir, fmu)
    return fmu


def build_and_validate(out_dir: str | os.PathLike = "out", fmi_version: int = 2, model: str = "horizontal") -> int:
    """What ``flexarm build-fmu --native [--fmi 3] [--model 3d]`` does: build, validate with fmpy, print; 0 on
    success."""
    import sys

    from fmpy.validation import validate_fmu

    path = build_native_fmu(out_dir, fmi_version=fmi_version, model=model)
    problems = validate_fmu(str(path))
    print(f"built {path} (binaries: {', '.join(fmu_platforms(path))}; sources/ for any other platform)")
    if cross_compiler() is None:
        print(f"  no win64 binary: {MINGW_CC} is not installed (Debian: gcc-mingw-w64-x86-64)", file=sys.stderr)
    for p in problems:
        print(f"  fmpy validation: {p}", file=sys.stderr)
    return 1 if problems else 0


def main(argv=None) -> int:
    """``python -m fmu.native [-o DIR]``."""
    import argparse

    ap = argparse.ArgumentParser(description=f"build {FMU_FILENAME} (compiled C, no Python at run time)")
    ap.add_argument("-o", "--out", default="out", help=f"folder for {FMU_FILENAME} (default: out)")
    ap.add_argument("--fmi", type=int, choices=(2, 3), default=2,
                    help=f"FMI version: 2 ({FMU_FILENAME}) or 3 ({FMU_FILENAME3}); default 2")
    a = ap.parse_args(argv)
    return build_and_validate(a.out, a.fmi)
