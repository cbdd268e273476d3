"""`bionic wear-stages`: the wear test in stages on a plate whose bump caps wear flat."""

from __future__ import annotations

from typing import Annotated

import typer

from bionic.commands.common import RUN_OPTIONS, SessionOptions, add_command, emit, session_options

ORDER = 32


@session_options(*RUN_OPTIONS)
def wear_stages_command(
    options: SessionOptions,
    seed: Annotated[int, typer.Option("--seed", min=0, help="placement seed (0: unperturbed stalk)")] = 0,
    check_stages: Annotated[
        bool,
        typer.Option(
            "--check-stages",
            help="also run the loop at half the stages and compare every mechanism's end-of-test "
            "mass (within 2 %: docs/wear-evolving.md); writes wear_stages_convergence.csv",
        ),
    ] = False,
) -> None:
    """Run the wear test in wear.stages stages (each a sliding run on the plate the earlier stages
    wore; cached, a stopped loop resumes) and write wear_stages.csv (mass loss against time per
    plate and mechanism) and bump_heights.csv (height left per bump) in the study folder."""
    session = options.open_session()  # a bad study fails here, before the workflow's imports
    from bionic.workflows.wear_stages import STAGE_COUNT_TOLERANCE, run_wear_stages

    result = run_wear_stages(session, seed=seed, check_stage_count=check_stages)
    table = result.table
    end = table[table["stage"] == table["stage"].max()]
    final = {
        f"{row.plate}_{row.mechanism}_mass_loss_mg": float(row.mass_loss_mg) for row in end.itertuples(index=False)
    }
    touched = result.heights[result.heights["worn_depth_mm"] > 0]
    files = {"wear_stages": str(result.stages_csv), "bump_heights": str(result.heights_csv)}
    convergence = result.convergence
    warnings = result.stage_count_warnings()
    if result.convergence_csv is not None:
        files["stage_convergence"] = str(result.convergence_csv)
    payload = {
        "study": session.study.name,
        "stages": int(table["stage"].max()),
        "stage_law": session.study.wear.stage_law,
        "end_of_test": final,
        "bumps_worn": len(touched),
        "height_left_min_mm": float(result.heights["height_left_mm"].min()) if len(result.heights) else None,
        "summed_stage_volume_gap": result.volume_gap,
        "run_folders": [str(f) for f in result.folders],
        "files": files,
        "stage_count_converged": result.stage_count_converged,
        # json_plain (the envelope's) unwraps the frame's numpy scalars
        "stage_convergence": None if convergence is None else convergence.to_dict(orient="records"),
    }

    def human() -> None:
        typer.echo(
            f"{payload['stages']} stage(s), caps worn by {payload['stage_law']}; end of the test "
            f"({end['time_h'].iloc[0]:.4g} h):"
        )
        for mechanism in dict.fromkeys(end["mechanism"]):
            rows = end[end["mechanism"] == mechanism].set_index("plate")["mass_loss_mg"]
            ratio = rows["bumped"] / rows["smooth"] if rows["smooth"] > 0 else float("nan")
            typer.echo(
                f"  {mechanism:18s} bumped {rows['bumped']:.5g} mg, smooth {rows['smooth']:.5g} mg, "
                f"bumped/smooth {ratio:.4g}"
            )
        if len(touched):
            typer.echo(
                f"bumps worn: {len(touched)}, height left {touched['height_left_mm'].min():.4g}-"
                f"{touched['height_left_mm'].max():.4g} mm; summed stage volumes vs worn volume: "
                f"relative gap {result.volume_gap:.1e}"
            )
        if convergence is not None:
            for row in convergence.itertuples(index=False):
                typer.echo(
                    f"  {row.mechanism:18s} {row.stages_half} -> {row.stages} stages: {row.mass_loss_half_mg:.5g} -> "
                    f"{row.mass_loss_mg:.5g} mg ({100 * row.change:+.2f} %)"
                )
            typer.echo(
                f"stage count {'converged' if result.stage_count_converged else 'NOT converged'} "
                f"(every mechanism within {100 * STAGE_COUNT_TOLERANCE:g} %)"
            )
        for warning in warnings:
            typer.echo(f"warning: {warning}", err=True)
        for path in files.values():
            typer.echo(f"wrote {path}")

    emit(
        options.json,
        payload,
        human,
        command="wear-stages",
        study=session.study.name,
        files=files,
        headline={"stages": payload["stages"], "stage_count_converged": result.stage_count_converged, **final},
        warnings=warnings or None,
    )


def register(app: typer.Typer) -> None:
    add_command(app, "wear-stages", wear_stages_command)
