"""`bionic runs`: the table of all runs, rebuilt from the run folders alone."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from bionic.commands.common import SessionOptions, add_command, emit, session_options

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


@session_options("workspace", "json")
def runs(
    options: SessionOptions,
    kind: Annotated[
        str | None, typer.Option("--kind", metavar="KIND", help="only runs of this kind (bending, sliding, probe)")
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
    payload = {"workspace": str(workspace), "rows": rows}

    def human() -> None:
        if table.empty:
            typer.echo(f"no runs in {workspace}")
            return
        shown = [c for c in COLUMNS if c in table.columns and c != "folder"]
        typer.echo(table[shown].to_string(index=False, na_rep="-", float_format=lambda v: f"{v:.4g}"))

    by_status = table["status"].value_counts().to_dict() if len(table) else {}
    emit(
        options.json,
        payload,
        human,
        command="runs",
        headline={"count": len(table), "by_status": by_status},
        files={"csv": csv} if csv else None,
    )


def register(app: typer.Typer) -> None:
    add_command(app, "runs", runs)
