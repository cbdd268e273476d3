"""`bionic doe`: a design over study fields -> one validated study per point -> run specs ->
run folders executed in parallel (cached, resumable) -> one results table.

The machinery is generic (`run_design`: any run kind through the session's Runner): the bending
calibration uses it with the bending kind; `bionic doe` runs the sliding kind (`DESIGN_KIND`,
from the kinds registry).

Seeds: run i of the design (standard order, i = 1..N) gets seed `design.seed + i - 1`, so
centre replicates differ by seed (otherwise a deterministic simulation gives zero pure error)
and adding centre points never changes the seeds, hence the cached folders, of earlier runs.
The smooth-plate baseline gets `design.seed`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from bionic import doe
from bionic.calibration import calibrated_study
from bionic.engine.runner import Runner
from bionic.errors import DataError, StudyError
from bionic.files import write_csv, write_json
from bionic.kinds import registry
from bionic.kinds.base import RunKind
from bionic.metrics.mechanisms.registry import level_columns
from bionic.study import Study
from bionic.study_files import BASELINE, RESULTS_CSV, split_baseline  # noqa: F401 - re-exported

if TYPE_CHECKING:  # pragma: no cover
    from bionic.session import Session

DESIGN_CSV = "design.csv"
DOE_JSON = "doe.json"
#: the run kind of a study's design (`bionic doe`, `bionic optimize --confirm`)
DESIGN_KIND = "sliding"
#: columns of a results table that are not metrics
META_COLUMNS = ("run", "std_order", "point_type", "plate_kind", "seed")


# ------------------------------------------------------------------------------ the design
def design_factors(study: Study) -> list[doe.Factor]:
    """The study's design factors; each path must be a numeric field of the study."""
    factors = []
    for i, spec in enumerate(study.design.factors):
        try:
            value = study.get(spec.path)
        except (AttributeError, IndexError, ValueError, KeyError):
            raise StudyError(f"design.factors.{i}.path = {spec.path!r}: not a field of the study") from None
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise StudyError(f"design.factors.{i}.path = {spec.path!r}: not a numeric field (it holds {value!r})")
        factors.append(doe.Factor(spec.name, float(spec.low), float(spec.high), spec.path))
    return factors


def plan_design(study: Study) -> pd.DataFrame:
    """The design table of a study: run, std_order, point_type, plate_kind, seed, coded and
    natural factor columns; the smooth-plate baseline (if asked for) is the last row."""
    section = study.design
    factors = design_factors(study)
    table = doe.design_table(
        factors, section.kind, variant=section.ccd_variant, center_points=section.center_points, levels=section.levels
    )
    table.insert(0, "run", np.arange(1, len(table) + 1))
    table.insert(3, "plate_kind", "bumped")
    table.insert(4, "seed", section.seed + table["std_order"].to_numpy() - 1)
    if section.baseline:
        base: dict[str, Any] = {
            "run": len(table) + 1,
            "std_order": 0,
            "point_type": BASELINE,
            "plate_kind": "smooth",
            "seed": section.seed,
        }
        for f in factors:
            base[f"coded_{f.name}"] = np.nan
            base[f.name] = np.nan
        table = pd.concat([table, pd.DataFrame([base])], ignore_index=True)
    return table


def point_study(study: Study, row: Mapping[str, Any], factors: Sequence[doe.Factor]) -> Study:
    """The validated study of one design row (the baseline: the smooth plate)."""
    if row.get("point_type") == BASELINE:
        return study.with_values({"plate.kind": "smooth"})
    values: dict[str, float | str] = {f.path: float(row[f.name]) for f in factors}
    values["plate.kind"] = str(row.get("plate_kind", "bumped"))
    try:
        return study.with_values(values)
    except StudyError as exc:
        where = ", ".join(f"{f.name} = {float(row[f.name]):g}" for f in factors)
        raise StudyError(f"design run {int(row['run'])} ({where}): {exc}") from None


# ----------------------------------------------------------------------- generic machinery
def execution_order(table: pd.DataFrame) -> list[int]:
    """Row indices in the order the runs are started: baseline rows first, then the design in
    its own order.  The smooth-plate baseline is the costliest run of a sliding design (the stalk
    rests on the plate with ~200 contacts: ~1.3 x a bumped run); started last it would run alone
    at the end of the batch (longest first keeps both workers busy).  Results keep the table's
    order."""
    kinds = table["point_type"].astype(str).tolist() if "point_type" in table.columns else [""] * len(table)
    return sorted(range(len(table)), key=lambda i: kinds[i] != BASELINE)


def run_design(
    runner: Runner, table: pd.DataFrame, kind: RunKind, study_of: Callable[[pd.Series], Study], *, label: str = "design"
) -> pd.DataFrame:
    """Run every row of a design table (row -> `study_of(row)`, seed `row["seed"]`) as a run of
    `kind` and return the table with the metrics of each run.

    The runner prepares all folders first (a bad point fails before any engine time is spent),
    runs them in parallel (the baseline first, see `execution_order`), reuses done folders (an
    interrupted design resumes) and stops on any failed run.  Adds the metric columns,
    `run_folder` and `status` (done | cached).
    """
    if table.empty:
        raise DataError(f"{label}: the design table has no runs")
    jobs = [(study_of(row), int(row["seed"])) for _, row in table.iterrows()]
    results = runner.run(kind, jobs, label=label, order=execution_order(table), distinct=True)
    outcomes = runner.last.outcomes
    internal = frozenset(level_columns())  # a law's mass loss over K: metrics.json only
    rows = [
        {
            k: float(v)
            for k, v in metrics.items()
            if isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool) and k not in internal
        }
        for _, metrics in results
    ]
    metrics_frame = pd.DataFrame(rows)
    out = table.reset_index(drop=True).copy()
    for name in [c for c in metrics_frame.columns if c in out.columns]:
        # a metric echoing a design column (e.g. the run's seed): keep one if they agree
        design_values = pd.to_numeric(out[name], errors="coerce").to_numpy(dtype=float)
        if np.allclose(design_values, metrics_frame[name].to_numpy(dtype=float), equal_nan=True):
            metrics_frame = metrics_frame.drop(columns=name)
        else:
            metrics_frame = metrics_frame.rename(columns={name: f"metric_{name}"})
    runs = pd.DataFrame({"run_folder": [str(folder) for folder, _ in results], "status": [o.status for o in outcomes]})
    # one concat and a copy: columns inserted one by one into ~200 metric columns fragmented the frame
    # (pandas' PerformanceWarning, 12 times per engine tier)
    return pd.concat([out, metrics_frame, runs], axis=1).copy()


# ----------------------------------------------------------------------------- bionic doe
@dataclass
class DoeResult:
    """What `bionic doe` produced."""

    table: pd.DataFrame
    files: dict[str, Path]
    response: str
    factors: list[str]
    calibrated: bool = False
    notes: list[str] = field(default_factory=list)

    @property
    def counts(self) -> dict[str, int]:
        return {str(k): int(v) for k, v in self.table["status"].value_counts().items()}

    def baseline_value(self) -> float | None:
        rows = self.table[self.table["point_type"] == BASELINE]
        if rows.empty or self.response not in rows:
            return None
        return float(rows[self.response].iloc[0])

    def payload(self) -> dict[str, Any]:
        design = self.table[self.table["point_type"] != BASELINE]
        values = design[self.response] if self.response in design else pd.Series(dtype=float)
        return {
            "runs": int(len(self.table)),
            "design_runs": int(len(design)),
            "status": self.counts,
            "response": self.response,
            "factors": self.factors,
            "response_min": float(values.min()) if len(values) else None,
            "response_max": float(values.max()) if len(values) else None,
            "baseline": self.baseline_value(),
            "calibrated_stalk": self.calibrated,
            "files": {k: str(v) for k, v in self.files.items()},
            "notes": self.notes,
        }


def design_kind(kind: RunKind | None = None) -> RunKind:
    """The run kind a design runs: `kind`, else the sliding simulation (from the registry)."""
    return kind if kind is not None else registry.get(DESIGN_KIND)


def run_doe(session: Session, kind: RunKind | None = None, *, dry_run: bool = False) -> DoeResult:
    """Build the study's design, run every point (and the smooth baseline), write results.csv."""
    study = session.study
    factors = design_factors(study)
    table = plan_design(study)
    out_dir = session.study_dir
    files: dict[str, Path] = {"design": write_csv(table, out_dir / DESIGN_CSV)}
    notes: list[str] = []
    if dry_run:
        return DoeResult(table.assign(status="planned"), files, study.design.response, [f.name for f in factors])
    base, calibrated = calibrated_study(study, out_dir)
    if calibrated:
        notes.append("the stalk uses the calibrated bond stiffness (calibration.json)")
    results = run_design(
        session.runner, table, design_kind(kind), lambda row: point_study(base, row, factors), label=f"doe {study.name}"
    )
    response = study.design.response
    if response not in results.columns:
        metric_names = [c for c in results.columns if c not in table.columns and c not in ("run_folder", "status")]
        raise DataError(
            f"design.response = {response!r}: not a metric of the runs (metrics: {', '.join(metric_names)})"
        )
    files["results"] = write_csv(results, out_dir / RESULTS_CSV)
    result = DoeResult(results, files, response, [f.name for f in factors], calibrated, notes)
    summary = {
        "study": study.name,
        "profile": study.profile,
        "design": study.design.model_dump(mode="json"),
        **result.payload(),
    }
    files["summary"] = out_dir / DOE_JSON
    summary["files"]["summary"] = str(files["summary"])
    write_json(summary, files["summary"])
    return result


def read_results(path: Path) -> pd.DataFrame:
    """A results table written by `bionic doe` (or any CSV); unreadable files are DataErrors."""
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: no such file (run `bionic doe STUDY` first, or give --data FILE)")
    try:
        # only a blank cell is missing; 'n/a' and the like stay text and are reported as such
        frame = pd.read_csv(path, keep_default_na=False, na_values=[""])
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise DataError(
            f"{path}: not a readable CSV table ({exc.__class__.__name__}: {str(exc).splitlines()[0]})"
        ) from None
    if frame.empty:
        raise DataError(f"{path}: the table has no rows")
    return frame


def finite_or_none(value: Any) -> float | None:
    try:
        number = float(value)
    except (TypeError, ValueError):
        return None
    return number if math.isfinite(number) else None
