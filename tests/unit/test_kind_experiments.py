"""Which run kinds a command offers comes from the kinds themselves (the registry), not a list."""

from __future__ import annotations

from pathlib import Path

import pytest

from bionic.kinds import registry
from bionic.kinds.base import Parsed, RunKind
from bionic.workflows.sliding import HEADLINE, headline, sliding_kinds


class _PluginSliding(RunKind):
    """A kind of the sliding test living outside the package (never run here)."""

    name = "plugin_sliding_probe"
    experiment = "sliding"
    headline = ("plugin_metric_N", HEADLINE[0])

    def parse(self, folder: Path) -> Parsed:  # pragma: no cover - not run
        return Parsed({})


@pytest.fixture
def plugin_kind():
    kind = registry.register(_PluginSliding())
    yield kind
    registry.unregister(kind.name)


def test_sliding_kinds_are_the_sliding_experiment_kinds() -> None:
    kinds = sliding_kinds()
    assert "sliding" in kinds and "sliding_grit" in kinds
    assert "bending" not in kinds and "probe" not in kinds
    assert registry.of_experiment("bending") == ["bending"]


def test_a_registered_kind_is_offered_and_prints_its_own_headline(plugin_kind: RunKind) -> None:
    assert plugin_kind.name in sliding_kinds()
    printed = headline(plugin_kind.name)
    assert printed[: len(HEADLINE)] == HEADLINE
    assert printed.count(HEADLINE[0]) == 1 and printed[-1] == "plugin_metric_N"


def test_grit_kind_prints_its_grain_metrics() -> None:
    assert "grit_load_mean_N" in headline("sliding_grit") and "grit_load_mean_N" not in headline("sliding")


def test_simulate_refuses_a_kind_of_another_experiment(capsys) -> None:
    from bionic.app import main

    assert main(["simulate", "--kind", "bending"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--kind 'bending'" in err[0] and "sliding_grit" in err[0]
