"""Forward selection of library effects and the final verdict (pure statistics, no engine).

`select` runs the decision of stats.decide on the base model; when it names an effect, that effect
is adopted (its parameter fitted) and the remaining candidates are tried again on the reconciled
model with the same criteria, up to `max_effects`.  A candidate on top of adopted effects is
their product of relative signatures, m = m_0 prod_e (m_e(theta_e) / m_0) (the real re-simulation
checks the approximation).  Scale parameters are refitted inside every model (`calibrate`).

`final_verdict` judges the re-simulated model (or, without one, the interpolated fit):

* **no missing effect**: the base gap is not significant;
* **unexplained**: significant, no candidate helps (or the re-simulated model does not help);
* **ambiguous**: tied candidates (with the measurement that separates them);
* **effect**: the re-simulated gap is no longer significant and no fitted parameter sits at the
  edge of its range;
* **prior edge**: the gap is closed only with a parameter at the edge of its range (the words say
  which way the truth lies and what extending the range would take);
* **partly explained**: the adopted effects help significantly (LR test and BIC) but a significant
  gap remains (the words say which rows and which condition it trends with).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np
import pandas as pd
from scipy import optimize
from scipy import stats as sps

from bionic.reconcile import stats
from bionic.reconcile.effects import Effect


@dataclass
class CandidateModel:
    """An effect's predictions of every row as a function of its parameter (raw, before scales)."""

    effect: Effect
    model: Callable[[float], np.ndarray]
    bounds: tuple[float, float]
    runs: int = 0
    grid: list[float] = field(default_factory=list)


@dataclass
class Adopted:
    name: str
    effect: Effect
    theta: float
    se: float
    at_bound: bool
    bounds: tuple[float, float]


@dataclass
class Step:
    """One round of the forward selection."""

    number: int
    model_chi2: float
    model_bic: float
    significant: dict[str, Any]
    fits: dict[str, stats.Fit]
    nested: dict[str, dict[str, float]]
    signatures: dict[str, np.ndarray]
    decision: stats.Decision

    def as_dict(self) -> dict[str, Any]:
        return {"step": self.number, "model_chi2": self.model_chi2, "model_bic": self.model_bic,
                "significance": self.significant, "decision": self.decision.as_dict(),
                "candidates": {nm: {"theta": f.theta, "se": f.se, "chi2": f.chi2, "bic": f.bic,
                                    "delta_bic": f.bic - self.model_bic, "at_bound": f.at_bound,
                                    "p_value": self.nested[nm]["p_value"]} for nm, f in self.fits.items()}}


@dataclass
class Selection:
    steps: list[Step]
    adopted: list[Adopted]
    predictions: np.ndarray            # the interpolated model with every adopted effect (scaled)
    raw: np.ndarray                    # the same before the scales

    @property
    def first(self) -> Step:
        return self.steps[0]


_FIELDS: dict[str, frozenset[str]] = {}


def _fields(effect: Effect) -> frozenset[str]:
    """The study values an effect sets (cached per name)."""
    if effect.name not in _FIELDS:
        from bionic.study import Study

        probe = Study()
        _FIELDS[effect.name] = frozenset(effect.engine(1.0, probe)) | frozenset(effect.post(1.0, probe))
    return _FIELDS[effect.name]


def conflict(a: Effect, b: Effect) -> bool:
    """Two effects that set the same study value cannot both be adopted (e.g. two wall thicknesses)."""
    return a.name != b.name and bool(_fields(a) & _fields(b))


def free_parameters(adopted: Sequence[Adopted]) -> int:
    """Degrees of freedom the adopted effects use: a parameter stopped at the edge of its range is
    not free (the fit sits on the constraint), so it does not use one."""
    return sum(1 for a in adopted if not a.at_bound)


def combined(base_raw: np.ndarray, models: dict[str, CandidateModel], thetas: dict[str, float]) -> np.ndarray:
    """Predictions with several effects: the product of their relative signatures."""
    out = np.asarray(base_raw, float).copy()
    for name, theta in thetas.items():
        out = out * (models[name].model(theta) / base_raw)
    return out


def model_gap(y: np.ndarray, s: np.ndarray, raw: np.ndarray, responses: Sequence[str], conditions: pd.DataFrame,
              sigma_known: bool, calibrate: Any, k_effects: int, alpha: float) -> tuple[dict, list, dict, Any]:
    """Gap summary, trend tests and significance of a model (scales fitted; dof n - k)."""
    cal = calibrate(raw) if calibrate is not None else None
    pred = cal.predictions if cal is not None else raw
    k = k_effects + (cal.k if cal is not None else 0)
    gap = stats.gap_summary(y, pred, s, responses, sigma_known, k_params=k)
    if cal is not None and sigma_known:
        dof = max(len(y) - k, 0)
        gap.update(chi2=cal.chi2, max_abs_z=float(np.max(np.abs(cal.z))) if len(y) else math.nan,
                   chi2_per_dof=cal.chi2 / dof if dof else math.nan,
                   p_value=float(sps.chi2.sf(cal.chi2, dof)) if dof else math.nan)
    u_eff = cal.u_total if cal is not None else (s if sigma_known else np.ones(len(y)))
    trends = stats.trend_tests(y - pred, u_eff, conditions, sigma_known)
    signif = stats.significance(gap, trends, alpha)
    return gap, trends, signif, cal


def select(y: np.ndarray, s: np.ndarray, sigma_known: bool, responses: Sequence[str], conditions: pd.DataFrame,
           base_raw: np.ndarray, models: dict[str, CandidateModel], calibrate: Any = None,
           alpha: float = stats.ALPHA, bic_margin: float = stats.BIC_MARGIN, collinear: float = stats.COLLINEAR,
           max_effects: int = 2, loo: bool = True, k_offset: int = 0,
           exclude: Sequence[str] = ()) -> Selection:
    """Forward selection (module docstring).  `k_offset`: free parameters the base model already
    has (effects adopted before, on real runs); `exclude`: effects that may not be added (they
    change the same study values as an adopted one)."""
    y = np.asarray(y, float)
    s_eff = np.asarray(s, float) if sigma_known else np.ones(len(y))
    n = len(y)
    base_raw = np.asarray(base_raw, float)
    thetas: dict[str, float] = {}
    free = k_offset                    # adopted parameters not stopped at a bound (dof they use)
    steps: list[Step] = []
    raw = base_raw
    for number in range(1, max(max_effects, 1) + 1):
        crit = stats.base_criteria(y, s, raw, sigma_known, calibrate, k=free)
        _, _, signif, cal = model_gap(y, s, raw, responses, conditions, sigma_known, calibrate, free, alpha)
        pred_now = cal.predictions if cal is not None else raw
        fits, nested, signatures = {}, {}, {}
        for name, cm in models.items():
            if name in thetas or name in exclude or any(conflict(cm.effect, models[a].effect) for a in thetas):
                continue
            current = dict(thetas)

            def model(theta: float, name: str = name, current: dict = current) -> np.ndarray:
                return combined(base_raw, models, {**current, name: theta})
            fit = stats.fit_candidate(y, s, model, cm.bounds, sigma_known, cm.effect.log_scale, loo=loo,
                                      calibrate=calibrate, k_base=free)
            fits[name] = fit
            nested[name] = stats.nested_test(crit["chi2"], fit.chi2, n, sigma_known,
                                             k_base=free + (calibrate.k if calibrate is not None else 0))
            signatures[name] = (fit.predictions - pred_now) / s_eff
        decision = stats.decide(signif["significant"], crit,
                                {nm: {"bic": f.bic, "p_value": nested[nm]["p_value"]} for nm, f in fits.items()},
                                signatures, alpha, bic_margin, collinear)
        steps.append(Step(number, crit["chi2"], crit["bic"], signif, fits, nested, signatures, decision))
        # adopt the named effect; on the first step an ambiguous best is adopted too (it is
        # re-simulated and reported as such), never later
        if decision.best is None or (decision.verdict == "ambiguous" and number > 1):
            break
        best = decision.best
        thetas[best] = fits[best].theta
        free += 0 if fits[best].at_bound else 1
        if len(thetas) > 1:
            thetas = _joint_refit(y, s, sigma_known, base_raw, models, thetas, calibrate)
        raw = combined(base_raw, models, thetas)
        if decision.verdict == "ambiguous":
            break
    adopted = _adopted(y, s, sigma_known, base_raw, models, thetas, calibrate)
    cal = calibrate(raw) if calibrate is not None else None
    return Selection(steps, adopted, cal.predictions if cal is not None else raw, raw)


def _joint_refit(y, s, sigma_known, base_raw, models, thetas, calibrate) -> dict[str, float]:
    """All adopted parameters refitted together on the product of interpolated signatures."""
    return joint_fit(y, s, sigma_known, {nm: models[nm] for nm in thetas},
                     lambda th: combined(base_raw, models, th), thetas, calibrate)


def joint_fit(y: np.ndarray, s: np.ndarray, sigma_known: bool, models: dict[str, CandidateModel],
              model_of: Callable[[dict[str, float]], np.ndarray], start: dict[str, float],
              calibrate: Any = None) -> dict[str, float]:
    """Parameters {name: theta} minimising the chi^2 of model_of(thetas) (scales profiled out):
    bounded quasi-Newton and Powell in the unit box of each parameter's fit coordinate, from
    `start` and from the box centre; the best of them (never worse than `start`)."""
    names = list(start)
    s_eff = np.asarray(s, float) if sigma_known else np.ones(len(y))
    y = np.asarray(y, float)

    def to_unit(name: str, theta: float) -> float:
        lo, hi = models[name].bounds
        if models[name].effect.log_scale:
            return (math.log(theta) - math.log(lo)) / (math.log(hi) - math.log(lo))
        return (theta - lo) / (hi - lo)

    def from_unit(name: str, u: float) -> float:
        lo, hi = models[name].bounds
        u = min(max(u, 0.0), 1.0)
        if models[name].effect.log_scale:
            return math.exp(math.log(lo) + u * (math.log(hi) - math.log(lo)))
        return lo + u * (hi - lo)

    def cost(us: np.ndarray) -> float:
        raw = model_of({nm: from_unit(nm, u) for nm, u in zip(names, us)})
        if calibrate is not None:
            return float(calibrate(raw).chi2)
        return float(np.sum(((y - raw) / s_eff) ** 2))

    x0 = np.array([to_unit(nm, start[nm]) for nm in names])
    best = min((optimize.minimize(cost, x, method=method, bounds=[(0.0, 1.0)] * len(names),
                                  options={"maxiter": 400}) for x in (x0, np.full(len(names), 0.5))
                for method in ("L-BFGS-B", "Powell")), key=lambda r: r.fun)
    us = best.x if best.fun <= cost(x0) else x0
    return {nm: from_unit(nm, float(u)) for nm, u in zip(names, us)}


def _adopted(y, s, sigma_known, base_raw, models, thetas, calibrate) -> list[Adopted]:
    return conditional_fits(y, s, sigma_known, {nm: models[nm] for nm in thetas},
                            lambda th: combined(base_raw, models, th), thetas, calibrate)


def conditional_fits(y: np.ndarray, s: np.ndarray, sigma_known: bool, models: dict[str, CandidateModel],
                     model_of: Callable[[dict[str, float]], np.ndarray], thetas: dict[str, float],
                     calibrate: Any = None) -> list[Adopted]:
    """Each parameter with its standard error given the others (conditional) and its bound flag."""
    out = []
    for name, theta in thetas.items():
        others = {k: v for k, v in thetas.items() if k != name}

        def model(t: float, name: str = name, others: dict = others) -> np.ndarray:
            return model_of({**others, name: t})
        fit = stats.fit_candidate(y, s, model, models[name].bounds, sigma_known, models[name].effect.log_scale,
                                  loo=False, calibrate=calibrate, k_base=len(thetas) - 1)
        out.append(Adopted(name, models[name].effect, fit.theta, fit.se, fit.at_bound, models[name].bounds))
    return out


# ------------------------------------------------------------------------------ the verdict
def edge_words(a: Adopted) -> str:
    """Which way the truth lies when a parameter sits at the edge of its range, and what to do."""
    e = a.effect
    lo, hi = a.bounds
    at_low = abs(a.theta - lo) <= abs(hi - a.theta)
    edge = lo if at_low else hi
    neutral_end = (e.neutral_side == "low") == at_low
    value = f"{edge * e.scale:.4g} {e.display_unit}".rstrip()
    if neutral_end:
        return (f"{e.name}: {e.symbol} sits at {value}, the end where the effect vanishes: the data want less "
                f"of it than the library can express (the opposite sign)")
    beyond = "below" if at_low else "above"
    return (f"{e.name}: {e.symbol} sits at the {'lower' if at_low else 'upper'} edge of its range ({value}): the "
            f"truth lies {beyond} it (a stronger effect than the prior allows); extending the range means one more "
            f"simulated {e.symbol} {beyond} {value} at every condition (one run per condition) and checking that "
            f"such a value is physical")


def final_verdict(significant_before: bool, first: Step, adopted: Sequence[Adopted], base_chi2: float,
                  base_bic: float, after: dict[str, Any] | None, after_signif: dict[str, Any] | None,
                  after_bic: float | None, after_rows: list[str], alpha: float = stats.ALPHA,
                  bic_margin: float = stats.BIC_MARGIN) -> tuple[str, list[str]]:
    """The verdict on the re-simulated (or interpolated) model, with the reasons (module docstring)."""
    reasons: list[str] = []
    if not significant_before:
        return "no missing effect", reasons
    if not adopted:
        return "unexplained", reasons
    tie = first.decision.verdict == "ambiguous"
    if tie and not (after_signif is not None and after_signif["significant"]):
        return "ambiguous", reasons
    if tie:  # a tie that does not close the gap: judged as the best tied candidate (below), tie said
        reasons.append(f"{first.decision.best} tied with {', '.join(first.decision.tied)}; even the best tied "
                       f"candidate leaves a significant gap (p = {after['p_value']:.3g})")
    if after is None or after_signif is None:
        return first.decision.verdict, reasons
    drop = max(base_chi2 - after["chi2"], 0.0) if math.isfinite(after.get("chi2", math.nan)) else math.nan
    p_help = float(sps.chi2.sf(drop, max(free_parameters(adopted), 1))) if math.isfinite(drop) else math.nan
    helps = (math.isfinite(p_help) and p_help < alpha and after_bic is not None and base_bic - after_bic > bic_margin)
    if not math.isfinite(drop):  # sigma unknown: compare BIC only
        helps = after_bic is not None and base_bic - after_bic > bic_margin
    names = ", ".join(a.name for a in adopted)
    if after_signif["significant"]:
        where = []
        if after_rows:
            where.append(f"rows {', '.join(after_rows)}")
        if after_signif.get("trending_with"):
            where.append(f"trending with {', '.join(after_signif['trending_with'])}")
        tail = f" ({'; '.join(where)})" if where else ""
        if helps:
            reasons.append(f"{names} helps (re-simulated chi^2 {base_chi2:.3g} -> {after['chi2']:.3g}, LR p = "
                           f"{p_help:.3g}) but a significant gap remains: p = {after['p_value']:.3g}{tail}")
            return "partly explained", reasons
        reasons.append(f"re-simulated with {names}, the model does not fit significantly better "
                       f"(chi^2 {base_chi2:.3g} -> {after['chi2']:.3g}) and the gap remains (p = {after['p_value']:.3g}){tail}")
        return "unexplained", reasons
    edges = [a for a in adopted if a.at_bound]
    if edges:
        reasons += [edge_words(a) for a in edges]
        return "prior edge", reasons
    reasons.append(f"re-simulated with {names}, the gap is no longer significant (p = {after['p_value']:.3g})")
    return "effect", reasons


@dataclass
class Judged:
    """The verdict on a model with the adopted effects (re-simulated or interpolated)."""

    verdict: str
    reasons: list[str]
    gap: dict[str, Any] | None
    trends: list[dict[str, Any]] | None
    significance: dict[str, Any] | None
    calibrated: Any
    predictions: np.ndarray | None
    bic: float | None
    rows: list[str]


def judge(y: np.ndarray, s: np.ndarray, sigma_known: bool, responses: Sequence[str], conditions: pd.DataFrame,
          labels: Sequence[str], sel: Selection, significant_before: bool, base_crit: dict[str, float],
          after_raw: np.ndarray | None, calibrate: Any = None, alpha: float = stats.ALPHA,
          bic_margin: float = stats.BIC_MARGIN) -> Judged:
    """Gap of the model with the adopted effects (`after_raw`: its real re-simulation; None: no
    adopted effect) and the verdict (final_verdict)."""
    gap = trends = signif = cal = pred = bic = None
    rows: list[str] = []
    if sel.adopted and after_raw is not None:
        y = np.asarray(y, float)
        s_eff = np.asarray(s, float) if sigma_known else np.ones(len(y))
        free = free_parameters(sel.adopted)
        gap, trends, signif, cal = model_gap(y, s, after_raw, responses, conditions, sigma_known, calibrate,
                                             free, alpha)
        pred = cal.predictions if cal is not None else np.asarray(after_raw, float)
        k = free + (cal.k if cal is not None else 0)
        n2ll = gap["chi2"] if sigma_known else stats.neg2loglik(y - pred, s_eff, False)
        bic = stats.criteria(n2ll, len(y), k)[0]
        z = (y - pred) / (cal.u_total if cal is not None else s_eff)
        rows = [f"{labels[i]}: predicted {pred[i]:.4g} vs measured {y[i]:.4g} ({100 * (pred[i] - y[i]) / y[i]:+.3g} %, "
                f"z {z[i]:+.2g})" for i in np.argsort(-np.abs(z)) if abs(z[i]) > 2][:5]
    verdict, reasons = final_verdict(significant_before, sel.first, sel.adopted, base_crit["chi2"], base_crit["bic"],
                                     gap, signif, bic, rows, alpha, bic_margin)
    if verdict == "partly explained":
        reasons += [edge_words(a) for a in sel.adopted if a.at_bound]
    return Judged(verdict, reasons, gap, trends, signif, cal, pred, bic, rows)
