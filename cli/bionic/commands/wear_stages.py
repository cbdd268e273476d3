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
) -> None:
    """Run the wear test in wear.stages stages (each a sliding run on the plate the earlier stages
    wore; cached, a stopped loop resumes) and write wear_stages.csv (mass loss against time per
    plate and mechanism) and bump_heights.csv (height left per bump) in the study folder."""
    session = options.open_session()  # a bad study fails here, before the workflow's imports
    from bionic.workflows.wear_stages import run_wear_stages

    result = run_wear_stages(session, seed=seed)
    table = result.table
    end = table[table["stage"] == table["stage"].max()]
    final = {
        f"{row.plate}_{row.mechanism}_mass_loss_mg": float(row.mass_loss_mg) for row in end.itertuples(index=False)
    }
    touched = result.heights[result.heights["worn_depth_mm"] > 0]
    files = {"wear_stages": str(result.stages_csv), "bump_heights": str(result.heights_csv)}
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
        typer.echo(f"wrote {result.stages_csv}")
        typer.echo(f"wrote {result.heights_csv}")

    emit(
        options.json,
        payload,
        human,
        command="wear-stages",
        study=session.study.name,
        files=files,
        headline={"stages": payload["stages"], **final},
    )


def register(app: typer.Typer) -> None:
    add_command(app, "wear-stages", wear_stages_command)
