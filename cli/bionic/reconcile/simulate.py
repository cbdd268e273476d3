"""The model's predictions of measured rows: row studies -> run folders -> response values.

A row's study is the base study with the row's conditions (measured.CONDITIONS) and, for a
candidate, the effect's engine values; the response is evaluated with the effect's post values
too (post-processing effects reuse the same run).  The run kind of a row is its measured kind,
mapped by the effects' ``run_kind`` (an effect may need a run kind of its own).  The
response reads itself from the run (responses.py); a run of an effect's own kind adds what the
effect adds (Effect.adds: the grains' wear).  All folders of a batch are prepared first
(a bad row fails before any engine time), identical folders are run once, done folders are
reused (cached), and the simulator counts how many engine runs were really executed.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from bionic.engine.run import RunSpec
from bionic.engine.runner import Runner
from bionic.errors import DataError, StudyError
from bionic.kinds import registry
from bionic.reconcile.effects import LIBRARY, Effect
from bionic.reconcile.measured import CONDITIONS, MeasuredData
from bionic.reconcile.responses import RESPONSES
from bionic.study import Study

if TYPE_CHECKING:  # pragma: no cover
    from bionic.session import Session


def row_study(base: Study, conditions: dict[str, Any], label: str = "row") -> Study:
    """The base study with one row's measured conditions applied (validated)."""
    values: dict[str, Any] = {}
    for name, value in conditions.items():
        values.update(CONDITIONS[name].to_study(value))
    if not values:
        return base
    try:
        return base.with_values(values)
    except StudyError as exc:
        raise DataError(f"measured {label}: its conditions do not make a valid study: {exc}") from None


def engine_study(study: Study, effects: Sequence[tuple[Effect, float]]) -> Study:
    """`study` with only the engine values of (effect, theta) pairs: the study a run needs (post
    values change only how its outputs are read, so a run with them would be the same run)."""
    for effect, theta in effects:
        study = study.with_values(effect.engine(theta, study))
    return study


def run_kind_of(effects: Sequence[Effect]) -> Callable[[str], str]:
    """The measured kind -> run kind map of several effects (their run_kind hooks composed)."""

    def kind_of(kind: str) -> str:
        for effect in effects:
            kind = effect.run_kind(kind)
        return kind

    return kind_of


#: study fields that change how a run is read, never the run: a row's value is set back to the base
#: study's before its run is built (one run serves every weighing time), and the response scales to
#: it (responses.two_body_mass_loss_mg)
READ_ONLY_FIELDS: tuple[str, ...] = ("wear.test_duration_h",)


def _same_kind(kind: str) -> str:
    return kind


@dataclass(frozen=True)
class Point:
    """The studies one set of predictions is made with (the base model or a reconciled one): per
    observation the study its response is evaluated with (all values), the study that is run
    (engine values only: post values change how a run is read, not the run) and the measured kind
    -> run kind map."""

    rows: list[Study]
    engine_rows: list[Study]
    run_kind: Callable[[str], str] = _same_kind
    label: str = "reconcile: base model"
    scale_nonlinear: bool = False  # an effect at this point is not proportional to a scale (Setup.predict)


def predict_response(response: str, metrics: Mapping[str, Any], study: Study, run_kind: str | None = None) -> float:
    """The measured quantity `response` from a done run's metrics, post-processed per `study`; a run
    of an effect's own kind (`run_kind`) adds what that effect's mechanism adds (Effect.adds)."""
    spec = RESPONSES.get(response)
    if spec is None or spec.predict is None:
        raise DataError(f"response {response!r}: no model prediction for it")
    value = spec.predict(metrics, study)
    if run_kind is not None:
        value += sum(
            effect.adds(response, metrics, study) for effect in LIBRARY.values() if effect.own_run_kind(run_kind)
        )
    return value


@dataclass
class Simulator:
    """Prepares, runs (cached) and reads the runs a reconcile needs; counts engine runs.

    Its own Runner (one per reconcile): --force reruns each folder once per reconcile, not again
    when a later batch reuses it; the kind of each job comes from the kinds registry."""

    session: Session
    seed: int = 0
    executed: int = 0
    cached: int = 0
    batches: list[dict[str, Any]] = field(default_factory=list)
    _metrics: dict[Path, dict[str, Any]] = field(default_factory=dict)
    _runner: Runner | None = None

    @property
    def _seen(self) -> frozenset[Path]:
        """Distinct folders this reconcile has run or reused (reconcile.workflow reports the count)."""
        return self.runner.touched

    @property
    def runner(self) -> Runner:
        if self._runner is None:
            self._runner = self.session.new_runner()
        return self._runner

    def spec(self, kind: str, study: Study) -> RunSpec:
        return registry.get(kind).spec(study, self.seed)

    def read(self, kind: str, folder: Path) -> dict[str, Any]:
        if folder not in self._metrics:
            self._metrics[folder] = dict(registry.get(kind).read(folder))
        return self._metrics[folder]

    def run_study(self, study: Study) -> Study:
        """The study a row's run is built from: its READ_ONLY_FIELDS at the base study's values."""
        base = self.session.study
        values = {f: base.get(f) for f in READ_ONLY_FIELDS if study.get(f) != base.get(f)}
        return study.with_values(values) if values else study

    def run(self, jobs: Sequence[tuple[str, Study]], label: str) -> list[Path]:
        """Folders of (kind, engine study) jobs, run where not done; one engine run per distinct folder
        (a row's weighing time is not part of its run: `run_study`)."""
        jobs = [(kind, self.run_study(study)) for kind, study in jobs]
        by_kind: dict[str, list[int]] = {}
        for index, (kind, _) in enumerate(jobs):
            by_kind.setdefault(kind, []).append(index)
        folders: list[Path] = [Path()] * len(jobs)
        executed = reused = distinct = 0
        for kind, indices in by_kind.items():
            results = self.runner.run(registry.get(kind), [(jobs[i][1], self.seed) for i in indices], label=label)
            for i, (folder, metrics) in zip(indices, results):
                folders[i] = folder
                self._metrics[folder] = dict(metrics)
            batch = self.runner.last
            executed, reused, distinct = executed + batch.executed, reused + batch.reused, distinct + batch.folders
        self.executed += executed
        self.cached += reused
        self.batches.append({"label": label, "folders": distinct, "executed": executed, "reused_from_cache": reused})
        return folders

    def predict(self, data: MeasuredData, point: Point) -> tuple[list[float], list[Path]]:
        """Predictions of every observation at `point`: run its engine row as the kind its run_kind
        maps the measured kind to, evaluate with its row study."""
        obs = data.observations
        jobs = [(point.run_kind(str(obs.iloc[i]["kind"])), point.engine_rows[i]) for i in range(len(obs))]
        folders = self.run(jobs, point.label)
        values = [
            predict_response(str(obs.iloc[i]["response"]), self.read(jobs[i][0], folders[i]), point.rows[i], jobs[i][0])
            for i in range(len(obs))
        ]
        return values, folders
