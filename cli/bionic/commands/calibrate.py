"""`bionic calibrate`: bond stiffnesses from simulated three-point bending and a response surface."""

from __future__ import annotations

import typer

from bionic.commands.common import RUN_OPTIONS, SessionOptions, add_command, emit, session_options

ORDER = 21


@session_options(*RUN_OPTIONS)
def calibrate(
    options: SessionOptions,
) -> None:
    """CCD over the bond normal/tangential stiffness, fit E_eq, solve for the target, verify."""
    session = options.open_session()  # a bad study fails here, before the workflow's imports
    from bionic.commands.text import sig
    from bionic.workflows.calibrate import run_calibration

    result = run_calibration(session)
    s = result.summary

    def human() -> None:
        fit = s["fit"]
        typer.echo(
            f"calibrated bond stiffness: k_n = {sig(s['normal_stiffness_N_per_m3'], 4, 'N/m^3')}, "
            f"k_t = {sig(s['tangential_stiffness_N_per_m3'], 4, 'N/m^3')} (target E_eq "
            f"{s['target_modulus_Pa'] / 1e9:.5g} GPa, predicted {s['predicted_modulus_Pa'] / 1e9:.5g} GPa)"
        )
        if s.get("verified_modulus_Pa") is not None:
            typer.echo(
                f"verification run: E_eq = {s['verified_modulus_Pa'] / 1e9:.5g} GPa, error "
                f"{100 * s['relative_error']:+.3f} % (tolerance {100 * s['tolerance']:g} %)"
            )
        typer.echo(
            f"fit ({s['design']['model']}, {s['runs']} runs): R^2 {fit['r2']:.5f}, adj R^2 "
            f"{fit['adj_r2']:.5f}, pred R^2 {fit['pred_r2']:.5f}, lack of fit p {fit['lack_of_fit_p']:.3g}"
        )
        for name, e in s["effects"].items():
            typer.echo(
                f"  {name}: ANOVA p {e['p_main_effect']:.3g}, moves E_eq by {e['effect_percent']:.3g} % over its range"
            )
        typer.echo(s["identifiability"])
        for warning in s.get("fit_warnings", []):
            typer.echo(f"warning: {warning}")
        typer.echo(f"engine wall time {s['engine_wall_time_s']:.1f} s (summed over runs)")
        for path in result.files.values():
            typer.echo(f"wrote {path}")

    emit(
        options.json,
        result.payload(),
        human,
        command="calibrate",
        study=session.study.name,
        headline_keys=(
            "normal_stiffness_N_per_m3",
            "tangential_stiffness_N_per_m3",
            "target_modulus_Pa",
            "verified_modulus_Pa",
            "relative_error",
            "within_tolerance",
        ),
    )


def register(app: typer.Typer) -> None:
    add_command(app, "calibrate", calibrate)
