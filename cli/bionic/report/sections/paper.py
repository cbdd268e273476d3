"""Paper vs simulation: the paper's numbers next to this study's (Lubricants 2025, 13(11), 490)."""

from __future__ import annotations

from bionic import study_files as sf
from bionic.kinds.sliding import FILES as SLIDING_FILES
from bionic.kinds.sliding import KIND as SLIDING
from bionic.report import paper as paper_table
from bionic.report.context import Context, Facts, SectionSpec
from bionic.report.html import Item, Section

KEY = "paper"


def build(ctx: Context) -> tuple[Section, Facts]:
    inp = ctx.inputs
    s = Section(KEY, "Paper vs simulation", "")
    table = paper_table.comparison_table(
        calibration=inp.calibration,
        optimum=inp.optimum,
        choice=inp.choice,
        hertz=inp.hertz,
        response=inp.response,
        study_name=ctx.command_args or "",
        load_mode=ctx.study.sliding.load_mode,
    )
    s.items.append(
        Item(ctx.csv(table, "paper_vs_simulation.csv"), "Lubricants 2025, 13(11), 490 next to this study", full=True)
    )
    filled = int((table["simulation"].astype(str) != "").sum())
    s.notes.append(
        f"{filled} of {len(table)} paper numbers have a simulated counterpart in this study folder; "
        "empty cells are parts not run yet (the comment names the command)."
    )
    s.status = "done" if filled == len(table) else "partial" if filled else "missing"
    return s, Facts()


SECTION = SectionSpec(
    KEY,
    "Paper vs simulation",
    reads=(
        sf.CALIBRATION_JSON,
        sf.OPTIMUM_JSON,
        f"{sf.HERTZ_DIR}/{sf.HERTZ_JSON}",
        f"{SLIDING.name}/*/{SLIDING_FILES['metrics']}",
    ),
    uses=("calibration", "optimum", "hertz", "runs"),
    build=build,
)
