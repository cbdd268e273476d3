"""Searching a fitted surface in the design region: goals (min, max, target), the optimum with
its intervals and edge flags, the reachable range, and the point that reaches a target.

The search is multi-start scipy (L-BFGS-B with the analytic gradient for extremes; Brent then
SLSQP along the contour for targets) from deterministic starts: the design points, the centre,
the corners and a fixed-seed Sobol sample.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import optimize as sopt
from scipy.stats import qmc

from bionic.doe import to_coded, to_natural
from bionic.errors import DesignError
from bionic.rsm.surface import FittedSurface
from bionic.rsm.terms import gradient_matrix, model_matrix

Goal = str | tuple[str, float]
Bounds = Mapping[str, tuple[float, float]]


@dataclass
class Optimum:
    """The best point found: natural and coded factor values, prediction and its interval."""

    goal: str
    x: dict[str, float]
    x_coded: dict[str, float]
    predicted: float
    interval: tuple[float, float]
    confidence: tuple[float, float]
    on_edge: bool
    edge: dict[str, str] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    alpha: float = 0.05

    def to_dict(self) -> dict[str, Any]:
        return {
            "goal": self.goal,
            "x": self.x,
            "x_coded": self.x_coded,
            "predicted": self.predicted,
            "interval": list(self.interval),
            "confidence_interval": list(self.confidence),
            "interval_level": 1 - self.alpha,
            "on_edge": self.on_edge,
            "edge": self.edge,
            "notes": self.notes,
        }


def parse_goal(goal: Goal) -> tuple[str, float | None]:
    """'min' | 'max' | ('target', v) | 'target:v' | 'target=v' -> (kind, value)."""
    if isinstance(goal, tuple) and len(goal) == 2 and goal[0] == "target":
        value = float(goal[1])
    elif isinstance(goal, str) and goal in ("min", "max"):
        return goal, None
    elif isinstance(goal, str) and goal.startswith("target") and goal[6:7] in (":", "=", " "):
        try:
            value = float(goal[7:])
        except ValueError:
            raise DesignError(f"goal = {goal!r}: target needs a number, e.g. target:0.15") from None
    else:
        raise DesignError(f"goal = {goal!r}: allowed are min, max, target:VALUE")
    if not math.isfinite(value):
        raise DesignError(f"goal target = {value}: must be a finite number")
    return "target", value


def goal_label(kind: str, value: float | None) -> str:
    return kind if value is None else f"target {value:.6g}"


# ------------------------------------------------------------------------------ the search box
@dataclass
class Box:
    """The coded search box and the coded values of fixed factors {factor index: value}."""

    low: np.ndarray
    high: np.ndarray
    fixed: dict[int, float]

    def free(self, k: int) -> list[int]:
        return [i for i in range(k) if i not in self.fixed]

    def full(self, z: np.ndarray, k: int) -> np.ndarray:
        """A full coded point from the free coordinates `z` and the fixed values."""
        x = np.zeros(k)
        x[self.free(k)] = z
        for i, v in self.fixed.items():
            x[i] = v
        return x

    def edges(self, x: np.ndarray, names: list[str]) -> dict[str, str]:
        """{factor: 'low' | 'high'} for free factors within 1e-4 of the box width of a limit."""
        edge: dict[str, str] = {}
        for i, name in enumerate(names):
            if i in self.fixed:
                continue
            tol = 1e-4 * (self.high[i] - self.low[i])
            if x[i] <= self.low[i] + tol:
                edge[name] = "low"
            elif x[i] >= self.high[i] - tol:
                edge[name] = "high"
        return edge


def _natural_bounds(surface: FittedSurface, bounds: Bounds | None) -> tuple[np.ndarray, np.ndarray]:
    lo_nat, hi_nat = surface.region_low.copy(), surface.region_high.copy()
    for name, pair in (bounds or {}).items():
        if name not in surface.factors:
            raise DesignError(f"bounds: {name!r} is not a factor ({', '.join(surface.factors)})")
        a, b = (float(v) for v in pair)
        if not a < b:
            raise DesignError(f"bounds {name} = ({a:g}, {b:g}): low must be below high")
        i = surface.factors.index(name)
        lo_nat[i], hi_nat[i] = a, b
    return lo_nat, hi_nat


def search_box(surface: FittedSurface, bounds: Bounds | None, fixed: Mapping[str, float] | None) -> Box:
    """The coded box of the search (the design region, narrowed by `bounds`) and the fixed factors."""
    lo_nat, hi_nat = _natural_bounds(surface, bounds)
    fixed_coded: dict[int, float] = {}
    for name, value in (fixed or {}).items():
        if name not in surface.factors:
            raise DesignError(f"fixed: {name!r} is not a factor ({', '.join(surface.factors)})")
        i = surface.factors.index(name)
        value = float(value)
        slack = 1e-12 * abs(hi_nat[i] - lo_nat[i])
        if not lo_nat[i] - slack <= value <= hi_nat[i] + slack:
            raise DesignError(f"fixed {name} = {value:g}: outside the design region [{lo_nat[i]:g}, {hi_nat[i]:g}]")
        fixed_coded[i] = float(to_coded(value, surface.low[i], surface.high[i]))
    clo = np.asarray(to_coded(lo_nat, surface.low, surface.high), dtype=float)
    chi = np.asarray(to_coded(hi_nat, surface.low, surface.high), dtype=float)
    return Box(clo, chi, fixed_coded)


def start_points(coded: np.ndarray, clo: np.ndarray, chi: np.ndarray, free: list[int], count: int = 32) -> np.ndarray:
    """Deterministic multi-start points: design points, centre, corners, a Sobol sample."""
    pts = [np.clip(coded[:, free], clo[free], chi[free])]
    pts.append(((clo[free] + chi[free]) / 2)[None, :])
    if len(free) <= 4:
        pts.append(np.array(list(itertools.product(*[(clo[i], chi[i]) for i in free]))))
    sample = qmc.Sobol(d=len(free), scramble=True, seed=12345).random(count)
    pts.append(qmc.scale(sample, clo[free], chi[free]))
    return np.unique(np.round(np.vstack(pts), 12), axis=0)


# ------------------------------------------------------------------------------ extremes
def extreme(surface: FittedSurface, sign: float, box: Box) -> np.ndarray:
    """Coded point minimising sign * y in the box (multi-start L-BFGS-B, analytic gradient)."""
    k = len(surface.factors)
    free = box.free(k)
    params = surface.params_coded
    if not free:
        return box.full(np.zeros(0), k)

    def fun(z: np.ndarray) -> tuple[float, np.ndarray]:
        x = box.full(z, k)
        value = float(model_matrix(x[None, :], surface.terms)[0] @ params)
        grad = params @ gradient_matrix(x, surface.terms)
        return sign * value, sign * grad[free]

    best_z, best_val = None, math.inf
    for start in start_points(surface.coded, box.low, box.high, free):
        res = sopt.minimize(fun, start, jac=True, method="L-BFGS-B", bounds=list(zip(box.low[free], box.high[free])))
        z = np.clip(res.x, box.low[free], box.high[free])
        val = fun(z)[0]
        if best_z is None or val < best_val - 1e-14 * max(1.0, abs(best_val)):
            best_z, best_val = z, val
    if best_z is None:  # start_points always holds the box centre; this would mean no starts at all
        raise DesignError(f"{surface.response}: the extreme search had no start points")
    return box.full(best_z, k)


def _extremes(surface: FittedSurface, box: Box) -> tuple[np.ndarray, np.ndarray, float, float]:
    xmin, xmax = extreme(surface, +1.0, box), extreme(surface, -1.0, box)
    return xmin, xmax, float(surface.predict_coded(xmin)[0]), float(surface.predict_coded(xmax)[0])


def reachable_range(
    surface: FittedSurface, fixed: Mapping[str, float] | None = None, bounds: Bounds | None = None
) -> tuple[float, float]:
    """Lowest and highest predicted response within the design region."""
    _, _, ymin, ymax = _extremes(surface, search_box(surface, bounds, fixed))
    return ymin, ymax


# ------------------------------------------------------------------------------ the optimum
def optimize(
    surface: FittedSurface,
    goal: Goal = "min",
    fixed: Mapping[str, float] | None = None,
    bounds: Bounds | None = None,
    alpha: float = 0.05,
) -> Optimum:
    """Minimise, maximise or reach a target within the design region (multi-start scipy).

    A target outside the reachable range gives the nearest reachable extreme, with a note.
    """
    kind, value = parse_goal(goal)
    box = search_box(surface, bounds, fixed)
    notes: list[str] = []
    if kind in ("min", "max"):
        x = extreme(surface, +1.0 if kind == "min" else -1.0, box)
    elif value is None:  # parse_goal gives every target a value
        raise DesignError(f"goal = {goal!r}: target needs a number, e.g. target:0.15")
    else:
        xmin, xmax, ymin, ymax = _extremes(surface, box)
        if ymin < value < ymax:
            x = solve_coded(surface, value, box, None, xmin, xmax)
        else:
            x, nearest = (xmin, ymin) if value <= ymin else (xmax, ymax)
            if not math.isclose(value, nearest, rel_tol=1e-9, abs_tol=1e-12):
                notes.append(
                    f"target {value:.6g} is outside the reachable range [{ymin:.6g}, {ymax:.6g}]"
                    f" of {surface.response} in the design region: the nearest extreme is given"
                )
    return optimum_at(surface, x, goal_label(kind, value), box, alpha, notes)


def optimum_at(surface: FittedSurface, x: np.ndarray, goal: str, box: Box, alpha: float, notes: list[str]) -> Optimum:
    """The Optimum record of a coded point: prediction, intervals, edge flags and notes."""
    natural = np.atleast_1d(to_natural(x, surface.low, surface.high))
    point = {f: float(v) for f, v in zip(surface.factors, natural)}
    pi = surface.prediction_interval(point, alpha)[0]
    ci = surface.confidence_interval(point, alpha)[0]
    edge = box.edges(x, surface.factors)
    if edge:
        where = ", ".join(f"{k} at its {v} limit ({point[k]:.6g})" for k, v in edge.items())
        notes = notes + [
            f"the optimum lies on the edge of the design region ({where}): the true "
            f"optimum may lie outside the studied range"
        ]
    return Optimum(
        goal,
        point,
        {f: float(v) for f, v in zip(surface.factors, x)},
        float(surface.predict_coded(x)[0]),
        (float(pi[0]), float(pi[1])),
        (float(ci[0]), float(ci[1])),
        bool(edge),
        edge,
        notes,
        alpha,
    )


# ------------------------------------------------------------------------------ targets
def solve_target(
    surface: FittedSurface,
    target: float,
    fixed: Mapping[str, float] | None = None,
    bounds: Bounds | None = None,
    prefer: Mapping[str, float] | None = None,
) -> dict[str, float]:
    """Natural factor values inside the design region where the prediction equals `target`.

    Of all such points the one closest (in coded units) to `prefer` (default: the region's
    centre) is returned.  A target outside the reachable range raises DesignError naming it.
    """
    target = float(target)
    if not math.isfinite(target):
        raise DesignError(f"target = {target}: must be a finite number")
    box = search_box(surface, bounds, fixed)
    xmin, xmax, ymin, ymax = _extremes(surface, box)
    tol = 1e-9 * max(abs(ymin), abs(ymax), 1e-300)
    if not ymin - tol <= target <= ymax + tol:
        ranges = ", ".join(
            f"{f} {to_natural(box.low[i], surface.low[i], surface.high[i]):.6g}.."
            f"{to_natural(box.high[i], surface.low[i], surface.high[i]):.6g}"
            for i, f in enumerate(surface.factors)
            if i not in box.fixed
        )
        raise DesignError(
            f"target {surface.response} = {target:.6g} is outside the range the design region "
            f"can reach, [{ymin:.6g}, {ymax:.6g}] ({ranges}): widen the factor ranges"
        )
    pref = None
    if prefer is not None:
        centre = {f: prefer.get(f, (surface.low[i] + surface.high[i]) / 2) for i, f in enumerate(surface.factors)}
        pref = surface._coded_points(centre)[0]
    x = solve_coded(surface, target, box, pref, xmin, xmax)
    natural = np.atleast_1d(to_natural(x, surface.low, surface.high))
    return {f: float(v) for f, v in zip(surface.factors, natural)}


def solve_coded(
    surface: FittedSurface, target: float, box: Box, pref: np.ndarray | None, xmin: np.ndarray, xmax: np.ndarray
) -> np.ndarray:
    """A coded point with prediction = target, closest to `pref` (default: box centre).

    A root always exists on the segment from the minimiser to the maximiser (the box is
    convex and the polynomial continuous): bisection gives a guaranteed start, then SLSQP
    moves along the contour towards the preferred point.
    """
    scale = max(abs(float(surface.predict_coded(xmax)[0]) - float(surface.predict_coded(xmin)[0])), 1e-300)

    def g(x: np.ndarray) -> float:
        return (float(surface.predict_coded(x)[0]) - target) / scale

    if abs(g(xmin)) < 1e-12:
        root = xmin
    elif abs(g(xmax)) < 1e-12:
        root = xmax
    else:
        t = sopt.brentq(lambda s: g(xmin + s * (xmax - xmin)), 0.0, 1.0, xtol=1e-14, rtol=1e-14)
        root = xmin + t * (xmax - xmin)
    if not box.free(len(surface.factors)):
        return root
    centre = (box.low + box.high) / 2 if pref is None else pref
    return _closest_on_contour(surface, g, scale, box, root, centre)


def _closest_on_contour(
    surface: FittedSurface, g: Any, scale: float, box: Box, root: np.ndarray, centre: np.ndarray
) -> np.ndarray:
    """From `root` (on the contour g = 0), the contour point nearest `centre` (SLSQP, multi-start)."""
    k = len(surface.factors)
    free = box.free(k)
    params = surface.params_coded
    width = np.maximum(box.high[free] - box.low[free], 1e-300)

    def dist(z: np.ndarray) -> tuple[float, np.ndarray]:
        d = (z - centre[free]) / width
        return float(d @ d), 2 * d / width

    def con(z: np.ndarray) -> float:
        return g(box.full(z, k))

    def con_jac(z: np.ndarray) -> np.ndarray:
        return (params @ gradient_matrix(box.full(z, k), surface.terms))[free] / scale

    best, best_d = root, dist(root[free])[0]
    for start in [root[free]] + list(start_points(surface.coded, box.low, box.high, free, count=8)):
        res = sopt.minimize(
            dist,
            start,
            jac=True,
            method="SLSQP",
            bounds=list(zip(box.low[free], box.high[free])),
            constraints=[{"type": "eq", "fun": con, "jac": con_jac}],
            options={"ftol": 1e-14, "maxiter": 300},
        )
        z = np.clip(res.x, box.low[free], box.high[free])
        if abs(con(z)) < 1e-9 and dist(z)[0] < best_d - 1e-12:
            best, best_d = box.full(z, k), dist(z)[0]
    return best
