"""fmu/README.md stays true: its variable table is the FMU's, its fmpy snippet runs; module hygiene."""

import importlib
import inspect
import re
from pathlib import Path

import pytest

from fmu.driver import built_fmu
from fmu.variables import markdown_table, variable_table

README = Path(__file__).resolve().parent.parent / "fmu" / "README.md"
MODULES = ["fmu.engine", "fmu.variables", "fmu.slave", "fmu.build", "fmu.driver", "fmu.reference", "fmu.cli",
           "fmu._modal", "fmu.engine3d", "fmu.variables3d", "fmu.slave3d", "fmu.demo3d", "modal.arm3d",
           "modal.interplane", "modal.vertical_loads", "modal.preloaded", "modal.gravity", "fe_reference.arm3d",
           "fe_reference.gravity", "fe_reference.harmonic", "flexarm.studies", "modal.gravity_statics",
           "modal.vertical_sag", "fmu.guard", "flexarm.validation"]


def test_readme_variable_table_is_the_fmus():
    assert markdown_table(variable_table()) in README.read_text()


def test_readme_fmpy_snippet_runs():
    text = README.read_text()
    code = re.search(r"## Use from fmpy\s+```python\n(.*?)```", text, re.S).group(1)
    code = code.replace('"out/FlexArmHorizontal.fmu"', repr(str(built_fmu())))
    exec(compile(code, "README snippet", "exec"), {})


@pytest.mark.parametrize("name", MODULES)
def test_modules_have_a_docstring_and_all_and_no_camelcase_functions(name):
    mod = importlib.import_module(name)
    assert mod.__doc__ and mod.__doc__.strip()
    assert isinstance(mod.__all__, list) and all(hasattr(mod, n) for n in mod.__all__)
    for n, obj in vars(mod).items():
        if inspect.isfunction(obj) and obj.__module__ == name:
            assert n == n.lower(), n


def test_the_old_name_of_the_driver_warns_and_is_the_same_module():
    import sys
    import warnings

    sys.modules.pop("fmu.testing", None)
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        old = importlib.import_module("fmu.testing")
    assert any(issubclass(x.category, DeprecationWarning) and "fmu.driver" in str(x.message) for x in w)
    import fmu.driver

    assert old.Slave is fmu.driver.Slave and old.built_fmu is fmu.driver.built_fmu
