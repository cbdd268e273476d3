"""Desirability (Derringer and Suich, J. Quality Technology 12 (1980) 214-219): several
responses optimised at once.

Each response y gets an individual desirability d in [0, 1] from its goal and limits
(`desirability`); the overall desirability D is the weighted geometric mean of the d's
(`overall_desirability`), so one unacceptable response (d = 0) makes the compromise
unacceptable.  `optimize_desirability` maximises D over the common design region of several
fitted surfaces, with Design-Expert's default limits (each response's observed min and max).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import optimize as sopt

from bionic.doe import to_coded, to_natural
from bionic.errors import DesignError
from bionic.rsm.search import Box, Goal, goal_label, parse_goal, start_points
from bionic.rsm.surface import FittedSurface

GOALS = ("min", "max", "target")


def desirability(
    y: float | np.ndarray,
    goal: str,
    low: float,
    high: float,
    target: float | None = None,
    weight: float = 1.0,
    weight_high: float | None = None,
) -> float | np.ndarray:
    """Derringer-Suich individual desirability of response value(s) `y` (a float for a float).

    - ``max``: 0 at or below `low`, ((y - low) / (high - low))^weight between, 1 at or above `high`;
    - ``min``: 1 at or below `low`, ((high - y) / (high - low))^weight between, 0 at or above `high`;
    - ``target``: 1 at `target`, ((y - low) / (target - low))^weight below it and
      ((high - y) / (high - target))^weight_high above it, 0 outside [low, high] (a target on a
      limit makes that side a step).

    `weight` (Design-Expert's 0.1-10; default 1 = linear ramp) above 1 demands values closer to
    the goal, below 1 accepts values further from it; `weight_high` is the upper ramp's weight of a
    target (default: `weight`).  Refuses low >= high, a weight <= 0, an unknown goal, a target
    goal without a target.
    """
    if goal not in GOALS:
        raise DesignError(f"desirability goal = {goal!r}: allowed are {', '.join(GOALS)}")
    low, high = float(low), float(high)
    if not low < high:
        raise DesignError(f"desirability limits ({low:g}, {high:g}): low must be below high")
    weight_high = weight if weight_high is None else weight_high
    if not (weight > 0 and weight_high > 0):
        raise DesignError(f"desirability weights ({weight:g}, {weight_high:g}): must be above 0")
    values = np.asarray(y, dtype=float)
    if goal == "max":
        d = _ramp(values - low, high - low) ** weight
    elif goal == "min":
        d = _ramp(high - values, high - low) ** weight
    else:
        if target is None:
            raise DesignError("desirability goal 'target' needs a target value")
        d = _target(values, low, high, float(target), weight, weight_high)
    return float(d) if np.ndim(y) == 0 else d


def _ramp(distance: np.ndarray, span: float) -> np.ndarray:
    return np.clip(distance / span, 0.0, 1.0)


def _target(y: np.ndarray, low: float, high: float, target: float, weight: float, weight_high: float) -> np.ndarray:
    below = _ramp(y - low, target - low) ** weight if target > low else (y >= target).astype(float)
    above = _ramp(high - y, high - target) ** weight_high if high > target else np.zeros_like(y)
    return np.where(y <= target, below, above)


def overall_desirability(ds: Sequence[float], importance: Sequence[float] | None = None) -> float:
    """D = (prod d_i^r_i)^(1 / sum r_i): the geometric mean of the individual desirabilities,
    weighted by `importance` r_i (Design-Expert's 1-5; default all 1)."""
    d = np.asarray(ds, dtype=float)
    r = np.ones_like(d) if importance is None else np.asarray(importance, dtype=float)
    if d.size == 0 or r.shape != d.shape or np.any(r <= 0):
        raise DesignError(
            f"overall desirability: {d.size} desirabilities and {r.size} importances (each above 0) needed"
        )
    return float(np.prod(d**r) ** (1.0 / r.sum()))


def _desirability(y: float, kind: str, value: float | None, lo: float, hi: float) -> float:
    """`desirability` with the positional order of earlier versions (a target of None is met)."""
    return float(desirability(y, kind, lo, hi, target=y if kind == "target" and value is None else value))


@dataclass
class DesirabilityOptimum:
    """Best compromise of several responses (Derringer-Suich overall desirability)."""

    x: dict[str, float]
    desirability: float
    responses: dict[str, dict[str, Any]]
    on_edge: bool
    edge: dict[str, str]

    def to_dict(self) -> dict[str, Any]:
        return {
            "x": self.x,
            "desirability": self.desirability,
            "responses": self.responses,
            "on_edge": self.on_edge,
            "edge": self.edge,
        }


def _common_box(surfaces: Sequence[FittedSurface]) -> Box:
    """The intersection of the surfaces' design regions, coded on the first surface's ranges."""
    first = surfaces[0]
    clo = np.max([to_coded(s.region_low, first.low, first.high) for s in surfaces], axis=0)
    chi = np.min([to_coded(s.region_high, first.low, first.high) for s in surfaces], axis=0)
    return Box(np.asarray(clo, float), np.asarray(chi, float), {})


def optimize_desirability(
    surfaces: Sequence[FittedSurface], goals: Sequence[Goal], alpha: float = 0.05
) -> DesirabilityOptimum:
    """Maximise the geometric mean of the individual desirabilities (limits: each response's
    observed min and max, Design-Expert's default) within the common design region."""
    if len(surfaces) != len(goals) or not surfaces:
        raise DesignError(f"desirability: {len(surfaces)} responses but {len(goals)} goals")
    first = surfaces[0]
    if any(s.factors != first.factors for s in surfaces[1:]):
        raise DesignError("desirability: every response must be fitted over the same factors")
    parsed = [parse_goal(g) for g in goals]
    limits = [(float(s.y.min()), float(s.y.max())) for s in surfaces]
    box = _common_box(surfaces)

    def overall(x: np.ndarray) -> float:
        natural = to_natural(x, first.low, first.high)
        ds = [
            _desirability(float(s.predict_coded(to_coded(natural, s.low, s.high))[0]), k, v, lo, hi)
            for s, (k, v), (lo, hi) in zip(surfaces, parsed, limits)
        ]
        return overall_desirability(ds)

    best_x, best_d = None, -1.0
    for start in start_points(first.coded, box.low, box.high, list(range(len(first.factors))), count=8):
        res = sopt.minimize(
            lambda x: -overall(x),
            start,
            method="Powell",
            bounds=list(zip(box.low, box.high)),
            options={"xtol": 1e-8, "ftol": 1e-12},
        )
        x = np.clip(res.x, box.low, box.high)
        d = overall(x)
        if d > best_d + 1e-12:
            best_x, best_d = x, d
    if best_x is None:  # every start gave a NaN desirability
        raise DesignError("desirability: no start point gave a finite overall desirability")
    point = {f: float(v) for f, v in zip(first.factors, np.atleast_1d(to_natural(best_x, first.low, first.high)))}
    responses = {
        s.response: _response_at(s, point, k, v, lo, hi, alpha) for s, (k, v), (lo, hi) in zip(surfaces, parsed, limits)
    }
    edge = box.edges(best_x, first.factors)
    return DesirabilityOptimum(point, best_d, responses, bool(edge), edge)


def _response_at(
    surface: FittedSurface, point: dict[str, float], kind: str, value: float | None, lo: float, hi: float, alpha: float
) -> dict[str, Any]:
    y = float(surface.predict(point)[0])
    pi = surface.prediction_interval(point, alpha)[0]
    return {
        "goal": goal_label(kind, value),
        "predicted": y,
        "interval": [float(pi[0]), float(pi[1])],
        "desirability": _desirability(y, kind, value, lo, hi),
    }
