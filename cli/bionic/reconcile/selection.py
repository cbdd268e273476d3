"""Forward selection of library effects and the final verdict (pure statistics, no engine).

`forward` is the one selection loop: it runs the decision of stats.decide on a *stage* (the model
with the effects adopted so far); when it names an effect, that effect is adopted (its parameter
fitted, all adopted parameters refitted jointly), the adopted set is re-simulated by a callback and
the remaining candidates are tried again on the new stage with the same criteria, up to
`max_effects`.  On the curve path (`CurveStage`, `select`) a candidate on top of adopted effects
is their product of relative signatures, m = m_0 prod_e (m_e(theta_e) / m_0); on the real-run path
(`RunStage`, workflow.py) each stage is the real re-simulation with the candidates simulated on top.
Scale parameters are refitted inside every model (Problem.calibrate).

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
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, Protocol

import numpy as np
from scipy import optimize
from scipy import stats as sps

from bionic.reconcile import stats, words
from bionic.reconcile.effects import Effect
from bionic.reconcile.problem import Criteria, Problem, Verdict
from bionic.reconcile.scales import Calibrated, scale_response, with_scale_response

#: theta -> raw predictions of every observation; {name: theta} -> the same with several effects
Model = Callable[[float], np.ndarray]
JointModel = Callable[[dict[str, float]], np.ndarray]


@dataclass
class CandidateModel:
    """An effect's predictions of every row as a function of its parameter (raw, before scales)."""

    effect: Effect
    model: Model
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
class ModelGap:
    """A model's predictions against the observations (scales fitted, dof n - k).  `summary`,
    `trends` and `significance` are the JSON records of reconcile.json (stats.py makes them)."""

    summary: dict[str, Any]
    trends: list[dict[str, Any]]
    significance: dict[str, Any]
    calibrated: Calibrated | None
    predictions: np.ndarray

    @property
    def significant(self) -> bool:
        return bool(self.significance["significant"])

    @property
    def u_total(self) -> np.ndarray | None:
        """Uncertainty of each residual with the scales' own uncertainty (None: no scale)."""
        return self.calibrated.u_total if self.calibrated is not None else None


@dataclass
class Step:
    """One round of the forward selection."""

    number: int
    model_chi2: float
    model_bic: float
    significant: dict[str, Any]
    fits: dict[str, stats.Fit]
    nested: dict[str, stats.NestedTest]
    signatures: dict[str, np.ndarray]
    decision: stats.Decision

    def as_dict(self) -> dict[str, Any]:
        return {
            "step": self.number,
            "model_chi2": self.model_chi2,
            "model_bic": self.model_bic,
            "significance": self.significant,
            "decision": self.decision.as_dict(),
            "candidates": {
                nm: {
                    "theta": f.theta,
                    "se": f.se,
                    "chi2": f.chi2,
                    "bic": f.bic,
                    "delta_bic": f.bic - self.model_bic,
                    "at_bound": f.at_bound,
                    "p_value": self.nested[nm]["p_value"],
                }
                for nm, f in self.fits.items()
            },
        }


@dataclass
class Selection:
    steps: list[Step]
    adopted: list[Adopted]
    predictions: np.ndarray  # the interpolated model with every adopted effect (scaled)
    raw: np.ndarray  # the final model's raw predictions (re-simulated on the real-run path)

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
    """Predictions with several effects: the product of their relative signatures (`product`)."""
    base = np.asarray(base_raw, float)
    return product([(models[name].model(theta), base) for name, theta in thetas.items()], base)


def product(ratios: Sequence[tuple[np.ndarray, np.ndarray]], start: np.ndarray) -> np.ndarray:
    """start x prod(a / b) over the (a, b) pairs.  A factor nonlinear in a scale (scales.ScaleDependent:
    the run-in's a) keeps its dependence: the product at scale factor f is its a at f times the other
    factors (whose ratios do not depend on f); `start` is then the base the ratio was taken on."""
    out = np.asarray(start, float).copy()
    nonlinear = []
    for a, b in ratios:
        out = out * (np.asarray(a, float) / np.asarray(b, float))
        at = scale_response(a)
        if at is not None and scale_response(b) is None:  # a ratio of two such factors: second order, kept
            nonlinear.append((at, np.asarray(a, float) / np.asarray(b, float)))
    if not nonlinear:
        return out
    if len(nonlinear) > 1:
        raise ValueError("two effects nonlinear in a scale cannot be combined")
    at, own = nonlinear[0]
    start_f = np.asarray(start, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        others = out / (start_f * own)  # the other factors' product

    def at_scale(name: str, factor: float) -> np.ndarray:
        return np.asarray(at(name, factor), float) * others

    return with_scale_response(out, at_scale)


def model_gap(problem: Problem, raw: np.ndarray, k_effects: int = 0, alpha: float = stats.ALPHA) -> ModelGap:
    """Gap summary, trend tests and significance of a model (scales fitted; dof n - k)."""
    y, s = problem.y, problem.s
    cal = problem.calibrated(raw)
    pred = cal.predictions if cal is not None else np.asarray(raw, float)
    k = k_effects + (cal.k if cal is not None else 0)
    gap = stats.gap_summary(y, pred, s, problem.responses, problem.sigma_known, k_params=k)
    if cal is not None and problem.sigma_known:
        dof = max(len(y) - k, 0)
        gap.update(
            chi2=cal.chi2,
            max_abs_z=float(np.max(np.abs(cal.z))) if len(y) else math.nan,
            chi2_per_dof=cal.chi2 / dof if dof else math.nan,
            p_value=float(sps.chi2.sf(cal.chi2, dof)) if dof else math.nan,
        )
    u_eff = cal.u_total if cal is not None else (s if problem.sigma_known else np.ones(len(y)))
    trends = stats.trend_tests(y - pred, u_eff, problem.conditions, problem.sigma_known)
    return ModelGap(gap, trends, stats.significance(gap, trends, alpha), cal, pred)


def model_criteria(problem: Problem, raw: np.ndarray, k: int = 0) -> dict[str, float]:
    """BIC, AICc and LOO error of a model whose fitted parameters are the scales and `k` adopted ones."""
    return stats.base_criteria(problem.y, problem.s, raw, problem.sigma_known, problem.calibrate, k=k)


def fit(problem: Problem, model: Model, candidate: CandidateModel, *, loo: bool, k_base: int) -> stats.Fit:
    """One parameter of `candidate` fitted with `model` (stats.fit_candidate, scales profiled out)."""
    return stats.fit_candidate(
        problem, model, candidate.bounds, log_scale=candidate.effect.log_scale, loo=loo, k_base=k_base
    )


# ------------------------------------------------------------------------------ stages
class Stage(Protocol):
    """The model with the effects adopted so far, and the candidates on top of it."""

    @property
    def raw(self) -> np.ndarray:
        """Its raw predictions of every observation (before the scales)."""
        ...

    def candidates(self, names: Sequence[str]) -> dict[str, CandidateModel]:
        """The models of the named candidates on this stage (simulated when needed)."""
        ...

    def on_top(self, name: str) -> Model:
        """theta -> predictions with candidate `name` added to this stage."""
        ...

    def joint(self, fitted_on: dict[str, CandidateModel], new: str) -> JointModel:
        """{name: theta} -> predictions with the adopted effects and `new`, all parameters free."""
        ...


@dataclass
class CurveStage:
    """Adopted effects as the product of their interpolated relative signatures on the base model
    (the real re-simulation checks the approximation)."""

    base_raw: np.ndarray
    models: dict[str, CandidateModel]
    thetas: dict[str, float] = field(default_factory=dict)

    @property
    def raw(self) -> np.ndarray:
        return combined(self.base_raw, self.models, self.thetas)

    def candidates(self, names: Sequence[str]) -> dict[str, CandidateModel]:
        return {nm: self.models[nm] for nm in names}

    def on_top(self, name: str) -> Model:
        current = dict(self.thetas)

        def model(theta: float) -> np.ndarray:
            return combined(self.base_raw, self.models, {**current, name: theta})

        return model

    def joint(self, fitted_on: dict[str, CandidateModel], new: str) -> JointModel:
        def model(thetas: dict[str, float]) -> np.ndarray:
            return combined(self.base_raw, self.models, thetas)

        return model

    def next(self, adopted: Sequence[Adopted], thetas: dict[str, float]) -> CurveStage:
        """The re-simulation of the curve path: the same curves at the adopted parameters."""
        return CurveStage(self.base_raw, self.models, dict(thetas))


@dataclass
class RunStage:
    """The real runs of the reconciled model (`raw`) with the candidates simulated on top of them;
    `hats`: the parameters those runs sit at (the earlier effects enter a joint fit as their
    relative change around them)."""

    raw: np.ndarray
    hats: dict[str, float]
    simulate: Callable[[Sequence[str]], dict[str, CandidateModel]]
    _models: dict[str, CandidateModel] = field(default_factory=dict)

    def candidates(self, names: Sequence[str]) -> dict[str, CandidateModel]:
        missing = [nm for nm in names if nm not in self._models]
        if missing:
            self._models.update(self.simulate(missing))
        return {nm: self._models[nm] for nm in names if nm in self._models}

    def on_top(self, name: str) -> Model:
        return CurveStage(self.raw, self._models).on_top(name)

    def joint(self, fitted_on: dict[str, CandidateModel], new: str) -> JointModel:
        hats, earlier = dict(self.hats), [nm for nm in fitted_on if nm != new]

        def model(th: dict[str, float]) -> np.ndarray:
            lead = fitted_on[new].model(th[new])
            ratios = [(fitted_on[nm].model(th[nm]), fitted_on[nm].model(hats[nm])) for nm in earlier]
            return product([(lead, np.ones(len(lead))), *ratios], np.ones(len(lead)))

        return model


#: the adopted effects (conditional fits) and their joint parameters -> the next stage
Resimulate = Callable[[Sequence[Adopted], dict[str, float]], Stage]


@dataclass(frozen=True)
class Plan:
    """How the forward selection proceeds (`forward`); `curve` and `real_runs` are the two uses."""

    max_effects: int = 2
    loo_first: bool = True  # leave-one-out errors of the first step's candidates
    loo_later: bool = True  # ... and of later steps'
    stop_when_closed: bool = False  # before a later step: stop when the current model's gap is closed
    stop_when_exhausted: bool = False  # stop when no candidate is left (no empty step)
    from_refits: bool = False  # later steps start from the adopted effects' conditional refits

    @classmethod
    def curve(cls, max_effects: int = 2, loo: bool = True) -> Plan:
        """Every step on the interpolated curves (the confusion matrix, --no-recheck)."""
        return cls(max_effects=max_effects, loo_first=loo, loo_later=loo)

    @classmethod
    def real_runs(cls, max_effects: int = 2) -> Plan:
        """Every later step on the real runs of the reconciled model (each costs runs: stop early)."""
        return cls(
            max_effects=max_effects,
            loo_first=True,
            loo_later=False,
            stop_when_closed=True,
            stop_when_exhausted=True,
            from_refits=True,
        )


def _step(problem: Problem, criteria: Criteria, stage: Stage, names: list[str], *, free: int, loo: bool) -> Step:
    """Fit every named candidate on top of `stage` and decide (stats.decide)."""
    crit = model_criteria(problem, stage.raw, k=free)
    now = model_gap(problem, stage.raw, free, criteria.alpha)
    fits, nested, signatures = {}, {}, {}
    for name, cm in stage.candidates(names).items():
        f = fit(problem, stage.on_top(name), cm, loo=loo, k_base=free)
        fits[name] = f
        nested[name] = stats.nested_test(
            crit["chi2"], f.chi2, problem.n, problem.sigma_known, k_base=free + problem.k_scales
        )
        signatures[name] = (f.predictions - now.predictions) / problem.s_eff
    decision = stats.decide(
        now.significant,
        crit,
        {nm: {"bic": f.bic, "p_value": nested[nm]["p_value"]} for nm, f in fits.items()},
        signatures,
        criteria,
    )
    return Step(0, crit["chi2"], crit["bic"], now.significance, fits, nested, signatures, decision)


def forward(problem: Problem, criteria: Criteria, start: CurveStage, resimulate: Resimulate, plan: Plan) -> Selection:
    """Forward selection (module docstring): decide on the current stage; adopt the named effect
    (on the first step an ambiguous best too, never later), refit the adopted parameters jointly,
    re-simulate the adopted set (`resimulate`: the curves again, or real runs) and go on with the
    remaining candidates, up to plan.max_effects."""
    effects = {nm: cm.effect for nm, cm in start.models.items()}
    steps: list[Step] = []
    adopted: list[Adopted] = []
    thetas: dict[str, float] = {}
    fitted_on: dict[str, CandidateModel] = {}  # the model each adopted parameter was fitted on
    free = 0  # adopted parameters not stopped at a bound (dof they use)
    stage: Stage = start
    interpolated = start.raw
    for number in range(1, max(plan.max_effects, 1) + 1):
        remaining = [
            nm for nm in effects if nm not in thetas and not any(conflict(effects[nm], effects[a]) for a in thetas)
        ]
        if any(effects[a].scale_nonlinear for a in thetas):
            # an effect nonlinear in a scale is adopted alone: a candidate on top of it would need every
            # row of its model at any scale factor, which an interpolated engine curve does not give
            remaining = []
        if number > 1 and plan.stop_when_exhausted and not remaining:
            break
        if number > 1 and plan.stop_when_closed and not model_gap(problem, stage.raw, free, criteria.alpha).significant:
            break
        step = replace(
            _step(
                problem, criteria, stage, remaining, free=free, loo=plan.loo_first if number == 1 else plan.loo_later
            ),
            number=number,
        )
        steps.append(step)
        decision = step.decision
        if decision.best is None or (decision.verdict == Verdict.AMBIGUOUS and number > 1):
            break
        best, best_fit = decision.best, step.fits[decision.best]
        fitted_on[best] = stage.candidates([best])[best]
        start_thetas = {a.name: a.theta for a in adopted} if plan.from_refits else dict(thetas)
        thetas = {**start_thetas, best: best_fit.theta}
        free += 0 if best_fit.at_bound else 1
        joint = stage.joint(fitted_on, best)
        if len(thetas) > 1:
            thetas = joint_fit(problem, fitted_on, joint, thetas)
        adopted = conditional_fits(problem, fitted_on, joint, thetas)
        interpolated = joint(thetas)
        if plan.from_refits:
            free = free_parameters(adopted)
        stage = resimulate(adopted, thetas)
        if decision.verdict == Verdict.AMBIGUOUS:
            break
    return Selection(steps, adopted, problem.scaled(interpolated), stage.raw)  # a ScaleDependent stays one


def select(
    problem: Problem,
    criteria: Criteria,
    base_raw: np.ndarray,
    models: dict[str, CandidateModel],
    *,
    max_effects: int = 2,
    loo: bool = True,
) -> Selection:
    """Forward selection on the interpolated curves only (`forward` with Plan.curve)."""
    start = CurveStage(np.asarray(base_raw, float), models)
    return forward(problem, criteria, start, start.next, Plan.curve(max_effects, loo))


def joint_fit(
    problem: Problem, models: dict[str, CandidateModel], model_of: JointModel, start: dict[str, float]
) -> dict[str, float]:
    """Parameters {name: theta} minimising the chi^2 of model_of(thetas) (scales profiled out):
    bounded quasi-Newton and Powell in the unit box of each parameter's fit coordinate, from
    `start` and from the box centre; the best of them (never worse than `start`)."""
    names = list(start)
    s_eff = problem.s_eff
    y = problem.y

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
        cal = problem.calibrated(raw)
        if cal is not None:
            return float(cal.chi2)
        return float(np.sum(((y - raw) / s_eff) ** 2))

    x0 = np.array([to_unit(nm, start[nm]) for nm in names])
    best = min(
        (
            optimize.minimize(cost, x, method=method, bounds=[(0.0, 1.0)] * len(names), options={"maxiter": 400})
            for x in (x0, np.full(len(names), 0.5))
            for method in ("L-BFGS-B", "Powell")
        ),
        key=lambda r: r.fun,
    )
    us = best.x if best.fun <= cost(x0) else x0
    return {nm: from_unit(nm, float(u)) for nm, u in zip(names, us)}


def conditional_fits(
    problem: Problem, models: dict[str, CandidateModel], model_of: JointModel, thetas: dict[str, float]
) -> list[Adopted]:
    """Each parameter with its standard error given the others (conditional) and its bound flag."""
    out = []
    for name in thetas:
        others = {k: v for k, v in thetas.items() if k != name}

        def model(t: float, name: str = name, others: dict[str, float] = others) -> np.ndarray:
            return model_of({**others, name: t})

        f = fit(problem, model, models[name], loo=False, k_base=len(thetas) - 1)
        out.append(Adopted(name, models[name].effect, f.theta, f.se, f.at_bound, models[name].bounds))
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
        return (
            f"{e.name}: {e.symbol} sits at {value}, the end where the effect vanishes: the data want less "
            f"of it than the library can express (the opposite sign)"
        )
    beyond = "below" if at_low else "above"
    return (
        f"{e.name}: {e.symbol} sits at the {'lower' if at_low else 'upper'} edge of its range ({value}): the "
        f"truth lies {beyond} it (a stronger effect than the prior allows); extending the range means one more "
        f"simulated {e.symbol} {beyond} {value} at every condition (one run per condition) and checking that "
        f"such a value is physical"
    )


@dataclass
class BaseModel:
    """The base model against the observations: its gap and its information criteria (the
    reconcile.json record `base_model`, stats.base_criteria)."""

    gap: ModelGap
    criteria: dict[str, float]

    @property
    def significant(self) -> bool:
        return self.gap.significant


def base_model(problem: Problem, raw: np.ndarray, alpha: float = stats.ALPHA) -> BaseModel:
    """Gap and criteria of the base model (only the scales fitted)."""
    return BaseModel(model_gap(problem, raw, 0, alpha), model_criteria(problem, raw))


@dataclass
class After:
    """The model with the adopted effects (re-simulated or interpolated) against the observations."""

    gap: ModelGap
    bic: float
    rows: list[str]  # the worst rows in words (|z| > 2)

    @property
    def significant(self) -> bool:
        return self.gap.significant


def after_model(problem: Problem, sel: Selection, raw: np.ndarray, alpha: float) -> After:
    """Gap, BIC and worst rows of the model with the adopted effects at its predictions `raw`."""
    y, s_eff = problem.y, problem.s_eff
    free = free_parameters(sel.adopted)
    gap = model_gap(problem, raw, free, alpha)
    pred, cal = gap.predictions, gap.calibrated
    k = free + (cal.k if cal is not None else 0)
    n2ll = gap.summary["chi2"] if problem.sigma_known else stats.neg2loglik(y - pred, s_eff, False)
    bic = stats.criteria(n2ll, len(y), k)[0]
    z = (y - pred) / (cal.u_total if cal is not None else s_eff)
    labels = problem.labels
    rows = [
        f"{labels[i]}: predicted {pred[i]:.4g} vs measured {y[i]:.4g} ({100 * (pred[i] - y[i]) / y[i]:+.3g} %, "
        f"z {z[i]:+.2g})"
        for i in np.argsort(-np.abs(z))
        if abs(z[i]) > 2
    ][:5]
    return After(gap, bic, rows)


def final_verdict(
    base: BaseModel, sel: Selection, after: After | None, criteria: Criteria
) -> tuple[Verdict, list[str]]:
    """The verdict on the re-simulated (or interpolated) model, with the reasons (module docstring)."""
    reasons: list[str] = []
    if not base.significant:
        return Verdict.NO_MISSING_EFFECT, reasons
    if not sel.adopted:
        return Verdict.UNEXPLAINED, reasons
    first = sel.first
    tie = first.decision.verdict == Verdict.AMBIGUOUS
    if tie and not (after is not None and after.significant):
        return Verdict.AMBIGUOUS, reasons
    if after is None:
        return first.decision.verdict, reasons
    gap = after.gap.summary
    if tie:  # a tie that does not close the gap: judged as the best tied candidate (below), tie said
        reasons.append(
            f"{first.decision.best} tied with {', '.join(first.decision.tied)}; even the best tied "
            f"candidate leaves a significant gap (p = {words.number(gap['p_value'])})"
        )
    base_chi2, base_bic = base.criteria["chi2"], base.criteria["bic"]
    drop = max(base_chi2 - gap["chi2"], 0.0) if math.isfinite(gap.get("chi2", math.nan)) else math.nan
    p_help = float(sps.chi2.sf(drop, max(free_parameters(sel.adopted), 1))) if math.isfinite(drop) else math.nan
    helps = math.isfinite(p_help) and p_help < criteria.alpha and base_bic - after.bic > criteria.bic_margin
    if not math.isfinite(drop):  # sigma unknown: compare BIC only
        helps = base_bic - after.bic > criteria.bic_margin
    names = ", ".join(a.name for a in sel.adopted)
    if after.significant:
        where = []
        if after.rows:
            where.append(f"rows {', '.join(after.rows)}")
        if after.gap.significance.get("trending_with"):
            where.append(f"trending with {', '.join(after.gap.significance['trending_with'])}")
        tail = f" ({'; '.join(where)})" if where else ""
        if helps:
            reasons.append(
                f"{names} helps (re-simulated chi^2 {words.number(base_chi2)} -> {words.number(gap['chi2'])}, LR p = "
                f"{words.number(p_help)}) but a significant gap remains: p = {words.number(gap['p_value'])}{tail}"
            )
            return Verdict.PARTLY_EXPLAINED, reasons
        reasons.append(
            f"re-simulated with {names}, the model does not fit significantly better "
            f"(chi^2 {words.number(base_chi2)} -> {words.number(gap['chi2'])}) and the gap remains "
            f"(p = {words.number(gap['p_value'])}){tail}"
        )
        return Verdict.UNEXPLAINED, reasons
    edges = [a for a in sel.adopted if a.at_bound]
    if edges:
        reasons += [edge_words(a) for a in edges]
        return Verdict.PRIOR_EDGE, reasons
    reasons.append(f"re-simulated with {names}, the gap is no longer significant (p = {words.number(gap['p_value'])})")
    return Verdict.EFFECT, reasons


@dataclass
class Judged:
    """The verdict on a model with the adopted effects (re-simulated or interpolated)."""

    verdict: Verdict
    reasons: list[str]
    after: After | None

    @property
    def gap(self) -> ModelGap | None:
        return self.after.gap if self.after is not None else None

    @property
    def predictions(self) -> np.ndarray | None:
        return self.after.gap.predictions if self.after is not None else None


def judge(
    problem: Problem, criteria: Criteria, sel: Selection, base: BaseModel, after_raw: np.ndarray | None
) -> Judged:
    """Gap of the model with the adopted effects (`after_raw`: its real re-simulation, or the
    interpolated fit; None: nothing to judge) and the verdict (final_verdict)."""
    after = after_model(problem, sel, after_raw, criteria.alpha) if sel.adopted and after_raw is not None else None
    verdict, reasons = final_verdict(base, sel, after, criteria)
    if verdict == Verdict.PARTLY_EXPLAINED:
        reasons += [edge_words(a) for a in sel.adopted if a.at_bound]
    return Judged(verdict, reasons, after)
