"""`bionic wear-stages`: the wear test in stages on a plate that wears (issue 21,
docs/wear-evolving.md).

The study's `wear.stages` N (0 = off: one stage, the initial-cap answer) splits the test at
`geometry.worn.stage_times_s` (first stage `wear.stage_first_s`, the rest log-spaced).  Stage k
is a sliding run on the plate the earlier stages left (`kinds.wear_stage.stage_spec`; the first,
unworn, stage is the study's ordinary sliding run), run through the session's Runner, so every
stage is cached and a killed loop resumes at the stage it stopped in.  `wear.stage_law` gives each
bump's volume from the stage's contact data x the stage's real duration, which cuts the caps
flat for the next stage; every other law with a per-run rate (Archard, pressure_power,
track_engagement at the study's parameters) is evaluated on the same stage runs, so its rows
follow the driving law's geometry (only the driving law's rows are self-consistent).  The smooth
plate does not change shape (a flat plate worn evenly stays flat): its one ordinary run gives its
rate at every stage.

`wear.stage_rule` says which plate a stage's rate is read on.  `start` (default): the plate at the
stage's start (explicit Euler; N runs); under a law whose rate grows as the caps flatten it lags,
and log-spaced stages leave most of the test to the last one.  `trapezoid` (Heun's method,
predictor-corrector): the stage's start rate predicts its end plate, a run on that plate gives the
end rate, the stage takes their mean (the driving law's mean per-bump volumes cut the caps), and
the next stage starts from the run on the predicted plate (PEC: not rerun on the corrected one);
N + 1 runs, second order in the stage length.

Writes `wear_stages.csv` (one row per plate, mechanism and stage end) and `bump_heights.csv`
(every bump's height left at the end of the test) in the study folder; a loop at another
placement seed writes `wear_stages_seed<N>.csv` and `bump_heights_seed<N>.csv` beside them.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from bionic.calibration import calibrated_study
from bionic.errors import StudyError
from bionic.files import write_csv
from bionic.geometry.plate import PlateGeometry
from bionic.geometry.worn import PlateState, stage_times_s
from bionic.kinds import sliding
from bionic.kinds.wear_stage import WearStageKind, next_state, run_contacts, stage_spec, stage_volumes_m3
from bionic.study import Study
from bionic.study_files import BUMP_HEIGHTS_CSV, WEAR_STAGES_CONVERGENCE_CSV, WEAR_STAGES_CSV, seeded
from bionic.units import SECONDS_PER_HOUR

if TYPE_CHECKING:  # pragma: no cover
    from bionic.engine.run import RunSpec
    from bionic.engine.runner import Runner
    from bionic.metrics.mechanisms.contacts import RunContacts
    from bionic.metrics.mechanisms.per_bump import MassLoss
    from bionic.metrics.mechanisms.registry import CurveFunction
    from bionic.session import Session

#: reads a done run's contact data (folder, the metrics the Runner read): `kinds.wear_stage.run_contacts`
ContactReader = Callable[[Path, Mapping[str, Any]], "RunContacts"]

#: the columns of wear_stages.csv, in order
STAGE_COLUMNS = (
    "stage",
    "time_h",
    "plate",
    "mechanism",
    "drives_geometry",
    "mass_loss_mg",
    "bump_volume_mm3",
    "stage_volume_mm3",
    "bumps_touched",
    "contact_pressure_mean_MPa",
    "patch_area_mean_mm2",
    "run_folder",
    "contact_time_h",
    "end_run_folder",
)


class _StageOnState(WearStageKind):
    """The wear_stage kind with one stage's plate state bound.  The Runner asks it for
    ``spec(None, seed)``: its job index keys on the study alone, which every stage of a loop shares,
    so a stage is a job without a study; the run folder's hash still covers the state (an input)."""

    def __init__(self, study: Study, state: PlateState) -> None:
        super().__init__()
        self._study, self._state = study, state

    def spec(self, study: Study | None, seed: int = 0) -> RunSpec:
        return stage_spec(self._study, self._state, seed)

    def __reduce__(self):  # noqa: ANN204 - travels as the plain kind (accept and parse need no state)
        return (WearStageKind, ())


def stage_mechanisms(study: Study) -> dict[str, MassLoss]:
    """Every law with a per-run rate at the study's parameters: name -> mass loss [mg] of a run."""
    from bionic.metrics.mechanisms import registry
    from bionic.metrics.mechanisms.laws import archard

    out: dict[str, MassLoss] = {"archard": archard.mass_loss_mg}
    for law in registry.curve_laws():
        if law.parameter is None or law.curve is None or not law.stage_law:
            continue  # a law that wears the caps itself would count the stages' flattening twice
        out[law.name] = partial(
            _at_value, law.curve, float(getattr(study.wear, law.parameter.field)) * law.parameter.si_scale
        )
    return out


def _at_value(curve: CurveFunction, value: float, run: RunContacts) -> float:
    return curve(run, value)


def contact_summary(run: RunContacts, plate_kind: str) -> tuple[int, float, float]:
    """(bumps touched, mean contact pressure [Pa], mean patch area [m^2]) of a run: over the
    bump patches of a bumped plate, the flat patches of a smooth one; pressure = total force /
    total area of those patches (`pressure_power.patch_area_m2`: strips, ellipses, worn plateaus)."""
    from bionic.metrics.mechanisms.laws.pressure_power import patch_area_m2

    patches = run.patches
    on = patches[patches["body"] > 0] if plate_kind == "bumped" else patches[patches["body"] == 0]
    touched = int(on.loc[on["force_N"] > 0, "body"].nunique()) if plate_kind == "bumped" else 0
    if on.empty:
        return touched, float("nan"), float("nan")
    area = patch_area_m2(on, run.geometry)
    total = float(area.sum())
    pressure = float(on["force_N"].sum()) / total if total > 0 else float("nan")
    return touched, pressure, float(area.mean())


#: the stage-count check's tolerance: the end-of-test bumped mass of every mechanism at N stages
#: within this of the one at N / 2 (issue 21; docs/wear-evolving.md)
STAGE_COUNT_TOLERANCE = 0.02
#: the columns of wear_stages_convergence.csv
CONVERGENCE_COLUMNS = ("mechanism", "stages_half", "stages", "mass_loss_half_mg", "mass_loss_mg", "change", "converged")


@dataclass(frozen=True)
class StageLoop:
    """One loop's outcome before anything is written: the stage table, the bumps' heights, the
    run folders, and the bookkeeping check (summed stage volumes of the driving law vs the
    plate's worn volume)."""

    table: pd.DataFrame
    heights: pd.DataFrame
    folders: tuple[Path, ...]
    volume_gap: float

    def end_mass_mg(self, plate_kind: str = "bumped") -> dict[str, float]:
        """Mechanism -> mass loss [mg] at the end of the test on one plate."""
        end = self.table[(self.table["stage"] == self.table["stage"].max()) & (self.table["plate"] == plate_kind)]
        return {str(row.mechanism): float(row.mass_loss_mg) for row in end.itertuples(index=False)}


@dataclass(frozen=True)
class WearStagesResult:
    """What `run_wear_stages` made: the loop (table, heights, folders, volume gap), the files it
    wrote, and, with the stage-count check, the comparison with half the stages."""

    table: pd.DataFrame
    heights: pd.DataFrame
    stages_csv: Path
    heights_csv: Path
    folders: tuple[Path, ...]
    volume_gap: float
    convergence: pd.DataFrame | None = None
    convergence_csv: Path | None = None

    @property
    def stage_count_converged(self) -> bool | None:
        """Whether every mechanism's end-of-test bumped mass moved within STAGE_COUNT_TOLERANCE
        from half the stages (None: not checked)."""
        return None if self.convergence is None else bool(self.convergence["converged"].all())

    def stage_count_warnings(self) -> list[str]:
        """One line per mechanism that moved more than STAGE_COUNT_TOLERANCE from half the stages."""
        if self.convergence is None:
            return []
        return [
            f"stage count not converged: {row.mechanism} moves {100 * row.change:+.1f} % from "
            f"{row.stages_half} to {row.stages} stages (tolerance {100 * STAGE_COUNT_TOLERANCE:g} %); "
            "raise wear.stages"
            for row in self.convergence[~self.convergence["converged"]].itertuples(index=False)
        ]


def stage_count_convergence(half: StageLoop, full: StageLoop) -> pd.DataFrame:
    """Per mechanism, the end-of-test bumped mass at N / 2 and N stages, its relative change and
    whether that is within STAGE_COUNT_TOLERANCE (CONVERGENCE_COLUMNS)."""
    n_half, n_full = int(half.table["stage"].max()), int(full.table["stage"].max())
    at_half, at_full = half.end_mass_mg(), full.end_mass_mg()
    rows = []
    for mechanism, mass in at_full.items():
        before = at_half[mechanism]
        change = mass / before - 1.0 if before > 0 else float("nan")
        rows.append((mechanism, n_half, n_full, before, mass, change, bool(abs(change) <= STAGE_COUNT_TOLERANCE)))
    return pd.DataFrame(rows, columns=list(CONVERGENCE_COLUMNS))


def run_wear_stages(
    session: Session,
    seed: int = 0,
    read_contacts: ContactReader = run_contacts,
    check_stage_count: bool = False,
) -> WearStagesResult:
    """Run the study's wear test in stages (see the module docstring) and write its two CSVs.
    With ``check_stage_count`` the loop runs at half the stages too (its own runs; log-spaced
    stage times are not nested) and `wear_stages_convergence.csv` compares the two."""
    n_stages = max(1, session.study.wear.stages)
    if check_stage_count and n_stages < 2:  # before anything runs
        raise StudyError(
            f"wear.stages = {session.study.wear.stages}: the stage-count check compares N with N / 2 "
            "stages, so it needs wear.stages >= 2"
        )
    study, _ = calibrated_study(session.study, session.runs_study_dir)
    loop = stage_loop(study, session.runner, seed, read_contacts)
    out = session.study_dir
    convergence, convergence_csv = None, None
    if check_stage_count:
        half = stage_loop(study.with_values({"wear.stages": n_stages // 2}), session.runner, seed, read_contacts)
        convergence = stage_count_convergence(half, loop)
        convergence_csv = write_csv(convergence, out / seeded(WEAR_STAGES_CONVERGENCE_CSV, seed))
    return WearStagesResult(
        loop.table,
        loop.heights,
        write_csv(loop.table, out / seeded(WEAR_STAGES_CSV, seed)),
        write_csv(loop.heights, out / seeded(BUMP_HEIGHTS_CSV, seed)),
        loop.folders,
        loop.volume_gap,
        convergence,
        convergence_csv,
    )


def stage_loop(study: Study, runner: Runner, seed: int, read_contacts: ContactReader) -> StageLoop:
    """The loop itself on a calibrated study: the smooth run, then wear.stages stages on the
    bumped plate (each cached through ``runner``); nothing is written."""
    bumped = study.with_values({"plate.kind": "bumped"})
    plate = sliding.build_plate(bumped)
    n_stages = max(1, study.wear.stages)
    if n_stages > 1:
        WearStageKind().check(bumped)
    duration_s = study.wear.test_duration_h * SECONDS_PER_HOUR
    times = stage_times_s(duration_s, n_stages, min(study.wear.stage_first_s, duration_s))
    laws = stage_mechanisms(study)
    driver = study.wear.stage_law
    if driver not in laws:  # pragma: no cover - the study schema allows only laws of stage_mechanisms
        raise ValueError(f"wear.stage_law {driver!r} has no per-run rate")

    smooth_study = study.with_values({"plate.kind": "smooth"})
    smooth_folder, smooth_metrics = runner.run_one(sliding.KIND, smooth_study, seed, label="wear stages: smooth plate")
    smooth_run = read_contacts(smooth_folder, smooth_metrics)
    to_m3 = 1.0 / (smooth_run.density_kg_per_m3 * 1.0e6)  # mg -> m^3 of the plate's steel
    smooth_summary = contact_summary(smooth_run, "smooth")
    smooth_rate = {name: law(smooth_run) * to_m3 / smooth_run.duration_s for name, law in laws.items()}

    state = PlateState.unworn(plate)
    cumulative = dict.fromkeys(laws, 0.0)
    bump_cumulative = dict.fromkeys(laws, 0.0)
    smooth_cumulative = dict.fromkeys(laws, 0.0)
    booked, beyond = np.zeros(plate.n_bumps), np.zeros(plate.n_bumps)
    rows: list[dict[str, Any]] = []
    folders = [smooth_folder]
    trapezoid = study.wear.stage_rule == "trapezoid"

    def run_on(plate_state: PlateState, label: str) -> tuple[Path, RunContacts]:
        if plate_state.is_unworn(plate):
            folder, metrics = runner.run_one(sliding.KIND, bumped, seed, label=label)
        else:
            folder, metrics = runner.run_one(_StageOnState(bumped, plate_state), None, seed, label=label)
        folders.append(folder)
        return folder, read_contacts(folder, metrics)

    n = len(times) - 1
    start_folder, start_run = run_on(state, f"wear stage 1/{n}")
    for k, (t0, t1) in enumerate(zip(times[:-1], times[1:], strict=True), start=1):
        span = float(t1 - t0)
        at_start = {name: stage_volumes_m3(start_run, law, plate.n_bumps, span) for name, law in laws.items()}
        end: tuple[Path, RunContacts] | None = None
        if trapezoid:  # Heun: the rate on the predicted end plate, then the mean of both
            predicted = next_state(plate, state, at_start[driver], span)
            end = run_on(predicted, f"wear stage {k}/{n}: end plate")
            end_run = end[1]
            at_end = {name: stage_volumes_m3(end_run, law, plate.n_bumps, span) for name, law in laws.items()}
            stage = {name: 0.5 * (at_start[name] + at_end[name]) for name in laws}
            summary_run, contact_time_s = end_run, t1
        else:
            stage, summary_run, contact_time_s = at_start, start_run, t0
        touched, pressure, area = contact_summary(summary_run, "bumped")
        for name, volumes in stage.items():
            cumulative[name] += float(volumes.sum())
            bump_cumulative[name] += float(volumes[1:].sum())
            smooth_cumulative[name] += smooth_rate[name] * span
            common = {
                "stage": k,
                "time_h": t1 / SECONDS_PER_HOUR,
                "mechanism": name,
                "drives_geometry": name == driver,
                "contact_time_h": contact_time_s / SECONDS_PER_HOUR,
                "end_run_folder": end[0].name if end is not None else "",
            }
            rows.append(
                {
                    **common,
                    "plate": "bumped",
                    "mass_loss_mg": cumulative[name] / to_m3,
                    "bump_volume_mm3": bump_cumulative[name] * 1e9,
                    "stage_volume_mm3": float(volumes.sum()) * 1e9,
                    "bumps_touched": touched,
                    "contact_pressure_mean_MPa": pressure / 1e6,
                    "patch_area_mean_mm2": area * 1e6,
                    "run_folder": start_folder.name,
                }
            )
            rows.append(
                {
                    **common,
                    "plate": "smooth",
                    "mass_loss_mg": smooth_cumulative[name] / to_m3,
                    "bump_volume_mm3": 0.0,
                    "stage_volume_mm3": smooth_rate[name] * span * 1e9,
                    "bumps_touched": smooth_summary[0],
                    "contact_pressure_mean_MPa": smooth_summary[1] / 1e6,
                    "patch_area_mean_mm2": smooth_summary[2] * 1e6,
                    "run_folder": smooth_folder.name,
                    "end_run_folder": "",
                }
            )
        driving = stage[driver]
        beyond += state.worn_beyond_m3(plate, driving[1:])
        booked += driving[1:]
        state = next_state(plate, state, driving, span)
        if k < n:
            # the next stage starts from a run on this stage's end plate: with the trapezoid, the
            # predicted one (PEC: not rerun on the corrected plate; the difference is second order)
            if end is not None:
                start_folder, start_run = end
            else:
                start_folder, start_run = run_on(state, f"wear stage {k + 1}/{n}")

    table = pd.DataFrame(rows, columns=list(STAGE_COLUMNS))
    worn = float(state.worn_volume_m3(plate).sum())
    gap = abs(float(booked.sum()) - worn - float(beyond.sum())) / float(booked.sum()) if booked.sum() > 0 else 0.0
    return StageLoop(table, bump_heights(plate, state), tuple(dict.fromkeys(folders)), gap)


def bump_heights(plate: PlateGeometry, state: PlateState) -> pd.DataFrame:
    """Every bump of the plate (plate order): its centre, height left, worn depth and plateau radius [mm]."""
    xy = np.asarray(plate.centres_xy_m, float).reshape(-1, 2)
    return pd.DataFrame(
        {
            "bump": np.arange(plate.n_bumps),
            "x_mm": xy[:, 0] * 1e3,
            "y_mm": xy[:, 1] * 1e3,
            "height_left_mm": np.asarray(state.height_left_m, float) * 1e3,
            "worn_depth_mm": state.worn_depth_m(plate) * 1e3,
            "plateau_radius_mm": state.plateau_radius_m(plate) * 1e3,
        }
    )
