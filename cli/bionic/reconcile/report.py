"""The reconcile report: a short Markdown file and the measured-vs-predicted PNG (Agg)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from bionic.files import atomic_write_text, save_figure
from bionic.report.printsize import DOUBLE_COLUMN_IN, fit_line, new_figure, printable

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
    """Measured (x, +-2u) vs predicted (y): base model (open) and with the effect (filled), per response;
    a second row shows the relative residuals against the condition the base residuals trend with most."""
    names = list(dict.fromkeys(rows["response"]))
    return save_figure(_measured_vs_predicted_figure(rows, names, title, trends), path)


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
        pad = 0.05 * (hi - lo if hi > lo else abs(hi) or 1.0)
        ax.plot([lo - pad, hi + pad], [lo - pad, hi + pad], color="0.4", lw=1, label="measured = predicted")
        column_in = DOUBLE_COLUMN_IN / len(names)
        ax.set_xlabel(fit_line(f"measured {name} [{unit}] (bars: +-2u)", column_in, 8.0))
        ax.set_ylabel(f"predicted [{unit}]")
        ax.legend()
        ax.grid(alpha=0.3)
        ax2 = axes[1][col]
        xvar = trend_var if trend_var in part.columns and part[trend_var].notna().all() else None
        x = part[xvar].to_numpy(dtype=float) if xvar else np.arange(len(part))
        ref = np.where(part["measured"].to_numpy() != 0, part["measured"].to_numpy(), 1.0)
        ax2.plot(
            x,
            100 * (part["measured"] - part["base"]).to_numpy() / ref,
            "o",
            mfc="none",
            color="tab:red",
            label="base model",
        )
        if has_after:
            ax2.plot(
                x,
                100 * (part["measured"] - part["after"]).to_numpy() / ref,
                "o",
                color="tab:blue",
                label="with the effect",
            )
        if part["u"].notna().all():
            band = 200 * part["u"].to_numpy() / np.abs(ref)
            ax2.fill_between(np.sort(x), -np.sort(band), np.sort(band), color="0.85", label="+-2u", step="mid")
        ax2.axhline(0.0, color="0.4", lw=1)
        ax2.set_xlabel(xvar or "observation")
        ax2.set_ylabel(fit_line("(measured - predicted) / measured [%]", 2.2, 8.0))
        ax2.legend()
        ax2.grid(alpha=0.3)
    if title:
        fig.suptitle("\n".join(fit_line(title, DOUBLE_COLUMN_IN, 9.0).splitlines()[:3]))
    return fig


def _num(value: Any, fmt: str = ".4g") -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return format(value, fmt)


def _gap_lines(gap: dict[str, Any] | None, label: str) -> list[str]:
    if gap is None:
        return []
    out = []
    for name, g in gap["per_response"].items():
        scale, unit = DISPLAY.get(name, (1.0, ""))
        out.append(
            f"| {label} | {name} | {_num(g['rmse'] * scale)} {unit} ({_num(100 * g['rmse_relative'], '.3g')} %) | "
            f"{_num(g['bias'] * scale)} {unit} | {_num(gap.get('max_abs_z'), '.3g')} | "
            f"{_num(gap.get('chi2_per_dof'), '.3g')} | {_num(gap.get('p_value'), '.3g')} |"
        )
    return out


def write_report(payload: dict[str, Any], path: Path, files: dict[str, Path]) -> Path:
    """reconcile.md: the verdict in words, the gap before/after, the candidates, the costs."""
    m = payload["measured"]
    lines = [
        f"# Reconcile: {payload['study']['name']} vs {Path(m['file']).name}",
        "",
        f"**Verdict: {payload['verdict']}** — {payload['words']}",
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
                f"{_num(c['loo_rmse_z'], '.3g')} | {_num(c['p_value'], '.3g')} | {c['engine_runs']} |"
            )
        lines += [
            "",
            f"Base model: BIC {_num(payload['base_model']['bic'])}, LOO rms z "
            f"{_num(payload['base_model']['loo_rmse_z'], '.3g')}.",
        ]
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
