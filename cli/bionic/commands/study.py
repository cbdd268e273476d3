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
    are skipped."""
    from bionic.workflows.study import plan_steps, run_study

    names = [name for name, _, _ in plan_steps(confirm)]
    for step in only or []:
        if step not in names:
            raise StudyError(f"--only {step!r}: steps are {', '.join(names)}")
    if not 0 <= confirm <= 50:
        raise StudyError(f"--confirm {confirm}: allowed 0 to 50")
    session = options.open_session()
    say = None if options.json else (lambda text: console().print(f"[bold]study[/bold] {text}"))
    result = run_study(session, confirm_runs=confirm, only=tuple(only or ()), progress=say)

    def human() -> None:
        for step in result.steps:
            console().print(f"{step.name:13s} {step.status:8s} {step.seconds:7.1f} s  {step.headline}")
        console().print(f"study folder: {result.study_dir}")

    emit(options.json, result.payload(), human, command="study", study=session.study.name)


def register(app: typer.Typer) -> None:
    add_command(app, "study", study)
