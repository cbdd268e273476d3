"""`bionic simulate`: one reciprocating sliding run of the study (the sliding kind,
`kinds/sliding`, or another kind of the sliding test, builds the run and reads its metrics), with
the calibrated stalk if there is one, and the plate as a closed CAD STL beside the run folders."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Literal

from bionic.calibration import calibrated_study
from bionic.errors import StudyError
from bionic.geometry.plate import plate_geometry, plate_mesh, stl_bytes
from bionic.kinds import registry
from bionic.study import Study

if TYPE_CHECKING:  # pragma: no cover
    from bionic.session import Session

#: metrics printed by `bionic simulate` (in this order)
HEADLINE = (
    "normal_force_total_mean_N",
    "normal_force_per_contact_mean_N",
    "contacts_mean",
    "normal_force_per_patch_mean_N",
    "contact_patches_mean",
    "contact_time_fraction",
    "contact_time_fraction_rigid",
    "airborne_fraction",
    "bump_duty_cycle",
    "bump_duty_cycle_rigid",
    "friction_force_mean_N",
    "friction_coefficient",
    "sliding_distance_m",
    "vibration_amplitude_m",
    "vibration_frequency_Hz",
    "vibration_rigid_amplitude_m",
    "archard_volume_m3",
    "archard_expected_m3",
    "mass_loss_mg",
)


def plate_cad_stl(study: Study, kind: Literal["smooth", "bumped"]) -> bytes:
    """The whole plate (all bumps, closed solid with the study's thickness) as a binary STL in
    mm for CAD: the design's plate, not restricted to the strip the stalk sweeps."""
    plate = plate_geometry(study.plate.model_copy(update={"bumps_in": "plate"}), kind=kind)
    return stl_bytes(plate_mesh(plate, study.plate.mesh_segments, solid=True), "bionic_plate_cad", binary=True)


#: where `bionic simulate` writes the plate's CAD STL: beside the run folders, never inside one
#: (a done run folder holds only what its run wrote)
CAD_DIR = "cad"
#: the name the CAD file is listed under in the command's files
CAD_FILE = "plate_cad.stl"


def sliding_kinds() -> list[str]:
    """Run kinds `bionic simulate --kind` accepts: every known kind of the sliding test."""
    return registry.of_experiment("sliding")


def cad_path(session: Session, folder: Path) -> Path:
    """The CAD STL of a run folder's plate, in the study's folder (named after the run)."""
    return session.runs_study_dir / CAD_DIR / f"{folder.name}_{CAD_FILE}"


def simulate(
    session: Session, plate_kind: Literal["smooth", "bumped"] | None = None, seed: int = 0, kind: str = "sliding"
) -> tuple[Path, dict[str, float]]:
    """One sliding run of the session's study (optionally another plate kind, or the
    ``sliding_grit`` kind: third-body grit in the deck): prepare, run (cached), read the metrics;
    also writes the plate as a closed CAD STL beside the run folders (`cad_path`)."""
    from bionic.files import atomic_write_bytes

    allowed = sliding_kinds()
    if kind not in allowed:
        raise StudyError(f"--kind {kind!r}: allowed values are {', '.join(allowed)}")
    study = session.study
    if plate_kind is not None:
        study = study.with_values({"plate.kind": plate_kind})
    study, calibrated = calibrated_study(study, session.runs_study_dir)
    folder, metrics = session.runner.run_one(registry.get(kind), study, seed, label=f"simulate {study.plate.kind}")
    metrics = dict(metrics)
    metrics["calibrated_stalk"] = 1.0 if calibrated else 0.0
    cad = cad_path(session, folder)
    if not cad.exists():
        cad.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(cad, plate_cad_stl(study, study.plate.kind))
    return folder, metrics


def headline(kind: str) -> tuple[str, ...]:
    """Metrics `bionic simulate` prints for a run of `kind`: the sliding test's, then the kind's own."""
    return HEADLINE + tuple(name for name in registry.get(kind).headline if name not in HEADLINE)


def output_files(session: Session, folder: Path, kind: str = "sliding") -> dict[str, Path]:
    """Paths of every file of a run of `kind` that exists (engine and derived), and its plate's CAD STL."""
    files = {path.name: path for path in registry.get(kind).output_files(folder).values()}
    cad = cad_path(session, folder)
    if cad.exists():
        files[CAD_FILE] = cad
    return files
