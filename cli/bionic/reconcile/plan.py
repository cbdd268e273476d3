"""`bionic plan`: which wear experiment decides between the mechanisms a reconcile leaves standing.

1. the measured wear rows (a reconcile's input) and the menu's conditions are simulated as the
   reconcile simulates them (set_up + simulate_candidates: cached runs; a new plate or load costs
   one sliding and one grit run);
2. every mechanism (plan_models) is fitted to the measured rows; those the rows reject (chi^2 p <
   alpha_reject) are dropped with their chi^2; the survivors predict every weighing of every menu
   test with its covariance (their parameters' covariance propagated + the model's scatter);
3. plan_design finds the fewest specimens separating every pair with the stated power;
4. the lab's table (`PlanResult.table_lines`) and the measured-data template (`template_frame`):
   the measured rows as given, then one row per specimen and weighing with the conditions filled
   and `mass_loss_mg` / `u_mass_loss_mg` blank; filled in, it is a `bionic reconcile --measured` file.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from bionic.errors import DataError
from bionic.reconcile import plan_design as pd_
from bionic.reconcile import plan_models as pm
from bionic.reconcile.candidates import simulate_candidates
from bionic.reconcile.measured import MeasuredData
from bionic.reconcile.setup import set_up
from bionic.study import Study
from bionic.study.plan import PlanSection, PlanTest

if TYPE_CHECKING:  # pragma: no cover
    from bionic.session import Session

#: a mechanism whose fit to the measured rows has chi^2 p below this is rejected by them
ALPHA_REJECT = 0.01
RESPONSE = "mass_loss_mg"
#: the template's columns (the measured-data CSV of `bionic reconcile`)
TEMPLATE_COLUMNS = (
    "kind",
    "id",
    "plate_kind",
    "bump_diameter_mm",
    "bump_spacing_mm",
    "load_N",
    "speed_mm_per_s",
    "test_duration_h",
    RESPONSE,
    f"u_{RESPONSE}",
)
#: what the menu leaves out, and why (docs/plan.md)
NOT_IN_MENU: tuple[str, ...] = (
    "stroke: the measured-data format has no stroke column and the quick profile's two 4 mm strokes fix the "
    "steady window; a stroke test could not be read back by reconcile",
    "washed (grit-free) stalks: washing removes soil grit, not the phytolith debris the grit effect describes, "
    "and the grit model at K_3/K = 0 is not a grit-free stalk (the stalk still rests on the grains): the model "
    "cannot predict the outcome, so a null result would not exclude grit",
    "grit dose: no measured-data column and no lab control over the phytolith supply; the grit verdict does not "
    "depend on coverage while the grains carry the stalk (docs/wear-mechanisms.md)",
)


def test_id(test: PlanTest, base: Study) -> str:
    """A short label of a menu test: plate, load (and speed)."""
    load = test.load_N if test.load_N is not None else base.sliding.load_N
    plate = "smooth" if test.plate_kind == "smooth" else f"D{test.bump_diameter_mm:g}-S{test.bump_spacing_mm:g}"
    text = f"{plate}-F{load:g}N"
    if test.speed_mm_per_s is not None:
        text += f"-v{test.speed_mm_per_s:g}"
    return text


def conditions_of(test: PlanTest) -> dict[str, Any]:
    """The measured-data condition columns of a menu test (None: the study's value)."""
    return {
        "plate_kind": test.plate_kind,
        "bump_diameter_mm": test.bump_diameter_mm,
        "bump_spacing_mm": test.bump_spacing_mm,
        "load_N": test.load_N,
        "speed_mm_per_s": test.speed_mm_per_s,
    }


def inside_design(test: PlanTest, base: Study) -> bool | None:
    """Is a bumped test's plate inside the design region (None: a smooth plate)?"""
    if test.plate_kind == "smooth":
        return None
    values = {"plate.bump_diameter_mm": test.bump_diameter_mm, "plate.bump_spacing_mm": test.bump_spacing_mm}
    for factor in base.design.factors:
        value = values.get(factor.path)
        if value is not None and not factor.low <= value <= factor.high:
            return False
    return True


def menu_data(tests: Sequence[PlanTest], base: Study) -> MeasuredData:
    """The menu's conditions as measured-data observations (placeholder values: only the conditions
    are simulated)."""
    records = []
    for i, test in enumerate(tests):
        records.append(
            {
                "obs": i,
                "label": test_id(test, base),
                "kind": "sliding",
                "response": RESPONSE,
                "value": 1.0,
                "u": 1.0,
                "n": 1,
                **conditions_of(test),
            }
        )
    frame = pd.DataFrame.from_records(records)
    names = list(conditions_of(tests[0]))
    return MeasuredData("plan menu", frame, names, "stated", len(records))


@dataclass(frozen=True)
class FitSummary:
    """A mechanism's fit to the measured rows (plain numbers)."""

    name: str
    symbol: str
    unit: str
    theta: float
    theta_se: float
    factor: float
    factor_se: float
    chi2: float
    dof: int
    p_value: float
    at_bound: bool
    survives: bool

    @property
    def words(self) -> str:
        par = (
            f"{self.symbol} = {self.theta:.3g} ± {self.theta_se:.2g}{(' ' + self.unit) if self.unit else ''}"
            + (" (at its bound)" if self.at_bound else "")
            if self.symbol != "-"
            else "no parameter"
        )
        fit = "exactly determined (no dof left)" if self.dof == 0 else f"chi^2 {self.chi2:.3g} ({self.dof} dof)"
        verdict = "survives" if self.survives else f"rejected by the rows (p = {self.p_value:.2g})"
        return f"{self.name}: {par}, K x {self.factor:.3g} ± {self.factor_se:.2g}; {fit}; {verdict}"


@dataclass(frozen=True)
class PlannedTest:
    """One menu test in the plan: its conditions, specimens, predictions and what it separates."""

    id: str
    test: PlanTest
    inside_design: bool | None
    specimens: int
    hours: tuple[float, ...]
    predicted: dict[str, list[tuple[float, float]]]  # mechanism -> per weighing (value, u) [mg]
    separates: list[tuple[str, str, float]]  # pairs this test alone separates (its specimens), with power


@dataclass
class PlanResult:
    """What `bionic plan` found."""

    source: str
    fits: list[FitSummary]
    survivors: list[str]
    criterion: pd_.Criterion
    tests: list[PlannedTest]
    pair_power: dict[tuple[str, str], float]
    pair_delta: dict[tuple[str, str], float]
    separated: bool
    specimens: int
    menu: list[PlannedTest]  # every menu test at replicates_max (for the full table)
    engine_runs: dict[str, int]
    measured: pd.DataFrame  # the measured rows as read (the template's first rows)
    notes: list[str] = field(default_factory=list)

    @property
    def power(self) -> float:
        return min(self.pair_power.values()) if self.pair_power else math.nan

    def table_lines(self) -> list[str]:
        """The plan as a table a lab can run."""
        names = self.survivors
        head = ["test", "plate / load", "specimens", "weighed at h"] + [f"{n} (mg)" for n in names] + ["separates"]
        lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for t in self.tests:
            for k, h in enumerate(t.hours):
                cells = [
                    t.id if k == 0 else "",
                    _plate_words(t) if k == 0 else "",
                    str(t.specimens) if k == 0 else "",
                    f"{h:g}",
                ]
                cells += [f"{t.predicted[n][k][0]:.3g} ± {t.predicted[n][k][1]:.2g}" for n in names]
                cells.append(", ".join(f"{a}/{b} ({p:.2f})" for a, b, p in t.separates) or "-" if k == 0 else "")
                lines.append("| " + " | ".join(cells) + " |")
        return lines

    def payload(self) -> dict[str, Any]:
        return {
            "source": self.source,
            "criterion": {
                "alpha": self.criterion.alpha,
                "power": self.criterion.power,
                "delta_needed": self.criterion.delta,
                "words": CRITERION_WORDS,
            },
            "fits": [
                {
                    "mechanism": f.name,
                    "symbol": f.symbol,
                    "theta": f.theta,
                    "theta_se": f.theta_se,
                    "K_factor": f.factor,
                    "K_factor_se": f.factor_se,
                    "chi2": f.chi2,
                    "dof": f.dof,
                    "p_value": f.p_value,
                    "at_bound": f.at_bound,
                    "survives": f.survives,
                    "words": f.words,
                }
                for f in self.fits
            ],
            "survivors": self.survivors,
            "separated": self.separated,
            "specimens": self.specimens,
            "power": self.power,
            "pairs": [
                {"a": a, "b": b, "delta": self.pair_delta[(a, b)], "power": p} for (a, b), p in self.pair_power.items()
            ],
            "tests": [_test_payload(t) for t in self.tests],
            "menu": [_test_payload(t) for t in self.menu],
            "not_in_menu": list(NOT_IN_MENU),
            "engine_runs": self.engine_runs,
            "notes": self.notes,
        }


CRITERION_WORDS = (
    "a pair A/B is separated when delta = sqrt(d' (S_y + S_A + S_B)^-1 d) >= z(1-alpha) + z(power), d the "
    "difference of the two mechanisms' predictions over the plan's weighings, S_y the measurement covariance "
    "(per specimen / replicates), S_A, S_B the predictions' covariances (fitted parameters + model scatter): the "
    "one-sided likelihood-ratio test between the two predictions at level alpha has that power; the plan is the "
    "fewest specimens separating every pair (exhaustive search over the menu's allocations)"
)


def _plate_words(t: PlannedTest) -> str:
    test = t.test
    plate = (
        "smooth"
        if test.plate_kind == "smooth"
        else f"bumped D {test.bump_diameter_mm:g} / S {test.bump_spacing_mm:g} mm"
    )
    if t.inside_design is False:
        plate += " (outside the design region)"
    load = "study load" if test.load_N is None else f"{test.load_N:g} N"
    speed = "" if test.speed_mm_per_s is None else f", {test.speed_mm_per_s:g} mm/s"
    return f"{plate}, {load}{speed}"


def _test_payload(t: PlannedTest) -> dict[str, Any]:
    return {
        "id": t.id,
        "conditions": conditions_of(t.test),
        "inside_design": t.inside_design,
        "specimens": t.specimens,
        "weighings_h": list(t.hours),
        "predicted_mg": {n: [{"value": v, "u": u} for v, u in vals] for n, vals in t.predicted.items()},
        "separates": [{"a": a, "b": b, "power": p} for a, b, p in t.separates],
    }


def _wear_rows(data: MeasuredData) -> None:
    obs = data.observations
    other = sorted(set(obs["response"]) - {RESPONSE})
    if other:
        raise DataError(f"{data.source}: bionic plan compares wear mechanisms: only {RESPONSE} rows (not {other[0]})")
    if not np.isfinite(obs["u"].to_numpy(float)).all():
        raise DataError(f"{data.source}: bionic plan needs each row's uncertainty (u_{RESPONSE} or replicates)")


def plan(
    session: Session,
    data: MeasuredData,
    section: PlanSection | None = None,
    *,
    seed: int = 0,
    run_in: bool = True,
    theta_variance_extra: Mapping[str, float] | None = None,
) -> PlanResult:
    """The whole plan (module docstring) for the measured rows `data` and the menu `section`.
    `theta_variance_extra` (mechanism name -> variance in its parameter's unit; `bionic
    sensitivity`'s spreads over the unknown inputs, seeds and discretisation) is added to each
    surviving fit's parameter variance before its predictions are propagated, so the plan's
    power counts the inputs the paper does not give."""
    _wear_rows(data)
    base = session.study
    section = section or base.plan
    setup = set_up(session, data, seed=seed)
    effects = list(pm.EFFECT_MECHANISMS)
    cands_data = simulate_candidates(setup, effects)
    menu_setup = set_up(session, menu_data(section.tests, base), seed=seed, simulator=setup.sim)
    cands_menu = simulate_candidates(menu_setup, effects)
    hours = list(section.weighings_h)
    n_tests = len(section.tests)
    condition = np.repeat(np.arange(n_tests), len(hours))
    rows = pm.MenuRows(condition, np.tile(np.array(hours, float), n_tests), float(base.wear.test_duration_h))
    mechs = pm.mechanisms(cands_data, cands_menu, rows, setup.rows, run_in=run_in)
    y = data.observations["value"].to_numpy(float)
    u = data.observations["u"].to_numpy(float)
    reference = np.array([r.plate.kind == "smooth" for r in setup.rows], bool)
    fits = [pm.fit(m, y, u, reference) for m in mechs]
    summaries = [
        FitSummary(
            f.mechanism.name,
            f.mechanism.symbol,
            f.mechanism.unit,
            f.theta,
            f.theta_se,
            f.factor,
            f.factor_se,
            f.chi2,
            f.dof,
            f.p_value,
            f.at_bound,
            f.p_value >= ALPHA_REJECT,
        )
        for f in fits
    ]
    alive = [f for f, s in zip(fits, summaries) if s.survives]
    same_run = np.equal.outer(condition, condition)
    predictions = []
    for f in alive:
        extra = (theta_variance_extra or {}).get(f.mechanism.name, 0.0)
        if extra > 0 and f.mechanism.has_parameter:
            f = replace(f, cov=pm.with_parameter_variance(f.cov, extra))
        mean, cov = pm.menu_prediction(f, same_run, section.model_u_rel)
        predictions.append(pd_.Prediction(f.mechanism.name, mean, cov))
    measurement = pd_.Measurement(section.u_rel, section.balance_u_mg, section.weighing_correlation)
    criterion = pd_.Criterion(section.alpha, section.power)
    ids = tuple(test_id(t, base) for t in section.tests)
    menu = pd_.Menu(ids, condition)
    notes: list[str] = []
    if len(predictions) < 2:
        notes.append(f"{len(predictions)} mechanism(s) survive the measured rows: nothing to separate")
        alloc = pd_.Allocation((0,) * n_tests, {}, True)
    else:
        alloc = pd_.smallest_plan(predictions, menu, measurement, criterion, section.replicates_max)
    names = [p.name for p in predictions]

    def planned(index: int, specimens: int) -> PlannedTest:
        obs = menu.rows(index)
        reps = [0] * n_tests
        reps[index] = specimens
        alone = pd_.evaluate(predictions, menu, reps, measurement, criterion) if len(predictions) >= 2 else None
        separates = (
            [(names[i], names[j], criterion.power_of(d)) for (i, j), d in alone.deltas.items() if d >= criterion.delta]
            if alone
            else []
        )
        return PlannedTest(
            ids[index],
            section.tests[index],
            inside_design(section.tests[index], base),
            specimens,
            tuple(hours),
            {p.name: [(float(p.mean[k]), float(p.u[k])) for k in obs] for p in predictions},
            separates,
        )

    chosen = [planned(i, r) for i, r in enumerate(alloc.replicates) if r > 0]
    every = [planned(i, section.replicates_max) for i in range(n_tests)]
    pair_delta = {(names[i], names[j]): d for (i, j), d in alloc.deltas.items()}
    pair_power = {k: criterion.power_of(d) for k, d in pair_delta.items()}
    if not alloc.separated:
        weak = [f"{a}/{b}" for (a, b), d in pair_delta.items() if d < criterion.delta]
        notes.append(
            f"no allocation of the menu separates {', '.join(weak)} with power {criterion.power:g}: the table is the "
            "allocation with the largest weakest separation"
        )
    sim = setup.sim
    return PlanResult(
        data.source,
        summaries,
        names,
        criterion,
        chosen,
        pair_power,
        pair_delta,
        alloc.separated,
        alloc.specimens,
        every,
        {"executed": sim.executed, "reused_from_cache": sim.cached, "distinct_runs": len(sim.runner.touched)},
        data.observations,
        notes,
    )


def _cell(value: Any) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    return f"{value:g}" if isinstance(value, float) else str(value)


def template_frame(result: PlanResult, measured_rows: pd.DataFrame | None = None) -> pd.DataFrame:
    """The measured-data template (text cells): the measured rows as given and one blank row per
    specimen and weighing of the plan; columns TEMPLATE_COLUMNS and any other column the measured
    rows have."""
    columns = list(TEMPLATE_COLUMNS)
    records: list[dict[str, str]] = []
    if measured_rows is not None:
        columns += [str(c) for c in measured_rows.columns if c not in TEMPLATE_COLUMNS]
        for _, row in measured_rows.iterrows():
            records.append({c: _cell(row.get(c)) for c in columns})
    for t in result.tests:
        cond = conditions_of(t.test)
        for r in range(1, t.specimens + 1):
            for h in t.hours:
                record = {c: "" for c in columns}
                record.update({k: _cell(v) for k, v in cond.items()})
                record.update({"kind": "sliding", "id": f"{t.id}-r{r}-{h:g}h", "test_duration_h": _cell(float(h))})
                records.append(record)
    return pd.DataFrame.from_records(records, columns=columns).astype(str)
