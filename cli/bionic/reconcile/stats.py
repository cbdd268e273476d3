"""Statistics of a reconcile: residuals, significance, trends, candidate fits and the decision.

Notation: y measured values, s their standard uncertainties, m model predictions, r = y - m,
z = r / s.  With stated uncertainties (sigma known) chi^2 = sum z^2 is compared with its chi^2(n)
quantile and -2 ln L = chi^2 (+ const); without them (uncertainty from the scatter) s = 1 and the
Gaussian profile likelihood -2 ln L = n ln(SSE / n) is used, with F tests instead of chi^2 tests.

Criteria (docs/reconcile.md): the gap is significant when the chi^2 test or a trend test of the
residuals against a condition variable (Bonferroni over the variables) has p < alpha.  A
candidate *helps* when its likelihood-ratio (or F) test against the base model has p < alpha and
it lowers BIC by more than `bic_margin`.  The best helping candidate is named when it beats every
other helping candidate by more than `bic_margin`; otherwise the tied ones are reported as
ambiguous, with the cosine similarity of their signatures (> `collinear` = nearly collinear).
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any, TypedDict

import numpy as np
import pandas as pd
from scipy import interpolate, optimize
from scipy import stats as sps

from bionic.reconcile.problem import ALPHA, BIC_MARGIN, COLLINEAR, Criteria, Problem, Verdict  # noqa: F401
from bionic.reconcile.words import number

#: fits the scale parameters to raw predictions: calibrate(pred, keep=None) -> .predictions, .chi2, .k
Calibrate = Any


# ------------------------------------------------------------------------------ the gap
def gap_summary(
    y: np.ndarray, pred: np.ndarray, s: np.ndarray, responses: Sequence[str], sigma_known: bool, k_params: int = 0
) -> dict[str, Any]:
    """RMSE and bias per response, max |z|, chi^2 and chi^2/dof, and the chi^2 (or bias t) test."""
    y, pred, s = (np.asarray(a, dtype=float) for a in (y, pred, s))
    r = y - pred
    n = len(y)
    per: dict[str, dict[str, float]] = {}
    for name in dict.fromkeys(responses):
        mask = np.asarray(responses) == name
        rr = r[mask]
        scale = float(np.mean(np.abs(y[mask]))) or 1.0
        per[name] = {
            "n": int(mask.sum()),
            "rmse": float(np.sqrt(np.mean(rr**2))),
            "bias": float(np.mean(rr)),
            "rmse_relative": float(np.sqrt(np.mean(rr**2)) / scale),
            "bias_relative": float(np.mean(rr) / scale),
        }
    out: dict[str, Any] = {"n": n, "per_response": per}
    dof = max(n - k_params, 0)
    if sigma_known:
        z = r / s
        chi2 = float(np.sum(z**2))
        out.update(
            max_abs_z=float(np.max(np.abs(z))) if n else math.nan,
            chi2=chi2,
            dof=dof,
            chi2_per_dof=chi2 / dof if dof else math.nan,
            p_value=float(sps.chi2.sf(chi2, dof)) if dof else math.nan,
            test="chi2",
        )
    else:
        sse = float(np.sum(r**2))
        sd = math.sqrt(sse / dof) if dof else math.nan
        out.update(
            sse=sse,
            residual_sd=sd,
            dof=dof,
            max_abs_z=float(np.max(np.abs(r)) / sd) if dof and sd > 0 else math.nan,
            chi2=math.nan,
            chi2_per_dof=math.nan,
            test="t (bias)",
        )
        if n >= 2:
            t = float(np.mean(r) / (np.std(r, ddof=1) / math.sqrt(n))) if np.std(r, ddof=1) > 0 else math.inf
            out["p_value"] = float(2 * sps.t.sf(abs(t), n - 1))
        else:
            out["p_value"] = math.nan
    return out


def trend_tests(r: np.ndarray, s: np.ndarray, conditions: pd.DataFrame, sigma_known: bool) -> list[dict[str, Any]]:
    """Does the residual trend with a condition?  Weighted slope of r on x (known sigma: z test;
    else t test); a categorical condition: difference of the weighted group means."""
    r, s = np.asarray(r, float), np.asarray(s, float)
    w = 1.0 / s**2 if sigma_known else np.ones_like(r)
    out = []
    for name in conditions.columns:
        col = conditions[name]
        present = col.notna().to_numpy() & np.array([v is not None for v in col])
        if present.sum() < 3:
            continue
        values = col[present]
        if values.map(lambda v: isinstance(v, str)).any():
            levels = sorted(set(values))
            if len(levels) != 2:
                continue
            x = (values == levels[1]).to_numpy(dtype=float)
            label = f"{levels[1]} - {levels[0]}"
        else:
            x = values.to_numpy(dtype=float)
            if len(np.unique(x)) < 2:
                continue
            label = "per unit"
        rr, ww = r[present], w[present]
        xm = np.sum(ww * x) / np.sum(ww)
        sxx = float(np.sum(ww * (x - xm) ** 2))
        if sxx <= 0:
            continue
        slope = float(np.sum(ww * (x - xm) * rr) / sxx)
        if sigma_known:
            se = math.sqrt(1.0 / sxx)
            stat = slope / se
            p = float(2 * sps.norm.sf(abs(stat)))
        else:
            n = len(rr)
            if n < 3:
                continue
            intercept = float(np.sum(ww * rr) / np.sum(ww)) - slope * xm
            res = rr - intercept - slope * x
            sd = math.sqrt(float(np.sum(res**2)) / (n - 2))
            se = sd / math.sqrt(sxx) if sd > 0 else math.inf
            stat = slope / se if se > 0 else math.inf
            p = float(2 * sps.t.sf(abs(stat), n - 2))
        out.append(
            {
                "condition": str(name),
                "slope": slope,
                "slope_se": se,
                "statistic": stat,
                "p_value": p,
                "levels": label,
                "range": [float(np.min(x)), float(np.max(x))] if label == "per unit" else None,
            }
        )
    return out


def significance(gap: dict[str, Any], trends: list[dict[str, Any]], alpha: float = ALPHA) -> dict[str, Any]:
    """Whether the disagreement is significant: the chi^2 (or bias) test, or any trend test with
    Bonferroni correction over the tested conditions.  With no degree of freedom left (as many
    fitted parameters as observations) the chi^2 test is undefined: then the largest |z| is
    tested against the Bonferroni normal quantile over the rows."""
    p_gap = gap.get("p_value", math.nan)
    m = max(len(trends), 1)
    trend_hits = [t["condition"] for t in trends if t["p_value"] < alpha / m]
    significant = (math.isfinite(p_gap) and p_gap < alpha) or bool(trend_hits)
    out = {"alpha": alpha, "p_gap": p_gap, "trend_alpha": alpha / m, "trending_with": trend_hits}
    if not math.isfinite(p_gap) and gap.get("dof") == 0 and math.isfinite(gap.get("max_abs_z", math.nan)):
        n = max(int(gap.get("n", 1)), 1)
        p_z = float(min(1.0, n * 2 * sps.norm.sf(gap["max_abs_z"])))
        out.update(p_gap=p_z, test_without_dof="max |z| (Bonferroni over rows)")
        significant = significant or p_z < alpha
    out["significant"] = bool(significant)
    return out


# ------------------------------------------------------------------------------ interpolation
@dataclass
class RowCurve:
    """One observation's simulated response at several coordinates (an effect's signature)."""

    coords: np.ndarray
    values: np.ndarray
    reciprocal: bool = False

    def __post_init__(self) -> None:
        order = np.argsort(self.coords)
        c, v = np.asarray(self.coords, float)[order], np.asarray(self.values, float)[order]
        keep = np.concatenate([[True], np.diff(c) > 1e-15 * max(1.0, float(np.max(np.abs(c))))])
        self.coords, self.values = c[keep], v[keep]
        target = 1.0 / self.values if self.reciprocal else self.values
        # scipy's PCHIP kept as its cubic pieces in plain floats: a fit evaluates one coordinate at
        # a time, ~10^5 times per reconcile, and scipy's call costs ~7 us of array handling per scalar
        self._breaks: list[float] = []
        self._pieces: list[tuple[float, ...]] = []
        if len(self.coords) >= 2:
            pchip = interpolate.PchipInterpolator(self.coords, target, extrapolate=True)
            self._breaks = [float(x) for x in pchip.x]
            self._pieces = [tuple(float(c) for c in pchip.c[:, i]) for i in range(pchip.c.shape[1])]

    def __call__(self, coord: float) -> float:
        """The interpolated response at one coordinate (the end pieces extrapolate, as scipy's
        PPoly with extrapolate=True)."""
        if not self._pieces:
            return float(self.values[0])
        x = float(coord)
        i = min(max(bisect.bisect_right(self._breaks, x) - 1, 0), len(self._pieces) - 1)
        c3, c2, c1, c0 = self._pieces[i]
        dx = x - self._breaks[i]
        value = ((c3 * dx + c2) * dx + c1) * dx + c0
        return 1.0 / value if self.reciprocal else value


# ------------------------------------------------------------------------------ fitting
@dataclass
class Fit:
    """A one-parameter weighted least-squares fit."""

    theta: float
    se: float
    chi2: float  # sum z^2 (sigma known) or SSE (sigma unknown)
    neg2loglik: float
    bic: float
    aicc: float
    at_bound: bool
    bounds: tuple[float, float]
    predictions: np.ndarray = field(repr=False)
    loo_rmse_z: float = math.nan
    loo_predictions: np.ndarray | None = field(default=None, repr=False)
    k: int = 1  # parameters fitted: this one, the scales and the effects adopted before it
    n: int = 0  # observations

    @property
    def exactly_determined(self) -> bool:
        """As many fitted parameters as observations: the fit passes through the data by construction
        (no chi^2/dof, no leave-one-out prediction; agreement is no evidence)."""
        return self.n <= self.k

    def as_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["predictions"] = [float(v) for v in self.predictions]
        d["loo_predictions"] = None if self.loo_predictions is None else [float(v) for v in self.loo_predictions]
        d["bounds"] = list(self.bounds)
        return d


def neg2loglik(r: np.ndarray, s: np.ndarray, sigma_known: bool) -> float:
    """-2 ln L up to a constant: chi^2 (known sigma) or n ln(SSE/n) (profile over sigma)."""
    if sigma_known:
        return float(np.sum((r / s) ** 2))
    n = len(r)
    sse = max(float(np.sum(r**2)), 1e-300)
    return n * math.log(sse / n)


def criteria(n2ll: float, n: int, k: int) -> tuple[float, float]:
    """(BIC, AICc) of a model with k fitted parameters (sigma, when estimated, is common to all)."""
    bic = n2ll + k * math.log(max(n, 1))
    aicc = n2ll + 2 * k + (2 * k * (k + 1) / (n - k - 1) if n - k - 1 > 0 else (math.inf if k else 0.0))
    return bic, aicc


def _cost(y: np.ndarray, s: np.ndarray, pred: np.ndarray, mask: np.ndarray, calibrate: Calibrate | None) -> float:
    if calibrate is not None:
        return float(calibrate(pred, mask).chi2)
    return float(np.sum(((y[mask] - pred[mask]) / s[mask]) ** 2))


def fit_parameter(
    problem: Problem,
    model: Callable[[float], np.ndarray],
    bounds: tuple[float, float],
    *,
    log_scale: bool = False,
    scan: int = 41,
    mask: np.ndarray | None = None,
) -> tuple[float, float]:
    """theta minimising the weighted SSE over `bounds` (grid scan + bounded Brent); returns (theta, chi2).

    With the problem's scales the cost is the chi^2 after fitting them (profiled out); `mask`: the
    observations that count (leave-one-out)."""
    y, s, calibrate = np.asarray(problem.y, float), problem.s_eff, problem.calibrate
    mask = np.ones(len(y), bool) if mask is None else mask
    lo, hi = bounds
    to = (lambda t: math.log(t)) if log_scale else (lambda t: t)
    back = (lambda u: math.exp(u)) if log_scale else (lambda u: u)
    ulo, uhi = to(lo), to(hi)

    def cost(u: float) -> float:
        return _cost(y, s, model(back(u)), mask, calibrate)

    grid = np.linspace(ulo, uhi, scan)
    costs = np.array([cost(u) for u in grid])
    best = int(np.argmin(costs))
    a, b = grid[max(best - 1, 0)], grid[min(best + 1, scan - 1)]
    if b > a:
        res = optimize.minimize_scalar(
            cost, bounds=(a, b), method="bounded", options={"xatol": 1e-10 * max(1.0, abs(b))}
        )
        u = float(res.x) if res.fun <= costs[best] else float(grid[best])
    else:
        u = float(grid[best])
    return back(u), cost(u)


def fit_candidate(
    problem: Problem,
    model: Callable[[float], np.ndarray],
    bounds: tuple[float, float],
    *,
    log_scale: bool = False,
    loo: bool = True,
    k_base: int = 0,
) -> Fit:
    """Fit, standard error (Gauss-Newton), information criteria and leave-one-out predictions.

    The problem's scales are fitted at every theta (their dof count in k); `k_base` counts
    parameters already in the model (effects adopted before this one)."""
    y, s_eff, sigma_known, calibrate = (
        np.asarray(problem.y, float),
        problem.s_eff,
        problem.sigma_known,
        problem.calibrate,
    )
    n = len(y)
    k_scales = calibrate.k if calibrate is not None else 0

    def scaled(theta: float) -> np.ndarray:
        raw = model(theta)
        return calibrate(raw).predictions if calibrate is not None else raw

    theta, _ = fit_parameter(problem, model, bounds, log_scale=log_scale)
    pred = scaled(theta)
    r = y - pred
    chi2 = calibrate(model(theta)).chi2 if calibrate is not None else float(np.sum((r / s_eff) ** 2))
    n2ll = chi2 if sigma_known else neg2loglik(r, s_eff, sigma_known)
    bic, aicc = criteria(n2ll, n, 1 + k_scales + k_base)
    # standard error from the local slope of the predictions (central difference, inside the bounds)
    lo, hi = bounds
    h = max(theta * 1e-3, 1e-12) if log_scale else max((hi - lo) * 1e-3, 1e-12)
    t1, t2 = max(lo, theta - h), min(hi, theta + h)
    jac = (scaled(t2) - scaled(t1)) / (t2 - t1) if t2 > t1 else np.zeros(n)
    info = float(np.sum((jac / s_eff) ** 2))
    se = 1.0 / math.sqrt(info) if info > 0 else math.inf
    if not sigma_known:
        dof = n - 1 - k_scales - k_base
        se *= math.sqrt(float(np.sum(r**2)) / dof) if dof > 0 else math.nan
    span = hi - lo
    at_bound = bool(min(theta - lo, hi - theta) <= 1e-3 * span)
    loo_pred = None
    loo_rmse = math.nan
    k_all = 1 + k_scales + k_base
    if loo and n >= 2 and n - 1 >= k_all:  # each left-out fit must still be determined by its rows
        loo_pred = np.empty(n)
        for i in range(n):
            keep = np.ones(n, bool)
            keep[i] = False
            ti, _ = fit_parameter(problem, model, bounds, log_scale=log_scale, mask=keep)
            raw = model(ti)
            loo_pred[i] = (calibrate(raw, keep).predictions if calibrate is not None else raw)[i]
        loo_rmse = float(np.sqrt(np.mean(((y - loo_pred) / s_eff) ** 2)))
    return Fit(
        theta,
        se,
        float(chi2 if sigma_known else np.sum((r / s_eff) ** 2)),
        n2ll,
        bic,
        aicc,
        at_bound,
        (lo, hi),
        pred,
        loo_rmse,
        loo_pred,
        k_all,
        n,
    )


def base_criteria(
    y: np.ndarray, s: np.ndarray, pred: np.ndarray, sigma_known: bool, calibrate: Calibrate | None = None, k: int = 0
) -> dict[str, float]:
    """BIC, AICc and LOO error of the base model (its only fitted parameters are the scales, or
    `k` already adopted ones; without any, LOO = the residuals)."""
    y, pred = np.asarray(y, float), np.asarray(pred, float)
    s_eff = np.asarray(s, float) if sigma_known else np.ones(len(y))
    n = len(y)
    if calibrate is not None:
        cal = calibrate(pred)
        scaled, chi2, k_all = cal.predictions, cal.chi2, k + cal.k
        loo = np.array([calibrate(pred, np.arange(n) != i).predictions[i] for i in range(n)]) if cal.k else scaled
    else:
        scaled, k_all = pred, k
        chi2 = float(np.sum(((y - pred) / s_eff) ** 2))
        loo = pred
    r = y - scaled
    n2ll = chi2 if sigma_known else neg2loglik(r, s_eff, sigma_known)
    bic, aicc = criteria(n2ll, n, k_all)
    return {
        "chi2": chi2,
        "neg2loglik": n2ll,
        "bic": bic,
        "aicc": aicc,
        "k": k_all,
        # a left-out fit with fewer rows than parameters predicts nothing: not defined
        "loo_rmse_z": float(np.sqrt(np.mean(((y - loo) / s_eff) ** 2))) if n - 1 >= k_all or not k_all else math.nan,
        "exactly_determined": bool(k_all and n <= k_all),
    }


class NestedTest(TypedDict):
    """A nested test's name (e.g. "F(1, 7)"), its statistic and p-value."""

    test: str
    statistic: float
    p_value: float


def nested_test(base_chi2: float, cand_chi2: float, n: int, sigma_known: bool, k_base: int = 0) -> NestedTest:
    """Does one extra parameter help?  LR test (chi^2(1) of the chi^2 drop, sigma known) or
    F(1, n - k_base - 1) (k_base: parameters the smaller model fits)."""
    drop = max(base_chi2 - cand_chi2, 0.0)
    if sigma_known:
        return {"test": "LR chi2(1)", "statistic": drop, "p_value": float(sps.chi2.sf(drop, 1))}
    dof = n - k_base - 1
    if dof <= 0 or cand_chi2 <= 0:
        return {
            "test": f"F(1, {dof})",
            "statistic": math.inf if drop > 0 else 0.0,
            "p_value": 0.0 if drop > 0 and dof > 0 else math.nan,
        }
    f = drop / (cand_chi2 / dof)
    return {"test": f"F(1, {dof})", "statistic": float(f), "p_value": float(sps.f.sf(f, 1, dof))}


def cosine(a: np.ndarray, b: np.ndarray) -> float:
    """Cosine similarity of two signature vectors (1: the same shape up to scale)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    na, nb = float(np.linalg.norm(a)), float(np.linalg.norm(b))
    return float(a @ b / (na * nb)) if na > 0 and nb > 0 else 0.0


# ------------------------------------------------------------------------------ the decision
@dataclass
class Decision:
    verdict: Verdict  # effect | no missing effect | ambiguous | unexplained
    best: str | None
    tied: list[str]
    helping: list[str]
    reasons: list[str]
    similarity: dict[str, float]  # best vs each tied candidate

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def decide(
    significant: bool,
    base: dict[str, float],
    candidates: dict[str, dict[str, Any]],
    signatures: dict[str, np.ndarray],
    criteria: Criteria | None = None,
) -> Decision:
    """Name the effect, say 'no missing effect', 'ambiguous' (tied candidates) or 'unexplained'.

    `candidates[name]` holds 'bic' and 'p_value' (nested test) of each fitted candidate;
    `signatures[name]` the weighted change of the predictions, (m_e - m_0) / s.
    """
    criteria = criteria or Criteria()
    alpha, bic_margin, collinear = criteria.alpha, criteria.bic_margin, criteria.collinear
    reasons: list[str] = []
    if not significant:
        reasons.append(f"the gap is not significant at alpha = {alpha:g} (chi^2 and trend tests)")
        return Decision(Verdict.NO_MISSING_EFFECT, None, [], [], reasons, {})
    helping = [name for name, c in candidates.items() if c["p_value"] < alpha and base["bic"] - c["bic"] > bic_margin]
    for name, c in candidates.items():
        if name not in helping:
            reasons.append(
                f"{name}: does not help (nested test p = {number(c['p_value'])}, "
                f"BIC {number(c['bic'] - base['bic'], '+.3g')} vs base)"
            )
    if not helping:
        reasons.append("the gap is significant but no effect of the library explains it")
        return Decision(Verdict.UNEXPLAINED, None, [], [], reasons, {})
    helping.sort(key=lambda nm: candidates[nm]["bic"])
    best = helping[0]
    tied = [nm for nm in helping[1:] if candidates[nm]["bic"] - candidates[best]["bic"] <= bic_margin]
    sim = {nm: cosine(signatures[best], signatures[nm]) for nm in helping[1:]}
    if tied:
        for nm in tied:
            kind = (
                "nearly collinear signatures"
                if abs(sim[nm]) > collinear
                else "signatures differ but the data do not separate them"
            )
            reasons.append(
                f"{best} and {nm} tie: delta BIC {candidates[nm]['bic'] - candidates[best]['bic']:.3g} "
                f"<= {bic_margin:g}, cosine similarity {sim[nm]:.3f} ({kind})"
            )
        return Decision(Verdict.AMBIGUOUS, best, tied, helping, reasons, sim)
    for nm in helping[1:]:
        reasons.append(
            f"{best} beats {nm} by delta BIC {candidates[nm]['bic'] - candidates[best]['bic']:.3g} "
            f"> {bic_margin:g} (cosine similarity {sim[nm]:.3f})"
        )
    reasons.append(
        f"{best} beats the base model by delta BIC {base['bic'] - candidates[best]['bic']:.3g} and its "
        f"nested test has p = {number(candidates[best]['p_value'])} < {alpha:g}"
    )
    return Decision(Verdict.EFFECT, best, [], helping, reasons, sim)


def separating_condition(a: Any, b: Any, conditions: pd.DataFrame, measured_responses: Sequence[str]) -> str:
    """Which measurement would separate two effects: a response only one of them changes, the
    condition whose power laws differ most (direction: where the effects grow), or a measurement
    that switches one of them off (its `switch_off` words)."""
    only_a = [r for r in a.responses if r not in b.responses and r not in measured_responses]
    only_b = [r for r in b.responses if r not in a.responses and r not in measured_responses]
    hints = []
    best_var, best_diff = None, 0.0
    for var in set(a.scaling) | set(b.scaling):
        if var in ("plate_kind",):
            continue
        pa, pb = a.scaling.get(var, 0.0), b.scaling.get(var, 0.0)
        if abs(pa - pb) > best_diff:
            best_var, best_diff = var, abs(pa - pb)
    if best_var is not None:
        pa, pb = a.scaling.get(best_var, 0.0), b.scaling.get(best_var, 0.0)
        grow = "lower" if min(pa, pb) < 0 and max(pa, pb) <= 0 else "higher" if min(pa, pb) >= 0 else "wider"
        if best_var in conditions.columns and conditions[best_var].notna().any():
            vals = pd.to_numeric(conditions[best_var], errors="coerce").dropna()
            where = (
                f"measured {vals.min():g} to {vals.max():g}"
                if len(vals) and vals.max() > vals.min()
                else f"measured only at {vals.iloc[0]:g}"
                if len(vals)
                else "not measured"
            )
        else:
            where = "not varied"
        hints.append(
            f"vary {best_var} ({where}; {grow} values): the relative effect of {a.name} scales as "
            f"{best_var}^{pa:g}, of {b.name} as {best_var}^{pb:g}"
        )
    if only_a:
        hints.append(f"measure {only_a[0]}: {a.name} changes it, {b.name} does not")
    elif only_b:
        hints.append(f"measure {only_b[0]}: {b.name} changes it, {a.name} does not")
    for one, other in ((a, b), (b, a)):  # a measurement that switches one of them off
        words = getattr(one, "switch_off", "")
        if words and words != getattr(other, "switch_off", ""):
            hints.append(f"{words}: it switches {one.name} off, not {other.name}")
    return "; ".join(hints) if hints else "no condition in the library's scaling laws separates them"
