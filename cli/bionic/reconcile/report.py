"""The reconcile report: a short Markdown file and the measured-vs-predicted PNG (Agg)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from bionic.files import atomic_write_text, save_figure
from bionic.reconcile.words import EXACTLY_DETERMINED, number, verdict_line
from bionic.report.printsize import DOUBLE_COLUMN_IN, fit_line, new_figure, printable

#: rows labelled by name in the plot up to this many (more would overlap)
LABELLED_ROWS = 16
#: measured values spanning more than this factor are drawn on log axes (a decade of weighing times)
LOG_SPAN = 8.0

#: display scale and unit per response
DISPLAY = {
    "bending_modulus_Pa": (1e-9, "GPa"),
    "bending_stiffness_N_per_m": (1e-3, "N/mm"),
    "friction_coefficient": (1.0, "-"),
    "normal_force_N": (1.0, "N"),
    "normal_force_per_contact_N": (1.0, "N"),
    "mass_loss_mg": (1.0, "mg"),
}


def plot_measured_vs_predicted(
    rows: pd.DataFrame, path: Path, title: str = "", trends: list[dict[str, Any]] | None = None
) -> Path:
    """measured_vs_predicted.png (`measured_vs_predicted_figure`)."""
    return save_figure(measured_vs_predicted_figure(rows, title, trends), path)


def measured_vs_predicted_figure(
    rows: pd.DataFrame, title: str = "", trends: list[dict[str, Any]] | None = None
) -> Figure:
    """Measured (x, +-2u) vs predicted (y): base model (open) and with the effect (filled), per response,
    each point labelled with its row (up to LABELLED_ROWS); a second row shows the relative residuals
    against the condition the base residuals trend with most, or per row (named ticks) without one."""
    names = list(dict.fromkeys(rows["response"]))
    return _measured_vs_predicted_figure(rows, names, title, trends)


@printable
def _measured_vs_predicted_figure(
    rows: pd.DataFrame, names: list[str], title: str, trends: list[dict[str, Any]] | None
) -> Figure:
    """The figure of `plot_measured_vs_predicted` at print size (7 in wide, the report's type
    scale: every text >= 7 pt), one column per response."""
    has_after = "after" in rows.columns
    fig = new_figure("double", 6.0)
    axes = fig.subplots(2, len(names), squeeze=False)
    trend_var = None
    if trends:
        numeric = [t for t in trends if t.get("range") is not None]
        if numeric:
            trend_var = min(numeric, key=lambda t: t["p_value"])["condition"]
    for col, name in enumerate(names):
        part = rows[rows["response"] == name]
        scale, unit = DISPLAY.get(name, (1.0, ""))
        ax = axes[0][col]
        meas = part["measured"].to_numpy() * scale
        err = 2 * part["u"].to_numpy() * scale if part["u"].notna().all() else None
        ax.errorbar(
            meas,
            part["base"].to_numpy() * scale,
            xerr=err,
            fmt="o",
            mfc="none",
            color="tab:red",
            label="base model",
            capsize=3,
        )
        if has_after:
            ax.errorbar(
                meas,
                part["after"].to_numpy() * scale,
                xerr=err,
                fmt="o",
                color="tab:blue",
                label="with the effect (re-simulated)",
                capsize=3,
            )
        values = np.concatenate(
            [meas, part["base"].to_numpy() * scale] + ([part["after"].to_numpy() * scale] if has_after else [])
        )
        lo, hi = float(np.min(values)), float(np.max(values))
        logarithmic = lo > 0 and hi / lo > LOG_SPAN  # interrupted weighings: values a decade apart
        if logarithmic:
            ax.set_xscale("log")
            ax.set_yscale("log")
            ends = [lo / 1.2, hi * 1.2]
        else:
            pad = 0.05 * (hi - lo if hi > lo else abs(hi) or 1.0)
            ends = [lo - pad, hi + pad]
        ax.plot(ends, ends, color="0.4", lw=1, label="measured = predicted")
        labels = [str(v) for v in part["label"]] if "label" in part.columns else [str(i) for i in range(len(part))]
        if len(labels) <= LABELLED_ROWS:
            for xm, ym, text in zip(meas, part["base"].to_numpy() * scale, labels):
                ax.annotate(text, (xm, ym), textcoords="offset points", xytext=(5, 4), fontsize=8)
        column_in = DOUBLE_COLUMN_IN / len(names)
        ax.set_xlabel(
            fit_line(f"measured {name} [{unit}] (bars: +-2u{'; log axes' if logarithmic else ''})", column_in, 8.0)
        )
        ax.set_ylabel(f"predicted [{unit}]")
        ax.legend()
        ax.grid(alpha=0.3)
        ax2 = axes[1][col]
        xvar = trend_var if trend_var in part.columns and part[trend_var].notna().all() else None
        x = part[xvar].to_numpy(dtype=float) if xvar else np.arange(len(part), dtype=float)
        ref = np.where(part["measured"].to_numpy() != 0, part["measured"].to_numpy(), 1.0)
        band = 200 * part["u"].to_numpy() / np.abs(ref) if part["u"].notna().all() else None
        ax2.errorbar(
            x,
            100 * (part["measured"] - part["base"]).to_numpy() / ref,
            yerr=band if xvar is None else None,
            fmt="o",
            mfc="none",
            color="tab:red",
            label="base model" + (" (bars: +-2u)" if band is not None and xvar is None else ""),
            capsize=3,
        )
        if has_after:
            ax2.plot(
                x,
                100 * (part["measured"] - part["after"]).to_numpy() / ref,
                "o",
                color="tab:blue",
                label="with the effect",
            )
        if band is not None and xvar is not None:
            order = np.argsort(x)
            ax2.fill_between(x[order], -band[order], band[order], color="0.85", label="+-2u", step="mid")
        ax2.axhline(0.0, color="0.4", lw=1)
        if xvar is None:  # one named tick per row: a reader sees which row is which
            ax2.set_xticks(x, labels, rotation=30 if len(labels) > 4 else 0, fontsize=8)
            ax2.set_xlim(-0.5, len(labels) - 0.5)
            ax2.set_xlabel("measured row")
        else:
            ax2.set_xlabel(xvar)
        ax2.set_ylabel(fit_line("(measured - predicted) / measured [%]", 2.2, 8.0))
        ax2.legend(fontsize=8)
        ax2.grid(alpha=0.3)
    if rows.attrs.get("synthetic"):
        title = f"SYNTHETIC DATA (made by a model) - {title}" if title else "SYNTHETIC DATA (made by a model)"
    if title:
        fig.suptitle("\n".join(fit_line(title, DOUBLE_COLUMN_IN, 9.0).splitlines()[:3]))
    return fig


def _num(value: Any, fmt: str = ".4g") -> str:
    """A number as a reader sees it: nan or missing is "not defined" (words.number)."""
    return number(value, fmt)


def _gap_lines(gap: dict[str, Any] | None, label: str) -> list[str]:
    if gap is None:
        return []
    out = []
    for name, g in gap["per_response"].items():
        scale, unit = DISPLAY.get(name, (1.0, ""))
        out.append(
            f"| {label} | {name} | {_num(g['rmse'] * scale)} {unit} ({_num(100 * g['rmse_relative'], '.3g')} %) | "
            f"{_num(g['bias'] * scale)} {unit} | {_num(gap.get('max_abs_z'), '.3g')} | "
            f"{_dof_num(gap, 'chi2_per_dof')} | {_dof_num(gap, 'p_value')} |"
        )
    return out


def _dof_num(gap: dict[str, Any], key: str) -> str:
    """chi2/dof or p of a gap; with no degree of freedom left, 'not defined (no dof left)'."""
    text = _num(gap.get(key), ".3g")
    return f"{text} (no degree of freedom left)" if gap.get("dof") == 0 and text == "not defined" else text


def _loo(candidate: dict[str, Any]) -> str:
    """The leave-one-out error of a candidate: not defined for an exactly determined fit, 'not
    identifiable' when its parameter is not (a huge number there says nothing but that)."""
    if candidate.get("exactly_determined"):
        return f"not defined ({EXACTLY_DETERMINED})"
    if candidate.get("identifiable") is False:
        return "not identifiable"
    return _num(candidate["loo_rmse_z"], ".3g")


def _input_uncertainty_lines(found: dict[str, Any] | None) -> list[str]:
    """The candidates' se fit-only and with the unknown inputs (`bionic sensitivity`), if measured."""
    if not found:
        return []
    lines = [
        "",
        "## Uncertainty from the unknown inputs",
        "",
        f"From {found['source']} (docs/sensitivity.md): total se = sqrt(se_fit^2 + sd_inputs^2 + sd_seed^2 + "
        "sd_disc^2).",
        "",
        "| effect | parameter | se fit only | sd inputs | sd seed | sd discretisation | se total |",
        "|---|---|---|---|---|---|---|",
    ]
    for p in found["parameters"]:
        total = _num(p["se_total"], ".2g") + ("" if p["identifiable"] else " (not identifiable)")
        lines.append(
            f"| {p['effect']} | {p['symbol']} = {_num(p['theta'])} | {_num(p['se_fit'], '.2g')} | "
            f"{_num(p['sd_inputs'], '.2g')} | {_num(p['sd_seed'], '.2g')} | {_num(p['sd_disc'], '.2g')} | {total} |"
        )
    if found["not_measured"]:
        lines += ["", f"Not in the sensitivity result (se fit only): {', '.join(found['not_measured'])}."]
    return lines


def write_report(payload: dict[str, Any], path: Path, files: dict[str, Path]) -> Path:
    """reconcile.md: the verdict in words, the gap before/after, the candidates, the costs."""
    m = payload["measured"]
    synthetic = " (SYNTHETIC data: made by a model, not measured)" if m.get("synthetic") else ""
    lines = [
        f"# Reconcile: {payload['study']['name']} vs {Path(m['file']).name}{synthetic}",
        "",
        f"**Verdict:** {verdict_line(payload['verdict'], payload['words'])}",
        "",
        f"{m['observations']} observations from {m['rows']} rows ({', '.join(m['responses'])}); "
        f"uncertainty: {m['uncertainty']}.",
    ]
    lines += [f"- note: {note}" for note in m["notes"]]
    if payload.get("scales"):
        lines += [
            "",
            "## Scale parameters (calibrated by the measurements, not tested)",
            "",
            "| parameter | study value | fitted | se | dof used | calibrated on | why a scale |",
            "|---|---|---|---|---|---|---|",
        ]
        for sc in payload["scales"]:
            lines.append(
                f"| {sc['title']} {sc['symbol']} (`{sc['field']}`) | {_num(sc['study_value'])} | "
                f"{_num(sc['value'])} | {_num(sc['se'], '.2g')} | {sc['dof_used']} | "
                f"{', '.join(sc['calibrated_on'])} | {sc['why']} |"
            )
        lines += [
            "",
            "The gap below is judged after this calibration (z includes the scale's uncertainty; "
            "chi^2 has n - (number of scales) degrees of freedom).",
        ]
    sig = payload["significance"]
    lines += [
        "",
        "## Where the model and the measurements disagree",
        "",
        f"Gap test ({payload['gap_before']['test']}): p = {_num(sig['p_gap'], '.3g')}; "
        f"significant at alpha = {sig['alpha']:g}: **{'yes' if sig['significant'] else 'no'}**.",
    ]
    if payload["trends"]:
        lines += ["", "| condition | slope of residual | z / t | p | trend? |", "|---|---|---|---|---|"]
        for t in payload["trends"]:
            lines.append(
                f"| {t['condition']} | {_num(t['slope'])} {t['levels']} | {_num(t['statistic'], '.3g')} | "
                f"{_num(t['p_value'], '.3g')} | {'yes' if t['condition'] in sig['trending_with'] else 'no'} |"
            )
    lines += ["", "| model | response | RMSE | bias | max abs z | chi2/dof | p |", "|---|---|---|---|---|---|---|"]
    lines += _gap_lines(payload["gap_before"], "base")
    lines += _gap_lines(payload["gap_after"], "with the effect (re-simulated)")
    if payload["candidates"]:
        lines += [
            "",
            "## Candidate effects",
            "",
            "| effect | fitted parameter | delta BIC vs base | LOO rms z | nested test p | runs |",
            "|---|---|---|---|---|---|",
        ]
        for c in sorted(payload["candidates"].values(), key=lambda c: c["bic"]):
            bound = " (at bound)" if c["at_bound"] else ""
            lines.append(
                f"| {c['effect']} | {c['words']}{bound} | {_num(c['delta_bic_vs_base'], '.3g')} | "
                f"{_loo(c)} | {_num(c['p_value'], '.3g')} | {c['engine_runs']} |"
            )
        lines += [
            "",
            f"Base model: BIC {_num(payload['base_model']['bic'])}, LOO rms z "
            f"{_num(payload['base_model']['loo_rmse_z'], '.3g')}.",
        ]
        exact = payload.get("exactly_determined") or []
        if exact:
            n = m["observations"]
            lines += [
                "",
                f"{EXACTLY_DETERMINED.capitalize()}: {', '.join(exact)} ({n} observations, as many fitted parameters "
                "with the scales): each fit passes through the data by construction, so its agreement is no "
                "evidence, chi^2/dof and leave-one-out errors are not defined.",
            ]
    lines += _input_uncertainty_lines(payload.get("input_uncertainty"))
    for s in payload.get("adapted_effects", []):
        lines.append(f"- range adapted to these rows: {s['effect']}: {s['reason']}")
    for s in payload["skipped_effects"]:
        lines.append(f"- not tried: {s['effect']} ({s['reason']})")
    if payload.get("parameters"):
        lines += [
            "",
            "## Adopted effects (forward selection)",
            "",
            "| effect | parameter | range | at edge |",
            "|---|---|---|---|",
        ]
        for prm in payload["parameters"]:
            lo, hi = prm["range"]
            lines.append(
                f"| {prm['effect']} | {prm['words']} | {_num(lo)} - {_num(hi)} {prm['unit']} | "
                f"{'yes' if prm['at_bound'] else 'no'} |"
            )
    steps = payload.get("steps") or []
    if len(steps) > 1:
        lines += ["", "| step | model chi2 | significant | decision |", "|---|---|---|---|"]
        for st in steps:
            d = st["decision"]
            lines.append(
                f"| {st['step']} | {_num(st['model_chi2'], '.4g')} | "
                f"{'yes' if st['significance']['significant'] else 'no'} | {d['verdict']} {d['best'] or ''} |"
            )
    lines += ["", "## Decision", ""] + [f"- {r}" for r in payload["decision"]["reasons"]]
    for st in steps[1:]:
        lines += [f"- step {st['step']} (on the reconciled model): {r}" for r in st["decision"]["reasons"]]
    lines += [f"- after re-simulation: {r}" for r in payload.get("verdict_reasons", [])]
    for where, laws in (payload.get("discrepancy") or {}).items():
        if not laws:
            continue
        lines += [
            "",
            "## What the library leaves "
            f"({'against the base model' if where == 'base' else 'against the reconciled model'})",
            "",
            "Hypotheses to test, not models of the physics: the ratio measured / predicted per condition.",
            "",
        ]
        for d in laws:
            lines.append(f"- {d['words']}")
            for law in d["laws"]:
                if law["law"] == "constant":
                    continue
                lines.append(
                    f"  - {law['law']} in {law['condition']}: BIC {law['bic']:.4g} "
                    f"(constant {d['laws'][0]['bic']:.4g}), slope p = {_num(law['p_value'], '.3g')}"
                )
    for name, text in payload["separating_conditions"].items():
        lines.append(f"- to separate {payload['best_candidate']} from {name}: {text}")
    check = payload.get("interpolation_vs_resimulation")
    if check:
        lines.append(
            f"- the re-simulation differs from the interpolated fit by at most "
            f"{100 * check['max_relative_difference']:.3g} % ({check['max_abs_difference_z']:.3g} u)"
        )
    runs = payload["engine_runs"]
    lines += [
        "",
        "## Cost",
        "",
        f"{runs['distinct_runs']} distinct engine runs used: {runs['executed']} executed now, "
        f"{runs['reused_from_cache']} were done before (cached run folders; seed {runs['seed']}); "
        f"wall time {payload['wall_time_s']:.1f} s.",
        "",
        "## Files",
        "",
    ]
    lines += [f"- {k}: `{v}`" for k, v in files.items()]
    lines += [f"- json: `{path.with_name('reconcile.json')}`", ""]
    return atomic_write_text(path, "\n".join(lines))
