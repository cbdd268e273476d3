"""`bionic bend`: one three-point bending simulation of the bonded stalk (prints E_eq)."""

from __future__ import annotations

from typing import Annotated

import typer

from bionic.commands.common import RUN_OPTIONS, SessionOptions, add_command, emit, session_options

ORDER = 20


@session_options(*RUN_OPTIONS)
def bend(
    options: SessionOptions,
    seed: Annotated[int, typer.Option("--seed", min=0, help="placement seed (0: unperturbed stalk)")] = 0,
    calibrated: Annotated[
        bool,
        typer.Option(
            "--calibrated", help="use the bond stiffness of the study's calibration.json (from `bionic calibrate`)"
        ),
    ] = False,
) -> None:
    """Simulate the three-point bending test; print E_eq = F L^3 / (48 S I) and write metrics.json."""
    session = options.open_session()  # a bad study fails here, before the workflow's imports
    from bionic.workflows.bending import bend_study

    result = bend_study(session, seed=seed, calibrated=calibrated)
    m = result.metrics

    def human() -> None:
        typer.echo(
            f"E_eq = {m['E_eq_Pa'] / 1e9:.4g} GPa (span {m['span_m'] * 1e3:g} mm, F/S = "
            f"{m['stiffness_N_per_m']:.5g} N/m, r^2 {m['stiffness_r2']:.5f}, I {m['modulus_section']} = "
            f"{m['second_moment_m4']:.4g} m^4); ideal bonded chain {m['ideal_modulus_Pa'] / 1e9:.4g} GPa; "
            f"k_n = {m['normal_stiffness_N_per_m3']:.4g}, k_t = {m['tangential_stiffness_N_per_m3']:.4g} N/m^3"
        )
        typer.echo(
            f"from the indenter travel (as a test machine sees it, with local indentation): "
            f"E_eq = {m['E_eq_crosshead_Pa'] / 1e9:.4g} GPa"
        )
        for note in m.get("notes", []):
            typer.echo(f"warning: {note}")
        for path in result.files.values():
            typer.echo(f"wrote {path}")

    emit(
        options.json,
        result.payload(),
        human,
        command="bend",
        study=session.study.name,
        headline_keys=("E_eq_Pa", "E_eq_stderr_Pa", "stiffness_N_per_m", "peak_force_N", "seed"),
    )


def register(app: typer.Typer) -> None:
    add_command(app, "bend", bend)
