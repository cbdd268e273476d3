"""Shared fixtures. Engine tests use the real LIGGGHTS binary; they fail (never skip) without it."""

from __future__ import annotations

import os
import resource
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from bionic.engine.executors import LocalExecutor
from bionic.engine.profile import EngineProfile

os.environ.setdefault("BIONIC_PROGRESS", "0")
FIXTURES = Path(__file__).parent / "fixtures"
#: CPU seconds of the heaviest engine test modules (engine runs included), measured with
#: `BIONIC_TEST_CPU=FILE make test-engine` on 2 cores (2026-12-21, after the cuts of commit 04b5d52);
#: only their order matters (see below)
ENGINE_CPU_S = {
    "test_reconcile_honesty.py": 131.0,
    "test_reconcile.py": 105.0,
    "test_reconcile_wear_hidden.py": 102.0,
    "test_sliding_rigid.py": 96.0,
    "test_sliding_modes.py": 83.0,
    "test_calibrate.py": 57.0,
    "test_doe_sliding.py": 47.0,
    "test_dask.py": 43.0,
    "test_reconcile_sliding.py": 41.0,
    "test_sliding_pushed.py": 37.0,
    "test_report_study.py": 35.0,
    "test_reconcile_wear.py": 32.0,
    "test_resume.py": 31.0,
    "test_bending_physics.py": 30.0,
    "test_sliding_physics.py": 22.0,
}
INTEGRATION = Path(__file__).parent / "integration"


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Every test under tests/integration runs the real engine: mark it `engine` (a module that
    forgets `pytestmark` would otherwise slip into the unit tier), and a `smoke` test is always
    an engine test too."""
    for item in items:
        if INTEGRATION in Path(str(item.fspath)).parents:
            item.add_marker(pytest.mark.engine)
    # the heaviest engine modules first: xdist hands whole modules (--dist loadfile) to the worker
    # that is free, in this order, so the longest go first and no module is left running alone
    position = {id(item): index for index, item in enumerate(items)}
    items.sort(key=lambda item: (-ENGINE_CPU_S.get(Path(str(item.fspath)).name, 0.0), position[id(item)]))


def _cpu_s() -> float:
    """CPU seconds of this process and of its finished children (the engine runs it waited for)."""
    own, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item: pytest.Item, nextitem: pytest.Item | None) -> Iterator[None]:
    """`BIONIC_TEST_CPU=FILE` appends each test's CPU seconds (setup + call + teardown, engine runs
    included) and wall seconds to FILE: a test's cost that does not depend on how busy the machine
    is (wall time does), so the next test to make cheaper is found on a shared machine."""
    record = os.environ.get("BIONIC_TEST_CPU")
    cpu0, wall0 = _cpu_s(), time.perf_counter()
    yield
    if record:
        with open(record, "a", encoding="utf-8") as out:
            out.write(f"{item.nodeid}\t{_cpu_s() - cpu0:.1f}\t{time.perf_counter() - wall0:.1f}\n")


@pytest.fixture(scope="session")
def engine() -> EngineProfile:
    """The real engine profile (PATH or BIONIC_LIGGGHTS)."""
    profile = EngineProfile.from_environment()
    profile.resolve_binary()  # raises EngineNotFound with install instructions
    return profile


@pytest.fixture
def workspace(tmp_path: Path) -> Path:
    folder = tmp_path / "runs"
    folder.mkdir()
    return folder


@pytest.fixture
def executor(engine: EngineProfile) -> LocalExecutor:
    return LocalExecutor(engine, workers=2, timeout_s=600, progress=False)


@pytest.fixture
def fixtures() -> Path:
    return FIXTURES


def shared_runs_folder(factory: pytest.TempPathFactory) -> Path:
    """The one engine-run workspace of this pytest session, shared by every module and every
    xdist worker: run folders are content-addressed (hash of parameters, deck, inputs, engine),
    so a run two modules ask for is simulated once, and the run folder's lock lets one worker
    run it while the other waits and reuses it. `BIONIC_TEST_RUNS=DIR` keeps the runs between
    sessions (development only: CI starts from an empty folder, so every run is real there)."""
    named = os.environ.get("BIONIC_TEST_RUNS")
    if named:
        folder = Path(named)
    else:
        base = factory.getbasetemp()
        # under xdist each worker has basetemp .../popen-gwN; their parent is the session's root
        root = base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base
        folder = root / "shared-engine-runs"
    folder.mkdir(parents=True, exist_ok=True)
    return folder


@pytest.fixture(scope="session")
def shared_runs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Workspace for engine runs that any test may reuse (see `shared_runs_folder`). Tests of
    caching, resuming, failures or study-level outputs keep their own `workspace`."""
    return shared_runs_folder(tmp_path_factory)
