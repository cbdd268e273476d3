"""The one run loop (engine.runner.Runner) and the one metrics cache rule (kinds.base.RunKind),
with a recording executor (no engine) and hand-made done folders."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from engine_stand_in import version_only_binary

from bionic.engine.profile import EngineProfile
from bionic.engine.run import DONE, PARAMS, RunOutcome
from bionic.engine.runner import Runner
from bionic.errors import DataError, EngineError
from bionic.kinds import registry
from bionic.kinds.base import CACHE_KEY, METRICS_FILE, Parsed, RunKind
from bionic.kinds.probe import probe_spec


class _Recorder:
    """Marks every folder done (writes done.json) and records each call."""

    def __init__(self, fail: set[int] | None = None) -> None:
        self.calls: list[dict] = []
        self.fail = fail or set()

    def run(self, folders, *, force=False, label="runs", accept=None):
        self.calls.append({"folders": list(folders), "force": force, "accept": accept})
        out = []
        for folder in folders:
            seed = json.loads((folder / PARAMS).read_text())["params"]["positions"][0]
            if any(abs(seed - s * 1e-4 - _X0) < 1e-12 for s in self.fail):
                out.append(RunOutcome(folder, "x", "failed", message="boom"))
                continue
            (folder / DONE).write_text(
                json.dumps(
                    {
                        "hash": json.loads((folder / PARAMS).read_text())["hash"],
                        "finished": len(self.calls),
                        "outputs": {},
                    }
                )
            )
            out.append(RunOutcome(folder, "x", "done"))
        return out


_X0 = probe_spec().params["positions"][0]


class _Counting(RunKind):
    """The probe deck; metrics = the seed offset of the run, parses counted."""

    name = "counting"
    template = "probe.lmp.j2"
    files = {"force": "force.txt", "print": "print.txt"}

    def __init__(self) -> None:
        super().__init__()
        self.parses = 0

    def spec(self, study, seed=0):
        spec = probe_spec(seed_offset=seed * 1e-4)
        return self.run_spec(spec.params, outputs=())

    def parse(self, folder):
        self.parses += 1
        first = json.loads((Path(folder) / PARAMS).read_text())["params"]["positions"][0]
        return Parsed({"offset": first - _X0, "note": None})


@pytest.fixture
def runner(tmp_path: Path) -> Runner:
    profile = EngineProfile(binary=version_only_binary(tmp_path))
    return Runner(tmp_path / "runs", "s", profile, _Recorder(), force=True)


def test_results_in_job_order_runs_in_the_given_order_and_accept_is_the_kinds(runner: Runner) -> None:
    kind = _Counting()
    results = runner.run(kind, [(None, 0), (None, 1), (None, 2)], order=[2, 0, 1])
    (call,) = runner.executor.calls
    assert call["folders"] == [results[2].folder, results[0].folder, results[1].folder]
    assert call["accept"] == kind.accept
    assert [r.metrics["offset"] for r in results] == pytest.approx([0.0, 1e-4, 2e-4])
    assert runner.last.executed == 3 and runner.last.reused == 0


def test_force_reruns_a_folder_once_per_runner(runner: Runner) -> None:
    kind = _Counting()
    runner.run(kind, [(None, 0), (None, 1)])
    runner.run(kind, [(None, 1), (None, 2)])
    first, second, third = runner.executor.calls
    assert first["force"] is True and len(first["folders"]) == 2
    assert second["force"] is True and len(second["folders"]) == 1  # seed 2: new to this runner
    assert third["force"] is False and len(third["folders"]) == 1  # seed 1: already rerun once


def test_duplicate_jobs_run_once_or_are_refused(runner: Runner) -> None:
    kind = _Counting()
    a, b = runner.run(kind, [(None, 3), (None, 3)])
    assert a.folder == b.folder and len(runner.executor.calls[0]["folders"]) == 1
    assert runner.last.folders == 1
    with pytest.raises(DataError, match="replicates must differ by seed"):
        runner.run(kind, [(None, 4), (None, 4)], distinct=True)


def test_a_failed_run_stops_before_any_read(tmp_path: Path) -> None:
    profile = EngineProfile(binary=version_only_binary(tmp_path))
    kind = _Counting()
    runner = Runner(tmp_path / "runs", "s", profile, _Recorder(fail={1}))
    with pytest.raises(EngineError, match="1 of 2 runs failed; first: boom"):
        runner.run(kind, [(None, 0), (None, 1)])
    assert kind.parses == 0


def test_one_cache_rule_kind_version_and_done_json(runner: Runner) -> None:
    kind = _Counting()
    ((folder, metrics),) = runner.run(kind, [(None, 5)])
    assert kind.parses == 1
    stored = json.loads((folder / METRICS_FILE).read_text())
    assert stored[CACHE_KEY] == {
        "kind": "counting",
        "version": 1,
        "done_sha256": kind.cache_stamp(folder)["done_sha256"],
    }
    assert kind.read(folder) == metrics and kind.parses == 1  # current: not parsed again
    (folder / DONE).write_text((folder / DONE).read_text().replace('"finished": 1', '"finished": 2'))
    kind.read(folder, write=False)  # a rerun (new done.json): parsed again, but nothing written
    assert kind.parses == 2 and json.loads((folder / METRICS_FILE).read_text()) == stored
    newer = _Counting()
    newer.version = 2  # a changed metric definition
    newer.read(folder)
    assert newer.parses == 1 and json.loads((folder / METRICS_FILE).read_text())[CACHE_KEY]["version"] == 2


def test_a_folder_that_is_not_done_is_not_read(tmp_path: Path) -> None:
    with pytest.raises(EngineError, match="not done"):
        _Counting().read(tmp_path)


def test_registry_finds_the_built_in_kinds_and_names_the_known_ones() -> None:
    assert {"probe", "bending", "sliding"} <= set(registry.names())
    assert registry.get("bending").template == "bending.lmp.j2"
    with pytest.raises(Exception, match=r"run kind 'grit': not a known kind \(known: bending, probe, rolling, sliding"):
        registry.get("grit")
