"""`bionic optimize`: what Design-Expert gives for a response-surface study, from a results table.

For each response: the fit summary of the candidate models (sequential SS, lack of fit, model
statistics, suggestion), the chosen model's ANOVA and coefficients (coded and natural), optional
backward elimination, the optimum within the design region (edge warning, prediction interval),
the stationary point and its type, figures, and for several responses the desirability optimum.
`--confirm N` runs N simulations at the optimum through the design machinery and compares them
with the prediction interval and with the smooth plate.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
import pandas as pd

from bionic import rsm
from bionic.calibration import calibrated_study
from bionic.errors import DataError, DesignError, StudyError
from bionic.files import atomic_write_text, json_plain, stored_paths, write_csv, write_json
from bionic.metrics.mechanisms.registry import curve_columns, height_left_columns, study_columns
from bionic.report import optimize_tables, rsm_plots
from bionic.report.optimize_tables import render_text
from bionic.study_files import CONFIRMATION_CSV, FIT_REPORT_TXT, OPTIMUM_JSON, RESPONSES_DIR, response_dir  # noqa: F401 - this flow's file names, re-exported
from bionic.study_files import safe_name as _safe_name
from bionic.units import unit_of  # noqa: F401 - re-exported: callers use optimize.unit_of
from bionic.workflows import doe as doe_flow
from bionic.workflows.next_region import NextRegionFile, write_next_region

if TYPE_CHECKING:  # pragma: no cover
    from bionic.kinds.base import RunKind
    from bionic.session import Session
    from bionic.study import Study

#: this flow's files (names in bionic.study_files; the wear response's analysis under RESPONSES_DIR)
REPORT_TXT = FIT_REPORT_TXT
CONFIRM_SEED_OFFSET = 10_000  # confirmation run i gets design.seed + 10000 + i: never a design seed
FLAT_POLICIES = ("refuse", "report")  # a response within its replicate scatter: stop, or analyse and flag


# ------------------------------------------------------------------------------- inputs
@dataclass
class OptimizeRequest:
    """The data and choices of one analysis."""

    data: pd.DataFrame
    factors: list[str]
    responses: list[str]
    goals: list[rsm.Goal]
    ranges: dict[str, tuple[float, float]] | None = None
    model: str = "auto"
    backward: bool = False
    alpha_out: float = 0.1
    baseline: dict[str, float] = field(default_factory=dict)
    units: dict[str, str] = field(default_factory=dict)
    source: str = ""
    on_flat: str = "report"


def parse_list(text: str | None, what: str) -> list[str]:
    """'a,b' -> ['a', 'b'] (blank items refused)."""
    if text is None:
        return []
    items = [t.strip() for t in text.split(",")]
    if not items or any(not t for t in items):
        raise StudyError(f"{what} = {text!r}: give comma-separated names, e.g. a,b")
    return items


def parse_goals(goal: str, target: float | None, count: int) -> list[rsm.Goal]:
    """--goal min|max|target[:V] (comma-separated per response) and --target V."""
    parts = [g.strip() for g in goal.split(",")] if goal else ["min"]
    if len(parts) == 1 and count > 1:
        parts = parts * count
    if len(parts) != count:
        raise StudyError(f"--goal {goal!r}: give one goal or one per response ({count})")
    goals: list[rsm.Goal] = []
    for part in parts:
        if part == "target":
            if target is None:
                raise StudyError("--goal target: give the value with --target VALUE or --goal target:VALUE")
            goals.append(("target", float(target)))
        else:
            try:
                kind, value = rsm.parse_goal(part)
                goals.append(kind if value is None else (kind, value))
            except DesignError as exc:
                raise StudyError(f"--goal: {exc}") from None
    return goals


def parse_ranges(items: Sequence[str] | None) -> dict[str, tuple[float, float]] | None:
    """--range NAME=LOW:HIGH (repeatable) -> {NAME: (LOW, HIGH)}."""
    if not items:
        return None
    out: dict[str, tuple[float, float]] = {}
    for item in items:
        match = re.fullmatch(r"\s*([^=]+?)\s*=\s*([^:]+):(.+)", item)
        if not match:
            raise StudyError(f"--range {item!r}: expected NAME=LOW:HIGH, e.g. D=2:4")
        try:
            low, high = float(match.group(2)), float(match.group(3))
        except ValueError:
            raise StudyError(f"--range {item!r}: LOW and HIGH must be numbers") from None
        if not (math.isfinite(low) and math.isfinite(high) and low < high):
            raise StudyError(f"--range {item!r}: LOW must be below HIGH")
        out[match.group(1)] = (low, high)
    return out


def csv_request(
    path: Path,
    factors: list[str],
    responses: list[str],
    goals: list[rsm.Goal],
    ranges: dict[str, tuple[float, float]] | None = None,
    **options: Any,
) -> OptimizeRequest:
    """An analysis of any CSV: rows with point_type 'baseline' are the reference, not data."""
    if not factors:
        raise StudyError("--factors: give the factor columns, e.g. --factors D,S")
    if not responses:
        raise StudyError("--response: give the response column, e.g. --response y")
    frame = doe_flow.read_results(path)
    data, base_rows = doe_flow.split_baseline(frame)
    baseline = _baseline_values(base_rows, responses)
    return OptimizeRequest(data, factors, responses, goals, ranges, baseline=baseline, source=str(path), **options)


def study_request(
    session: Session,
    responses: list[str] | None = None,
    goals: list[rsm.Goal] | None = None,
    data_path: Path | None = None,
    **options: Any,
) -> OptimizeRequest:
    """An analysis of a study's results.csv: factors, coding ranges, response and goal from the
    study's design section (the coded -1/+1 levels are the factors' low/high)."""
    design = session.study.design
    factors = doe_flow.design_factors(session.study)
    path = data_path or session.study_dir / doe_flow.RESULTS_CSV
    frame = doe_flow.read_results(path)
    data, base_rows = doe_flow.split_baseline(frame)
    responses = responses or [design.response]
    if goals is None:
        if design.goal != "target":
            goals = [design.goal] * len(responses)
        elif design.target is None:  # the design section's validator already refuses this
            raise StudyError("design.target: goal 'target' needs a target value")
        else:
            goals = [("target", float(design.target))] * len(responses)
    ranges = {f.name: (f.low, f.high) for f in factors}
    units = {f.name: unit_of(f.path) for f in factors}
    options.setdefault("model", design.model)
    return OptimizeRequest(
        data,
        [f.name for f in factors],
        responses,
        goals,
        ranges,
        baseline=_baseline_values(base_rows, responses),
        units=units,
        source=str(path),
        **options,
    )


def study_out_dir(session: Session, responses: Sequence[str]) -> Path:
    """The output folder of a study analysis: the study folder for the design response (and for
    several responses, the desirability optimum), `responses/<name>/` for any other single one."""
    if len(responses) == 1 and responses[0] != session.study.design.response:
        return response_dir(session.study_dir, responses[0])
    return Path(session.study_dir)


def wear_analysis(session: Session, confirm_runs: int = 0) -> OptimizeReport | None:
    """The study's wear response (design.wear_response, goal min) analysed into its own folder,
    with `confirm_runs` confirmation runs at its optimum; None when the study switches it off."""
    response = session.study.design.wear_response
    if response == "none":
        return None
    request = study_request(session, [response], ["min"])
    if response not in request.data.columns:
        raise DataError(
            f"design.wear_response = {response!r}: not a column of {request.source} "
            + (
                "(it needs its mechanism in wear.mechanisms)"
                if response in study_columns()
                else "(results of an older bionic: rerun bionic doe)"
            )
        )
    report = analyze(request, response_dir(session.study_dir, response), study=session.study)
    if confirm_runs:
        confirm(session, report, confirm_runs)
    return report


def _baseline_values(rows: pd.DataFrame, responses: Sequence[str]) -> dict[str, float]:
    out: dict[str, float] = {}
    for r in responses:
        if r in rows.columns and len(rows):
            value = doe_flow.finite_or_none(rows[r].iloc[0])
            if value is not None:
                out[r] = value
    return out


# ------------------------------------------------------------------------------ analysis
@dataclass
class ResponseAnalysis:
    """The analysis of one response."""

    response: str
    summary: rsm.FitSummary
    surface: rsm.ResponseSurface
    optimum: rsm.Optimum
    stationary: rsm.StationaryPoint | None
    stationary_note: str
    model_note: str
    warnings: list[str]
    files: dict[str, Path]
    baseline: float | None
    signal: rsm.ResponseSignal | None = None

    @property
    def change_vs_baseline_percent(self) -> float | None:
        if self.baseline is None or self.baseline == 0:
            return None
        return 100.0 * (self.optimum.predicted - self.baseline) / abs(self.baseline)

    def payload(self) -> dict[str, Any]:
        return {
            "response": self.response,
            "model": self.surface.model,
            "model_note": self.model_note,
            "terms": self.surface.term_names,
            "statistics": self.surface.statistics(),
            "suggested_model": self.summary.suggested,
            "suggestion_reason": self.summary.reason,
            "optimum": self.optimum.to_dict(),
            "stationary_point": self.stationary.to_dict() if self.stationary else None,
            "stationary_note": self.stationary_note,
            "baseline": self.baseline,
            "change_vs_baseline_percent": self.change_vs_baseline_percent,
            "coefficients_coded": self.surface.coefficients_coded.to_dict(),
            "coefficients_natural": self.surface.coefficients_natural.to_dict(),
            "letters": self.surface.letters,
            "warnings": self.warnings,
            "signal": self.signal.to_dict() if self.signal else None,
            "files": {k: str(v) for k, v in self.files.items()},
        }


@dataclass
class Confirmation:
    """Confirmation runs at the optimum against the prediction."""

    table: pd.DataFrame
    response: str
    predicted: float
    interval_single: tuple[float, float]
    interval_mean: tuple[float, float]
    baseline: float | None
    file: Path

    @property
    def values(self) -> np.ndarray:
        return self.table.loc[self.table["point_type"] == "confirmation", self.response].to_numpy(dtype=float)

    @property
    def mean(self) -> float:
        return float(np.mean(self.values))

    def payload(self) -> dict[str, Any]:
        values = self.values
        inside = [bool(self.interval_single[0] <= v <= self.interval_single[1]) for v in values]
        change = 100.0 * (self.mean - self.baseline) / abs(self.baseline) if self.baseline not in (None, 0) else None
        return {
            "response": self.response,
            "runs": len(values),
            "values": values.tolist(),
            "mean": self.mean,
            "std": float(np.std(values, ddof=1)) if len(values) > 1 else None,
            "predicted": self.predicted,
            "interval_single_run": list(self.interval_single),
            "interval_mean_of_runs": list(self.interval_mean),
            "inside_single_interval": inside,
            "mean_inside_interval": bool(self.interval_mean[0] <= self.mean <= self.interval_mean[1]),
            "baseline": self.baseline,
            "change_vs_baseline_percent": change,
            "run_folders": self.table.loc[self.table["point_type"] == "confirmation", "run_folder"].tolist(),
            "file": str(self.file),
        }


@dataclass
class OptimizeReport:
    """Everything `bionic optimize` found and wrote."""

    request: OptimizeRequest
    analyses: list[ResponseAnalysis]
    desirability: rsm.DesirabilityOptimum | None
    files: dict[str, Path]
    out_dir: Path
    confirmation: Confirmation | None = None
    next_region: NextRegionFile | None = None

    @property
    def primary(self) -> ResponseAnalysis:
        return self.analyses[0]

    @property
    def next_region_lines(self) -> list[str]:
        """The printed lines of the next design region (an optimum on the edge), none otherwise."""
        if self.next_region is None:
            return []
        return [
            "Next design region (the optimum is on the edge of this one):",
            *(f"  {m.describe()}" for m in self.next_region.region.moves),
            f"  run it with: bionic study {self.next_region.path}",
        ]

    @property
    def flat_responses(self) -> list[str]:
        """Responses analysed although their spread is within their replicate scatter."""
        return [a.response for a in self.analyses if a.signal is not None and a.signal.flat]

    def optimum_payload(self) -> dict[str, Any]:
        """The content of optimum.json (the headline keys first)."""
        first = self.primary
        if self.desirability is not None:
            d = self.desirability
            head = {
                "goal": "desirability",
                "x": d.x,
                "predicted": d.responses[first.response]["predicted"],
                "interval": d.responses[first.response]["interval"],
                "on_edge": d.on_edge,
                "desirability": d.desirability,
                "responses": d.responses,
                "edge": d.edge,
            }
        else:
            opt = first.optimum
            head = {
                "goal": opt.goal,
                "x": opt.x,
                "predicted": opt.predicted,
                "interval": list(opt.interval),
                "on_edge": opt.on_edge,
                "edge": opt.edge,
                "x_coded": opt.x_coded,
                "confidence_interval": list(opt.confidence),
                "notes": opt.notes,
            }
        head.update(
            {
                "response": first.response,
                "model": first.surface.model,
                "source": self.request.source,
                "baseline": first.baseline,
                "change_vs_baseline_percent": first.change_vs_baseline_percent,
                "stationary_point": first.stationary.to_dict() if first.stationary else None,
                "statistics": first.surface.statistics(),
                "warnings": first.warnings,
                "flat_responses": self.flat_responses,
                "analyses": [a.payload() for a in self.analyses],
                "files": {k: str(v) for k, v in self.files.items()},
            }
        )
        if self.confirmation is not None:
            head["confirmation"] = self.confirmation.payload()
        return head

    def payload(self) -> dict[str, Any]:
        """The --json object: headline numbers and the path of every output file."""
        first = self.primary
        stats = first.surface.statistics()
        out = {
            "response": first.response,
            "model": first.surface.model,
            "suggested_model": first.summary.suggested,
            "r2": stats["r2"],
            "adj_r2": stats["adj_r2"],
            "pred_r2": stats["pred_r2"],
            "adeq_precision": stats["adeq_precision"],
            "df_resid": stats["df_resid"],
            "optimum": self.optimum_payload()["x"],
            "predicted": first.optimum.predicted,
            "interval": list(first.optimum.interval),
            "on_edge": first.optimum.on_edge,
            "stationary_point": first.stationary.to_dict() if first.stationary else None,
            "baseline": first.baseline,
            "change_vs_baseline_percent": first.change_vs_baseline_percent,
            "warnings": first.warnings,
            "flat_responses": self.flat_responses,
            "signal": first.signal.to_dict() if first.signal else None,
            "out_dir": str(self.out_dir),
            "files": {k: str(v) for k, v in self.files.items()},
        }
        for a in self.analyses[1:]:
            out.setdefault("other_responses", {})[a.response] = {
                "model": a.surface.model,
                "r2": a.surface.r2,
                "optimum": a.optimum.to_dict(),
            }
        if self.desirability is not None:
            out["desirability"] = self.desirability.to_dict()
        if self.confirmation is not None:
            out["confirmation"] = self.confirmation.payload()
        return json_plain(out)


def _choose_model(summary: rsm.FitSummary, requested: str) -> tuple[str, str]:
    if requested == "auto":
        if not summary.suggested:
            raise DesignError(f"no model can be suggested: {summary.reason}")
        return summary.suggested, f"suggested by the fit summary: {summary.reason}"
    if requested not in rsm.MODELS:
        raise StudyError(f"--model {requested!r}: allowed are auto, {', '.join(rsm.MODELS)}")
    note = f"chosen by the user (the fit summary suggests {summary.suggested or 'none'})"
    return requested, note


def _analysis_warnings(surface: rsm.ResponseSurface, summary: rsm.FitSummary) -> list[str]:
    warnings = list(dict.fromkeys([*summary.warnings, *surface.warnings]))
    model_p = float(surface.result.f_pvalue)
    if math.isfinite(model_p) and model_p > 0.05:
        warnings.append(
            f"the model is not significant (p = {model_p:.3g}): the factors do not explain "
            f"{surface.response} beyond noise, so its optimum means little"
        )
    if surface.r2 > 0.99 and surface.df_resid < 5:
        warnings.append(
            f"R^2 = {surface.r2:.4f} with only {surface.df_resid} residual df: a near-perfect "
            f"fit of few points says little; judge the model by predicted R^2 "
            f"({surface.pred_r2:.4f}) and the lack-of-fit test"
        )
    if math.isfinite(surface.pred_r2) and surface.adj_r2 - surface.pred_r2 > 0.2:
        warnings.append(
            f"predicted R^2 ({surface.pred_r2:.4f}) is more than 0.2 below adjusted R^2 "
            f"({surface.adj_r2:.4f}): the model may be over-fitted"
        )
    lof = surface.lack_of_fit
    if lof.available and lof.p < 0.05:
        warnings.append(f"lack of fit is significant (p = {lof.p:.4g}): the model misses structure the replicates show")
    return warnings


def analyze(request: OptimizeRequest, out_dir: Path, study: Study | None = None) -> OptimizeReport:
    """Fit, summarise, optimise and plot every response; write the tables, figures and optimum.json.

    `study`: the study whose own design the data are (a study's analysis, not `--data` with
    `--factors`): an optimum on the edge of its region gets the shifted region proposed
    (`propose_next_region`) before optimum.json and the text report are written, so each is
    written once, atomically, already listing it.

    Every response is fitted and judged against its replicate scatter before anything is
    written: with `request.on_flat == "refuse"` a flat response stops the analysis (DesignError
    naming the numbers and the responses that move); with "report" it is analysed and flagged.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    if len(request.goals) != len(request.responses):
        raise StudyError(f"{len(request.responses)} responses but {len(request.goals)} goals")
    if request.on_flat not in FLAT_POLICIES:
        raise StudyError(f"on_flat = {request.on_flat!r}: allowed are {', '.join(FLAT_POLICIES)}")
    fits = [_fit(request, response) for response in request.responses]
    flat = [fit.signal for fit in fits if fit.signal.flat]
    if flat and request.on_flat == "refuse":
        raise DesignError(flat_refusal(flat, moving_responses(request)))
    multi = len(request.responses) > 1
    analyses: list[ResponseAnalysis] = []
    files: dict[str, Path] = {}
    for fit, goal in zip(fits, request.goals):
        prefix = f"{_safe_name(fit.surface.response)}_" if multi else ""
        analysis = _optimise(request, fit, goal, out_dir, prefix)
        files.update({f"{prefix}{k}": v for k, v in analysis.files.items()})
        analyses.append(analysis)
    desirability = None
    if multi:
        desirability = rsm.optimize_desirability([a.surface for a in analyses], request.goals)
    report = OptimizeReport(request, analyses, desirability, files, out_dir)
    files["optimum_json"] = out_dir / OPTIMUM_JSON
    files["report_txt"] = out_dir / REPORT_TXT
    if study is not None:
        propose_next_region(study, report)
    write_outputs(report)
    return report


class Fitted(NamedTuple):
    """One response fitted: the fit summary, the chosen (and optionally reduced) surface, why that
    model, and the response's spread against its replicate scatter."""

    summary: rsm.FitSummary
    surface: rsm.ResponseSurface
    model_note: str
    signal: rsm.ResponseSignal


def _fit(request: OptimizeRequest, response: str) -> Fitted:
    """Fit one response; every refusal of bad data happens here, before anything is written."""
    summary = rsm.fit_summary(request.data, request.factors, response, request.ranges)
    model, note = _choose_model(summary, request.model)
    surface = rsm.fit_response_surface(request.data, request.factors, response, model, request.ranges)
    if request.backward:
        surface = surface.backward(request.alpha_out)
        note += f"; backward elimination (alpha out {request.alpha_out:g}) kept {', '.join(surface.term_names[1:])}"
    return Fitted(summary, surface, note, rsm.response_signal(request.data, request.factors, response))


def _optimise(request: OptimizeRequest, fit: Fitted, goal: rsm.Goal, out_dir: Path, prefix: str) -> ResponseAnalysis:
    """Optimum and stationary point of one fitted response; its tables and figures written."""
    summary, surface, note, signal = fit
    optimum = surface.optimize(goal)
    try:
        stationary, stationary_note = surface.stationary_point(), ""
    except DesignError as exc:
        stationary, stationary_note = None, str(exc)
    if stationary is not None and not stationary.inside_region:
        stationary_note = "the stationary point lies outside the design region"
    own = {
        name: write_csv(frame, out_dir / f"{prefix}{name}.csv")
        for name, frame in optimize_tables.fit_tables(summary, surface).items()
    }
    own["response_surface_png"] = rsm_plots.plot_surface(
        surface, out_dir / f"{prefix}response_surface.png", optimum, units=request.units
    )
    own["predicted_vs_actual_png"] = rsm_plots.plot_predicted_vs_actual(
        surface, out_dir / f"{prefix}predicted_vs_actual.png"
    )
    own["residuals_png"] = rsm_plots.plot_residuals(surface, out_dir / f"{prefix}residuals.png")
    warnings = _analysis_warnings(surface, summary)
    if signal.flat:
        warnings.insert(0, flat_warning(signal, moving_responses(request)))
    return ResponseAnalysis(
        surface.response,
        summary,
        surface,
        optimum,
        stationary,
        stationary_note,
        note,
        warnings,
        own,
        request.baseline.get(surface.response),
        signal,
    )


# ------------------------------------------------------------------------- flat responses
def moving_responses(request: OptimizeRequest) -> list[rsm.ResponseSignal]:
    """The other columns of the results that move beyond their replicate scatter, best first."""
    exclude = [
        *doe_flow.META_COLUMNS,
        *request.responses,
        *(f"coded_{f}" for f in request.factors),
        *curve_columns(),
        *height_left_columns(),
    ]  # a mechanism's parameter scan is not a response of its own
    return rsm.moving_responses(request.data, request.factors, exclude)


def _moving_text(moving: Sequence[rsm.ResponseSignal], count: int = 5) -> str:
    if not moving:
        return "no other column of the results moves beyond its scatter"
    measure = "signal/noise" if moving[0].has_scatter else "relative spread"
    items = [
        f"{s.response} ({s.signal_to_noise:.3g})"
        if s.has_scatter
        else f"{s.response} ({100 * s.relative_spread:.2g} %)"
        for s in moving[:count]
    ]
    return f"responses that move ({measure}): " + ", ".join(items)


def flat_refusal(flat: Sequence[rsm.ResponseSignal], moving: Sequence[rsm.ResponseSignal]) -> str:
    """The one-line refusal: which response is flat, the numbers, what moves, how to go on."""
    first = flat[0]
    also = f" (also flat: {', '.join(s.response for s in flat[1:])})" if len(flat) > 1 else ""
    return (
        f"response {first.response} is flat{also}: {first.describe()}, so its optimum would be noise; "
        f"{_moving_text(moving)}; choose one with --response NAME, or give --allow-flat to optimise "
        f"{first.response} anyway"
    )


def flat_warning(signal: rsm.ResponseSignal, moving: Sequence[rsm.ResponseSignal]) -> str:
    """The warning an analysis of a flat response carries at the top of its warnings."""
    return (
        f"{signal.response} is flat: {signal.describe()}; the optimum below is noise, not an effect of "
        f"the factors; {_moving_text(moving)}"
    )


def _role(study: Study, response: str) -> str:
    """What an optimum is of, in a word for the progress line: force (design.response), wear
    (design.wear_response), else the response's name."""
    if response == study.design.response:
        return "force"
    return "wear" if response == study.design.wear_response else response


def write_outputs(report: OptimizeReport) -> None:
    """(Re)write optimum.json and the text report."""
    write_json(stored_paths(report.optimum_payload(), report.out_dir), report.files["optimum_json"])
    atomic_write_text(report.files["report_txt"], render_text(report))


def propose_next_region(study: Study, report: OptimizeReport) -> None:
    """An optimum on the edge of the design region: write the shifted region as a study file
    beside optimum.json (workflows/next_region.py) and name it in the report, so the outputs
    `write_outputs` writes next (`analyze(..., study=...)`) list it."""
    found = write_next_region(study, report.optimum_payload(), report.out_dir)
    if found is None:
        return
    report.next_region = found
    report.files["next_region_yaml"] = found.path


# --------------------------------------------------------------------------- confirmation
def confirm(session: Session, report: OptimizeReport, runs: int, kind: RunKind | None = None) -> Confirmation:
    """Run `runs` simulations at the optimum (seeds design.seed + 10000 + i) and the smooth
    baseline, through the same design machinery; compare with the prediction intervals."""
    if isinstance(runs, bool) or not isinstance(runs, int) or not 1 <= runs <= 50:
        raise StudyError(f"--confirm {runs!r}: give 1 to 50 confirmation runs")
    study = session.study
    factors = doe_flow.design_factors(study)
    names = {f.name for f in factors}
    analysis = report.primary
    x = report.desirability.x if report.desirability is not None else analysis.optimum.x
    missing = [k for k in x if k not in names]
    if missing:
        raise StudyError(
            f"--confirm: factor {missing[0]!r} is not a factor of the study's design "
            f"({', '.join(sorted(names))}); confirmation runs need study fields"
        )
    rows = []
    for i in range(1, runs + 1):
        row = {
            "run": i,
            "std_order": 0,
            "point_type": "confirmation",
            "plate_kind": "bumped",
            "seed": study.design.seed + CONFIRM_SEED_OFFSET + i,
        }
        for f in factors:
            row[f.name] = float(x.get(f.name, (f.low + f.high) / 2))
        rows.append(row)
    rows.append(
        {
            "run": runs + 1,
            "std_order": 0,
            "point_type": doe_flow.BASELINE,
            "plate_kind": "smooth",
            "seed": study.design.seed,
            **{f.name: np.nan for f in factors},
        }
    )
    table = pd.DataFrame(rows)
    base, _ = calibrated_study(study, session.study_dir)
    results = doe_flow.run_design(
        session.runner,
        table,
        doe_flow.design_kind(kind),
        lambda r: doe_flow.point_study(base, r, factors),
        label=f"confirm {_role(study, analysis.response)} optimum",
    )
    response = analysis.response
    if response not in results.columns:
        raise DataError(f"--confirm: the runs have no metric {response!r}")
    surface = analysis.surface
    single = surface.prediction_interval(x)[0]
    mean_pi = surface.prediction_interval(x, n_obs=runs)[0]
    base_rows = results[results["point_type"] == doe_flow.BASELINE]
    baseline = float(base_rows[response].iloc[0]) if len(base_rows) else analysis.baseline
    path = write_csv(results, report.out_dir / CONFIRMATION_CSV)
    confirmation = Confirmation(
        results,
        response,
        float(surface.predict(x)[0]),
        (float(single[0]), float(single[1])),
        (float(mean_pi[0]), float(mean_pi[1])),
        baseline,
        path,
    )
    report.confirmation = confirmation
    report.files["confirmation_csv"] = path
    write_outputs(report)
    return confirmation
