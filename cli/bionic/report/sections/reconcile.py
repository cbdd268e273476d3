"""Reconcile: simulation vs measurement, as bionic reconcile wrote it (optional).

Every reconcile run is listed with its measured file: one folder per file,
`reconcile/<file stem>/` (bionic.reconcile.workflow.output_folder); a synthetic file (rows with
data_origin = synthetic) is marked.  Results of the older layout (one `reconcile/` folder holding
the last run's files) are still shown, said to be from that layout.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from bionic import study_files as sf
from bionic.reconcile.words import verdict_line
from bionic.report import sources as src
from bionic.report.context import Context, Facts, SectionSpec
from bionic.report.html import Item, Section

KEY = "reconcile"

#: (file in a reconcile folder, its name in the report, caption, shown inline); a run of the
#: per-file layout puts `<stem>_` after the leading "reconcile"
FILES = (
    (sf.RECONCILE_PLOT_PNG, "reconcile_measured_vs_predicted.png", "measured vs predicted, before and after", True),
    (sf.RECONCILE_MD, "reconcile.md", "the reconcile report", True),
    (sf.RECONCILE_ROWS_CSV, "reconcile_rows.csv", "measured and predicted values per experiment", True),
    (sf.RECONCILE_CANDIDATES_CSV, "reconcile_candidates.csv", "candidate effects", True),
    (sf.RECONCILE_JSON, "reconcile.json", "all numbers", False),
)

OLDER_LAYOUT = (
    "older layout: reconcile/ held the last reconcile's files, whichever file it was; a new reconcile writes "
    "reconcile/<file stem>/"
)


@dataclass(frozen=True)
class Run:
    """One reconcile run's folder (relative to the study folder); `stem`: its name (None: the older layout)."""

    folder: str
    stem: str | None = None

    @property
    def older(self) -> bool:
        return self.stem is None

    def name(self, as_name: str) -> str:
        """The report's name of one of its files: reconcile_<stem>_rows.csv, reconcile_<stem>.md ..."""
        if self.stem is None:
            return as_name
        return f"reconcile_{self.stem}{as_name.removeprefix('reconcile')}"


def runs(study_dir: Path) -> list[Run]:
    """The reconcile runs of a study folder: one per `reconcile/<stem>/` with a reconcile.json (by
    name), then the older single-folder layout's if present."""
    root = study_dir / sf.RECONCILE_DIR
    found = [
        Run(f"{sf.RECONCILE_DIR}/{p.parent.name}", p.parent.name)
        for p in sorted(root.glob(f"*/{sf.RECONCILE_JSON}"))
        if p.parent.is_dir()
    ]
    if any((root / name).is_file() for name, *_ in FILES):
        found.append(Run(sf.RECONCILE_DIR))
    return found


def _measured(data: dict[str, Any]) -> dict[str, Any]:
    """reconcile.json's `measured` record ({} when absent)."""
    measured = data.get("measured")
    return measured if isinstance(measured, dict) else {}


def _line(data: dict[str, Any], run: Run) -> str:
    """'<folder>/ (<file>; SYNTHETIC ...): verdict <verdict>: <words>' for one run."""
    measured = _measured(data)
    file = Path(str(measured["file"])).name if measured.get("file") else None
    marks = [m for m in (file, "SYNTHETIC data, made by a model" if measured.get("synthetic") else None) if m]
    head = f"{run.folder}/" + (f" ({'; '.join(marks)})" if marks else "")
    text = f"{head}: verdict {verdict_line(str(data.get('verdict')), str(data.get('words') or ''))}"
    return f"{text} ({OLDER_LAYOUT})" if run.older else text


def build(ctx: Context) -> tuple[Section, Facts]:
    headline: dict[str, object] = {}
    s = Section(KEY, "Reconcile: simulation vs measurement", ctx.cmd("bionic reconcile") + " --measured FILE")
    found = runs(ctx.study_dir)
    listed: list[dict[str, object]] = []
    complete = bool(found)
    for run in found:
        data = src.read_json_file(ctx.study_dir / run.folder / sf.RECONCILE_JSON)
        shown = []
        for name, as_name, caption, inline in FILES:
            target = run.name(as_name)
            if ctx.copy(f"{run.folder}/{name}", target):
                shown.append(name)
                where = "" if run.older else f" ({run.folder}/)"
                s.items.append(Item(target, caption + where, inline))
        complete = complete and bool(data) and sf.RECONCILE_PLOT_PNG in shown
        if data:
            s.notes.append(_line(data, run))
            listed.append(
                {
                    "folder": run.folder,
                    "verdict": data.get("verdict"),
                    "file": (data.get("measured") or {}).get("file")
                    if isinstance(data.get("measured"), dict)
                    else None,
                    "synthetic": bool((data.get("measured") or {}).get("synthetic"))
                    if isinstance(data.get("measured"), dict)
                    else False,
                }
            )
    if listed:
        headline["reconcile_verdict"] = (
            listed[0]["verdict"] if len(listed) == 1 else "; ".join(f"{r['folder']}: {r['verdict']}" for r in listed)
        )
        headline["reconcile_runs"] = listed
    if not s.items:
        s.todo.append(
            f"Not run yet (optional): compare with measurements. Produce with "
            f"{ctx.cmd('bionic reconcile')} --measured FILE."
        )
        return s, Facts(headline)
    s.status = "done" if complete else "partial"
    return s, Facts(headline)


SECTION = SectionSpec(
    KEY,
    "Reconcile",
    reads=tuple(f"{sf.RECONCILE_DIR}/*/{name}" for name, *_ in FILES)
    + tuple(f"{sf.RECONCILE_DIR}/{name}" for name, *_ in FILES),
    uses=(),
    build=build,
)
