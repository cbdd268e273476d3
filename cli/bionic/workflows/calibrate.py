"""`bionic calibrate`: response-surface calibration of the bond stiffnesses (paper 2.2 / 3.1).

A central composite design over the bond normal and tangential stiffness (13 runs by default:
4 factorial, 4 axial, 5 centre), one three-point bending simulation per point (run i gets seed
i, so centre replicates differ by the stalk's placement), a response surface of E_eq fitted with
the project's RSM code (statsmodels), the stiffness pair that reaches the target modulus, and a
verification simulation at that pair.

Which factor the bending test identifies: E_eq depends on k_n through the bending stiffness and
on k_t only through the shear compliance L / (4 GA), a fraction ~12 EI / (GA L^2) of the
deflection (a few tenths of a percent at span / depth 14).  The workflow reports both ANOVA
p-values and the effect sizes; when k_t is not identifiable, it keeps the study's k_t and solves
for k_n alone (and says so).

The calibrated quantities that carry over to other runs are the stalk's bending and shear
stiffness EI and GA, written to calibration.json; reading it back and converting EI, GA to the
bond stiffness of another discretisation lives in `bionic.calibration` (below the workflows).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from bionic import doe, rsm
from bionic import study_files as sf
from bionic.calibration import (  # noqa: F401 - CALIBRATION_JSON, load_calibration: this flow's file
    CALIBRATION_JSON,
    KN_PATH,
    KT_PATH,
    apply_calibration,
    calibrated_study,
    calibration_inputs,
    carried_stiffness,
    load_calibration,
)
from bionic.engine.run import DONE
from bionic.errors import DesignError, StudyError
from bionic.files import stored_paths, write_csv, write_json
from bionic.geometry.stalk import equivalent_modulus_Pa
from bionic.kinds.bending import KIND as BENDING
from bionic.kinds.bending import bending_spec
from bionic.study import Study
from bionic.units import MM
from bionic.workflows.bending import bend_run, curves_frame
from bionic.workflows.doe import run_design

if TYPE_CHECKING:  # pragma: no cover
    from bionic.session import Session

FAILED_JSON = sf.CALIBRATION_FAILED_JSON
DESIGN_CSV = sf.CALIBRATION_DESIGN_CSV
ANOVA_CSV = sf.CALIBRATION_ANOVA_CSV
CURVES_PNG = sf.CALIBRATION_CURVES_PNG
SURFACE_PNG = sf.CALIBRATION_SURFACE_PNG
RESPONSE = sf.CALIBRATION_RESPONSE
KN, KT = sf.CALIBRATION_KN, sf.CALIBRATION_KT
#: a factor whose effect on E_eq over its design range is below this fraction of the other
#: factor's effect (or whose main effect has p >= 0.05) is "not identifiable" by the test
IDENTIFIABLE_EFFECT_RATIO = 0.1
IDENTIFIABLE_P = 0.05


# ------------------------------------------------------------------------------ the design
def calibration_factors(study: Study) -> list[doe.Factor]:
    cal = study.calibration
    return [
        doe.Factor(KN, *cal.normal_stiffness_range_N_per_m3, path=KN_PATH),
        doe.Factor(KT, *cal.tangential_stiffness_range_N_per_m3, path=KT_PATH),
    ]


def plan_calibration(study: Study) -> pd.DataFrame:
    """The CCD in standard order with run numbers and seeds (run i -> seed i)."""
    cal = study.calibration
    table = doe.design_table(
        calibration_factors(study), "ccd", variant=cal.ccd_variant, center_points=cal.center_points
    )
    table.insert(0, "run", np.arange(1, len(table) + 1))
    table.insert(1, "seed", table["run"].astype(int))
    for name, path in (
        (KN, "calibration.normal_stiffness_range_N_per_m3"),
        (KT, "calibration.tangential_stiffness_range_N_per_m3"),
    ):
        if table[name].min() <= 0:
            raise StudyError(
                f"{path}: with the {cal.ccd_variant} CCD the axial points reach {table[name].min():.4g} "
                f"N/m^3 (must stay positive); raise the low level or use ccd_variant inscribed/face"
            )
    return table


def design_region(table: pd.DataFrame) -> dict[str, tuple[float, float]]:
    return {name: (float(table[name].min()), float(table[name].max())) for name in (KN, KT)}


def point_study(study: Study, k_n: float, k_t: float) -> Study:
    return study.with_values({KN_PATH: float(k_n), KT_PATH: float(k_t)})


def check_target_reachable(study: Study, table: pd.DataFrame) -> tuple[float, float]:
    """Before any run: the ideal chain's E_eq over the design's k_n range must bracket the target
    (5 % margin; the response surface checks it exactly after the runs)."""
    region = design_region(table)
    st, bd = study.stalk, study.bending
    lo = equivalent_modulus_Pa(point_study(study, region[KN][0], region[KT][1]).stalk, bd.modulus_section)
    hi = equivalent_modulus_Pa(point_study(study, region[KN][1], region[KT][1]).stalk, bd.modulus_section)
    target = bd.target_modulus_Pa
    if not 0.95 * lo <= target <= 1.05 * hi:
        per = equivalent_modulus_Pa(st, bd.modulus_section) / st.bond.normal_stiffness_N_per_m3
        raise StudyError(
            f"bending.target_modulus_Pa = {target:.4g}: outside what the design range can reach "
            f"(about {lo:.4g}..{hi:.4g} Pa for k_n {region[KN][0]:.4g}..{region[KN][1]:.4g} N/m^3); set "
            f"calibration.normal_stiffness_range_N_per_m3 around {target / per:.4g} N/m^3"
        )
    return lo, hi


# ------------------------------------------------------------------------- identifiability
def factor_effects(
    surface: rsm.ResponseSurface, region: dict[str, tuple[float, float]], centre: dict[str, float]
) -> dict[str, dict[str, float]]:
    """Per factor: ANOVA p of its main effect, the change of the prediction over the factor's
    design range with the other factor at the centre (in Pa and percent of the centre value)."""
    anova = surface.anova()
    letters = {name: letter for letter, name in surface.letters.items()}
    at_centre = float(surface.predict(centre)[0])
    out: dict[str, dict[str, float]] = {}
    for name in (KN, KT):
        values = np.linspace(*region[name], 41)
        points = pd.DataFrame({**{k: [v] * len(values) for k, v in centre.items()}, name: values})
        predicted = surface.predict(points)
        span = float(predicted.max() - predicted.min())
        letter = letters[name]
        out[name] = {
            "p_main_effect": float(anova.loc[letter, "p"]) if letter in anova.index else float("nan"),
            "effect_Pa": span,
            "effect_percent": 100.0 * span / abs(at_centre),
        }
    return out


def shear_share(study: Study) -> float:
    """Fraction of the midspan deflection that is shear deflection, L/(4 GA) over
    L^3/(48 EI) + L/(4 GA), for the study's stalk and span (the only way k_t enters E_eq)."""
    carried = carried_stiffness(study)
    span = study.bending.span_mm * MM
    shear = span / (4 * carried["GA_N"])
    return shear / (span**3 / (48 * carried["EI_N_m2"]) + shear)


def identifiability(effects: dict[str, dict[str, float]], share: float) -> dict[str, Any]:
    """Which stiffness the bending test identifies, and what would fix the other.

    A factor is identifiable when its main effect is significant (p < 0.05) AND it moves E_eq by
    at least a tenth of what the other factor does over the design ranges; with nearly noise-free
    simulations a tiny effect is "significant" without being usable for calibration.
    """
    verdict: dict[str, Any] = {}
    biggest = max(e["effect_Pa"] for e in effects.values())
    for name, e in effects.items():
        ok = e["p_main_effect"] < IDENTIFIABLE_P and e["effect_Pa"] >= IDENTIFIABLE_EFFECT_RATIO * biggest
        verdict[name] = bool(ok)
    kt, kn = effects[KT], effects[KN]
    if verdict[KT]:
        text = (
            f"both stiffnesses move E_eq: k_n by {kn['effect_percent']:.3g} %, k_t by "
            f"{kt['effect_percent']:.3g} % over their ranges (ANOVA p {kn['p_main_effect']:.3g}, "
            f"{kt['p_main_effect']:.3g}); shear deflection share {100 * share:.2g} %"
        )
    else:
        significance = (
            "is statistically detectable (p = {p:.3g}) because the simulations are nearly noise-free, but"
            if kt["p_main_effect"] < IDENTIFIABLE_P
            else "is not significant (p = {p:.3g}):"
        ).format(p=kt["p_main_effect"])
        text = (
            f"the bending test cannot identify the tangential stiffness: k_t {significance} it moves "
            f"E_eq by only {kt['effect_percent']:.3g} % over its design range against "
            f"{kn['effect_percent']:.3g} % for k_n. E_eq = F L^3/(48 S I) sees k_t only through the "
            f"shear deflection L/(4 GA), {100 * share:.2g} % of the deflection at this span; a 0.5 % "
            f"scatter of E_eq would leave k_t undetermined. k_t was therefore kept at the study's "
            f"value and k_n solved alone. Fix: calibrate k_t on a shear-dominated test - three-point "
            f"bending at span/depth 2-4 (shear deflection comparable to bending), a torsion test or "
            f"a direct shear test - or fix it from a material ratio (e.g. k_t/k_n = G/E)"
        )
    verdict["statement"] = text
    return verdict


# ------------------------------------------------------------------------------ workflow
@dataclass
class CalibrationResult:
    """What `bionic calibrate` produced."""

    summary: dict[str, Any]
    table: pd.DataFrame
    files: dict[str, Path] = field(default_factory=dict)

    def payload(self) -> dict[str, Any]:
        s = self.summary
        keys = (
            "target_modulus_Pa",
            "normal_stiffness_N_per_m3",
            "tangential_stiffness_N_per_m3",
            "predicted_modulus_Pa",
            "verified_modulus_Pa",
            "relative_error",
            "within_tolerance",
            "identifiable",
            "identifiability",
            "shear_deflection_share",
            "fit",
            "runs",
            "engine_wall_time_s",
            "verification_folder",
        )
        out = {k: s[k] for k in keys if k in s}
        out["files"] = {k: str(v) for k, v in self.files.items()}
        return out


def _fit(results: pd.DataFrame, study: Study, region: dict[str, tuple[float, float]]) -> rsm.ResponseSurface:
    factors = calibration_factors(study)
    ranges = {f.name: (f.low, f.high) for f in factors}
    return rsm.fit_response_surface(
        results, [KN, KT], RESPONSE, model=study.calibration.model, ranges=ranges, region=region
    )


def _solve(
    surface: rsm.ResponseSurface, study: Study, region: dict[str, tuple[float, float]], kt_identifiable: bool
) -> dict[str, float]:
    target = study.bending.target_modulus_Pa
    kt_study = study.stalk.bond.tangential_stiffness_N_per_m3
    if not kt_identifiable:
        kt = min(max(kt_study, region[KT][0]), region[KT][1])
        return surface.solve_target(target, fixed={KT: kt})
    return surface.solve_target(target, prefer={KN: study.stalk.bond.normal_stiffness_N_per_m3, KT: kt_study})


def _plots(
    surface: rsm.ResponseSurface,
    results: pd.DataFrame,
    region: dict[str, tuple[float, float]],
    solution: dict[str, float],
    target: float,
    folders: list[Path],
    labels: list[str],
    out_dir: Path,
) -> dict[str, Path]:
    from bionic.report.figures import plot_force_deflection, plot_response_contour

    files = {
        "curves_png": plot_force_deflection(
            curves_frame(folders, labels), out_dir / CURVES_PNG, title="Three-point bending: calibration runs"
        )
    }
    x = np.linspace(*region[KN], 41)
    y = np.linspace(*region[KT], 41)
    grid_x, grid_y = np.meshgrid(x, y)
    z = surface.predict(pd.DataFrame({KN: grid_x.ravel(), KT: grid_y.ravel()})).reshape(grid_x.shape)
    files["surface_png"] = plot_response_contour(
        x / 1e12,
        y / 1e12,
        z / 1e9,
        out_dir / SURFACE_PNG,
        x_label="bond normal stiffness k_n [1e12 N/m^3]",
        y_label="bond tangential stiffness k_t [1e12 N/m^3]",
        z_label="E_eq [GPa]",
        points=pd.DataFrame({"x": results[KN] / 1e12, "y": results[KT] / 1e12}),
        optimum=(solution[KN] / 1e12, solution[KT] / 1e12),
        target=target / 1e9,
        title="E_eq response surface (white: target)",
    )
    return files


def run_calibration(session: Session) -> CalibrationResult:
    """The whole calibration; writes calibration.json (only if verified within tolerance or
    verification is off), the design table, the ANOVA table and the plots."""
    study = session.study
    cal, bd = study.calibration, study.bending
    out_dir = session.study_dir
    table = plan_calibration(study)
    check_target_reachable(study, table)
    region = design_region(table)
    studies = {int(r["run"]): point_study(study, r[KN], r[KT]) for _, r in table.iterrows()}
    for run, point in studies.items():  # every spec builds (timestep, geometry) before any run
        try:
            bending_spec(point, seed=run)
        except StudyError as exc:
            bond = point.stalk.bond
            raise StudyError(
                f"calibration design run {run} (k_n = {bond.normal_stiffness_N_per_m3:.4g}, "
                f"k_t = {bond.tangential_stiffness_N_per_m3:.4g} N/m^3): {exc}"
            ) from None

    results = run_design(
        session.runner, table, BENDING, lambda row: studies[int(row["run"])], label=f"calibrate {study.name}"
    )
    files: dict[str, Path] = {"design_csv": write_csv(results, out_dir / DESIGN_CSV)}
    surface = _fit(results, study, region)
    anova = surface.anova().reset_index()
    files["anova_csv"] = write_csv(anova, out_dir / ANOVA_CSV)
    centre = {KN: float(np.mean(region[KN])), KT: float(np.mean(region[KT]))}
    effects = factor_effects(surface, region, centre)
    solution_guess = {
        KN: study.stalk.bond.normal_stiffness_N_per_m3,
        KT: study.stalk.bond.tangential_stiffness_N_per_m3,
    }
    verdict = identifiability(effects, shear_share(point_study(study, solution_guess[KN], solution_guess[KT])))
    solution = _solve(surface, study, region, verdict[KT])
    predicted = float(surface.predict(solution)[0])
    interval = surface.prediction_interval(solution)
    folders = [Path(f) for f in results["run_folder"]]
    labels = [f"run {int(r)}" for r in results["run"]]

    inputs = calibration_inputs(study)  # what an adopting folder compares (bionic.calibration)
    summary: dict[str, Any] = {
        **inputs,
        "target_modulus_Pa": bd.target_modulus_Pa,
        "modulus_section": bd.modulus_section,
        "normal_stiffness_N_per_m3": solution[KN],
        "tangential_stiffness_N_per_m3": solution[KT],
        "predicted_modulus_Pa": predicted,
        "prediction_interval_Pa": [float(v) for v in np.ravel(interval)[-2:]],
        "identifiable": {k: verdict[k] for k in (KN, KT)},
        "identifiability": verdict["statement"],
        "shear_deflection_share": shear_share(point_study(study, solution[KN], solution[KT])),
        "effects": effects,
        "fit": surface.statistics(),
        "fit_warnings": list(surface.warnings),
        "equation_coded": surface.equation(),
        "anova": _anova_records(anova),
        "design": {**inputs["design"], "region": {k: list(v) for k, v in region.items()}},
        "runs": int(len(results)),
        "engine_wall_time_s": _wall_time(folders),
    }
    summary.update(carried_stiffness(point_study(study, solution[KN], solution[KT])))
    if cal.verify:
        verify_seed = int(table["seed"].max()) + 1
        folder, metrics = bend_run(session.runner, point_study(study, solution[KN], solution[KT]), seed=verify_seed)
        verified = float(metrics[RESPONSE])
        error = (verified - bd.target_modulus_Pa) / bd.target_modulus_Pa
        summary.update(
            verified_modulus_Pa=verified,
            relative_error=error,
            verification_seed=verify_seed,
            verification_folder=str(folder),
            tolerance=cal.tolerance,
            within_tolerance=bool(abs(error) <= cal.tolerance),
        )
        summary["engine_wall_time_s"] += _wall_time([folder])
        folders.append(folder)
        labels.append("verification")
    else:
        summary.update(verified_modulus_Pa=None, relative_error=None, within_tolerance=None)
    files.update(_plots(surface, results, region, solution, bd.target_modulus_Pa, folders, labels, out_dir))
    summary["files"] = {k: str(v) for k, v in files.items()}
    if cal.verify and not summary["within_tolerance"]:
        files["failed_json"] = write_json(stored_paths(summary, out_dir), out_dir / FAILED_JSON)
        stale = out_dir / CALIBRATION_JSON
        removed = " (an earlier calibration.json was removed)" if stale.exists() else ""
        stale.unlink(missing_ok=True)  # an unverified or outdated calibration never feeds other runs
        raise DesignError(
            f"calibration: the verification run gave E_eq = {summary['verified_modulus_Pa']:.5g} Pa, "
            f"{100 * summary['relative_error']:+.2f} % from the target (tolerance {100 * cal.tolerance:g} %); "
            f"calibration.json was not written{removed}, see {files['failed_json']}: add centre points, "
            f"narrow the stiffness ranges around the solution or change calibration.model"
        )
    (out_dir / FAILED_JSON).unlink(missing_ok=True)
    files["calibration_json"] = out_dir / CALIBRATION_JSON
    summary["files"]["calibration_json"] = str(files["calibration_json"])
    write_json(stored_paths(summary, out_dir), files["calibration_json"])  # paths relative to the folder
    return CalibrationResult(summary, results, files)


def _anova_records(anova: pd.DataFrame) -> list[dict[str, Any]]:
    records = []
    for row in anova.to_dict(orient="records"):
        records.append({k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in row.items()})
    return records


def _wall_time(folders: list[Path]) -> float:
    total = 0.0
    for folder in folders:
        try:
            total += float(json.loads((Path(folder) / DONE).read_text(encoding="utf-8"))["wall_time_s"])
        except (OSError, ValueError, KeyError):
            continue
    return total
