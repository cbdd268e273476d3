"""The report's "Which plate" table: the smooth plate, the force-optimal and the wear-optimal plate.

Built from what `bionic study` (or `bionic optimize`) stored: the design response's optimum.json
and confirmation.csv in the study folder, the wear response's in `responses/<name>/`, results.csv
(the smooth baseline) and the two response surfaces refitted from it by the caller (so each plate
gets both predictions: the force at the wear optimum and the wear at the force optimum). Nothing
is simulated here. Which wear mechanism the wear column is, its parameter and whether its
bumped/smooth ratio is converged over the stalk's discretisation are named by `mechanism_of`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from bionic import rsm
from bionic.metrics.mechanisms import registry as mechanisms
from bionic.study_files import BASELINE
from bionic.units import unit_suffix

#: the three plates, in the table's order
PLATES = ("smooth", "force-optimal", "wear-optimal")
#: a mechanism whose bumped/smooth ratio spreads more than this over the stalk's discretisation (3/6/12
#: strands and 0.25 mm slices: bench/wear_discretisation.py, docs/wear-mechanisms.md "Discretisation
#: independence"; each law's spread is in its module, `WearLaw.spread_pct`) is flagged
FLAG_ABOVE_PCT = 10.0


@dataclass(frozen=True)
class Mechanism:
    """The wear mechanism a wear column stands for, its parameter and its discretisation check."""

    column: str
    key: str
    parameter: str
    spread_pct: float

    @property
    def name(self) -> str:
        law = next((w for w in mechanisms.laws() if w.name == self.key), None)
        return law.title if law else self.key

    @property
    def flagged(self) -> bool:
        return self.spread_pct > FLAG_ABOVE_PCT

    def discretisation(self) -> str:
        verdict = "FLAGGED: not converged" if self.flagged else "converged"
        return (
            f"{verdict} over the stalk's discretisation (bumped/smooth ratio spread {self.spread_pct:g} % over "
            f"3/6/12 strands and 0.25 mm slices; flag above {FLAG_ABOVE_PCT:g} %)"
        )

    def describe(self) -> str:
        return f"{self.name}" + (f", {self.parameter}" if self.parameter else "")


def mechanism_of(
    column: str,
    pressure_exponent: float | None = None,
    engagement_length_mm: float | None = None,
    **parameters: float | None,
) -> Mechanism:
    """The mechanism of a wear column: `wear_pressure_power_m0p6_mass_loss_mg` -> pressure power,
    m = 0.6; the study-parameter columns take their parameter from the study's wear section
    (``parameters``: its values by field name; the two built-in ones may be given by position)."""
    values = {"pressure_exponent": pressure_exponent, "engagement_length_mm": engagement_length_mm, **parameters}
    curve = mechanisms.parse_curve_column(column)
    if curve is not None and (curve_parameter := curve[0].parameter) is not None:
        return Mechanism(
            column, curve[0].name, curve_parameter.text(mechanisms.token_value(curve[1])), curve[0].spread_pct
        )
    law_of = mechanisms.law_of_column(column)
    if law_of is None:
        return Mechanism(column, column, "", math.nan)
    p = law_of.parameter
    value = values.get(p.field) if p is not None else None
    parameter = "" if p is None or value is None else f"{p.text(float(value))} (wear.{p.field})"
    return Mechanism(column, law_of.name, parameter, law_of.spread_pct)


def columns_for(force: str, wear: str) -> dict[str, str]:
    """The table's value columns for the two responses (units in the names: force_predicted_N)."""
    out = {}
    for role, response in (("force", force), ("wear", wear)):
        u = unit_suffix(response)  # normal_force_per_patch_mean_N -> N
        unit = f"_{u}" if u else ""
        out.update(
            {
                f"{role}_predicted": f"{role}_predicted{unit}",
                f"{role}_low": f"{role}_interval_low{unit}",
                f"{role}_high": f"{role}_interval_high{unit}",
                f"{role}_confirmed": f"{role}_confirmed{unit}",
                f"{role}_change_predicted": f"{role}_change_predicted_percent",
                f"{role}_change_confirmed": f"{role}_change_confirmed_percent",
            }
        )
    return out


def _number(value: Any) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        return math.nan
    return v if math.isfinite(v) else math.nan


def _pct(value: float, smooth: float) -> float:
    return (
        100.0 * (value - smooth) / abs(smooth)
        if math.isfinite(value) and math.isfinite(smooth) and smooth
        else math.nan
    )


def _column_values(frame: pd.DataFrame | None, column: str, point_type: str) -> np.ndarray:
    if frame is None or column not in frame.columns or "point_type" not in frame.columns:
        return np.array([])
    rows = frame[frame["point_type"].astype(str) == point_type]
    return pd.to_numeric(rows[column], errors="coerce").dropna().to_numpy(dtype=float)


def smooth_value(response: str, *frames: pd.DataFrame | None) -> float:
    """The smooth plate's value of a response: the first baseline row that has it (the
    confirmation runs' smooth baseline, else the design's)."""
    for frame in frames:
        values = _column_values(frame, response, BASELINE)
        if len(values):
            return float(values[0])
    return math.nan


def _edge_text(optimum: Mapping[str, Any]) -> str:
    edge = optimum.get("edge") or {}
    if not optimum.get("on_edge"):
        return "no"
    return "yes: " + ", ".join(f"{k} {v}" for k, v in edge.items()) if edge else "yes"


def _predict(surface: rsm.ResponseSurface | None, x: Mapping[str, float]) -> tuple[float, float, float]:
    """Prediction and 95 % prediction interval of one run at x (NaN without a surface)."""
    if surface is None or not x or not set(surface.factors) <= set(x):
        return math.nan, math.nan, math.nan
    point = {f: float(x[f]) for f in surface.factors}
    low, high = surface.prediction_interval(point)[0]
    return float(surface.predict(point)[0]), float(low), float(high)


@dataclass
class Optimum:
    """One stored optimum: optimum.json's content and its confirmation.csv (or None)."""

    payload: Mapping[str, Any]
    confirmation: pd.DataFrame | None = None

    @property
    def x(self) -> dict[str, float]:
        return {str(k): float(v) for k, v in (self.payload.get("x") or {}).items()}


def which_plate_table(
    force: str,
    wear: str,
    factors: Sequence[tuple[str, str]],
    *,
    force_optimum: Optimum | None,
    wear_optimum: Optimum | None,
    surfaces: Mapping[str, rsm.ResponseSurface | None],
    results: pd.DataFrame | None,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(table, runs): one row per plate (smooth, force-optimal, wear-optimal) with the factor
    values, both responses predicted (95 % prediction interval of one run) and confirmed (mean of
    the confirmation runs; smooth: its baseline run), their change vs smooth (%) and whether the
    optimum is on the edge; `runs` lists every confirmation value (plate, role, value) for the
    figure. `surfaces` maps "force" / "wear" to the refitted surfaces (None: only the optimum's
    own response is predicted, from its optimum.json). `factors`: (name, unit) of the design."""
    cols = columns_for(force, wear)
    responses = {"force": force, "wear": wear}
    frames = [o.confirmation for o in (force_optimum, wear_optimum) if o is not None]
    smooth = {role: smooth_value(r, *frames, results) for role, r in responses.items()}
    factor_cols = {name: f"{name}_{unit}" if unit else name for name, unit in factors}
    rows: list[dict[str, Any]] = []
    runs: list[dict[str, Any]] = []
    base = {"plate": "smooth", **{c: math.nan for c in factor_cols.values()}, "on_edge": "", "confirmation_runs": 0}
    for role in responses:
        base.update(
            {
                cols[f"{role}_predicted"]: math.nan,
                cols[f"{role}_low"]: math.nan,
                cols[f"{role}_high"]: math.nan,
                cols[f"{role}_confirmed"]: smooth[role],
                cols[f"{role}_change_predicted"]: math.nan,
                cols[f"{role}_change_confirmed"]: math.nan,
            }
        )
        if math.isfinite(smooth[role]):
            runs.append({"plate": "smooth", "role": role, "value": smooth[role]})
    rows.append(base)
    for plate, own, optimum in (("force-optimal", "force", force_optimum), ("wear-optimal", "wear", wear_optimum)):
        if optimum is None:
            continue
        x = optimum.x
        row: dict[str, Any] = {
            "plate": plate,
            **{c: x.get(n, math.nan) for n, c in factor_cols.items()},
            "on_edge": _edge_text(optimum.payload),
        }
        count = 0
        for role, response in responses.items():
            if role == own:  # its own response: exactly what optimum.json recorded
                interval = optimum.payload.get("interval") or [math.nan, math.nan]
                pred, low, high = (
                    _number(optimum.payload.get("predicted")),
                    _number(interval[0]),
                    _number(interval[1]),
                )
            else:
                pred, low, high = _predict(surfaces.get(role), x)
            values = _column_values(optimum.confirmation, response, "confirmation")
            count = max(count, len(values))
            confirmed = float(values.mean()) if len(values) else math.nan
            runs += [{"plate": plate, "role": role, "value": float(v)} for v in values]
            row.update(
                {
                    cols[f"{role}_predicted"]: pred,
                    cols[f"{role}_low"]: low,
                    cols[f"{role}_high"]: high,
                    cols[f"{role}_confirmed"]: confirmed,
                    cols[f"{role}_change_predicted"]: _pct(pred, smooth[role]),
                    cols[f"{role}_change_confirmed"]: _pct(confirmed, smooth[role]),
                }
            )
        row["confirmation_runs"] = count
        rows.append(row)
    table = pd.DataFrame(rows)
    order = [
        "plate",
        *factor_cols.values(),
        *(
            cols[f"{r}_{k}"]
            for r in responses
            for k in ("predicted", "low", "high", "confirmed", "change_predicted", "change_confirmed")
        ),
        "confirmation_runs",
        "on_edge",
    ]
    return table[order], pd.DataFrame(runs, columns=["plate", "role", "value"])


def _g(value: Any, digits: int = 4) -> str:
    v = _number(value)
    return f"{v:.{digits}g}" if math.isfinite(v) else ""


def summary_table(table: pd.DataFrame, force: str, wear: str) -> pd.DataFrame:
    """The page's compact form of which_plate_table's table (text cells): per response the
    prediction with its 95 % interval, the confirmation mean and the change vs smooth (of the runs,
    the prediction's in brackets). The numbers stay in the numeric table's CSV."""
    cols = columns_for(force, wear)
    out = pd.DataFrame({"plate": table["plate"]})
    for c in table.columns:
        if c not in cols.values() and c not in ("plate", "confirmation_runs", "on_edge"):
            out[c] = table[c]
    for role in ("force", "wear"):
        unit = cols[f"{role}_predicted"].removeprefix(f"{role}_predicted")
        pred, low, high = (table[cols[f"{role}_{k}"]] for k in ("predicted", "low", "high"))
        out[f"{role}_predicted_interval{unit}"] = [
            f"{_g(p)} [{_g(lo)}, {_g(hi)}]" if _g(p) else "" for p, lo, hi in zip(pred, low, high)
        ]
        out[f"{role}_confirmed{unit}"] = [_g(v) for v in table[cols[f"{role}_confirmed"]]]
        out[f"{role}_change_vs_smooth_percent"] = [
            (f"{_number(c):+.1f}" if math.isfinite(_number(c)) else "")
            + (f" (predicted {_number(p):+.1f})" if math.isfinite(_number(p)) else "")
            for c, p in zip(table[cols[f"{role}_change_confirmed"]], table[cols[f"{role}_change_predicted"]])
        ]
    out["confirmation_runs"] = table["confirmation_runs"]
    out["on_edge"] = table["on_edge"].fillna("")
    return out


@dataclass(frozen=True)
class Separation:
    """How much more the force-optimal plate wears than the wear-optimal one, against the wear
    prediction's 95 % half-width at the wear optimum (one run): does the wear tell them apart?"""

    difference: float  # force-optimal minus wear-optimal (runs' means, else predictions)
    half_width: float
    basis: str  # "confirmation runs" | "predictions"

    @property
    def separated(self) -> bool:
        return abs(self.difference) > self.half_width


def wear_separation(table: pd.DataFrame, force: str, wear: str) -> Separation | None:
    """The two optima's wear compared (None if a plate is missing)."""
    cols = columns_for(force, wear)
    rows = table.set_index("plate")
    if not {"force-optimal", "wear-optimal"} <= set(rows.index):
        return None
    f, w = rows.loc["force-optimal"], rows.loc["wear-optimal"]
    half = (_number(w[cols["wear_high"]]) - _number(w[cols["wear_low"]])) / 2
    for column, basis in ((cols["wear_confirmed"], "confirmation runs"), (cols["wear_predicted"], "predictions")):
        diff = _number(f[column]) - _number(w[column])
        if math.isfinite(diff) and math.isfinite(half):
            return Separation(diff, half, basis)
    return None


def separation_text(sep: Separation, unit: str) -> str:
    """One sentence on whether the wear response separates the two plates."""
    more = "more" if sep.difference >= 0 else "less"
    words = (
        f"the force-optimal plate wears {abs(sep.difference):.3g} {unit} {more} than the wear-optimal one "
        f"({sep.basis}); the wear prediction's 95 % interval is +/- {sep.half_width:.3g} {unit}"
    )
    if sep.separated:
        return words + ": the wear response separates them"
    return words + ": within it, so the wear response does not tell the two plates apart"


def outside_interval(table: pd.DataFrame, force: str, wear: str) -> list[tuple[str, str, float, float, float]]:
    """(plate, role, runs' mean, low, high) wherever the confirmation runs' mean lies outside the
    95 % prediction interval of one run: the surface mispredicts that plate."""
    cols = columns_for(force, wear)
    out = []
    for _, row in table.iterrows():
        for role in ("force", "wear"):
            mean, low, high = (_number(row[cols[f"{role}_{k}"]]) for k in ("confirmed", "low", "high"))
            if row["plate"] != "smooth" and all(map(math.isfinite, (mean, low, high))) and not low <= mean <= high:
                out.append((str(row["plate"]), role, mean, low, high))
    return out


#: ANOVA rows that are not model terms
_NOT_TERMS = {"Model", "Residual", "Lack of Fit", "Pure Error", "Cor Total", "Intercept"}


def idle_factors(anova: pd.DataFrame | None, letters: Mapping[str, str], alpha: float = 0.05) -> dict[str, float]:
    """Factors no term of the model involves significantly: {factor: smallest p of its terms}.
    Such a factor's value at the optimum is not an effect of the factor (any value in the range
    predicts the same within the noise). `anova`: anova.csv of the analysis; `letters`: its
    optimum.json's letter -> factor map (A -> D)."""
    if anova is None or not {"source", "p"} <= set(anova.columns):
        return {}
    terms = anova[~anova["source"].astype(str).isin(_NOT_TERMS)]
    out = {}
    for letter, factor in letters.items():
        mine = pd.to_numeric(
            terms.loc[terms["source"].astype(str).str.contains(str(letter), regex=False), "p"], errors="coerce"
        ).dropna()
        if len(mine) and float(mine.min()) > alpha:
            out[str(factor)] = float(mine.min())
    return out


def archard_ratio(optimum: Optimum | None, results: pd.DataFrame | None, column: str = "mass_loss_mg") -> float:
    """Plain Archard's mass loss at an optimum's confirmation runs over the smooth plate's: the
    number that says whether the wear column's ranking is the mechanism's or Archard's."""
    if optimum is None:
        return math.nan
    values = _column_values(optimum.confirmation, column, "confirmation")
    smooth = smooth_value(column, optimum.confirmation, results)
    return float(values.mean() / smooth) if len(values) and math.isfinite(smooth) and smooth else math.nan
