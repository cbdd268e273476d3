"""`bionic reconcile STUDY --measured FILE`: find the gap, name the missing effect, add it, show
the gap shrink.

1. base predictions of every measured row (real runs); scale parameters (scales.py) fitted;
   residuals, z, chi^2 and trend tests;
2. per applicable effect of the library: simulate its grid at the same conditions (the base run
   is the effect's neutral point; post-processing effects cost no runs), interpolate per row,
   fit the parameter (weighted least squares, scales profiled out, standard error, LOO), nested
   test and BIC/AICc;
3. decide (stats.decide); adopt the named effect, re-simulate it and look again on the real runs
   of the reconciled model (forward selection, capped: selection.forward with `RealRuns` as its
   re-simulation), refitting all adopted parameters jointly;
4. write the study with the adopted effects and calibrated scales, re-simulate it at every
   measured condition (real runs, not the interpolation) and judge the verdict on those numbers
   (effect / partly explained / prior edge / ambiguous / unexplained / no missing effect);
5. when a significant gap remains: discrepancy laws per condition (discrepancy.py).
Everything goes to reconcile.json, reconcile.md, rows.csv, candidates.csv in the output folder,
one per measured file: `<study>/reconcile/<file stem>/` (`output_folder`: a safe identifier; a
second file with the same stem gets the stem and a hash of its path, so two files never overwrite
each other; `--out` chooses another folder).
"""

from __future__ import annotations

import hashlib
import json
import math
import re
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from bionic import study_files as sf
from bionic.files import atomic_write_text, write_csv, write_json
from bionic.reconcile import selection, stats
from bionic.reconcile.candidates import Candidates, applicable, simulate_candidates
from bionic.reconcile.discrepancy import characterise
from bionic.reconcile.effects import Effect
from bionic.reconcile.measured import MeasuredData, read_measured
from bionic.reconcile.problem import Criteria, Problem, Verdict
from bionic.reconcile.setup import Setup, set_up
from bionic.reconcile.uncertainty import find_sensitivity
from bionic.reconcile.words import EXACTLY_DETERMINED, verdict_line
from bionic.study import Study, study_to_yaml

if TYPE_CHECKING:  # pragma: no cover
    from bionic.reconcile.uncertainty import SensitivityResult
    from bionic.session import Session

__all__ = ["ReconcileOptions", "ReconcileResult", "applicable", "reconcile", "simulate_candidates"]

RECONCILE_JSON = sf.RECONCILE_JSON
REPORT_MD = sf.RECONCILE_MD
ROWS_CSV = sf.RECONCILE_ROWS_CSV
CANDIDATES_CSV = sf.RECONCILE_CANDIDATES_CSV
PLOT_PNG = sf.RECONCILE_PLOT_PNG
STUDY_YAML = "reconciled_study.yaml"
RESIMULATION = "reconcile: re-simulation with the effect"


@dataclass
class ReconcileOptions:
    """Settings of one reconcile (the decision thresholds are documented in docs/reconcile.md)."""

    alpha: float = stats.ALPHA
    bic_margin: float = stats.BIC_MARGIN
    collinear: float = stats.COLLINEAR
    seed: int = 0
    effects: list[str] | None = None
    u_rel: float | None = None
    out_dir: Path | None = None
    recheck: bool = True
    max_effects: int = 2  # forward selection cap
    scales: list[str] | None = None  # scale parameters to calibrate (default: all of SCALES)
    #: `bionic sensitivity`'s sensitivity.json (default: the study folder's, if there is one)
    input_uncertainty: Path | None = None

    @property
    def criteria(self) -> Criteria:
        return Criteria(self.alpha, self.bic_margin, self.collinear)


@dataclass
class Candidate:
    """One fitted effect."""

    effect: Effect
    fit: stats.Fit
    nested: stats.NestedTest
    bounds: tuple[float, float]
    runs: int
    signature: np.ndarray
    grid: list[float]

    def summary(self, base_bic: float) -> dict[str, Any]:
        e, f = self.effect, self.fit
        return {
            "effect": e.name,
            "title": e.title,
            "parameter": e.parameter,
            "unit": e.unit,
            "theta": f.theta,
            "theta_se": f.se,
            "theta_display": f.theta * e.scale,
            "se_display": f.se * e.scale,
            "display_unit": e.display_unit,
            "words": e.describe(f.theta, f.se, self.bounds),
            "exactly_determined": f.exactly_determined,
            # the data pin the parameter inside its range (Effect.describe's "not identifiable" otherwise)
            "identifiable": math.isfinite(f.se) and f.se <= abs(self.bounds[1] - self.bounds[0]),
            "fit_range": list(self.bounds),
            "grid": self.grid,
            "at_bound": f.at_bound,
            "chi2": f.chi2,
            "bic": f.bic,
            "aicc": f.aicc,
            "delta_bic_vs_base": f.bic - base_bic,
            "loo_rmse_z": f.loo_rmse_z,
            "nested_test": self.nested["test"],
            "nested_statistic": self.nested["statistic"],
            "p_value": self.nested["p_value"],
            "engine_runs": self.runs,
            "exact": e.exact,
        }


@dataclass
class ReconcileResult:
    """What `bionic reconcile` produced."""

    verdict: Verdict
    words: str
    payload_data: dict[str, Any]
    files: dict[str, Path] = field(default_factory=dict)

    def payload(self) -> dict[str, Any]:
        out = dict(self.payload_data)
        out["files"] = {k: str(v) for k, v in self.files.items()}
        return out


# ------------------------------------------------------------------------------ the real-run path
@dataclass
class RealRuns:
    """Re-simulates the adopted set (selection.Resimulate): the study with the adopted effects is run
    at every measured condition (the new base) and the remaining candidates are simulated on top of
    those runs when the selection asks for them (real runs, not a product of signatures)."""

    setup: Setup

    def __call__(self, adopted: Sequence[selection.Adopted], thetas: dict[str, float]) -> selection.RunStage:
        point = self.setup.point([(a.effect, a.theta) for a in adopted], RESIMULATION)
        raw = self.setup.predict(point)

        def simulate(names: Sequence[str]) -> dict[str, selection.CandidateModel]:
            return simulate_candidates(self.setup, names, point).models

        return selection.RunStage(raw, dict(thetas), simulate)


def choose(
    setup: Setup, problem: Problem, cands: Candidates, options: ReconcileOptions
) -> tuple[selection.Selection, np.ndarray | None]:
    """Forward selection with the same criteria, capped: with re-simulation every further step
    starts from the real runs of the reconciled model.  Returns the selection and the real
    predictions of its final model (None: not re-simulated here)."""
    start = selection.CurveStage(cands.base_raw, cands.models)
    if not (options.recheck and options.max_effects > 1):
        return selection.forward(
            problem, options.criteria, start, start.next, selection.Plan.curve(options.max_effects)
        ), None
    sel = selection.forward(
        problem, options.criteria, start, RealRuns(setup), selection.Plan.real_runs(options.max_effects)
    )
    return sel, (sel.raw if sel.adopted else None)


# ------------------------------------------------------------------------------ the workflow
@dataclass
class _Outputs:
    """Where one reconcile writes (the output folder and the files written so far)."""

    folder: Path
    files: dict[str, Path] = field(default_factory=dict)


#: longest folder name made from a measured file's stem
_STEM_CHARS = 64


def _origin(source: str) -> str:
    """What identifies a measured file (its resolved path; the source words of data given as a table)."""
    path = Path(source)
    return str(path.resolve()) if path.is_file() else source


def output_folder(study_dir: Path, source: str) -> Path:
    """`<study>/reconcile/<file stem>/` for the measured file `source` (module docstring): the stem as a
    safe identifier; when that folder holds another file's reconcile, the stem and 8 hex of its path."""
    stem = re.sub(r"[^A-Za-z0-9_.-]+", "_", Path(source).stem).strip("._-")[:_STEM_CHARS] or "measured"
    root = study_dir / sf.RECONCILE_DIR
    folder = root / stem
    if folder.exists() and not folder.is_dir():
        folder = root / f"{stem}-{hashlib.sha1(_origin(source).encode()).hexdigest()[:8]}"
    done = folder / RECONCILE_JSON
    if done.is_file():
        try:
            earlier = json.loads(done.read_text(encoding="utf-8")).get("measured", {})
        except (OSError, ValueError, AttributeError):
            earlier = {}
        theirs = earlier.get("origin") if isinstance(earlier, dict) else None
        if theirs is not None and theirs != _origin(source):
            folder = root / f"{stem}-{hashlib.sha1(_origin(source).encode()).hexdigest()[:8]}"
    return folder


def _problem(setup: Setup, options: ReconcileOptions) -> Problem:
    data = setup.data
    u = data.observations["u"].to_numpy(dtype=float)
    sigma_known = data.uncertainty != "scatter"
    y = data.observations["value"].to_numpy(dtype=float)
    return setup.problem(y, u if sigma_known else np.ones(len(u)), sigma_known=sigma_known, scales=options.scales)


def reconcile(
    session: Session, measured: str | Path | MeasuredData, options: ReconcileOptions | None = None
) -> ReconcileResult:
    """Run the whole reconcile (module docstring) and write its outputs."""
    options = options or ReconcileOptions()
    started = time.time()
    data = measured if isinstance(measured, MeasuredData) else read_measured(measured, u_rel=options.u_rel)
    inputs = find_sensitivity(session.study_dir, options.input_uncertainty)
    setup = set_up(session, data, seed=options.seed)
    problem = _problem(setup, options)
    criteria = options.criteria

    # 1.-2. base runs and the candidates' signature runs (real, cached)
    cands = simulate_candidates(setup, options.effects)
    base = selection.base_model(problem, cands.base_raw, criteria.alpha)

    # 3. decide: forward selection (selection.forward)
    sel, resimulated = choose(setup, problem, cands, options)
    first = sel.first
    candidates = {
        nm: Candidate(
            cands.models[nm].effect,
            f,
            first.nested[nm],
            cands.models[nm].bounds,
            cands.models[nm].runs,
            (f.predictions - base.gap.predictions) / problem.s_eff,
            cands.models[nm].grid,
        )
        for nm, f in first.fits.items()
    }

    # 4. the new study and the real re-simulation, judged
    out = _Outputs(Path(options.out_dir) if options.out_dir else output_folder(session.study_dir, data.source))
    out.folder.mkdir(parents=True, exist_ok=True)
    new_study, after_raw, after_source = _reconciled_model(setup, problem, sel, options, resimulated, out)
    judged = selection.judge(problem, criteria, sel, base, after_raw)

    # 5. what the library leaves: discrepancy laws of the remaining gap
    discrepancy = _what_is_left(problem, criteria, judged, base)
    words = _headline(judged, first.decision, sel.adopted, candidates, discrepancy)
    rows_frame = _rows_frame(problem, setup.data, base.gap, candidates, judged.gap)
    rows_frame.attrs["synthetic"] = setup.data.synthetic
    out.files["rows"] = write_csv(rows_frame, out.folder / ROWS_CSV)
    cand_frame = pd.DataFrame([c.summary(base.criteria["bic"]) for c in candidates.values()])
    out.files["candidates"] = write_csv(
        cand_frame if len(cand_frame) else pd.DataFrame({"effect": []}), out.folder / CANDIDATES_CSV
    )
    from bionic.reconcile.report import plot_measured_vs_predicted, write_report

    out.files["plot"] = plot_measured_vs_predicted(
        rows_frame, out.folder / PLOT_PNG, title=verdict_line(judged.verdict, words), trends=base.gap.trends
    )
    payload = _payload(
        _Findings(
            setup,
            problem,
            options,
            cands,
            base,
            sel,
            candidates,
            judged,
            discrepancy,
            words,
            after_source,
            new_study is not None,
        ),
        out,
    )
    payload["input_uncertainty"] = _input_uncertainty(inputs, candidates)
    payload["wall_time_s"] = time.time() - started
    out.files["report"] = write_report(payload, out.folder / REPORT_MD, out.files)
    out.files["json"] = out.folder / RECONCILE_JSON
    payload["files"] = {k: str(v) for k, v in out.files.items()}
    write_json(payload, out.files["json"])
    return ReconcileResult(judged.verdict, words, payload, out.files)


def _input_uncertainty(
    found: tuple[Path, SensitivityResult] | None, candidates: dict[str, Candidate]
) -> dict[str, Any] | None:
    """Each fitted parameter's se fit-only and with the spreads of `bionic sensitivity`."""
    from bionic.reconcile.uncertainty import Fitted, carried

    fitted = [
        Fitted(
            name,
            c.effect.symbol,
            c.effect.display_unit,
            c.fit.theta * c.effect.scale,
            c.fit.se * c.effect.scale,
            (c.bounds[0] * c.effect.scale, c.bounds[1] * c.effect.scale),
        )
        for name, c in candidates.items()
    ]
    return carried(found, fitted)


@dataclass
class _Findings:
    """Everything a reconcile found, for its reconcile.json."""

    setup: Setup
    problem: Problem
    options: ReconcileOptions
    cands: Candidates
    base: selection.BaseModel
    sel: selection.Selection
    candidates: dict[str, Candidate]
    judged: selection.Judged
    discrepancy: dict[str, Any]
    words: str
    after_source: str | None
    new_study: bool


def _payload(f: _Findings, out: _Outputs) -> dict[str, Any]:
    """reconcile.json (the report reads it: its keys and words are a file format)."""
    setup, problem, options, sel, judged = f.setup, f.problem, f.options, f.sel, f.judged
    data, base_study, adopted = setup.data, setup.base, sel.adopted
    decision = sel.first.decision
    verdict = judged.verdict
    after = judged.after
    gap1 = after.gap if after is not None else None
    cal0, cal1 = f.base.gap.calibrated, gap1.calibrated if gap1 is not None else None
    calibrate = problem.calibrate
    separation = (
        {
            nm: stats.separating_condition(
                f.cands.models[decision.best].effect, f.cands.models[nm].effect, problem.conditions, problem.responses
            )
            for nm in decision.tied
        }
        if decision.best
        else {}
    )
    interp_check = None
    if adopted and gap1 is not None and f.after_source == "re-simulation":
        after_pred = gap1.predictions
        rel = np.abs(after_pred - sel.predictions) / np.maximum(np.abs(after_pred), 1e-300)
        interp_check = {
            "max_relative_difference": float(np.max(rel)),
            "max_abs_difference_z": float(np.max(np.abs(after_pred - sel.predictions) / problem.s_eff)),
        }
    first_adopted = adopted[0] if adopted else None
    sim = setup.sim
    return {
        "verdict": verdict,
        "effect": first_adopted.name if verdict == Verdict.EFFECT and first_adopted else None,
        "effects": [a.name for a in adopted] if verdict.names_effect else [],
        "best_candidate": decision.best,
        "tied": decision.tied,
        "words": f.words,
        "verdict_reasons": judged.reasons,
        "parameter": None if first_adopted is None else _parameter(first_adopted),
        "parameters": [_parameter(a) for a in adopted],
        "scales": calibrate.describe(cal0, base_study, setup.labels)
        if calibrate is not None and cal0 is not None
        else [],
        "scales_reconciled": (
            calibrate.describe(cal1, base_study, setup.labels) if calibrate is not None and cal1 is not None else []
        ),
        "measured": {
            "file": data.source,
            "origin": _origin(data.source),
            "synthetic": data.synthetic,
            "rows": data.rows_read,
            "observations": data.n,
            "uncertainty": data.uncertainty,
            "sigma_known": problem.sigma_known,
            "notes": data.notes,
            "responses": sorted(set(problem.responses)),
            "conditions": data.conditions,
        },
        "gap_before": f.base.gap.summary,
        "gap_after": gap1.summary if gap1 else None,
        "gap_after_source": f.after_source,
        "significance_after": gap1.significance if gap1 else None,
        "trends_after": gap1.trends if gap1 else None,
        "rmse_ratio": _rmse_ratio(f.base.gap.summary, gap1.summary if gap1 else None),
        "significance": f.base.gap.significance,
        "trends": f.base.gap.trends,
        "base_model": f.base.criteria,
        "candidates": {nm: c.summary(f.base.criteria["bic"]) for nm, c in f.candidates.items()},
        "skipped_effects": f.cands.skipped,
        "adapted_effects": f.cands.adapted,
        "exactly_determined": _exactly_determined(f.candidates),
        "decision": decision.as_dict(),
        "steps": [st.as_dict() for st in sel.steps],
        "separating_conditions": separation,
        "discrepancy": f.discrepancy,
        "interpolation_vs_resimulation": interp_check,
        "criteria": {
            "alpha": options.alpha,
            "bic_margin": options.bic_margin,
            "collinear_cosine": options.collinear,
            "max_effects": options.max_effects,
            "rule": "gap significant (chi^2 or Bonferroni trend test, p < alpha, scales fitted first); a "
            "candidate helps when its nested test has p < alpha and it lowers BIC by > bic_margin; "
            "the best is named when it beats every other helping candidate by > bic_margin, else "
            "'ambiguous'; then forward selection on the reconciled model; the verdict is judged on "
            "the re-simulated model: 'effect' only when its gap is no longer significant",
        },
        "engine_runs": {
            "executed": sim.executed,
            "reused_from_cache": sim.cached,
            "distinct_runs": len(sim._seen),
            "candidate_runs_executed": f.cands.executed,
            "batches": sim.batches,
            "seed": options.seed,
        },
        "study": {"name": base_study.name, "profile": base_study.profile},
        "new_study": str(out.files.get("study")) if f.new_study else None,
    }


def _reconciled_model(
    setup: Setup,
    problem: Problem,
    sel: selection.Selection,
    options: ReconcileOptions,
    resimulated: np.ndarray | None,
    out: _Outputs,
) -> tuple[Study | None, np.ndarray | None, str | None]:
    """The study with every adopted effect and the calibrated scales (written to
    reconciled_study.yaml) and its predictions: the real re-simulation, or with --no-recheck the
    interpolated fit.  (None, None, None) when nothing was adopted."""
    adopted = sel.adopted
    if not adopted:
        return None, None, None
    base = setup.base
    new_study = base
    for a in adopted:
        new_study = a.effect.apply(new_study, a.theta)
    calibrate = problem.calibrate
    sel_cal = problem.calibrated(sel.raw)
    if calibrate is not None and sel_cal is not None:
        new_study = calibrate.apply_to_study(sel_cal, new_study)
    header = (
        f"# written by `bionic reconcile` from {base.name}: "
        f"{'; '.join(a.effect.describe(a.theta, a.se, a.bounds) for a in adopted)}\n"
        + "".join(f"# the effect changes: {a.effect.how}\n" for a in adopted)
        + "".join(
            f"# run kind: {k} rows are simulated as {a.effect.run_kind(k)} (`bionic simulate --kind "
            f"{a.effect.run_kind(k)}`)\n"
            for a in adopted
            for k in a.effect.kinds
            if a.effect.switches_kind(k)
        )
        + "".join(
            f"# calibrated: {sc['words']}\n"
            for sc in (
                calibrate.describe(sel_cal, base, setup.labels) if calibrate is not None and sel_cal is not None else []
            )
        )
    )
    out.files["study"] = atomic_write_text(out.folder / STUDY_YAML, header + study_to_yaml(new_study))
    if resimulated is not None:
        return new_study, resimulated, "re-simulation"
    if options.recheck:
        point = replace(
            setup.point([(a.effect, a.theta) for a in adopted], RESIMULATION), rows=setup.rows_of(new_study)
        )
        return new_study, setup.predict(point), "re-simulation"
    return new_study, sel.raw, "interpolation (--no-recheck)"


def _what_is_left(
    problem: Problem, criteria: Criteria, judged: selection.Judged, base: selection.BaseModel
) -> dict[str, Any]:
    """Discrepancy laws against the base and the reconciled model when a significant gap remains."""
    after = judged.after
    if not (
        judged.verdict in (Verdict.UNEXPLAINED, Verdict.PARTLY_EXPLAINED)
        or (judged.verdict == Verdict.AMBIGUOUS and after is not None and after.significant)
    ):
        return {}

    def laws(gap: selection.ModelGap) -> list[dict[str, Any]]:
        u = gap.u_total if gap.u_total is not None else problem.s_eff
        return characterise(problem, u, gap.predictions, criteria)

    out = {"base": laws(base.gap)}
    if after is not None:
        out["reconciled"] = laws(after.gap)
    return out


def _parameter(a: selection.Adopted) -> dict[str, Any]:
    e = a.effect
    return {
        "effect": a.name,
        "name": e.parameter,
        "symbol": e.symbol,
        "unit": e.unit,
        "value": a.theta,
        "se": a.se,
        "at_bound": a.at_bound,
        "range": list(a.bounds),
        "words": e.describe(a.theta, a.se, a.bounds),
    }


def _exactly_determined(candidates: dict[str, Candidate]) -> list[str]:
    """The candidates whose fit has as many parameters as observations."""
    return [nm for nm, c in candidates.items() if c.fit.exactly_determined]


def _rmse_ratio(gap0: dict[str, Any], gap1: dict[str, Any] | None) -> dict[str, float] | None:
    if gap1 is None:
        return None
    return {
        r: (gap1["per_response"][r]["rmse"] / v["rmse"] if v["rmse"] > 0 else math.nan)
        for r, v in gap0["per_response"].items()
    }


def _headline(
    judged: selection.Judged,
    decision: stats.Decision,
    adopted: list[selection.Adopted],
    candidates: dict[str, Candidate],
    discrepancy: dict[str, Any],
) -> str:
    verdict, reasons = judged.verdict, judged.reasons
    laws = [d["words"] for d in discrepancy.get("base", []) if d.get("chosen")]
    law_text = ("; the gap follows: " + "; ".join(laws) + " (a hypothesis to test, not a model)") if laws else ""
    if verdict == Verdict.NO_MISSING_EFFECT:
        return "no missing effect: the model agrees with the measurements within their uncertainty"
    text = "; ".join(
        a.effect.describe(a.theta, a.se, a.bounds) + (" (at the edge of its range)" if a.at_bound else "")
        for a in adopted
    )
    if verdict == Verdict.UNEXPLAINED:
        tried = f" ({text} was tried and does not close it)" if adopted else ""
        return f"unexplained: significant gap, but no effect of the library explains it{tried}{law_text}" + (
            "; no library effect has this signature" if laws else ""
        )
    if verdict == Verdict.AMBIGUOUS:
        best = candidates.get(decision.best) if decision.best else None
        head = best.effect.describe(best.fit.theta, best.fit.se, best.bounds) if best else text
        named = [decision.best, *decision.tied] if decision.best else []
        others = ", ".join(
            candidates[nm].effect.describe(candidates[nm].fit.theta, candidates[nm].fit.se, candidates[nm].bounds)
            for nm in decision.tied
        )
        fits = {nm: candidates[nm].fit for nm in named if nm in candidates}
        # an exactly determined fit passes through the data only when its parameter is free (inside its range)
        exact = [f for f in fits.values() if f.exactly_determined and not f.at_bound]
        edge = [nm for nm, f in fits.items() if f.exactly_determined and f.at_bound]
        note = (
            f"; {'each fit is' if len(exact) == len(named) else 'some fits are'} {EXACTLY_DETERMINED} "
            f"({exact[0].n} observations, {exact[0].k} parameters with the scales): "
            + ("each passes" if len(exact) == len(named) else "those pass")
            + " through the data by construction, so the data cannot tell them apart"
            if exact
            else ""
        )
        if edge:
            note += "; " + ", ".join(
                f"{nm} stops at the edge of its range (chi^2 {fits[nm].chi2:.3g} left, within the BIC margin)"
                for nm in edge
            )
        return f"ambiguous: {head}; tied with {others}{note}"
    if verdict == Verdict.PARTLY_EXPLAINED:
        remain = next((r for r in reasons if "remains" in r), "a significant gap remains")
        return f"partly explained: {text}; {remain}{law_text}"
    if verdict == Verdict.PRIOR_EDGE:
        return f"{text}: closes the gap only at the edge of its range; " + "; ".join(reasons)
    return text


def _rows_frame(
    problem: Problem,
    data: MeasuredData,
    base: selection.ModelGap,
    candidates: dict[str, Candidate],
    after: selection.ModelGap | None,
) -> pd.DataFrame:
    """Per row: conditions, measured, u, base prediction (scales fitted) and z, each candidate's fit,
    the re-simulated prediction and z (z includes the fitted scales' uncertainty)."""
    y, s, sigma_known = problem.y, problem.s, problem.sigma_known
    obs = data.observations
    frame = obs[["label", "kind", "response", *data.conditions, "n"]].copy()
    frame["measured"] = y
    frame["u"] = s if sigma_known else np.nan
    base_pred, u_base = base.predictions, base.u_total
    frame["base"] = base_pred
    frame["residual_base"] = y - base_pred
    frame["z_base"] = (y - base_pred) / (s if u_base is None else u_base) if sigma_known else np.nan
    for nm, c in candidates.items():
        frame[f"fit_{nm}"] = c.fit.predictions
    if after is not None:
        after_pred, u_after = after.predictions, after.u_total
        frame["after"] = after_pred
        frame["residual_after"] = y - after_pred
        frame["z_after"] = (y - after_pred) / (s if u_after is None else u_after) if sigma_known else np.nan
    return frame
