"""`bionic doe`: run the study's design of experiments through the sliding simulation."""

from __future__ import annotations

from typing import Annotated

import typer

from bionic.commands.common import RUN_OPTIONS, SessionOptions, add_command, emit, session_options

ORDER = 40


@session_options(*RUN_OPTIONS)
def doe(
    options: SessionOptions,
    dry_run: Annotated[bool, typer.Option("--dry-run", help="only write design.csv (no engine runs)")] = False,
) -> None:
    """Run the design (default: 14-run face-centred CCD over D and S + the smooth plate); write results.csv."""
    session = options.open_session()  # a bad study fails here, before the workflow's imports
    from bionic.units import unit_of
    from bionic.workflows.doe import BASELINE, run_doe

    result = run_doe(session, dry_run=dry_run)
    payload = result.payload()
    payload["dry_run"] = dry_run

    def human() -> None:
        table = result.table
        shown = ["run", "std_order", "point_type", "seed", *result.factors]
        if result.response in table.columns:
            shown.append(result.response)
        shown.append("status")
        view = table[shown].copy()
        if "run_folder" in table.columns:
            view["folder"] = [p.rsplit("/", 1)[-1] for p in table["run_folder"]]
        units = {spec.name: unit_of(spec.path) for spec in session.study.design.factors}
        view = view.rename(columns={name: f"{name} [{unit}]" for name, unit in units.items() if unit})
        typer.echo(view.to_string(index=False, na_rep="-", float_format=lambda v: f"{v:.4g}"))
        base = result.baseline_value()
        if base is not None:
            typer.echo(f"{BASELINE} (smooth plate) {result.response} = {base:.4g}")
        for note in result.notes:
            typer.echo(f"note: {note}")
        for path in result.files.values():
            typer.echo(f"wrote {path}")
        if not dry_run:
            study_arg = f" {options.study}" if options.study is not None else ""
            typer.echo(f"next: bionic optimize{study_arg} --workspace {options.workspace}")

    emit(
        options.json,
        payload,
        human,
        command="doe",
        study=session.study.name,
        headline_keys=("runs", "design_runs", "response", "response_min", "response_max", "baseline"),
    )


def register(app: typer.Typer) -> None:
    add_command(app, "doe", doe)
