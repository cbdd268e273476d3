"""`bionic simulate`: one reciprocating sliding run on a smooth or bumped plate."""

from __future__ import annotations

import math
from typing import Annotated

import typer

from bionic.commands.common import RUN_OPTIONS, SessionOptions, add_command, emit, session_options
from bionic.errors import StudyError

ORDER = 30
PLATES = ("smooth", "bumped")


def _fmt(value: float | None) -> str:
    return "n/a" if value is None or (isinstance(value, float) and math.isnan(value)) else f"{value:.5g}"


@session_options(*RUN_OPTIONS)
def simulate_command(
    options: SessionOptions,
    plate: Annotated[
        str | None, typer.Option("--plate", help="smooth | bumped (default: the study's plate.kind)")
    ] = None,
    seed: Annotated[int, typer.Option("--seed", min=0, help="placement seed (0: unperturbed stalk)")] = 0,
    run_kind: Annotated[
        str,
        typer.Option(
            "--kind",
            help="a run kind of the sliding test: sliding, sliding_grit "
            "(third-body grit grains between stalk and plate, wear.grit_*), or any "
            "other registered one",
        ),
    ] = "sliding",
) -> None:
    """Simulate the stalk sliding back and forth under a constant load; print the run folder and
    its headline metrics (all of them in metrics.json)."""
    if plate is not None and plate not in PLATES:
        raise StudyError(f"--plate {plate!r}: allowed values are {', '.join(PLATES)}")
    session = options.open_session()  # a bad study fails here, before the run kinds' imports
    from bionic.kinds.sliding import FILES
    from bionic.workflows.sliding import headline as kind_headline
    from bionic.workflows.sliding import output_files, simulate, sliding_kinds

    allowed = sliding_kinds()
    if run_kind not in allowed:
        raise StudyError(f"--kind {run_kind!r}: allowed values are {', '.join(allowed)}")
    headline = kind_headline(run_kind)
    folder, metrics = simulate(session, plate_kind=plate, seed=seed, kind=run_kind)  # type: ignore[arg-type]
    files = output_files(session, folder, run_kind)
    kind = plate or session.study.plate.kind
    shown = {k: metrics.get(k) for k in headline}
    payload = {
        "study": session.study.name,
        "plate": kind,
        "representation": session.study.plate.representation,
        "run_folder": str(folder),
        "run_kind": run_kind,
        "metrics": shown,
        "calibrated_stalk": bool(metrics.get("calibrated_stalk", 0.0)),
        "files": {name: str(path) for name, path in files.items()},
    }

    def human() -> None:
        typer.echo(f"run folder: {folder}")
        typer.echo(
            f"plate: {kind} ({session.study.plate.representation}), stalk "
            f"{'calibrated' if payload['calibrated_stalk'] else 'from the study'}"
        )
        for key in headline:
            typer.echo(f"  {key:34s} {_fmt(metrics.get(key))}")
        metrics_file = FILES["metrics"]
        typer.echo(f"all metrics: {files.get(metrics_file, folder / metrics_file)}")

    emit(
        options.json,
        payload,
        human,
        command="simulate",
        study=session.study.name,
        headline={"run_folder": str(folder), "plate": kind, **shown},
    )


def register(app: typer.Typer) -> None:
    add_command(app, "simulate", simulate_command)
