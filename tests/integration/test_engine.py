"""The engine layer against the real LIGGGHTS binary: a tiny deck runs and is read back, and
every failure path gives a clear message and failed.json, never done.json."""

from __future__ import annotations

import json
import subprocess
import time
from pathlib import Path

import psutil
import pytest

from bionic.engine.executors import LocalExecutor
from bionic.engine.profile import EngineProfile
from bionic.engine.run import DONE, FAILED, execute_folder, prepare_run
from bionic.errors import EngineOutputError, EngineRunError, EngineTimeout
from bionic.kinds.probe import probe_spec, read_probe, square_plate_stl

pytestmark = pytest.mark.engine


def _processes_in(folder: Path) -> list[int]:
    """Processes whose working directory is the run folder (a killed engine leaves none)."""
    found = []
    for proc in psutil.process_iter(["cwd"]):
        if (proc.info.get("cwd") or "") == str(folder):
            found.append(proc.pid)
    return found


@pytest.mark.smoke
def test_tiny_deck_runs_and_reads_back_force_balance(engine: EngineProfile, workspace: Path) -> None:
    """Settled spheres on a plate: the wall carries their weight (within 1 %)."""
    spec = probe_spec(spheres=3, steps=8000)
    folder = prepare_run(spec, workspace, "t", engine)
    outcome = execute_folder(folder, engine)
    assert outcome.status == "done" and outcome.engine_loop_time_s > 0
    result = read_probe(folder, spec)
    assert result.wall_force_N == pytest.approx(result.weight_N, rel=0.01)
    done = json.loads((folder / DONE).read_text())
    assert done["exit_code"] == 0 and set(done["outputs"]) == {"force.txt", "print.txt"}
    for name in ("params.json", "deck.lmp", "stdout.txt", "log.liggghts"):
        assert (folder / name).is_file()


def test_mesh_plate_with_matching_triangle_count(engine: EngineProfile, workspace: Path) -> None:
    spec = probe_spec(mesh_stl=square_plate_stl(0.012), mesh_triangles=2)
    folder = prepare_run(spec, workspace, "t", engine)
    assert execute_folder(folder, engine).status == "done"
    assert read_probe(folder, spec).wall_force_N == pytest.approx(read_probe(folder, spec).weight_N, rel=0.01)


@pytest.mark.smoke
def test_error_line_from_a_bad_style(engine: EngineProfile, workspace: Path) -> None:
    folder = prepare_run(probe_spec(wall_model="hertzz"), workspace, "t", engine)
    with pytest.raises(EngineRunError, match=r"exited with code 1: ERROR: Fix wall/gran \(id floor\): Invalid model"):
        execute_folder(folder, engine)
    failed = json.loads((folder / FAILED).read_text())
    assert failed["error_line"].startswith("ERROR: Fix wall/gran") and failed["log_tail"]
    assert not (folder / DONE).exists()


def test_missing_output(engine: EngineProfile, workspace: Path) -> None:
    folder = prepare_run(probe_spec(extra_outputs=("never_written.txt",)), workspace, "t", engine)
    with pytest.raises(EngineOutputError, match="expected output never_written.txt is missing or empty"):
        execute_folder(folder, engine)
    assert (folder / FAILED).exists() and not (folder / DONE).exists()


@pytest.mark.smoke
def test_truncated_mesh_is_caught_by_the_triangle_count(engine: EngineProfile, workspace: Path) -> None:
    """A truncated STL loads silently with exit code 0 (facts file); the log's count gives it away."""
    full = square_plate_stl(0.012)
    truncated = full[: full.index("endfacet") + len("endfacet")] + "\nendsolid plate\n"
    folder = prepare_run(probe_spec(mesh_stl=truncated, mesh_triangles=2), workspace, "t", engine)
    with pytest.raises(EngineOutputError, match="mesh plate: engine read 1 triangles, 2 were written"):
        execute_folder(folder, engine)
    assert not (folder / DONE).exists()


def test_timeout_with_the_real_engine(engine: EngineProfile, workspace: Path) -> None:
    folder = prepare_run(probe_spec(steps=50_000_000), workspace, "t", engine)
    started = time.perf_counter()
    with pytest.raises(EngineTimeout):
        execute_folder(folder, engine, timeout_s=2.0)
    assert time.perf_counter() - started < 15
    assert json.loads((folder / FAILED).read_text())["failure"] == "EngineTimeout"
    assert _processes_in(folder) == []


def test_rerunning_a_finished_batch_launches_no_engine(
    engine: EngineProfile, workspace: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    folders = [prepare_run(probe_spec(steps=2000, seed_offset=i * 1e-4), workspace, "t", engine) for i in range(3)]
    first = LocalExecutor(engine, workers=2, progress=False).run(folders)
    assert [o.status for o in first] == ["done"] * 3

    def no_engine(*args: object, **kwargs: object) -> None:
        raise AssertionError("an engine process was launched for a finished run")

    monkeypatch.setattr(subprocess, "Popen", no_engine)
    started = time.perf_counter()
    again = LocalExecutor(engine, workers=2, progress=False).run(folders)
    assert [o.status for o in again] == ["cached"] * 3
    assert time.perf_counter() - started < 2.0
