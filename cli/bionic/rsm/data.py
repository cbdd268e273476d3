"""Input of a response-surface analysis: checked columns, coding ranges, coded factors,
replicate groups and the pure error they give."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

from bionic.doe import to_coded
from bionic.errors import DataError, DesignError
from bionic.rsm.terms import LETTERS


def check_factors(factors: Sequence[str], response: str) -> None:
    """Refuse a factor list that is not a list of distinct names, or that holds the response."""
    if isinstance(factors, str):
        raise DesignError(f"factors = {factors!r}: give a list of column names")
    factors = list(factors)
    if not factors:
        raise DesignError("factors: give at least one factor column")
    if len(factors) > len(LETTERS):
        raise DesignError(f"factors: {len(factors)} given, at most {len(LETTERS)} are supported")
    if len(set(factors)) != len(factors):
        raise DesignError(f"factors {factors}: a factor is listed twice")
    if response in factors:
        raise DesignError(f"response {response!r} is also listed as a factor")


def clean_data(data: pd.DataFrame, columns: Sequence[str]) -> pd.DataFrame:
    """The named columns as floats; a missing column, an empty or non-numeric cell is a DataError."""
    if not isinstance(data, pd.DataFrame):
        raise DataError(f"data must be a table (pandas DataFrame), got {type(data).__name__}")
    missing = [c for c in columns if c not in data.columns]
    if missing:
        raise DataError(
            f"column {missing[0]!r} is missing from the data (columns: {', '.join(map(str, data.columns))})"
        )
    out = pd.DataFrame(index=range(len(data)))
    for name in columns:
        raw = data[name].reset_index(drop=True)
        values = pd.to_numeric(raw, errors="coerce")
        bad = values.isna() | ~np.isfinite(values.to_numpy(dtype=float, na_value=np.nan))
        if bad.any():
            row = int(np.flatnonzero(bad.to_numpy())[0])
            cell = raw.iloc[row]
            empty = cell is None or (isinstance(cell, float) and math.isnan(cell)) or str(cell).strip() == ""
            what = "is empty" if empty else f"= {cell!r} is not a finite number"
            raise DataError(f"column {name!r}, data row {row + 1}: the cell {what}")
        out[name] = values.astype(float).to_numpy()
    return out


def checked_data(data: pd.DataFrame, factors: Sequence[str], response: str) -> pd.DataFrame:
    """The factor and response columns as floats, refusing a one-level factor and a constant
    response (nothing to fit)."""
    check_factors(factors, response)
    clean = clean_data(data, [*factors, response])
    for name in factors:
        levels = np.unique(clean[name])
        if len(levels) < 2:
            raise DesignError(
                f"factor {name!r} has one level ({levels[0]:g}) in the data: it cannot "
                f"be fitted; vary it or remove it from the factors"
            )
    if np.ptp(clean[response].to_numpy()) == 0:
        raise DataError(f"response {response!r} is constant ({clean[response].iloc[0]:g}) in every run: nothing to fit")
    return clean


def ranges_for(
    data: pd.DataFrame, factors: Sequence[str], ranges: Mapping[str, tuple[float, float]] | None, what: str
) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) per factor from `ranges`, or the data's min/max when `ranges` is None."""
    low, high = [], []
    for name in factors:
        if ranges is None:
            lo, hi = float(data[name].min()), float(data[name].max())
        else:
            if name not in ranges:
                raise DesignError(f"{what}: no range given for factor {name!r}")
            try:
                lo, hi = (float(v) for v in ranges[name])
            except (TypeError, ValueError):
                raise DesignError(f"{what} {name} = {ranges[name]!r}: give (low, high)") from None
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise DesignError(f"{what} {name} = ({lo:g}, {hi:g}): low must be below high")
        low.append(lo)
        high.append(hi)
    return np.asarray(low), np.asarray(high)


def coded_factors(data: pd.DataFrame, factors: Sequence[str], low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """The factor columns in coded units, always (n runs x k factors)."""
    natural = data[list(factors)].to_numpy(dtype=float)
    return np.atleast_2d(to_coded(natural, low, high)).reshape(len(data), len(factors))


def replicate_groups(coded: np.ndarray, decimals: int = 9) -> np.ndarray:
    """Group id per run: runs with the same factor settings (replicates) share an id."""
    rounded: list[list[float]] = np.round(np.atleast_2d(coded), decimals).tolist()
    keys = [tuple(row) for row in rounded]
    ids: dict[tuple[float, ...], int] = {}
    return np.asarray([ids.setdefault(key, len(ids)) for key in keys])


def pure_error(coded: np.ndarray, y: np.ndarray) -> tuple[float, int]:
    """Pure-error sum of squares and degrees of freedom from replicated runs."""
    groups = replicate_groups(coded)
    ss = 0.0
    for g in np.unique(groups):
        values = y[groups == g]
        ss += float(np.sum((values - values.mean()) ** 2))
    return ss, int(len(y) - len(np.unique(groups)))
