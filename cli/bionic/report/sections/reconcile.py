"""Reconcile: simulation vs measurement, as bionic reconcile wrote it (optional)."""

from __future__ import annotations

from bionic import study_files as sf
from bionic.report import sources as src
from bionic.report.context import Context, Facts, SectionSpec
from bionic.report.html import Item, Section

KEY = "reconcile"


def build(ctx: Context) -> tuple[Section, Facts]:
    headline: dict[str, object] = {}
    s = Section(KEY, "Reconcile: simulation vs measurement", ctx.cmd("bionic reconcile") + " --measured FILE")
    data = src.read_json_file(ctx.study_dir / sf.RECONCILE_DIR / sf.RECONCILE_JSON)
    folder = sf.RECONCILE_DIR
    shown = [
        ctx.copy(f"{folder}/{sf.RECONCILE_PLOT_PNG}", "reconcile_measured_vs_predicted.png"),
        ctx.copy(f"{folder}/{sf.RECONCILE_MD}", "reconcile.md"),
        ctx.copy(f"{folder}/{sf.RECONCILE_ROWS_CSV}", "reconcile_rows.csv"),
        ctx.copy(f"{folder}/{sf.RECONCILE_CANDIDATES_CSV}", "reconcile_candidates.csv"),
        ctx.copy(f"{folder}/{sf.RECONCILE_JSON}", "reconcile.json"),
    ]
    if data:
        s.notes.append(f"verdict: {data.get('verdict')}: {data.get('words')}")
        headline["reconcile_verdict"] = data.get("verdict")
    for name, caption, inline, ok in zip(
        (
            "reconcile_measured_vs_predicted.png",
            "reconcile.md",
            "reconcile_rows.csv",
            "reconcile_candidates.csv",
            "reconcile.json",
        ),
        (
            "measured vs predicted, before and after the named effect",
            "the reconcile report",
            "measured and predicted values per experiment",
            "candidate effects",
            "all numbers",
        ),
        (True, True, True, True, False),
        shown,
    ):
        if ok:
            s.items.append(Item(name, caption, inline))
    if not any(shown):
        s.todo.append(
            f"Not run yet (optional): compare with measurements. Produce with "
            f"{ctx.cmd('bionic reconcile')} --measured FILE."
        )
        return s, Facts(headline)
    s.status = "done" if data and shown[0] else "partial"
    return s, Facts(headline)


SECTION = SectionSpec(
    KEY,
    "Reconcile",
    reads=tuple(
        f"{sf.RECONCILE_DIR}/{name}"
        for name in (
            sf.RECONCILE_JSON,
            sf.RECONCILE_MD,
            sf.RECONCILE_ROWS_CSV,
            sf.RECONCILE_CANDIDATES_CSV,
            sf.RECONCILE_PLOT_PNG,
        )
    ),
    uses=(),
    build=build,
)
