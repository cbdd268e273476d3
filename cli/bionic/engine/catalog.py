"""A table of all runs built from the run folders themselves (never from file names)."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from bionic.engine.run import PARAMS, read_done, run_status


def runs_table(workspace: Path, kind: str | None = None) -> pd.DataFrame:
    """One row per run folder: identity from params.json, status and timing from done/failed."""
    rows = []
    for params_path in sorted(Path(workspace).glob(f"*/{kind or '*'}/*/{PARAMS}")):
        folder = params_path.parent
        try:
            params = json.loads(params_path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            params = None
        if not isinstance(params, dict) or not isinstance(params.get("params", {}), dict):
            rows.append(
                {
                    "study": folder.parent.parent.name,
                    "kind": folder.parent.name,
                    "run": folder.name,
                    "hash": None,
                    "status": "damaged",
                    "folder": str(folder),
                }
            )
            continue  # a damaged params.json: shown, never trusted (the next run rewrites it)
        row = {
            "study": folder.parent.parent.name,
            "kind": params.get("kind"),
            "run": folder.name,
            "hash": params.get("hash"),
            "status": run_status(folder),
            "folder": str(folder),
        }
        if row["status"] == "done":
            row["wall_time_s"] = (read_done(folder) or {}).get("wall_time_s")
        for key, value in params.get("params", {}).items():
            if isinstance(value, (int, float, str, bool)):
                row[f"param.{key}"] = value
        rows.append(row)
    return pd.DataFrame(rows)


def _json(path: Path) -> dict:
    try:
        value = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return value if isinstance(value, dict) else {}


def _study_profiles(study_dir: Path) -> dict[str, str]:
    """Run folder name -> profile, from the study's own records (for runs made before
    origin.json): the runs of results.csv / confirmation.csv (doe.json's profile) and of
    calibration_design.csv (calibration.json's)."""
    import csv

    out: dict[str, str] = {}
    for record, tables in (
        ("doe.json", ("results.csv", "confirmation.csv")),
        ("calibration.json", ("calibration_design.csv",)),
    ):
        profile = _json(study_dir / record).get("profile")
        if not profile:
            continue
        for table in tables:
            try:
                with (study_dir / table).open(encoding="utf-8", newline="") as handle:
                    for row in csv.DictReader(handle):
                        if row.get("run_folder"):
                            out.setdefault(Path(row["run_folder"]).name, str(profile))
            except OSError:
                continue
    return out


def describe_runs(workspace: Path, kind: str | None = None) -> pd.DataFrame:
    """`runs_table` plus what each run is: the study it was made for (origin.json, else the
    study.json of its folder, not the folder's name alone), profile (origin.json, else the
    study's records), seed, plate kind and the design point (bump diameter D, gap S and pitch
    [mm], from the run's setup file) for sliding runs."""
    table = runs_table(workspace, kind=kind)
    if table.empty:
        return table
    profiles: dict[str, dict[str, str]] = {}
    extra = []
    for _, row in table.iterrows():
        folder = Path(row["folder"])
        origin = _json(folder / "origin.json").get("requested_by") or []
        names = sorted({str(e.get("profile")) for e in origin if isinstance(e, dict) and e.get("profile")})
        studies = sorted({str(e.get("study")) for e in origin if isinstance(e, dict) and e.get("study")})
        if not names:
            study_dir = folder.parent.parent
            known = profiles.setdefault(str(study_dir), _study_profiles(study_dir))
            names = [known[folder.name]] if folder.name in known else []
        setup = _json(folder / "sliding_setup.json").get("plate") or {}
        if setup.get("plate_kind") == "smooth":
            setup = {}  # a smooth plate has no design point (its bump fields are the study's unused values)
        d, gap, pitch = (setup.get(k) for k in ("bump_diameter_m", "bump_gap_m", "bump_pitch_m"))
        group = folder.parent.parent
        extra.append(
            {
                # the study the run was made for, from its own record (origin.json), else the
                # study.json of the folder it lives in; the folder's name only when neither says
                "study": ",".join(studies) or str(_json(group / "study.json").get("name") or group.name),
                "profile": ",".join(names),
                "seed": row.get("param.seed"),
                "plate": row.get("param.plate_kind", ""),
                "D_mm": 1e3 * d if isinstance(d, (int, float)) and d else None,
                "S_mm": 1e3 * gap if isinstance(gap, (int, float)) and d else None,
                "pitch_mm": 1e3 * pitch if isinstance(pitch, (int, float)) and d else None,
            }
        )
    described = pd.DataFrame(extra)
    return pd.concat([table.drop(columns="study").reset_index(drop=True), described], axis=1)
