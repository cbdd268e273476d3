"""One definition of each unit factor: every module takes MM from bionic.units."""

from __future__ import annotations

import ast
from pathlib import Path

import bionic
from bionic.units import MM, UM

PACKAGE = Path(bionic.__file__).parent


def _assigned_names(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names = set()
    for node in tree.body:
        if isinstance(node, ast.Assign):
            names |= {t.id for t in node.targets if isinstance(t, ast.Name)}
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
    return names


def test_mm_and_um_are_defined_once() -> None:
    owners = {name: [p.relative_to(PACKAGE).as_posix() for p in sorted(PACKAGE.rglob("*.py"))
                     if name in _assigned_names(p)] for name in ("MM", "UM")}
    assert owners == {"MM": ["units.py"], "UM": ["units.py"]}
    assert (MM, UM) == (1.0e-3, 1.0e-6)
