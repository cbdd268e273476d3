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
            rows.append({"study": folder.parent.parent.name, "kind": folder.parent.name, "run": folder.name,
                         "hash": None, "status": "damaged", "folder": str(folder)})
            continue  # a damaged params.json: shown, never trusted (the next run rewrites it)
        row = {"study": folder.parent.parent.name, "kind": params.get("kind"), "run": folder.name,
               "hash": params.get("hash"), "status": run_status(folder), "folder": str(folder)}
        if row["status"] == "done":
            row["wall_time_s"] = (read_done(folder) or {}).get("wall_time_s")
        for key, value in params.get("params", {}).items():
            if isinstance(value, (int, float, str, bool)):
                row[f"param.{key}"] = value
        rows.append(row)
    return pd.DataFrame(rows)
