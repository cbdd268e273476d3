"""`bionic plan --measured FILE`: which wear tests separate the mechanisms the measured rows leave
standing (docs/plan.md); the menu is the study's `plan` section."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from bionic.commands.common import RUN_OPTIONS, InputUncertaintyOpt, SessionOptions, add_command, emit, session_options
from bionic.errors import StudyError

ORDER = 71


@session_options(*RUN_OPTIONS)
def plan_command(
    options: SessionOptions,
    measured: Annotated[
        Path | None, typer.Option("--measured", help="CSV of measured wear rows (the reconcile's input)")
    ] = None,
    seed: Annotated[int, typer.Option("--seed", min=0, help="placement seed of the model's runs")] = 0,
    out: Annotated[
        Path | None, typer.Option("--out", help="output folder (default: <workspace>/<study>/plan/<file stem>)")
    ] = None,
    input_uncertainty: InputUncertaintyOpt = None,
) -> None:
    """Predict each menu test under every surviving wear mechanism and pick the fewest that separate them."""
    from bionic.workflows.plan import plan_measured

    if measured is None:
        raise StudyError("--measured: a CSV of measured wear rows is required (see docs/plan.md)")
    session = options.open_session()
    run = plan_measured(session, measured, out_dir=out, seed=seed, input_uncertainty_file=input_uncertainty)
    result = run.result
    p = {**result.payload(), "input_uncertainty": run.uncertainty}

    def human() -> None:
        for f in result.fits:
            typer.echo(f"  {f.words}")
        found = run.uncertainty
        parameters = found["parameters"] if found else []
        for prm in parameters if isinstance(parameters, list) else []:
            typer.echo(f"  with the unknown inputs: {prm['effect']}: {prm['words']}")
        c = result.criterion
        typer.echo(
            f"criterion: every pair separated at alpha {c.alpha:g} with power >= {c.power:g} (delta >= {c.delta:.2f})"
        )
        state = "separates every pair" if result.separated else "does NOT separate every pair"
        typer.echo(f"plan: {result.specimens} specimens, {state}; weakest power {result.power:.3f}")
        for line in result.table_lines():
            typer.echo(line)
        for (a, b), pw in result.pair_power.items():
            typer.echo(f"  {a} / {b}: delta {result.pair_delta[(a, b)]:.2f}, power {pw:.3f}")
        for note in result.notes:
            typer.echo(f"note: {note}")
        runs = result.engine_runs
        typer.echo(f"  engine runs: {runs['distinct_runs']} used, {runs['executed']} executed")
        for path in run.files.values():
            typer.echo(f"wrote {path}")

    emit(
        options.json,
        p,
        human,
        command="plan",
        study=session.study.name,
        files={name: str(path) for name, path in run.files.items()},
        headline_keys=("separated", "specimens", "power"),
    )


def register(app: typer.Typer) -> None:
    add_command(app, "plan", plan_command)
