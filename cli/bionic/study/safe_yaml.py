"""Reading an untrusted YAML study: bounded bytes, bounded nesting, bounded alias expansion.

PyYAML's `safe_load` refuses arbitrary objects but not a file that is huge (`/dev/zero`),
nested 50 000 levels deep (RecursionError in the composer), or a "billion laughs" of nested
anchors: the aliases share one node, so loading is cheap, but every later consumer (validation,
deep copies, error messages) expands them.  Here the node graph is checked before anything is
built: its size *as expanded* (every alias counted as a copy) is bounded, as are its depth and
the file size; duplicate keys are an error instead of silently taking the last.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from bionic.errors import StudyError

#: The largest study file read [bytes]; the built-in study's full template is ~14 kB.
MAX_BYTES = 1 << 20
#: The deepest nesting of mappings/sequences (a study nests 4 levels).
MAX_DEPTH = 64
#: The most nodes the document may have once every alias is expanded.
MAX_EXPANDED_NODES = 100_000
MERGE_TAG = "tag:yaml.org,2002:merge"


class _BoundedLoader(yaml.SafeLoader):
    """SafeLoader whose composer refuses nesting deeper than MAX_DEPTH (before recursing), and
    which reads YAML 1.2 floats without a dot (`1e-6`, YAML 1.1 makes it a string, which the
    strict study model would then refuse)."""

    def __init__(self, stream: str, label: str) -> None:
        super().__init__(stream)
        self._depth = 0
        self._label = label

    def compose_node(self, parent: Node | None, index: Any) -> Node | None:
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                mark = self.peek_event().start_mark
                raise StudyError(f"{self._label} line {mark.line + 1}: nested deeper than {MAX_DEPTH} levels")
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


_BoundedLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


def _check_graph(root: Node, label: str) -> None:
    """Count the expanded size of the node graph (memoised, so cost ~ distinct nodes) and
    refuse duplicate keys."""
    sizes: dict[int, int] = {}
    stack: list[tuple[Node, bool]] = [(root, False)]
    while stack:
        node, children_done = stack.pop()
        if id(node) in sizes:
            continue
        if isinstance(node, ScalarNode):
            sizes[id(node)] = 1
            continue
        children: list[Node] = []
        if isinstance(node, SequenceNode):
            children = list(node.value)
        elif isinstance(node, MappingNode):
            children = [n for pair in node.value for n in pair]
        if not children_done:
            stack.append((node, True))
            stack.extend((c, False) for c in children if id(c) not in sizes)
            continue
        total = 1 + sum(sizes.get(id(c), 1) for c in children)
        if total > MAX_EXPANDED_NODES:
            raise StudyError(
                f"{label} line {node.start_mark.line + 1}: aliases expand to more than "
                f"{MAX_EXPANDED_NODES} values (refused: an alias bomb?)"
            )
        sizes[id(node)] = total
        if isinstance(node, MappingNode):
            seen: set[str] = set()
            for key, _ in node.value:
                if isinstance(key, ScalarNode) and key.tag != MERGE_TAG:
                    if key.value in seen:
                        raise StudyError(
                            f"{label} line {key.start_mark.line + 1}: duplicate key '{excerpt(key.value)}'"
                        )
                    seen.add(key.value)


def load_yaml_text(text: str, label: str) -> Any:
    """The Python value of one YAML document, after the checks above."""
    loader = _BoundedLoader(text, label)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        _check_graph(node, label)
        return loader.construct_document(node)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" line {mark.line + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or exc.__class__.__name__
        raise StudyError(f"{label}{where}: not valid YAML ({excerpt(problem)})") from None
    finally:
        loader.dispose()


def read_bounded_text(path: Path, what: str = "study file", max_bytes: int = MAX_BYTES) -> str:
    """UTF-8 text of a user file: a regular file of at most `max_bytes`, else a one-line error."""
    path = Path(path)
    if path.is_dir():
        raise StudyError(f"{what} {path}: is a folder, not a file")
    try:
        with open(path, "rb") as handle:
            data = handle.read(max_bytes + 1)
    except OSError as exc:
        raise StudyError(f"{what} {path}: cannot read ({exc.strerror})") from None
    if len(data) > max_bytes:
        raise StudyError(f"{what} {path}: larger than {max_bytes} bytes (refused)")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise StudyError(f"{what} {path} line {line}: not UTF-8 text (byte {exc.start})") from None


def excerpt(value: Any, limit: int = 60) -> str:
    """A short printable excerpt of a (possibly huge, possibly hostile) value for a message."""
    text = value if isinstance(value, str) else _bounded_repr(value, limit)
    text = text.replace("\n", "\\n").replace("\r", "\\r")
    return text if len(text) <= limit else text[: limit - 3] + "..."


def show_value(value: Any, limit: int = 60) -> str:
    """A bad input value as a message shows it: repr-like, at most `limit` characters."""
    return excerpt(_bounded_repr(value, limit), limit)


def _bounded_repr(value: Any, limit: int, depth: int = 0) -> str:
    """repr that never walks more than a few items or levels of a container (the repr of an
    expanded alias bomb alone would take minutes and gigabytes)."""
    if isinstance(value, (dict, list, tuple)) and depth >= 3:
        return "..."
    if isinstance(value, dict):
        items = list(zip(value.items(), range(4)))
        body = ", ".join(
            f"{_bounded_repr(k, limit, depth + 1)}: {_bounded_repr(v, limit, depth + 1)}" for (k, v), _ in items
        )
        return "{" + body + (", ..." if len(value) > 4 else "") + "}"
    if isinstance(value, (list, tuple)):
        body = ", ".join(_bounded_repr(v, limit, depth + 1) for v, _ in zip(value, range(4)))
        return "[" + body + (", ..." if len(value) > 4 else "") + "]"
    if isinstance(value, str):
        value = value[: limit + 1]
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."
