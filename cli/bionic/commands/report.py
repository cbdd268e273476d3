"""`bionic report`: the study's figures, tables and VTK in one self-contained HTML report."""

from __future__ import annotations

import shlex
from pathlib import Path
from typing import Annotated

import typer

from bionic.commands.common import DEFAULT_WORKSPACE, STUDY_OPTIONS, SessionOptions, add_command, emit, session_options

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
    from bionic.engine.run import safe_folder
    from bionic.report.html import STATUS_LABELS
    from bionic.report.output import FigureOptions
    from bionic.workflows.report import build_report

    figures = FigureOptions.parse(formats, dpi)
    resolved = options.load_study()
    study_dir = safe_folder(options.workspace, resolved.name)
    args = [str(options.study)] if options.study is not None else []
    if Path(options.workspace) != DEFAULT_WORKSPACE:
        args += ["--workspace", str(options.workspace)]
    if options.profile:
        args += ["--profile", options.profile]
    for item in options.overrides:
        args += ["--set", item]
    result = build_report(
        resolved,
        study_dir,
        out=out,
        command_args=shlex.join(args),
        options=figures,
        study_file=str(options.study) if options.study is not None else None,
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
