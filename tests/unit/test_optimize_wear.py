"""The wear response beside the force response through the real CLI (no engine: the confirmation
runs' engine is `wear_study.fake_run_design`): where `bionic optimize` and `bionic study` write
it, that neither overwrites the other's optimum, resuming, switching it off, bad input."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from wear_study import FORCE, WEAR, fake_run_design, make_results, study

from bionic.app import main
from bionic.commands.envelope import flatten
from bionic.metrics.mechanisms import curve_columns, study_columns
from bionic.study.design import wear_responses
from bionic.study.folder import choose_folder
from bionic.workflows import doe as doe_flow
from bionic.workflows import optimize as opt_flow


def cli(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, dict, str]:
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, (flatten(json.loads(out)) if code == 0 and out.strip().startswith("{") else {}), err


@pytest.fixture
def ws(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A workspace whose quick study has results.csv; confirmation runs answered without the engine."""
    workspace = tmp_path / "ws"
    make_results(study(), workspace / "paper-default")
    monkeypatch.setattr(doe_flow, "run_design", fake_run_design)
    return workspace


def test_the_schema_allows_exactly_the_wear_columns_the_runs_store() -> None:
    """design.wear_response's list is plain Archard + the metrics' response curves (pressure_power and
    its run-in m 0..1 by 0.1, track_engagement lambda on 9 lengths in mm) + the study-parameter
    mechanism columns; the run-in's height-left columns are not wear responses."""
    allowed = wear_responses()
    assert set(allowed) == {"none", "mass_loss_mg", *curve_columns(), *study_columns()}
    assert len(allowed) == len(set(allowed)) == 2 + 11 + 11 + 9 + 3
    assert "wear_pressure_power_run_in_m0p6_mass_loss_mg" in allowed
    assert not any(c.endswith("height_left_fraction") for c in allowed)
    assert {
        "wear_pressure_power_m0_mass_loss_mg",
        "wear_pressure_power_m0p6_mass_loss_mg",
        "wear_pressure_power_m1_mass_loss_mg",
        "wear_track_engagement_l0p03_mass_loss_mg",
        "wear_track_engagement_l5_mass_loss_mg",
        "wear_pressure_power_run_in_mass_loss_mg",
    } <= set(allowed)
    assert study().design.wear_response == WEAR


def test_a_bad_wear_response_is_one_line_naming_the_field_and_the_allowed_columns(capsys, tmp_path: Path) -> None:
    code, _, err = cli(
        capsys,
        "study",
        "--profile",
        "quick",
        "--workspace",
        str(tmp_path),
        "--set",
        "design.wear_response=normal_force_per_patch_mean_N",
    )
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1, err
    assert "design.wear_response = 'normal_force_per_patch_mean_N'" in lines[0]
    assert "none, mass_loss_mg, wear_pressure_power_m{0,0p1,...,0p9,1}_mass_loss_mg" in lines[0]


@pytest.mark.slow
def test_standalone_optimize_of_the_wear_column_does_not_touch_the_force_optimum(capsys, ws: Path) -> None:
    study_dir = ws / "paper-default"
    code, force, err = cli(capsys, "optimize", "--profile", "quick", "--workspace", str(ws), "--confirm", "2", "--json")
    assert code == 0, err
    before = {name: (study_dir / name).read_bytes() for name in (opt_flow.OPTIMUM_JSON, opt_flow.CONFIRMATION_CSV)}
    code, wear, err = cli(
        capsys,
        "optimize",
        "--profile",
        "quick",
        "--workspace",
        str(ws),
        "--response",
        WEAR,
        "--goal",
        "min",
        "--confirm",
        "2",
        "--json",
    )
    assert code == 0, err
    folder = opt_flow.response_dir(study_dir, WEAR)
    assert Path(wear["out_dir"]) == folder and folder == study_dir / "responses" / WEAR
    assert json.loads((folder / opt_flow.OPTIMUM_JSON).read_text())["response"] == WEAR
    assert wear["confirmation"]["runs"] == 2 and (folder / opt_flow.CONFIRMATION_CSV).is_file()
    for name, data in before.items():  # the force optimum and its confirmation are left as they were
        assert (study_dir / name).read_bytes() == data, name
    assert json.loads((study_dir / opt_flow.OPTIMUM_JSON).read_text())["response"] == FORCE
    # the report picks both up
    code, report, err = cli(capsys, "report", "--profile", "quick", "--workspace", str(ws), "--json")
    assert code == 0, err
    assert report["sections"]["plates"] == "done" and "which_plate.csv" in report["files"]
    assert report["wear_optimum"]["S"] == pytest.approx(3.0, abs=0.05)


@pytest.mark.slow
def test_study_optimises_both_keeps_both_and_resumes(capsys, ws: Path) -> None:
    study_dir = ws / "paper-default"
    args = [
        "study",
        "--profile",
        "quick",
        "--workspace",
        str(ws),
        "--only",
        "optimize",
        "--only",
        "optimize_wear",
        "--confirm",
        "2",
        "--json",
    ]
    code, first, err = cli(capsys, *args)
    assert code == 0, err
    steps = first["steps"]
    assert steps["optimize"]["status"] == steps["optimize_wear"]["status"] == "ran"
    assert steps["optimize_wear"]["headline"]["response"] == WEAR
    # printed absolute; the step's stamp on disk keeps them relative to the study folder (portable)
    wear_csv = f"responses/{WEAR}/{opt_flow.CONFIRMATION_CSV}"
    assert steps["optimize_wear"]["files"]["confirmation_csv"] == str(study_dir.absolute() / wear_csv)
    assert steps["optimize"]["files"]["confirmation_csv"] == str(study_dir.absolute() / opt_flow.CONFIRMATION_CSV)
    stamps = {name: json.loads((study_dir / "steps" / f"{name}.json").read_text()) for name in steps}
    assert stamps["optimize_wear"]["files"]["confirmation_csv"] == wear_csv
    assert stamps["optimize"]["files"]["confirmation_csv"] == opt_flow.CONFIRMATION_CSV
    force = json.loads((study_dir / opt_flow.OPTIMUM_JSON).read_text())
    wear = json.loads((opt_flow.response_dir(study_dir, WEAR) / opt_flow.OPTIMUM_JSON).read_text())
    assert (force["response"], wear["response"]) == (FORCE, WEAR)
    assert force["x"] != wear["x"] and force["confirmation"]["runs"] == wear["confirmation"]["runs"] == 2
    code, again, err = cli(capsys, *args)
    assert code == 0, err
    assert again["steps"]["optimize"]["status"] == again["steps"]["optimize_wear"]["status"] == "skipped"
    (opt_flow.response_dir(study_dir, WEAR) / opt_flow.OPTIMUM_JSON).unlink()  # a lost file: only that step reruns
    code, third, err = cli(capsys, *args)
    assert (third["steps"]["optimize"]["status"], third["steps"]["optimize_wear"]["status"]) == ("skipped", "ran")
    # switched off it is another resolved study: its own folder (bionic.study.folder), with its own doe results
    off_study = study("design.wear_response=none")
    off_dir = choose_folder(ws, off_study).folder
    assert off_dir != study_dir.resolve()
    make_results(off_study, off_dir)
    code, off, err = cli(capsys, *args[:-1], "--set", "design.wear_response=none", "--json")
    assert code == 0, err
    assert (
        off["steps"]["optimize_wear"]["headline"] == {"response": "none"}
        and off["steps"]["optimize_wear"]["files"] == {}
    )
    assert Path(off["study_dir"]) == off_dir  # the wear-on folder keeps its wear optimum
    assert (opt_flow.response_dir(study_dir, WEAR) / opt_flow.OPTIMUM_JSON).is_file()
