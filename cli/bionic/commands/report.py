"""`bionic report`: the study's figures, tables and VTK in one self-contained HTML report."""

from __future__ import annotations

import shlex
from pathlib import Path
from typing import Annotated, Optional

import typer

from bionic.commands.common import DEFAULT_WORKSPACE, JsonOpt, ProfileOpt, SetOpt, StudyArg, WorkspaceOpt, emit

#: = bionic.report.output.DEFAULT_DPI (not imported here: the app's import stays light; a test checks)
DEFAULT_DPI = 200

ORDER = 80


def report(
    study: StudyArg = None,
    set_: SetOpt = None,
    profile: ProfileOpt = None,
    workspace: WorkspaceOpt = DEFAULT_WORKSPACE,
    out: Annotated[Optional[Path], typer.Option("--out", help="also write the HTML to this file")] = None,
    formats: Annotated[str, typer.Option("--format", metavar="png,svg,pdf",
                                         help="figure formats, comma-separated (PNG always)")] = "png",
    dpi: Annotated[int, typer.Option("--dpi", metavar="N", help="resolution of the PNGs (50-1200)")] = DEFAULT_DPI,
    json_: JsonOpt = False,
) -> None:
    """Gather the study folder into <study>/report/: report.html (self-contained), PNG, CSV, VTK."""
    from bionic.engine.run import safe_folder
    from bionic.report.html import STATUS_LABELS
    from bionic.report.output import FigureOptions
    from bionic.study import load_study
    from bionic.workflows.report import build_report

    options = FigureOptions.parse(formats, dpi)
    resolved = load_study(study, profile=profile, overrides=list(set_ or []))
    study_dir = safe_folder(workspace, resolved.name)
    args = [str(study)] if study is not None else []
    if Path(workspace) != DEFAULT_WORKSPACE:
        args += ["--workspace", str(workspace)]
    if profile:
        args += ["--profile", profile]
    for item in set_ or []:
        args += ["--set", item]
    result = build_report(resolved, study_dir, out=out, command_args=shlex.join(args), options=options,
                          study_file=str(study) if study is not None else None)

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

    emit(json_, result.payload(), human, command="report", study=resolved.name, headline=result.headline)


def register(app: typer.Typer) -> None:
    app.command("report")(report)
