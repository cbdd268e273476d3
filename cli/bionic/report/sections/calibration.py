"""Stalk calibration: the force-deflection curves redrawn from the bending runs, the E_eq
response surface refitted, the calibration summary (bionic calibrate's files)."""

from __future__ import annotations

import pandas as pd

from bionic import study_files as sf
from bionic.errors import BionicError
from bionic.report import figures as fg
from bionic.report import front, rsm_plots
from bionic.report import sources as src
from bionic.report import tables as tb
from bionic.report.context import Context, Facts, Inputs, JsonDoc, SectionSpec, set_status
from bionic.report.html import Item, Section
from bionic.report.refit import refit_calibration

KEY = "calibration"


def build(ctx: Context) -> tuple[Section, Facts]:
    inp = ctx.inputs
    s = Section(
        KEY, "Stalk calibration: force-deflection curves, E response surface, verification", ctx.cmd("bionic calibrate")
    )
    failed = src.read_json_file(ctx.study_dir / sf.CALIBRATION_FAILED_JSON)
    summary = inp.calibration or failed
    design = src.read_csv_file(ctx.study_dir / sf.CALIBRATION_DESIGN_CSV)
    curves, target, target_text = tb.calibration_curves(ctx.study_dir, design, summary)
    if len(curves):
        ctx.figure(
            fg.force_deflection_figure,
            "calibration_force_deflection.png",
            curves,
            "Three-point bending: calibration design and verification",
            target_stiffness_N_per_m=target,
            target_label=target_text,
            legend_title="bond stiffnesses k_n, k_t (10¹² N/m³)",
            highlight=str(curves["label"].iloc[-1]) if (curves["run"] == "verification").any() else None,
        )
        shown = [True]
    else:
        shown = [ctx.copy(sf.CALIBRATION_CURVES_PNG, "calibration_force_deflection.png")]
    shown.append(_calibration_surface(ctx, summary, design, s))
    if shown[0]:
        s.items.append(
            Item(
                "calibration_force_deflection.png",
                "Three-point bending of the design runs (legend: bond stiffnesses and the measured "
                "equivalent modulus; centre replicates share a colour), the verification run (black) "
                "and the target modulus' line (dashed)",
            )
        )
    if shown[1]:
        s.items.append(
            Item(
                "calibration_surface.png",
                "E_eq response surface over the bond stiffnesses, "
                "design points, solution (star) and the target iso-line",
            )
        )
    if summary:
        s.items.append(
            Item(ctx.csv(tb.calibration_summary(summary), "calibration_summary.csv"), "calibration and verification")
        )
        if summary.get("identifiability"):
            s.notes.append(str(summary["identifiability"]))
        s.notes += [f"warning: {w}" for w in summary.get("fit_warnings", [])]
    if ctx.copy(sf.CALIBRATION_DESIGN_CSV, "calibration_design.csv"):
        s.items.append(Item("calibration_design.csv", "design runs and their E_eq", inline=False))
    if ctx.copy(sf.CALIBRATION_ANOVA_CSV, "calibration_anova.csv"):
        s.items.append(Item("calibration_anova.csv", "ANOVA of the E_eq model"))
    if failed and not inp.calibration:
        s.problems.append(
            f"the verification run missed the target ({_pct_text(failed.get('relative_error'))}); "
            f"{sf.CALIBRATION_JSON} was not written (see {sf.CALIBRATION_FAILED_JSON})"
        )
        s.status = "problem"
        return s, Facts()
    set_status(s, [summary is not None, *shown], "the calibration (calibration.json and its plots)")
    return s, Facts()


def _calibration_surface(ctx: Context, summary: JsonDoc | None, design: pd.DataFrame | None, s: Section) -> bool:
    """The E_eq response surface refitted from the design table and calibration.json's model and
    ranges (every format and dpi); else the PNG bionic calibrate drew, said so in the page."""
    name = "calibration_surface.png"
    try:
        surface = refit_calibration(summary, design)
    except (BionicError, KeyError, ValueError, TypeError, IndexError) as exc:
        if not ctx.copy(sf.CALIBRATION_SURFACE_PNG, name):
            return False
        s.notes.append(
            f"{name}: copied as bionic calibrate drew it (PNG only, its resolution), not redrawn "
            f"in the report's formats: {exc}"
        )
        return True
    summary = summary or {}  # not None: refit_calibration refuses that
    tera = (1e12, "10¹² N/m³")
    solution = {
        sf.CALIBRATION_KN: float(summary["normal_stiffness_N_per_m3"]),
        sf.CALIBRATION_KT: float(summary["tangential_stiffness_N_per_m3"]),
    }
    ctx.figure(
        rsm_plots.target_contour_figure,
        name,
        surface,
        float(summary["target_modulus_Pa"]),
        solution,
        scale={sf.CALIBRATION_KN: tera, sf.CALIBRATION_KT: tera, sf.CALIBRATION_RESPONSE: (1e9, "GPa")},
        title=f"E_eq response surface ({surface.model} model) and the target modulus",
    )
    return True


def _pct_text(value: object) -> str:
    try:
        return f"{100 * float(value):+.2f} %"  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return "error unknown"


def _front(inputs: Inputs) -> tuple[front.Finding, ...]:
    return front.calibration_finding(inputs.calibration)


SECTION = SectionSpec(
    KEY,
    "Stalk calibration",
    reads=(
        sf.CALIBRATION_JSON,
        sf.CALIBRATION_FAILED_JSON,
        sf.CALIBRATION_CURVES_PNG,
        sf.CALIBRATION_SURFACE_PNG,
        sf.CALIBRATION_DESIGN_CSV,
        sf.CALIBRATION_ANOVA_CSV,
    ),
    uses=("calibration",),
    build=build,
    front=_front,
)
