"""`bionic reconcile STUDY --measured FILE`: find the gap, name the missing effect, add it, show
the gap shrink.

1. base predictions of every measured row (real runs); scale parameters (scales.py) fitted;
   residuals, z, chi^2 and trend tests;
2. per applicable effect of the library: simulate its grid at the same conditions (the base run
   is the effect's neutral point; post-processing effects cost no runs), interpolate per row,
   fit the parameter (weighted least squares, scales profiled out, standard error, LOO), nested
   test and BIC/AICc;
3. decide (stats.decide); adopt the named effect, re-simulate it and look again on the real runs
   of the reconciled model (forward selection, capped; selection.py), refitting all adopted
   parameters jointly;
4. write the study with the adopted effects and calibrated scales, re-simulate it at every
   measured condition (real runs, not the interpolation) and judge the verdict on those numbers
   (effect / partly explained / prior edge / ambiguous / unexplained / no missing effect);
5. when a significant gap remains: discrepancy laws per condition (discrepancy.py).
Everything goes to reconcile.json, reconcile.md, rows.csv, candidates.csv in the output folder.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable

import numpy as np
import pandas as pd

from bionic.errors import DataError
from bionic.reconcile import selection, stats
from bionic.reconcile.discrepancy import characterise
from bionic.reconcile.scales import SCALES, Calibrator
from bionic.reconcile.effects import LIBRARY, Effect, select_effects
from bionic.reconcile.measured import MeasuredData, read_measured
from bionic.reconcile.simulate import Simulator, engine_study, predict_response, row_study, run_kind_of
from bionic.files import atomic_write_text, write_csv, write_json
from bionic import study_files as sf
from bionic.study import Study, study_to_yaml

if TYPE_CHECKING:  # pragma: no cover
    from bionic.session import Session

RECONCILE_JSON = sf.RECONCILE_JSON
REPORT_MD = sf.RECONCILE_MD
ROWS_CSV = sf.RECONCILE_ROWS_CSV
CANDIDATES_CSV = sf.RECONCILE_CANDIDATES_CSV
PLOT_PNG = sf.RECONCILE_PLOT_PNG
STUDY_YAML = "reconciled_study.yaml"
#: hollow-wall fits stay below this fraction of the thinnest stalk's diameter (2w < d)
WALL_CAP_FRACTION = 0.45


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
    max_effects: int = 2                   # forward selection cap
    scales: list[str] | None = None        # scale parameters to calibrate (default: all of SCALES)


@dataclass
class Candidate:
    """One fitted effect."""

    effect: Effect
    fit: stats.Fit
    nested: dict[str, float]
    bounds: tuple[float, float]
    runs: int
    signature: np.ndarray
    grid: list[float]

    def summary(self, base_bic: float) -> dict[str, Any]:
        e, f = self.effect, self.fit
        return {
            "effect": e.name, "title": e.title, "parameter": e.parameter, "unit": e.unit,
            "theta": f.theta, "theta_se": f.se, "theta_display": f.theta * e.scale, "se_display": f.se * e.scale,
            "display_unit": e.display_unit, "words": e.describe(f.theta, f.se),
            "fit_range": list(self.bounds), "grid": self.grid, "at_bound": f.at_bound,
            "chi2": f.chi2, "bic": f.bic, "aicc": f.aicc, "delta_bic_vs_base": f.bic - base_bic,
            "loo_rmse_z": f.loo_rmse_z, "nested_test": self.nested["test"], "nested_statistic": self.nested["statistic"],
            "p_value": self.nested["p_value"], "engine_runs": self.runs, "exact": e.exact,
        }


@dataclass
class ReconcileResult:
    """What `bionic reconcile` produced."""

    verdict: str
    words: str
    payload_data: dict[str, Any]
    files: dict[str, Path] = field(default_factory=dict)

    def payload(self) -> dict[str, Any]:
        out = dict(self.payload_data)
        out["files"] = {k: str(v) for k, v in self.files.items()}
        return out


# ------------------------------------------------------------------------------ helpers
def applicable(effects: list[Effect], base: Study, data: MeasuredData) -> tuple[list[Effect], list[dict[str, str]]]:
    """Effects that can change a measured response of a measured kind and apply to the study."""
    obs = data.observations
    kinds = set(obs["kind"])
    responses = set(obs["response"])
    chosen, skipped = [], []
    for effect in effects:
        why = effect.available(base)
        if why is None and not (set(effect.kinds) & kinds):
            why = f"acts on {', '.join(effect.kinds)} experiments; none measured"
        if why is None and not (set(effect.responses) & responses):
            why = f"changes {', '.join(effect.responses)}; none measured"
        if why is None and effect.name == "bump_flattening":
            sliding = obs[obs["kind"] == "sliding"]
            kinds_of_plate = [base.plate.kind if "plate_kind" not in sliding or v is None or v != v else v
                              for v in (sliding["plate_kind"] if "plate_kind" in sliding else [None] * len(sliding))]
            if "bumped" not in kinds_of_plate:
                why = "acts on bumped plates; only smooth plates measured"
        if why is None:
            chosen.append(effect)
        else:
            skipped.append({"effect": effect.name, "reason": why})
    return chosen, skipped


def _bounds(effect: Effect, base: Study, rows: list[Study]) -> tuple[float, float]:
    lo, hi = effect.fit_range(base)
    if effect.symbol == "w":  # a wall must stay below half the thinnest diameter
        d_min = min(r.stalk.outer_diameter_mm for r in rows)
        hi = min(hi, WALL_CAP_FRACTION * d_min)
    if not hi > lo:
        raise DataError(f"effect {effect.name}: empty parameter range [{lo:g}, {hi:g}] for these data")
    return lo, hi


def _candidate_model(effect: Effect, data: MeasuredData, rows: list[Study], base_pred: np.ndarray,
                     base_metrics: list[dict[str, Any]], grid: list[float],
                     grid_pred: list[np.ndarray]) -> Callable[[float], np.ndarray]:
    """theta -> predictions of every observation (exact for post-processing effects, else the
    per-row interpolation between the simulated grid and the base model)."""
    responses = list(data.observations["response"])
    if effect.exact:
        cache: dict[float, np.ndarray] = {}

        def exact(theta: float) -> np.ndarray:
            key = float(theta)
            if key not in cache:
                cache[key] = np.array([predict_response(responses[i], base_metrics[i], effect.apply(rows[i], theta))
                                       for i in range(len(rows))])
            return cache[key]
        return exact
    curves = []
    for i, row in enumerate(rows):
        coords = [effect.coordinate(t, row) for t in grid]
        values = [float(p[i]) for p in grid_pred]
        neutral = effect.neutral_coordinate(row)
        if neutral is not None:
            coords.append(neutral)
            values.append(float(base_pred[i]))
        curves.append(stats.RowCurve(np.array(coords), np.array(values), reciprocal=effect.reciprocal))

    def interpolated(theta: float) -> np.ndarray:
        return np.array([curves[i](effect.coordinate(theta, rows[i])) for i in range(len(rows))])
    return interpolated


def _uncertainty(data: MeasuredData) -> tuple[np.ndarray, bool]:
    u = data.observations["u"].to_numpy(dtype=float)
    if data.uncertainty == "scatter":
        return np.ones(len(u)), False
    return u, True


def simulate_candidates(sim: Simulator, data: MeasuredData, rows: list[Study], options: ReconcileOptions,
                        label: str = "reconcile: base model", engine_rows: list[Study] | None = None,
                        run_kind: Callable[[str], str] | None = None,
                        ) -> tuple[np.ndarray, list[Path], dict[str, selection.CandidateModel], list[dict[str, str]], int]:
    """Base predictions of every observation and each applicable effect's model theta -> predictions
    (real runs: the base, then all grid runs of all effects in one batch so two engines stay busy).
    Only the conditions of `data` are used: other measured values at the same conditions reuse it.
    `rows`: the studies the predictions are evaluated with; `engine_rows`: the studies that are run
    (default `rows`; without the post values of effects adopted before, so their runs are reused);
    `run_kind`: measured kind -> run kind of the base (effects adopted before may switch it).  An
    exact effect that switches the run kind gets one run of its kind per condition and is evaluated
    exactly on those runs."""
    obs = data.observations
    n = data.n
    base = sim.session.study
    responses = list(obs["response"])
    engine_rows = list(rows) if engine_rows is None else list(engine_rows)
    kind_now = run_kind or (lambda kind: kind)
    kinds = [str(obs.iloc[i]["kind"]) for i in range(n)]
    base_list, base_folders = sim.predict(data, engine_rows, rows, label, kind_now)
    base_raw = np.array(base_list)
    base_metrics = [sim.read(kind_now(kinds[i]), base_folders[i]) for i in range(n)]
    effects, skipped = applicable(select_effects(options.effects), base, data)
    jobs: list[tuple[str, Study]] = []
    plan: dict[str, list[tuple[float | None, list[Study]]]] = {}

    def kind_with(effect: Effect, kind: str) -> str:
        return effect.run_kind(kind_now(kind))

    for effect in effects:
        plan[effect.name] = []
        if effect.exact:  # post-processing: no grid; its own runs only when it switches the run kind
            switched = any(kind_with(effect, k) != kind_now(k) for k in kinds)
            thetas: list[float | None] = [None] if switched else []
        else:
            thetas = list(effect.grid(base))
        for theta in thetas:
            eng = [engine_rows[i] if theta is None else engine_rows[i].with_values(effect.engine(theta, rows[i]))
                   for i in range(n)]
            plan[effect.name].append((theta, eng))
            jobs += [(kind_with(effect, kinds[i]), eng[i]) for i in range(n)]
    before_exec = sim.executed
    folders = sim.run(jobs, "reconcile: candidate effects") if jobs else []
    models: dict[str, selection.CandidateModel] = {}
    cursor = 0
    for effect in effects:
        grid, grid_pred, used = [], [], set()
        own_metrics = None
        for theta, eng in plan[effect.name]:
            fl = folders[cursor:cursor + n]
            cursor += n
            used.update(fl)
            metrics = [sim.read(kind_with(effect, kinds[i]), fl[i]) for i in range(n)]
            if theta is None:  # the exact effect's own runs (another run kind)
                own_metrics = metrics
                continue
            values = [predict_response(responses[i], metrics[i], effect.apply(rows[i], theta)) for i in range(n)]
            grid.append(float(theta))
            grid_pred.append(np.array(values))
        model = _candidate_model(effect, data, rows, base_raw, own_metrics or base_metrics, grid, grid_pred)
        models[effect.name] = selection.CandidateModel(effect, model, _bounds(effect, base, rows),
                                                       len(used - set(base_folders)), grid)
    return base_raw, base_folders, models, skipped, sim.executed - before_exec


def _engine_rows(session_study: Study, adopted: list[Any], data: MeasuredData, labels: list[str]) -> list[Study]:
    """The studies the reconciled model's rows are run with: the adopted effects' engine values only
    (post values and calibrated scales change how a run is read, not the run: it is reused)."""
    study = engine_study(session_study, [(a.effect, a.theta) for a in adopted])
    return [row_study(study, data.condition_values(i), labels[i]) for i in range(data.n)]


def _forward_on_real_runs(sim: Simulator, data: MeasuredData, labels: list[str], y: np.ndarray, s: np.ndarray,
                          sigma_known: bool, responses: list[str], cond_frame: pd.DataFrame, calibrate: Any,
                          options: ReconcileOptions, sel: selection.Selection,
                          models: dict[str, selection.CandidateModel]
                          ) -> tuple[selection.Selection, np.ndarray | None]:
    """Forward selection on the reconciled model: after an effect is adopted, the study with it is
    re-simulated (the new base) and the remaining candidates' signatures are simulated on top of it
    (real runs, not a product of signatures); the same criteria decide, up to options.max_effects.
    Returns the selection and the real predictions of the final model (None: nothing adopted)."""
    if not sel.adopted:
        return sel, None
    n = data.n
    study = sim.session.study
    for a in sel.adopted:
        study = a.effect.apply(study, a.theta)
    adopted, steps = list(sel.adopted), list(sel.steps)
    predictions = sel.predictions
    fit_models = {a.name: models[a.name] for a in adopted}   # the model each parameter was fitted on
    hats = {a.name: a.theta for a in adopted}                # where the real runs of later steps sit
    while True:
        rows_now = [row_study(study, data.condition_values(i), labels[i]) for i in range(n)]
        eng_now = _engine_rows(sim.session.study, adopted, data, labels)
        kind_now = run_kind_of([a.effect for a in adopted])
        remaining = [nm for nm in models if nm not in {a.name for a in adopted}
                     and not any(selection.conflict(LIBRARY[nm], a.effect) for a in adopted)]
        if steps[-1].decision.verdict != "effect" or len(adopted) >= options.max_effects or not remaining:
            raw_now, _ = sim.predict(data, eng_now, rows_now, "reconcile: re-simulation with the effect", kind_now)
            return selection.Selection(steps, adopted, predictions, np.array(raw_now)), np.array(raw_now)
        # the reconciled model's real runs first: when they close the gap, no further step is needed
        raw_now = np.array(sim.predict(data, eng_now, rows_now, "reconcile: re-simulation with the effect",
                                       kind_now)[0])
        _, _, now_signif, _ = selection.model_gap(y, s, raw_now, responses, cond_frame, sigma_known, calibrate,
                                                  selection.free_parameters(adopted), options.alpha)
        if not now_signif["significant"]:
            return selection.Selection(steps, adopted, predictions, raw_now), raw_now
        step_options = dataclasses.replace(options, effects=remaining)
        raw_now, _, models_now, _, _ = simulate_candidates(sim, data, rows_now, step_options,
                                                           label="reconcile: re-simulation with the effect",
                                                           engine_rows=eng_now, run_kind=kind_now)
        nxt = selection.select(y, s, sigma_known, responses, cond_frame, raw_now, models_now, calibrate,
                               options.alpha, options.bic_margin, options.collinear, 1, loo=False,
                               k_offset=selection.free_parameters(adopted))
        step = nxt.first
        step.number = len(steps) + 1
        steps.append(step)
        if step.decision.verdict != "effect" or not nxt.adopted:
            return selection.Selection(steps, adopted, predictions, raw_now), raw_now
        new = nxt.adopted[0]
        fit_models[new.name] = models_now[new.name]
        prev = list(adopted)

        def model_of(th: dict[str, float], new_name: str = new.name, prev: list = prev,
                     hats: dict = dict(hats)) -> np.ndarray:
            # the new effect on the real runs of the reconciled model, the earlier ones as their
            # relative change around the point those runs were simulated at
            out = fit_models[new_name].model(th[new_name])
            for a in prev:
                m = fit_models[a.name]
                out = out * (m.model(th[a.name]) / m.model(hats[a.name]))
            return out
        start = {**{a.name: a.theta for a in prev}, new.name: new.theta}
        thetas = selection.joint_fit(y, s, sigma_known, fit_models, model_of, start, calibrate)
        adopted = selection.conditional_fits(y, s, sigma_known, {nm: fit_models[nm] for nm in thetas}, model_of,
                                             thetas, calibrate)
        raw_fit = model_of(thetas)
        predictions = calibrate(raw_fit).predictions if calibrate is not None else raw_fit
        hats = dict(thetas)
        study = sim.session.study
        for a in adopted:
            study = a.effect.apply(study, a.theta)


# ------------------------------------------------------------------------------ the workflow
def reconcile(session: "Session", measured: str | Path | MeasuredData,
              options: ReconcileOptions | None = None) -> ReconcileResult:
    """Run the whole reconcile (module docstring) and write its outputs."""
    options = options or ReconcileOptions()
    started = time.time()
    data = measured if isinstance(measured, MeasuredData) else read_measured(measured, u_rel=options.u_rel)
    base = session.study
    obs = data.observations
    n = data.n
    y = obs["value"].to_numpy(dtype=float)
    s, sigma_known = _uncertainty(data)
    responses = list(obs["response"])
    labels = [str(v) for v in obs["label"]]
    rows = [row_study(base, data.condition_values(i), labels[i]) for i in range(n)]
    sim = Simulator(session, seed=options.seed)
    calibrate = _calibrator(y, s, responses, rows, sigma_known, options)
    cond_frame = obs[data.conditions].copy() if data.conditions else pd.DataFrame(index=obs.index)

    # 1.-2. base runs and the candidates' signature runs (real, cached)
    base_raw, base_folders, models, skipped, candidate_runs_executed = simulate_candidates(sim, data, rows, options)
    gap0, trends, signif, cal0 = selection.model_gap(y, s, base_raw, responses, cond_frame, sigma_known,
                                                     calibrate, 0, options.alpha)
    base_pred = cal0.predictions if cal0 is not None else base_raw
    base_crit = stats.base_criteria(y, s, base_raw, sigma_known, calibrate)
    scales0 = calibrate.describe(cal0, base, labels) if cal0 is not None else []

    # 3. decide: forward selection with the same criteria, capped; with re-simulation every
    # further step starts from the real runs of the reconciled model
    real_forward = options.recheck and options.max_effects > 1
    chosen_sel = selection.select(y, s, sigma_known, responses, cond_frame, base_raw, models, calibrate,
                                  options.alpha, options.bic_margin, options.collinear,
                                  1 if real_forward else options.max_effects)
    resimulated = None
    if real_forward:
        chosen_sel, resimulated = _forward_on_real_runs(sim, data, labels, y, s, sigma_known, responses, cond_frame,
                                                        calibrate, options, chosen_sel, models)
    first = chosen_sel.first
    decision = first.decision
    s_eff = s if sigma_known else np.ones(n)
    candidates = {nm: Candidate(models[nm].effect, f, first.nested[nm], models[nm].bounds, models[nm].runs,
                                (f.predictions - base_pred) / s_eff, models[nm].grid) for nm, f in first.fits.items()}
    separation = {nm: stats.separating_condition(LIBRARY[decision.best], LIBRARY[nm], cond_frame, responses)
                  for nm in decision.tied} if decision.best else {}
    adopted = chosen_sel.adopted

    # 4. the new study and the real re-simulation
    out_dir = Path(options.out_dir) if options.out_dir else session.study_dir / "reconcile"
    out_dir.mkdir(parents=True, exist_ok=True)
    files: dict[str, Path] = {}
    new_study, after_raw, after_source = _reconciled_model(sim, data, labels, base, chosen_sel, calibrate, options,
                                                           resimulated, out_dir, files)
    judged = selection.judge(y, s, sigma_known, responses, cond_frame, labels, chosen_sel, signif["significant"],
                             base_crit, after_raw, calibrate, options.alpha, options.bic_margin)
    verdict, verdict_reasons = judged.verdict, judged.reasons
    gap1, after_trends, after_signif, cal1 = judged.gap, judged.trends, judged.significance, judged.calibrated
    after_pred = judged.predictions

    # 5. what the library leaves: discrepancy laws of the remaining gap
    discrepancy = _what_is_left(verdict, after_signif, y, s_eff, sigma_known, responses, cond_frame, options,
                                base_pred, cal0, after_pred, cal1)
    words = _headline(verdict, decision, adopted, candidates, verdict_reasons, discrepancy)
    rows_frame = _rows_frame(data, y, s, sigma_known, base_pred, candidates, after_pred,
                             cal0.u_total if cal0 is not None else None,
                             cal1.u_total if gap1 is not None and cal1 is not None else None)
    files["rows"] = write_csv(rows_frame, out_dir / ROWS_CSV)
    cand_frame = pd.DataFrame([c.summary(base_crit["bic"]) for c in candidates.values()])
    files["candidates"] = write_csv(cand_frame if len(cand_frame) else pd.DataFrame({"effect": []}), out_dir / CANDIDATES_CSV)
    from bionic.reconcile.report import plot_measured_vs_predicted, write_report

    files["plot"] = plot_measured_vs_predicted(rows_frame, out_dir / PLOT_PNG, title=words, trends=trends)
    interp_check = None
    if adopted and after_raw is not None and after_source == "re-simulation":
        rel = np.abs(after_pred - chosen_sel.predictions) / np.maximum(np.abs(after_pred), 1e-300)
        interp_check = {"max_relative_difference": float(np.max(rel)),
                        "max_abs_difference_z": float(np.max(np.abs(after_pred - chosen_sel.predictions) / s_eff))}
    first_adopted = adopted[0] if adopted else None
    payload: dict[str, Any] = {
        "verdict": verdict,
        "effect": first_adopted.name if verdict == "effect" and first_adopted else None,
        "effects": [a.name for a in adopted] if verdict in ("effect", "prior edge", "partly explained") else [],
        "best_candidate": decision.best,
        "tied": decision.tied,
        "words": words,
        "verdict_reasons": verdict_reasons,
        "parameter": None if first_adopted is None else _parameter(first_adopted),
        "parameters": [_parameter(a) for a in adopted],
        "scales": scales0,
        "scales_reconciled": (calibrate.describe(cal1, base, labels) if gap1 is not None and cal1 is not None else []),
        "measured": {"file": data.source, "rows": data.rows_read, "observations": n,
                     "uncertainty": data.uncertainty, "sigma_known": sigma_known, "notes": data.notes,
                     "responses": sorted(set(responses)), "conditions": data.conditions},
        "gap_before": gap0, "gap_after": gap1, "gap_after_source": after_source,
        "significance_after": after_signif, "trends_after": after_trends,
        "rmse_ratio": _rmse_ratio(gap0, gap1),
        "significance": signif, "trends": trends,
        "base_model": base_crit,
        "candidates": {nm: c.summary(base_crit["bic"]) for nm, c in candidates.items()},
        "skipped_effects": skipped,
        "decision": decision.as_dict(),
        "steps": [st.as_dict() for st in chosen_sel.steps],
        "separating_conditions": separation,
        "discrepancy": discrepancy,
        "interpolation_vs_resimulation": interp_check,
        "criteria": {"alpha": options.alpha, "bic_margin": options.bic_margin, "collinear_cosine": options.collinear,
                     "max_effects": options.max_effects,
                     "rule": "gap significant (chi^2 or Bonferroni trend test, p < alpha, scales fitted first); a "
                             "candidate helps when its nested test has p < alpha and it lowers BIC by > bic_margin; "
                             "the best is named when it beats every other helping candidate by > bic_margin, else "
                             "'ambiguous'; then forward selection on the reconciled model; the verdict is judged on "
                             "the re-simulated model: 'effect' only when its gap is no longer significant"},
        "engine_runs": {"executed": sim.executed, "reused_from_cache": sim.cached,
                        "distinct_runs": len(sim._seen), "candidate_runs_executed": candidate_runs_executed,
                        "batches": sim.batches, "seed": options.seed},
        "study": {"name": base.name, "profile": base.profile},
        "new_study": None if new_study is None else str(files.get("study")),
        "wall_time_s": time.time() - started,
    }
    files["report"] = write_report(payload, out_dir / REPORT_MD, files)
    files["json"] = out_dir / RECONCILE_JSON
    payload["files"] = {k: str(v) for k, v in files.items()}
    write_json(payload, files["json"])
    return ReconcileResult(verdict, words, payload, files)


def _reconciled_model(sim: Simulator, data: MeasuredData, labels: list[str], base: Study,
                      chosen_sel: selection.Selection, calibrate: Calibrator | None, options: ReconcileOptions,
                      resimulated: np.ndarray | None, out_dir: Path, files: dict[str, Path]
                      ) -> tuple[Study | None, np.ndarray | None, str | None]:
    """The study with every adopted effect and the calibrated scales (written to
    reconciled_study.yaml) and its predictions: the real re-simulation, or with --no-recheck the
    interpolated fit.  (None, None, None) when nothing was adopted."""
    adopted = chosen_sel.adopted
    if not adopted:
        return None, None, None
    new_study = base
    for a in adopted:
        new_study = a.effect.apply(new_study, a.theta)
    sel_cal = calibrate(chosen_sel.raw) if calibrate is not None else None
    if sel_cal is not None:
        new_study = calibrate.apply_to_study(sel_cal, new_study)
    header = (f"# written by `bionic reconcile` from {base.name}: "
              f"{'; '.join(a.effect.describe(a.theta, a.se) for a in adopted)}\n"
              + "".join(f"# the effect changes: {a.effect.how}\n" for a in adopted)
              + "".join(f"# run kind: {k} rows are simulated as {a.effect.run_kind(k)} (`bionic simulate --kind "
                        f"{a.effect.run_kind(k)}`)\n" for a in adopted for k in a.effect.kinds
                        if a.effect.switches_kind(k))
              + "".join(f"# calibrated: {sc['words']}\n" for sc in (calibrate.describe(sel_cal, base, labels)
                                                                     if sel_cal is not None else [])))
    files["study"] = atomic_write_text(out_dir / STUDY_YAML, header + study_to_yaml(new_study))
    if resimulated is not None:
        return new_study, resimulated, "re-simulation"
    if options.recheck:
        new_rows = [row_study(new_study, data.condition_values(i), labels[i]) for i in range(data.n)]
        after_list, _ = sim.predict(data, _engine_rows(base, adopted, data, labels), new_rows,
                                    "reconcile: re-simulation with the effect", run_kind_of([a.effect for a in adopted]))
        return new_study, np.array(after_list), "re-simulation"
    return new_study, chosen_sel.raw, "interpolation (--no-recheck)"


def _what_is_left(verdict: str, after_signif: dict[str, Any] | None, y: np.ndarray, s_eff: np.ndarray,
                  sigma_known: bool, responses: list[str], cond_frame: pd.DataFrame, options: ReconcileOptions,
                  base_pred: np.ndarray, cal0: Any, after_pred: np.ndarray | None, cal1: Any) -> dict[str, Any]:
    """Discrepancy laws against the base and the reconciled model when a significant gap remains."""
    if not (verdict in ("unexplained", "partly explained")
            or (verdict == "ambiguous" and after_signif and after_signif["significant"])):
        return {}
    out = {"base": characterise(y, cal0.u_total if cal0 is not None else s_eff, base_pred, responses, cond_frame,
                                sigma_known, options.alpha, options.bic_margin)}
    if after_pred is not None:
        out["reconciled"] = characterise(y, cal1.u_total if cal1 is not None else s_eff, after_pred, responses,
                                         cond_frame, sigma_known, options.alpha, options.bic_margin)
    return out


def _calibrator(y: np.ndarray, s: np.ndarray, responses: list[str], rows: list[Study], sigma_known: bool,
                options: ReconcileOptions) -> Calibrator | None:
    chosen = [SCALES[nm] for nm in (options.scales if options.scales is not None else list(SCALES))]
    cal = Calibrator(y, s, responses, rows, chosen, sigma_known)
    return cal if cal.k else None


def _parameter(a: selection.Adopted) -> dict[str, Any]:
    e = a.effect
    return {"effect": a.name, "name": e.parameter, "symbol": e.symbol, "unit": e.unit, "value": a.theta, "se": a.se,
            "at_bound": a.at_bound, "range": list(a.bounds), "words": e.describe(a.theta, a.se)}


def _rmse_ratio(gap0: dict[str, Any], gap1: dict[str, Any] | None) -> dict[str, float] | None:
    if gap1 is None:
        return None
    return {r: (gap1["per_response"][r]["rmse"] / v["rmse"] if v["rmse"] > 0 else math.nan)
            for r, v in gap0["per_response"].items()}


def _headline(verdict: str, decision: stats.Decision, adopted: list[selection.Adopted],
              candidates: dict[str, Candidate], reasons: list[str], discrepancy: dict[str, Any]) -> str:
    laws = [d["words"] for d in discrepancy.get("base", []) if d.get("chosen")]
    law_text = ("; the gap follows: " + "; ".join(laws) + " (a hypothesis to test, not a model)") if laws else ""
    if verdict == "no missing effect":
        return "no missing effect: the model agrees with the measurements within their uncertainty"
    text = "; ".join(a.effect.describe(a.theta, a.se) + (" (at the edge of its range)" if a.at_bound else "")
                     for a in adopted)
    if verdict == "unexplained":
        tried = f" ({text} was tried and does not close it)" if adopted else ""
        return f"unexplained: significant gap, but no effect of the library explains it{tried}{law_text}" + (
            "; no library effect has this signature" if laws else "")
    if verdict == "ambiguous":
        best = candidates.get(decision.best)
        head = best.effect.describe(best.fit.theta, best.fit.se) if best else text
        others = ", ".join(candidates[nm].effect.describe(candidates[nm].fit.theta, candidates[nm].fit.se)
                           for nm in decision.tied)
        return f"ambiguous: {head}; tied with {others}"
    if verdict == "partly explained":
        remain = next((r for r in reasons if "remains" in r), "a significant gap remains")
        return f"partly explained: {text}; {remain}{law_text}"
    if verdict == "prior edge":
        return f"{text}: closes the gap only at the edge of its range; " + "; ".join(reasons)
    return text


def _rows_frame(data: MeasuredData, y: np.ndarray, s: np.ndarray, sigma_known: bool, base_pred: np.ndarray,
                candidates: dict[str, Candidate], after_pred: np.ndarray | None,
                u_base: np.ndarray | None = None, u_after: np.ndarray | None = None) -> pd.DataFrame:
    """Per row: conditions, measured, u, base prediction (scales fitted) and z, each candidate's fit,
    the re-simulated prediction and z (z includes the fitted scales' uncertainty)."""
    obs = data.observations
    frame = obs[["label", "kind", "response", *data.conditions, "n"]].copy()
    frame["measured"] = y
    frame["u"] = s if sigma_known else np.nan
    frame["base"] = base_pred
    frame["residual_base"] = y - base_pred
    frame["z_base"] = (y - base_pred) / (s if u_base is None else u_base) if sigma_known else np.nan
    for nm, c in candidates.items():
        frame[f"fit_{nm}"] = c.fit.predictions
    if after_pred is not None:
        frame["after"] = after_pred
        frame["residual_after"] = y - after_pred
        frame["z_after"] = (y - after_pred) / (s if u_after is None else u_after) if sigma_known else np.nan
    return frame
