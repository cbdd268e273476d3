"""Response surface (Fig. 10): the design's fitted surface, predicted vs actual and residuals
(refitted from results.csv with optimum.json's model, else bionic optimize's PNGs), the fit tables."""

from __future__ import annotations

from bionic import study_files as sf
from bionic.errors import BionicError
from bionic.report import labels, rsm_plots
from bionic.report import tables as tb
from bionic.report.context import Context, Facts, SectionSpec, file_prefix, g, set_status
from bionic.report.html import Item, Section
from bionic.report.model_check import check_model
from bionic.report.refit import refit_design, surface_or_line

KEY = "response_surface"


def build(ctx: Context) -> tuple[Section, Facts]:
    inp = ctx.inputs
    s = Section(
        KEY, "Response surface and contour with design points and optimum (Fig. 10)", ctx.cmd("bionic optimize")
    )
    prefix = file_prefix(inp.optimum)
    figures = (
        (
            "response_surface.png",
            "Fig. 10: fitted response over the factors (3D and contour), design "
            "points (size: replicates) and the optimum (star)",
        ),
        ("predicted_vs_actual.png", "predicted vs actual responses"),
        (
            "residuals.png",
            "externally studentized residuals: (a) normal probability, (b) vs predicted, (c) vs run order",
        ),
    )
    try:
        surface, optimum = refit_design(inp.optimum, inp.results, ctx.study, inp.response)
    except (BionicError, KeyError, ValueError, TypeError, IndexError) as exc:
        surface, optimum, reason = None, None, str(exc)
    shown = []
    for name, caption in figures:
        if surface is not None:  # redrawn: every format and dpi of the report
            build = {
                "response_surface.png": surface_or_line,
                "predicted_vs_actual.png": lambda f, _o: rsm_plots.predicted_vs_actual_figure(f),
                "residuals.png": lambda f, _o: rsm_plots.residuals_figure(f),
            }[name]
            ctx.figure(build, name, surface, optimum)
        elif not ctx.copy(prefix + name, name):
            continue
        s.items.append(Item(name, caption))
        shown.append(name)
    if shown and surface is None:
        s.notes.append(
            f"{', '.join(shown)}: copied as bionic optimize drew them (PNG only, its resolution), "
            f"not redrawn in the report's formats: {reason}"
        )
    if inp.optimum:
        stats = inp.optimum.get("statistics") or {}
        check = check_model(inp.optimum, inp.results, ctx.study, inp.response)
        if check is not None and check.flagged:
            s.notes.append(f"response: {labels.label(inp.response)}: {check.headline()}")
        else:
            s.notes.append(
                f"response: {labels.label(inp.response)}, model {inp.optimum.get('model')}: "
                f"R^2 {g(stats.get('r2'))}, "
                f"adj. R^2 {g(stats.get('adj_r2'))}, pred. R^2 {g(stats.get('pred_r2'))}, "
                f"{stats.get('df_resid', '?')} residual df"
            )
        s.notes += [f"warning: {w}" for w in inp.optimum.get("warnings", [])]
    for name, caption, inline in (
        ("anova.csv", "ANOVA of the chosen model", True),
        ("fit_summary_models.csv", "fit summary: model statistics", True),
        ("fit_summary_sequential.csv", "fit summary: sequential sums of squares", False),
        ("fit_summary_lack_of_fit.csv", "fit summary: lack of fit", False),
        ("coefficients_coded.csv", "coefficients in coded units", True),
        ("coefficients_natural.csv", "coefficients in natural units", False),
        ("diagnostics.csv", "per-run diagnostics", False),
    ):
        if ctx.copy(prefix + name, name):
            s.items.append(Item(name, caption, inline))
    if ctx.copy(sf.FIT_REPORT_TXT, "fit_report.txt"):
        s.items.append(Item("fit_report.txt", "the whole printed analysis (bionic optimize)", inline=False))
    if inp.results is not None:
        ctx.copy(sf.RESULTS_CSV, "design_results.csv")
        s.items.append(
            Item(
                ctx.csv(tb.design_points(inp.results, ctx.study, inp.response), "design_points.csv"),
                "design points and their response",
            )
        )
        s.items.append(Item("design_results.csv", "every metric of every design run (results.csv)", inline=False))
    else:
        s.todo.append(f"Not run yet: the design. Produce with {ctx.cmd('bionic doe')}.")
    if not inp.optimum:
        s.todo.append(f"Not run yet: the response-surface analysis. Produce with {ctx.cmd('bionic optimize')}.")
    set_status(s, [inp.results is not None, inp.optimum is not None, "response_surface.png" in shown], "")
    return s, Facts()


SECTION = SectionSpec(
    KEY,
    "Response surface (Fig. 10)",
    reads=(
        sf.OPTIMUM_JSON,
        "response_surface.png",
        "predicted_vs_actual.png",
        "residuals.png",
        "anova.csv",
        "fit_summary_models.csv",
        "fit_summary_sequential.csv",
        "fit_summary_lack_of_fit.csv",
        "coefficients_coded.csv",
        "coefficients_natural.csv",
        "diagnostics.csv",
        sf.FIT_REPORT_TXT,
        sf.RESULTS_CSV,
    ),
    uses=("optimum", "results"),
    build=build,
)
