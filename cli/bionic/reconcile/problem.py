"""The value objects a reconcile passes between its modules.

`Problem`  what is compared: the observations, their uncertainties, the measured conditions and
           the scale parameters fitted to any vector of predictions (scales.Calibrator);
`Criteria` the decision thresholds (docs/reconcile.md);
`Verdict`  the words of a decision or a final verdict (a `str` enum: reconcile.json keeps the words).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from enum import Enum

import numpy as np
import pandas as pd

from bionic.reconcile.scales import Calibrated, Calibrator

ALPHA = 0.01
BIC_MARGIN = 6.0
COLLINEAR = 0.95


class Verdict(str, Enum):
    """The verdict words (selection.py's module docstring says when each is given).

    A `str` enum written out by hand (enum.StrEnum is Python 3.11+; the project supports 3.10):
    str() and format() give the word, as StrEnum's do."""

    def __str__(self) -> str:
        return str.__str__(self)

    def __format__(self, format_spec: str) -> str:
        return str.__format__(self, format_spec)

    EFFECT = "effect"
    NO_MISSING_EFFECT = "no missing effect"
    AMBIGUOUS = "ambiguous"
    UNEXPLAINED = "unexplained"
    PRIOR_EDGE = "prior edge"
    PARTLY_EXPLAINED = "partly explained"

    @property
    def names_effect(self) -> bool:
        """True for the verdicts that name adopted effects (effect, prior edge, partly explained)."""
        return self in (Verdict.EFFECT, Verdict.PRIOR_EDGE, Verdict.PARTLY_EXPLAINED)


@dataclass(frozen=True)
class Criteria:
    """Decision thresholds: significance level, BIC margin, cosine of nearly collinear signatures."""

    alpha: float = ALPHA
    bic_margin: float = BIC_MARGIN
    collinear: float = COLLINEAR


@dataclass(frozen=True)
class Problem:
    """Observations y with standard uncertainties s (ones when sigma is unknown: the scatter
    estimates it), their responses, labels and conditions, and the scales fitted to predictions."""

    y: np.ndarray
    s: np.ndarray
    sigma_known: bool
    responses: tuple[str, ...]
    conditions: pd.DataFrame
    labels: tuple[str, ...]
    calibrate: Calibrator | None = None

    @property
    def n(self) -> int:
        return len(self.y)

    @property
    def s_eff(self) -> np.ndarray:
        """The weights' uncertainties: s with sigma known, else ones."""
        return np.asarray(self.s, float) if self.sigma_known else np.ones(self.n)

    @property
    def k_scales(self) -> int:
        return self.calibrate.k if self.calibrate is not None else 0

    def calibrated(self, raw: np.ndarray) -> Calibrated | None:
        """The scales fitted to raw predictions (None: no scale acts on these responses)."""
        return self.calibrate(raw) if self.calibrate is not None else None

    def scaled(self, raw: np.ndarray) -> np.ndarray:
        """Raw predictions with the scales fitted."""
        cal = self.calibrated(raw)
        return cal.predictions if cal is not None else np.asarray(raw, float)

    def with_observations(self, y: np.ndarray, s: np.ndarray, calibrate: Calibrator | None) -> Problem:
        """The same conditions with other observations (the confusion matrix' replicates)."""
        return replace(self, y=np.asarray(y, float), s=np.asarray(s, float), calibrate=calibrate)
