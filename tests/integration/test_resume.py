"""Interruption: killing a study (SIGKILL or SIGINT of the client) loses at most the runs in
flight; the next invocation reuses every finished run, redoes the rest, and no folder is ever
left looking done when it is not."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest

from bionic.commands.envelope import flatten
from bionic.engine.run import DONE, read_done

pytestmark = pytest.mark.engine

BIONIC = str(Path(sys.executable).with_name("bionic"))
# A short calibration (small samples) keeps this test cheap; resuming is what it checks.
STUDY_ARGS = [
    "study",
    "--only",
    "calibrate",
    "--profile",
    "quick",
    "--workers",
    "1",
    "--set",
    "bending.sample_length_mm=76",
]


def _done_folders(workspace: Path) -> dict[str, float]:
    return {str(p.parent): json.loads(p.read_text())["finished"] for p in workspace.glob(f"*/*/*/{DONE}")}


def _engines_in(workspace: Path) -> list[int]:
    """Engine processes whose working directory is a run folder of this workspace."""
    found = []
    for proc in psutil.process_iter(["name", "cwd"]):
        cwd = proc.info.get("cwd") or ""
        if "liggghts" in (proc.info.get("name") or "") and cwd.startswith(str(workspace)):
            found.append(proc.pid)
    return found


def _ctrl_c_as_in_a_terminal() -> None:
    """The child's SIGINT as a foreground command's: a suite started in the background (`make
    test &`, a CI runner) passes SIGINT down ignored, and a program rightly keeps ignoring it."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _start(workspace: Path) -> subprocess.Popen:
    env = {**os.environ, "BIONIC_PROGRESS": "0"}
    return subprocess.Popen(
        [BIONIC, *STUDY_ARGS, "--workspace", str(workspace)],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=_ctrl_c_as_in_a_terminal,
    )


def _wait_for_done(workspace: Path, count: int, proc: subprocess.Popen, limit_s: float = 240) -> None:
    deadline = time.time() + limit_s
    while len(_done_folders(workspace)) < count:
        if proc.poll() is not None:
            raise AssertionError(f"study ended early: {proc.stderr.read() if proc.stderr else ''}")
        if time.time() > deadline:
            raise AssertionError("runs did not finish in time")
        time.sleep(0.2)


def _assert_consistent(workspace: Path) -> None:
    """Every folder that has done.json really is done (outputs present and as recorded)."""
    for folder in _done_folders(workspace):
        assert read_done(Path(folder)) is not None, folder


def test_ctrl_c_stops_the_engines_and_leaves_no_false_done(tmp_path: Path) -> None:
    workspace = tmp_path / "runs"
    proc = _start(workspace)
    _wait_for_done(workspace, 2, proc)
    proc.send_signal(signal.SIGINT)
    proc.wait(timeout=60)
    assert proc.returncode != 0
    assert _engines_in(workspace) == []
    _assert_consistent(workspace)
    for folder in workspace.glob("*/bending/*"):
        if not (folder / DONE).exists():  # the run in flight (if any) is recorded as failed
            assert not (folder / "running.json").exists()
            if (folder / "failed.json").exists():  # ... as interrupted, not as an engine failure
                assert json.loads((folder / "failed.json").read_text())["failure"] == "EngineInterrupted"
                assert not list(folder.glob("restart_forced_*"))  # the engine's SIGTERM dump is removed
    assert not (workspace / "paper-default" / "steps" / "calibrate.json").exists()


def test_killed_study_resumes_with_nothing_lost_and_nothing_run_twice(tmp_path: Path) -> None:
    workspace = tmp_path / "runs"
    proc = _start(workspace)
    _wait_for_done(workspace, 3, proc)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=60)
    assert proc.returncode != 0
    time.sleep(1.0)
    assert _engines_in(workspace) == []  # no orphan engine keeps writing into a run folder
    _assert_consistent(workspace)
    before = _done_folders(workspace)
    assert len(before) >= 3
    assert not (workspace / "paper-default" / "steps" / "calibrate.json").exists()  # the step is not done

    resumed = subprocess.run(
        [BIONIC, *STUDY_ARGS, "--workspace", str(workspace), "--json"],
        capture_output=True,
        text=True,
        env={**os.environ, "BIONIC_PROGRESS": "0"},
        timeout=600,
    )
    assert resumed.returncode == 0, resumed.stderr
    after = _done_folders(workspace)
    for folder, finished in before.items():
        assert after[folder] == finished, f"{folder} was run twice"  # reused, not rerun
    _assert_consistent(workspace)
    payload = flatten(json.loads(resumed.stdout))
    assert payload["envelope_command"] == "study" and payload["envelope_ok"] is True
    assert payload["steps"]["calibrate"]["status"] == "ran"
    design = (workspace / "paper-default" / "calibration_design.csv").read_text().splitlines()
    assert len(after) >= len(design) - 1  # every design run (+ the verification) is done now

    again = subprocess.run(
        [BIONIC, *STUDY_ARGS, "--workspace", str(workspace), "--json"],
        capture_output=True,
        text=True,
        env={**os.environ, "BIONIC_PROGRESS": "0"},
        timeout=120,
    )
    assert flatten(json.loads(again.stdout))["steps"]["calibrate"]["status"] == "skipped"
    assert _done_folders(workspace) == after
