"""The candidates' models: each applicable effect's predictions of every observation over its parameter.

`simulate_candidates` makes the base predictions at a `Point` (the base model or a reconciled one)
and, per applicable effect, its signature runs on top of it (real runs, all in one batch so two
engines stay busy): a post-processing effect is exact from the same runs (or from one run per
condition of the kind it switches to), an engine effect is interpolated per row between its
simulated grid and the base model (the effect's neutral coordinate).

Every effect gets its range on the measured rows (`Effect.on_rows`): an effect whose range or grid
adapted is listed in `adapted`, one left out in `skipped` (both with one line saying why).  An
effect with `floor_at_base` has its lower bound raised, on its runs, to where it no longer lowers
the model's prediction on any row it acts on (`floor`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from bionic.reconcile import stats
from bionic.reconcile.effects import Effect, RowRange, select_effects
from bionic.reconcile.measured import MeasuredData
from bionic.reconcile.scales import SCALES, with_scale_response
from bionic.reconcile.selection import CandidateModel, Model
from bionic.reconcile.setup import Setup
from bionic.reconcile.simulate import Point, predict_response
from bionic.study import Study


@dataclass
class Candidates:
    """Base predictions at a point and the applicable effects' models on top of it."""

    base_raw: np.ndarray
    base_folders: list[Path]
    models: dict[str, CandidateModel]
    skipped: list[dict[str, str]]  # reconcile.json skipped_effects
    executed: int  # engine runs the candidates' batch executed
    adapted: list[dict[str, str]] = field(default_factory=list)  # reconcile.json adapted_effects


def applicable(effects: list[Effect], base: Study, data: MeasuredData) -> tuple[list[Effect], list[dict[str, str]]]:
    """Effects that can change a measured response of a measured kind and apply to the study and
    the measured rows (Effect.why_not)."""
    chosen, skipped = [], []
    for effect in effects:
        why = effect.why_not(base, data.observations)
        if why is None:
            chosen.append(effect)
        else:
            skipped.append({"effect": effect.name, "reason": why})
    return chosen, skipped


def ranges_on_rows(
    effects: Sequence[Effect], base: Study, rows: Sequence[Study]
) -> tuple[dict[str, RowRange], list[dict[str, str]], list[dict[str, str]]]:
    """Each effect's range on the rows (Effect.on_rows): the ones that keep a range, the left out
    (reconcile.json skipped_effects records) and the adapted (adapted_effects records)."""
    kept: dict[str, RowRange] = {}
    skipped, adapted = [], []
    for effect in effects:
        got = effect.on_rows(base, rows)
        if got.left_out is not None:
            skipped.append({"effect": effect.name, "reason": got.left_out})
            continue
        kept[effect.name] = got
        if got.adapted is not None:
            adapted.append({"effect": effect.name, "reason": got.adapted})
    return kept, skipped, adapted


#: rows on which an effect changes the prediction by less than this fraction act as untouched (floor)
_ACTS = 1e-6


def floor(effect: Effect, model: Model, base_pred: np.ndarray, bounds: tuple[float, float]) -> float | None:
    """The smallest theta in `bounds` at which `model` is nowhere below `base_pred` on the rows the
    effect acts on (its predictions grow with theta there); None: not even at the upper bound."""
    lo, hi = bounds
    base = np.asarray(base_pred, float)
    scale = np.maximum(np.abs(base), 1e-300)
    acts = np.abs(model(hi) - model(lo)) > _ACTS * scale
    if not acts.any():
        return lo

    def short(theta: float) -> float:  # the largest relative shortfall below the base on the rows it acts on
        return float(np.max(((base - model(theta)) / scale)[acts]))

    if short(lo) <= 0:
        return lo
    if short(hi) > 0:
        return None
    a, b = lo, hi
    for _ in range(60):
        mid = 0.5 * (a + b)
        a, b = (a, mid) if short(mid) <= 0 else (mid, b)
        if b - a <= 1e-9 * max(abs(b), 1.0):
            break
    return b


@dataclass(frozen=True)
class _Curves:
    """What an effect's model is built from: the rows, their run kinds and the runs' metrics."""

    responses: list[str]
    rows: list[Study]
    run_kinds: list[str]  # run kind of each row's runs with the effect on
    base_pred: np.ndarray
    metrics: Sequence[Mapping[str, Any]]  # the runs an exact effect is evaluated on
    grid: list[float]
    grid_pred: list[np.ndarray]


def _applier(effect: Effect, row: Study) -> Callable[[float], Study]:
    """theta -> `row` with the effect at theta, without re-validating the whole study each time: the
    effect's section.field values are set on copies of the sections they name, checked once (the
    first theta) against the validated study of Effect.apply, whose path is taken for good when
    they differ or a value is not a section.field.  Why: a fit evaluates an exact effect at
    thousands of thetas, and validating a whole study per row and theta was 80 % of a reconcile's
    statistics; the thetas stay inside the fit range, whose ends Effect.on_rows validated."""
    agrees: list[bool] = []  # [] not checked yet; [True] the copy equals the validated study

    def copied(theta: float) -> Study | None:
        sections: dict[str, dict[str, Any]] = {}
        for dotted, value in {**effect.engine(theta, row), **effect.post(theta, row)}.items():
            parts = dotted.split(".")
            if len(parts) != 2 or not hasattr(row, parts[0]):
                return None
            sections.setdefault(parts[0], {})[parts[1]] = value
        return row.model_copy(update={nm: getattr(row, nm).model_copy(update=v) for nm, v in sections.items()})

    def apply(theta: float) -> Study:
        if agrees == [False]:
            return effect.apply(row, theta)
        fast = copied(theta)
        if not agrees:
            checked = effect.apply(row, theta)
            agrees.append(fast is not None and fast == checked)
            return checked
        return fast if fast is not None else effect.apply(row, theta)

    return apply


def _candidate_model(effect: Effect, c: _Curves) -> Model:
    """theta -> predictions of every observation (exact for post-processing effects, else the
    per-row interpolation between the simulated grid and the base model)."""
    rows = c.rows
    if effect.exact:
        cache: dict[float, np.ndarray] = {}
        appliers = [_applier(effect, row) for row in rows]

        def at(studies: Sequence[Study]) -> np.ndarray:
            return np.array(
                [predict_response(c.responses[i], c.metrics[i], studies[i], c.run_kinds[i]) for i in range(len(rows))]
            )

        def exact(theta: float) -> np.ndarray:
            key = float(theta)
            if key not in cache:
                studies = [appliers[i](theta) for i in range(len(rows))]
                values = at(studies)
                if effect.scale_nonlinear:  # its rows at any scale factor (scales.ScaleDependent)

                    def at_scale(name: str, factor: float, studies: list[Study] = studies) -> np.ndarray:
                        return at([SCALES[name].times(study, factor) for study in studies])

                    values = with_scale_response(values, at_scale)
                cache[key] = values
            return cache[key]

        return exact
    curves = []
    for i, row in enumerate(rows):
        coords = [effect.coordinate(t, row) for t in c.grid]
        values = [float(p[i]) for p in c.grid_pred]
        neutral = effect.neutral_coordinate(row)
        if neutral is not None:
            coords.append(neutral)
            values.append(float(c.base_pred[i]))
        curves.append(stats.RowCurve(np.array(coords), np.array(values), reciprocal=effect.reciprocal))

    def interpolated(theta: float) -> np.ndarray:
        return np.array([curves[i](effect.coordinate(theta, rows[i])) for i in range(len(rows))])

    return interpolated


def _undefined_rows(effect: Effect, model: Model, bounds: tuple[float, float]) -> list[int]:
    """Rows an exact effect's model cannot predict in the middle of its range (non-finite)."""
    if not effect.exact:
        return []
    values = np.asarray(model(0.5 * (bounds[0] + bounds[1])), float)
    return [int(i) for i in np.flatnonzero(~np.isfinite(values))]


def simulate_candidates(setup: Setup, effects: Sequence[str] | None = None, point: Point | None = None) -> Candidates:
    """Base predictions of every observation at `point` (default: the base model) and each applicable
    effect's model theta -> predictions (module docstring).  Only the conditions of the data are used:
    other measured values at the same conditions reuse it.  An exact effect that switches the run kind
    gets one run of its kind per condition and is evaluated exactly on those runs."""
    sim, data = setup.sim, setup.data
    point = point or setup.point()
    obs = data.observations
    n = data.n
    rows, engine_rows, kind_now = point.rows, point.engine_rows, point.run_kind
    responses = [str(r) for r in obs["response"]]
    kinds = [str(obs.iloc[i]["kind"]) for i in range(n)]
    base_list, base_folders = sim.predict(data, point)
    base_raw = np.array(base_list)
    base_metrics = [sim.read(kind_now(kinds[i]), base_folders[i]) for i in range(n)]
    chosen, skipped = applicable(select_effects(list(effects) if effects else None), setup.base, data)
    on_rows, left_out, adapted = ranges_on_rows(chosen, setup.base, rows)
    chosen, skipped = [e for e in chosen if e.name in on_rows], skipped + left_out
    jobs: list[tuple[str, Study]] = []
    plan: dict[str, list[tuple[float | None, list[Study]]]] = {}

    def kind_with(effect: Effect, kind: str) -> str:
        return effect.run_kind(kind_now(kind))

    for effect in chosen:
        plan[effect.name] = []
        if effect.exact:  # post-processing: no grid; its own runs only when it switches the run kind
            switched = any(kind_with(effect, k) != kind_now(k) for k in kinds)
            thetas: list[float | None] = [None] if switched else []
        else:
            thetas = list(on_rows[effect.name].grid)
        for theta in thetas:
            eng = [
                engine_rows[i] if theta is None else engine_rows[i].with_values(effect.engine(theta, rows[i]))
                for i in range(n)
            ]
            plan[effect.name].append((theta, eng))
            jobs += [(kind_with(effect, kinds[i]), eng[i]) for i in range(n)]
    before_exec = sim.executed
    folders = sim.run(jobs, "reconcile: candidate effects") if jobs else []
    models: dict[str, CandidateModel] = {}
    cursor = 0
    for effect in chosen:
        grid, grid_pred, used = [], [], set()
        own_metrics = None
        run_kinds = [kind_with(effect, kinds[i]) for i in range(n)]
        for theta, _ in plan[effect.name]:
            fl = folders[cursor : cursor + n]
            cursor += n
            used.update(fl)
            metrics = [sim.read(run_kinds[i], fl[i]) for i in range(n)]
            if theta is None:  # the exact effect's own runs (another run kind)
                own_metrics = metrics
                continue
            values = [
                predict_response(responses[i], metrics[i], effect.apply(rows[i], theta), run_kinds[i]) for i in range(n)
            ]
            grid.append(float(theta))
            grid_pred.append(np.array(values))
        exact_kinds = run_kinds if own_metrics is not None else [kind_now(k) for k in kinds]
        curves = _Curves(responses, rows, exact_kinds, base_raw, own_metrics or base_metrics, grid, grid_pred)
        model = _candidate_model(effect, curves)
        bounds = on_rows[effect.name].bounds
        undefined = [setup.labels[i] for i in _undefined_rows(effect, model, bounds)]
        if undefined:
            skipped.append(
                {
                    "effect": effect.name,
                    "reason": f"its runs do not give its prediction of rows {', '.join(undefined)} (NaN: runs "
                    "made before the curves it reads, or outside their range)",
                }
            )
            continue
        if effect.floor_at_base:
            lowest = floor(effect, model, base_raw, bounds)
            if lowest is None or lowest >= bounds[1]:
                skipped.append(
                    {
                        "effect": effect.name,
                        "reason": f"even at {effect.symbol} = {bounds[1] * effect.scale:.3g} it lowers the model's "
                        f"prediction of a row it acts on ({effect.floor_words})",
                    }
                )
                continue
            if lowest > bounds[0]:
                adapted.append(
                    {
                        "effect": effect.name,
                        "reason": f"{effect.symbol} from {lowest * effect.scale:.3g} (prior from "
                        f"{bounds[0] * effect.scale:.3g}): {effect.floor_words}",
                    }
                )
                bounds = (lowest, bounds[1])
        models[effect.name] = CandidateModel(effect, model, bounds, len(used - set(base_folders)), grid)
    return Candidates(base_raw, base_folders, models, skipped, sim.executed - before_exec, adapted)
