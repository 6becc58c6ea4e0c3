"""The docs site: every Python example on its pages runs as written, every public module has its API page, and
``mkdocs build --strict`` (mkdocs.yml, the built-in theme: no web fonts, nothing fetched at view time) passes."""

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
PACKAGES = ("modal", "fe_reference", "fmu", "flexarm")
DEPRECATED = {"fmu.testing"}


def _public_modules() -> set:
    out = set()
    for pkg in PACKAGES:
        for f in (ROOT / pkg).rglob("*.py"):
            parts = list(f.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            if not any(p.startswith("_") for p in parts):
                out.add(".".join(parts))
    return out - DEPRECATED


def _pages_with_python():
    return [p for p in sorted(DOCS.glob("*.md")) if "```python" in p.read_text(encoding="utf-8")]


@pytest.mark.parametrize("page", _pages_with_python(), ids=lambda p: p.name)
def test_every_python_example_on_the_page_runs(page, tmp_path, monkeypatch):
    """The page's blocks in order in one namespace (a later block uses an earlier one's names), in a temporary
    folder (they write out/...); the FMU example gets a built FMU in place of out/FlexArmHorizontal.fmu."""
    pytest.importorskip("exudyn")
    text = page.read_text(encoding="utf-8")
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    scope = {"__name__": f"docs_{page.stem}"}
    monkeypatch.chdir(tmp_path)
    for k, code in enumerate(blocks):
        if "out/FlexArmHorizontal.fmu" in code:
            from fmu.driver import built_fmu

            code = code.replace('"out/FlexArmHorizontal.fmu"', repr(str(built_fmu())))
        exec(compile(code, f"{page.name} example {k + 1}", "exec"), scope)


def test_every_public_module_has_an_api_page_and_no_page_is_stale():
    pages = {p.stem for p in (DOCS / "api").glob("*.md")} - {"index"}
    assert pages == _public_modules(), (sorted(_public_modules() - pages), sorted(pages - _public_modules()))
    index = (DOCS / "api" / "index.md").read_text(encoding="utf-8")
    nav = (ROOT / "mkdocs.yml").read_text(encoding="utf-8")
    for name in pages:
        assert f"({name}.md)" in index and f"api/{name}.md" in nav, name
        assert (DOCS / "api" / f"{name}.md").read_text(encoding="utf-8").strip().endswith(f"::: {name}")
    for page in DOCS.glob("*.md"):
        assert f"- {page.name}" in nav, page.name


def _mkdocs():
    exe = Path(sys.executable).with_name("mkdocs")
    return str(exe) if exe.is_file() else shutil.which("mkdocs")


@pytest.mark.skipif(_mkdocs() is None and not os.environ.get("FLEXARM_CI"),
                    reason="needs mkdocs and mkdocstrings (the test extra installs them)")
def test_the_site_builds_strictly_and_offline(tmp_path):
    site = tmp_path / "site"
    proc = subprocess.run([_mkdocs(), "build", "--strict", "--site-dir", str(site)], cwd=ROOT,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    html = "".join(p.read_text(encoding="utf-8", errors="replace") for p in site.rglob("*.html"))
    assert "fonts.googleapis" not in html and "fonts.gstatic" not in html
    resources = set(re.findall(r'(?:src|href)="(https?://[^"]+\.(?:js|css|woff2?|ttf))"', html))
    assert not resources, sorted(resources)[:5]  # nothing fetched from the network when the pages are viewed
    for name in ("modal", "modal.modes", "fmu.guard", "fe_reference"):
        assert (site / "api" / name / "index.html").is_file(), name
    assert "solve_modes" in (site / "api" / "modal" / "index.html").read_text(encoding="utf-8")
