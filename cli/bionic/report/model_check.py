"""Whether the data can test the design response's chosen model, and which model's statistics
the report headlines.

A model with (almost) as many terms as distinct design points follows the points by
construction: R^2 near 1, equal studentized residuals, one lack-of-fit degree of freedom. Such a
model is flagged, and the report headlines instead the largest standard model the data can test
(lack-of-fit df >= 2, not saturated): its R^2, predicted R^2 and lack-of-fit p. The optimum
itself stays the one `bionic optimize` found (the report never re-optimises).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import pandas as pd

from bionic import rsm
from bionic import study_files as sf
from bionic.errors import BionicError
from bionic.report.context import JsonDoc
from bionic.report.refit import refit_design
from bionic.rsm.summary import Saturation, saturation
from bionic.study import Study

#: the standard models tried, largest first, for the one the data can test
TESTABLE_MODELS = ("quadratic", "2fi", "linear")
#: a lack of fit below this p rejects the testable model too
LACK_OF_FIT_ALPHA = 0.05


@dataclass(frozen=True)
class FitStats:
    """The statistics a headline quotes of one fitted model."""

    model: str
    terms: int
    r2: float
    pred_r2: float
    lack_of_fit_df: int
    lack_of_fit_p: float

    def words(self) -> str:
        lof = (
            f"lack of fit p = {self.lack_of_fit_p:.2g} on {self.lack_of_fit_df} df"
            if math.isfinite(self.lack_of_fit_p)
            else f"lack of fit not testable ({self.lack_of_fit_df} df)"
        )
        return f"{self.model} ({self.terms} terms): R² {self.r2:.3f}, predicted R² {self.pred_r2:.3f}, {lof}"


def _stats(surface: rsm.ResponseSurface) -> FitStats:
    lof = surface.lack_of_fit
    return FitStats(str(surface.model), len(surface.terms), surface.r2, surface.pred_r2, int(lof.df_lof), float(lof.p))


@dataclass(frozen=True)
class ModelCheck:
    """The chosen model's saturation and statistics, and the testable model headlined instead
    (None when the chosen model can be tested itself, or no smaller model fits)."""

    saturation: Saturation
    chosen: FitStats
    testable: FitStats | None

    @property
    def flagged(self) -> bool:
        return self.saturation.saturated

    def headline(self) -> str:
        """The fit statistics a headline quotes, with why (one line)."""
        if not self.flagged:
            return f"model {self.chosen.words()}"
        if self.testable is None:
            return f"FLAGGED: {self.saturation.describe()}; no smaller standard model fits these data"
        verdict = (
            "; its lack of fit is significant, so these data confirm neither model's shape: read the "
            "optimum as a trend to be checked by the confirmation runs"
            if math.isfinite(self.testable.lack_of_fit_p) and self.testable.lack_of_fit_p < LACK_OF_FIT_ALPHA
            else ""
        )
        return (
            f"FLAGGED: {self.saturation.describe()}. Headlined instead, the largest model the data can "
            f"test: {self.testable.words()}{verdict} (the optimum is the {self.chosen.model} model's, as "
            "bionic optimize chose)"
        )


def check_model(
    optimum: JsonDoc | None, results: pd.DataFrame | None, study: Study, response: str
) -> ModelCheck | None:
    """The check of optimum.json's model for `response`, refitted from results.csv; None if it
    cannot be refitted (the section says why elsewhere)."""
    try:
        surface, _ = refit_design(optimum, results, study, response)
    except (BionicError, KeyError, ValueError, TypeError, IndexError):
        return None
    state = saturation(surface)
    testable = None
    if state.saturated and results is not None:
        data, _ = sf.split_baseline(results)
        ranges = {f.name: (float(f.low), float(f.high)) for f in study.design.factors}
        for model in TESTABLE_MODELS:
            try:
                candidate = rsm.fit_response_surface(
                    data,
                    surface.factors,
                    response,
                    model=model,
                    ranges=ranges if set(surface.factors) <= set(ranges) else None,
                )
            except (BionicError, ValueError):
                continue
            if not saturation(candidate).saturated and len(candidate.terms) < len(surface.terms):
                testable = _stats(candidate)
                break
    return ModelCheck(state, _stats(surface), testable)
