"""`bionic calibrate` end to end with the real engine on the default (standard-profile) study:
13 bending runs + 1 verification, ~15-30 s of wall time on 2 cores."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest

from bionic.app import main
from bionic.calibration import apply_calibration, calibrated_study, load_calibration
from bionic.commands.envelope import flatten
from bionic.study import load_study

pytestmark = pytest.mark.engine


@pytest.fixture(scope="module")
def calibrated(engine, tmp_path_factory):
    workspace = tmp_path_factory.mktemp("calibrate")
    return workspace, run_cli(["calibrate", "--workspace", str(workspace), "--workers", "2", "--json"])


def run_cli(argv: list[str]) -> tuple[int, str, str]:
    import contextlib
    import io

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


def test_calibration_reaches_the_target_within_one_percent(calibrated):
    workspace, (code, out, err) = calibrated
    assert code == 0, err
    payload = flatten(json.loads(out))
    assert payload["envelope_command"] == "calibrate" and payload["envelope_ok"] is True  # the one envelope
    assert payload["normal_stiffness_N_per_m3"] > 0 and payload["files"]
    assert payload["runs"] == 13
    assert abs(payload["relative_error"]) < 0.01
    assert payload["within_tolerance"] is True
    assert payload["verified_modulus_Pa"] == pytest.approx(1.814e9, rel=0.01)
    # k_t is kept (not identifiable), k_n near the ideal chain's E / (a (2R_b/d)^4) = 1.814e12
    assert payload["identifiable"] == {"k_n": True, "k_t": False}
    assert payload["tangential_stiffness_N_per_m3"] == pytest.approx(2.5e12)
    assert payload["normal_stiffness_N_per_m3"] == pytest.approx(1.814e12, rel=0.02)
    for name in ("calibration_json", "design_csv", "anova_csv", "curves_png", "surface_png"):
        path = Path(payload["files"][name])
        assert path.is_file() and path.stat().st_size > 0, name


def test_design_table_and_replicates(calibrated):
    workspace, (code, out, _) = calibrated
    table = pd.read_csv(flatten(json.loads(out))["files"]["design_csv"])
    assert len(table) == 13 and table["E_eq_Pa"].notna().all()
    centre = table[table["point_type"] == "center"]["E_eq_Pa"]
    assert centre.nunique() == 5  # replicates differ (pure error is not zero) ...
    assert centre.std() / centre.mean() < 0.005  # ... but only by the placement scatter


def test_calibration_feeds_other_commands(calibrated):
    workspace, (code, out, _) = calibrated
    study_dir = workspace / "paper-default"
    data = load_calibration(study_dir)
    study = load_study(None)
    applied = apply_calibration(study, study_dir)
    assert applied.stalk.bond.normal_stiffness_N_per_m3 == pytest.approx(data["normal_stiffness_N_per_m3"])
    assert calibrated_study(study, study_dir)[1] is True  # what `bionic doe` uses
    code, out, err = run_cli(["bend", "--workspace", str(workspace), "--calibrated", "--seed", "3", "--json"])
    assert code == 0, err
    bent = json.loads(out)
    assert bent["command"] == "bend" and bent["ok"] is True and "E_eq_Pa" in bent["headline"]
    assert flatten(bent)["E_eq_Pa"] == pytest.approx(1.814e9, rel=0.01)


def test_failed_verification_writes_no_calibration(calibrated, tmp_path):
    """Same (cached, copied) runs, an impossible tolerance: a clear error, no calibration.json
    (the earlier one is removed: an outdated calibration never feeds the sliding runs)."""
    import shutil

    from bionic.study.folder import choose_folder

    workspace = tmp_path / "copy"
    shutil.copytree(calibrated[0], workspace)
    assert (workspace / "paper-default" / "calibration.json").exists()
    # another tolerance is another resolved study: its own folder (bionic.study.folder); an earlier
    # calibration.json there must go
    strict = choose_folder(workspace, load_study(None, overrides=["calibration.tolerance=1e-7"])).folder
    shutil.copy(workspace / "paper-default" / "calibration.json", strict / "calibration.json")
    code, out, err = run_cli(["calibrate", "--workspace", str(workspace), "--set", "calibration.tolerance=1e-7"])
    assert code == 2
    assert "verification run gave E_eq" in err and "calibration.json was not written" in err
    assert not (strict / "calibration.json").exists()
    assert (strict / "calibration_failed.json").is_file()
    assert (workspace / "paper-default" / "calibration.json").exists()  # the other inputs' folder is left alone
