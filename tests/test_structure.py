"""The import structure: one-way imports between the packages, no import circle, no private name taken from
another module (a small stdlib scan over ``ast``: every ``import`` and ``from ... import``, function-level ones
included).

What the restructuring of ``modal/`` has not yet removed is listed here (KNOWN_CIRCLES, KNOWN_PRIVATE) as a
ratchet: a new circle or a new private import fails, and so does an entry that no longer exists, so the lists can
only shrink."""

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("modal", "fmu", "fe_reference", "flexarm")
#: Which packages each package may import (besides itself): modal is the ground floor, fmu and fe_reference stand
#: on it and never on each other, flexarm (the command line, figures, studies) on all three.
ALLOWED = {"modal": set(), "fmu": {"modal"}, "fe_reference": {"modal"}, "flexarm": {"modal", "fmu", "fe_reference"}}

KNOWN_CIRCLES: list = []  # the one circle of modal/ is gone (modal.solvers, the static_gain hook, the shims)

KNOWN_PRIVATE = {
    ("modal.arm3d", "modal.interplane", "_pair_quadrature"),
    ("modal.vertical_loads", "modal.vertical", "_PreloadedFields"),
    ("modal.vertical_loads", "modal.vertical", "_column_scales"),
    ("fmu.engine3d", "fmu.engine", "_Layout"),
    ("fmu.engine3d", "fmu.engine", "_coefficients"),
    ("fmu.slave3d", "fmu.slave", "_BIG"),
    ("fmu.slave3d", "fmu.slave", "_KIND"),
    ("fmu.slave3d", "fmu.slave", "_TYPES"),
    ("fmu.slave3d", "fmu.slave", "_unit"),
    ("fmu.variables3d", "fmu.variables", "_real"),
    ("fe_reference.arm3d", "fe_reference.transient", "_check_step"),
    ("fe_reference.gravity", "fe_reference.modes", "_eigen"),
    ("fe_reference.gravity", "fe_reference.modes", "_fix_signs"),
    ("fe_reference.gravity", "fe_reference.vertical", "_inplane_modes"),
    ("flexarm.cli", "flexarm.figures", "_describe"),
    ("flexarm.cli", "flexarm.figures", "_plain_log_ticks"),
    ("flexarm.cli", "flexarm.figures", "_pyplot"),
    ("flexarm.cli", "flexarm.figures", "_save"),
    ("flexarm.design_cli", "flexarm.cli", "_add_config"),
    ("flexarm.design_cli", "flexarm.cli", "_config"),
    ("flexarm.design_cli", "flexarm.cli", "_finite_float"),
    ("flexarm.design_cli", "flexarm.cli", "_int_at_least"),
    ("flexarm.design_cli", "flexarm.cli", "_pinned_admits"),
    ("flexarm.design_cli", "flexarm.cli", "_solve"),
    ("flexarm.design_cli", "flexarm.figures", "_describe"),
    ("flexarm.studies", "flexarm.cli", "_HelpFormatter"),
    ("flexarm.studies", "flexarm.cli", "_finite_float"),
    ("flexarm.studies", "flexarm.cli", "_int_at_least"),
    ("flexarm.studies", "flexarm.cli", "_pinned_admits"),
    ("flexarm.studies", "flexarm.design_cli", "_grid"),
}


def _modules() -> dict:
    """``{dotted name: path}`` of every module of the packages (a package is its ``__init__``)."""
    out = {}
    for pkg in PACKAGES:
        for f in sorted((ROOT / pkg).rglob("*.py")):
            parts = list(f.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = f
    return out


def _warns_deprecation(stmt) -> bool:
    """``warnings.warn(..., DeprecationWarning, ...)`` as a statement."""
    if not (isinstance(stmt, ast.Expr) and isinstance(stmt.value, ast.Call)):
        return False
    f = stmt.value.func
    named = (isinstance(f, ast.Attribute) and f.attr == "warn") or (isinstance(f, ast.Name) and f.id == "warn")
    return named and any(isinstance(a, ast.Name) and a.id == "DeprecationWarning" for a in stmt.value.args)


def _shim_imports(tree) -> set:
    """The import statements of deprecation shims: those in a block that also warns with a DeprecationWarning
    (an old path kept for one release passes the call on to the new one, lazily, upward)."""
    out = set()
    for node in ast.walk(tree):
        for field in ("body", "orelse"):
            block = getattr(node, field, None)
            if isinstance(block, list) and any(_warns_deprecation(st) for st in block):
                out |= {id(st) for st in block if isinstance(st, (ast.Import, ast.ImportFrom))}
    return out


def _imports(modules: dict, *, shims: bool = False) -> list:
    """``(importer, imported module, name or None)`` for every import between the packages' modules (with
    ``shims``, only those of deprecation shims, which the rules below leave out)."""
    rows = []
    for name, path in modules.items():
        is_pkg = path.name == "__init__.py"
        tree = ast.parse(path.read_text(encoding="utf-8"))
        shim = _shim_imports(tree)
        for node in ast.walk(tree):
            if isinstance(node, (ast.Import, ast.ImportFrom)) and (id(node) in shim) != shims:
                continue
            if isinstance(node, ast.Import):
                rows += [(name, a.name, None) for a in node.names if a.name in modules]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = name.split(".")[: None if is_pkg else -1]
                    base = base[: len(base) - (node.level - 1)]
                    target = ".".join(base + ([node.module] if node.module else []))
                else:
                    target = node.module or ""
                for a in node.names:
                    if f"{target}.{a.name}" in modules:
                        rows.append((name, f"{target}.{a.name}", None))
                    elif target in modules:
                        rows.append((name, target, a.name))
    return [r for r in rows if r[0] != r[1]]


def _circles(modules: dict, rows: list) -> list:
    """The strongly connected components (more than one module) of the import graph (Tarjan)."""
    graph = {m: set() for m in modules}
    for a, b, _ in rows:
        graph[a].add(b)
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = set()
            while True:
                w = stack.pop()
                on.discard(w)
                comp.add(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(comp)

    for v in graph:
        if v not in index:
            visit(v)
    return out


MODULES = _modules()
ROWS = _imports(MODULES)
SHIMS = _imports(MODULES, shims=True)


def test_the_scan_sees_the_imports():
    """Teeth: the scan finds the known edges (a relative import, a function-level one, a package's __init__)."""
    assert ("fmu.slave3d", "fmu.slave", "_BIG") in ROWS
    assert any(a == "modal.modes" and b == "modal.basis" for a, b, _ in ROWS)  # function-level, in FieldSet
    assert any(a == "modal.modes" and b == "modal.solvers" for a, b, _ in SHIMS)  # a deprecation shim
    assert any(a == "modal" and b.startswith("modal.") for a, b, _ in ROWS)


def test_deprecation_shims_are_only_shims():
    """Each shim's lazy import reaches the module that now holds the code, inside its own package."""
    assert SHIMS, "the scan finds the deprecation shims"
    assert all(a.split(".")[0] == b.split(".")[0] and b in MODULES for a, b, _ in SHIMS), SHIMS


def test_packages_import_one_way():
    bad = sorted({(a, b) for a, b, _ in ROWS if a.split(".")[0] != b.split(".")[0]
                  and b.split(".")[0] not in ALLOWED[a.split(".")[0]]})
    assert not bad, bad


def test_no_new_import_circle():
    circles = _circles(MODULES, ROWS)
    assert all(c in KNOWN_CIRCLES for c in circles), [sorted(c) for c in circles if c not in KNOWN_CIRCLES]
    assert all(c in circles for c in KNOWN_CIRCLES), "a known circle is gone: remove it from KNOWN_CIRCLES"


def test_no_private_name_from_another_package():
    bad = sorted({r for r in ROWS if r[2] and r[2].startswith("_") and not r[2].startswith("__")
                  and r[0].split(".")[0] != r[1].split(".")[0]})
    assert not bad, bad


def test_no_new_private_name_from_another_module():
    found = {r for r in ROWS if r[2] and r[2].startswith("_") and not r[2].startswith("__")}
    assert found <= KNOWN_PRIVATE, sorted(found - KNOWN_PRIVATE)
    assert KNOWN_PRIVATE <= found, ("gone: remove from KNOWN_PRIVATE", sorted(KNOWN_PRIVATE - found))


def test_the_layout_map_names_every_module():
    """docs/extending.md's layout map names every module of the packages (by file name) and every C source."""
    text = (ROOT / "docs" / "extending.md").read_text(encoding="utf-8")
    layout = text[text.index("## The layout"):text.index("## Where each kind of change goes")]
    names = {p.name for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py") if p.name != "__init__.py"}
    names |= {p.name for p in (ROOT / "fmu" / "native").rglob("*.c")} | {"fmi2_guard.c"}
    missing = {n for n in names if n not in layout and not re.search(rf"\b{re.escape(n.rsplit('.', 1)[0])}\b", layout)}
    assert not missing, sorted(missing)
