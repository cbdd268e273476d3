"""The report's front page: what was studied, the headline results with their caveats.

Built only from what the workflow read (the resolved study, calibration.json, optimum.json,
results.csv, the chosen runs' metrics, hertz.json); returns rows of text the HTML renderer shows
as a settings table and a list of findings. Every number says where it comes from; a finding
whose basis is weak carries its caveat in the same line, not in a footnote.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import pandas as pd

from bionic.report import labels
from bionic.report.context import Finding
from bionic.report.model_check import ModelCheck
from bionic.report.plates import Mechanism, Separation, columns_for, mechanism_of
from bionic.report.sources import RunChoice
from bionic.study import Study
from bionic.study.model import describe_profile

#: a design response "moves" if its range over the design runs exceeds this many standard
#: deviations of the centre-point replicates (6 normal replicates alone span ~2.5 SD; 15 runs of
#: pure scatter ~3.5 SD)
MOVES_OVER_SCATTER = 6.0
#: responses the front page checks for movement, in this order
CANDIDATE_RESPONSES = (
    "normal_force_total_mean_N",
    "normal_force_per_patch_mean_N",
    "normal_force_per_contact_mean_N",
    "contacts_mean",
    "contact_time_fraction",
    "vibration_amplitude_m",
    "friction_coefficient",
    "mass_loss_mg",
)


@dataclass
class FrontPage:
    """The settings block and the findings of the front page."""

    title: str
    settings: list[tuple[str, str]] = field(default_factory=list)
    findings: list[Finding] = field(default_factory=list)
    conclusion: str = ""


#: the topic of the finding that is the front page's one-sentence conclusion (shown first, alone)
CONCLUSION = "Conclusion"


def _g(value: Any, digits: int = 4) -> str:
    v = _number(value)
    return f"{v:.{digits}g}" if math.isfinite(v) else "?"


def _pct(new: Any, old: Any) -> str:
    try:
        a, b = float(old), float(new)
    except (TypeError, ValueError):
        return "?"
    if not (math.isfinite(a) and math.isfinite(b)) or a == 0:
        return "?"
    return f"{100.0 * (b - a) / abs(a):+.1f} %"


def _mm(value_m: Any) -> str:
    """A displacement in mm; below 1 nm (round-off of a stalk at rest) "0 (< 1 nm)"."""
    try:
        v = float(value_m)
    except (TypeError, ValueError):
        return "?"
    if not math.isfinite(v):
        return "?"
    return "0 (< 1 nm)" if abs(v) < 1e-9 else f"{v * 1e3:.3g} mm"


def response_movement(
    results: pd.DataFrame | None, names: tuple[str, ...] = CANDIDATE_RESPONSES
) -> list[tuple[str, float, float]]:
    """(response, range over the design runs, centre replicates' SD) for each response present;
    the baseline (smooth) run is left out, as in the fit."""
    if results is None or "point_type" not in results.columns:
        return []
    design = results[results["point_type"].astype(str) != "baseline"]
    centre = design[design["point_type"].astype(str) == "center"]
    out = []
    for name in names:
        if name in design.columns and len(centre) >= 2:
            values = pd.to_numeric(design[name], errors="coerce").dropna()
            sd = float(pd.to_numeric(centre[name], errors="coerce").std())
            if len(values):
                out.append((name, float(values.max() - values.min()), sd))
    return out


def build_front(
    study: Study, *, study_file: str | None, engine: str | None, findings: Sequence[Finding] = ()
) -> FrontPage:
    """The front page of one study folder's report: the study's settings and the sections'
    findings (in the order given: the sections' page order)."""
    page = FrontPage(title=f"{study.name}: {study.description}")
    sl, plate = study.sliding, study.plate
    factors = ", ".join(
        f"{labels.describe(f.name)} {f.low:g}-{f.high:g} {labels.unit(f.name) or ''}".strip()
        for f in study.design.factors
    )
    page.settings = [
        ("Study file", study_file or "(built-in defaults: the paper's setup)"),
        ("Profile", describe_profile(study.profile)),
        (
            "Stalk",
            f"{study.stalk.outer_diameter_mm:g} mm diameter, {sl.stalk_length_mm:g} mm long "
            f"(sliding), bonded spheres of {study.stalk.sphere_diameter_mm:g} mm, {study.stalk.strands} strands",
        ),
        (
            "Sliding",
            f"load {sl.load_N:g} N ({sl.load_mode}), {sl.speed_mm_per_s:g} mm/s, {sl.strokes} strokes of "
            f"{sl.stroke_mm:g} mm",
        ),
        ("Plate", f"{plate.kind}; bumps {plate.representation}, spacing as {plate.spacing_mode}"),
        (
            "Design",
            f"{study.design.kind} ({study.design.ccd_variant}) over {factors}; response "
            f"{labels.label(study.design.response)}, goal {study.design.goal}; wear response "
            + (
                f"{labels.label(study.design.wear_response)}, goal min"
                if study.design.wear_response != "none"
                else "none (off)"
            ),
        ),
        (
            "Wear model",
            f"Archard K = {study.wear.archard_K:g}, H = {study.wear.hardness_Pa / 1e9:.3g} GPa, "
            f"scaled to {study.wear.test_duration_h:g} h",
        ),
        ("Engine", engine or "unknown (no finished run found)"),
    ]
    page.findings = [f for f in findings if f.topic != CONCLUSION]
    page.conclusion = next((f.result for f in findings if f.topic == CONCLUSION), "")
    return page


def calibration_finding(calibration: Mapping[str, Any] | None) -> tuple[Finding, ...]:
    """calibration.json's verified modulus and bond stiffness, with the discretisation caveat."""
    if not calibration:
        return ()
    ident = calibration.get("identifiable") or {}
    caveat = "k_n belongs to the discretisation (E_eq = k_n a (2R/d)^4), not to the material" + (
        "; k_t is not identifiable from three-point bending, kept at the study's value"
        if ident and not all(ident.values())
        else ""
    )
    verified = _number(calibration.get("verified_modulus_Pa"))
    target = _number(calibration.get("target_modulus_Pa"))
    check = (
        f"E_eq {_g(verified / 1e9)} GPa verified against the target {_g(target / 1e9)} GPa "
        f"(error {_g(100 * _number(calibration.get('relative_error')), 2)} %)"
        if math.isfinite(verified)
        else f"target E_eq {_g(target / 1e9)} GPa (not verified by a bending run: verification off)"
    )
    return (
        Finding("Calibration", f"{check}, k_n = {_g(calibration.get('normal_stiffness_N_per_m3'), 3)} N/m³", caveat),
    )


def sliding_finding(choice: RunChoice | None) -> tuple[Finding, ...]:
    """The chosen smooth and bumped runs' force per patch, contact time and vibration."""
    if not (choice and choice.smooth and choice.bumped):
        return ()
    a, b = choice.smooth.metrics, choice.bumped.metrics
    return (
        Finding(
            "Sliding, smooth vs bumped",
            f"force per contact patch {_g(a.get('normal_force_per_patch_mean_N'), 3)} -> "
            f"{_g(b.get('normal_force_per_patch_mean_N'), 3)} N "
            f"({_pct(b.get('normal_force_per_patch_mean_N'), a.get('normal_force_per_patch_mean_N'))}), "
            f"time in contact {_g(a.get('contact_time_fraction'), 3)} -> "
            f"{_g(b.get('contact_time_fraction'), 3)}, "
            f"vibration amplitude {_mm(a.get('vibration_amplitude_m'))} -> "
            f"{_mm(b.get('vibration_amplitude_m'))}",
            f"the mean total normal force stays {_g(a.get('normal_force_total_mean_N'))} vs "
            f"{_g(b.get('normal_force_total_mean_N'))} N: under a constant load it is load + stalk weight on "
            "any plate, so the paper's -65.6 % cannot appear in it" + _vibration_caveat(b),
        ),
    )


def optimum_finding(
    optimum: Mapping[str, Any] | None, results: pd.DataFrame | None, check: ModelCheck | None = None
) -> tuple[Finding, ...]:
    """optimum.json's optimum, flagged flat if the response does not move beyond its scatter; its
    fit statistics those of `check` (a nearly saturated model is flagged, not headlined by R²)."""
    if not optimum:
        return ()
    moving = response_movement(results)
    response = str(optimum.get("response"))
    stats = optimum.get("statistics") or {}
    flat = [m for m in moving if m[0] == response and m[2] > 0 and m[1] < MOVES_OVER_SCATTER * m[2]]
    movers = [m[0] for m in moving if m[2] > 0 and m[1] >= MOVES_OVER_SCATTER * m[2]]
    x = ", ".join(f"{k} {_g(v, 3)}" for k, v in (optimum.get("x") or {}).items())
    caveat = []
    signal = next(
        (
            a.get("signal")
            for a in optimum.get("analyses", []) or []
            if isinstance(a, dict) and a.get("response") == response and a.get("signal")
        ),
        None,
    )
    if signal:  # bionic optimize's own test of the response against its replicate scatter
        flat = []
        words = (
            f"signal/noise {_g(signal.get('signal_to_noise'), 3)}, design points differ with "
            f"p = {_g(signal.get('p'), 2)}, spread {_g(100 * float(signal.get('relative_spread') or 0), 2)} % "
            "of the mean"
        )
        caveat.append(
            ("FLAT: within its numerical scatter, this optimum is noise (" + words + ")")
            if signal.get("flat")
            else f"the response moves ({words})"
        )
    if flat:
        caveat.append(
            f"the response's range over the design ({_g(flat[0][1], 2)}) is only "
            f"{flat[0][1] / flat[0][2]:.1f} x the centre replicates' SD ({_g(flat[0][2], 2)}): within its "
            f"numerical scatter (criterion: > {MOVES_OVER_SCATTER:g} x), so this optimum is not meaningful"
            + (f"; responses that do move: {', '.join(labels.describe(m) for m in movers)}" if movers else "")
        )
    if optimum.get("on_edge"):
        caveat.append("on the edge of the design region")
    caveat.append(
        check.headline()
        if check is not None
        else f"model {optimum.get('model')}, R² {_g(stats.get('r2'), 3)}, predicted R² {_g(stats.get('pred_r2'), 3)}"
    )
    return (
        Finding(
            "Optimum",
            f"{labels.describe(response)} {optimum.get('goal')} at {x}: "
            f"{_g(optimum.get('predicted'))} {labels.unit(response)} "
            f"({_g(optimum.get('change_vs_baseline_percent'), 2)} % vs smooth)",
            "; ".join(caveat),
        ),
    )


def _change(metrics: Mapping[str, Any], other: Mapping[str, Any], column: str) -> float:
    """Percent change of `column` from `other` (smooth) to `metrics` (bumped); NaN if not known."""
    old, new = _number(other.get(column)), _number(metrics.get(column))
    return 100.0 * (new - old) / abs(old) if math.isfinite(old) and math.isfinite(new) and old != 0 else math.nan


def wear_finding(choice: RunChoice | None, wear_response: str = "none") -> tuple[Finding, ...]:
    """The chosen runs' wear by each wear model side by side (plain Archard and the study's wear
    mechanism, each named as the model it is) next to the paper's measurement."""
    if not (choice and choice.smooth and choice.bumped):
        return ()
    a, b = choice.smooth.metrics, choice.bumped.metrics
    models = [("plain Archard (same load x sliding distance on every plate)", "mass_loss_mg")]
    if wear_response not in ("none", "mass_loss_mg") and wear_response in a and wear_response in b:
        mech = mechanism_of(wear_response)
        models.append((f"{mech.describe()} (the study's wear response)", wear_response))
    parts = [
        f"{name}: {_g(a.get(column), 3)} -> {_g(b.get(column), 3)} mg ({_signed(_change(b, a, column))})"
        for name, column in models
    ]
    return (
        Finding(
            "Wear, model by model",
            f"mass loss over {_g(a.get('test_duration_h'))} h, smooth -> bumped run shown, by competing wear "
            "models: " + "; ".join(parts) + "; measured in the paper (optimised plate): 142.5 -> 51.3 mg (-64 %)",
            "these are different models, not one result and its contradiction: Archard at the same load and "
            "distance barely depends on the plate, the study's wear law rewards the bumps' contact pattern "
            "(short, interrupted contacts or high contact pressure); the absolute values scale with the "
            "assumed K x speed (neither reported), only ratios to the smooth plate are predictions",
        ),
    )


def _signed(percent: float) -> str:
    return f"{percent:+.1f} %" if math.isfinite(percent) else "?"


def conclusion_finding(study: Study, choice: RunChoice | None, wear_response: str = "none") -> tuple[Finding, ...]:
    """The front page's opening sentence in plain words: what the bumps did to the contact force and,
    model by model, to the wear, and how far the numbers can be trusted (the profile)."""
    if not (choice and choice.smooth and choice.bumped):
        return ()
    a, b = choice.smooth.metrics, choice.bumped.metrics
    force = _change(b, a, "normal_force_per_patch_mean_N")
    archard = _change(b, a, "mass_loss_mg")
    law = _change(b, a, wear_response) if wear_response not in ("none", "mass_loss_mg") else math.nan
    where = choice.bumped.plate_words().removeprefix("bumped plate")
    where = f" ({where.lstrip(', ')})" if where else ""
    wear = f"plain Archard wear changes by {_signed(archard)}"
    if math.isfinite(law):
        name = mechanism_of(wear_response).key.replace("_", "-")
        wear = (
            f"whether it wears less depends on the wear model: {_signed(law)} by the {name} wear law, "
            f"{_signed(archard)} by plain Archard"
        )
    moved = (
        f"{'lowers' if force < 0 else 'raises'} the force per contact patch by {abs(force):.1f} %"
        if math.isfinite(force)
        else "changes the force per contact patch by an unknown amount"
    )
    trust = {
        "quick": "quick-profile numbers show trends, not converged values",
        "paper": "at the paper's resolution",
    }.get(study.profile, f"{study.profile} profile")
    return (
        Finding(
            CONCLUSION,
            f"The bumped plate{where} {moved} against the smooth plate, and {wear} (the paper measured "
            f"-64 %); {trust}.",
            "",
        ),
    )


def hertz_finding(hertz: Mapping[str, Any] | None) -> tuple[Finding, ...]:
    """hertz.json's stalk contact area, flat and on the largest bump."""
    if not hertz:
        return ()
    stalk = hertz.get("stalk") or {}
    return (
        Finding(
            "Hertz (one bump)",
            f"stalk contact area {_g(stalk.get('flat_area_mm2'), 3)} mm² flat -> "
            f"{_g(stalk.get('bump_area_at_max_mm2'), 3)} mm² on a bump of R "
            f"{_g(stalk.get('bump_radius_max_mm'), 3)} mm",
            "on one bump the area grows with the bump radius; the paper's decrease needs another reading "
            "(docs/hertz.md)",
        ),
    )


def which_plate_finding(
    plates: pd.DataFrame,
    force: str,
    mechanism: Mechanism,
    archard_ratio: float | None = None,
    separation: Separation | None = None,
    idle: dict[str, dict[str, float]] | None = None,
) -> Finding:
    """The front page's "Which plate" line: each optimum's factors and both changes vs smooth
    (of its confirmation runs, else predicted), with the mechanism's caveat, plain Archard's ratio
    and whether the wear tells the two plates apart."""
    cols = columns_for(force, mechanism.column)
    factor_cols = [
        c for c in plates.columns if c not in cols.values() and c not in ("plate", "confirmation_runs", "on_edge")
    ]
    parts, edges = [], []
    for _, row in plates[plates["plate"] != "smooth"].iterrows():
        where = ", ".join(f"{c.split('_')[0]} {_g(row[c], 3)}" for c in factor_cols)
        changes = []
        wear_words = f"wear by the {mechanism.key.replace('_', '-')} law"  # a model's, named as such
        for role, what in (("force", labels.describe(force).lower()), ("wear", wear_words)):
            confirmed = _number(row[cols[f"{role}_change_confirmed"]])
            value = confirmed if math.isfinite(confirmed) else _number(row[cols[f"{role}_change_predicted"]])
            basis = "" if math.isfinite(confirmed) else " predicted"
            changes.append(f"{what} {value:+.0f} %{basis}" if math.isfinite(value) else f"{what} ?")
        runs = int(_number(row["confirmation_runs"])) if math.isfinite(_number(row["confirmation_runs"])) else 0
        parts.append(
            f"{row['plate']} at {where} mm: "
            + ", ".join(changes)
            + (f" ({runs} confirmation run{'s' if runs != 1 else ''})" if runs else " (not confirmed)")
        )
        if str(row["on_edge"]).startswith("yes"):
            edges.append(str(row["plate"]))
    converged = (
        "FLAGGED: not converged over the discretisation" if mechanism.flagged else "converged over the discretisation"
    )
    caveat = (
        f"wear = {mechanism.describe()} ({converged}); "
        + plain_archard_caveat(archard_ratio, mechanism.name)
        + (
            ""
            if separation is None
            else f"; the two optima's wear differs by {separation.difference:+.2g} {labels.unit(mechanism.column)}, "
            + ("beyond" if separation.separated else "within")
            + f" the prediction's +/- {separation.half_width:.2g}"
        )
        + "".join(
            f"; {plate}: {factor} does not affect its response (p = {p:.2g}), its value is arbitrary"
            for plate, factors in (idle or {}).items()
            for factor, p in factors.items()
        )
        + (f"; on the edge of the design region: {', '.join(edges)}" if edges else "")
    )
    return Finding("Which plate", "; ".join(parts) + " vs the smooth plate", caveat)


def plain_archard_caveat(archard_ratio: float | None, mechanism_name: str) -> str:
    """The caveat of a wear-optimal plate (the section's note and the front page say the same):
    plain Archard predicts no drop, so the plate is the wear mechanism's prediction."""
    ratio = _number(archard_ratio)
    return (
        "plain Archard (mass_loss_mg: dV = K/H Fn ds, the same load and sliding distance on every plate) "
        "gives no such drop: its bumped/smooth ratio is"
        + (f" {ratio:.3g} at the wear-optimal plate's confirmation runs" if math.isfinite(ratio) else " ~1")
        + f", so the wear-optimal plate is a prediction of the {mechanism_name}, not of Archard"
    )


def _number(value: object) -> float:
    """A JSON value as a float; None or anything unreadable is NaN (a field the producer left out)."""
    try:
        return float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return math.nan


def _vibration_caveat(metrics: dict[str, Any]) -> str:
    """The vibration metrics move with the stalk's discretisation (3/6/12 strands measured in
    docs/sliding.md); a run whose metrics carry that flag says so on the front page."""
    if float(metrics.get("vibration_discretisation_dependent") or 0) > 0:
        return (
            "; the vibration amplitude and frequency depend on the stalk's discretisation "
            "(not converged over 3/6/12 strands, docs/sliding.md): read them as trends"
        )
    return ""
