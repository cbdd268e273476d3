"""Tables and text of a response-surface analysis (`bionic optimize`): the CSV-ready tables of
one response and the Design-Expert-ordered text report.

Read-only: this module shapes and renders what the optimize workflow computed; writing files
is the workflow's.  The analysis objects are described by the protocols below (the workflow's
`ResponseAnalysis` and `OptimizeReport` satisfy them), so the report room never imports the
workflows.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import pandas as pd

from bionic.rsm import DesirabilityOptimum, FitSummary, Optimum, ResponseSignal, ResponseSurface, StationaryPoint

HEADERS = {
    "sum_sq": "Sum of squares",
    "df": "df",
    "mean_sq": "Mean square",
    "F": "F value",
    "p": "p-value",
    "note": "",
    "std_dev": "Std. dev.",
    "r2": "R²",
    "adj_r2": "Adj. R²",
    "pred_r2": "Pred. R²",
    "press": "PRESS",
    "adeq_precision": "Adeq. precision",
    "df_resid": "Resid. df",
    "aliased": "Aliased",
    "estimate": "Estimate",
    "std_error": "Std. error",
    "ci_low": "95% CI low",
    "ci_high": "95% CI high",
    "t": "t value",
    "vif": "VIF",
}


class Analysis(Protocol):
    """One response's analysis, as the optimize workflow holds it."""

    response: str
    summary: FitSummary
    surface: ResponseSurface
    optimum: Optimum
    stationary: StationaryPoint | None
    stationary_note: str
    model_note: str
    warnings: list[str]
    baseline: float | None
    signal: ResponseSignal | None

    @property
    def change_vs_baseline_percent(self) -> float | None: ...


class Confirmed(Protocol):
    def payload(self) -> dict[str, Any]: ...


class Report(Protocol):
    """The optimize workflow's report, as the text rendering reads it (read-only properties, so a
    dataclass with narrower field types, e.g. a list of its own analyses, conforms)."""

    @property
    def analyses(self) -> Sequence[Analysis]: ...

    @property
    def desirability(self) -> DesirabilityOptimum | None: ...

    @property
    def confirmation(self) -> Confirmed | None: ...

    @property
    def files(self) -> Mapping[str, Path]: ...

    @property
    def next_region_lines(self) -> Sequence[str]: ...


# ------------------------------------------------------------------------------- tables
def fit_tables(summary: FitSummary, surface: ResponseSurface) -> dict[str, pd.DataFrame]:
    """The tables of one response as flat frames, keyed by their file stem."""
    coded = surface.coefficient_table().rename_axis("term").reset_index()
    natural = surface.coefficients_natural.rename("estimate").rename_axis("term").reset_index()
    runs = surface.data.assign(
        predicted=surface.fitted,
        residual=surface.residuals,
        studentized_residual=surface.studentized_residuals,
        leverage=surface.leverage,
    )
    return {
        "fit_summary_sequential": summary.sequential.reset_index(),
        "fit_summary_lack_of_fit": summary.lack_of_fit.reset_index(),
        "fit_summary_models": summary.statistics.reset_index(),
        "anova": surface.anova().reset_index(),
        "coefficients_coded": coded,
        "coefficients_natural": natural,
        "diagnostics": runs,
    }


def format_number(value: Any, p_value: bool = False) -> str:
    """A cell as Design-Expert prints it: 6 significant digits, p-values '< 0.0001', blanks for nan."""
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
    columns = [c for c in frame.columns if c != "aliased"]
    rows = [[index_name, *[HEADERS.get(c, c) for c in columns]]]
    for idx, row in frame.iterrows():
        rows.append([str(idx), *[format_number(row[c], p_value=(c == "p")) for c in columns]])
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    numeric = len(columns) - (columns[-1] == "note")  # the note column is text: left-aligned
    lines = []
    for n, r in enumerate(rows):
        cells = [r[0].ljust(widths[0])] + [
            c.rjust(w) if i < numeric else c.ljust(w) for i, (c, w) in enumerate(zip(r[1:], widths[1:]))
        ]
        lines.append("  ".join(cells).rstrip())
        if n == 0:
            lines.append("-" * len(lines[0]))
    return "\n".join(lines)


# ------------------------------------------------------------------------------- text
def render_fit(a: Analysis) -> list[str]:
    """Fit summary, chosen model, ANOVA, statistics, coefficients and equations."""
    s = a.surface
    factors = ", ".join(
        f"{letter} = {name} [{s.low[i]:g}, {s.high[i]:g}]" for i, (letter, name) in enumerate(s.letters.items())
    )
    out = [f"Response {a.response}: {s.n_runs} runs; coded factors {factors} (low -> -1, high -> +1)", ""]
    out += ["Fit summary: sequential model sums of squares [Type I]", format_table(a.summary.sequential), ""]
    if not a.summary.lack_of_fit.empty:
        out += ["Lack-of-fit tests (pure error from replicated runs)", format_table(a.summary.lack_of_fit), ""]
    out += ["Model summary statistics", format_table(a.summary.statistics, "Model"), ""]
    out += [f"Suggested model: {a.summary.suggested or 'none'} ({a.summary.reason})", ""]
    out += [f"Chosen model: {s.model} - {a.model_note}", ""]
    out += [f"ANOVA for the {s.model} model [partial sums of squares, Type III]", format_table(s.anova()), ""]
    st = s.statistics()
    num = format_number
    out += [
        f"Std. dev. {num(st['std_dev'])}   Mean {num(st['mean'])}   C.V. % {num(st['cv_percent'])}   "
        f"R² {st['r2']:.4f}   Adj. R² {st['adj_r2']:.4f}   Pred. R² {num(st['pred_r2'])}   "
        f"Adeq. precision {num(st['adeq_precision'])}   Residual df {st['df_resid']}",
        "",
    ]
    out += ["Coefficients in coded units", format_table(s.coefficient_table(), "Term"), ""]
    out += ["Final equation in coded units:", "  " + s.equation(), ""]
    out += ["Final equation in natural units:", "  " + s.equation(natural=True), ""]
    return out


def render_optimum(a: Analysis) -> list[str]:
    """The optimum with its intervals, edge flags, notes, baseline change and the stationary point."""
    opt = a.optimum
    where = ", ".join(f"{k} = {v:.6g}" for k, v in opt.x.items())
    edge = "YES - " + ", ".join(f"{k} at its {v} limit" for k, v in opt.edge.items()) if opt.on_edge else "no"
    out = [
        f"Optimum ({opt.goal}) within the design region: {where}",
        f"  predicted {a.response} = {opt.predicted:.6g}; 95% prediction interval "
        f"[{opt.interval[0]:.6g}, {opt.interval[1]:.6g}]; 95% CI of the mean [{opt.confidence[0]:.6g}, "
        f"{opt.confidence[1]:.6g}]",
        f"  on the edge of the region: {edge}",
    ]
    out += [f"  note: {note}" for note in opt.notes]
    if a.baseline is not None:
        out.append(
            f"  smooth plate (baseline) {a.response} = {a.baseline:.6g}; change at the optimum "
            f"{a.change_vs_baseline_percent:+.1f} %"
        )
    if a.stationary is not None:
        sp = a.stationary
        loc = ", ".join(f"{k} = {v:.6g}" for k, v in sp.x.items())
        eig = ", ".join(f"{e:.4g}" for e in sp.eigenvalues)
        out.append(
            f"Stationary point: {loc} -> {sp.predicted:.6g}, a {sp.kind} (eigenvalues {eig}); "
            f"{'inside' if sp.inside_region else 'OUTSIDE'} the design region"
        )
    elif a.stationary_note:
        out.append(f"Stationary point: {a.stationary_note}")
    return out


def render_signal(signal: ResponseSignal | None) -> list[str]:
    """Does the response move beyond its replicate scatter? (the flat-response rule)"""
    if signal is None:
        return []
    verdict = "FLAT (spread within the scatter)" if signal.flat else "moves beyond its scatter"
    return [f"Signal vs scatter: {verdict}: {signal.describe()}", ""]


def render_analysis(a: Analysis) -> str:
    """One response's report, in Design-Expert's order."""
    out = render_fit(a)
    out[2:2] = render_signal(a.signal)
    out += render_optimum(a)
    out += [f"warning: {w}" for w in a.warnings]
    return "\n".join(out)


def render_desirability(d: DesirabilityOptimum) -> str:
    loc = ", ".join(f"{k} = {v:.6g}" for k, v in d.x.items())
    lines = [f"Desirability optimum: {loc}; overall desirability {d.desirability:.4f}"]
    for name, info in d.responses.items():
        lines.append(
            f"  {name}: goal {info['goal']}, predicted {info['predicted']:.6g}, d = {info['desirability']:.4f}"
        )
    if d.on_edge:
        lines.append("  warning: the desirability optimum lies on the edge of the design region")
    return "\n".join(lines)


def render_confirmation(c: Mapping[str, Any]) -> str:
    """Confirmation runs against the prediction intervals (from the confirmation's payload)."""
    lines = [
        f"Confirmation at the optimum: {c['runs']} runs of {c['response']}: "
        + ", ".join(f"{v:.6g}" for v in c["values"]),
        f"  mean {c['mean']:.6g} vs predicted {c['predicted']:.6g}; 95% PI of one run "
        f"[{c['interval_single_run'][0]:.6g}, {c['interval_single_run'][1]:.6g}] "
        f"({sum(c['inside_single_interval'])} of {c['runs']} inside); 95% PI of the mean of {c['runs']} "
        f"[{c['interval_mean_of_runs'][0]:.6g}, {c['interval_mean_of_runs'][1]:.6g}] "
        f"({'inside' if c['mean_inside_interval'] else 'OUTSIDE'})",
    ]
    if c["baseline"] is not None:
        lines.append(
            f"  smooth plate {c['baseline']:.6g}: change of the confirmed mean {c['change_vs_baseline_percent']:+.1f} %"
        )
    return "\n".join(lines)


def render_text(report: Report) -> str:
    """The whole printed report (also written to fit_report.txt)."""
    parts = [render_analysis(a) for a in report.analyses]
    if report.desirability is not None:
        parts.append(render_desirability(report.desirability))
    if report.confirmation is not None:
        parts.append(render_confirmation(report.confirmation.payload()))
    if report.next_region_lines:
        parts.append("\n".join(report.next_region_lines))
    parts.append("Files:\n" + "\n".join(f"  {k}: {v}" for k, v in report.files.items()))
    return "\n\n".join(parts) + "\n"
