"""Optimisation result (Fig. 11): the optimum's factors and predicted response on their ramps,
the optimum table and the confirmation runs (bionic optimize [--confirm N])."""

from __future__ import annotations

from bionic import study_files as sf
from bionic.report import figures as fg
from bionic.report import front, labels
from bionic.report import tables as tb
from bionic.report.context import Context, Facts, Inputs, SectionSpec
from bionic.report.html import Item, Section
from bionic.report.model_check import check_model

KEY = "optimum"


def build(ctx: Context) -> tuple[Section, Facts]:
    inp = ctx.inputs
    headline: dict[str, object] = {}
    s = Section(KEY, "Optimisation result (Fig. 11)", ctx.cmd("bionic optimize"))
    if not inp.optimum:
        s.todo.append(f"Not run yet: the optimisation. Produce with {ctx.cmd('bionic optimize')}.")
        return s, Facts(headline)
    opt = inp.optimum
    ramps, desirability = tb.optimum_ramps(opt, inp.results, ctx.study)
    ctx.figure(
        fg.optimum_ramps_figure,
        "optimum.png",
        ramps,
        desirability=desirability,
        title=f"Optimum ({opt.get('goal')}) of {labels.label(str(opt.get('response')))}",
    )
    s.items.append(
        Item(
            "optimum.png",
            "Fig. 11: factor values at the optimum within the design range, "
            "predicted response on its desirability ramp with the 95 % prediction interval, "
            "smooth plate dashed",
        )
    )
    s.items.append(Item(ctx.csv(tb.optimum_table(opt), "optimum.csv"), "the optimum"))
    if opt.get("on_edge") and not any("edge" in str(n) for n in opt.get("notes", []) or []):
        s.notes.append(
            "the optimum lies on the edge of the design region ("
            + ", ".join(f"{k} at its {v} limit" for k, v in (opt.get("edge") or {}).items())
            + "): the best plate may lie outside the studied range"
        )
    for note in opt.get("notes", []) or []:
        s.notes.append(str(note))
    if ctx.copy(sf.CONFIRMATION_CSV, "confirmation.csv"):
        s.items.append(
            Item("confirmation.csv", "confirmation runs at the optimum (bionic optimize --confirm)", inline=False)
        )
    else:
        s.notes.append(f"no confirmation runs: {ctx.cmd('bionic optimize')} --confirm 2 runs them")
    headline.update(
        {
            "optimum": opt.get("x"),
            "optimum_predicted": opt.get("predicted"),
            "optimum_interval": opt.get("interval"),
            "optimum_on_edge": opt.get("on_edge"),
            "change_vs_baseline_percent": opt.get("change_vs_baseline_percent"),
        }
    )
    s.status = "done"
    return s, Facts(headline)


def _front(inputs: Inputs) -> tuple[front.Finding, ...]:
    check = check_model(inputs.optimum, inputs.results, inputs.study, inputs.response)
    return front.optimum_finding(inputs.optimum, inputs.results, check)


SECTION = SectionSpec(
    KEY,
    "Optimisation result (Fig. 11)",
    reads=(sf.OPTIMUM_JSON, sf.RESULTS_CSV, sf.CONFIRMATION_CSV),
    uses=("optimum", "confirmation"),
    build=build,
    front=_front,
)
