"""The repository stands alone: no tracked file cites a file outside it."""

import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# spelled in pieces so that this file does not match its own patterns
FORBIDDEN = [re.escape(p) for p in ("shared" + "/", "physics" + ".md", "../" + "paper/", "../" + "spec/",
                                     "system_mode" + "_paper")]


def _tracked_files() -> list[Path]:
    try:
        out = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout")
    return [ROOT / name for name in out.decode().split("\0") if name]


def test_no_tracked_file_cites_a_file_outside_the_repository():
    pattern = re.compile("|".join(FORBIDDEN))
    hits = []
    for path in _tracked_files():
        if not path.is_file():
            continue
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            continue
        for n, line in enumerate(text.splitlines(), 1):
            if pattern.search(line):
                hits.append(f"{path.relative_to(ROOT)}:{n}: {line.strip()}")
    assert not hits, "files outside the repository cited:\n" + "\n".join(hits)


def test_the_pattern_catches_a_citation():
    pattern = re.compile("|".join(FORBIDDEN))
    assert pattern.search("see " + "shared" + "/spec/" + "physics" + ".md")
    assert not pattern.search("see docs/model.md")


def test_cited_model_document_exists():
    assert (ROOT / "docs" / "model.md").is_file()
