"""The plates ranked under each wear mechanism side by side (issue 21: "a ranking that flips
between mechanisms is the headline, not a footnote").

Every sliding run stores each curve law's mass loss on its parameter grid (metrics/mechanisms),
so the smooth, force-optimal and wear-optimal plates' confirmation runs can be read under every
law without a new run. Which parameter: the one at which the law reproduces the paper's measured
bumped/smooth change (-64 %, paper 3.3) on the design run nearest the paper's plate (D 2.975 /
S 1.0), solved on the grid by linear interpolation of the ratio; a law that cannot reach it
inside its grid is left out with a line saying so (it does not survive the paper's own rows).
Plain Archard is shown beside them as the reference (one K: it cannot give -64 %).

Two plates are tied under a law when their means differ by less than the runs' own scatter
(the larger relative range of either plate's runs, at least `TIE_FLOOR`): a ranking inside the
noise is not a ranking.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from bionic.metrics.mechanisms import registry
from bionic.report.paper import PAPER
from bionic.study_files import BASELINE

#: the paper's plate and its measured bumped/smooth change (paper 3.2-3.3)
PAPER_PLATE = {"D": PAPER["optimum_D_mm"], "S": PAPER["optimum_S_mm"]}
PAPER_CHANGE_PCT = PAPER["mass_loss_change_pct"]
#: smallest relative difference that ranks two plates (below: tied)
TIE_FLOOR = 0.01
CONFIRMATION = "confirmation"  # point_type of a confirmation run (workflows/optimize.py)
COLUMNS = (
    "mechanism",
    "parameter",
    "plate",
    "runs",
    "mass_loss_mg",
    "change_vs_smooth_percent",
    "rank",
    "tied_with",
    "height_left_fraction",
)


@dataclass(frozen=True)
class LawChoice:
    """One law as the ranking reads it: its name, its parameter (grid unit; nan for Archard) and
    where that value came from."""

    name: str
    title: str
    parameter: float
    parameter_text: str
    source: str

    def values(self, frame: pd.DataFrame) -> np.ndarray:
        """The law's mass loss [mg] of every row of `frame` at this parameter."""
        if not math.isfinite(self.parameter):
            column = registry.law("archard").study_column  # plain Archard's mass loss: mass_loss_mg
            if column not in frame.columns:
                return np.full(len(frame), math.nan)
            return pd.to_numeric(frame[column], errors="coerce").to_numpy(dtype=float)
        law = registry.law(self.name)
        grid, block = _curves(law, frame)
        if len(grid) < 2:
            return np.full(len(frame), math.nan)
        return np.array([float(np.interp(self.parameter, grid, row)) for row in block])

    def height_left(self, frame: pd.DataFrame) -> float:
        """The least fraction of its height a touched bump keeps at the end of the test, over the
        rows of `frame`, at this parameter (NaN for a law that does not wear the caps flat)."""
        if not math.isfinite(self.parameter):
            return math.nan
        law = registry.law(self.name)
        if law.height_left is None:
            return math.nan
        grid, block = _curves(law, frame, law.height_left_column)
        if len(grid) < 2:
            return math.nan
        left = [float(np.interp(self.parameter, grid, row)) for row in block if np.isfinite(row).all()]
        return min(left) if left else math.nan


@dataclass(frozen=True)
class Ranking:
    """The long table (one row per mechanism and plate), the laws left out and why, and the
    mechanisms under which the plate that wears least differs."""

    table: pd.DataFrame
    left_out: tuple[str, ...]
    best_by_mechanism: Mapping[str, str]

    @property
    def flips(self) -> bool:
        """True when the least-wearing plate is not the same under every mechanism shown."""
        return len(set(self.best_by_mechanism.values())) > 1

    def sentence(self) -> str:
        """One line for the front page: which plate wears least under each mechanism."""
        if not self.best_by_mechanism:
            return "no mechanism could be read on the plates' runs"
        parts = []
        for mechanism, best in self.best_by_mechanism.items():
            rows = self.table[(self.table["mechanism"] == mechanism) & (self.table["plate"] == best.split(" = ")[0])]
            change = float(rows["change_vs_smooth_percent"].iloc[0]) if len(rows) else math.nan
            shown = f" ({change:+.0f} % vs smooth)" if math.isfinite(change) and best != "smooth" else ""
            left = float(rows["height_left_fraction"].iloc[0]) if len(rows) else math.nan
            if math.isfinite(left):
                shown += (
                    ", a bump worn flat within the test"
                    if left <= 0.0
                    else f", its most worn bump keeps {100 * left:.0f} % of its height"
                )
            parts.append(f"{mechanism}: {best}{shown}")
        head = (
            "the plate that wears least depends on the mechanism"
            if self.flips
            else "the same plate wears least under every mechanism"
        )
        return head + " — " + "; ".join(parts)


def _curves(
    law: registry.WearLaw, frame: pd.DataFrame, column: Callable[[float], str] | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """(grid, rows x grid values) of a curve law from the columns `frame` has: its mass losses, or
    another per-grid-value column (``column``: grid value -> column name, e.g. its height left)."""
    if law.parameter is None:
        raise ValueError(f"wear law {law.name!r} has no parameter grid")
    name = column or law.curve_column
    pairs = [(v, name(v)) for v in law.parameter.grid if name(v) in frame.columns]
    grid = np.array([v for v, _ in pairs], dtype=float)
    if not pairs:
        return grid, np.empty((len(frame), 0))
    block = np.column_stack([pd.to_numeric(frame[c], errors="coerce").to_numpy(dtype=float) for _, c in pairs])
    return grid, block


def parameter_for_change(
    law: registry.WearLaw, smooth: pd.DataFrame, bumped: pd.DataFrame, change_pct: float
) -> float | None:
    """The law's parameter at which bumped/smooth mass loss equals 1 + change/100, by linear
    interpolation of the ratio between grid values (the first crossing); None if the ratio does
    not reach it inside the grid."""
    if law.parameter is None or law.curve is None:
        return None
    grid_s, s = _curves(law, smooth)
    grid_b, b = _curves(law, bumped)
    if len(grid_s) < 2 or not np.array_equal(grid_s, grid_b):
        return None
    ratio = b.mean(axis=0) / s.mean(axis=0)
    target = 1.0 + change_pct / 100.0
    gap = ratio - target
    for i in range(len(grid_s) - 1):
        if not (math.isfinite(gap[i]) and math.isfinite(gap[i + 1])):
            continue
        if gap[i] == 0.0:
            return float(grid_s[i])
        if gap[i] * gap[i + 1] < 0.0:
            t = gap[i] / (gap[i] - gap[i + 1])
            return float(grid_s[i] + t * (grid_s[i + 1] - grid_s[i]))
    return float(grid_s[-1]) if gap[-1] == 0.0 else None


def nearest_to_paper(results: pd.DataFrame | None) -> pd.DataFrame | None:
    """The bumped design runs at the design point nearest the paper's plate (distance in units of
    each factor's span in the design), None without bumped runs that carry D and S."""
    if results is None or not {"D", "S", "point_type"} <= set(results.columns):
        return None
    bumped = results[results["point_type"].astype(str) != BASELINE].dropna(subset=["D", "S"])
    if bumped.empty:
        return None
    spans = {f: float(bumped[f].max() - bumped[f].min()) or 1.0 for f in PAPER_PLATE}
    distance = sum(((bumped[f] - v) / spans[f]) ** 2 for f, v in PAPER_PLATE.items()) ** 0.5
    nearest = distance.min()
    point = bumped.loc[distance.idxmin(), ["D", "S"]]
    same = (bumped["D"] == point["D"]) & (bumped["S"] == point["S"])
    return bumped[same] if math.isfinite(nearest) else None


def choose_laws(results: pd.DataFrame | None) -> tuple[list[LawChoice], list[str]]:
    """Archard plus every curve law that reaches the paper's change on the design's run nearest the
    paper's plate (with that parameter), and a line for each law that does not."""
    chosen = [LawChoice("archard", "Archard", math.nan, "", "the reference (one K): cannot give the paper's -64 %")]
    left_out: list[str] = []
    smooth = None if results is None else results[results["point_type"].astype(str) == BASELINE]
    near = nearest_to_paper(results) if results is not None else None
    if results is None or smooth is None or smooth.empty or near is None:
        return chosen, ["no smooth baseline or bumped design run: the mechanisms' parameters cannot be set"]
    where = f"design run at D {near['D'].iloc[0]:g} / S {near['S'].iloc[0]:g}"
    for law in registry.curve_laws():
        if law.parameter is None:
            continue
        if not all(c in results.columns for c in law.curve_columns()):
            left_out.append(f"{law.title}: the runs store no response curve of it (older runs)")
            continue
        value = parameter_for_change(law, smooth, near, PAPER_CHANGE_PCT)
        if value is None:
            left_out.append(
                f"{law.title}: no {law.parameter.symbol} in its grid "
                f"[{law.parameter.grid[0]:g}, {law.parameter.grid[-1]:g}] gives the paper's "
                f"{PAPER_CHANGE_PCT:+.0f} % on the {where}: not a surviving mechanism"
            )
            continue
        chosen.append(
            LawChoice(
                law.name,
                law.name.replace("_", " "),
                value,
                law.parameter.text(float(f"{value:.3g}")),
                f"gives the paper's {PAPER_CHANGE_PCT:+.0f} % on the {where}",
            )
        )
    return chosen, left_out


def rank_plates(
    results: pd.DataFrame | None,
    plates: Sequence[tuple[str, pd.DataFrame | None]],
) -> Ranking:
    """Each plate's mean mass loss under every chosen law, its change vs smooth and its rank (1 =
    least wear; tied plates share a rank). `plates`: (name, its runs) for the bumped plates (their
    confirmation rows are read); the smooth plate is the design's baseline run."""
    laws, left_out = choose_laws(results)
    smooth = None if results is None else results[results["point_type"].astype(str) == BASELINE]
    groups: list[tuple[str, pd.DataFrame]] = []
    if smooth is not None and not smooth.empty:
        groups.append(("smooth", smooth))
    for name, frame in plates:
        if frame is not None and "point_type" in frame.columns:
            runs = frame[frame["point_type"].astype(str) == CONFIRMATION]
            if not runs.empty:
                groups.append((name, runs))
    rows: list[dict[str, object]] = []
    best: dict[str, str] = {}
    frames = dict(groups)
    for law in laws:
        label = law.title + (f", {law.parameter_text}" if law.parameter_text else "")
        measured = [(name, law.values(frame)) for name, frame in groups]
        if not any(np.isfinite(v).any() for _, v in measured):
            continue
        means = {name: float(np.nanmean(v)) for name, v in measured}
        spread = {name: _relative_range(v) for name, v in measured}
        smooth_mean = means.get("smooth", math.nan)
        order = sorted(means, key=lambda n: means[n])
        ranks: dict[str, int] = {}
        ties: dict[str, list[str]] = {n: [] for n in order}
        for i, name in enumerate(order):
            if i and _tied(means[order[i - 1]], means[name], spread[order[i - 1]], spread[name]):
                ranks[name] = ranks[order[i - 1]]
                ties[name].append(order[i - 1])
                ties[order[i - 1]].append(name)
            else:
                ranks[name] = i + 1
        if order:
            winners = [n for n in order if ranks[n] == 1]
            best[label] = " = ".join(winners)
        for name, values in measured:
            rows.append(
                {
                    "mechanism": label,
                    "parameter": law.source,
                    "plate": name,
                    "runs": int(np.isfinite(values).sum()),
                    "mass_loss_mg": means[name],
                    "change_vs_smooth_percent": (
                        100.0 * (means[name] - smooth_mean) / smooth_mean
                        if name != "smooth" and math.isfinite(smooth_mean) and smooth_mean
                        else math.nan
                    ),
                    "rank": ranks[name],
                    "tied_with": ", ".join(ties[name]),
                    "height_left_fraction": law.height_left(frames[name]) if name != "smooth" else math.nan,
                }
            )
    return Ranking(pd.DataFrame(rows, columns=list(COLUMNS)), tuple(left_out), best)


def _relative_range(values: np.ndarray) -> float:
    finite = values[np.isfinite(values)]
    if len(finite) < 2 or not finite.mean():
        return 0.0
    return float((finite.max() - finite.min()) / abs(finite.mean()))


def _tied(a: float, b: float, spread_a: float, spread_b: float) -> bool:
    """Two means closer than either plate's own run-to-run scatter (at least TIE_FLOOR)."""
    if not (math.isfinite(a) and math.isfinite(b)) or not max(abs(a), abs(b)):
        return False
    return abs(a - b) / max(abs(a), abs(b)) < max(spread_a, spread_b, TIE_FLOOR)
