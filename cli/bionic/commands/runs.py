"""`bionic runs`: the table of all runs, rebuilt from the run folders alone."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated, Any

import typer

from bionic.commands.common import BionicCommand, ClickContext, SessionOptions, add_command, emit, session_options

ORDER = 80


#: the columns of the table, CSV and JSON rows (then the run's parameters, param.*)
COLUMNS = (
    "study",
    "kind",
    "run",
    "status",
    "profile",
    "seed",
    "plate",
    "D_mm",
    "S_mm",
    "pitch_mm",
    "wall_time_s",
    "folder",
)

#: the table's headers for people: units in brackets, not in the names
HEADERS = {"D_mm": "D [mm]", "S_mm": "S [mm]", "pitch_mm": "pitch [mm]", "wall_time_s": "wall [s]"}


@session_options("workspace", "json")
def runs(
    options: SessionOptions,
    kind: Annotated[
        str | None, typer.Option("--kind", metavar="KIND", help="only runs of this kind (any registered kind)")
    ] = None,
    csv: Annotated[
        str | None, typer.Option("--csv", metavar="FILE", help="also write the table to this CSV file")
    ] = None,
) -> None:
    """List every run folder in the workspace: what it is (kind, design point D and S, plate,
    seed, profile), its status and wall time."""
    from bionic.engine.catalog import describe_runs
    from bionic.errors import StudyError

    workspace = Path(options.workspace)
    if not workspace.is_dir():
        raise StudyError(f"--workspace {workspace}: no such folder (give the workspace your runs went to)")
    table = describe_runs(workspace, kind=kind)
    ordered = [c for c in COLUMNS if c in table.columns] + [c for c in table.columns if c not in COLUMNS]
    table = table[ordered] if len(table) else table
    if csv:
        table.to_csv(csv, index=False)
    rows = [{k: v for k, v in row.items() if k in COLUMNS} for row in table.to_dict(orient="records")]
    for row in rows:  # printed paths are absolute
        if isinstance(row.get("folder"), str):
            row["folder"] = os.path.abspath(row["folder"])
    studies = sorted({str(s) for s in table["study"].dropna()}) if "study" in table.columns else []
    payload = {"workspace": os.path.abspath(workspace), "studies": studies, "rows": rows}

    def human() -> None:
        if table.empty:
            typer.echo(f"no runs in {workspace}")
            return
        shown = [c for c in COLUMNS if c in table.columns and c != "folder" and table[c].notna().any()]
        view = table[shown].rename(columns=HEADERS)
        wall = HEADERS["wall_time_s"]
        formatters = {wall: lambda v: "-" if v != v else f"{v:.1f}"} if wall in view.columns else None
        typer.echo(view.to_string(index=False, na_rep="-", float_format=lambda v: f"{v:.4g}", formatters=formatters))

    by_status = table["status"].value_counts().to_dict() if len(table) else {}
    emit(
        options.json,
        payload,
        human,
        command="runs",
        study=studies[0] if len(studies) == 1 else (",".join(studies) or None),
        headline={"count": len(table), "by_status": by_status, "studies": studies},
        files={"csv": csv} if csv else None,
    )


class RunsCommand(BionicCommand):
    """`runs -h` names the kinds the registry knows (read when the help is shown, so the app's
    start stays light)."""

    def format_options(self, ctx: ClickContext, formatter: Any) -> None:
        from typer.core import TyperOption

        from bionic.kinds import registry

        for param in self.get_params(ctx):
            if isinstance(param, TyperOption) and param.name == "kind":
                param.help = f"only runs of this kind: {', '.join(registry.names())}"
        super().format_options(ctx, formatter)


def register(app: typer.Typer) -> None:
    add_command(app, "runs", runs, cls=RunsCommand)
