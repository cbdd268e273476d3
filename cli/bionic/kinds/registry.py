"""Name -> run kind.  The built-in kinds are the modules of `bionic.kinds` that define `KIND`
(module name = kind name), imported on first use so start-up stays light; others (plugins,
tests) are added with `register`."""

from __future__ import annotations

import importlib
import pkgutil

from bionic.errors import StudyError
from bionic.kinds.base import RunKind

_KINDS: dict[str, RunKind] = {}
_NOT_KINDS = frozenset({"base", "registry"})


def register(kind: RunKind) -> RunKind:
    """Add (or replace) a kind under its name; returns it."""
    if not kind.name or not kind.name.isidentifier():
        raise StudyError(f"run kind {kind.name!r}: the name must be an identifier")
    _KINDS[kind.name] = kind
    return kind


def unregister(name: str) -> None:
    """Remove a kind added with `register` (tests)."""
    _KINDS.pop(name, None)


def _builtin(name: str) -> RunKind | None:
    if name in _NOT_KINDS or not name.isidentifier():
        return None
    try:
        module = importlib.import_module(f"bionic.kinds.{name}")
    except ModuleNotFoundError as exc:
        if exc.name == f"bionic.kinds.{name}":
            return None
        raise
    kind = getattr(module, "KIND", None)
    return register(kind) if isinstance(kind, RunKind) else None


def get(name: str) -> RunKind:
    """The kind called `name`; StudyError naming the known kinds otherwise."""
    kind = _KINDS.get(name) or _builtin(name)
    if kind is None:
        raise StudyError(f"run kind {name!r}: not a known kind (known: {', '.join(names())})")
    return kind


def names() -> list[str]:
    """Every known kind: the built-in modules and the registered ones."""
    from bionic import kinds as package

    found = {info.name for info in pkgutil.iter_modules(package.__path__) if info.name not in _NOT_KINDS}
    return sorted(found | set(_KINDS))


def of_experiment(experiment: str) -> list[str]:
    """Names of every known kind that simulates `experiment` (imports the built-in kinds)."""
    return [name for name in names() if get(name).experiment == experiment]
