"""Atomic result files: a reader sees either nothing or the whole file, never half of it.

Every run-folder file, result table, figure and report is written through these helpers: the
content goes to a temporary file in the same folder, then `os.replace` moves it.  `json_plain`
turns numpy scalars, paths and non-finite numbers into plain JSON values.
"""

from __future__ import annotations

import json
import math
import os
import uuid
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # only for the annotation: writing JSON or bytes (e.g. `bionic config init`) loads no pandas
    import pandas as pd


def atomic_write_bytes(path: Path, data: bytes) -> Path:
    """Write bytes to `path` atomically (temp file in the same folder + os.replace).

    The temp file is created with open(..., "xb") so it gets the usual permissions (umask), not
    mkstemp's owner-only 0600.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.tmp")
    try:
        with open(tmp, "xb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def atomic_write_text(path: Path, text: str) -> Path:
    """Write UTF-8 text atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def write_csv(frame: pd.DataFrame, path: Path) -> Path:
    """A CSV a spreadsheet opens: header row, no index column, full float precision."""
    return atomic_write_text(path, frame.to_csv(index=False, float_format="%.10g", lineterminator="\n"))


def json_plain(value: Any) -> Any:
    """Plain JSON values: numpy scalars unwrapped, paths as strings, NaN/inf as null."""
    if isinstance(value, Mapping):
        return {str(k): json_plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_plain(v) for v in value]
    if isinstance(value, Path):
        return str(value)
    if hasattr(value, "item") and not isinstance(value, (str, bytes)):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None  # JSON has no NaN/inf; a missing number is null
    return value


def write_json(payload: dict[str, Any], path: Path) -> Path:
    """Pretty JSON (sorted keys); NaN/inf become null so every JSON reader accepts it."""
    return atomic_write_text(path, json.dumps(json_plain(payload), indent=2, sort_keys=True, allow_nan=False) + "\n")


def stored_paths(payload: Any, folder: Path) -> Any:
    """`payload` as a file in `folder` stores it: every absolute path string that points into the
    workspace (the parent of the study folder `folder` is or lies in; `folder` itself when no
    study.json is above it) written relative to `folder`, so a copied or moved workspace still
    reads; anything else (other values, paths outside) unchanged. Readers resolve such a path
    against the file's folder, or find a run folder by its name."""
    folder = Path(folder).resolve()
    root = next((p.parent for p in (folder, *folder.parents) if (p / "study.json").is_file()), folder)

    def convert(value: Any) -> Any:
        if isinstance(value, Mapping):
            return {k: convert(v) for k, v in value.items()}
        if isinstance(value, (list, tuple)):
            return [convert(v) for v in value]
        if isinstance(value, (str, Path)) and os.path.isabs(str(value)):
            path = Path(value).resolve()
            if path.is_relative_to(root):
                return os.path.relpath(path, folder)
        return value

    return convert(payload)


def save_figure(fig: Any, path: Path, dpi: int = 120) -> Path:
    """Save a matplotlib Figure as PNG atomically (Agg canvas; no pyplot state involved)."""
    import io

    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi)
    return atomic_write_bytes(path, buffer.getvalue())
