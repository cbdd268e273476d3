"""Two `bionic bend` started 0.3 s apart on one study and workspace: the run folder's lock lets
one engine run, the other invocation waits and reuses its result; the folder never holds both
done.json and failed.json."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from bionic.commands.envelope import flatten

pytestmark = pytest.mark.engine

BIONIC = str(Path(sys.executable).with_name("bionic"))


@pytest.mark.smoke
def test_two_concurrent_invocations_give_one_result(tmp_path: Path) -> None:
    workspace = tmp_path / "runs"
    env = {**os.environ, "BIONIC_PROGRESS": "0"}
    argv = [BIONIC, "bend", "--profile", "quick", "--workspace", str(workspace), "--json"]
    first = subprocess.Popen(argv, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(0.3)
    second = subprocess.Popen(argv, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    results = [proc.communicate(timeout=600) for proc in (first, second)]
    for proc, (_out, err) in zip((first, second), results):
        assert proc.returncode == 0, err[-2000:]
    payloads = [flatten(json.loads(out)) for out, _ in results]
    assert payloads[0]["run_folder"] == payloads[1]["run_folder"]
    assert payloads[0]["E_eq_Pa"] == payloads[1]["E_eq_Pa"]
    folders = list(workspace.glob("*/bending/bending-*"))
    assert len(folders) == 1
    folder = folders[0]
    assert (folder / "done.json").exists() and not (folder / "failed.json").exists()
    assert not (folder / "running.json").exists()
    assert (folder / "stdout.txt").read_text().count("BIONIC_END_OF_DECK") == 1  # one engine wrote it
