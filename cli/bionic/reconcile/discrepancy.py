"""Discrepancy laws: what the library leaves unexplained, said as a hypothesis to test.

When no library effect closes a significant gap, the ratio measured / predicted q = y / m of each
response is fitted, per condition column, by simple laws (statsmodels WLS with the known
uncertainties, "fixed scale" covariance when u is stated):

* power law   q = q0 (c / c_ref)^alpha   (log q linear in log c; c > 0)
* linear      q = q0 + b (c - c_ref)
* two levels  q = q0 + b [c = level 2]   (a categorical condition, e.g. plate_kind)

against the constant q = q0 (a pure level).  The law with the lowest BIC is reported when it beats
the constant by more than the BIC margin and its slope is significant (p < alpha); the words say
which condition the missing effect follows and how, e.g. "bending_modulus_Pa (measured /
model) scales with stalk_diameter_mm as (d / 5)^alpha, alpha = -0.30 ± 0.01".  This is a
description of the residuals, not a model of the physics.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd
from statsmodels.regression.linear_model import WLS  # not statsmodels.api: it loads every model (~0.5 s)

from bionic.reconcile.problem import Criteria, Problem

#: among laws the data do not tell apart, the one reported
PREFERENCE = ("power", "linear", "two levels")


def _wls(q: np.ndarray, u: np.ndarray, X: np.ndarray, sigma_known: bool) -> Any:
    model = WLS(q, X, weights=1.0 / u**2)
    if sigma_known:
        return model.fit(cov_type="fixed scale", cov_kwds={"scale": 1.0})
    return model.fit()


def _bic(res: Any, q: np.ndarray, u: np.ndarray, fitted: np.ndarray, k: int, sigma_known: bool) -> float:
    n = len(q)
    if sigma_known:
        return float(np.sum(((q - fitted) / u) ** 2)) + k * math.log(n)
    sse = max(float(np.sum(((q - fitted) / u) ** 2)), 1e-300)
    return n * math.log(sse / n) + k * math.log(n)


def fit_laws(q: np.ndarray, u: np.ndarray, conditions: pd.DataFrame, sigma_known: bool) -> list[dict[str, Any]]:
    """Every applicable law of q against each condition column, plus the constant."""
    q, u = np.asarray(q, float), np.asarray(u, float)
    n = len(q)
    ones = np.ones((n, 1))
    const = _wls(q, u, ones, sigma_known)
    laws: list[dict[str, Any]] = [  # the JSON records of reconcile.json: the keys differ per law
        {
            "law": "constant",
            "condition": None,
            "q0": float(const.params[0]),
            "q0_se": float(const.bse[0]),
            "bic": _bic(const, q, u, const.fittedvalues, 1, sigma_known),
            "k": 1,
            "p_value": math.nan,
        }
    ]
    if n < 2:
        return laws
    for name in conditions.columns:
        col = conditions[name]
        present = col.notna().to_numpy() & np.array([v is not None for v in col])
        if not present.all():
            continue
        if col.map(lambda v: isinstance(v, str)).any():
            levels = sorted(set(col))
            if len(levels) != 2:
                continue
            # the reference level is the one where the model agrees best (mean ratio nearest 1)
            levels.sort(key=lambda lv: abs(float(np.mean(q[(col == lv).to_numpy()])) - 1.0))
            x = (col == levels[1]).to_numpy(dtype=float)
            res = _wls(q, u, np.column_stack([np.ones(n), x]), sigma_known)
            laws.append(
                {
                    "law": "two levels",
                    "condition": str(name),
                    "levels": levels,
                    "q0": float(res.params[0]),
                    "q0_se": float(res.bse[0]),
                    "slope": float(res.params[1]),
                    "slope_se": float(res.bse[1]),
                    "ratio": float((res.params[0] + res.params[1]) / res.params[0]),
                    "p_value": float(res.pvalues[1]),
                    "k": 2,
                    "bic": _bic(res, q, u, res.fittedvalues, 2, sigma_known),
                }
            )
            continue
        x = col.to_numpy(dtype=float)
        if len(np.unique(x)) < 2:
            continue
        ref = float(np.median(np.unique(x)))  # the middle of the measured levels
        res = _wls(q, u, np.column_stack([np.ones(n), x - ref]), sigma_known)
        laws.append(
            {
                "law": "linear",
                "condition": str(name),
                "reference": ref,
                "q0": float(res.params[0]),
                "q0_se": float(res.bse[0]),
                "slope": float(res.params[1]),
                "slope_se": float(res.bse[1]),
                "p_value": float(res.pvalues[1]),
                "k": 2,
                "range": [float(x.min()), float(x.max())],
                "bic": _bic(res, q, u, res.fittedvalues, 2, sigma_known),
            }
        )
        if (x > 0).all() and (q > 0).all():
            lq, lu = np.log(q), u / q
            pres = _wls(lq, lu, np.column_stack([np.ones(n), np.log(x / ref)]), sigma_known)
            fitted = np.exp(pres.fittedvalues)
            laws.append(
                {
                    "law": "power",
                    "condition": str(name),
                    "reference": ref,
                    "q0": float(np.exp(pres.params[0])),
                    "q0_se": float(np.exp(pres.params[0]) * pres.bse[0]),
                    "exponent": float(pres.params[1]),
                    "exponent_se": float(pres.bse[1]),
                    "p_value": float(pres.pvalues[1]),
                    "k": 2,
                    "range": [float(x.min()), float(x.max())],
                    "bic": _bic(pres, q, u, fitted, 2, sigma_known),
                }
            )
    return laws


def law_words(response: str, law: dict[str, Any]) -> str:
    """One sentence a user can test."""
    c = law["condition"]
    if law["law"] == "power":
        return (
            f"{response} (measured / model) scales with {c} as ({c} / {law['reference']:g})^alpha, "
            f"alpha = {law['exponent']:.3g} ± {law['exponent_se']:.2g}"
        )
    if law["law"] == "linear":
        lo, hi = law["range"]
        change = 100 * law["slope"] * (hi - lo) / law["q0"] if law["q0"] else math.nan
        return (
            f"{response} (measured / model) changes linearly with {c}: slope {law['slope']:.3g} ± "
            f"{law['slope_se']:.2g} per unit ({change:+.3g} % from {lo:g} to {hi:g})"
        )
    if law["law"] == "two levels":
        a, b = law["levels"]
        return (
            f"{response} (measured / model) at {c} = {b} is {law['ratio']:.3g} of that at {c} = {a} "
            f"({100 * (law['ratio'] - 1):+.3g} %, slope {law['slope']:.3g} ± {law['slope_se']:.2g})"
        )
    return f"{response} (measured / model) is a constant {law['q0']:.4g} ± {law['q0_se']:.2g}"


def characterise(problem: Problem, u: np.ndarray, pred: np.ndarray, criteria: Criteria) -> list[dict[str, Any]]:
    """Per response: the laws tried and the chosen one (or none) with its words, for the ratio of
    the problem's observations to the predictions `pred` with uncertainties `u` (the scales' included)."""
    y, u, pred = (np.asarray(a, float) for a in (problem.y, u, pred))
    conditions, sigma_known = problem.conditions, problem.sigma_known
    alpha, bic_margin = criteria.alpha, criteria.bic_margin
    responses = np.asarray(list(problem.responses))
    out = []
    for response in dict.fromkeys(responses):
        mask = responses == response
        if mask.sum() < 2 or np.any(pred[mask] == 0):
            continue
        q = y[mask] / pred[mask]
        uq = u[mask] / np.abs(pred[mask])
        conds = (
            conditions[mask].reset_index(drop=True)
            if len(conditions.columns)
            else pd.DataFrame(index=range(mask.sum()))
        )
        laws = fit_laws(q, uq, conds, sigma_known)
        const = laws[0]
        qualifying = sorted(
            (law for law in laws[1:] if law["p_value"] < alpha and const["bic"] - law["bic"] > bic_margin),
            key=lambda l: l["bic"],
        )
        chosen = None
        if qualifying:
            # laws within the BIC margin of the best are not told apart by the data: prefer the
            # scale-free power law, then the linear one, of the best law's condition
            best = qualifying[0]
            close = [
                law
                for law in qualifying
                if law["condition"] == best["condition"] and law["bic"] - best["bic"] <= bic_margin
            ]
            chosen = min(close, key=lambda l: (PREFERENCE.index(l["law"]), l["bic"]))
        out.append(
            {
                "response": str(response),
                "n": int(mask.sum()),
                "laws": laws,
                "chosen": chosen,
                "words": law_words(str(response), chosen)
                if chosen
                else f"{response}: no simple law of one condition describes the remaining gap "
                f"(best: {law_words(str(response), min(laws, key=lambda l: l['bic']))})",
            }
        )
    return out
