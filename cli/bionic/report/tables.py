"""The report's tables, shaped from the result files the workflow read (no file is written here).

Each function takes what a producer wrote (metrics.json dicts, results.csv frames, a run folder's
timeseries/wear tables) and returns the DataFrame a section shows and writes as CSV; column names
are variable names with units (the page shows them through `bionic.report.labels`). A CSV column
holds numbers or text, never both numbers and booleans.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd
from scipy.signal import detrend

from bionic.errors import DataError
from bionic.kinds.sliding import FILES as SLIDING_FILES
from bionic.report import figures as fg
from bionic.report import labels
from bionic.report import sources as src
from bionic.study import Study
from bionic.study_files import OPTIMUM_JSON, split_baseline
from bionic.units import SECONDS_PER_HOUR, unit_of

#: identifiers and counts for which a percentage change means nothing
_NO_CHANGE = frozenset({"seed", "n_bumps", "bump_diameter_m", "bump_pitch_m"})

#: headline sliding metrics compared side by side (sliding_runs.csv)
COMPARED_METRICS = (
    "normal_force_total_mean_N",
    "normal_force_per_contact_mean_N",
    "normal_force_per_patch_mean_N",
    "contacts_mean",
    "contact_patches_mean",
    "contact_time_fraction",
    "normal_force_std_N",
    "normal_force_max_N",
    "friction_force_mean_N",
    "friction_coefficient",
    "sliding_distance_m",
    "vibration_amplitude_m",
    "vibration_frequency_Hz",
    "archard_volume_m3",
    "archard_expected_m3",
    "mass_loss_mg",
    "load_N",
    "stalk_weight_N",
    "n_bumps",
    "bump_diameter_m",
    "bump_pitch_m",
    "steady_time_s",
    "seed",
)


def calibration_summary(summary: dict[str, Any]) -> pd.DataFrame:
    fit = summary.get("fit") or {}
    interval = summary.get("prediction_interval_Pa") or [None, None]
    rows = [
        ("target modulus", summary.get("target_modulus_Pa"), "Pa"),
        ("predicted modulus at the solution", summary.get("predicted_modulus_Pa"), "Pa"),
        ("95 % prediction interval, low", interval[0], "Pa"),
        ("95 % prediction interval, high", interval[1], "Pa"),
        ("verification run modulus", summary.get("verified_modulus_Pa"), "Pa"),
        ("verification error", None if summary.get("relative_error") is None else 100 * summary["relative_error"], "%"),
        ("tolerance", None if summary.get("tolerance") is None else 100 * summary["tolerance"], "%"),
        ("bond normal stiffness k_n", summary.get("normal_stiffness_N_per_m3"), "N/m^3"),
        ("bond tangential stiffness k_t", summary.get("tangential_stiffness_N_per_m3"), "N/m^3"),
        ("bending stiffness EI", summary.get("EI_N_m2"), "N m^2"),
        ("shear stiffness GA", summary.get("GA_N"), "N"),
        (
            "shear deflection share",
            None if summary.get("shear_deflection_share") is None else 100 * summary["shear_deflection_share"],
            "%",
        ),
        ("design runs", summary.get("runs"), ""),
        ("R^2", fit.get("r2"), ""),
        ("adj. R^2", fit.get("adj_r2"), ""),
        ("pred. R^2", fit.get("pred_r2"), ""),
        ("engine wall time (summed)", summary.get("engine_wall_time_s"), "s"),
    ]
    within = summary.get("within_tolerance")
    notes = {
        "verification error": "" if within is None else ("within the tolerance" if within else "OUTSIDE the tolerance")
    }
    # numbers only in `value` (a boolean goes to the note), so a spreadsheet reads one type
    return pd.DataFrame(
        [
            {
                "quantity": q,
                "value": math.nan if v is None or isinstance(v, bool) else float(v),
                "unit": u,
                "note": notes.get(q, ""),
            }
            for q, v, u in rows
        ]
    )


def fig9_frame(run: src.SlidingRun) -> pd.DataFrame:
    """The steady window of a run's timeseries.csv as Fig. 9 needs it: time_s from the window's
    start (step x timestep, exact), normal_force_N, displacement_mm (tracked sphere minus its
    linear trend)."""
    path = run.folder / SLIDING_FILES["timeseries_csv"]
    ts = src.read_csv_file(path)
    if ts is None:
        raise DataError(f"{path}: missing (the run's metrics were never computed)")
    for column in ("step", "F_normal_N", "z_track_m", "steady"):
        if column not in ts.columns:
            raise DataError(f"{path}: column '{column}' missing")
    steady = ts[ts["steady"].astype(str).str.lower().isin(("true", "1", "1.0"))]
    if len(steady) < 8:
        raise DataError(f"{path}: only {len(steady)} steady samples (need 8 for a spectrum)")
    dt = float(run.metrics.get("timestep_s", math.nan))
    if not (math.isfinite(dt) and dt > 0):
        raise DataError(f"{run.folder / SLIDING_FILES['metrics']}: timestep_s missing")
    t = steady["step"].to_numpy(dtype=float) * dt
    z = steady["z_track_m"].to_numpy(dtype=float)
    return pd.DataFrame(
        {
            "time_s": t - t[0],
            "normal_force_N": steady["F_normal_N"].to_numpy(dtype=float),
            "displacement_mm": detrend(z, type="linear") * 1e3,
        }
    )


def spectrum_limit(runs: list[src.SlidingRun], series: dict[str, pd.DataFrame]) -> float:
    """Upper frequency of the spectrum plot: 8 x the highest dominant frequency (Nyquist at most)."""
    nyquist = min(0.5 / float(np.median(np.diff(f["time_s"]))) for f in series.values())
    peaks = [float(r.metrics.get("vibration_frequency_Hz", 0.0)) for r in runs]
    peaks = [p for p in peaks if math.isfinite(p) and p > 0]
    return min(nyquist, 8.0 * max(peaks)) if peaks else nyquist


def compare_runs(choice: src.RunChoice) -> pd.DataFrame:
    """Metric, smooth, bumped, change: the headline metrics of the two runs side by side."""
    rows = []
    for key in COMPARED_METRICS:
        a = choice.smooth.metrics.get(key) if choice.smooth else None
        b = choice.bumped.metrics.get(key) if choice.bumped else None
        # no percentage against a numerical zero (e.g. the smooth plate's 1e-19 m vibration)
        change = (
            100.0 * (b - a) / abs(a)
            if key not in _NO_CHANGE
            and a is not None
            and b is not None
            and math.isfinite(a)
            and math.isfinite(b)
            and abs(a) > 1e-9 * max(abs(a), abs(b))
            else None
        )
        rows.append({"metric": key, "smooth": a, "bumped": b, "change_percent": change})
    return pd.DataFrame(rows)


def design_points(results: pd.DataFrame, study: Study, response: str) -> pd.DataFrame:
    columns = [
        c
        for c in ("run", "std_order", "point_type", "seed", *[f.name for f in study.design.factors], response, "status")
        if c in results.columns
    ]
    return results[columns]


def optimum_table(opt: dict[str, Any]) -> pd.DataFrame:
    """Quantity, value, low, high, note: the optimum's numbers from optimum.json."""
    rows = [
        {
            "quantity": f"factor {k}",
            "value": v,
            "low": "",
            "high": "",
            "note": f"at its {opt['edge'][k]} limit" if k in (opt.get("edge") or {}) else "",
        }
        for k, v in (opt.get("x") or {}).items()
    ]
    interval = opt.get("interval") or ["", ""]
    ci = opt.get("confidence_interval") or ["", ""]
    rows.append(
        {
            "quantity": f"predicted {labels.label(str(opt.get('response')))}",
            "value": opt.get("predicted"),
            "low": interval[0],
            "high": interval[1],
            "note": "95 % prediction interval of one run",
        }
    )
    rows.append(
        {
            "quantity": "mean response at the optimum",
            "value": opt.get("predicted"),
            "low": ci[0],
            "high": ci[1],
            "note": "95 % confidence interval of the mean",
        }
    )
    rows.append(
        {
            "quantity": "smooth plate (baseline)",
            "value": opt.get("baseline"),
            "low": "",
            "high": "",
            "note": "design baseline",
        }
    )
    rows.append(
        {
            "quantity": "change vs smooth [%]",
            "value": opt.get("change_vs_baseline_percent"),
            "low": "",
            "high": "",
            "note": "",
        }
    )
    sp = opt.get("stationary_point") or {}
    if sp:
        rows.append(
            {
                "quantity": "stationary point",
                "value": sp.get("predicted"),
                "low": "",
                "high": "",
                "note": f"{sp.get('kind')} at "
                + ", ".join(f"{k} = {float(v):.4g}" for k, v in (sp.get("x") or {}).items())
                + ("" if sp.get("inside_region") else " (outside the design region)"),
            }
        )
    conf = opt.get("confirmation") or {}
    if conf:
        rows.append(
            {
                "quantity": "confirmation mean",
                "value": conf.get("mean"),
                "low": (conf.get("interval_mean_of_runs") or ["", ""])[0],
                "high": (conf.get("interval_mean_of_runs") or ["", ""])[1],
                "note": f"{conf.get('runs')} runs; mean {'inside' if conf.get('mean_inside_interval') else 'OUTSIDE'} "
                "the 95 % prediction interval of their mean",
            }
        )
    return pd.DataFrame(rows)


def duration_scale(metrics: dict[str, float]) -> float:
    """Factor from the simulated steady window to the test duration (wear.test_duration_h)."""
    steady = float(metrics.get("steady_time_s", math.nan))
    hours = float(metrics.get("test_duration_h", math.nan))
    if not (math.isfinite(steady) and steady > 0 and math.isfinite(hours)):
        raise DataError("metrics.json: steady_time_s or test_duration_h missing; cannot scale the wear")
    return hours * SECONDS_PER_HOUR / steady


def wear_table(runs: list[tuple[str, src.SlidingRun]]) -> pd.DataFrame:
    """Case, Archard volume (simulated, over the test duration), mass loss: the Fig. 12 numbers."""
    rows = []
    for case, run in runs:
        m = run.metrics
        scale = duration_scale(m)
        rows.append(
            {
                "case": case,
                "run_folder": run.folder.name,
                "archard_volume_m3": m.get("archard_volume_m3"),
                "steady_time_s": m.get("steady_time_s"),
                "test_duration_h": m.get("test_duration_h"),
                "archard_volume_mm3": float(m["archard_volume_m3"]) * scale * 1e9,
                "mass_loss_mg": m.get("mass_loss_mg"),
                "archard_mass_loss_mg": m.get("archard_mass_loss_mg"),
                "finnie_integral_N_m": m.get("finnie_integral_N_m"),
                "archard_K": m.get("archard_K"),
                "hardness_Pa": m.get("hardness_Pa"),
            }
        )
    return pd.DataFrame(rows)


def measured() -> pd.DataFrame:
    table = fg.measured_mass_loss_table()
    return table.replace({"case": {"optimum": "bumped"}})


def plate_wear(run: src.SlidingRun) -> tuple[np.ndarray, pd.DataFrame] | None:
    """The run's plate (triangle corners [m] from plate.stl, mm in the file) and its per-triangle
    wear table, checked to be the same triangles in the same order (centroids within 1 µm)."""
    from stl import mesh as stl_mesh

    from bionic.geometry.plate import PLATE_STL

    stl_path, wear_path = run.folder / PLATE_STL, run.folder / SLIDING_FILES["wear_triangles_csv"]
    if not stl_path.is_file() or not wear_path.is_file():
        return None
    try:
        vectors_m = np.asarray(stl_mesh.Mesh.from_file(str(stl_path)).vectors, dtype=float) * 1e-3
    except (OSError, ValueError, AssertionError, RuntimeError) as exc:
        raise DataError(f"{stl_path}: not a readable STL ({exc.__class__.__name__})") from None
    wear = src.read_csv_file(wear_path)
    if wear is None:  # removed since the check above: absent, as when it was never written
        return None
    need = (
        "triangle",
        "body",
        "x_m",
        "y_m",
        "z_m",
        "archard_volume_m3",
        "archard_depth_m",
        "contact_time_s",
        "finnie_integral_N_m",
    )
    missing = [c for c in need if c not in wear.columns]
    if missing:
        raise DataError(f"{wear_path}: column '{missing[0]}' missing")
    if len(wear) != len(vectors_m):
        raise DataError(f"{wear_path}: {len(wear)} rows for {len(vectors_m)} triangles of {PLATE_STL}")
    wear = wear.sort_values("triangle").reset_index(drop=True)
    offset = np.abs(vectors_m.mean(axis=1) - wear[["x_m", "y_m", "z_m"]].to_numpy()).max()
    if offset > 1e-6:
        raise DataError(f"{wear_path}: triangle centroids differ from {PLATE_STL} by {offset:.3g} m")
    return vectors_m, wear


def worn_extent(
    wear: pd.DataFrame, values: np.ndarray, vectors_m: np.ndarray, margin_mm: float = 3.0
) -> tuple[float, float, float, float] | None:
    """The bounding box of the worn triangles (+ margin) within the plate [mm]; None if nothing wore."""
    worn = values > 0
    if not worn.any():
        return None
    corners = vectors_m[worn].reshape(-1, 3) * 1e3
    whole = vectors_m.reshape(-1, 3) * 1e3
    lo, hi = corners.min(axis=0) - margin_mm, corners.max(axis=0) + margin_mm
    lo = np.maximum(lo, whole.min(axis=0))
    hi = np.minimum(hi, whole.max(axis=0))
    return float(lo[0]), float(hi[0]), float(lo[1]), float(hi[1])


def hertz_summary(h: dict[str, Any]) -> pd.DataFrame:
    rows = []
    paper = h.get("paper") or {}
    for body in ("stalk", "grain"):
        b = h.get(body) or {}
        ref = paper.get(body) or {}
        rows.append(
            {
                "body": body,
                "flat_area_mm2": b.get("flat_area_mm2"),
                "flat_p0_MPa": b.get("flat_p0_MPa"),
                "bump_radius_min_mm": b.get("bump_radius_min_mm"),
                "bump_area_at_min_mm2": b.get("bump_area_at_min_mm2"),
                "bump_radius_max_mm": b.get("bump_radius_max_mm"),
                "bump_area_at_max_mm2": b.get("bump_area_at_max_mm2"),
                "trend_with_radius": b.get("bump_area_trend_with_radius"),
                "change_flat_to_bump_at_max_pct": b.get("change_flat_to_bump_at_max_pct"),
                "paper_area_at_0_mm2": ref.get("area_at_0_mm2"),
                "paper_area_at_10_mm2": ref.get("area_at_10_mm2"),
                "paper_change_pct": ref.get("change_pct"),
            }
        )
    return pd.DataFrame(rows)


def _run_folder(study_dir: Any, kind: str, recorded: Any) -> Any:
    """A run folder a CSV/JSON names (absolute from another machine, or relative), looked up
    by its name under the study's own `<kind>/` folder (a copied study folder still works)."""
    from pathlib import Path

    if recorded is None or (isinstance(recorded, float) and math.isnan(recorded)) or not str(recorded):
        return None
    from bionic.study.folder import runs_dir

    folder = runs_dir(Path(study_dir)) / kind / Path(str(recorded)).name
    return folder if folder.is_dir() else None


def calibration_curves(
    study_dir: Any, design: pd.DataFrame | None, calibration: dict[str, Any] | None
) -> tuple[pd.DataFrame, float | None, str]:
    """Force-deflection curves of the calibration's design runs and its verification run, each
    labelled with its bond stiffnesses and measured E_eq (centre replicates share a label),
    plus the target line's stiffness F/deflection = 48 E_target I / L^3 (the definition E_eq
    is measured with) and its legend text. Empty frame if no run folder is found."""
    from bionic.kinds.bending import read_curve

    frames = []
    if design is not None and "run_folder" in design.columns:
        named = {"k_n", "k_t", "E_eq_Pa"} <= set(design.columns)
        if named:  # one legend entry per design point: the replicates' mean E_eq and their number
            point = design.groupby(["k_n", "k_t"])["E_eq_Pa"].agg(["mean", "size"])
        for _, row in design.iterrows():
            folder = _run_folder(study_dir, "bending", row.get("run_folder"))
            if folder is None:
                continue
            curve = read_curve(folder).to_frame()
            text = f"run {row.get('run')}"
            if named:
                mean, n = point.loc[(row["k_n"], row["k_t"])]
                text = (
                    f"k_n {float(row['k_n']) / 1e12:.3g}, k_t {float(row['k_t']) / 1e12:.3g}: "
                    f"E_eq {float(mean) / 1e9:.3g} GPa" + (f" (mean of {int(n)})" if n > 1 else "")
                )
            frames.append(
                pd.DataFrame(
                    {
                        "run": f"run {row.get('run')}",
                        "label": text,
                        "deflection_mm": curve["deflection_m"] * 1e3,
                        "force_N": curve["force_N"],
                    }
                )
            )
    target, target_text = None, "target"
    cal = calibration or {}
    verification = _run_folder(study_dir, "bending", cal.get("verification_folder"))
    if verification is not None:
        curve = read_curve(verification).to_frame()
        verified = cal.get("verified_modulus_Pa")
        frames.append(
            pd.DataFrame(
                {
                    "run": "verification",
                    "label": "verification run at the solution"
                    + (f": E_eq {float(verified) / 1e9:.4g} GPa" if verified is not None else ""),
                    "deflection_mm": curve["deflection_m"] * 1e3,
                    "force_N": curve["force_N"],
                }
            )
        )
    if design is not None and {"span_m", "second_moment_m4"} <= set(design.columns) and cal.get("target_modulus_Pa"):
        span, inertia = float(design["span_m"].iloc[0]), float(design["second_moment_m4"].iloc[0])
        e_target = float(cal["target_modulus_Pa"])
        target = 48.0 * e_target * inertia / span**3
        target_text = f"target E_eq {e_target / 1e9:.4g} GPa (F = 48 E I δ / L³)"
    frame = (
        pd.concat(frames, ignore_index=True)
        if frames
        else pd.DataFrame(columns=["run", "label", "deflection_mm", "force_N"])
    )
    return frame, target, target_text


def triangle_areas_mm2(vectors_mm: np.ndarray) -> np.ndarray:
    """Top-view (x-y) areas of triangles given by their corners (m, 3, 3)."""
    v = np.asarray(vectors_mm, float)[:, :, :2]
    a, b = v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]
    return 0.5 * np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])


def plate_extent(vectors_m: np.ndarray) -> tuple[float, float, float, float]:
    """The whole plate's x-y box [mm]."""
    whole = np.asarray(vectors_m, float).reshape(-1, 3) * 1e3
    return float(whole[:, 0].min()), float(whole[:, 0].max()), float(whole[:, 1].min()), float(whole[:, 1].max())


def union_extent(boxes: list[tuple[float, float, float, float]]) -> tuple[float, float, float, float]:
    """The smallest box holding all boxes (x0, x1, y0, y1)."""
    return (min(b[0] for b in boxes), max(b[1] for b in boxes), min(b[2] for b in boxes), max(b[3] for b in boxes))


def engine_version(folders: list[Any]) -> str | None:
    """The engine that ran the first of these run folders that says so (done.json's engine block)."""
    import json
    from pathlib import Path

    for folder in folders:
        try:
            done = json.loads((Path(folder) / "done.json").read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue
        engine = done.get("engine") or {}
        if engine.get("version"):
            return (
                f"{engine['version']} ({Path(str(engine.get('binary', ''))).name or 'liggghts'}, "
                f"{engine.get('np', 1)} MPI rank{'s' if engine.get('np', 1) != 1 else ''})"
            )
    return None


def optimum_ramps(
    opt: dict[str, Any], results: pd.DataFrame | None, study: Study
) -> tuple[list[fg.Ramp], float | None]:
    """The Fig. 11 rows from optimum.json: each factor over its design region (results.csv, else
    the study's levels), the response over its observed range with its goal and interval."""
    x = opt.get("x") or {}
    units = {f.name: unit_of(f.path) for f in study.design.factors}
    levels = {f.name: (f.low, f.high) for f in study.design.factors}
    design = split_baseline(results)[0] if results is not None else None
    ramps = []
    for name, value in x.items():
        if design is not None and name in design.columns and len(design):
            low, high = float(design[name].min()), float(design[name].max())
        else:
            low, high = levels.get(name, (float(value), float(value) + 1.0))
        if not low < high:
            low, high = levels.get(name, (low - 0.5, high + 0.5))
        ramps.append(fg.Ramp(name, units.get(name, ""), low, high, float(value)))
    response = str(opt.get("response"))
    if opt.get("predicted") is None:
        raise DataError(f"{OPTIMUM_JSON}: no predicted value of {response} at the optimum")
    predicted = float(opt["predicted"])
    lo_hi = opt.get("interval") or [math.nan, math.nan]
    interval = (float(lo_hi[0]), float(lo_hi[1]))
    if design is not None and response in design.columns and design[response].nunique() > 1:
        low, high = float(design[response].min()), float(design[response].max())
    else:
        low, high = min(interval[0], predicted), max(interval[1], predicted)
    goal = str(opt.get("goal") if opt.get("goal") in ("min", "max", "target") else study.design.goal)
    baseline = opt.get("baseline")
    ramps.append(
        fg.Ramp(
            response,
            unit_of(response),
            low,
            high,
            predicted,
            goal=goal,
            target=study.design.target,
            interval=interval if all(map(math.isfinite, interval)) else None,
            reference=float(baseline) if baseline is not None else None,
            reference_label="smooth plate",
        )
    )
    desirability = opt.get("desirability")
    if desirability is None:
        desirability = float(ramps[-1].desirability(predicted)[0])
    return ramps, float(desirability)


def plate_cell_data(
    wear: pd.DataFrame, bodies: pd.DataFrame | None, depth_test_um: np.ndarray
) -> dict[str, np.ndarray]:
    """The VTK cell arrays of a plate: per-triangle wear (simulated window and test duration),
    contact time, Finnie integral, body index and the whole body's Archard volume."""
    cell = {
        "archard_depth_m": wear["archard_depth_m"].to_numpy(),
        "archard_depth_test_m": depth_test_um * 1e-6,
        "archard_volume_m3": wear["archard_volume_m3"].to_numpy(),
        "contact_time_s": wear["contact_time_s"].to_numpy(),
        "finnie_integral_N_m": wear["finnie_integral_N_m"].to_numpy(),
        "body": wear["body"].to_numpy(dtype=float),
    }
    if bodies is not None and len(bodies):
        per_body = bodies.set_index("body")["archard_volume_m3"]
        cell["body_archard_volume_m3"] = wear["body"].map(per_body).fillna(0.0).to_numpy(dtype=float)
    return cell


def bump_wear(bodies: pd.DataFrame | None, scale: float) -> pd.DataFrame | None:
    """Per-bump wear (wear_bodies.csv without the flat plate, body k = bump k-1) with the volume
    over the test duration [mm^3]; None without bumps."""
    if bodies is None or not len(bodies):
        return None
    bumps = bodies[bodies["body"] > 0]
    if not len(bumps):
        return None
    return pd.DataFrame(
        {
            "bump": bumps["body"].to_numpy() - 1,
            "x_mm": bumps["x_m"].to_numpy() * 1e3,
            "y_mm": bumps["y_m"].to_numpy() * 1e3,
            "archard_volume_m3": bumps["archard_volume_m3"].to_numpy(),
            "archard_volume_test_mm3": bumps["archard_volume_m3"].to_numpy() * scale * 1e9,
            "contact_samples": bumps["contact_samples"].to_numpy(),
            "normal_impulse_N_s": bumps["normal_impulse_N_s"].to_numpy(),
        }
    )
