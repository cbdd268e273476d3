"""Which plate: the smooth, the force-optimal and the wear-optimal plate in one table and figure
(both responses predicted and confirmed at each), with the wear mechanism named and plain
Archard's caveat (bionic study, or bionic optimize for each response with --confirm)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import pandas as pd

from bionic import rsm
from bionic import study_files as sf
from bionic.errors import BionicError
from bionic.report import figures as fg
from bionic.report import front, labels
from bionic.report import mechanism_ranking as mr
from bionic.report import plates as pl
from bionic.report import sources as src
from bionic.report.context import Context, Facts, Finding, JsonDoc, SectionSpec, file_prefix, g
from bionic.report.html import Item, Section
from bionic.report.refit import refit_design
from bionic.units import unit_of

KEY = "plates"


def folder_note(response: str) -> str:
    """Where a single response's analysis lives, as the report names it."""
    return f"{sf.RESPONSES_DIR}/{response}/{sf.OPTIMUM_JSON}"


def build(ctx: Context) -> tuple[Section, Facts]:
    """Which plate: the smooth, the force-optimal and the wear-optimal plate in one table and
    figure (both responses predicted and confirmed at each), with the wear mechanism named."""
    inp = ctx.inputs
    wear = inp.wear_response
    wear_optimum = inp.wear_optimum
    s = Section(KEY, "Which plate: smooth, force-optimal and wear-optimal", ctx.cmd("bionic study"))
    if wear == "none":
        s.todo.append(
            "Switched off: design.wear_response is none, so only the design response is optimised. "
            f"Produce with {ctx.cmd('bionic study')} --set design.wear_response=COLUMN."
        )
        return s, Facts()
    force = inp.response
    if not inp.optimum:
        s.todo.append(
            f"Not run yet: the design response's optimum. Produce with {ctx.cmd('bionic optimize')} "
            "--confirm 2 (or bionic study)."
        )
    if wear_optimum and wear_optimum.get("goal") != "min":
        s.notes.append(
            f"{folder_note(wear)} holds an optimum for goal {wear_optimum.get('goal')!r}, "
            "not the least wear: not shown as the wear-optimal plate."
        )
        wear_optimum = None
    if not wear_optimum:
        s.todo.append(
            f"Not run yet: the wear optimum ({wear}). Produce with {ctx.cmd('bionic optimize')} "
            f"--response {wear} --goal min --confirm 2 (or bionic study)."
        )
    if not inp.optimum or not wear_optimum:
        s.status = "partial" if inp.optimum or wear_optimum else "missing"
        return s, Facts()
    surfaces: dict[str, rsm.ResponseSurface | None] = {}
    for role, optimum, response in (("force", inp.optimum, force), ("wear", wear_optimum, wear)):
        try:
            surfaces[role] = refit_design(optimum, inp.results, ctx.study, response)[0]
        except (BionicError, KeyError, ValueError, TypeError, IndexError) as exc:
            surfaces[role] = None
            s.notes.append(f"{labels.describe(response)}: not predicted at the other optimum ({exc})")
    factors = [(f.name, unit_of(f.path)) for f in ctx.study.design.factors]
    table, runs = pl.which_plate_table(
        force,
        wear,
        factors,
        force_optimum=pl.Optimum(inp.optimum, inp.confirmation),
        wear_optimum=pl.Optimum(wear_optimum, inp.wear_confirmation),
        surfaces=surfaces,
        results=inp.results,
    )
    columns = pl.columns_for(force, wear)
    factor_columns = [f"{n}_{u}" if u else n for n, u in factors]
    ctx.figure(
        fg.plates_figure,
        "which_plate.png",
        table,
        runs,
        columns=columns,
        labels_by_role={"force": labels.label(force), "wear": labels.label(wear)},
        factor_columns=factor_columns,
    )
    s.items.append(
        Item(
            "which_plate.png",
            "The smooth, the force-optimal and the wear-optimal plate: (a) "
            f"{labels.describe(force)}, (b) {labels.describe(wear)}; bars: mean of the runs at the "
            "plate (confirmation runs; smooth: its baseline run), dots: single runs, diamonds: the "
            "response surface's prediction with its 95 % prediction interval of one run, text: "
            "change vs smooth (of the runs; hatched bar: no run, the prediction's)",
        )
    )
    s.items.append(
        Item(
            ctx.csv(pl.summary_table(table, force, wear), "which_plate_summary.csv"),
            "the three plates: factors, both responses predicted [95 % prediction interval of one "
            "run], the mean of the confirmation runs (smooth: its baseline run), change vs smooth "
            "(of the runs; of the prediction in brackets), edge of the design region",
            full=True,
        )
    )
    s.items.append(Item(ctx.csv(table, "which_plate.csv"), "the same as numbers, one column each", inline=False))
    s.items.append(
        Item(ctx.csv(runs, "which_plate_runs.csv"), "every run shown (plate, response, value)", inline=False)
    )
    ranking = mr.rank_plates(
        inp.results, (("force-optimal", inp.confirmation), ("wear-optimal", inp.wear_confirmation))
    )
    if not ranking.table.empty:
        ctx.figure(fg.mechanism_ranking_figure, "which_plate_mechanisms.png", ranking.table)
        s.items.append(
            Item(
                "which_plate_mechanisms.png",
                "The same plates under each wear mechanism side by side: mass loss over the smooth "
                "plate's under the same law (bars; the ratio is each law's prediction, the level is "
                "not), * = least wear (tied within the runs' scatter share it). Each law at the "
                "parameter that gives the paper's -64 % on the design run nearest the paper's plate",
            )
        )
        s.items.append(
            Item(
                ctx.csv(ranking.table, "which_plate_mechanisms.csv"),
                "each plate under each mechanism: parameter and where it comes from, runs, mean "
                "mass loss, change vs smooth, rank (1 = least wear), tied plates, and for a law whose "
                "caps wear flat the least fraction of its height a touched bump keeps at the end of the test",
                inline=False,
            )
        )
        s.notes.append(ranking.sentence())
    s.notes += ranking.left_out
    folder = sf.response_dir(Path("."), wear).as_posix()
    if ctx.copy(f"{folder}/{sf.CONFIRMATION_CSV}", "wear_confirmation.csv"):
        s.items.append(Item("wear_confirmation.csv", "confirmation runs at the wear optimum", inline=False))
    if ctx.copy(f"{folder}/{sf.FIT_REPORT_TXT}", "wear_fit_report.txt"):
        s.items.append(Item("wear_fit_report.txt", f"the whole analysis of {wear} (bionic optimize)", inline=False))
    mech = pl.mechanism_of(wear, ctx.study.wear.pressure_exponent, ctx.study.wear.engagement_length_mm)
    s.notes.append(
        f"force response: {labels.label(force)}; wear response: {labels.label(wear)} = {mech.describe()} "
        f"at the study's K (a scale: only its ratio to the smooth plate is a prediction)"
    )
    s.notes.append(f"{mech.key}: {mech.discretisation()} (docs/wear-mechanisms.md)")
    ratio = pl.archard_ratio(pl.Optimum(wear_optimum, inp.wear_confirmation), inp.results)
    s.notes.append("caveat: " + front.plain_archard_caveat(ratio, mech.name))
    separation = pl.wear_separation(table, force, wear)
    if separation is not None:
        s.notes.append(pl.separation_text(separation, labels.unit(wear)))
    for plate, role, mean, low, high in pl.outside_interval(table, force, wear):
        response = force if role == "force" else wear
        s.notes.append(
            f"{plate}: the confirmation runs' mean of {labels.describe(response)} ({g(mean)} "
            f"{labels.unit(response)}) lies outside the 95 % prediction interval of one run "
            f"[{g(low)}, {g(high)}]: the surface mispredicts this plate"
        )
    idle_by_plate = {
        plate: _optimum_notes(ctx, s, plate, opt, folder_rel)
        for plate, opt, folder_rel in (("force-optimal", inp.optimum, "."), ("wear-optimal", wear_optimum, folder))
    }
    headline = _headline(wear, mech, wear_optimum, ratio, separation, table, columns)
    s.status = "done" if inp.wear_confirmation is not None and inp.confirmation is not None else "partial"
    if s.status == "partial":
        s.todo.append(
            "Partly missing: confirmation runs at an optimum. Produce with "
            f"{ctx.cmd('bionic study')} (or bionic optimize ... --confirm 2)."
        )
    finding = front.which_plate_finding(table, str(inp.optimum.get("response")), mech, ratio, separation, idle_by_plate)
    headline["wear_ranking_flips_between_mechanisms"] = ranking.flips if ranking.best_by_mechanism else None
    headline["least_wear_plate_by_mechanism"] = dict(ranking.best_by_mechanism)
    findings = [finding]
    if ranking.best_by_mechanism:
        findings.append(
            Finding(
                "Which plate, by mechanism",
                ranking.sentence(),
                "the mechanisms' parameters are set by the paper's -64 % on one plate; which mechanism "
                "acts is not known (bionic reconcile: ambiguous on the paper's rows; bionic plan)",
            )
        )
    return s, Facts(headline, tuple(findings))


def _headline(
    wear: str,
    mech: pl.Mechanism,
    wear_optimum: JsonDoc,
    ratio: float,
    separation: pl.Separation | None,
    table: pd.DataFrame,
    columns: Mapping[str, str],
) -> dict[str, object]:
    """The section's numbers for --json: the wear optimum, its mechanism, and both changes vs smooth
    (confirmed and predicted) at each optimum."""
    rows = table.set_index("plate")
    headline: dict[str, object] = {
        "wear_response": wear,
        "wear_mechanism": mech.describe(),
        "wear_discretisation_flagged": mech.flagged,
        "wear_optimum": wear_optimum.get("x"),
        "wear_optimum_predicted": wear_optimum.get("predicted"),
        "wear_optimum_interval": wear_optimum.get("interval"),
        "wear_optimum_on_edge": wear_optimum.get("on_edge"),
        "archard_ratio_at_wear_optimum": ratio,
        "wear_optima_separated": separation.separated if separation else None,
    }
    for plate in ("force-optimal", "wear-optimal"):
        if plate in rows.index:
            key = plate.replace("-", "_")
            for role in ("force", "wear"):
                headline[f"{key}_{role}_change_confirmed_percent"] = rows.loc[
                    plate, columns[f"{role}_change_confirmed"]
                ]
                headline[f"{key}_{role}_change_predicted_percent"] = rows.loc[
                    plate, columns[f"{role}_change_predicted"]
                ]
    return headline


def _optimum_notes(ctx: Context, s: Section, plate: str, opt: JsonDoc, folder_rel: str) -> dict[str, float]:
    """The notes of one optimum (factors without effect, edge, confirmation runs, warnings); returns
    its factors without effect (factor -> smallest p)."""
    analysis: JsonDoc = next((a for a in opt.get("analyses", []) or [] if a.get("response") == opt.get("response")), {})
    anova = src.read_csv_file(ctx.study_dir / folder_rel / f"{file_prefix(opt)}anova.csv")
    idle = pl.idle_factors(anova, analysis.get("letters") or {})
    for factor, p in idle.items():
        s.notes.append(
            f"{plate}: no term with {factor} is significant in the model of "
            f"{labels.describe(str(opt.get('response')))} (smallest p = {p:.2g}): {factor} = "
            f"{g((opt.get('x') or {}).get(factor))} at the optimum is not an effect of {factor}; "
            "any value in the design range predicts the same within the noise"
        )
    if opt.get("on_edge"):
        follow_up = (opt.get("files") or {}).get("next_region_yaml")
        s.notes.append(
            f"{plate}: on the edge of the design region ("
            + ", ".join(f"{k} at its {v} limit" for k, v in (opt.get("edge") or {}).items())
            + "): the best plate may lie outside the studied range"
            + (
                f"; the next region, shifted towards that edge, is a study file: bionic study {follow_up}"
                if follow_up
                else ""
            )
        )
    conf = opt.get("confirmation") or {}
    if conf:
        s.notes.append(
            f"{plate}: {conf.get('runs')} confirmation run(s) of "
            f"{labels.describe(str(opt.get('response')))}, "
            f"mean {g(conf.get('mean'))} "
            f"{'inside' if conf.get('mean_inside_interval') else 'OUTSIDE'} the 95 % prediction "
            f"interval of their mean [{g((conf.get('interval_mean_of_runs') or ['?', '?'])[0])}, "
            f"{g((conf.get('interval_mean_of_runs') or ['?', '?'])[1])}]"
        )
    else:
        s.notes.append(f"{plate}: no confirmation runs (bionic optimize --confirm N, or bionic study)")
    s.notes += [f"{plate}: warning: {w}" for w in opt.get("warnings", []) or []]
    return idle


SECTION = SectionSpec(
    KEY,
    "Which plate",
    reads=(
        sf.OPTIMUM_JSON,
        sf.CONFIRMATION_CSV,
        sf.RESULTS_CSV,
        f"{sf.RESPONSES_DIR}/*/{sf.OPTIMUM_JSON}",
        f"{sf.RESPONSES_DIR}/*/{sf.CONFIRMATION_CSV}",
    ),
    uses=("wear_optimum", "wear_confirmation"),
    build=build,
)
