"""No module uses a private name of another: every name imported across modules is public.

The scan reads the source of the library, the models, the studies and the benchmarks (and these
tests) with :mod:`ast`: a ``from M import _x`` or an attribute ``m._x`` of an imported module ``m``
names something private to M. Dunder names are not private.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FOLDERS = ("orbits", "models", "studies", "benchmarks", "tests")


def private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def violations(path: Path) -> list[str]:
    tree = ast.parse(path.read_text(), str(path))
    modules, found = set(), []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            for alias in node.names:
                if private(alias.name) or (node.module and any(private(p) for p in node.module.split("."))):
                    found.append(f"{path.relative_to(ROOT)}:{node.lineno}: from {'.' * node.level}{node.module or ''} "
                                 f"import {alias.name}")
                modules.add(alias.asname or alias.name)
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if any(private(p) for p in alias.name.split(".")):
                    found.append(f"{path.relative_to(ROOT)}:{node.lineno}: import {alias.name}")
                modules.add((alias.asname or alias.name).split(".")[0])
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and private(node.attr):
            base = node.value
            while isinstance(base, ast.Attribute):
                base = base.value
            if isinstance(base, ast.Name) and base.id in modules and base.id not in ("self", "cls"):
                found.append(f"{path.relative_to(ROOT)}:{node.lineno}: {ast.unparse(node)}")
    return found


def test_the_scan_finds_a_private_import(tmp_path):
    """The check itself: a file that imports and uses private names is caught, a clean one is not."""
    bad = ROOT / "tests" / "_scan_probe.py"
    try:
        bad.write_text("import orbits.codim2 as c\nfrom orbits.continuation import _bounds\nc._augmented\n")
        assert len(violations(bad)) == 2
        bad.write_text("from orbits.continuation import continuation\nimport orbits\norbits.__version__\n")
        assert violations(bad) == []
    finally:
        bad.unlink()


def test_no_module_uses_a_private_name_of_another():
    found = [v for folder in FOLDERS for path in sorted((ROOT / folder).rglob("*.py")) for v in violations(path)]
    assert found == [], "private names used across modules:\n" + "\n".join(found)
