"""A stand-in LIGGGHTS that only answers `-h` with a version line (prepare_run records the engine
version): for tests that prepare run folders but never run a deck. One copy for every such test."""

from __future__ import annotations

import stat
import sys
from pathlib import Path


def version_only_binary(tmp_path: Path, version: str = "3.8.0") -> str:
    """Path of an executable printing LIGGGHTS's version line for `version`."""
    path = tmp_path / f"liggghts-version-only-{version}"
    path.write_text(f"#!{sys.executable}\nprint('LIGGGHTS (Version LIGGGHTS-PUBLIC {version}, stand-in)')\n")
    path.chmod(path.stat().st_mode | stat.S_IEXEC)
    return str(path)
