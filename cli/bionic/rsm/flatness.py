"""Does a response move across the design, or only scatter?  The rule that keeps noise from
being optimised.

A response is *flat* when its spread across the design is within its numerical scatter:

- with replicated runs (centre points, placement seeds) that do not all agree: the design
  points' means do not differ beyond the replicate scatter, i.e. the one-way ANOVA of the runs
  grouped by factor settings, F = MS(between points) / MS(pure error), has p >= `FLAT_P`;
- in any case: the standard deviation across the runs is below `FLAT_RELATIVE_SPREAD` of the
  mean's magnitude.  Replicates that differ only by a placement seed need not show all of a
  simulation's numerical scatter (a short averaging window biases every run a little, by its
  geometry): a response that moves by less than 1 % is not optimised on a numerical model.

Signal to noise = the standard deviation across all design runs / the pure-error standard
deviation (about 1 for pure noise).  `moving_responses` ranks the other columns of a results
table by it, leaving out columns that agree exactly in every replicate (settings and geometry
echoed from the factors).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats

from bionic.rsm.data import checked_data, coded_factors, pure_error, ranges_for, replicate_groups

FLAT_P = 0.05
FLAT_RELATIVE_SPREAD = 0.01
_EXACT = 1e-9  # replicate scatter below this fraction of the spread: the column is set, not measured


@dataclass
class ResponseSignal:
    """How much a response moves across the design against its replicate scatter."""

    response: str
    runs: int
    points: int
    low: float
    high: float
    mean: float
    spread_sd: float
    scatter_sd: float
    scatter_df: int
    F: float
    p: float

    @property
    def relative_spread(self) -> float:
        return self.spread_sd / abs(self.mean) if self.mean else float("inf")

    @property
    def has_scatter(self) -> bool:
        return self.scatter_df > 0 and self.scatter_sd > 0

    @property
    def signal_to_noise(self) -> float:
        return self.spread_sd / self.scatter_sd if self.has_scatter else float("inf")

    @property
    def within_scatter(self) -> bool:
        """The design points do not differ beyond the replicate scatter (False without scatter)."""
        return self.has_scatter and not self.p < FLAT_P

    @property
    def below_floor(self) -> bool:
        """The spread is below `FLAT_RELATIVE_SPREAD` of the mean."""
        return self.relative_spread < FLAT_RELATIVE_SPREAD

    @property
    def flat(self) -> bool:
        return self.within_scatter or self.below_floor

    def describe(self) -> str:
        """The numbers behind the verdict, in one clause."""
        text = (
            f"across the {self.runs} design runs it spans {self.low:.6g} to {self.high:.6g} "
            f"(s.d. {self.spread_sd:.3g}, {100 * self.relative_spread:.2g} % of the mean)"
        )
        if self.has_scatter:
            differ = (
                f"do not differ beyond it (F = {self.F:.3g}, p = {self.p:.2g} >= {FLAT_P:g})"
                if self.within_scatter
                else f"differ beyond it (F = {self.F:.3g}, p = {self.p:.2g} < {FLAT_P:g})"
            )
            text += (
                f" against a replicate scatter of s.d. {self.scatter_sd:.3g} ({self.scatter_df} pure-error "
                f"df): signal/noise {self.signal_to_noise:.3g}; the {self.points} design points {differ}"
            )
        else:
            text += "; no replicate scatter" if self.scatter_df == 0 else "; the replicates agree exactly"
        floor = f"{100 * FLAT_RELATIVE_SPREAD:g} %"
        return text + (
            f"; it moves by less than {floor} of its mean"
            if self.below_floor
            else f"; it moves by more than {floor} of its mean"
        )

    def to_dict(self) -> dict[str, Any]:
        return {
            "response": self.response,
            "flat": self.flat,
            "runs": self.runs,
            "points": self.points,
            "low": self.low,
            "high": self.high,
            "mean": self.mean,
            "spread_sd": self.spread_sd,
            "relative_spread": self.relative_spread,
            "scatter_sd": self.scatter_sd,
            "scatter_df": self.scatter_df,
            "signal_to_noise": self.signal_to_noise,
            "F": self.F,
            "p": self.p,
            "rule": {"p_below": FLAT_P, "relative_spread_below": FLAT_RELATIVE_SPREAD},
        }


def response_signal(data: pd.DataFrame, factors: Sequence[str], response: str) -> ResponseSignal:
    """The spread of `response` across the design runs against its replicate scatter."""
    clean = checked_data(data, factors, response)
    factors = list(factors)
    y = clean[response].to_numpy(dtype=float)
    coded = coded_factors(clean, factors, *ranges_for(clean, factors, None, "ranges"))
    ss_pe, df_pe = pure_error(coded, y)
    points = len(np.unique(replicate_groups(coded)))
    ss_between, df_between = float(np.sum((y - y.mean()) ** 2)) - ss_pe, points - 1
    if df_pe > 0 and ss_pe > 0 and df_between > 0:
        F = (ss_between / df_between) / (ss_pe / df_pe)
        p = float(stats.f.sf(F, df_between, df_pe))
    else:
        F = p = float("nan")
    scatter = math.sqrt(ss_pe / df_pe) if df_pe > 0 else float("nan")
    return ResponseSignal(
        response,
        len(y),
        points,
        float(y.min()),
        float(y.max()),
        float(y.mean()),
        float(np.std(y, ddof=1)),
        scatter,
        df_pe,
        float(F),
        p,
    )


def candidate_columns(data: pd.DataFrame, factors: Sequence[str], exclude: Sequence[str] = ()) -> list[str]:
    """Numeric columns with a finite value in every run, not constant, not a factor or excluded."""
    skip = set(factors) | set(exclude)
    out = []
    for name in data.columns:
        column = data[name]
        if name in skip or column.dtype.kind not in "fiu":
            continue
        values = column.to_numpy(dtype=float)
        if np.all(np.isfinite(values)) and np.ptp(values) > 0:
            out.append(str(name))
    return out


def moving_responses(data: pd.DataFrame, factors: Sequence[str], exclude: Sequence[str] = ()) -> list[ResponseSignal]:
    """The columns of a results table that move across the design, highest signal/noise first
    (without replicate scatter: highest relative spread first).  Columns identical in every
    replicate group (settings or geometry set by the factors) are left out."""
    signals = [response_signal(data, factors, name) for name in candidate_columns(data, factors, exclude)]
    moving = [s for s in signals if not s.flat and not _set_by_factors(s)]
    return sorted(moving, key=lambda s: (s.signal_to_noise, s.relative_spread), reverse=True)


def _set_by_factors(signal: ResponseSignal) -> bool:
    return signal.scatter_df > 0 and not signal.scatter_sd > _EXACT * signal.spread_sd
