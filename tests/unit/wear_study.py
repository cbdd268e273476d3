"""A synthetic study folder with a force and a wear response whose optima lie at different corners,
for the "Which plate" tests (no engine).

results.csv is `plan_design`'s table with known responses plus seeded noise; the optima are the
real `bionic optimize` analysis (`opt_flow.analyze`, `opt_flow.wear_analysis`); the confirmation
runs go through the real `opt_flow.confirm` with the engine replaced by `fake_run_design`, which
returns the known responses at each row (a fixed offset per run, so the means are known).
"""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pandas as pd

from bionic.files import write_csv
from bionic.study import load_study
from bionic.study.folder import StudyOrigin, write_stored
from bionic.workflows import doe as doe_flow
from bionic.workflows import optimize as opt_flow

FORCE = "normal_force_per_patch_mean_N"
WEAR = "wear_track_engagement_l1_mass_loss_mg"
SMOOTH = {FORCE: 0.51, WEAR: 130.0, "mass_loss_mg": 130.0}
#: what a confirmation run i (1, 2, ...) adds to the known response: mean over 2 runs = 0
CONFIRM_OFFSET = {FORCE: 0.002, WEAR: 0.5, "mass_loss_mg": 1.0}


def force_of(d_mm: float, s_mm: float) -> float:
    """Force per patch [N]: smallest at the small-bump, narrow-gap corner (D 2, S 1)."""
    return 0.06 + 0.02 * (d_mm - 2.0) + 0.01 * (s_mm - 1.0) + 0.005 * (s_mm - 1.0) ** 2


def wear_of(d_mm: float, s_mm: float) -> float:
    """Wear [mg]: smallest at the small-bump, wide-gap corner (D 2, S 3)."""
    return 45.0 + 4.0 * (d_mm - 2.0) - 4.0 * (s_mm - 1.0) + 0.3 * (s_mm - 1.0) ** 2


def archard_of(d_mm: float, s_mm: float) -> float:
    """Plain Archard [mg]: the same on every plate (+1.5 %), as measured."""
    return 132.0 + 0.0 * d_mm * s_mm


def values_at(row: pd.Series) -> dict[str, float]:
    if str(row["point_type"]) == doe_flow.BASELINE:
        return dict(SMOOTH)
    d, s = float(row["D"]), float(row["S"])
    return {FORCE: force_of(d, s), WEAR: wear_of(d, s), "mass_loss_mg": archard_of(d, s)}


def study(*extra: str):
    return load_study(None, profile="quick", overrides=list(extra))


def make_results(study_obj, study_dir: Path, noise: float = 1.0, seed: int = 3) -> pd.DataFrame:
    """results.csv as `bionic doe` writes its columns (no run folders: the report then shows no
    sliding runs, which these tests do not need)."""
    table = doe_flow.plan_design(study_obj)
    rng = np.random.default_rng(seed)
    rows = []
    for _, row in table.iterrows():
        values = values_at(row)
        if str(row["point_type"]) != doe_flow.BASELINE:
            values[FORCE] += noise * rng.normal(0, 0.0008)
            values[WEAR] += noise * rng.normal(0, 0.3)
            values["mass_loss_mg"] += noise * rng.normal(0, 1.0)
        rows.append(values)
    results = pd.concat([table, pd.DataFrame(rows)], axis=1).assign(status="done")
    study_dir.mkdir(parents=True, exist_ok=True)
    write_stored(study_dir, study_obj, StudyOrigin(profile=study_obj.profile))  # the folder is this study's
    write_csv(results, study_dir / doe_flow.RESULTS_CSV)
    return results


def fake_run_design(runner: Any, table: pd.DataFrame, kind: Any, study_of: Any, *, label: str = "") -> pd.DataFrame:
    """The confirmation design with known responses (run i: + (-1)^i x CONFIRM_OFFSET)."""
    rows = []
    for _, row in table.iterrows():
        values = values_at(row)
        if str(row["point_type"]) == "confirmation":
            sign = -1.0 if int(row["run"]) % 2 else 1.0
            values = {k: v + sign * CONFIRM_OFFSET[k] for k, v in values.items()}
        rows.append({**values, "status": "done", "run_folder": f"not-a-run-{int(row['run'])}"})
    return pd.concat([table.reset_index(drop=True), pd.DataFrame(rows)], axis=1)


def make_folder(tmp: Path, confirm_runs: int = 2, monkeypatch: Any = None, *extra: str) -> SimpleNamespace:
    """A study folder with results.csv, the force optimum (study folder) and the wear optimum
    (responses/<wear>/), each confirmed by `confirm_runs` fake runs (needs `monkeypatch`)."""
    s = study(*extra)
    study_dir = tmp / s.name
    results = make_results(s, study_dir)
    session = SimpleNamespace(study=s, study_dir=study_dir, runner=None)
    force = opt_flow.analyze(opt_flow.study_request(session), study_dir)
    if confirm_runs:
        monkeypatch.setattr(doe_flow, "run_design", fake_run_design)
        opt_flow.confirm(session, force, confirm_runs)
    wear = opt_flow.wear_analysis(session, confirm_runs)
    return SimpleNamespace(study=s, dir=study_dir, results=results, force=force, wear=wear, session=session)
