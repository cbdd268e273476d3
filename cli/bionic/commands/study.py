"""`bionic study`: the whole paper workflow in one resumable command."""

from __future__ import annotations

from typing import Annotated

import typer

from bionic.commands.common import RUN_OPTIONS, SessionOptions, add_command, console, emit, session_options
from bionic.errors import StudyError

ORDER = 5


@session_options(*RUN_OPTIONS)
def study(
    options: SessionOptions,
    confirm: Annotated[int, typer.Option("--confirm", help="confirmation runs at the optimum")] = 2,
    only: Annotated[
        list[str] | None,
        typer.Option(
            "--only",
            metavar="STEP",
            help="run only this step (repeatable): calibrate, doe, optimize, optimize_wear, hertz, report",
        ),
    ] = None,
) -> None:
    """calibrate -> doe -> optimize (+confirm) -> optimize_wear (+confirm) -> hertz -> report; up-to-date steps
    are skipped. Ends with the calibrated stalk, the force and wear optimum and the report's path."""
    from rich.markup import escape

    from bionic.commands.text import summary_lines
    from bionic.workflows.study import plan_steps, run_study
    from bionic.workflows.study_summary import summarize_study

    names = [name for name, _, _ in plan_steps(confirm)]
    for step in only or []:
        if step not in names:
            raise StudyError(f"--only {step!r}: steps are {', '.join(names)}")
    if not 0 <= confirm <= 50:
        raise StudyError(f"--confirm {confirm}: allowed 0 to 50")
    session = options.open_session()
    say = None if options.json else (lambda text: console().print(f"[bold]study[/bold] {escape(text)}"))
    result = run_study(session, confirm_runs=confirm, only=tuple(only or ()), progress=say)
    summary = summarize_study(session.study, result.study_dir)

    def human() -> None:
        from rich import box
        from rich.table import Table

        table = Table(box=box.SIMPLE_HEAD, pad_edge=False)
        table.add_column("step", no_wrap=True)
        table.add_column("status", no_wrap=True)
        table.add_column(escape("time [s]"), justify="right", no_wrap=True)  # escaped: [s] is rich markup
        for step in result.steps:
            skipped = step.status == "skipped"
            table.add_row(
                step.name, "up to date" if skipped else step.status, "-" if skipped else f"{step.seconds:.1f}"
            )
        console().print(table)
        for line in summary_lines(summary):
            console().print(escape(line), highlight=False, soft_wrap=True)  # a path is never broken

    emit(
        options.json,
        result.payload(),
        human,
        command="study",
        study=session.study.name,
        headline=summary.headline(),
        files={name: str(path) for name, path in summary.files().items()},
    )


def register(app: typer.Typer) -> None:
    add_command(app, "study", study)
