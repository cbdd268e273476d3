"""The model's predictions of measured rows: row studies -> run folders -> response values.

A row's study is the base study with the row's conditions (measured.CONDITIONS) and, for a
candidate, the effect's engine values; the response is evaluated with the effect's post values
too (post-processing effects reuse the same run).  All folders of a batch are prepared first
(a bad row fails before any engine time), identical folders are run once, done folders are
reused (cached), and the simulator counts how many engine runs were really executed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Sequence

from bionic.engine.executors import raise_for_failures
from bionic.engine.run import prepare_run
from bionic.errors import DataError, StudyError
from bionic.geometry.stalk import second_moment_m4
from bionic.units import MM
from bionic.reconcile.measured import CONDITIONS, MeasuredData
from bionic.study import Study

if TYPE_CHECKING:  # pragma: no cover
    from bionic.commands.common import Session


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
        archard_mg = float(metrics["archard_mass_loss_mg"])
        volume = float(metrics["archard_volume_m3"])
        wear = study.wear
        # Archard scales with K/H of this study; Finnie is weighted by wear.finnie_weight (metrics.wear)
        ratio = (wear.archard_K / wear.hardness_Pa) / (float(metrics["archard_K"]) / float(metrics["hardness_Pa"]))
        archard_now = volume * ratio
        combined = archard_now + wear.finnie_weight * wear.archard_K / wear.hardness_Pa * float(metrics["finnie_integral_N_m"])
        if volume <= 0:
            return 0.0 if combined <= 0 else math.nan
        return archard_mg / volume * combined
    raise DataError(f"response {response!r}: no model prediction for it")


@dataclass
class Simulator:
    """Prepares, runs (cached) and reads the runs a reconcile needs; counts engine runs."""

    session: "Session"
    seed: int = 0
    executed: int = 0
    cached: int = 0
    batches: list[dict[str, Any]] = field(default_factory=list)
    _metrics: dict[Path, dict[str, Any]] = field(default_factory=dict)
    _seen: set[Path] = field(default_factory=set)

    def spec(self, kind: str, study: Study):
        if kind == "bending":
            from bionic.workflows.bending import bending_spec

            return bending_spec(study, seed=self.seed)
        from bionic.workflows.sliding import sliding_spec

        return sliding_spec(study, seed=self.seed)

    def read(self, kind: str, folder: Path) -> dict[str, Any]:
        if folder not in self._metrics:
            if kind == "bending":
                from bionic.workflows.bending import read_bending_metrics as reader
            else:
                from bionic.workflows.sliding import read_sliding_metrics as reader
            self._metrics[folder] = dict(reader(folder))
        return self._metrics[folder]

    def run(self, jobs: Sequence[tuple[str, Study]], label: str) -> list[Path]:
        """Folders of (kind, engine study) jobs, run where not done; one engine run per distinct folder."""
        folders: list[Path] = []
        for kind, study in jobs:
            folders.append(prepare_run(self.spec(kind, study), self.session.workspace, self.session.study.name,
                                       self.session.profile))
        unique = list(dict.fromkeys(folders))
        # --force reruns each folder once per reconcile: not again when a later batch reuses it
        fresh = [f for f in unique if f not in self._seen]
        outcome_of = {}
        if fresh:
            outcome_of.update(zip(fresh, self.session.executor().run(fresh, force=self.session.force, label=label)))
        seen = [f for f in unique if f in self._seen]
        if seen:
            outcome_of.update(zip(seen, self.session.executor().run(seen, force=False, label=label)))
        outcomes = [outcome_of[f] for f in unique]
        raise_for_failures(outcomes)
        new = sum(1 for o in outcomes if o.status == "done")
        # reused: done before this reconcile (not folders this reconcile already ran or read)
        reused = sum(1 for f, o in zip(unique, outcomes) if o.status == "cached" and f not in self._seen)
        self.executed += new
        self.cached += reused
        self._seen.update(unique)
        self.batches.append({"label": label, "folders": len(unique), "executed": new, "reused_from_cache": reused})
        return folders

    def predict(self, data: MeasuredData, engine_studies: Sequence[Study], eval_studies: Sequence[Study],
                label: str) -> tuple[list[float], list[Path]]:
        """Predictions of every observation: run engine_studies[i], evaluate with eval_studies[i]."""
        obs = data.observations
        jobs = [(str(obs.iloc[i]["kind"]), engine_studies[i]) for i in range(len(obs))]
        folders = self.run(jobs, label)
        values = [predict_response(str(obs.iloc[i]["response"]), self.read(jobs[i][0], folders[i]), eval_studies[i])
                  for i in range(len(obs))]
        return values, folders
