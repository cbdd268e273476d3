"""`bionic hertz`: contact area and peak pressure of stalk and grain on a flat plate and on one bump.

Paper section 2.3 / Fig. 7. Four Hertz cases under the same load Q (bionic.geometry.hertz):
stalk (elastic cylinder) on the flat plate (line contact over the contact length) and on a single
spherical bump (crossed cylinder-sphere, elliptical); grain (ellipsoid on its c pole) on the flat
plate and on the bump (principal curvatures summed, elliptical). The steel is elastic too.

Writes `hertz.csv`, `hertz.png`, `hertz.json` into `<workspace>/<study>/hertz/` and returns the
headline numbers, including how the paper's reported decrease compares with the physics.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from scipy.optimize import brentq

from bionic.files import write_csv, write_json
from bionic.geometry import hertz as hz
from bionic.geometry.hertz import PAPER_FIG7  # noqa: F401 - re-exported
from bionic.study import Study
from bionic.study_files import HERTZ_CSV, HERTZ_JSON, HERTZ_PNG
from bionic.units import MM

MM2 = 1e-6
MPA = 1e6


#: Hertz theory assumes a contact small against the radii; beyond a/R = 0.1 a row is flagged.
SMALL_CONTACT_LIMIT = 0.1

CSV_NAME, PNG_NAME, JSON_NAME = HERTZ_CSV, HERTZ_PNG, HERTZ_JSON


@dataclass(frozen=True)
class HertzInputs:
    """The SI numbers of the analysis, derived from the study."""

    load_N: float
    stalk_radius_m: float
    stalk_length_m: float
    stalk_E_eq_Pa: float
    grain_semi_axes_m: tuple[float, float, float]
    grain_E_eq_Pa: float
    bump_radii_m: tuple[float, ...]

    @classmethod
    def from_study(cls, study: Study) -> HertzInputs:
        h, m = study.hertz, study.materials
        a_mm, b_mm, c_mm = h.grain_semi_axes_mm
        radii = np.linspace(h.bump_radius_min_mm, h.bump_radius_max_mm, h.bump_radius_points) * MM
        return cls(
            load_N=h.load_N,
            stalk_radius_m=study.stalk.outer_diameter_mm / 2 * MM,
            stalk_length_m=h.stalk_contact_length_mm * MM,
            stalk_E_eq_Pa=hz.effective_modulus_Pa(
                m.stalk_youngs_modulus_Pa, m.stalk_poisson_ratio, m.steel_youngs_modulus_Pa, m.steel_poisson_ratio
            ),
            grain_semi_axes_m=(a_mm * MM, b_mm * MM, c_mm * MM),
            grain_E_eq_Pa=hz.effective_modulus_Pa(
                h.grain_youngs_modulus_Pa, h.grain_poisson_ratio, m.steel_youngs_modulus_Pa, m.steel_poisson_ratio
            ),
            bump_radii_m=tuple(float(r) for r in radii),
        )


def hertz_table(inputs: HertzInputs) -> pd.DataFrame:
    """One row per bump radius: area [mm^2], p0 [MPa] and semi-axes [mm] of the four cases."""
    q = inputs.load_N
    stalk_flat = hz.cylinder_on_flat(q, inputs.stalk_radius_m, inputs.stalk_length_m, inputs.stalk_E_eq_Pa)
    grain_flat = hz.ellipsoid_on_flat(q, inputs.grain_semi_axes_m, inputs.grain_E_eq_Pa)
    rows: list[dict[str, Any]] = []
    for radius in inputs.bump_radii_m:
        stalk = hz.cylinder_on_sphere(q, inputs.stalk_radius_m, radius, inputs.stalk_E_eq_Pa)
        grain = hz.ellipsoid_on_sphere(q, inputs.grain_semi_axes_m, radius, inputs.grain_E_eq_Pa)
        stalk_hb = _hamrock_brewe_stalk(q, inputs, radius)
        grain_hb = _hamrock_brewe_grain(q, inputs, radius)
        rows.append(
            {
                "bump_radius_mm": radius / MM,
                "bump_curvature_per_mm": MM / radius,
                "stalk_flat_area_mm2": stalk_flat.area_m2 / MM2,
                "stalk_flat_p0_MPa": stalk_flat.max_pressure_Pa / MPA,
                "stalk_bump_area_mm2": stalk.area_m2 / MM2,
                "stalk_bump_p0_MPa": stalk.max_pressure_Pa / MPA,
                "stalk_bump_semi_major_mm": stalk.semi_major_m / MM,
                "stalk_bump_semi_minor_mm": stalk.semi_minor_m / MM,
                "stalk_bump_area_ratio": stalk.area_m2 / stalk_flat.area_m2,
                "stalk_bump_a_over_R": stalk.semi_major_m / radius,
                "stalk_bump_fits_length": bool(2 * stalk.semi_major_m <= inputs.stalk_length_m),
                "stalk_bump_area_hamrock_brewe_mm2": stalk_hb.area_m2 / MM2,
                "grain_flat_area_mm2": grain_flat.area_m2 / MM2,
                "grain_flat_p0_MPa": grain_flat.max_pressure_Pa / MPA,
                "grain_bump_area_mm2": grain.area_m2 / MM2,
                "grain_bump_p0_MPa": grain.max_pressure_Pa / MPA,
                "grain_bump_semi_major_mm": grain.semi_major_m / MM,
                "grain_bump_semi_minor_mm": grain.semi_minor_m / MM,
                "grain_bump_area_ratio": grain.area_m2 / grain_flat.area_m2,
                "grain_bump_a_over_R": grain.semi_major_m / radius,
                "grain_bump_area_hamrock_brewe_mm2": grain_hb.area_m2 / MM2,
            }
        )
    return pd.DataFrame(rows)


def _hamrock_brewe_stalk(q: float, inputs: HertzInputs, radius: float) -> hz.EllipticalContact:
    ks = 1.0 / radius
    A, B = hz.relative_curvatures((1.0 / inputs.stalk_radius_m, 0.0), (ks, ks))
    return hz.elliptical_contact_hamrock_brewe(q, A, B, inputs.stalk_E_eq_Pa)


def _hamrock_brewe_grain(q: float, inputs: HertzInputs, radius: float) -> hz.EllipticalContact:
    ks = 1.0 / radius
    A, B = hz.relative_curvatures(hz.ellipsoid_pole_curvatures(inputs.grain_semi_axes_m), (ks, ks))
    return hz.elliptical_contact_hamrock_brewe(q, A, B, inputs.grain_E_eq_Pa)


def _trend(values: np.ndarray) -> str:
    steps = np.diff(values)
    if np.all(steps > 0):
        return "increasing"
    if np.all(steps < 0):
        return "decreasing"
    return "non-monotonic"


def _case_summary(table: pd.DataFrame, body: str) -> dict[str, Any]:
    first, last = table.iloc[0], table.iloc[-1]
    flat = float(first[f"{body}_flat_area_mm2"])
    at_max = float(last[f"{body}_bump_area_mm2"])
    hb_dev = (table[f"{body}_bump_area_hamrock_brewe_mm2"] / table[f"{body}_bump_area_mm2"] - 1).abs().max()
    large = table[table[f"{body}_bump_a_over_R"] > SMALL_CONTACT_LIMIT]["bump_radius_mm"]
    return {
        "flat_area_mm2": flat,
        "flat_p0_MPa": float(first[f"{body}_flat_p0_MPa"]),
        "bump_radius_min_mm": float(first["bump_radius_mm"]),
        "bump_radius_max_mm": float(last["bump_radius_mm"]),
        "bump_area_at_min_mm2": float(first[f"{body}_bump_area_mm2"]),
        "bump_area_at_max_mm2": at_max,
        "bump_p0_at_min_MPa": float(first[f"{body}_bump_p0_MPa"]),
        "bump_p0_at_max_MPa": float(last[f"{body}_bump_p0_MPa"]),
        "bump_area_trend_with_radius": _trend(table[f"{body}_bump_area_mm2"].to_numpy()),
        "ratio_bump_at_max_to_flat": at_max / flat,
        "change_flat_to_bump_at_max_pct": 100.0 * (at_max / flat - 1.0),
        "hamrock_brewe_max_deviation_pct": 100.0 * float(hb_dev),
        "contact_not_small_below_radius_mm": float(large.max()) if len(large) else None,
    }


def summarize(table: pd.DataFrame, inputs: HertzInputs) -> dict[str, Any]:
    """Headline numbers, the paper's numbers and the readings of the paper's statement."""
    stalk, grain = _case_summary(table, "stalk"), _case_summary(table, "grain")
    r_max = stalk["bump_radius_max_mm"]
    readings = [
        {
            "reading": "literal",
            "statement": "Fig. 7 plots the area on a bump of radius R against R",
            "physics": (
                f"area grows with R (stalk {stalk['bump_area_at_min_mm2']:.4g} -> "
                f"{stalk['bump_area_at_max_mm2']:.4g} mm^2, grain {grain['bump_area_at_min_mm2']:.4g} -> "
                f"{grain['bump_area_at_max_mm2']:.4g} mm^2) toward the flat-plate value; "
                "cannot produce the reported decrease"
            ),
            "gives_decrease": stalk["bump_area_trend_with_radius"] == "decreasing",
        },
        {
            "reading": "endpoints",
            "statement": f"'R = 0' stands for the flat plate, compared with one bump of R = {r_max:g} mm",
            "physics": (
                f"decrease flat -> bump: stalk {stalk['change_flat_to_bump_at_max_pct']:+.1f} %, grain "
                f"{grain['change_flat_to_bump_at_max_pct']:+.1f} % (paper -50.0 %, -20.3 %)"
            ),
            "gives_decrease": stalk["ratio_bump_at_max_to_flat"] < 1 and grain["ratio_bump_at_max_to_flat"] < 1,
        },
        {
            "reading": "curvature",
            "statement": "the abscissa is the bump curvature 1/R (0 = flat plate), not the radius",
            "physics": "area falls monotonically from the flat-plate value as the curvature grows "
            "(CSV column bump_curvature_per_mm)",
            "gives_decrease": stalk["bump_area_trend_with_radius"] == "increasing",
        },
    ]
    return {
        "inputs": {
            k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(inputs).items() if k != "bump_radii_m"
        },
        "bump_radius_points": len(inputs.bump_radii_m),
        "stalk": stalk,
        "grain": grain,
        "paper": PAPER_FIG7,
        "readings": readings,
        "paper_implied_inputs": paper_implied_inputs(inputs),
        "limit_radius_to_zero": "R -> 0: area -> 0 as R^(2/3) and p0 -> infinity as R^(-2/3); Hertz needs "
        "a << R, so the smallest radii overstate p0 (a real bump yields)",
    }


def paper_implied_inputs(inputs: HertzInputs) -> dict[str, Any]:
    """Unreported inputs that would reproduce the paper's Fig. 7 numbers under the endpoints reading.

    Not used to compute anything: it shows how far the paper's numbers are from this study.
    Grain: the area ratio depends on geometry only, so solve for the scale s of the grain's
    semi-axes (aspect ratio kept) giving 0.0783/0.0983 at R = 10 mm. Stalk: the bump area
    (3.63 mm^2 at R = 10 mm) fixes Q/E* (area ~ (Q/E*)^(2/3)); the flat-plate area
    (7.26 mm^2 = 4 sqrt(Q Rs L / (pi E*))) then fixes the contact length L; the stalk radius is kept.
    """
    radius = 10.0 * MM
    q, e_grain, axes = inputs.load_N, inputs.grain_E_eq_Pa, inputs.grain_semi_axes_m
    target = PAPER_FIG7["grain"]["area_at_10_mm2"] / PAPER_FIG7["grain"]["area_at_0_mm2"]

    def grain_ratio(scale: float) -> float:
        scaled = (scale * axes[0], scale * axes[1], scale * axes[2])
        return (
            hz.ellipsoid_on_sphere(q, scaled, radius, e_grain).area_m2
            / hz.ellipsoid_on_flat(q, scaled, e_grain).area_m2
        )

    try:
        scale: float | None = float(brentq(lambda s: grain_ratio(s) - target, 1e-3, 1e3, xtol=1e-14, rtol=1e-13))
    except ValueError:  # not bracketed: no grain of this shape gives the paper's ratio
        scale = None
    stalk_bump = hz.cylinder_on_sphere(q, inputs.stalk_radius_m, radius, inputs.stalk_E_eq_Pa).area_m2
    factor = (PAPER_FIG7["stalk"]["area_at_10_mm2"] * MM2 / stalk_bump) ** 1.5
    q_over_e = q / inputs.stalk_E_eq_Pa * factor
    length = (PAPER_FIG7["stalk"]["area_at_0_mm2"] * MM2 / 4.0) ** 2 * math.pi / (q_over_e * inputs.stalk_radius_m)
    return {
        "grain_semi_axes_scale": scale,
        "grain_semi_axes_mm": None if scale is None else [scale * v / MM for v in axes],
        "stalk_load_over_modulus_m2": q_over_e,
        "stalk_load_over_modulus_ours_m2": q / inputs.stalk_E_eq_Pa,
        "stalk_E_eq_at_our_load_Pa": q / q_over_e,
        "stalk_contact_length_mm": length / MM,
        "stalk_radius_kept_mm": inputs.stalk_radius_m / MM,
    }


@dataclass
class HertzResult:
    """What `bionic hertz` produced."""

    table: pd.DataFrame
    summary: dict[str, Any]
    files: dict[str, Path]


def run_hertz(study: Study, out_dir: Path) -> HertzResult:
    """Compute the sweep, write CSV + PNG + JSON atomically into `out_dir`, return the headline."""
    from bionic.report.figures import plot_hertz

    inputs = HertzInputs.from_study(study)
    table = hertz_table(inputs)
    summary = summarize(table, inputs)
    out_dir = Path(out_dir)
    files = {"csv": out_dir / CSV_NAME, "png": out_dir / PNG_NAME, "json": out_dir / JSON_NAME}
    write_csv(table, files["csv"])
    plot_hertz(table, files["png"], paper=PAPER_FIG7)
    summary["files"] = {k: str(v) for k, v in files.items()}
    write_json(summary, files["json"])
    return HertzResult(table, summary, files)
