"""The paper's numbers next to the study's, with a sentence where they cannot agree, and the
table of definitions the report's numbers rest on.

Paper values: Lubricants 2025, 13(11), 490 (digest: docs of the project, "paper-digest").
Simulation values come only from the result files the caller read; a missing file gives an
empty simulation cell and "not run yet: <command>", never a number.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from typing import Any

import pandas as pd

from bionic.metrics import sliding as sliding_metrics
from bionic.report.labels import describe
from bionic.report.sources import RunChoice

#: what the paper reports (section in brackets)
PAPER = {
    "target_modulus_GPa": 1.814,
    "verified_modulus_GPa": 1.8317,
    "verification_error_pct": 0.97,
    "k_n_N_per_m3": 2.592e12,
    "k_t_N_per_m3": 2.5e12,
    "smooth_normal_force_N": 0.5047,
    "bumped_normal_force_N": 0.1737,
    "bumped_change_pct": -65.6,
    "optimum_D_mm": 2.975,
    "optimum_S_mm": 1.0,
    "optimum_predicted_N": 0.1519,
    "optimum_change_pct": -69.3,
    "r2": 0.9992,
    "adj_r2": 0.9974,
    "smooth_mass_loss_mg": 142.5,
    "smooth_mass_loss_std_mg": 8.2,
    "bumped_mass_loss_mg": 51.3,
    "mass_loss_change_pct": -64.0,
}

#: the report's own words for the metrics it shows that the sliding module's definitions
#: (`averaging_definitions`, its docstring = docs/sliding.md) do not name one by one; contacts,
#: contact time fraction and vibration are taken from there only, so they cannot drift
METRIC_DEFINITIONS: dict[str, str] = {
    "normal_force_total_mean_N": "time average over the steady window of the normal force on the stalk from the "
    "bottom (flat plate + bumps, z components). Under a constant load it equals "
    "load + stalk weight once sliding is steady (flat across a design)",
    "normal_force_per_contact_mean_N": "sum of contact normal-force magnitudes / number of contacts over the contact "
    "samples ('contact' above)",
    "normal_force_per_patch_mean_N": "the same per contact patch ('contact' above); the design response by "
    "default (design.response)",
    "friction_coefficient": "friction_force_mean_N / normal_force_total_mean_N ('friction force' above)",
    "archard_volume_m3": "(K/H) sum over contact samples of Fn x |v_slip| x sample interval (steady window, "
    "simulated time)",
    "mass_loss_mg": "steel density x wear volume / steady time x wear.test_duration_h (240 h)",
}

_BULLET = re.compile(r"^\* ([^:=]{1,40}): (.*)$")
_SPLIT = re.compile(r"^(?:an? |the )?(.{1,50}?) (=|is|are) (.*)$")


def averaging_definitions() -> list[tuple[str, str]]:
    """The sliding metrics' definitions as written by their module (bionic.metrics.sliding, the
    same text as docs/sliding.md): (term, definition) per bullet of its docstring."""
    out: list[tuple[str, str]] = []
    current: list[str] | None = None
    for line in (sliding_metrics.__doc__ or "").splitlines():
        if line.startswith("* "):
            if current:
                out.append((current[0], " ".join(current[1:])))
            match = _BULLET.match(line)
            split = _SPLIT.match(line[2:])
            current = (
                [match.group(1), match.group(2)]
                if match
                else [split.group(1), line[2:]]
                if split
                else ["definition", line[2:]]
            )
        elif current is not None and line.startswith("  ") and line.strip():
            current.append(line.strip())
        elif current is not None and not line.strip():
            out.append((current[0], " ".join(current[1:])))
            current = None
    if current:
        out.append((current[0], " ".join(current[1:])))
    return [(term.strip(), re.sub(r"\s+", " ", text).strip()) for term, text in out]


def _pct(new: float | None, old: float | None) -> float | None:
    if new is None or old is None or not (math.isfinite(new) and math.isfinite(old)) or old == 0:
        return None
    return 100.0 * (new - old) / abs(old)


def _f(value: float | None, digits: int = 4, unit: str = "") -> str:
    if value is None or not math.isfinite(value):
        return ""
    text = f"{value:.{digits}g}"
    return f"{text} {unit}".strip()


def _signed(value: float | None) -> str:
    return "" if value is None else f"{value:+.1f} %"


def _metric(run: Any, key: str) -> float | None:
    if run is None:
        return None
    value = run.metrics.get(key)
    return float(value) if value is not None and math.isfinite(float(value)) else None


def definitions_table(
    response: str, goal: str, choice: RunChoice | None, *, series_note: str, wear_note: str
) -> pd.DataFrame:
    """Term, definition, source: the design response, how it is averaged, the other metrics and
    the report's own derived quantities."""
    rows = [
        {
            "term": "design response",
            "definition": f"{response}: {METRIC_DEFINITIONS.get(response, 'a metric of metrics.json')}; goal {goal}",
            "source": "study design.response (doe.json / optimum.json)",
        }
    ]
    for term, text in averaging_definitions():
        rows.append({"term": term, "definition": text, "source": "bionic.metrics.sliding (docs/sliding.md)"})
    for name, text in METRIC_DEFINITIONS.items():
        rows.append({"term": name, "definition": text, "source": "metrics.json of each sliding run"})
    rows.append({"term": "normal displacement (Fig. 9b)", "definition": series_note, "source": "this report"})
    rows.append({"term": "wear over the test duration", "definition": wear_note, "source": "this report"})
    if choice is not None:
        if choice.smooth is not None:
            rows.append(
                {
                    "term": "smooth run shown",
                    "definition": f"{choice.smooth.describe()}: {choice.reason_smooth}",
                    "source": "this report",
                }
            )
        if choice.bumped is not None:
            rows.append({"term": "bumped run shown", "definition": choice.reason_bumped, "source": "this report"})
    rows.append(
        {
            "term": "coded units",
            "definition": "factor low level = -1, high level = +1 (study design.factors)",
            "source": "bionic.doe",
        }
    )
    return pd.DataFrame(rows)


def _row(quantity: str, paper: str, simulation: str, unit: str, source: str, comment: str) -> dict[str, str]:
    return {
        "quantity": quantity,
        "paper": paper,
        "simulation": simulation,
        "unit": unit,
        "simulation_source": source,
        "comment": comment,
    }


def _calibration_rows(calibration: Mapping[str, Any] | None, todo: Any) -> list[dict[str, str]]:
    """The target, verified modulus and bond stiffnesses (paper 2.2, 3.1)."""
    p = PAPER
    rows: list[dict[str, str]] = []
    # stalk calibration (paper 2.2, 3.1)
    if calibration:
        target = calibration.get("target_modulus_Pa")
        verified = calibration.get("verified_modulus_Pa")
        error = calibration.get("relative_error")
        rows.append(
            _row(
                "target equivalent modulus",
                _f(p["target_modulus_GPa"]),
                _f(target / 1e9 if target else None),
                "GPa",
                "calibration.json",
                "an input of the study (bending.target_modulus_Pa)",
            )
        )
        rows.append(
            _row(
                "verification run modulus (error)",
                f"{p['verified_modulus_GPa']} ({p['verification_error_pct']} %)",
                f"{_f(verified / 1e9 if verified else None, 5)} ({_f(100 * error if error is not None else None, 3)} %)"
                if verified
                else "",
                "GPa",
                "calibration.json",
                "a fresh-seed run at the calibrated stiffness against the target"
                + (f" (tolerance {_f(100 * calibration['tolerance'], 3)} %)" if calibration.get("tolerance") else "")
                if error is not None
                else "no verification run (calibration.verify off)",
            )
        )
        identifiable = calibration.get("identifiable") or {}
        rows.append(
            _row(
                "bond normal stiffness k_n",
                f"{p['k_n_N_per_m3']:.4g}",
                _f(calibration.get("normal_stiffness_N_per_m3")),
                "N/m^3",
                "calibration.json",
                "cannot agree in general: with a per-area bond stiffness E_eq = k_n a (2 R_b/d)^4 depends on "
                "the slice spacing a and bond radius R_b, so k_n belongs to the discretisation (EDEM's is "
                "not in the paper); EI and GA carry over (docs/stalk-model.md, section 5)",
            )
        )
        rows.append(
            _row(
                "bond tangential stiffness k_t",
                f"{p['k_t_N_per_m3']:.4g}",
                _f(calibration.get("tangential_stiffness_N_per_m3")),
                "N/m^3",
                "calibration.json",
                "three-point bending identifies k_t only if its effect on E_eq is usable; "
                + (
                    "it is here"
                    if identifiable.get("k_t")
                    else "it is not (shear deflection share "
                    f"{_f(100 * calibration.get('shear_deflection_share', math.nan), 2)} %): k_t kept at the "
                    "study's value"
                ),
            )
        )
    else:
        rows.append(
            _row(
                "verification run modulus",
                f"{p['verified_modulus_GPa']} GPa",
                "",
                "GPa",
                "",
                todo("bionic calibrate STUDY"),
            )
        )
    return rows


def _sliding_rows(choice: RunChoice | None, load_mode: str, todo: Any) -> list[dict[str, str]]:
    """The mean normal force smooth and bumped (paper 3.2)."""
    p = PAPER
    rows: list[dict[str, str]] = []
    # sliding (paper 3.2)
    smooth = choice.smooth if choice else None
    bumped = choice.bumped if choice else None
    total = "normal_force_total_mean_N"
    s_total, b_total = _metric(smooth, total), _metric(bumped, total)
    if smooth is not None:
        load, weight = _metric(smooth, "load_N"), _metric(smooth, "stalk_weight_N")
        expected = (load or 0.0) + (weight or 0.0)
        rows.append(
            _row(
                "smooth plate: mean normal force",
                _f(p["smooth_normal_force_N"]),
                _f(s_total),
                "N",
                f"{smooth.folder.name}/metrics.json",
                f"under a constant load ({load_mode}) the steady mean total normal force is load + stalk "
                f"weight = {_f(expected)} N ({_signed(_pct(s_total, expected))}); the paper's 0.5047 N fits "
                f"a load near 0.5 N",
            )
        )
    else:
        rows.append(
            _row(
                "smooth plate: mean normal force",
                _f(p["smooth_normal_force_N"]),
                "",
                "N",
                "",
                todo("bionic doe STUDY (or bionic simulate STUDY --plate smooth)"),
            )
        )
    if bumped is not None:
        where = ", ".join(f"{k} {v:.4g}" for k, v in bumped.factors.items() if math.isfinite(v))
        change = _pct(b_total, s_total)
        moved = []
        for key, label in (
            ("normal_force_per_contact_mean_N", "force per contact"),
            ("normal_force_per_patch_mean_N", "force per patch"),
            ("contacts_mean", "contacts"),
            ("contact_time_fraction", "contact time fraction"),
        ):
            c = _pct(_metric(bumped, key), _metric(smooth, key))
            if c is not None:
                moved.append(f"{label} {c:+.0f} %")
        flat = _pct(_metric(bumped, "normal_force_flat_mean_N"), _metric(smooth, "normal_force_flat_mean_N"))
        comment = (
            (
                "the total cannot drop under a constant load: its time average is load + stalk weight on any "
                f"plate ({_signed(change)} here); what moves is "
                + (", ".join(moved) or "n/a")
                + ". Definitions that can give a drop of the paper's size (docs/sliding.md): the force per "
                "contact patch counting the smooth line contact as one patch, a displacement-controlled load "
                "plate (sliding.load_mode displacement), or the force on the flat part only"
                + (f" ({_signed(flat)} here)" if flat is not None else "")
            )
            if load_mode in ("addforce", "servo")
            else f"displacement-controlled load plate: the total can change ({_signed(change)} here)"
        )
        rows.append(
            _row(
                f"bumped plate ({where or 'bumped'}): mean normal force (change)",
                f"{p['bumped_normal_force_N']} ({p['bumped_change_pct']} %)",
                f"{_f(b_total)} ({_signed(change)})" if b_total is not None else "",
                "N",
                f"{bumped.folder.name}/metrics.json",
                comment,
            )
        )
    else:
        rows.append(
            _row(
                "bumped plate (D 3, S 1): mean normal force",
                f"{p['bumped_normal_force_N']} ({p['bumped_change_pct']} %)",
                "",
                "N",
                "",
                todo("bionic doe STUDY (or bionic simulate STUDY)"),
            )
        )
    return rows


def _optimum_rows(optimum: Mapping[str, Any] | None, response: str, todo: Any) -> list[dict[str, str]]:
    """The optimum plate, its prediction and the model statistics (paper 3.2, Fig. 10-11)."""
    p = PAPER
    rows: list[dict[str, str]] = []
    total = "normal_force_total_mean_N"
    # optimum (paper 3.2, Fig. 10-11)
    if optimum:
        x = optimum.get("x") or {}
        stats = optimum.get("statistics") or {}
        edge = optimum.get("edge") or {}
        rows.append(
            _row(
                "optimum plate",
                f"D {p['optimum_D_mm']}, S {p['optimum_S_mm']}",
                ", ".join(f"{k} {float(v):.4g}" for k, v in x.items()),
                "mm",
                "optimum.json",
                (
                    "on the edge of the design region ("
                    + ", ".join(f"{k} at its {v} limit" for k, v in edge.items())
                    + "), as the paper's S = 1.0 mm: the best plate may lie outside the studied range"
                )
                if optimum.get("on_edge")
                else "inside the design region",
            )
        )
        interval = optimum.get("interval") or [None, None]
        rows.append(
            _row(
                f"predicted {describe(str(optimum.get('response', response))).lower()} at the optimum "
                "(change vs smooth)",
                f"{p['optimum_predicted_N']} ({p['optimum_change_pct']} %)",
                f"{_f(optimum.get('predicted'))} ({_signed(optimum.get('change_vs_baseline_percent'))}); "
                f"95 % PI [{_f(interval[0])}, {_f(interval[1])}]",
                "N" if response.endswith("_N") else "",
                "optimum.json",
                "the same constant-load argument as above holds for the total normal force"
                if optimum.get("response", response) == total
                else f"the response here is {optimum.get('response', response)}, not the paper's (undefined) mean "
                "normal force",
            )
        )
        rows.append(
            _row(
                "model R^2 / adj. R^2 (pred. R^2, residual df)",
                f"{p['r2']} / {p['adj_r2']}",
                f"{_f(stats.get('r2'))} / {_f(stats.get('adj_r2'))} ({_f(stats.get('pred_r2'))}, "
                f"{stats.get('df_resid', '')})",
                "",
                "optimum.json",
                f"model {optimum.get('model', '?')}; the paper's 10-term model on 14 runs leaves ~4 residual "
                "df, so its R^2 says little; judge by predicted R^2 and lack of fit",
            )
        )
    else:
        rows.append(
            _row(
                "optimum plate",
                f"D {p['optimum_D_mm']}, S {p['optimum_S_mm']}",
                "",
                "mm",
                "",
                todo("bionic optimize STUDY"),
            )
        )
    return rows


def _hertz_rows(hertz: Mapping[str, Any] | None, todo: Any) -> list[dict[str, str]]:
    """The Hertz contact areas flat vs one bump (paper 2.3, Fig. 7)."""
    rows: list[dict[str, str]] = []
    # Hertz (paper 2.3, Fig. 7)
    for body in ("stalk", "grain"):
        ref = {"stalk": (7.26, 3.63, -50.0), "grain": (0.0983, 0.0783, -20.3)}[body]
        if hertz and body in hertz:
            h = hertz[body]
            trend = h.get("bump_area_trend_with_radius", "?")
            rows.append(
                _row(
                    f"Hertz contact area, {body}: flat -> bump R {h.get('bump_radius_max_mm', 10):g} mm",
                    f"{ref[0]} -> {ref[1]} ({ref[2]:+.1f} %)",
                    f"{_f(h.get('flat_area_mm2'))} -> {_f(h.get('bump_area_at_max_mm2'))} "
                    f"({_signed(h.get('change_flat_to_bump_at_max_pct'))})",
                    "mm^2",
                    "hertz/hertz.json",
                    f"on one bump the area is {trend} with the radius ({_f(h.get('bump_area_at_min_mm2'))} -> "
                    f"{_f(h.get('bump_area_at_max_mm2'))} mm^2 for R {_f(h.get('bump_radius_min_mm'))} -> "
                    f"{_f(h.get('bump_radius_max_mm'))} mm)"
                    + (
                        ", so the literal reading of Fig. 7 (area vs bump radius) cannot give the paper's "
                        "decrease; comparing the flat plate with one bump of the largest radius does (the "
                        "simulation column)"
                        if trend == "increasing"
                        else ""
                    )
                    + "; the absolute areas depend on the load and moduli, which the paper does not give "
                    "(docs/hertz.md)",
                )
            )
        else:
            rows.append(
                _row(
                    f"Hertz contact area, {body}",
                    f"{ref[0]} -> {ref[1]} ({ref[2]:+.1f} %)",
                    "",
                    "mm^2",
                    "",
                    todo("bionic hertz STUDY"),
                )
            )
    return rows


def _wear_rows(choice: RunChoice | None, todo: Any) -> list[dict[str, str]]:
    """The mass loss smooth and bumped (paper 3.3, Fig. 12)."""
    p = PAPER
    rows: list[dict[str, str]] = []
    smooth = choice.smooth if choice else None
    bumped = choice.bumped if choice else None
    # wear (paper 3.3, Fig. 12)
    s_mass, b_mass = _metric(smooth, "mass_loss_mg"), _metric(bumped, "mass_loss_mg")
    if smooth is not None:
        rows.append(
            _row(
                "smooth plate: mass loss (240 h)",
                f"{p['smooth_mass_loss_mg']} +/- {p['smooth_mass_loss_std_mg']}",
                _f(s_mass),
                "mg",
                f"{smooth.folder.name}/metrics.json",
                f"the simulated wear rate of a {_f(1e3 * (_metric(smooth, 'stroke_m') or math.nan), 3)} mm stroke "
                f"scaled to {_f(_metric(smooth, 'test_duration_h'))} h with K = {_f(_metric(smooth, 'archard_K'))} "
                f"at {_f(1e3 * (_metric(smooth, 'speed_m_per_s') or math.nan), 3)} mm/s: the mass loss scales "
                "with K x speed, neither reported by the paper, so the measured value calibrates K x v "
                "(docs/sliding.md); it cannot follow from the simulation alone",
            )
        )
    else:
        rows.append(
            _row(
                "smooth plate: mass loss (240 h)",
                f"{p['smooth_mass_loss_mg']} +/- {p['smooth_mass_loss_std_mg']}",
                "",
                "mg",
                "",
                todo("bionic doe STUDY (or bionic simulate STUDY --plate smooth)"),
            )
        )
    if bumped is not None:
        change = _pct(b_mass, s_mass)
        vol_change = _pct(_metric(bumped, "archard_volume_m3"), _metric(smooth, "archard_volume_m3"))
        rows.append(
            _row(
                "bumped plate: mass loss (change)",
                f"{p['bumped_mass_loss_mg']} ({p['mass_loss_change_pct']:+.0f} %)",
                f"{_f(b_mass)} ({_signed(change)})" if b_mass is not None else "",
                "mg",
                f"{bumped.folder.name}/metrics.json",
                "Archard V = K Fn s / H: at the same load and sliding distance bumps change the volume only "
                "through the force transmitted, the sliding under load or K; the simulated Archard volume "
                f"changes {_signed(vol_change) or 'n/a'} against the measured -64 %"
                + (
                    ", so the measured drop needs a mechanism outside Archard with one K (bionic reconcile)"
                    if vol_change is None or vol_change > -50
                    else ""
                ),
            )
        )
    else:
        rows.append(
            _row(
                "bumped plate: mass loss",
                f"{p['bumped_mass_loss_mg']} ({p['mass_loss_change_pct']:+.0f} %)",
                "",
                "mg",
                "",
                todo("bionic doe STUDY (or bionic simulate STUDY)"),
            )
        )
    return rows


def comparison_table(
    *,
    calibration: Mapping[str, Any] | None,
    optimum: Mapping[str, Any] | None,
    choice: RunChoice | None,
    hertz: Mapping[str, Any] | None,
    response: str,
    study_name: str,
    load_mode: str,
) -> pd.DataFrame:
    """The paper's numbers next to the study's, one row per quantity, with a comment that says
    why they cannot agree where the physics or the set-up rules it out."""
    todo = lambda cmd: "not run yet: " + re.sub(r"\s+", " ", cmd.replace("STUDY", study_name)).replace(" )", ")")  # noqa: E731
    rows: list[dict[str, str]] = []

    rows += _calibration_rows(calibration, todo)
    rows += _sliding_rows(choice, load_mode, todo)
    rows += _optimum_rows(optimum, response, todo)
    rows += _hertz_rows(hertz, todo)
    rows += _wear_rows(choice, todo)
    return pd.DataFrame(rows)
