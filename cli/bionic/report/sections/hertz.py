"""Hertz contact analysis (Fig. 7): contact area and peak pressure vs bump radius (bionic hertz)."""

from __future__ import annotations

from bionic import study_files as sf
from bionic.geometry.hertz import PAPER_FIG7
from bionic.report import figures as fg
from bionic.report import front
from bionic.report import sources as src
from bionic.report import tables as tb
from bionic.report.context import Context, Facts, Inputs, SectionSpec, set_status
from bionic.report.html import Item, Section

KEY = "hertz"


def build(ctx: Context) -> tuple[Section, Facts]:
    inp = ctx.inputs
    s = Section(KEY, "Hertz contact analysis (Fig. 7)", ctx.cmd("bionic hertz"))
    table = src.read_csv_file(ctx.study_dir / sf.HERTZ_DIR / sf.HERTZ_CSV)
    if table is not None:  # redrawn from the table: every format and dpi of the report
        ctx.figure(fg.hertz_figure, "hertz.png", table, PAPER_FIG7)
    shown = [
        table is not None or ctx.copy(f"{sf.HERTZ_DIR}/{sf.HERTZ_PNG}", "hertz.png"),
        ctx.copy(f"{sf.HERTZ_DIR}/{sf.HERTZ_CSV}", "hertz.csv"),
        ctx.copy(f"{sf.HERTZ_DIR}/{sf.HERTZ_JSON}", "hertz.json"),
    ]
    if shown[0]:
        s.items.append(Item("hertz.png", "Fig. 7: contact area and peak pressure vs bump radius, grain and stalk"))
    if inp.hertz:
        s.items.append(Item(ctx.csv(tb.hertz_summary(inp.hertz), "hertz_summary.csv"), "headline numbers"))
        for r in inp.hertz.get("readings", []) or []:
            if isinstance(r, dict):
                s.notes.append(
                    f"reading '{r.get('reading')}': {r.get('statement')} -> "
                    f"{'a decrease' if r.get('gives_decrease') else 'no decrease'}: {r.get('physics')}"
                )
        if inp.hertz.get("limit_radius_to_zero"):
            s.notes.append(str(inp.hertz["limit_radius_to_zero"]))
    if shown[1]:
        s.items.append(Item("hertz.csv", "the curves", inline=False))
    if shown[2]:
        s.items.append(Item("hertz.json", "all numbers", inline=False))
    s.notes.append("definitions and the paper's numbers: docs/hertz.md")
    set_status(s, shown, "")
    if s.status != "done":
        absent = ", ".join(n for n, ok in zip(("hertz.png", "hertz.csv", "hertz.json"), shown) if not ok)
        s.todo.append(f"Not run yet: {absent}. Produce with {ctx.cmd('bionic hertz')}.")
    return s, Facts()


def _front(inputs: Inputs) -> tuple[front.Finding, ...]:
    return front.hertz_finding(inputs.hertz)


SECTION = SectionSpec(
    KEY,
    "Hertz contact analysis (Fig. 7)",
    reads=tuple(f"{sf.HERTZ_DIR}/{name}" for name in (sf.HERTZ_PNG, sf.HERTZ_CSV, sf.HERTZ_JSON)),
    uses=("hertz",),
    build=build,
    front=_front,
)
