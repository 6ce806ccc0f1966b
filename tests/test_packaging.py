"""The package layout: every folder with an __init__.py is listed in pyproject.toml, layers point one way."""

from __future__ import annotations

import ast
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MAPPING = {"robots": "motionkit.robots", "planners": "motionkit.planners", "problems": "motionkit.problems"}


def _packages_on_disk() -> set[str]:
    found = set()
    for top, name in MAPPING.items():
        for init in (ROOT / top).rglob("__init__.py"):
            rel = init.parent.relative_to(ROOT / top)
            found.add(".".join([name, *rel.parts]) if rel.parts else name)
    return found


def test_every_package_is_listed_in_pyproject():
    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    assert _packages_on_disk() == listed


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative import: resolve against the file's package
                parts = list(path.relative_to(ROOT).parent.parts)
                base = parts[: len(parts) - (node.level - 1)] if node.level > 1 else parts
                names.add(".".join(["motionkit", *base, *(node.module.split(".") if node.module else [])]))
            elif node.module:
                names.add(node.module)
    return names


def test_layers_point_one_way():
    forbidden = {"robots": ("motionkit.planners", "motionkit.problems"), "planners": ("motionkit.problems",)}
    bad = []
    for top, banned in forbidden.items():
        for py in (ROOT / top).rglob("*.py"):
            for name in _imports(py):
                if name.startswith(banned):
                    bad.append(f"{py.relative_to(ROOT)} imports {name}")
    assert not bad, bad
