"""The engine probe (`liggghts -h` once per binary): a binary that is not LIGGGHTS is refused with
what it printed; one `-h` that prints no version (seen once in CI under load) is tried again."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import pytest

from bionic.engine import profile
from bionic.errors import EngineNotFound


def _script(path: Path, body: str) -> str:
    path.write_text("#!/bin/sh\n" + body)
    path.chmod(path.stat().st_mode | stat.S_IXUSR)
    return str(path)


def test_a_binary_that_is_not_liggghts_is_refused_with_its_output_after_every_attempt(tmp_path: Path) -> None:
    calls = tmp_path / "calls"
    binary = _script(tmp_path / "not-liggghts", f'echo x >> "{calls}"\necho "usage: frobnicate [-h]"\nexit 2\n')
    with pytest.raises(EngineNotFound, match=r"exit code 2, printed: usage: frobnicate \[-h\]"):
        profile._probe(binary, os.path.getmtime(binary))
    assert len(calls.read_text().splitlines()) == profile.PROBE_ATTEMPTS


def test_a_probe_that_once_prints_no_version_is_tried_again(tmp_path: Path) -> None:
    calls = tmp_path / "calls"
    binary = _script(
        tmp_path / "flaky-liggghts",
        f'echo x >> "{calls}"\n'
        f'[ "$(wc -l < "{calls}")" -ge 2 ] || exit 1\n'
        'echo "LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0, compiled 2020)"\n'
        'echo "* Pair styles:"\necho "gran hybrid"\n',
    )
    version, styles = profile._probe(binary, os.path.getmtime(binary))
    assert version == "LIGGGHTS-PUBLIC 3.8.0" and styles["Pair styles"] == {"gran", "hybrid"}
    assert len(calls.read_text().splitlines()) == 2
