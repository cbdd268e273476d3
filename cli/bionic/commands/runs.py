"""`bionic runs`: the table of all runs, rebuilt from the run folders alone."""

from __future__ import annotations

from typing import Annotated, Optional

import typer

from bionic.commands.common import DEFAULT_WORKSPACE, JsonOpt, WorkspaceOpt, console, emit

ORDER = 80


def runs(
    workspace: WorkspaceOpt = DEFAULT_WORKSPACE,
    kind: Annotated[Optional[str], typer.Option("--kind", help="only runs of this kind")] = None,
    csv: Annotated[Optional[str], typer.Option("--csv", help="also write the table to this CSV file")] = None,
    json_: JsonOpt = False,
) -> None:
    """List every run folder in the workspace with its status and parameters."""
    from bionic.engine.catalog import runs_table

    table = runs_table(workspace, kind=kind)
    if csv:
        table.to_csv(csv, index=False)
    payload = {"workspace": str(workspace), "count": int(len(table)),
               "by_status": table["status"].value_counts().to_dict() if len(table) else {},
               "csv": csv}

    def human() -> None:
        if table.empty:
            console.print(f"no runs in {workspace}")
            return
        shown = [c for c in ("study", "kind", "run", "status", "wall_time_s") if c in table.columns]
        console.print(table[shown].to_string(index=False))

    emit(json_, payload, human)


def register(app: typer.Typer) -> None:
    app.command("runs")(runs)
