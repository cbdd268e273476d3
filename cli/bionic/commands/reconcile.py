"""`bionic reconcile STUDY --measured FILE`: find where the simulation and the measurements
disagree, name the missing effect, add it with its fitted parameter, show the gap shrink."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from bionic.commands.common import RUN_OPTIONS, InputUncertaintyOpt, SessionOptions, add_command, emit, session_options
from bionic.errors import StudyError

ORDER = 70


@session_options(*RUN_OPTIONS)
def reconcile_command(
    options: SessionOptions,
    measured: Annotated[
        Path | None, typer.Option("--measured", help="CSV of measured experiments (docs/reconcile.md)")
    ] = None,
    u_rel: Annotated[
        float | None,
        typer.Option("--u-rel", help="relative standard uncertainty of every value without u_ column or replicates"),
    ] = None,
    effects: Annotated[
        str | None, typer.Option("--effects", help="comma-separated effect names to try (default: the whole library)")
    ] = None,
    alpha: Annotated[float, typer.Option("--alpha", help="significance level of the gap and nested tests")] = 0.01,
    bic_margin: Annotated[float, typer.Option("--bic-margin", help="delta BIC that counts as clearly better")] = 6.0,
    max_effects: Annotated[
        int,
        typer.Option(
            "--max-effects",
            min=1,
            max=3,
            help="forward selection: at most this many effects are adopted (each on the reconciled model)",
        ),
    ] = 2,
    seed: Annotated[int, typer.Option("--seed", min=0, help="placement seed of the model's runs")] = 0,
    out: Annotated[
        Path | None, typer.Option("--out", help="output folder (default: <workspace>/<study>/reconcile)")
    ] = None,
    no_recheck: Annotated[
        bool, typer.Option("--no-recheck", help="skip the re-simulation with the fitted effect")
    ] = False,
    list_effects: Annotated[bool, typer.Option("--list-effects", help="print the effect library and exit")] = False,
    input_uncertainty: InputUncertaintyOpt = None,
) -> None:
    """Compare the model with measured data, name the missing effect, refit and re-simulate."""
    if list_effects:
        from bionic.reconcile.effects import LIBRARY
        from bionic.reconcile.scales import SCALES

        base = options.load_study()
        cards = [e.card(base) for e in LIBRARY.values()]
        scales = list(SCALES.values())

        def show() -> None:
            for c in cards:
                typer.echo(f"{c['name']}: {c['title']} -- {c['description']}")
                typer.echo(
                    f"    parameter {c['symbol']} = {c['parameter']} [{c['unit']}], prior {c['prior']}; "
                    f"kinds {', '.join(c['kinds'])}; changes {c['changes_study']}; cost {c['engine_cost']}"
                )
            for sc in scales:
                typer.echo(
                    f"scale {sc.name}: {sc.title} ({sc.field}) calibrates {', '.join(sc.responses)} on "
                    f"{sc.reference_words}; {sc.why}"
                )

        emit(
            options.json,
            {
                "effects": cards,
                "scales": [
                    {
                        "name": sc.name,
                        "field": sc.field,
                        "responses": list(sc.responses),
                        "reference": sc.reference_words,
                        "why": sc.why,
                    }
                    for sc in scales
                ],
            },
            show,
            command="reconcile",
            headline={"effects": [c["name"] for c in cards]},
        )
        return
    if measured is None:
        raise StudyError("--measured: a CSV of measured experiments is required (see docs/reconcile.md)")
    if not 0 < alpha < 0.5:
        raise StudyError(f"--alpha {alpha}: must be in (0, 0.5)")
    if bic_margin <= 0:
        raise StudyError(f"--bic-margin {bic_margin}: must be > 0")
    # the CSV first, with only its reader loaded (~1 s): a bad file gets its one-line error
    # before the workflow's import (statsmodels, scipy.stats, the run kinds: ~3 s)
    from bionic.reconcile.measured import read_measured

    data = read_measured(measured, u_rel=u_rel)
    from bionic.reconcile.words import number, verdict_line
    from bionic.reconcile.workflow import ReconcileOptions, reconcile

    names = [e.strip() for e in effects.split(",") if e.strip()] if effects else None
    session = options.open_session()
    settings = ReconcileOptions(
        alpha=alpha,
        bic_margin=bic_margin,
        seed=seed,
        effects=names,
        u_rel=u_rel,
        out_dir=out,
        recheck=not no_recheck,
        max_effects=max_effects,
        input_uncertainty=input_uncertainty,
    )
    result = reconcile(session, data, settings)
    p = result.payload()

    def human() -> None:
        if p["measured"].get("synthetic"):
            typer.echo("SYNTHETIC data (data_origin = synthetic: made by a model, not measured)")
        typer.echo(verdict_line(p["verdict"], p["words"]))
        for s in p.get("adapted_effects", []):
            typer.echo(f"  range adapted: {s['effect']}: {s['reason']}")
        for s in p.get("skipped_effects", []):
            typer.echo(f"  not tried: {s['effect']} ({s['reason']})")
        for sc in p["scales"]:
            typer.echo(f"  calibrated {sc['words']}")
        for label, gap in (("before", p["gap_before"]), ("after", p["gap_after"])):
            if gap is None:
                continue
            for name, g in gap["per_response"].items():
                dof = " (no degree of freedom left)" if gap.get("dof") == 0 else ""
                typer.echo(
                    f"  {label:6s} {name}: RMSE {number(g['rmse'], '.4g')} ({number(100 * g['rmse_relative'])} %), "
                    f"bias {number(g['bias'], '.4g')}, max |z| {number(gap['max_abs_z'])}, "
                    f"chi2/dof {number(gap['chi2_per_dof'])}{dof}"
                )
        found = p.get("input_uncertainty")
        if found:
            for prm in found["parameters"]:
                typer.echo(f"  {prm['effect']}: {prm['words']}")
        runs = p["engine_runs"]
        typer.echo(
            f"  engine runs: {runs['distinct_runs']} used, {runs['executed']} executed, "
            f"{runs['reused_from_cache']} cached"
        )
        for path in result.files.values():
            typer.echo(f"wrote {path}")

    emit(
        options.json,
        p,
        human,
        command="reconcile",
        study=session.study.name,
        files={name: str(path) for name, path in result.files.items()},
        headline_keys=("verdict", "words"),
    )


def register(app: typer.Typer) -> None:
    add_command(app, "reconcile", reconcile_command)
