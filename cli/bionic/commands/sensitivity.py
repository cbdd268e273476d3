"""`bionic sensitivity`: the Morris sensitivity of the wear headline to the inputs the paper never
reports (docs/sensitivity.md); the inputs and ranges are the study's `sensitivity` section."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from bionic.commands.common import RUN_OPTIONS, SessionOptions, add_command, emit, session_options

ORDER = 72


@session_options(*RUN_OPTIONS)
def sensitivity_command(
    options: SessionOptions,
    out: Annotated[Path | None, typer.Option("--out", help="output folder (default: the study folder)")] = None,
) -> None:
    """Sample the unreported inputs (Morris), run smooth + bumped per sample, write sensitivity.json/.csv."""
    session = options.open_session()  # a bad study fails here, before the workflow's imports
    from bionic.workflows.sensitivity import run_sensitivity

    say = (lambda line: None) if options.json else typer.echo
    run = run_sensitivity(session, out_dir=out, say=say)
    result = run.result
    p = result.payload()

    def human() -> None:
        typer.echo("Morris mu* per response (change over the input's whole range):")
        names = [i.name for i in result.inputs]
        typer.echo(f"  {'response':24s} " + " ".join(f"{n:>14s}" for n in names))
        for response in dict.fromkeys(i.response for i in result.indices):
            row = {i.input: i.mu_star for i in result.indices if i.response == response}
            typer.echo(f"  {response:24s} " + " ".join(f"{row[n]:14.4g}" for n in names))
        for s in result.parameters:
            pairs = zip(result.variant_labels, s.disc_differences, strict=False)
            moves = ", ".join(f"{label}: {d:+.3g}" for label, d in pairs)
            typer.echo(
                f"  {s.symbol} ({s.effect}): base {s.base:.4g} {s.unit}, sd inputs {s.sd_inputs:.3g}, "
                f"seed {s.sd_seed:.3g}, discretisation {s.sd_disc:.3g}"
                + (f" (variant - base: {moves})" if moves else "")
                + f", combined {s.sd_total:.3g} ({s.defined_samples}/{s.samples} samples reach -64 %)"
            )
        for note in result.notes:
            typer.echo(f"note: {note}")
        r = result.runs
        typer.echo(f"  engine runs: {r['distinct_runs']} used, {r['executed']} executed, {r['cached']} cached")
        for path in run.files.values():
            typer.echo(f"wrote {path}")

    emit(
        options.json,
        p,
        human,
        command="sensitivity",
        study=session.study.name,
        files={name: str(path) for name, path in run.files.items()},
        headline={"parameters": {s.effect: s.sd_total for s in result.parameters}},
    )


def register(app: typer.Typer) -> None:
    add_command(app, "sensitivity", sensitivity_command)
