"""Which run folder a job (kind, study, seed) maps to, remembered so a rerun need not rebuild it.

A run folder's name is the hash of everything its engine run reads (parameters, deck, input
files, engine): to know it, the kind builds the whole set-up — plate mesh, stalk data file,
deck — which is most of what a rerun of a finished study costs.  The set-up is a pure function
of the job (the kind, the resolved study, the seed), of the code that builds it and of the
engine, so the folder found once for a job key (those four, hashed) is the folder found again.
The index stores that mapping in the workspace, one small file per key
(``<workspace>/.jobs/<group>/<kind>/<key>``, written atomically, beside the study folders so a
kind's folder holds only run folders); it is only a shortcut: the
folder it names must still hold a prepared run of the same hash, otherwise the job is built
the normal way.  The run identity itself (``bionic.engine.run.run_hash``) is unchanged.

Only kinds whose module and templates ship in the package use the index: the code fingerprint
covers the package's sources and templates, and says nothing about a kind defined elsewhere.
"""

from __future__ import annotations

import hashlib
import json
import re
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING

from bionic.engine.run import PARAMS, canonical_json, safe_folder
from bionic.files import atomic_write_text

if TYPE_CHECKING:  # pragma: no cover
    from bionic.kinds.base import RunKind
    from bionic.study import Study

INDEX_DIR = ".jobs"
#: index entries are named by a sha256 hex digest; what they hold must be a run folder's name
_KEY = re.compile(r"^[0-9a-f]{64}$")
_FOLDER = re.compile(r"^[a-z][a-z0-9_]*-[0-9a-f]{12}$")
_PACKAGE = Path(__file__).resolve().parent.parent


@lru_cache(maxsize=1)
def code_fingerprint() -> str:
    """sha256 of the package's Python sources and deck templates (names and bytes): any edit to
    the code that builds a set-up changes every job key."""
    from bionic.decks import templates_dir

    digest = hashlib.sha256()
    for root, pattern in ((_PACKAGE, "*.py"), (templates_dir(), "*.j2")):
        for path in sorted(root.rglob(pattern)):
            digest.update(str(path.relative_to(root)).encode())
            digest.update(b"\0")
            digest.update(path.read_bytes())
            digest.update(b"\0")
    return digest.hexdigest()


def _packaged(kind: RunKind) -> bool:
    """True for a kind whose class and templates are the package's own."""
    module = type(kind).__module__
    return module.startswith("bionic.") and not kind.template_dir


def job_key(kind: RunKind, study: Study | None, seed: int, engine_version: str) -> str | None:
    """The job's key, or None when the index cannot vouch for it (no study, a kind from outside
    the package)."""
    if study is None or not _packaged(kind):
        return None
    payload = {
        "kind": kind.name,
        "class": f"{type(kind).__module__}.{type(kind).__qualname__}",
        "version": kind.version,
        "study": study.model_dump(mode="json"),
        "seed": int(seed),
        "engine": engine_version,
        "code": code_fingerprint(),
    }
    return hashlib.sha256(canonical_json(payload).encode()).hexdigest()


def _entry(workspace: Path, group: str, kind: RunKind, key: str) -> Path:
    if not _KEY.match(key):
        raise ValueError(f"job key {key!r}: not a sha256 digest")
    safe_folder(workspace, group, kind.name)  # the same checks as the run folders' parts
    return Path(workspace).resolve() / INDEX_DIR / group / kind.name / key


def lookup(workspace: Path, group: str, kind: RunKind, key: str) -> Path | None:
    """The prepared run folder remembered for `key`, or None (no entry, or the folder is gone,
    renamed or not the same run any more)."""
    try:
        name = _entry(workspace, group, kind, key).read_text(encoding="utf-8").strip()
    except OSError:
        return None
    if not _FOLDER.match(name) or not name.startswith(f"{kind.name}-"):
        return None
    folder = safe_folder(workspace, group, kind.name, name)
    try:
        stored = json.loads((folder / PARAMS).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    digest = stored.get("hash") if isinstance(stored, dict) else None
    if not isinstance(digest, str) or folder.name != f"{kind.name}-{digest[:12]}":
        return None
    return folder


def remember(workspace: Path, group: str, kind: RunKind, key: str, folder: Path) -> None:
    """Record that `key` maps to `folder` (a prepared run folder of this workspace and kind)."""
    entry = _entry(workspace, group, kind, key)
    entry.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(entry, folder.name + "\n")
