"""A reconcile simulator without the engine, shared by the reconcile unit tests: one invented run
per distinct (kind, study), its metrics from the test's own law `metrics(kind, study)`; every job
is recorded and counted as executed, so a test can check which runs a reconcile asks for."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from bionic.reconcile.simulate import Simulator
from bionic.study import Study

Metrics = Callable[[str, Study], dict[str, float]]


def _no_metrics(kind: str, study: Study) -> dict[str, float]:
    raise NotImplementedError("FakeSimulator needs metrics=<the test's invented law>")


@dataclass
class FakeSimulator(Simulator):
    """Runs nothing: each distinct (kind, study) gets a folder name and `metrics(kind, study)`."""

    metrics: Metrics = _no_metrics
    jobs: list[tuple[str, Study]] = field(default_factory=list)
    _folders: dict[tuple[str, str], Path] = field(default_factory=dict)
    _by_folder: dict[Path, dict[str, Any]] = field(default_factory=dict)

    def run(self, jobs: Sequence[tuple[str, Study]], label: str) -> list[Path]:
        out = []
        for kind, study in jobs:
            key = (kind, study.model_dump_json())
            if key not in self._folders:
                self._folders[key] = Path(f"/fake/{kind}-{len(self._folders)}")
                self._by_folder[self._folders[key]] = self.metrics(kind, study)
                self.jobs.append((kind, study))
                self.executed += 1
            out.append(self._folders[key])
        return out

    def read(self, kind: str, folder: Path) -> dict[str, Any]:
        return self._by_folder[folder]

    @property
    def _seen(self) -> frozenset[Path]:
        """The distinct invented runs (a real Simulator asks its Runner)."""
        return frozenset(self._folders.values())
