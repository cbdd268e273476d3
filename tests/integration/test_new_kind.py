"""Adding a run kind is one module plus its template: a free-fall kind defined in tests/
(freefall_kind.py) runs through the package's Runner and registry on the real engine, its metrics
are cached by the one rule, and a kind whose parser rejects the outputs gets failed.json, not
done.json (parse before done)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from freefall_kind import FreeFall

from bionic.engine.executors import LocalExecutor
from bionic.engine.run import DONE, FAILED
from bionic.engine.runner import Runner
from bionic.errors import EngineError
from bionic.kinds import registry
from bionic.kinds.base import CACHE_KEY, METRICS_FILE, Parsed
from bionic.study import load_study

pytestmark = pytest.mark.engine


@pytest.fixture
def freefall():
    kind = registry.register(FreeFall())
    yield kind
    registry.unregister(kind.name)


def _runner(engine, workspace: Path) -> Runner:
    return Runner(workspace, "kinds", engine, LocalExecutor(engine, workers=2, timeout_s=120, progress=False))


@pytest.mark.smoke
def test_a_kind_from_outside_the_package_runs_and_is_cached(engine, workspace: Path, freefall) -> None:
    assert "freefall" in registry.names() and registry.get("freefall") is freefall
    study = load_study(None, profile="quick")
    runner = _runner(engine, workspace)
    results = runner.run(registry.get("freefall"), [(study, 0), (study, 1)], label="free fall")
    assert [o.status for o in runner.last.outcomes] == ["done", "done"]
    for folder, metrics in results:
        # constant acceleration: the velocity-Verlet speed is exact, s = g t^2 / 2 to 0.1 %
        assert metrics["gravity_fit_m_per_s2"] == pytest.approx(9.81, rel=1e-6)
        assert metrics["fallen_m"] == pytest.approx(0.5 * 9.81 * metrics["time_s"] ** 2, rel=1e-3)
        stored = json.loads((folder / METRICS_FILE).read_text())
        assert stored[CACHE_KEY] == freefall.cache_stamp(folder)
        assert "deck.lmp" not in freefall.output_files(folder)
        assert "trajectory.txt" in (folder / "deck.lmp").read_text()  # the file name came from `files`
    again = _runner(engine, workspace).run(freefall, [(study, 0)])
    assert again[0].metrics == results[0].metrics


class _Refuses(FreeFall):
    """The same deck, but the parser finds the output unusable."""

    def parse(self, folder: Path) -> Parsed:
        raise ValueError("trajectory.txt: not the columns this kind expects")


def test_outputs_that_do_not_parse_are_a_failed_run(engine, workspace: Path) -> None:
    runner = _runner(engine, workspace)
    with pytest.raises(EngineError, match="cannot be parsed"):
        runner.run(_Refuses(), [(load_study(None, profile="quick"), 7)])
    (folder,) = runner.prepare(_Refuses(), [(load_study(None, profile="quick"), 7)])
    assert not (folder / DONE).exists()
    failed = json.loads((folder / FAILED).read_text())
    assert failed["failure"] == "EngineOutputError" and "not the columns" in failed["message"]
