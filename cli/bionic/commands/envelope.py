"""The one shape of every command's `--json` output, success or error.

    {"command": "simulate", "ok": true, "study": "paper-default",
     "headline": {...the numbers a script wants...},
     "files": {"name": "/abs/path", ...},
     "warnings": ["..."],
     "details": {...everything else the command reports...}}

Every command, `study` and `runs` included, prints exactly these keys (plus `error` when not ok).
The paths under `files` are absolute (a script may run from anywhere); files a command stores on
disk keep paths relative to their study folder, so a copied folder still works.

Under `--json` an error is the same object with `"ok": false` and
`"error": {"message": "...", "exit_code": N}` (printed on stdout, the exit code as usual), so a
script reads one shape and checks `ok`.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

ENVELOPE_KEYS = ("command", "ok", "study", "headline", "files", "warnings", "details")


def _plain(value: Any) -> Any:
    from bionic.files import json_plain

    return json_plain(value)


def envelope(
    command: str,
    *,
    study: str | None = None,
    headline: Mapping[str, Any] | None = None,
    files: Mapping[str, Any] | None = None,
    warnings: list[str] | None = None,
    error: Mapping[str, Any] | None = None,
    details: Mapping[str, Any] | None = None,
    **extra: Any,
) -> dict[str, Any]:
    """A success object: the envelope keys first (`files` as absolute paths), then any extra
    top-level keys (which may not reuse an envelope key)."""
    clash = sorted(set(extra) & set(ENVELOPE_KEYS + ("error",)))
    if clash:
        raise ValueError(f"envelope of {command}: extra keys {clash} are envelope keys")
    paths = {str(k): os.path.abspath(str(v)) for k, v in (files or {}).items() if isinstance(v, (str, Path)) and str(v)}
    out: dict[str, Any] = {
        "command": command,
        "ok": True,
        "study": study,
        "headline": dict(headline or {}),
        "files": paths,
        "warnings": [str(w) for w in (warnings or [])],
        "details": dict(details or {}),
    }
    if error is not None:  # a command that ran but reports failure (e.g. doctor: not ready)
        out["ok"] = False
        out["error"] = {"message": str(error.get("message", "")), "exit_code": int(error.get("exit_code", 1))}
    out.update(extra)
    return _plain(out)


def to_envelope(
    command: str,
    payload: Mapping[str, Any],
    *,
    study: str | None,
    headline_keys: tuple[str, ...] = (),
    headline: Mapping[str, Any] | None = None,
    files: Mapping[str, Any] | None = None,
    warnings: list[str] | None = None,
    error: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """The envelope of a workflow's payload: its `files` (name -> path) and `warnings` lifted
    to the top, the headline numbers picked by name (or given), the rest under `details`."""
    rest = dict(payload)
    found_files = dict(rest.pop("files", None) or {})
    found_files.update(files or {})
    found_warnings = [str(w) for w in (rest.pop("warnings", None) or [])] + [str(w) for w in (warnings or [])]
    embedded = rest.pop("headline", None)  # a payload with its own headline: lifted, not repeated
    picked = dict(embedded) if isinstance(embedded, Mapping) else {}
    picked.update({k: rest[k] for k in headline_keys if k in rest})
    picked.update(headline or {})
    return envelope(
        command, study=study, headline=picked, files=found_files, warnings=found_warnings, error=error, details=rest
    )


def error_envelope(command: str | None, message: str, exit_code: int, study: str | None = None) -> dict[str, Any]:
    """The object printed under --json when a command fails."""
    return {
        "command": command,
        "ok": False,
        "study": study,
        "headline": {},
        "files": {},
        "warnings": [],
        "details": {},
        "error": {"message": message, "exit_code": int(exit_code)},
    }


def dumps(payload: Mapping[str, Any]) -> str:
    """The JSON text every command prints (sorted keys, no NaN: a spreadsheet-safe JSON)."""
    return json.dumps(_plain(dict(payload)), indent=2, sort_keys=True, allow_nan=False)


def command_of(argv: list[str]) -> str | None:
    """The subcommand named on a command line (first word that is not an option or its value)."""
    skip_value = {"--executor", "--scheduler", "--dask-host", "--dask-workers"}
    i = 0
    while i < len(argv):
        word = argv[i]
        if word in skip_value:
            i += 2
            continue
        if not word.startswith("-"):
            return word
        i += 1
    return None


def flatten(payload: Mapping[str, Any]) -> dict[str, Any]:
    """One dict of an envelope's details, headline, files and warnings (details win on a clash),
    for a script (or a test) that wants every number of a command in one place."""
    out: dict[str, Any] = dict(payload.get("headline") or {})
    out.update(payload.get("details") or {})
    out["files"] = dict(payload.get("files") or {})
    out["warnings"] = list(payload.get("warnings") or [])
    for key in ("command", "ok", "study", "error"):
        if key in payload:
            out[f"envelope_{key}"] = payload[key]
    return out
