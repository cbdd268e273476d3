"""The job index (engine.job_index): a rerun finds a prepared run folder without building its
set-up, and never a wrong one (another study, seed, code or engine; a tampered entry)."""

from __future__ import annotations

from pathlib import Path

import pytest
from engine_stand_in import version_only_binary

from bionic.engine import job_index
from bionic.engine.profile import EngineProfile
from bionic.engine.run import PARAMS, prepare_run
from bionic.engine.runner import Runner
from bionic.kinds import registry
from bionic.kinds.sliding import SlidingKind
from bionic.study import load_study


class _CountingSliding(SlidingKind):
    """The package's sliding kind, counting how often its set-up is built."""

    def __init__(self) -> None:
        super().__init__()
        self.built = 0

    def spec(self, study, seed=0):
        self.built += 1
        return super().spec(study, seed)


# the counting subclass is defined here, not in the package: give it the package's module so the
# index treats it as the package's sliding kind (the set-up code is the package's)
_CountingSliding.__module__ = SlidingKind.__module__


@pytest.fixture
def study():
    return load_study(None, profile="quick", overrides=["sliding.stalk_length_mm=20"])


def _runner(tmp_path: Path, version: str = "3.8.0") -> Runner:
    profile = EngineProfile(binary=version_only_binary(tmp_path, version))
    return Runner(tmp_path / "runs", "s", profile, executor=None)  # type: ignore[arg-type]  # prepare only


def test_a_second_prepare_finds_the_folder_without_building_the_set_up(tmp_path: Path, study) -> None:
    kind = _CountingSliding()
    first = _runner(tmp_path).prepare(kind, [(study, 0), (study, 1)])
    assert kind.built == 2
    again = _runner(tmp_path).prepare(kind, [(study, 0), (study, 1)])
    assert again == first and kind.built == 2
    # the folder the index returns is the one the full set-up names (the run identity is unchanged)
    runner = _runner(tmp_path)
    direct = prepare_run(registry.get("sliding").spec(study, 0), tmp_path / "direct", "s", runner.profile)
    assert direct.name == first[0].name and _hash(direct) == _hash(first[0])


def _hash(folder: Path) -> str:
    import json

    return json.loads((folder / PARAMS).read_text())["hash"]


def test_another_study_seed_engine_or_code_builds_the_set_up(
    tmp_path: Path, study, monkeypatch: pytest.MonkeyPatch
) -> None:
    kind = _CountingSliding()
    (base,) = _runner(tmp_path).prepare(kind, [(study, 0)])
    (other_seed,) = _runner(tmp_path).prepare(kind, [(study, 3)])
    (other_study,) = _runner(tmp_path).prepare(kind, [(study.with_values({"sliding.load_N": 0.6}), 0)])
    assert kind.built == 3 and len({base, other_seed, other_study}) == 3
    (other_engine,) = _runner(tmp_path, version="3.8.1").prepare(kind, [(study, 0)])
    assert kind.built == 4 and other_engine != base  # the engine version is in the run's identity too
    monkeypatch.setattr(job_index, "code_fingerprint", lambda: "edited")
    (same,) = _runner(tmp_path).prepare(kind, [(study, 0)])
    assert kind.built == 5 and same == base  # edited code: rebuilt, and here the same run


def test_a_tampered_or_stale_entry_is_ignored(tmp_path: Path, study) -> None:
    kind = _CountingSliding()
    runner = _runner(tmp_path)
    (folder,) = runner.prepare(kind, [(study, 0)])
    key = job_index.job_key(kind, study, 0, runner.profile.version())
    assert key is not None
    entry = runner.workspace / job_index.INDEX_DIR / "s" / "sliding" / key
    assert entry.is_file() and sorted(p.name for p in folder.parent.iterdir()) == [folder.name]
    for bad in ("../../../etc", "sliding-000000000000", "bending-" + folder.name.split("-")[1], ""):
        entry.write_text(bad + "\n")
        assert job_index.lookup(runner.workspace, "s", kind, key) is None, bad
    entry.write_text(folder.name + "\n")
    (folder / PARAMS).write_text('{"hash": "0123456789abcdef"}')  # the folder now holds another run
    assert job_index.lookup(runner.workspace, "s", kind, key) is None
    (rebuilt,) = runner.prepare(kind, [(study, 0)])
    assert rebuilt == folder and kind.built == 2 and _hash(folder).startswith(folder.name.split("-")[1])


def test_kinds_from_outside_the_package_are_not_indexed(study) -> None:
    class Outside(SlidingKind):
        pass

    assert job_index.job_key(Outside(), study, 0, "v") is None
    assert job_index.job_key(SlidingKind(), None, 0, "v") is None
    assert job_index.job_key(SlidingKind(), study, 0, "v") == job_index.job_key(SlidingKind(), study, 0, "v")


def test_the_code_fingerprint_covers_the_templates(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import shutil

    from bionic import decks

    copy = tmp_path / "templates"
    shutil.copytree(decks.templates_dir(), copy)
    monkeypatch.setattr(decks, "templates_dir", lambda: copy)
    job_index.code_fingerprint.cache_clear()
    try:
        before = job_index.code_fingerprint()
        deck = copy / "sliding.lmp.j2"
        deck.write_text(deck.read_text() + "\n# an edit\n")
        job_index.code_fingerprint.cache_clear()
        assert job_index.code_fingerprint() != before
    finally:
        job_index.code_fingerprint.cache_clear()
