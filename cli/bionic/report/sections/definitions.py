"""Definitions: what the report's numbers mean (the runs shown, the series, the wear scaling)."""

from __future__ import annotations

from bionic.report import paper as paper_table
from bionic.report.context import Context, Facts, SectionSpec
from bionic.report.html import Item, Section

KEY = "definitions"


def build(ctx: Context) -> tuple[Section, Facts]:
    inp = ctx.inputs
    s = Section(KEY, "Definitions", "")
    goal = (inp.optimum or {}).get("goal") or ctx.study.design.goal
    table = paper_table.definitions_table(
        inp.response,
        str(goal),
        inp.choice,
        series_note="z of the tracked sphere (bottom strand, mid-length) minus its linear trend over the steady "
        "window, the signal vibration_amplitude_m and the spectrum are computed from; time from the "
        "start of the steady window",
        wear_note="the simulated Archard rate (archard_volume_m3 / steady_time_s) times wear.test_duration_h, the "
        "same linear scaling as mass_loss_mg",
    )
    s.items.append(Item(ctx.csv(table, "definitions.csv"), "what the numbers mean", full=True))
    s.status = "done"
    return s, Facts()


SECTION = SectionSpec(KEY, "Definitions", reads=(), uses=(), build=build)
