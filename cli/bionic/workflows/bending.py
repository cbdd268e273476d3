"""`bionic bend`: one three-point bending run of the study (the bending kind, `kinds/bending`),
its E_eq and its force-deflection plot; the curves of several runs for the calibration plot."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pandas as pd

from bionic.calibration import calibrated_study
from bionic.engine.runner import Runner, RunResult
from bionic.errors import StudyError
from bionic.kinds.bending import FILES, read_curve
from bionic.kinds.bending import KIND as BENDING
from bionic.study import Study

if TYPE_CHECKING:  # pragma: no cover
    from bionic.session import Session


@dataclass
class BendResult:
    """What `bionic bend` produced."""

    folder: Path
    metrics: dict[str, Any]
    files: dict[str, Path]
    calibrated: bool = False

    def payload(self) -> dict[str, Any]:
        keys = (
            "E_eq_Pa",
            "E_eq_stderr_Pa",
            "E_eq_crosshead_Pa",
            "span_m",
            "stiffness_N_per_m",
            "stiffness_r2",
            "second_moment_m4",
            "modulus_section",
            "ideal_modulus_Pa",
            "predicted_stiffness_N_per_m",
            "peak_force_N",
            "normal_stiffness_N_per_m3",
            "tangential_stiffness_N_per_m3",
            "timestep_s",
            "seed",
            "notes",
        )
        out = {k: self.metrics[k] for k in keys if k in self.metrics}
        out.update(
            run_folder=str(self.folder), calibrated=self.calibrated, files={k: str(v) for k, v in self.files.items()}
        )
        return out


def curves_frame(folders: Sequence[Path], labels: Sequence[str]) -> pd.DataFrame:
    """Force-deflection curves of done runs, stacked (columns run, deflection_mm, force_N)."""
    frames = []
    for folder, label in zip(folders, labels):
        curve = read_curve(Path(folder)).to_frame()
        frames.append(
            pd.DataFrame({"run": label, "deflection_mm": curve["deflection_m"] * 1e3, "force_N": curve["force_N"]})
        )
    return pd.concat(frames, ignore_index=True)


def bend_run(runner: Runner, study: Study, seed: int = 0) -> RunResult:
    """Prepare, run (or reuse) and evaluate one bending run of `study`."""
    return runner.run_one(BENDING, study, seed, label="bending")


def bend_study(session: Session, seed: int = 0, calibrated: bool = False) -> BendResult:
    """`bionic bend`: one bending run of the session's study (optionally with the calibrated
    stiffness); writes metrics.json, force_deflection.csv and force_deflection.png in the run folder.
    The figure code (matplotlib) is imported after the calibration is checked: a bad
    calibration.json gets its one-line error without it."""
    study = session.study
    if calibrated:
        study, found = calibrated_study(study, session.runs_study_dir)
        if not found:
            where = session.runs_study_dir
            raise StudyError(f"--calibrated: no calibration.json in {where}; run `bionic calibrate` first")
    folder, metrics = bend_run(session.runner, study, seed)
    from bionic.report.figures import plot_force_deflection

    png = plot_force_deflection(
        curves_frame([folder], [f"seed {seed}"]),
        folder / FILES["plot"],
        title=f"Three-point bending, span {metrics['span_m'] * 1e3:g} mm: E_eq = {metrics['E_eq_Pa'] / 1e9:.4g} GPa",
    )
    files = {"metrics": folder / FILES["metrics"], "curve_csv": folder / FILES["curve_csv"], "plot": png}
    return BendResult(folder, metrics, files, calibrated)
