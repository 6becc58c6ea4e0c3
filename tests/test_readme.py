"""The README stays short and true: its two commands, its examples run and print what it says, and every
relative link of the README and of docs/ points at a file that exists."""

import contextlib
import io
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
TEXT = README.read_text(encoding="utf-8")


def _python_blocks(text):
    return re.findall(r"```python\n(.*?)```", text, re.S)


def test_the_readme_is_short_and_starts_with_its_two_commands():
    assert TEXT.count("\n") <= 250
    first = re.search(r"```sh\n(.*?)```", TEXT, re.S).group(1).splitlines()
    assert [ln.split()[:2] for ln in first] == [["make", "demo"], ["make", "test"]]


def test_the_modes_example_prints_what_the_readme_says():
    pytest.importorskip("exudyn")
    code = _python_blocks(TEXT)[0]
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, "README example 1", "exec"), {})
    printed = out.getvalue().splitlines()
    claimed = re.search(r"print\(m\.frequencies_hz\.round\(3\)\)\s+# (\[[^\]]*\])", code).group(1)
    assert printed == [claimed, "True"]


def test_the_fmu_example_runs():
    from fmu.driver import built_fmu

    code = _python_blocks(TEXT)[1].replace('"out/FlexArmHorizontal.fmu"', repr(str(built_fmu())))
    scope = {}
    exec(compile(code, "README example 2", "exec"), scope)
    res = scope["res"]
    assert res["time"][-1] == pytest.approx(2.0) and abs(res["tip_deflection"]).max() > 0.0


@pytest.mark.parametrize("page", [README] + sorted((ROOT / "docs").glob("*.md")), ids=lambda p: p.name)
def test_relative_links_point_at_files(page):
    text = page.read_text(encoding="utf-8")
    missing = []
    for target in re.findall(r"\]\(([^)\s]+)\)", text):
        if re.match(r"[a-z]+:", target) or target.startswith("#"):
            continue
        path = target.split("#", 1)[0]
        if path and not (page.parent / path).exists():
            missing.append(target)
    assert not missing, missing
