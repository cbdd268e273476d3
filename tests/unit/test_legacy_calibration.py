"""A legacy study folder (from before study.json) is never written into: `bionic doe` goes to
`<name>-<key8>/`. Before, that folder started without the legacy calibration.json, so the design
ran with the stalk's uncalibrated bond stiffness (and every sliding run had other inputs than the
legacy ones). Now the legacy calibration is adopted when it records this study's inputs (stalk,
bending test, calibration design, profile), and one line on stderr says so, or says why not.
Hand-made folders and `bionic doe --dry-run` with a version-only engine stand-in: no engine."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from engine_stand_in import version_only_binary

from bionic.app import main
from bionic.calibration import KN_PATH, calibrated_study, calibration_inputs, carried_stiffness
from bionic.study import Study, load_study
from bionic.study.folder import variant_name
from bionic.study_files import CALIBRATION_DESIGN_CSV, CALIBRATION_JSON, RESULTS_CSV, STUDY_JSON

K_N = 1.818e12  # N/m^3: a calibrated stiffness unlike the study's default (2.592e12)


def legacy_folder(ws: Path, made_from: Study | None) -> Path:
    """`<ws>/paper-default/` as bionic wrote it before study.json: results, doe.json with its
    profile and (if `made_from`) a verified calibration.json recording that study's inputs."""
    folder = ws / "paper-default"
    (folder / "sliding").mkdir(parents=True)
    (folder / RESULTS_CSV).write_text("run\n1\n")
    (folder / "doe.json").write_text(json.dumps({"profile": "quick"}))
    if made_from is not None:
        record = calibration_inputs(made_from)
        record.update(carried_stiffness(made_from.with_values({KN_PATH: K_N})))
        record.update(
            normal_stiffness_N_per_m3=K_N,
            tangential_stiffness_N_per_m3=made_from.stalk.bond.tangential_stiffness_N_per_m3,
            within_tolerance=True,
            files={
                "calibration_json": str(folder / CALIBRATION_JSON),
                "design_csv": str(folder / CALIBRATION_DESIGN_CSV),
            },
        )
        (folder / CALIBRATION_JSON).write_text(json.dumps(record))
        (folder / CALIBRATION_DESIGN_CSV).write_text("run,k_n\n1,1e12\n")
    return folder


def doe_dry_run(capsys: pytest.CaptureFixture[str], ws: Path, stand_in: str, *extra: str) -> str:
    code = main(["doe", "--dry-run", "--workspace", str(ws), "--liggghts", stand_in, *extra])
    err = capsys.readouterr().err
    assert code == 0, err
    return err


def test_doe_adopts_a_legacy_calibration_made_from_this_study(capsys, tmp_path: Path) -> None:
    ws = tmp_path / "ws"
    quick = load_study(None, profile="quick")
    legacy = legacy_folder(ws, made_from=quick)
    variant = ws / variant_name(quick)
    assert not calibrated_study(quick, variant)[1]  # the variant starts without a calibration

    err = doe_dry_run(capsys, ws, version_only_binary(tmp_path), "--profile", "quick")
    lines = err.strip().splitlines()
    assert len(lines) == 2 and "predates study.json" in lines[0]  # the folder's line, then calibration's
    assert lines[1].startswith("calibration adopted from") and str(legacy / CALIBRATION_JSON) in lines[1]
    assert "1.818e+12 N/m^3" in lines[1]
    calibrated, used = calibrated_study(quick, variant)
    assert used and calibrated.stalk.bond.normal_stiffness_N_per_m3 == pytest.approx(K_N, rel=1e-12)
    adopted = json.loads((variant / CALIBRATION_JSON).read_text())
    assert adopted["adopted_from"] == f"../paper-default/{CALIBRATION_JSON}"  # stored relative to the folder
    assert (variant / adopted["adopted_from"]).resolve() == (legacy / CALIBRATION_JSON).resolve()
    assert adopted["files"] == {"calibration_json": CALIBRATION_JSON, "design_csv": CALIBRATION_DESIGN_CSV}
    assert (variant / CALIBRATION_DESIGN_CSV).read_text() == (legacy / CALIBRATION_DESIGN_CSV).read_text()
    assert not (legacy / STUDY_JSON).exists()  # the legacy folder is still never written into

    again = doe_dry_run(capsys, ws, version_only_binary(tmp_path), "--profile", "quick")
    assert "calibration" not in again  # its own calibration now: nothing more to say


def test_a_legacy_calibration_of_other_inputs_is_not_adopted_and_says_why(capsys, tmp_path: Path) -> None:
    ws = tmp_path / "ws"
    legacy = legacy_folder(ws, made_from=load_study(None))  # calibrated at the standard profile
    err = doe_dry_run(capsys, ws, version_only_binary(tmp_path), "--profile", "quick")
    line = err.strip().splitlines()[-1]
    assert line.startswith(f"calibration not adopted from {legacy / CALIBRATION_JSON}: it was made for other inputs")
    # the first two differences by name (the quick profile's indenter speed and centre points), then a count
    assert "profile standard -> quick" in line and "bending.indenter_speed_mm_per_s 20.0 -> 40.0" in line
    assert "1 more" in line
    assert "uncalibrated bond stiffness until `bionic calibrate`" in line
    quick = load_study(None, profile="quick")
    assert not (ws / variant_name(quick) / CALIBRATION_JSON).exists()
    assert not calibrated_study(quick, ws / variant_name(quick))[1]

    # another stalk (a --set of the study) is not this calibration's either
    err = doe_dry_run(
        capsys, ws, version_only_binary(tmp_path), "--profile", "standard", "--set", "stalk.bond.radius_mm=2.0"
    )
    assert "it was made for other inputs (stalk.bond.radius_mm 2.5 -> 2.0)" in err.strip().splitlines()[-1]


def test_a_legacy_folder_without_calibration_says_calibration_is_needed(capsys, tmp_path: Path) -> None:
    ws = tmp_path / "ws"
    legacy = legacy_folder(ws, made_from=None)
    err = doe_dry_run(capsys, ws, version_only_binary(tmp_path), "--profile", "quick")
    line = err.strip().splitlines()[-1]
    assert line.startswith(f"calibration needed: the legacy folder {legacy} has no {CALIBRATION_JSON}")
