"""Design-Expert's fit summary: the candidate models compared by sequential sums of squares,
lack of fit and model statistics, and the model the data suggest."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd
from statsmodels.regression.linear_model import OLS  # not statsmodels.api: it loads every model (~0.5 s)
from statsmodels.stats.anova import anova_lm

from bionic.rsm.data import checked_data, coded_factors, pure_error, ranges_for, replicate_groups
from bionic.rsm.surface import FittedSurface, LackOfFit, adequate_precision, press_of, sums_of_squares_table
from bionic.rsm.terms import CANDIDATES, LETTERS, MODEL_LABELS, Term, find_aliases, model_matrix, model_terms

NAN = float("nan")
STAT_COLUMNS = ["model", "std_dev", "r2", "adj_r2", "pred_r2", "press", "adeq_precision", "df_resid", "aliased", "note"]


@dataclass
class FitSummary:
    """Design-Expert's fit summary: sequential SS, lack of fit, model statistics, suggestion."""

    sequential: pd.DataFrame
    lack_of_fit: pd.DataFrame
    statistics: pd.DataFrame
    suggested: str
    reason: str
    aliases: dict[str, dict[str, str]]
    warnings: list[str]

    def to_dict(self) -> dict[str, Any]:
        return {
            "suggested": self.suggested,
            "reason": self.reason,
            "aliases": self.aliases,
            "warnings": self.warnings,
            "statistics": records(self.statistics),
            "sequential": records(self.sequential),
            "lack_of_fit": records(self.lack_of_fit),
        }


#: a model is nearly saturated when its lack of fit has at most this many degrees of freedom ...
SATURATED_LOF_DF = 1
#: ... or when the studentized residuals of its unreplicated runs are all this close in magnitude
#: (max/min - 1): with one residual degree of freedom per distinct point left, the fit forces them equal
EQUAL_RESIDUALS = 0.02

#: what "aliased" means, said once where the report or fit summary first names an alias
ALIASING_WORDS = (
    "aliased terms cannot be estimated apart in this design: their columns of the model matrix "
    "are identical (e.g. with every factor at the coded levels -1, 0, +1 only, A^3 = A because "
    "x^3 = x there), so each listed term is dropped and its effect is carried by the term it equals"
)


@dataclass(frozen=True)
class Saturation:
    """How much a fitted model leaves the data to test it with: terms, distinct design points,
    lack-of-fit degrees of freedom, and the spread of the unreplicated runs' studentized residuals
    (max/min of |r|; 1 = all equal). `saturated`: too little left to test the model, so its R^2
    says little (it follows the points by construction)."""

    model: str
    terms: int
    distinct_points: int
    lack_of_fit_df: int
    residual_ratio: float
    equal_residual: float

    @property
    def saturated(self) -> bool:
        equal = math.isfinite(self.residual_ratio) and self.residual_ratio - 1 <= EQUAL_RESIDUALS
        return self.lack_of_fit_df <= SATURATED_LOF_DF or equal

    def describe(self) -> str:
        """One line a reader understands without the fit summary."""
        equal = (
            f"; the studentized residuals of the unreplicated runs are all +/- {self.equal_residual:.2g}"
            if math.isfinite(self.residual_ratio) and self.residual_ratio - 1 <= EQUAL_RESIDUALS
            else ""
        )
        return (
            f"the {self.model} model has {self.terms} terms on {self.distinct_points} distinct design points "
            f"(lack-of-fit df {self.lack_of_fit_df}){equal}: it is nearly saturated, so its R² follows "
            "the points by construction and does not test the model"
        )


def saturation(surface: FittedSurface) -> Saturation:
    """The saturation of a fitted surface (`Saturation`)."""
    groups = replicate_groups(surface.coded)
    distinct = int(len(np.unique(groups)))
    single = np.array([np.sum(groups == g) == 1 for g in groups])
    with np.errstate(all="ignore"):
        resid = np.abs(np.asarray(surface.studentized_residuals, float))
    shown = resid[single & np.isfinite(resid)]
    ratio = float(shown.max() / shown.min()) if shown.size >= 3 and shown.min() > 0 else math.nan
    return Saturation(
        model=str(surface.model),
        terms=len(surface.terms),
        distinct_points=distinct,
        lack_of_fit_df=distinct - len(surface.terms),
        residual_ratio=ratio,
        equal_residual=float(np.median(shown)) if shown.size else math.nan,
    )


def records(frame: pd.DataFrame) -> list[dict[str, Any]]:
    """Table rows as JSON-ready dicts ({'source': index, column: value}; non-finite -> None)."""
    out = []
    for index, row in frame.iterrows():
        item = {"source": index}
        for key, value in row.items():
            if isinstance(value, (float, np.floating)) and not math.isfinite(value):
                value = None
            item[key] = value.item() if hasattr(value, "item") else value
        out.append(item)
    return out


def estimable_fit(coded: np.ndarray, y: np.ndarray, terms: list[Term]) -> tuple[Any, list[Term], dict[str, str]]:
    """OLS on the terms that are not aliased; also returns the kept terms and the aliases."""
    names = [t.name(LETTERS) for t in terms]
    aliases = find_aliases(model_matrix(coded, terms), names)
    kept = [t for t, n in zip(terms, names) if n not in aliases]
    res = OLS(y, pd.DataFrame(model_matrix(coded, kept), columns=[t.name(LETTERS) for t in kept])).fit()
    return res, kept, aliases


@dataclass
class _Tables:
    """The rows of the three tables while the candidate models are compared."""

    sequential: list[tuple] = field(default_factory=list)
    lack: list[tuple] = field(default_factory=list)
    stats: list[tuple] = field(default_factory=list)
    fits: dict[str, dict[str, Any]] = field(default_factory=dict)
    aliases: dict[str, dict[str, str]] = field(default_factory=dict)


def fit_summary(
    data: pd.DataFrame,
    factors: Sequence[str],
    response: str,
    ranges: Mapping[str, tuple[float, float]] | None = None,
    models: Sequence[str] = CANDIDATES,
    significance: float = 0.05,
) -> FitSummary:
    """Compare the candidate models as Design-Expert's fit summary does.

    Sequential SS: each model against the previous one, F against the larger model's residual
    mean square (statsmodels `anova_lm`).  An aliased model is fitted on its estimable terms for
    the tables, flagged "Aliased" and never suggested.  Suggested: the highest-order model whose
    added terms are significant (p < `significance`) and that is not aliased.
    """
    clean = checked_data(data, factors, response)
    factors = list(factors)
    y = clean[response].to_numpy(dtype=float)
    low, high = ranges_for(clean, factors, ranges, "ranges")
    coded = coded_factors(clean, factors, low, high)
    models = [m for m in models if not (m == "2fi" and len(factors) == 1)]
    ss_pe, df_pe = pure_error(coded, y)
    tables = _compare_models(coded, y, models, ss_pe, df_pe)
    sequential = sums_of_squares_table(tables.sequential, ["sum_sq", "df", "F", "p", "note"])
    lack = sums_of_squares_table(tables.lack, ["sum_sq", "df", "F", "p", "note"])
    statistics = pd.DataFrame(tables.stats, columns=STAT_COLUMNS).set_index("model")
    suggested, reason = suggest(models, tables.fits, significance)
    if suggested:
        _mark_suggested(suggested, (sequential, lack, statistics))
    warnings = _summary_warnings(models, tables.aliases, ss_pe, df_pe)
    return FitSummary(sequential, lack, statistics, suggested, reason, tables.aliases, warnings)


def _compare_models(coded: np.ndarray, y: np.ndarray, models: Sequence[str], ss_pe: float, df_pe: int) -> _Tables:
    """Fit each candidate in turn and fill the sequential, lack-of-fit and statistics rows."""
    n, k = len(y), coded.shape[1]
    tables = _Tables(sequential=[("Mean vs Total", float(n * y.mean() ** 2), 1, NAN, NAN, "")])
    previous = last_estimable = OLS(y, np.ones((n, 1))).fit()
    previous_terms = [Term((0,) * k)]
    for i, m in enumerate(models):
        res, kept, aliases = estimable_fit(coded, y, model_terms(m, k))
        tables.aliases[m] = aliases
        label = f"{MODEL_LABELS[m]} vs {MODEL_LABELS.get(models[i - 1], 'Mean') if i else 'Mean'}"
        new_df, df_resid = len(kept) - len(previous_terms), int(round(res.df_resid))
        if df_resid < 1 or new_df < 1:
            _add_unfittable(tables, m, label, previous, res, new_df, df_resid, bool(aliases))
            last_estimable = res if df_resid >= 1 else last_estimable
        else:
            _add_model(tables, m, label, previous, res, len(kept), new_df, ss_pe, df_pe, bool(aliases))
            last_estimable = res
        previous, previous_terms = res, kept
    tables.sequential.append(("Residual", float(last_estimable.ssr), int(round(last_estimable.df_resid)), NAN, NAN, ""))
    tables.sequential.append(("Total", float(np.sum(y**2)), n, NAN, NAN, ""))
    if df_pe > 0:
        tables.lack.append(("Pure Error", ss_pe, df_pe, NAN, NAN, ""))
    return tables


def _add_unfittable(
    tables: _Tables, m: str, label: str, previous: Any, res: Any, new_df: int, df_resid: int, aliased: bool
) -> None:
    """Rows of a model that adds no estimable term or leaves no residual df."""
    note = "Aliased" if aliased else "no residual df"
    ss = float(previous.ssr - res.ssr) if new_df >= 1 else 0.0
    tables.sequential.append((label, ss, max(new_df, 0), NAN, NAN, note))
    tables.stats.append((MODEL_LABELS[m], NAN, float(res.rsquared), NAN, NAN, NAN, NAN, df_resid, aliased, note))
    tables.fits[m] = {"ok": False, "aliased": aliased}


def _add_model(
    tables: _Tables,
    m: str,
    label: str,
    previous: Any,
    res: Any,
    n_terms: int,
    new_df: int,
    ss_pe: float,
    df_pe: int,
    aliased: bool,
) -> None:
    """Rows of a fitted model: its sequential F test, lack of fit and statistics."""
    note = "Aliased" if aliased else ""
    table = anova_lm(previous, res)
    p_seq = float(table["Pr(>F)"].iloc[1])
    tables.sequential.append((label, float(table["ss_diff"].iloc[1]), new_df, float(table["F"].iloc[1]), p_seq, note))
    df_resid = int(round(res.df_resid))
    lof = LackOfFit.test(float(res.ssr), df_resid, ss_pe, df_pe)
    tables.lack.append((MODEL_LABELS[m], lof.ss_lof, lof.df_lof, lof.F, lof.p, note))
    press = press_of(res)
    pred_r2 = 1 - press / float(res.centered_tss) if math.isfinite(press) else NAN
    tables.stats.append(
        (
            MODEL_LABELS[m],
            float(math.sqrt(res.mse_resid)),
            float(res.rsquared),
            float(res.rsquared_adj),
            pred_r2,
            press,
            adequate_precision(res, n_terms),
            df_resid,
            aliased,
            note,
        )
    )
    tables.fits[m] = {
        "ok": True,
        "aliased": aliased,
        "p_seq": p_seq,
        "adj_r2": float(res.rsquared_adj),
        "p_lof": lof.p,
        "df_resid": df_resid,
    }


def _mark_suggested(suggested: str, frames: Sequence[pd.DataFrame]) -> None:
    label = MODEL_LABELS["cubic" if suggested == "reduced-cubic" else suggested]
    flag = "Suggested (reduced)" if suggested == "reduced-cubic" else "Suggested"
    for frame in frames:
        for idx in frame.index:
            if idx == label or idx.startswith(label + " vs"):
                frame.loc[idx, "note"] = (f"{flag}; " + frame.loc[idx, "note"]).rstrip("; ")


def _summary_warnings(models: Sequence[str], aliases: dict[str, dict[str, str]], ss_pe: float, df_pe: int) -> list[str]:
    warnings: list[str] = []
    if df_pe == 0:
        warnings.append("no replicated runs: pure error and the lack-of-fit tests are not available")
    elif ss_pe == 0:
        warnings.append(
            "pure error is zero (replicates gave identical responses): lack-of-fit tests are "
            "meaningless; replicates of a simulation must differ by seed"
        )
    explained = False
    for m in models:
        if aliases.get(m):
            words = "" if explained else f" ({ALIASING_WORDS})"
            warnings.append(f"{MODEL_LABELS[m]} model is aliased: " + "; ".join(aliases[m].values()) + words)
            explained = True
    return warnings


def suggest(models: Sequence[str], fits: dict[str, dict[str, Any]], significance: float) -> tuple[str, str]:
    """Design-Expert's suggestion (highest-order significant, non-aliased model), one step beyond
    it (the reduced cubic when the aliased cubic's estimable terms matter), and why."""
    usable = [m for m in models if fits.get(m, {}).get("ok") and not fits[m]["aliased"]]
    if not usable:
        return "", "no candidate model can be fitted to these data without aliasing"
    significant = [m for m in usable if fits[m]["p_seq"] < significance]
    if significant:
        best = significant[-1]
        reason = (
            f"highest-order model whose added terms are significant (sequential p = "
            f"{fits[best]['p_seq']:.4g} < {significance:g}) and that is not aliased"
        )
    else:
        best = max(usable, key=lambda m: fits[m]["adj_r2"])
        reason = f"no model adds significant terms; highest adjusted R^2 ({fits[best]['adj_r2']:.4f})"
    cubic = fits.get("cubic", {})
    if (
        cubic.get("ok")
        and cubic.get("aliased")
        and cubic.get("p_seq", 1.0) < significance
        and cubic.get("df_resid", 0) >= 3
        and best != "cubic"
    ):
        # Design-Expert stops at the aliased cubic; its estimable terms are significant, so the
        # reduced cubic (aliased terms dropped) is the model the data ask for
        return "reduced-cubic", (
            f"the cubic is aliased but its estimable terms are significant (sequential "
            f"p = {cubic['p_seq']:.4g} < {significance:g}), with "
            f"{cubic['df_resid']} residual df: the reduced cubic (aliased terms "
            f"dropped); Design-Expert's rule alone would give {best}"
        )
    p_lof = fits[best].get("p_lof", float("nan"))
    if math.isfinite(p_lof) and p_lof < 0.10:
        reason += f"; but its lack of fit is significant (p = {p_lof:.4g})"
    return best, reason
