"""The response surface a user fits: `fit_response_surface` returns a `ResponseSurface`, the
fitted surface with its statistics (`bionic.rsm.surface`) plus the search of the design region
(`bionic.rsm.search`), the canonical analysis (`bionic.rsm.canonical`) and backward
elimination (`bionic.rsm.reduction`) as methods."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

from bionic.errors import DesignError
from bionic.rsm import canonical, reduction, search
from bionic.rsm.data import checked_data, coded_factors, ranges_for, replicate_groups
from bionic.rsm.surface import FittedSurface
from bionic.rsm.terms import LETTERS, Term, find_aliases, model_matrix, model_terms, parse_terms

Ranges = Mapping[str, tuple[float, float]]


class ResponseSurface(FittedSurface):
    """A fitted polynomial response surface (statsmodels OLS on coded factors).

    Built by `fit_response_surface`; all inputs and outputs of the public methods are in natural
    units unless the name says coded.
    """

    def optimize(
        self,
        goal: search.Goal = "min",
        fixed: Mapping[str, float] | None = None,
        bounds: Ranges | None = None,
        alpha: float = 0.05,
    ) -> search.Optimum:
        """Minimise, maximise or reach a target within the design region (see `search.optimize`)."""
        return search.optimize(self, goal, fixed, bounds, alpha)

    def solve_target(
        self,
        target: float,
        fixed: Mapping[str, float] | None = None,
        bounds: Ranges | None = None,
        prefer: Mapping[str, float] | None = None,
    ) -> dict[str, float]:
        """Natural factor values where the prediction equals `target` (see `search.solve_target`)."""
        return search.solve_target(self, target, fixed, bounds, prefer)

    def reachable_range(
        self, fixed: Mapping[str, float] | None = None, bounds: Ranges | None = None
    ) -> tuple[float, float]:
        """Lowest and highest predicted response within the design region."""
        return search.reachable_range(self, fixed, bounds)

    def stationary_point(self) -> canonical.StationaryPoint:
        """Where the gradient vanishes, and its kind (see `canonical.stationary_point`)."""
        return canonical.stationary_point(self)

    def backward(self, alpha_out: float = 0.1, hierarchical: bool = True) -> ResponseSurface:
        """Backward elimination: drop the least significant term (p > alpha_out) until all
        remaining terms are significant; with `hierarchical`, a term stays while a higher-order
        term contains it (Design-Expert's default)."""
        reduction.check_alpha_out(alpha_out)
        current: ResponseSurface = self
        label = f"{self.model.split(' ')[0]} (backward, alpha_out {alpha_out:g})"
        while drop := reduction.term_to_drop(current.terms, current.result.pvalues, alpha_out, hierarchical):
            keep = [n for n in current.term_names[1:] if n != drop]
            current = fit_response_surface(
                current.data,
                current.factors,
                current.response,
                terms=keep,
                ranges=dict(zip(current.factors, zip(current.low, current.high))),
                region=dict(zip(current.factors, zip(current.region_low, current.region_high))),
                _label=label,
            )
        return current


def fit_response_surface(
    data: pd.DataFrame,
    factors: Sequence[str],
    response: str,
    model: str = "quadratic",
    ranges: Ranges | None = None,
    *,
    terms: Sequence[str] | None = None,
    region: Ranges | None = None,
    _label: str | None = None,
) -> ResponseSurface:
    """Fit a polynomial response surface with statsmodels OLS on coded factors.

    `ranges` {factor: (low, high)} define the coding (low -> -1, high -> +1; default the data's
    min/max) and, unless `region` is given, the design region searched by `optimize` and
    `solve_target`.  `terms` (Design-Expert names, e.g. ["A", "B", "AB", "A^2"]) fits an explicit
    model instead of a named one.  Refuses: a missing column, empty/non-numeric cells, a factor
    with one level, fewer runs than terms + 1, aliased terms.  Warns (in `.warnings`): residual df
    below 3, zero pure error, leverage 1.
    """
    clean = checked_data(data, factors, response)
    factors = list(factors)
    low, high = ranges_for(clean, factors, ranges, "ranges")
    region_low, region_high = ranges_for(clean, factors, region, "region") if region is not None else (low, high)
    if terms is not None:
        term_list, label = parse_terms(terms, len(factors)), _label or "custom"
    else:
        term_list, label = model_terms(model, len(factors)), model
    term_list = _estimable_terms(
        coded_factors(clean, factors, low, high), term_list, label, reduce=model == "reduced-cubic" and terms is None
    )
    surface = ResponseSurface(clean, factors, response, label, term_list, low, high, region_low, region_high)
    surface.warnings.extend(fit_warnings(surface))
    return surface


def _estimable_terms(coded: np.ndarray, terms: list[Term], label: str, reduce: bool) -> list[Term]:
    """The terms, refusing aliased ones (or dropping them when `reduce`) and a saturated fit."""
    names = [t.name(LETTERS) for t in terms]
    aliases = find_aliases(model_matrix(coded, terms), names)
    if aliases and reduce:
        terms = [t for t, n in zip(terms, names) if n not in aliases]
        aliases = {}
    n, p = len(coded), len(terms)
    if n < p + 1:
        raise DesignError(
            f"model {label} has {p} terms but the data have {n} runs: a fit needs at least "
            f"{p + 1} runs (one residual degree of freedom); use a smaller model or more runs"
        )
    if aliases:
        listed = "; ".join(aliases.values())
        raise DesignError(
            f"model {label} is aliased in this design ({listed}): its coefficients cannot be "
            f"estimated separately; use a smaller model or model='reduced-cubic'"
        )
    return terms


def fit_warnings(surface: FittedSurface) -> list[str]:
    """What makes a fit hard to judge: few residual df, zero or no pure error, leverage 1."""
    warnings = []
    df = surface.df_resid
    if df < 3:
        warnings.append(
            f"only {df} residual degree(s) of freedom ({surface.n_runs} runs, "
            f"{len(surface.terms)} terms): R^2 says little about this fit"
        )
    lof = surface.lack_of_fit
    if lof.df_pe > 0 and lof.ss_pe == 0:
        warnings.append(
            f"pure error is zero: the {lof.df_pe + len(np.unique(replicate_groups(surface.coded)))} "
            f"runs include replicates with identical responses (a deterministic simulation "
            f"repeated without a different seed?): no lack-of-fit test"
        )
    elif lof.df_pe == 0:
        warnings.append("no replicated runs: pure error and the lack-of-fit test are not available")
    high = np.flatnonzero(surface.leverage > 1 - 1e-10)
    if len(high):
        runs = ", ".join(str(i + 1) for i in high)
        warnings.append(
            f"run(s) {runs} have leverage 1 (the model passes through them exactly): "
            f"PRESS and predicted R^2 are not defined"
        )
    return warnings
