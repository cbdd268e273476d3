"""`bionic optimize`: Design-Expert-like fit summary, ANOVA and optimum of a response surface."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from bionic.commands.common import RUN_OPTIONS, SessionOptions, add_command, emit, session_options
from bionic.errors import StudyError

ORDER = 45


@session_options(*RUN_OPTIONS)
def optimize(
    options: SessionOptions,
    data: Annotated[Path | None, typer.Option("--data", help="any CSV instead of the study's results.csv")] = None,
    factors: Annotated[str | None, typer.Option("--factors", help="factor columns, e.g. D,S (with --data)")] = None,
    response: Annotated[str | None, typer.Option("--response", help="response column(s), e.g. y or y,z")] = None,
    range_: Annotated[
        list[str] | None,
        typer.Option("--range", help="coding range NAME=LOW:HIGH (repeatable; default: the data's min/max)"),
    ] = None,
    model: Annotated[
        str | None, typer.Option("--model", help="auto | linear | 2fi | quadratic | cubic | reduced-cubic")
    ] = None,
    goal: Annotated[
        str | None, typer.Option("--goal", help="min | max | target[:VALUE] (one per response, comma-separated)")
    ] = None,
    target: Annotated[float | None, typer.Option("--target", help="target value for --goal target")] = None,
    backward: Annotated[bool, typer.Option("--backward", help="backward elimination of insignificant terms")] = False,
    alpha_out: Annotated[float, typer.Option("--alpha-out", help="p-value above which --backward drops a term")] = 0.1,
    out: Annotated[
        Path | None,
        typer.Option(
            "--out",
            help="output folder (default: the study's folder for "
            "the design response, <study>/responses/<name>/ "
            "for another single response)",
        ),
    ] = None,
    confirm: Annotated[int, typer.Option("--confirm", help="run N confirmation simulations at the optimum")] = 0,
    allow_flat: Annotated[
        bool,
        typer.Option(
            "--allow-flat",
            help="optimise a flat response (spread within its replicate scatter or below 1 % of its mean)",
        ),
    ] = False,
) -> None:
    """Fit candidate models, print the fit summary, ANOVA, coefficients and the optimum.

    Writes optimum.json and the plots."""
    from bionic.workflows import optimize as flow

    session = options.open_session()
    responses = flow.parse_list(response, "--response")
    factor_list = flow.parse_list(factors, "--factors")
    fit_options: dict[str, object] = {
        "backward": backward,
        "alpha_out": alpha_out,
        "on_flat": "report" if allow_flat else "refuse",
    }
    if model is not None:
        fit_options["model"] = model
    if not 0 < alpha_out < 1:
        raise StudyError(f"--alpha-out {alpha_out}: must be between 0 and 1")
    if data is not None and factor_list:
        goals = flow.parse_goals(goal or "min", target, max(1, len(responses)))
        request = flow.csv_request(data, factor_list, responses, goals, flow.parse_ranges(range_), **fit_options)
        out_dir = out or data.resolve().parent
    else:
        if factor_list:
            raise StudyError("--factors is for --data FILE; a study's factors come from its design section")
        count = max(1, len(responses))
        study_goals = flow.parse_goals(goal, target, count) if goal else None
        request = flow.study_request(session, responses or None, study_goals, data_path=data, **fit_options)
        if range_:
            request.ranges = {**(request.ranges or {}), **(flow.parse_ranges(range_) or {})}
        out_dir = out or flow.study_out_dir(session, request.responses)
    out_dir = Path(out_dir)
    own_design = not (data is not None and factor_list)  # a study's own design: its region can be shifted and run
    report = flow.analyze(request, out_dir, study=session.study if own_design else None)
    if confirm:
        flow.confirm(session, report, confirm)
    payload = report.payload()

    def human() -> None:
        typer.echo(flow.render_text(report), nl=False)

    emit(
        options.json,
        payload,
        human,
        command="optimize",
        study=session.study.name,
        headline_keys=(
            "response",
            "model",
            "r2",
            "adj_r2",
            "pred_r2",
            "optimum",
            "predicted",
            "interval",
            "on_edge",
            "baseline",
            "change_vs_baseline_percent",
        ),
    )


def register(app: typer.Typer) -> None:
    add_command(app, "optimize", optimize)
