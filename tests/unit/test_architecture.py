"""The house rules that keep the package's rooms apart, checked on the source with ast:
no import cycle among bionic modules (imports inside functions and under TYPE_CHECKING count),
nothing outside the CLI imports `bionic.commands`, nothing under `bionic.report` imports
`bionic.workflows` (the study folder's file names live in `bionic.study_files`), and
`import bionic.app` stays light."""

from __future__ import annotations

import ast
import os
import subprocess
import sys
from pathlib import Path

import pytest

import bionic

PACKAGE_DIR = Path(bionic.__file__).resolve().parent
#: may import the CLI layer: the CLI itself and the app that registers it
CLI_ROOTS = ("bionic.commands", "bionic.app")
HEAVY = ("statsmodels", "scipy", "matplotlib", "dask", "pandas")


def _modules() -> dict[str, Path]:
    found = {}
    for path in PACKAGE_DIR.rglob("*.py"):
        parts = path.relative_to(PACKAGE_DIR.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        found[name] = path
    return found


def _imports(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """bionic modules `name` imports anywhere in its source (`from a import b` -> a.b if a module)."""
    is_package = path.name == "__init__.py"
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        targets: list[str] = []
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = name.split(".") if is_package else name.split(".")[:-1]
                anchor = anchor[: len(anchor) - (node.level - 1)]
                base = ".".join([*anchor, base] if base else anchor)
            targets = [f"{base}.{alias.name}" if f"{base}.{alias.name}" in modules else base for alias in node.names]
        for target in targets:
            while target and target not in modules:
                target = target.rpartition(".")[0]
            if target and target.startswith("bionic") and target != name:
                out.add(target)
    return out


def _graph() -> dict[str, set[str]]:
    modules = _modules()
    return {name: _imports(name, path, modules) for name, path in modules.items()}


@pytest.fixture(scope="module")
def graph() -> dict[str, set[str]]:
    """The import graph, parsed once for the module's tests (~2 s; they only read it)."""
    return _graph()


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return stack[stack.index(nxt) :] + [nxt]
            if nxt not in state and (found := visit(nxt)):
                return found
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (found := visit(node)):
            return found
    return None


def test_the_graph_sees_imports_inside_functions(graph: dict[str, set[str]]) -> None:
    assert "bionic.workflows.calibrate" in graph["bionic.commands.calibrate"]  # imported in the command body
    assert "bionic.kinds.bending" in graph["bionic.workflows.bending"]


def test_cycle_finder_finds_a_cycle() -> None:
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": set()}) is None


def test_no_import_cycle_among_bionic_modules(graph: dict[str, set[str]]) -> None:
    cycle = _cycle(graph)
    assert cycle is None, "import cycle: " + " -> ".join(cycle or [])


def test_nothing_below_the_cli_imports_it(graph: dict[str, set[str]]) -> None:
    offenders = sorted(
        f"{name} imports {target}"
        for name, targets in graph.items()
        if not name.startswith(CLI_ROOTS)
        for target in targets
        if target.startswith("bionic.commands")
    )
    assert offenders == []


def test_the_report_does_not_import_the_workflows(graph: dict[str, set[str]]) -> None:
    """The report is built from the study folder's files; only the thin workflow
    `bionic.workflows.report` (a workflow) imports the report, never the other way."""
    report = [name for name in graph if name == "bionic.report" or name.startswith("bionic.report.")]
    assert len(report) > 20 and "bionic.report.sections.plates" in report
    offenders = sorted(
        f"{name} imports {target}"
        for name in report
        for target in graph[name]
        if target == "bionic.workflows" or target.startswith("bionic.workflows.")
    )
    assert offenders == []
    assert graph["bionic.study_files"] == set()  # the file names import no bionic module: anyone may use them


def test_importing_the_app_loads_no_heavy_library() -> None:
    code = f"import sys, bionic.app; print(','.join(m for m in {HEAVY!r} if m in sys.modules))"
    env = {**os.environ, "PYTHONPATH": str(PACKAGE_DIR.parent)}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120, check=True)
    assert out.stdout.strip() == ""
