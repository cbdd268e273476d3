"""The fitted surface and its statistics: the OLS fit on coded factors, lack of fit against pure
error, R^2 (adjusted, predicted), PRESS, adequate precision, ANOVA, coefficients (coded and
natural), the equation, predictions and their intervals.

Searching the surface (optimum, target, stationary point) and reducing it (backward elimination)
live in `bionic.rsm.search`, `bionic.rsm.canonical` and `bionic.rsm.reduction`;
`bionic.rsm.model.ResponseSurface` puts them together.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, TypeAlias

import numpy as np
import pandas as pd
from scipy import stats
from statsmodels.regression.linear_model import OLS  # not statsmodels.api: it loads every model (~0.5 s)

from bionic.doe import to_coded
from bionic.errors import DataError, DesignError
from bionic.rsm.data import coded_factors, pure_error
from bionic.rsm.terms import LETTERS, Term, model_matrix, model_terms

Points: TypeAlias = pd.DataFrame | Mapping[str, Any]


@dataclass
class LackOfFit:
    """Lack-of-fit test: residual = lack of fit + pure error (replicates)."""

    ss_lof: float
    df_lof: int
    ss_pe: float
    df_pe: int
    F: float
    p: float

    @property
    def available(self) -> bool:
        return self.df_pe > 0 and self.df_lof > 0 and self.ss_pe > 0

    @classmethod
    def test(cls, ss_resid: float, df_resid: int, ss_pe: float, df_pe: int) -> LackOfFit:
        """F = MS_lack-of-fit / MS_pure-error (nan when there is no pure error to test against)."""
        ss_lof, df_lof = ss_resid - ss_pe, df_resid - df_pe
        if df_pe > 0 and df_lof > 0 and ss_pe > 0:
            f_value = (ss_lof / df_lof) / (ss_pe / df_pe)
            p_value = float(stats.f.sf(f_value, df_lof, df_pe))
        else:
            f_value = p_value = float("nan")
        return cls(max(ss_lof, 0.0), df_lof, ss_pe, df_pe, float(f_value), p_value)


def press_of(result: Any) -> float:
    """Prediction error sum of squares (leave-one-out residuals e / (1 - h)); nan if any h = 1."""
    h = result.get_influence().hat_matrix_diag
    if np.any(h > 1.0 - 1e-10):
        return float("nan")
    return float(np.sum((np.asarray(result.resid) / (1.0 - h)) ** 2))


def adequate_precision(result: Any, n_terms: int) -> float:
    """Design-Expert's signal-to-noise ratio: range of predictions at the design points over
    the root of the average prediction variance p sigma^2 / n; above 4 is adequate."""
    fitted = np.asarray(result.fittedvalues)
    mean_var = n_terms * float(result.mse_resid) / len(fitted)
    return float((np.max(fitted) - np.min(fitted)) / math.sqrt(mean_var)) if mean_var > 0 else float("inf")


class FittedSurface:
    """A polynomial in coded factors fitted by statsmodels OLS, with Design-Expert's statistics.

    All inputs and outputs of the public methods are in natural units unless the name says coded.
    """

    def __init__(
        self,
        data: pd.DataFrame,
        factors: Sequence[str],
        response: str,
        model: str,
        terms: Sequence[Term],
        low: np.ndarray,
        high: np.ndarray,
        region_low: np.ndarray,
        region_high: np.ndarray,
    ) -> None:
        self.data = data
        self.factors = list(factors)
        self.response = response
        self.model = model
        self.terms = list(terms)
        self.low, self.high = np.asarray(low, float), np.asarray(high, float)
        self.region_low, self.region_high = np.asarray(region_low, float), np.asarray(region_high, float)
        self.coded = coded_factors(data, self.factors, self.low, self.high)
        self.y = data[response].to_numpy(dtype=float)
        self.term_names = [t.name(LETTERS) for t in self.terms]
        self.X = model_matrix(self.coded, self.terms)
        self.result = OLS(self.y, pd.DataFrame(self.X, columns=self.term_names)).fit()
        #: the coded coefficients as a plain array: `result.params` builds a pandas Series on every
        #: access (milliseconds), and an optimiser predicts tens of thousands of times
        self.params_coded = np.asarray(self.result.params, dtype=float)
        self.warnings: list[str] = []
        self._leverage = self.result.get_influence().hat_matrix_diag
        ss_pe, df_pe = pure_error(self.coded, self.y)
        self.lack_of_fit = LackOfFit.test(float(self.result.ssr), self.df_resid, ss_pe, df_pe)

    # ------------------------------------------------------------------ statistics
    @property
    def letters(self) -> dict[str, str]:
        """Letter -> factor name (A = first factor ...)."""
        return {LETTERS[i]: name for i, name in enumerate(self.factors)}

    @property
    def n_runs(self) -> int:
        return int(len(self.y))

    @property
    def df_resid(self) -> int:
        return int(round(self.result.df_resid))

    @property
    def r2(self) -> float:
        return float(self.result.rsquared)

    @property
    def adj_r2(self) -> float:
        return float(self.result.rsquared_adj)

    @property
    def std_dev(self) -> float:
        return float(math.sqrt(self.result.mse_resid))

    @property
    def mean(self) -> float:
        return float(self.y.mean())

    @property
    def cv_percent(self) -> float:
        return float(100.0 * self.std_dev / abs(self.mean)) if self.mean else float("nan")

    @property
    def leverage(self) -> np.ndarray:
        return self._leverage

    @property
    def press(self) -> float:
        """Prediction error sum of squares (leave-one-out residuals e / (1 - h)); nan if h = 1."""
        return press_of(self.result)

    @property
    def pred_r2(self) -> float:
        """Predicted R^2 = 1 - PRESS / SS_total (corrected)."""
        sst = float(np.sum((self.y - self.y.mean()) ** 2))
        return float(1.0 - self.press / sst) if math.isfinite(self.press) else float("nan")

    @property
    def adeq_precision(self) -> float:
        """Design-Expert's adequate precision (see `adequate_precision`); above 4 is adequate."""
        return adequate_precision(self.result, len(self.terms))

    @property
    def residuals(self) -> np.ndarray:
        return np.asarray(self.result.resid)

    @property
    def fitted(self) -> np.ndarray:
        return np.asarray(self.result.fittedvalues)

    @property
    def studentized_residuals(self) -> np.ndarray:
        """Externally studentized residuals (Design-Expert's default diagnostic)."""
        with np.errstate(all="ignore"):
            return np.asarray(self.result.get_influence().resid_studentized_external)

    def statistics(self) -> dict[str, float]:
        """Headline statistics of the fit as plain numbers."""
        lof = self.lack_of_fit
        return {
            "n_runs": self.n_runs,
            "terms": len(self.terms),
            "df_resid": self.df_resid,
            "std_dev": self.std_dev,
            "mean": self.mean,
            "cv_percent": self.cv_percent,
            "r2": self.r2,
            "adj_r2": self.adj_r2,
            "pred_r2": self.pred_r2,
            "press": self.press,
            "adeq_precision": self.adeq_precision,
            "model_F": float(self.result.fvalue),
            "model_p": float(self.result.f_pvalue),
            "lack_of_fit_F": lof.F,
            "lack_of_fit_p": lof.p,
            "pure_error_df": lof.df_pe,
        }

    # ------------------------------------------------------------------ tables
    def anova(self) -> pd.DataFrame:
        """ANOVA of the model: Model, each term (partial SS), Residual, Lack of Fit, Pure Error,
        Cor Total; columns sum_sq, df, mean_sq, F, p."""
        res = self.result
        mse = float(res.mse_resid)
        nan = float("nan")
        rows: list[tuple[str, float, int, float, float]] = [
            ("Model", float(res.ess), int(round(res.df_model)), float(res.fvalue), float(res.f_pvalue))
        ]
        for name in self.term_names[1:]:
            t_value = float(res.tvalues[name])
            rows.append((name, t_value**2 * mse, 1, t_value**2, float(res.pvalues[name])))
        rows.append(("Residual", float(res.ssr), self.df_resid, nan, nan))
        lof = self.lack_of_fit
        if lof.df_pe > 0:
            rows.append(("Lack of Fit", lof.ss_lof, lof.df_lof, lof.F, lof.p))
            rows.append(("Pure Error", lof.ss_pe, lof.df_pe, nan, nan))
        rows.append(("Cor Total", float(res.centered_tss), self.n_runs - 1, nan, nan))
        return sums_of_squares_table(rows, ["sum_sq", "df", "F", "p"])

    @property
    def coefficients_coded(self) -> pd.Series:
        """Coefficients in coded units, indexed by term name (Intercept, A, B, AB, A^2 ...)."""
        return pd.Series(np.asarray(self.result.params), index=self.term_names, name="coded")

    def coefficient_table(self, alpha: float = 0.05) -> pd.DataFrame:
        """Coded coefficients with standard errors, confidence limits, t, p and VIF."""
        res = self.result
        ci = np.asarray(res.conf_int(alpha))
        table = pd.DataFrame(
            {
                "estimate": np.asarray(res.params),
                "std_error": np.asarray(res.bse),
                "ci_low": ci[:, 0],
                "ci_high": ci[:, 1],
                "t": np.asarray(res.tvalues),
                "p": np.asarray(res.pvalues),
            },
            index=self.term_names,
        )
        table["vif"] = variance_inflation(self.X)
        return table

    @property
    def coefficients_natural(self) -> pd.Series:
        """The same polynomial in natural units, indexed by natural term names (D, S, D*S, D^2 ...)."""
        poly = natural_polynomial(np.asarray(self.result.params), self.terms, self.low, self.high)
        order = {t.powers: i for i, t in enumerate(model_terms("cubic", len(self.factors)))}
        keys = sorted(poly, key=lambda p: (order.get(p, len(order)), p))
        names = [Term(p).name(self.factors, joiner="*") for p in keys]
        return pd.Series([poly[p] for p in keys], index=names, name="natural")

    def equation(self, natural: bool = False, digits: int = 6) -> str:
        """The fitted equation as text, e.g. ``y = 79.94 + 0.995 A + ...`` (coded letters)."""
        series = self.coefficients_natural if natural else self.coefficients_coded
        parts = []
        for name, value in series.items():
            if name == "Intercept":
                parts.append(f"{value:.{digits}g}")
            else:
                parts.append(f"{'-' if value < 0 else '+'} {abs(value):.{digits}g} {name}")
        return f"{self.response} = " + " ".join(parts)

    # ------------------------------------------------------------------ prediction
    def _coded_points(self, natural: Points) -> np.ndarray:
        if isinstance(natural, pd.DataFrame):
            missing = [f for f in self.factors if f not in natural.columns]
            if missing:
                raise DataError(f"prediction points: column {missing[0]!r} is missing")
            values = natural[self.factors].to_numpy(dtype=float)
        else:
            missing = [f for f in self.factors if f not in natural]
            if missing:
                raise DataError(f"prediction point: factor {missing[0]!r} is missing")
            columns = [np.atleast_1d(np.asarray(natural[f], dtype=float)) for f in self.factors]
            values = np.column_stack(np.broadcast_arrays(*columns))
        if not np.all(np.isfinite(values)):
            raise DataError("prediction points: factor values must be finite numbers")
        return np.atleast_2d(to_coded(values, self.low, self.high))

    def predict_coded(self, coded: np.ndarray) -> np.ndarray:
        return model_matrix(np.atleast_2d(coded), self.terms) @ self.params_coded

    def predict(self, natural: Points) -> np.ndarray:
        """Predicted response at natural factor values (DataFrame rows or a mapping)."""
        return self.predict_coded(self._coded_points(natural))

    def _intervals(self, natural: Points, alpha: float) -> pd.DataFrame:
        if not 0 < alpha < 1:
            raise DesignError(f"alpha = {alpha}: must be between 0 and 1")
        X = model_matrix(self._coded_points(natural), self.terms)
        return self.result.get_prediction(pd.DataFrame(X, columns=self.term_names)).summary_frame(alpha=alpha)

    def prediction_interval(self, natural: Points, alpha: float = 0.05, n_obs: int = 1) -> np.ndarray:
        """(n x 2) limits [lo, hi] of the (1 - alpha) prediction interval of a new run, or of the
        mean of `n_obs` new runs (Design-Expert's confirmation interval)."""
        frame = self._intervals(natural, alpha)
        if n_obs == 1:
            return frame[["obs_ci_lower", "obs_ci_upper"]].to_numpy()
        if isinstance(n_obs, bool) or not isinstance(n_obs, (int, np.integer)) or n_obs < 1:
            raise DesignError(f"n_obs = {n_obs!r}: must be a whole number >= 1")
        se = np.sqrt(frame["mean_se"].to_numpy() ** 2 + self.result.mse_resid / n_obs)
        t = stats.t.ppf(1 - alpha / 2, self.result.df_resid)
        mean = frame["mean"].to_numpy()
        return np.column_stack([mean - t * se, mean + t * se])

    def confidence_interval(self, natural: Points, alpha: float = 0.05) -> np.ndarray:
        """(n x 2) limits of the (1 - alpha) confidence interval of the mean response."""
        frame = self._intervals(natural, alpha)
        return frame[["mean_ci_lower", "mean_ci_upper"]].to_numpy()


def sums_of_squares_table(rows: Sequence[tuple], columns: Sequence[str]) -> pd.DataFrame:
    """Rows (source, sum_sq, df, ...) as a table indexed by source, with mean_sq after df."""
    table = pd.DataFrame(list(rows), columns=["source", *columns]).set_index("source")
    table.insert(2, "mean_sq", table["sum_sq"] / table["df"].where(table["df"] > 0))
    return table


def variance_inflation(X: np.ndarray) -> np.ndarray:
    """Variance inflation factors of the non-intercept columns (1 = orthogonal; nan for column 0)."""
    vif = [float("nan")]
    for j in range(1, X.shape[1]):
        col = X[:, j] - X[:, j].mean()
        others = np.delete(X, j, axis=1)
        coef, *_ = np.linalg.lstsq(others, X[:, j], rcond=None)
        resid = X[:, j] - others @ coef
        ss = float(col @ col)
        r2 = 1.0 - float(resid @ resid) / ss if ss > 0 else 1.0
        vif.append(1.0 / (1.0 - r2) if r2 < 1 else float("inf"))
    return np.asarray(vif)


def natural_polynomial(
    coefficients: np.ndarray, terms: Sequence[Term], low: np.ndarray, high: np.ndarray
) -> dict[tuple[int, ...], float]:
    """The coded polynomial expanded in natural units: {powers: coefficient}.

    Each coded factor is (X_i - c_i) / h_i; its power is expanded binomially.
    """
    centre, half = (low + high) / 2.0, (high - low) / 2.0
    poly: dict[tuple[int, ...], float] = {}
    for coef, term in zip(coefficients, terms):
        expanded = [
            [(m, math.comb(e, m) * (-centre[i]) ** (e - m) / half[i] ** e) for m in range(e + 1)]
            for i, e in enumerate(term.powers)
        ]
        for combo in itertools.product(*expanded):
            powers = tuple(m for m, _ in combo)
            poly[powers] = poly.get(powers, 0.0) + coef * float(np.prod([c for _, c in combo]))
    return poly
