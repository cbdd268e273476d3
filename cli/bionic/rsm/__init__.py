"""Response surfaces: polynomial models fitted with statsmodels OLS on coded factors, a
Design-Expert-like fit summary (sequential sums of squares, lack of fit, R^2, adjusted and
predicted R^2, adequate precision, suggested model), ANOVA, and optimisation in the design region.

Modules (one responsibility each, as pyDOE3 splits its designs):

- `terms`: model terms and named models, the model matrix, aliases;
- `data`: checked input columns, coding ranges, replicate groups, pure error;
- `surface`: the fitted surface and its statistics (ANOVA, lack of fit, R^2, PRESS, adequate
  precision, coefficients, equation, predictions and intervals);
- `summary`: Design-Expert's fit summary and suggested model;
- `search`: goals, the optimum in the design region, target solving;
- `canonical`: the stationary point and its kind;
- `reduction`: backward elimination;
- `model`: `ResponseSurface` (surface + search + canonical + reduction) and `fit_response_surface`;
- `desirability`: Derringer-Suich desirability, public, and the multi-response optimum;
- `flatness`: whether a response moves beyond its replicate scatter (no optimising of noise).

Conventions (Design-Expert's):
- Factors are coded to [-1, +1] from `ranges` (natural low/high; default: the data's min/max).
  Terms are named with letters, A = first factor, B = second ...: ``A``, ``AB``, ``A^2``,
  ``A^2B``.  `coefficients_natural` expands the coded polynomial into natural units.
- Models: ``linear``, ``2fi`` (+ two-factor interactions), ``quadratic`` (+ squares), ``cubic``
  (+ A^2B, AB^2, A^3, B^3 ... and ABC: the full cubic; for 2 factors exactly the paper's model),
  ``reduced-cubic`` (the cubic without the terms the design aliases, as Design-Expert reduces it).
- The ANOVA of a model uses partial (type III) sums of squares; pure error comes from runs with
  identical factor settings (replicates).
- The design region for optimisation is the box of the coding ranges unless `region` is given.
"""

from __future__ import annotations

from bionic.rsm.canonical import StationaryPoint
from bionic.rsm.data import clean_data, pure_error, replicate_groups
from bionic.rsm.desirability import (
    DesirabilityOptimum,
    desirability,
    optimize_desirability,
    overall_desirability,
)
from bionic.rsm.flatness import FLAT_P, FLAT_RELATIVE_SPREAD, ResponseSignal, moving_responses, response_signal
from bionic.rsm.model import ResponseSurface, fit_response_surface
from bionic.rsm.search import Goal, Optimum, goal_label, parse_goal
from bionic.rsm.summary import FitSummary, fit_summary
from bionic.rsm.surface import FittedSurface, LackOfFit
from bionic.rsm.terms import (
    CANDIDATES,
    LETTERS,
    MODEL_LABELS,
    MODELS,
    Term,
    find_aliases,
    model_matrix,
    model_terms,
    parse_terms,
)

__all__ = [
    "CANDIDATES",
    "FLAT_P",
    "FLAT_RELATIVE_SPREAD",
    "LETTERS",
    "MODELS",
    "MODEL_LABELS",
    "DesirabilityOptimum",
    "FitSummary",
    "FittedSurface",
    "Goal",
    "LackOfFit",
    "Optimum",
    "ResponseSignal",
    "ResponseSurface",
    "StationaryPoint",
    "Term",
    "clean_data",
    "desirability",
    "find_aliases",
    "fit_response_surface",
    "fit_summary",
    "goal_label",
    "model_matrix",
    "model_terms",
    "moving_responses",
    "optimize_desirability",
    "overall_desirability",
    "parse_goal",
    "parse_terms",
    "pure_error",
    "replicate_groups",
    "response_signal",
]
