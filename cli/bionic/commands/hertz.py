"""`bionic hertz`: the paper's Hertz contact-area analysis (Fig. 7) for the study's inputs."""

from __future__ import annotations

import typer

from bionic.commands.common import STUDY_OPTIONS, SessionOptions, add_command, emit, notice, session_options

ORDER = 60


@session_options(*STUDY_OPTIONS)
def hertz(options: SessionOptions) -> None:
    """Contact area and peak pressure of stalk and grain on a flat plate and on one bump vs bump radius."""
    resolved = options.load_study()  # a bad study fails here, before the workflow's imports
    from bionic.study.folder import choose_folder
    from bionic.study_files import HERTZ_DIR
    from bionic.workflows.hertz import run_hertz

    folder = choose_folder(options.workspace, resolved, options.origin())  # this resolved study's own folder
    if folder.note:
        notice(folder.note)
    result = run_hertz(resolved, folder.folder / HERTZ_DIR)
    summary = result.summary

    def human() -> None:
        for body in ("stalk", "grain"):
            s, p = summary[body], summary["paper"][body]
            typer.echo(
                f"{body}: flat plate A = {s['flat_area_mm2']:.4g} mm^2 (p0 {s['flat_p0_MPa']:.4g} MPa); "
                f"one bump R = {s['bump_radius_min_mm']:g} -> {s['bump_radius_max_mm']:g} mm: "
                f"A = {s['bump_area_at_min_mm2']:.4g} -> {s['bump_area_at_max_mm2']:.4g} mm^2 "
                f"({s['bump_area_trend_with_radius']}), p0 = {s['bump_p0_at_min_MPa']:.4g} -> "
                f"{s['bump_p0_at_max_MPa']:.4g} MPa; flat -> bump(R max) {s['change_flat_to_bump_at_max_pct']:+.1f} % "
                f"[paper: {p['area_at_0_mm2']:g} -> {p['area_at_10_mm2']:g} mm^2, {p['change_pct']:+.1f} %]"
            )
        typer.echo("readings of the paper's 'area decreases as the bump radius grows from 0 to 10 mm':")
        for r in summary["readings"]:
            verdict = "gives a decrease" if r["gives_decrease"] else "no decrease"
            typer.echo(f"  {r['reading']}: {r['statement']} -> {verdict}: {r['physics']}")
        typer.echo(f"  {summary['limit_radius_to_zero']}")
        implied = summary["paper_implied_inputs"]
        grain = implied["grain_semi_axes_mm"]
        typer.echo(
            "paper's numbers under the endpoints reading would need (not used): grain semi-axes "
            + ("none of this shape" if grain is None else "[" + ", ".join(f"{v:.3g}" for v in grain) + "] mm")
            + f"; stalk Q/E* = {implied['stalk_load_over_modulus_m2']:.3g} m^2 (this study "
            f"{implied['stalk_load_over_modulus_ours_m2']:.3g}) with contact length "
            f"{implied['stalk_contact_length_mm']:.3g} mm"
        )
        for path in result.files.values():
            typer.echo(f"wrote {path}")

    stalk, grain = summary.get("stalk", {}), summary.get("grain", {})
    emit(
        options.json,
        summary,
        human,
        command="hertz",
        study=resolved.name,
        files={name: str(path) for name, path in result.files.items()},
        warnings=[folder.note] if folder.note else None,
        headline={
            "stalk_flat_area_mm2": stalk.get("flat_area_mm2"),
            "stalk_bump_area_at_max_mm2": stalk.get("bump_area_at_max_mm2"),
            "grain_flat_area_mm2": grain.get("flat_area_mm2"),
            "grain_bump_area_at_max_mm2": grain.get("bump_area_at_max_mm2"),
            "stalk_bump_area_trend_with_radius": stalk.get("bump_area_trend_with_radius"),
        },
    )


def register(app: typer.Typer) -> None:
    add_command(app, "hertz", hertz)
