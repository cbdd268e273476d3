"""The calibrated stalk, persisted: calibration.json in the study folder, read once, and the
conversion of the calibrated bending and shear stiffness (EI, GA) back to bond stiffnesses.

Below the workflows on purpose: `bionic doe`, `bionic simulate`, `bionic optimize` and
`bionic bend --calibrated` all run with the calibrated stalk; `workflows/calibrate.py` writes the
file (design -> fit -> solve -> verify) and is imported by none of them.

The calibrated quantities that carry over to other runs are the stalk's EI and GA: with a per-area
bond stiffness EI = k_n I_b a and GA = k_t A_b a (a: slice spacing), so a stalk with another
discretisation gets the same calibrated stalk.
"""

from __future__ import annotations

import json
import math
import shutil
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from bionic.errors import DataError, StudyError
from bionic.files import stored_paths, write_json
from bionic.geometry.stalk import bond_section
from bionic.study import Study
from bionic.study_files import (
    CALIBRATION_ANOVA_CSV,
    CALIBRATION_CURVES_PNG,
    CALIBRATION_DESIGN_CSV,
    CALIBRATION_JSON,
    CALIBRATION_KN,
    CALIBRATION_KT,
    CALIBRATION_SURFACE_PNG,
)
from bionic.units import MM

KN_PATH = "stalk.bond.normal_stiffness_N_per_m3"
KT_PATH = "stalk.bond.tangential_stiffness_N_per_m3"
#: stalk fields a calibration depends on physically (not the discretisation): must match
PHYSICAL_FIELDS = ("outer_diameter_mm", "wall_thickness_mm", "section")
#: fields calibration.json must hold to be used
REQUIRED_FIELDS = ("EI_N_m2", "GA_N", "stalk", "normal_stiffness_N_per_m3", "tangential_stiffness_N_per_m3")
#: the files of one calibration (copied together when a legacy folder's calibration is adopted)
CALIBRATION_FILES = (
    CALIBRATION_JSON,
    CALIBRATION_DESIGN_CSV,
    CALIBRATION_ANOVA_CSV,
    CALIBRATION_CURVES_PNG,
    CALIBRATION_SURFACE_PNG,
)


def carried_stiffness(study: Study) -> dict[str, float]:
    """The stalk's bending and shear stiffness EI, GA from its bond stiffness (what a calibration
    carries over to another discretisation)."""
    st = study.stalk
    area, second = bond_section(st)
    a = st.slice_spacing_mm * MM
    return {
        "EI_N_m2": st.bond.normal_stiffness_N_per_m3 * second * a,
        "GA_N": st.bond.tangential_stiffness_N_per_m3 * area * a,
    }


def bond_stiffness_for(study: Study, EI_N_m2: float, GA_N: float) -> dict[str, float]:
    """The bond stiffnesses (study paths -> N/m^3) that give `study`'s stalk the stiffness EI, GA."""
    st = study.stalk
    area, second = bond_section(st)
    a = st.slice_spacing_mm * MM
    return {KN_PATH: float(EI_N_m2) / (second * a), KT_PATH: float(GA_N) / (area * a)}


def load_calibration(study_dir: Path) -> dict[str, Any] | None:
    """The study's calibration.json, or None if `bionic calibrate` has not run (or was not
    verified within tolerance).  An unreadable file is a DataError."""
    path = Path(study_dir) / CALIBRATION_JSON
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise DataError(
            f"{path}: not a readable calibration ({exc.__class__.__name__}); rerun `bionic calibrate`"
        ) from None
    return check_calibration(data, path)


def check_calibration(data: Any, path: Path) -> dict[str, Any]:
    """A calibration read from disk is untrusted (it may be hand-edited or damaged): a mapping
    with every REQUIRED_FIELDS key, positive finite stiffnesses and a stalk mapping, else a
    one-line DataError naming the field."""
    if not isinstance(data, dict):
        raise DataError(f"{path}: not a calibration (a JSON object expected); rerun `bionic calibrate`")
    for key in REQUIRED_FIELDS:
        if key not in data or data[key] is None:
            raise DataError(f"{path}: field {key!r} missing; rerun `bionic calibrate`")
    for key in ("EI_N_m2", "GA_N", "normal_stiffness_N_per_m3", "tangential_stiffness_N_per_m3"):
        value = data.get(key)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not (math.isfinite(value) and value > 0):
            raise DataError(
                f"{path}: {key} = {str(value)[:40]!r}: must be a positive finite number; rerun `bionic calibrate`"
            )
    if not isinstance(data.get("stalk"), dict):
        raise DataError(f"{path}: field 'stalk' must be the calibrated stalk section; rerun `bionic calibrate`")
    return data


def calibrated_study(study: Study, study_dir: Path) -> tuple[Study, bool]:
    """(the study with the calibrated bond stiffness, True) if `bionic calibrate` wrote a
    calibration into the study folder, else (the study unchanged, False).  Converted to the
    study's own slice spacing and bond radius, so the stalk's EI and GA are the calibrated ones;
    a stalk of another outer diameter, wall or section is refused (the calibration describes
    another stalk)."""
    data = load_calibration(study_dir)
    if data is None:
        return study, False
    calibrated = data["stalk"]
    for name in PHYSICAL_FIELDS:
        if name == "wall_thickness_mm" and study.stalk.section == "solid" and calibrated.get("section") == "solid":
            continue
        if calibrated.get(name) != getattr(study.stalk, name):
            raise StudyError(
                f"stalk.{name} = {getattr(study.stalk, name)!r}: the calibration in "
                f"{Path(study_dir) / CALIBRATION_JSON} "
                f"was made for {calibrated.get(name)!r}; rerun `bionic calibrate` for this stalk"
            )
    return study.with_values(bond_stiffness_for(study, data["EI_N_m2"], data["GA_N"])), True


def apply_calibration(study: Study, study_dir: Path) -> Study:
    """The study with the calibrated bond stiffness (unchanged if there is no calibration)."""
    return calibrated_study(study, study_dir)[0]


def calibration_inputs(study: Study) -> dict[str, Any]:
    """What a calibration is made from, as calibration.json records it: the study's name and
    profile, the stalk (before calibration), the bending test and the calibration design (its
    seeds follow from the design: run i gets seed i)."""
    cal = study.calibration
    inputs: dict[str, Any] = {
        "study": study.name,
        "profile": study.profile,
        "bending": study.bending.model_dump(mode="json"),
        "stalk": study.stalk.model_dump(mode="json"),
        "design": {
            "variant": cal.ccd_variant,
            "center_points": cal.center_points,
            "model": cal.model,
            "factorial_levels": {
                CALIBRATION_KN: list(cal.normal_stiffness_range_N_per_m3),
                CALIBRATION_KT: list(cal.tangential_stiffness_range_N_per_m3),
            },
        },
    }
    if cal.verify:
        inputs["tolerance"] = cal.tolerance
    return inputs


def _flat(data: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(data, Mapping):
        out: dict[str, Any] = {}
        for key, value in data.items():
            out.update(_flat(value, f"{prefix}{key}."))
        return out
    if isinstance(data, tuple):
        data = list(data)
    return {prefix.rstrip("."): data}


def calibration_differences(recorded: Mapping[str, Any], study: Study, limit: int = 2) -> list[str]:
    """The inputs (`calibration_inputs`) in which a recorded calibration differs from `study`'s,
    as `field recorded -> study` (a field it does not record counts as different); empty if it
    was made from exactly this study's inputs. At most `limit` (+ "n more")."""
    want = _flat(calibration_inputs(study))
    have = _flat({k: recorded.get(k) for k in calibration_inputs(study)})
    changed = [k for k in want if have.get(k, "not recorded") != want[k]]
    out = [f"{k} {have.get(k, 'not recorded')} -> {want[k]}" for k in changed[:limit]]
    if len(changed) > limit:
        out.append(f"{len(changed) - limit} more")
    return out


def adopt_legacy_calibration(legacy_dir: Path, study_dir: Path, study: Study) -> str | None:
    """Carry a legacy study folder's calibration (from before study.json) over into this study's
    own folder if it was made from this study's inputs (`calibration_differences` empty): its
    files are copied and calibration.json names where it came from. Returns the one line that
    says what happened (adopted, or why not and that calibration is needed); None if the study
    folder already has its own calibration."""
    legacy_dir, study_dir = Path(legacy_dir), Path(study_dir)
    if (study_dir / CALIBRATION_JSON).is_file():
        return None
    needed = (
        "this study's runs use the stalk's uncalibrated bond stiffness until `bionic calibrate` "
        "(or `bionic study`) calibrates it"
    )
    source = legacy_dir / CALIBRATION_JSON
    try:
        data = load_calibration(legacy_dir)
    except DataError as exc:
        return f"calibration not adopted from {source} ({exc}); {needed}"
    if data is None:
        return f"calibration needed: the legacy folder {legacy_dir} has no {CALIBRATION_JSON}; {needed}"
    if data.get("within_tolerance") is False:
        return f"calibration not adopted from {source}: its verification run missed the tolerance; {needed}"
    differs = calibration_differences(data, study)
    if differs:
        return f"calibration not adopted from {source}: it was made for other inputs ({', '.join(differs)}); {needed}"
    study_dir.mkdir(parents=True, exist_ok=True)
    for name in CALIBRATION_FILES[1:]:
        if (legacy_dir / name).is_file():
            shutil.copy2(legacy_dir / name, study_dir / name)
    adopted = dict(data)
    adopted["adopted_from"] = str(source)
    files = adopted.get("files")
    if isinstance(files, dict):  # the copies beside it, named relative to the study folder
        adopted["files"] = {k: Path(str(v)).name for k, v in files.items() if (study_dir / Path(str(v)).name).is_file()}
        adopted["files"]["calibration_json"] = CALIBRATION_JSON
    write_json(stored_paths(adopted, study_dir), study_dir / CALIBRATION_JSON)
    k_n = float(data["normal_stiffness_N_per_m3"])
    return (
        f"calibration adopted from {source} (legacy folder; k_n {k_n:.4g} N/m^3): it records this "
        "study's stalk, bending test and calibration design"
    )
