"""The model's predictions of measured rows: row studies -> run folders -> response values.

A row's study is the base study with the row's conditions (measured.CONDITIONS) and, for a
candidate, the effect's engine values; the response is evaluated with the effect's post values
too (post-processing effects reuse the same run).  The run kind of a row is its measured kind,
mapped by the effects' ``run_kind`` (``sliding`` -> ``sliding_grit`` with third-body grit).  All folders of a batch are prepared first
(a bad row fails before any engine time), identical folders are run once, done folders are
reused (cached), and the simulator counts how many engine runs were really executed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Sequence

from bionic.engine.run import RunSpec
from bionic.engine.runner import Runner
from bionic.errors import DataError, StudyError
from bionic.geometry.stalk import second_moment_m4
from bionic.kinds import registry
from bionic.reconcile.measured import CONDITIONS, MeasuredData
from bionic.metrics.mechanisms import study_mechanism_mass_loss_mg
from bionic.metrics.wear import mass_loss_mg
from bionic.study import Study
from bionic.units import MM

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


def engine_study(study: Study, effects: Sequence[tuple[Any, float]]) -> Study:
    """`study` with only the engine values of (effect, theta) pairs: the study a run needs (post
    values change only how its outputs are read, so a run with them would be the same run)."""
    for effect, theta in effects:
        study = study.with_values(effect.engine(theta, study))
    return study


def run_kind_of(effects: Sequence[Any]) -> Callable[[str], str]:
    """The measured kind -> run kind map of several effects (their run_kind hooks composed)."""
    def kind_of(kind: str) -> str:
        for effect in effects:
            kind = effect.run_kind(kind)
        return kind
    return kind_of


def predict_response(response: str, metrics: dict[str, Any], study: Study) -> float:
    """The measured quantity `response` from a done run's metrics, post-processed per `study`."""
    if response in ("bending_modulus_Pa", "bending_stiffness_N_per_m"):
        basis = getattr(study.bending, "deflection_basis", "axis")
        stiffness = float(metrics["crosshead_stiffness_N_per_m"] if basis == "crosshead" else metrics["stiffness_N_per_m"])
        if response == "bending_stiffness_N_per_m":
            return stiffness
        span = study.bending.span_mm * MM
        inertia = second_moment_m4(study.stalk, study.bending.modulus_section)
        return stiffness * span**3 / (48.0 * inertia)
    if response == "friction_coefficient":
        return float(metrics["friction_coefficient"])
    if response == "normal_force_N":
        return float(metrics["normal_force_total_mean_N"])
    if response == "normal_force_per_contact_N":
        return float(metrics["normal_force_per_contact_mean_N"])
    if response == "mass_loss_mg":
        two_body_mg = _two_body_mass_loss_mg(metrics, study)
        if "grit_transit_work_N_m" in metrics:  # a sliding_grit run: the grains' three-body wear adds
            return two_body_mg + third_body_mass_loss_mg(metrics, study)
        return two_body_mg
    raise DataError(f"response {response!r}: no model prediction for it")


def third_body_mass_loss_mg(metrics: dict[str, Any], study: Study) -> float:
    """Three-body (grit) mass loss [mg] of a sliding_grit run at the study's K_3 = third_body_K_ratio x
    archard_K and H: K_3/H x the grains' transit work on the steel, scaled from the steady window to the
    test duration (bionic.metrics.grit; linear in K_3, so one run serves every ratio)."""
    wear = study.wear
    volume = wear.third_body_K_ratio * wear.archard_K / wear.hardness_Pa * float(metrics["grit_transit_work_N_m"])
    return mass_loss_mg(volume, float(metrics["steady_time_s"]), wear.test_duration_h,
                        study.materials.steel_density_kg_per_m3)


def _two_body_mass_loss_mg(metrics: dict[str, Any], study: Study) -> float:
    """The stalk's own wear of the steel [mg]: a selected wear mechanism, else Archard (+ Finnie)."""
    archard_mg = float(metrics["archard_mass_loss_mg"])
    volume = float(metrics["archard_volume_m3"])
    wear = study.wear
    mechanism_mg = study_mechanism_mass_loss_mg(metrics, wear)  # a wear mechanism (docs/wear-mechanisms.md)
    if mechanism_mg is not None:
        return mechanism_mg
    # Archard scales with K/H of this study; Finnie is weighted by wear.finnie_weight (metrics.wear)
    ratio = (wear.archard_K / wear.hardness_Pa) / (float(metrics["archard_K"]) / float(metrics["hardness_Pa"]))
    archard_now = volume * ratio
    combined = archard_now + wear.finnie_weight * wear.archard_K / wear.hardness_Pa * float(metrics["finnie_integral_N_m"])
    if volume <= 0:
        return 0.0 if combined <= 0 else math.nan
    return archard_mg / volume * combined


@dataclass
class Simulator:
    """Prepares, runs (cached) and reads the runs a reconcile needs; counts engine runs.

    Its own Runner (one per reconcile): --force reruns each folder once per reconcile, not again
    when a later batch reuses it; the kind of each job comes from the kinds registry."""

    session: "Session"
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

    def run(self, jobs: Sequence[tuple[str, Study]], label: str) -> list[Path]:
        """Folders of (kind, engine study) jobs, run where not done; one engine run per distinct folder."""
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

    def predict(self, data: MeasuredData, engine_studies: Sequence[Study], eval_studies: Sequence[Study],
                label: str, run_kind: Callable[[str], str] | None = None) -> tuple[list[float], list[Path]]:
        """Predictions of every observation: run engine_studies[i] (as the kind `run_kind` maps the
        row's measured kind to; default the measured kind), evaluate with eval_studies[i]."""
        obs = data.observations
        kind_of = run_kind or (lambda kind: kind)
        jobs = [(kind_of(str(obs.iloc[i]["kind"])), engine_studies[i]) for i in range(len(obs))]
        folders = self.run(jobs, label)
        values = [predict_response(str(obs.iloc[i]["response"]), self.read(jobs[i][0], folders[i]), eval_studies[i])
                  for i in range(len(obs))]
        return values, folders
