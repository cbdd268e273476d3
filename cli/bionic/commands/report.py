"""`bionic report`: the study's figures, tables and VTK in one self-contained HTML report."""

from __future__ import annotations

import shlex
from pathlib import Path
from typing import Annotated

import typer

from bionic.commands.common import (
    DEFAULT_WORKSPACE,
    STUDY_OPTIONS,
    SessionOptions,
    add_command,
    emit,
    notice,
    session_options,
)

#: = bionic.report.output.DEFAULT_DPI (not imported here: the app's import stays light; a test checks)
DEFAULT_DPI = 200

ORDER = 80


@session_options(*STUDY_OPTIONS)
def report(
    options: SessionOptions,
    out: Annotated[Path | None, typer.Option("--out", help="also write the HTML to this file")] = None,
    formats: Annotated[
        str, typer.Option("--format", metavar="png,svg,pdf", help="figure formats, comma-separated (PNG always)")
    ] = "png",
    dpi: Annotated[int, typer.Option("--dpi", metavar="N", help="resolution of the PNGs (50-1200)")] = DEFAULT_DPI,
) -> None:
    """Gather the study folder into <study>/report/: report.html (self-contained), PNG, CSV, VTK."""
    from bionic.report.html import STATUS_LABELS
    from bionic.report.output import FigureOptions
    from bionic.workflows.report import build_report, report_folder

    figures = FigureOptions.parse(formats, dpi)
    # the folder's own study (its study.json), not this command's defaults
    chosen = report_folder(options.workspace, options.load_study(), options.origin())
    for line in chosen.notes:
        notice(line)
    resolved = chosen.study
    # the inputs that made the folder: the command a missing part names writes into it
    workspace = str(options.workspace) if Path(options.workspace) != DEFAULT_WORKSPACE else None
    args = chosen.origin.args(workspace)
    result = build_report(
        resolved,
        chosen.study_dir,
        out=out,
        command_args=shlex.join(args),
        options=figures,
        study_file=chosen.origin.file,
        warnings=chosen.notes,
    )

    def human() -> None:
        for section in result.sections:
            typer.echo(f"{section.title}: {STATUS_LABELS[section.status]}")
            for line in section.problems:
                typer.echo(f"  problem: {line}")
            for line in section.todo:
                typer.echo(f"  {line}")
        typer.echo(f"wrote {result.html} ({len(result.files)} files in {result.report_dir})")
        if result.out is not None:
            typer.echo(f"wrote {result.out}")

    emit(options.json, result.payload(), human, command="report", study=resolved.name, headline=result.headline)


def register(app: typer.Typer) -> None:
    add_command(app, "report", report)
