"""What the other commands left in a study folder, and which sliding runs the report shows.

Read-only over `<workspace>/<study>/`: the design's results.csv (`bionic doe`), the confirmation
runs (`bionic optimize --confirm`), and every done sliding run folder under `sliding/` (also the
ones `bionic simulate` made). A run counts only if it is done by its post-conditions
(`engine.run.read_done`) and lies inside the study folder; a run folder named in a CSV that points
elsewhere is looked up under the study's own `sliding/` folder by its name, else ignored.

Choice of the two runs of Fig. 9 / Fig. 12: the smooth plate is the design's baseline (the
reference of the response's change), else the confirmation baseline, else the newest smooth
`bionic simulate` run. The bumped run is the one nearest the optimum of `optimum.json` in coded
units (confirmation runs sit exactly on it), else nearest the paper's representative plate
(D 3 mm, S 1 mm, paper 3.2); runs made with the smooth run's settings (load, stroke, speed,
timestep, slice spacing ...) come before any that differ, so the two are a fair comparison.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from bionic.engine.run import read_done
from bionic.errors import BionicError, DataError
from bionic.kinds import registry
from bionic.study import Study
from bionic.study.folder import runs_dir

SLIDING_KIND = "sliding"
#: the paper's representative bumped plate (section 3.2), by study field
PAPER_REPRESENTATIVE: dict[str, float] = {"plate.bump_diameter_mm": 3.0, "plate.bump_spacing_mm": 1.0}
#: settings two compared runs should share (else the report says which differ)
SHARED_SETTINGS = (
    "load_N",
    "stalk_weight_N",
    "speed_m_per_s",
    "stroke_m",
    "strokes",
    "timestep_s",
    "slice_spacing_m",
    "sliding_friction",
    "archard_K",
    "hardness_Pa",
    "test_duration_h",
)
_ORIGIN_RANK = {"confirmation": 0, "design": 1, "simulate": 2}  # bumped: confirmation sits on the optimum
_SMOOTH_RANK = {"design": 0, "confirmation": 1, "simulate": 2}  # smooth: the design's own reference first


@dataclass
class SlidingRun:
    """One done sliding run: its folder, metrics, plate and design factor values."""

    folder: Path
    case: str  # "smooth" | "bumped"
    metrics: dict[str, float]
    factors: dict[str, float] = field(default_factory=dict)
    origin: str = "simulate"  # "design" | "confirmation" | "simulate"
    label: str = ""

    @property
    def finished(self) -> float:
        """When the run finished (done.json), for "the newest run"."""
        done = read_done(self.folder) or {}
        return float(done.get("finished", 0.0) or 0.0)

    def plate_words(self) -> str:
        """The plate in words for a title or sentence, without the run folder's hash:
        "bumped plate, D = 2.98 mm, S = 1 mm" (units from the factor's label)."""
        from bionic.report.labels import unit

        where = ", ".join(f"{k} = {v:.3g} {unit(k)}".rstrip() for k, v in self.factors.items() if np.isfinite(v))
        return f"{self.case} plate" + (f", {where}" if where else "")

    def describe(self) -> str:
        where = ", ".join(f"{k} = {v:.4g}" for k, v in self.factors.items() if np.isfinite(v))
        return f"{self.label or self.origin} ({self.folder.name}{'; ' + where if where else ''})"


@dataclass
class RunChoice:
    """The smooth and bumped runs the report shows, and why these."""

    smooth: SlidingRun | None
    bumped: SlidingRun | None
    target: dict[str, float]
    target_kind: str  # "optimum" | "paper's representative plate" (D 3, S 1: paper 3.2)
    reason_smooth: str = ""
    reason_bumped: str = ""
    distance_coded: float = math.nan
    differences: list[str] = field(default_factory=list)
    candidates: int = 0


def read_json_file(path: Path) -> dict[str, Any] | None:
    """A JSON object from a result file, None if absent; DataError if it cannot be read."""
    path = Path(path)
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise DataError(f"{path}: not readable JSON ({exc.__class__.__name__})") from None
    if not isinstance(data, dict):
        raise DataError(f"{path}: expected a JSON object")
    return data


def read_csv_file(path: Path) -> pd.DataFrame | None:
    """A CSV result table, None if absent; DataError if it cannot be read."""
    path = Path(path)
    if not path.is_file():
        return None
    try:
        return pd.read_csv(path, keep_default_na=False, na_values=[""])
    except (OSError, ValueError, pd.errors.ParserError, UnicodeDecodeError) as exc:
        raise DataError(f"{path}: not a readable CSV table ({exc.__class__.__name__})") from None


def inside(study_dir: Path, path: Path) -> Path | None:
    """`path` resolved if it lies inside the study folder, else None."""
    root = Path(study_dir).resolve()
    resolved = Path(path).resolve()
    return resolved if resolved.is_relative_to(root) else None


def locate_run_folder(study_dir: Path, recorded: str | Path) -> Path | None:
    """A run folder named in a results table: as recorded if inside the study folder, else the
    folder of that name under the study's sliding/ folder (a moved workspace)."""
    recorded = Path(str(recorded))
    root = runs_dir(study_dir)  # `<name>-<key8>/` study folders share `<name>/`'s run folders
    direct = inside(root, recorded)
    if direct is not None and direct.is_dir():
        return direct
    local = root / SLIDING_KIND / recorded.name
    if recorded.name and local.is_dir():
        return local.resolve()
    return None


def run_metrics(folder: Path) -> dict[str, float] | None:
    """The metrics of a done sliding run (None if the run is not done): its metrics.json if
    current, else parsed from its outputs; nothing is written into the run folder."""
    if read_done(Path(folder)) is None:
        return None
    try:
        metrics = registry.get(SLIDING_KIND).read(Path(folder), write=False)
    except BionicError as exc:
        raise DataError(f"{folder}: the metrics of this sliding run cannot be read ({exc})") from None
    return {k: float(v) for k, v in metrics.items()}


def _case(metrics: Mapping[str, float]) -> str:
    return "smooth" if metrics.get("plate_smooth", 0.0) == 1.0 or metrics.get("n_bumps", 1.0) == 0 else "bumped"


def factors_from_setup(folder: Path, study: Study) -> dict[str, float]:
    """Design factor values of a run made outside the design (`bionic simulate`), read from its
    sliding_setup.json; only plate diameter and spacing are known there (others: NaN)."""
    try:
        setup = json.loads((Path(folder) / registry.get(SLIDING_KIND).files["setup"]).read_text(encoding="utf-8"))
        plate = setup["plate"]
    except (OSError, ValueError, KeyError):
        return {}
    known = {"plate.bump_diameter_mm": float(plate.get("bump_diameter_m", math.nan)) * 1e3}
    spacing = plate.get("bump_gap_m") if study.plate.spacing_mode == "gap" else plate.get("bump_pitch_m")
    known["plate.bump_spacing_mm"] = float(spacing) * 1e3 if spacing is not None else math.nan
    return {f.name: known.get(f.path, math.nan) for f in study.design.factors}


def _rows_to_runs(
    study_dir: Path, table: pd.DataFrame, study: Study, origin: str, notes: list[str]
) -> list[SlidingRun]:
    runs: list[SlidingRun] = []
    if "run_folder" not in table.columns:
        return runs
    names = [f.name for f in study.design.factors]
    for _, row in table.iterrows():
        folder = locate_run_folder(study_dir, row["run_folder"])
        if folder is None:
            notes.append(
                f"{origin} run {row.get('run', '?')}: folder {Path(str(row['run_folder'])).name} is not "
                f"in the study folder; not shown"
            )
            continue
        metrics = run_metrics(folder)
        if metrics is None:
            notes.append(f"{origin} run {row.get('run', '?')}: folder {folder.name} is not done; not shown")
            continue
        kind = "smooth" if str(row.get("point_type", "")) == "baseline" else _case(metrics)
        factors = {} if kind == "smooth" else {n: float(row[n]) for n in names if n in row and _finite(row[n])}
        label = (
            f"design baseline (run {int(row['run'])})"
            if kind == "smooth" and origin == "design"
            else f"{origin} run {int(row['run'])}" + (f" ({row['point_type']})" if "point_type" in row else "")
        )
        runs.append(SlidingRun(folder, kind, metrics, factors, origin, label))
    return runs


def _finite(value: Any) -> bool:
    try:
        return math.isfinite(float(value))
    except (TypeError, ValueError):
        return False


def collect_runs(
    study_dir: Path,
    study: Study,
    results: pd.DataFrame | None,
    confirmation: pd.DataFrame | None,
    notes: list[str] | None = None,
) -> list[SlidingRun]:
    """Every done sliding run of the study: design rows, confirmation rows, then the remaining
    folders under sliding/ (each folder once, with its first origin)."""
    notes = notes if notes is not None else []
    runs: list[SlidingRun] = []
    if results is not None:
        runs += _rows_to_runs(study_dir, results, study, "design", notes)
    if confirmation is not None:
        runs += _rows_to_runs(study_dir, confirmation, study, "confirmation", notes)
    seen = {r.folder for r in runs}
    root = runs_dir(study_dir) / SLIDING_KIND
    for folder in sorted(root.glob(f"{SLIDING_KIND}-*")) if root.is_dir() else []:
        folder = folder.resolve()
        if folder in seen or not folder.is_dir():
            continue
        metrics = run_metrics(folder)
        if metrics is None:
            continue
        kind = _case(metrics)
        factors = {} if kind == "smooth" else factors_from_setup(folder, study)
        runs.append(SlidingRun(folder, kind, metrics, factors, "simulate", f"bionic simulate ({kind})"))
        seen.add(folder)
    # a smooth design baseline and a smooth confirmation baseline are the same folder: first wins
    unique: dict[Path, SlidingRun] = {}
    for run in runs:
        unique.setdefault(run.folder, run)
    return list(unique.values())


def coded_distance(values: Mapping[str, float], target: Mapping[str, float], study: Study) -> float:
    """Euclidean distance in coded units (factor low/high = -1/+1); NaN factors count as far."""
    total = 0.0
    for f in study.design.factors:
        half = (f.high - f.low) / 2
        v, t = values.get(f.name, math.nan), target.get(f.name, math.nan)
        if not (math.isfinite(v) and math.isfinite(t)):
            return math.inf
        total += ((v - t) / half) ** 2
    return math.sqrt(total)


def representative_target(study: Study) -> dict[str, float]:
    """The paper's D 3 / S 1 plate as design factor values (other factors at the study's value)."""
    out = {}
    for f in study.design.factors:
        out[f.name] = PAPER_REPRESENTATIVE.get(f.path, float(study.get(f.path)))
    return out


def choose_runs(runs: list[SlidingRun], study: Study, optimum: Mapping[str, Any] | None) -> RunChoice:
    """The smooth baseline and the bumped run nearest the optimum (or D 3 / S 1)."""
    names = [f.name for f in study.design.factors]  # the study's order (a set's would vary between processes)
    x = (optimum or {}).get("x") or {}
    if x and set(x) >= set(names) and all(_finite(x[n]) for n in names):
        target, kind = {n: float(x[n]) for n in names}, "optimum"
    else:
        target, kind = representative_target(study), "paper's representative plate"
    choice = RunChoice(None, None, target, kind, candidates=len(runs))
    smooth = [r for r in runs if r.case == "smooth"]
    if smooth:
        smooth.sort(key=lambda r: (_SMOOTH_RANK.get(r.origin, 9), -r.finished))
        choice.smooth = smooth[0]
        choice.reason_smooth = {
            "design": "the design's smooth-plate baseline",
            "confirmation": "the smooth baseline of the confirmation runs",
        }.get(smooth[0].origin, "the newest smooth-plate run of `bionic simulate`")
    bumped = [r for r in runs if r.case == "bumped"]
    if bumped:
        # a bumped run made with other settings than the smooth one (another stroke, speed, code
        # version ...) is not a fair comparison: runs with the smooth run's settings come first
        scored = sorted(
            bumped,
            key=lambda r: (
                bool(setting_differences(choice.smooth, r)),
                round(coded_distance(r.factors, target, study), 9),
                _ORIGIN_RANK.get(r.origin, 9),
                r.metrics.get("seed", 0.0),
                -r.finished,
            ),
        )
        best = scored[0]
        choice.bumped = best
        choice.distance_coded = coded_distance(best.factors, target, study)
        where = ", ".join(f"{k} = {v:.4g}" for k, v in target.items())
        if math.isfinite(choice.distance_coded):
            choice.reason_bumped = (
                f"{best.describe()}: nearest bumped run to the {kind} ({where}); "
                f"distance {choice.distance_coded:.3g} in coded units"
            )
        else:
            choice.reason_bumped = f"{best.describe()}: the only kind of bumped run available ({kind}: {where})"
    choice.differences = setting_differences(choice.smooth, choice.bumped)
    return choice


def setting_differences(smooth: SlidingRun | None, bumped: SlidingRun | None) -> list[str]:
    """The SHARED_SETTINGS in which two runs differ ("key: smooth a, bumped b")."""
    if smooth is None or bumped is None:
        return []
    out = []
    for key in SHARED_SETTINGS:
        a, b = smooth.metrics.get(key), bumped.metrics.get(key)
        if a is not None and b is not None and not math.isclose(a, b, rel_tol=1e-6, abs_tol=0.0):
            out.append(f"{key}: smooth {a:.6g}, bumped {b:.6g}")
    return out
