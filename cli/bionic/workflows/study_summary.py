"""What a study found, read back from its folder: the calibrated stalk, the force optimum and the
wear optimum (factor values, the predicted value with its unit and 95 % prediction interval, the
confirmation runs' mean) and the report's path.

`bionic study` prints it last and gives it as its `--json` headline. It is read from the files
the steps wrote (calibration.json, optimum.json, responses/<wear>/optimum.json, report/), so a
study whose steps were all up to date says the same as the run that made them.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from bionic import study_files as sf
from bionic.units import unit_ascii, unit_of

if TYPE_CHECKING:  # pragma: no cover
    from bionic.study import Study

#: a headline value: a number, a word, a flag, an interval, or absent
HeadlineValue = float | int | str | bool | list[float] | None


@dataclass(frozen=True)
class FactorValue:
    """One design factor at an optimum: its short name, value and unit (from the study field)."""

    name: str
    value: float
    unit: str


@dataclass(frozen=True)
class OptimumSummary:
    """One optimum of the study: `role` is "force" (design.response) or "wear" (design.wear_response)."""

    role: str
    response: str
    unit: str
    factors: tuple[FactorValue, ...]
    predicted: float | None
    interval: tuple[float, float] | None
    on_edge: bool
    confirmed_mean: float | None
    confirmation_runs: int
    change_vs_baseline_percent: float | None
    file: Path
    #: the confirmation runs' mean inside the 95 % prediction interval of a mean of that many runs
    #: (None: no confirmation, or an optimum.json from before it was recorded)
    confirmed_inside_interval: bool | None = None
    confirmation_interval: tuple[float, float] | None = None

    def headline(self) -> dict[str, HeadlineValue]:
        """The optimum's numbers under `<role>_...` keys (factor keys carry their unit: force_optimum_D_mm)."""
        r = self.role
        out: dict[str, HeadlineValue] = {f"{r}_response": self.response, f"{r}_unit": self.unit}
        for f in self.factors:
            out[f"{r}_optimum_{f.name}{'_' + f.unit if f.unit else ''}"] = f.value
        out[f"{r}_predicted"] = self.predicted
        out[f"{r}_interval"] = list(self.interval) if self.interval is not None else None
        out[f"{r}_on_edge"] = self.on_edge
        out[f"{r}_confirmed_mean"] = self.confirmed_mean
        out[f"{r}_confirmed_inside_interval"] = self.confirmed_inside_interval
        out[f"{r}_change_vs_baseline_percent"] = self.change_vs_baseline_percent
        return out


@dataclass(frozen=True)
class CalibrationSummary:
    """The calibrated bond stiffness and its verification run."""

    normal_stiffness_N_per_m3: float | None
    tangential_stiffness_N_per_m3: float | None
    verified_modulus_Pa: float | None
    target_modulus_Pa: float | None
    relative_error: float | None
    file: Path


@dataclass(frozen=True)
class StudySummary:
    """The study's results as its folder holds them (each part None when its step has not run)."""

    study_dir: Path
    calibration: CalibrationSummary | None
    force: OptimumSummary | None
    wear: OptimumSummary | None
    report_html: Path | None
    wear_off: bool = False  # design.wear_response = none: no wear optimum is sought

    def headline(self) -> dict[str, HeadlineValue]:
        """The front page's headline numbers as one flat object (the --json headline of `bionic study`)."""
        out: dict[str, HeadlineValue] = {}
        c = self.calibration
        if c is not None:
            out.update(
                {
                    "normal_stiffness_N_per_m3": c.normal_stiffness_N_per_m3,
                    "tangential_stiffness_N_per_m3": c.tangential_stiffness_N_per_m3,
                    "verified_modulus_Pa": c.verified_modulus_Pa,
                    "calibration_relative_error": c.relative_error,
                }
            )
        for optimum in (self.force, self.wear):
            if optimum is not None:
                out.update(optimum.headline())
        return out

    def files(self) -> dict[str, Path]:
        """The study's result files (absolute paths): the report, optimum and calibration files."""
        out: dict[str, Path] = {}
        if self.report_html is not None:
            out["report_html"] = self.report_html
        if self.calibration is not None:
            out["calibration_json"] = self.calibration.file
        for optimum in (self.force, self.wear):
            if optimum is not None:
                out[f"{optimum.role}_optimum_json"] = optimum.file
        return out


def _number(value: object) -> float | None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(float(value)):
        return None
    return float(value)


def _read_json(path: Path) -> dict[str, object] | None:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def _interval(value: object) -> tuple[float, float] | None:
    if isinstance(value, (list, tuple)) and len(value) == 2:
        lo, hi = _number(value[0]), _number(value[1])
        if lo is not None and hi is not None:
            return (lo, hi)
    return None


def read_optimum(path: Path, role: str, factor_units: dict[str, str]) -> OptimumSummary | None:
    """An optimum.json as an `OptimumSummary` (None if absent or unreadable)."""
    data = _read_json(path)
    if data is None:
        return None
    response = str(data.get("response", ""))
    x = data.get("x")
    factors = tuple(
        FactorValue(str(name), float(value), factor_units.get(str(name), ""))
        for name, value in (x.items() if isinstance(x, dict) else ())
        if _number(value) is not None
    )
    confirmation = data.get("confirmation")
    confirmed = confirmation if isinstance(confirmation, dict) else {}
    runs = confirmed.get("runs", 0)
    return OptimumSummary(
        role=role,
        response=response,
        unit=unit_ascii(response),
        factors=factors,
        predicted=_number(data.get("predicted")),
        interval=_interval(data.get("interval")),
        on_edge=bool(data.get("on_edge")),
        confirmed_mean=_number(confirmed.get("mean")),
        confirmation_runs=int(runs) if isinstance(runs, int) else 0,
        change_vs_baseline_percent=_number(data.get("change_vs_baseline_percent")),
        file=path.resolve(),
        confirmed_inside_interval=inside if isinstance(inside := confirmed.get("mean_inside_interval"), bool) else None,
        confirmation_interval=_interval(confirmed.get("interval_mean_of_runs")),
    )


def read_calibration(path: Path) -> CalibrationSummary | None:
    """calibration.json as a `CalibrationSummary` (None if absent or unreadable)."""
    data = _read_json(path)
    if data is None:
        return None
    return CalibrationSummary(
        normal_stiffness_N_per_m3=_number(data.get("normal_stiffness_N_per_m3")),
        tangential_stiffness_N_per_m3=_number(data.get("tangential_stiffness_N_per_m3")),
        verified_modulus_Pa=_number(data.get("verified_modulus_Pa")),
        target_modulus_Pa=_number(data.get("target_modulus_Pa")),
        relative_error=_number(data.get("relative_error")),
        file=path.resolve(),
    )


def summarize_study(study: Study, study_dir: Path) -> StudySummary:
    """The study's results from its folder."""
    folder = Path(study_dir)
    units = {spec.name: unit_of(spec.path) for spec in study.design.factors}
    wear_response = study.design.wear_response
    wear = None
    if wear_response != "none":
        wear = read_optimum(sf.response_dir(folder, wear_response) / sf.OPTIMUM_JSON, "wear", units)
    html = folder / sf.REPORT_DIR / sf.REPORT_HTML
    return StudySummary(
        study_dir=folder.resolve(),
        calibration=read_calibration(folder / sf.CALIBRATION_JSON),
        force=read_optimum(folder / sf.OPTIMUM_JSON, "force", units),
        wear=wear,
        report_html=html.resolve() if html.is_file() else None,
        wear_off=wear_response == "none",
    )
