"""The names of the files the commands write into a study folder, in one light module.

The producers (`bionic.workflows.*`, `bionic.calibration`, `bionic.reconcile.workflow`) and the
consumer (`bionic.report`) import them from here, so the report never reaches up into the
workflows for a file name. Only the standard library is imported (the CLI stays light).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

# ------------------------------------------------------------------ every command that writes a study folder
#: the folder's self-description: the key and the resolved study its outputs are made from
#: (`bionic.study.folder`); a study with other inputs writes to its own `<name>-<key8>/`
STUDY_JSON = "study.json"

# ------------------------------------------------------------------ bionic calibrate
CALIBRATION_JSON = "calibration.json"
CALIBRATION_FAILED_JSON = "calibration_failed.json"
CALIBRATION_DESIGN_CSV = "calibration_design.csv"
CALIBRATION_ANOVA_CSV = "calibration_anova.csv"
CALIBRATION_CURVES_PNG = "calibration_force_deflection.png"
CALIBRATION_SURFACE_PNG = "calibration_surface.png"
#: the columns of calibration_design.csv: the two bond stiffnesses and the measured modulus
CALIBRATION_KN, CALIBRATION_KT, CALIBRATION_RESPONSE = "k_n", "k_t", "E_eq_Pa"

# ------------------------------------------------------------------ bionic doe
RESULTS_CSV = "results.csv"
#: point_type of the smooth-plate baseline row of results.csv
BASELINE = "baseline"

# ------------------------------------------------------------------ bionic optimize
OPTIMUM_JSON = "optimum.json"
CONFIRMATION_CSV = "confirmation.csv"
FIT_REPORT_TXT = "fit_report.txt"
#: a study's other single-response analyses (e.g. its wear response) live in <study>/responses/<name>/,
#: so they never overwrite the design response's optimum.json / confirmation.csv in the study folder
RESPONSES_DIR = "responses"

# ------------------------------------------------------------------ bionic wear-stages
#: mass loss against time per plate and mechanism, one row per stage end (docs/wear-evolving.md)
WEAR_STAGES_CSV = "wear_stages.csv"
#: the height left of every bump of the bumped plate at the end of the test
BUMP_HEIGHTS_CSV = "bump_heights.csv"
#: `bionic wear-stages --check-stages`: each mechanism's end-of-test mass at N / 2 and N stages
WEAR_STAGES_CONVERGENCE_CSV = "wear_stages_convergence.csv"


def seeded(name: str, seed: int) -> str:
    """A study-folder file of a run at placement seed ``seed``: the name itself at seed 0 (what
    the report reads), ``<stem>_seed<seed><suffix>`` otherwise, so a loop at another seed never
    overwrites the seed-0 table (the seed is a run option, not part of the study's key)."""
    if seed == 0:
        return name
    stem, dot, suffix = name.rpartition(".")
    return f"{stem}_seed{seed}{dot}{suffix}"


# ------------------------------------------------------------------ bionic hertz
HERTZ_DIR = "hertz"
HERTZ_CSV, HERTZ_PNG, HERTZ_JSON = "hertz.csv", "hertz.png", "hertz.json"

# ------------------------------------------------------------------ bionic reconcile
RECONCILE_DIR = "reconcile"
RECONCILE_JSON = "reconcile.json"
#: `bionic sensitivity` (reconcile/uncertainty.py): the input-uncertainty result and its Morris indices
SENSITIVITY_JSON = "sensitivity.json"
SENSITIVITY_CSV = "sensitivity.csv"
RECONCILE_MD = "reconcile.md"
RECONCILE_ROWS_CSV = "rows.csv"
RECONCILE_CANDIDATES_CSV = "candidates.csv"
RECONCILE_PLOT_PNG = "measured_vs_predicted.png"

# ------------------------------------------------------------------ bionic report
REPORT_DIR = "report"
REPORT_HTML = "report.html"


def safe_name(name: str) -> str:
    """A response name as a file or folder name (what `bionic optimize` prefixes its files with)."""
    return re.sub(r"[^A-Za-z0-9_-]", "_", name)[:60] or "response"


def response_dir(study_dir: Path, response: str) -> Path:
    """Where the analysis of one response other than the design response is written."""
    return Path(study_dir) / RESPONSES_DIR / safe_name(response)


def split_baseline(frame: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(design rows, baseline rows) of a results table; tables without point_type have no baseline."""
    if "point_type" not in frame.columns:
        return frame, frame.iloc[0:0]
    is_base = frame["point_type"].astype(str) == BASELINE
    return frame[~is_base].reset_index(drop=True), frame[is_base].reset_index(drop=True)
