"""The set-up every reconcile computation shares: measured rows -> row studies, simulator, problem.

`set_up` is used by the workflow (`reconcile`), the confusion matrix and the synthetic data: one
place turns the measured conditions into the studies of their rows and starts the simulator.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from bionic.reconcile.effects import Effect
from bionic.reconcile.measured import MeasuredData
from bionic.reconcile.problem import Problem
from bionic.reconcile.scales import SCALES, Calibrator, with_scale_response
from bionic.reconcile.simulate import Point, Simulator, engine_study, predict_response, row_study, run_kind_of
from bionic.study import Study

if TYPE_CHECKING:  # pragma: no cover
    from bionic.session import Session


@dataclass
class Setup:
    """Measured data, the study of each observation's row and the simulator of one computation."""

    session: Session
    data: MeasuredData
    labels: list[str]
    rows: list[Study]
    sim: Simulator

    @property
    def base(self) -> Study:
        return self.session.study

    def rows_of(self, study: Study) -> list[Study]:
        """The row studies of `study` (another model) at the measured conditions."""
        return [row_study(study, self.data.condition_values(i), self.labels[i]) for i in range(self.data.n)]

    def point(self, effects: Sequence[tuple[Effect, float]] = (), label: str = "reconcile: base model") -> Point:
        """The base model with (effect, theta) pairs switched on: rows, engine rows, run kinds."""
        if not effects:
            return Point(self.rows, self.rows, label=label)
        study = self.base
        for effect, theta in effects:
            study = effect.apply(study, theta)
        return Point(
            self.rows_of(study),
            self.rows_of(engine_study(self.base, effects)),
            run_kind_of([e for e, _ in effects]),
            label,
            any(e.scale_nonlinear for e, _ in effects),
        )

    def predict(self, point: Point) -> np.ndarray:
        """Real predictions of every observation at `point` (cached runs); at a point with an effect
        nonlinear in a scale, as a ScaleDependent (the same runs read at any scale factor)."""
        values, folders = self.sim.predict(self.data, point)
        if not point.scale_nonlinear:
            return np.array(values)
        obs = self.data.observations
        kinds = [point.run_kind(str(obs.iloc[i]["kind"])) for i in range(self.data.n)]
        responses = [str(r) for r in obs["response"]]
        metrics = [self.sim.read(kinds[i], folders[i]) for i in range(self.data.n)]

        def at_scale(name: str, factor: float) -> np.ndarray:
            scale = SCALES[name]
            return np.array(
                [
                    predict_response(responses[i], metrics[i], scale.times(point.rows[i], factor), kinds[i])
                    for i in range(self.data.n)
                ]
            )

        return with_scale_response(np.array(values), at_scale)

    def problem(
        self, y: np.ndarray, s: np.ndarray, *, sigma_known: bool = True, scales: Sequence[str] | None = None
    ) -> Problem:
        """The observations y +- s at these rows, with the named scales calibrated (default: all)."""
        obs = self.data.observations
        responses = tuple(str(r) for r in obs["response"])
        chosen = [SCALES[nm] for nm in (scales if scales is not None else list(SCALES))]
        cal = Calibrator(y, s, responses, self.rows, chosen, sigma_known)
        conditions = obs[self.data.conditions].copy() if self.data.conditions else pd.DataFrame(index=obs.index)
        return Problem(
            np.asarray(y, float),
            np.asarray(s, float),
            sigma_known,
            responses,
            conditions,
            tuple(self.labels),
            cal if cal.k else None,
        )


def set_up(session: Session, data: MeasuredData, *, seed: int = 0, simulator: Simulator | None = None) -> Setup:
    """The rows of `data` on the session's study and a simulator (placement seed `seed`)."""
    labels = [str(v) for v in data.observations["label"]]
    rows = [row_study(session.study, data.condition_values(i), labels[i]) for i in range(data.n)]
    return Setup(session, data, labels, rows, simulator or Simulator(session, seed=seed))
