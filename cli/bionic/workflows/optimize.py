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
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping, Sequence

import numpy as np
import pandas as pd

from bionic import rsm
from bionic.errors import DataError, DesignError, StudyError
from bionic.report import rsm_plots
from bionic.files import atomic_write_text, json_plain, write_csv, write_json
from bionic.workflows import doe as doe_flow
from bionic.calibration import calibrated_study

if TYPE_CHECKING:  # pragma: no cover
    from bionic.kinds.base import RunKind
    from bionic.session import Session

OPTIMUM_JSON = "optimum.json"
CONFIRMATION_CSV = "confirmation.csv"
REPORT_TXT = "fit_report.txt"
CONFIRM_SEED_OFFSET = 10_000  # confirmation run i gets design.seed + 10000 + i: never a design seed
_UNIT_SUFFIXES = ("mm", "um", "m", "N", "Pa", "GPa", "MPa", "s", "Hz", "deg", "rad", "kg", "mg",
                  "N_per_m", "N_per_m3", "mm_per_s", "m_per_s", "h", "m3")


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


def unit_of(path: str) -> str:
    """The unit in a study field name: plate.bump_diameter_mm -> mm ('' if none)."""
    name = path.rsplit(".", 1)[-1]
    for suffix in sorted(_UNIT_SUFFIXES, key=len, reverse=True):
        if name.endswith("_" + suffix):
            return suffix.replace("_per_", "/")
    return ""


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


def csv_request(path: Path, factors: list[str], responses: list[str], goals: list[rsm.Goal],
                ranges: dict[str, tuple[float, float]] | None = None, **options: Any) -> OptimizeRequest:
    """An analysis of any CSV: rows with point_type 'baseline' are the reference, not data."""
    if not factors:
        raise StudyError("--factors: give the factor columns, e.g. --factors D,S")
    if not responses:
        raise StudyError("--response: give the response column, e.g. --response y")
    frame = doe_flow.read_results(path)
    data, base_rows = doe_flow.split_baseline(frame)
    baseline = _baseline_values(base_rows, responses)
    return OptimizeRequest(data, factors, responses, goals, ranges, baseline=baseline, source=str(path), **options)


def study_request(session: "Session", responses: list[str] | None = None, goals: list[rsm.Goal] | None = None,
                  data_path: Path | None = None, **options: Any) -> OptimizeRequest:
    """An analysis of a study's results.csv: factors, coding ranges, response and goal from the
    study's design section (the coded -1/+1 levels are the factors' low/high)."""
    design = session.study.design
    factors = doe_flow.design_factors(session.study)
    path = data_path or session.study_dir / doe_flow.RESULTS_CSV
    frame = doe_flow.read_results(path)
    data, base_rows = doe_flow.split_baseline(frame)
    responses = responses or [design.response]
    if goals is None:
        goals = [("target", float(design.target)) if design.goal == "target" else design.goal] * len(responses)
    ranges = {f.name: (f.low, f.high) for f in factors}
    units = {f.name: unit_of(f.path) for f in factors}
    options.setdefault("model", design.model)
    return OptimizeRequest(data, [f.name for f in factors], responses, goals, ranges,
                           baseline=_baseline_values(base_rows, responses), units=units, source=str(path), **options)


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

    @property
    def change_vs_baseline_percent(self) -> float | None:
        if self.baseline is None or self.baseline == 0:
            return None
        return 100.0 * (self.optimum.predicted - self.baseline) / abs(self.baseline)

    def payload(self) -> dict[str, Any]:
        return {"response": self.response, "model": self.surface.model, "model_note": self.model_note,
                "terms": self.surface.term_names, "statistics": self.surface.statistics(),
                "suggested_model": self.summary.suggested, "suggestion_reason": self.summary.reason,
                "optimum": self.optimum.to_dict(),
                "stationary_point": self.stationary.to_dict() if self.stationary else None,
                "stationary_note": self.stationary_note, "baseline": self.baseline,
                "change_vs_baseline_percent": self.change_vs_baseline_percent,
                "coefficients_coded": self.surface.coefficients_coded.to_dict(),
                "coefficients_natural": self.surface.coefficients_natural.to_dict(),
                "letters": self.surface.letters, "warnings": self.warnings,
                "files": {k: str(v) for k, v in self.files.items()}}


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
        change = (100.0 * (self.mean - self.baseline) / abs(self.baseline)
                  if self.baseline not in (None, 0) else None)
        return {"response": self.response, "runs": len(values), "values": values.tolist(),
                "mean": self.mean, "std": float(np.std(values, ddof=1)) if len(values) > 1 else None,
                "predicted": self.predicted, "interval_single_run": list(self.interval_single),
                "interval_mean_of_runs": list(self.interval_mean), "inside_single_interval": inside,
                "mean_inside_interval": bool(self.interval_mean[0] <= self.mean <= self.interval_mean[1]),
                "baseline": self.baseline, "change_vs_baseline_percent": change,
                "run_folders": self.table.loc[self.table["point_type"] == "confirmation", "run_folder"].tolist(),
                "file": str(self.file)}


@dataclass
class OptimizeReport:
    """Everything `bionic optimize` found and wrote."""

    request: OptimizeRequest
    analyses: list[ResponseAnalysis]
    desirability: rsm.DesirabilityOptimum | None
    files: dict[str, Path]
    out_dir: Path
    confirmation: Confirmation | None = None

    @property
    def primary(self) -> ResponseAnalysis:
        return self.analyses[0]

    def optimum_payload(self) -> dict[str, Any]:
        """The content of optimum.json (the issue's minimum keys first)."""
        first = self.primary
        if self.desirability is not None:
            d = self.desirability
            head = {"goal": "desirability", "x": d.x, "predicted": d.responses[first.response]["predicted"],
                    "interval": d.responses[first.response]["interval"], "on_edge": d.on_edge,
                    "desirability": d.desirability, "responses": d.responses, "edge": d.edge}
        else:
            opt = first.optimum
            head = {"goal": opt.goal, "x": opt.x, "predicted": opt.predicted, "interval": list(opt.interval),
                    "on_edge": opt.on_edge, "edge": opt.edge, "x_coded": opt.x_coded,
                    "confidence_interval": list(opt.confidence), "notes": opt.notes}
        head.update({"response": first.response, "model": first.surface.model, "source": self.request.source,
                     "baseline": first.baseline, "change_vs_baseline_percent": first.change_vs_baseline_percent,
                     "stationary_point": first.stationary.to_dict() if first.stationary else None,
                     "statistics": first.surface.statistics(), "warnings": first.warnings,
                     "analyses": [a.payload() for a in self.analyses],
                     "files": {k: str(v) for k, v in self.files.items()}})
        if self.confirmation is not None:
            head["confirmation"] = self.confirmation.payload()
        return head

    def payload(self) -> dict[str, Any]:
        """The --json object: headline numbers and the path of every output file."""
        first = self.primary
        stats = first.surface.statistics()
        out = {"response": first.response, "model": first.surface.model, "suggested_model": first.summary.suggested,
               "r2": stats["r2"], "adj_r2": stats["adj_r2"], "pred_r2": stats["pred_r2"],
               "adeq_precision": stats["adeq_precision"], "df_resid": stats["df_resid"],
               "optimum": self.optimum_payload()["x"], "predicted": first.optimum.predicted,
               "interval": list(first.optimum.interval), "on_edge": first.optimum.on_edge,
               "stationary_point": first.stationary.to_dict() if first.stationary else None,
               "baseline": first.baseline, "change_vs_baseline_percent": first.change_vs_baseline_percent,
               "warnings": first.warnings, "out_dir": str(self.out_dir),
               "files": {k: str(v) for k, v in self.files.items()}}
        for a in self.analyses[1:]:
            out.setdefault("other_responses", {})[a.response] = {"model": a.surface.model, "r2": a.surface.r2,
                                                                  "optimum": a.optimum.to_dict()}
        if self.desirability is not None:
            out["desirability"] = self.desirability.to_dict()
        if self.confirmation is not None:
            out["confirmation"] = self.confirmation.payload()
        return json_plain(out)


def _safe_name(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_-]", "_", name)[:60] or "response"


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
        warnings.append(f"the model is not significant (p = {model_p:.3g}): the factors do not explain "
                        f"{surface.response} beyond noise, so its optimum means little")
    if surface.r2 > 0.99 and surface.df_resid < 5:
        warnings.append(f"R^2 = {surface.r2:.4f} with only {surface.df_resid} residual df: a near-perfect "
                        f"fit of few points says little; judge the model by predicted R^2 "
                        f"({surface.pred_r2:.4f}) and the lack-of-fit test")
    if math.isfinite(surface.pred_r2) and surface.adj_r2 - surface.pred_r2 > 0.2:
        warnings.append(f"predicted R^2 ({surface.pred_r2:.4f}) is more than 0.2 below adjusted R^2 "
                        f"({surface.adj_r2:.4f}): the model may be over-fitted")
    lof = surface.lack_of_fit
    if lof.available and lof.p < 0.05:
        warnings.append(f"lack of fit is significant (p = {lof.p:.4g}): the model misses structure the "
                        f"replicates show")
    return warnings


def analyze(request: OptimizeRequest, out_dir: Path) -> OptimizeReport:
    """Fit, summarise, optimise and plot every response; write the tables, figures and optimum.json."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    if len(request.goals) != len(request.responses):
        raise StudyError(f"{len(request.responses)} responses but {len(request.goals)} goals")
    analyses: list[ResponseAnalysis] = []
    files: dict[str, Path] = {}
    multi = len(request.responses) > 1
    for response, goal in zip(request.responses, request.goals):
        prefix = f"{_safe_name(response)}_" if multi else ""
        summary = rsm.fit_summary(request.data, request.factors, response, request.ranges)
        model, note = _choose_model(summary, request.model)
        surface = rsm.fit_response_surface(request.data, request.factors, response, model, request.ranges)
        if request.backward:
            surface = surface.backward(request.alpha_out)
            note += f"; backward elimination (alpha out {request.alpha_out:g}) kept {', '.join(surface.term_names[1:])}"
        optimum = surface.optimize(goal)
        try:
            stationary, stationary_note = surface.stationary_point(), ""
        except DesignError as exc:
            stationary, stationary_note = None, str(exc)
        if stationary is not None and not stationary.inside_region:
            stationary_note = "the stationary point lies outside the design region"
        own: dict[str, Path] = {}
        own["fit_summary_sequential"] = write_csv(summary.sequential.reset_index(), out_dir / f"{prefix}fit_summary_sequential.csv")
        own["fit_summary_lack_of_fit"] = write_csv(summary.lack_of_fit.reset_index(), out_dir / f"{prefix}fit_summary_lack_of_fit.csv")
        own["fit_summary_models"] = write_csv(summary.statistics.reset_index(), out_dir / f"{prefix}fit_summary_models.csv")
        own["anova"] = write_csv(surface.anova().reset_index(), out_dir / f"{prefix}anova.csv")
        coef = surface.coefficient_table().rename_axis("term").reset_index()
        own["coefficients_coded"] = write_csv(coef, out_dir / f"{prefix}coefficients_coded.csv")
        natural = surface.coefficients_natural.rename("estimate").rename_axis("term").reset_index()
        own["coefficients_natural"] = write_csv(natural, out_dir / f"{prefix}coefficients_natural.csv")
        runs = surface.data.assign(predicted=surface.fitted, residual=surface.residuals,
                                   studentized_residual=surface.studentized_residuals, leverage=surface.leverage)
        own["diagnostics"] = write_csv(runs, out_dir / f"{prefix}diagnostics.csv")
        own["response_surface_png"] = rsm_plots.plot_surface(surface, out_dir / f"{prefix}response_surface.png",
                                                             optimum, units=request.units)
        own["predicted_vs_actual_png"] = rsm_plots.plot_predicted_vs_actual(surface, out_dir / f"{prefix}predicted_vs_actual.png")
        own["residuals_png"] = rsm_plots.plot_residuals(surface, out_dir / f"{prefix}residuals.png")
        files.update({f"{prefix}{k}": v for k, v in own.items()})
        analyses.append(ResponseAnalysis(response, summary, surface, optimum, stationary, stationary_note, note,
                                         _analysis_warnings(surface, summary), own, request.baseline.get(response)))
    desirability = None
    if multi:
        desirability = rsm.optimize_desirability([a.surface for a in analyses], request.goals)
    report = OptimizeReport(request, analyses, desirability, files, out_dir)
    files["optimum_json"] = out_dir / OPTIMUM_JSON
    files["report_txt"] = out_dir / REPORT_TXT
    write_outputs(report)
    return report


def write_outputs(report: OptimizeReport) -> None:
    """(Re)write optimum.json and the text report."""
    write_json(report.optimum_payload(), report.files["optimum_json"])
    atomic_write_text(report.files["report_txt"], render_text(report))


# --------------------------------------------------------------------------- confirmation
def confirm(session: "Session", report: OptimizeReport, runs: int, kind: "RunKind | None" = None) -> Confirmation:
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
        raise StudyError(f"--confirm: factor {missing[0]!r} is not a factor of the study's design "
                         f"({', '.join(sorted(names))}); confirmation runs need study fields")
    rows = []
    for i in range(1, runs + 1):
        row = {"run": i, "std_order": 0, "point_type": "confirmation", "plate_kind": "bumped",
               "seed": study.design.seed + CONFIRM_SEED_OFFSET + i}
        for f in factors:
            row[f.name] = float(x.get(f.name, (f.low + f.high) / 2))
        rows.append(row)
    rows.append({"run": runs + 1, "std_order": 0, "point_type": doe_flow.BASELINE, "plate_kind": "smooth",
                 "seed": study.design.seed, **{f.name: np.nan for f in factors}})
    table = pd.DataFrame(rows)
    base, _ = calibrated_study(study, session.study_dir)
    results = doe_flow.run_design(session.runner, table, doe_flow.design_kind(kind),
                                  lambda r: doe_flow.point_study(base, r, factors), label=f"confirm {study.name}")
    response = analysis.response
    if response not in results.columns:
        raise DataError(f"--confirm: the runs have no metric {response!r}")
    surface = analysis.surface
    single = surface.prediction_interval(x)[0]
    mean_pi = surface.prediction_interval(x, n_obs=runs)[0]
    base_rows = results[results["point_type"] == doe_flow.BASELINE]
    baseline = float(base_rows[response].iloc[0]) if len(base_rows) else analysis.baseline
    path = write_csv(results, report.out_dir / CONFIRMATION_CSV)
    confirmation = Confirmation(results, response, float(surface.predict(x)[0]), (float(single[0]), float(single[1])),
                                (float(mean_pi[0]), float(mean_pi[1])), baseline, path)
    report.confirmation = confirmation
    report.files["confirmation_csv"] = path
    write_outputs(report)
    return confirmation


# ------------------------------------------------------------------------------- printing
def _num(value: Any, p_value: bool = False) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return ""
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else ""
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        if p_value:
            return "< 0.0001" if value < 1e-4 else f"{value:.4f}"
        return f"{value:.6g}"
    return str(value)


def format_table(frame: pd.DataFrame, index_name: str = "Source") -> str:
    """A DataFrame as aligned text; p-value columns shown as Design-Expert does ('< 0.0001')."""
    headers = {"sum_sq": "Sum of squares", "df": "df", "mean_sq": "Mean square", "F": "F value", "p": "p-value",
               "note": "", "std_dev": "Std. dev.", "r2": "R²", "adj_r2": "Adj. R²", "pred_r2": "Pred. R²",
               "press": "PRESS", "adeq_precision": "Adeq. precision", "df_resid": "Resid. df",
               "aliased": "Aliased", "estimate": "Estimate", "std_error": "Std. error", "ci_low": "95% CI low",
               "ci_high": "95% CI high", "t": "t value", "vif": "VIF"}
    columns = [c for c in frame.columns if c != "aliased"]
    rows = [[index_name, *[headers.get(c, c) for c in columns]]]
    for idx, row in frame.iterrows():
        rows.append([str(idx), *[_num(row[c], p_value=(c == "p")) for c in columns]])
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    lines = []
    for n, r in enumerate(rows):
        cells = [r[0].ljust(widths[0])] + [c.rjust(w) if i < len(columns) - (columns[-1] == "note")
                                           else c.ljust(w) for i, (c, w) in enumerate(zip(r[1:], widths[1:]))]
        lines.append("  ".join(cells).rstrip())
        if n == 0:
            lines.append("-" * len(lines[0]))
    return "\n".join(lines)


def render_analysis(a: ResponseAnalysis) -> str:
    """One response's report, in Design-Expert's order."""
    s = a.surface
    factors = ", ".join(f"{letter} = {name} [{s.low[i]:g}, {s.high[i]:g}]"
                        for i, (letter, name) in enumerate(s.letters.items()))
    out = [f"Response {a.response}: {s.n_runs} runs; coded factors {factors} (low -> -1, high -> +1)", ""]
    out += ["Fit summary: sequential model sums of squares [Type I]", format_table(a.summary.sequential), ""]
    if not a.summary.lack_of_fit.empty:
        out += ["Lack-of-fit tests (pure error from replicated runs)", format_table(a.summary.lack_of_fit), ""]
    out += ["Model summary statistics", format_table(a.summary.statistics, "Model"), ""]
    out += [f"Suggested model: {a.summary.suggested or 'none'} ({a.summary.reason})", ""]
    out += [f"Chosen model: {s.model} - {a.model_note}", ""]
    out += [f"ANOVA for the {s.model} model [partial sums of squares, Type III]", format_table(s.anova()), ""]
    st = s.statistics()
    out += [f"Std. dev. {_num(st['std_dev'])}   Mean {_num(st['mean'])}   C.V. % {_num(st['cv_percent'])}   "
            f"R² {st['r2']:.4f}   Adj. R² {st['adj_r2']:.4f}   Pred. R² {_num(st['pred_r2'])}   "
            f"Adeq. precision {_num(st['adeq_precision'])}   Residual df {st['df_resid']}", ""]
    out += ["Coefficients in coded units", format_table(s.coefficient_table(), "Term"), ""]
    out += ["Final equation in coded units:", "  " + s.equation(), ""]
    out += ["Final equation in natural units:", "  " + s.equation(natural=True), ""]
    opt = a.optimum
    where = ", ".join(f"{k} = {v:.6g}" for k, v in opt.x.items())
    out += [f"Optimum ({opt.goal}) within the design region: {where}",
            f"  predicted {a.response} = {opt.predicted:.6g}; 95% prediction interval "
            f"[{opt.interval[0]:.6g}, {opt.interval[1]:.6g}]; 95% CI of the mean [{opt.confidence[0]:.6g}, "
            f"{opt.confidence[1]:.6g}]",
            f"  on the edge of the region: {'YES - ' + ', '.join(f'{k} at its {v} limit' for k, v in opt.edge.items()) if opt.on_edge else 'no'}"]
    for note in opt.notes:
        out.append(f"  note: {note}")
    if a.baseline is not None:
        out.append(f"  smooth plate (baseline) {a.response} = {a.baseline:.6g}; change at the optimum "
                   f"{a.change_vs_baseline_percent:+.1f} %")
    if a.stationary is not None:
        sp = a.stationary
        loc = ", ".join(f"{k} = {v:.6g}" for k, v in sp.x.items())
        eig = ", ".join(f"{e:.4g}" for e in sp.eigenvalues)
        out.append(f"Stationary point: {loc} -> {sp.predicted:.6g}, a {sp.kind} (eigenvalues {eig}); "
                   f"{'inside' if sp.inside_region else 'OUTSIDE'} the design region")
    elif a.stationary_note:
        out.append(f"Stationary point: {a.stationary_note}")
    for w in a.warnings:
        out.append(f"warning: {w}")
    return "\n".join(out)


def render_text(report: OptimizeReport) -> str:
    """The whole printed report (also written to fit_report.txt)."""
    parts = [render_analysis(a) for a in report.analyses]
    if report.desirability is not None:
        d = report.desirability
        loc = ", ".join(f"{k} = {v:.6g}" for k, v in d.x.items())
        lines = [f"Desirability optimum: {loc}; overall desirability {d.desirability:.4f}"]
        for name, info in d.responses.items():
            lines.append(f"  {name}: goal {info['goal']}, predicted {info['predicted']:.6g}, "
                         f"d = {info['desirability']:.4f}")
        if d.on_edge:
            lines.append("  warning: the desirability optimum lies on the edge of the design region")
        parts.append("\n".join(lines))
    if report.confirmation is not None:
        c = report.confirmation.payload()
        lines = [f"Confirmation at the optimum: {c['runs']} runs of {c['response']}: "
                 + ", ".join(f"{v:.6g}" for v in c["values"]),
                 f"  mean {c['mean']:.6g} vs predicted {c['predicted']:.6g}; 95% PI of one run "
                 f"[{c['interval_single_run'][0]:.6g}, {c['interval_single_run'][1]:.6g}] "
                 f"({sum(c['inside_single_interval'])} of {c['runs']} inside); 95% PI of the mean of {c['runs']} "
                 f"[{c['interval_mean_of_runs'][0]:.6g}, {c['interval_mean_of_runs'][1]:.6g}] "
                 f"({'inside' if c['mean_inside_interval'] else 'OUTSIDE'})"]
        if c["baseline"] is not None:
            lines.append(f"  smooth plate {c['baseline']:.6g}: change of the confirmed mean "
                         f"{c['change_vs_baseline_percent']:+.1f} %")
        parts.append("\n".join(lines))
    files = "\n".join(f"  {k}: {v}" for k, v in report.files.items())
    parts.append("Files:\n" + files)
    return "\n\n".join(parts) + "\n"
