"""The command line: version, help, config, doctor, errors as one line with a non-zero exit."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from bionic import __version__
from bionic.app import main
from bionic.commands.envelope import flatten
from bionic.study import load_study
from bionic.study.model import validate_study


def run_cli(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def test_version_and_help(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli(capsys, "--version")
    assert code == 0 and out.strip() == f"bionic {__version__}"
    code, out, _ = run_cli(capsys, "--help")
    assert code == 0 and "doctor" in out and "config" in out


def test_console_script_is_installed() -> None:
    exe = Path(sys.executable).with_name("bionic")
    proc = subprocess.run([str(exe), "--version"], capture_output=True, text=True)
    assert proc.returncode == 0 and proc.stdout.startswith("bionic ")


def test_config_show_json_and_set(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run_cli(
        capsys, "config", "show", "--json", "--profile", "quick", "--set", "plate.bump_diameter_mm=2.5"
    )
    data = flatten(json.loads(out))
    assert code == 0 and data["plate"]["bump_diameter_mm"] == 2.5 and data["profile"] == "quick"


def test_config_init_writes_a_loadable_commented_template(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    target = tmp_path / "study.yaml"
    code, _, _ = run_cli(capsys, "config", "init", str(target))
    assert code == 0
    text = target.read_text()
    assert "# bump diameter D [mm]" in text
    named = load_study(None, overrides=["name=study"])  # the study is named after its file
    assert load_study(target) == named
    assert validate_study(yaml.safe_load(text)) == named
    code, _, err = run_cli(capsys, "config", "init", str(target))
    assert code == 2 and "exists; use --force" in err


def test_config_init_leaves_the_profile_fields_to_the_profile(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """A template names its study after the file and does not pin strokes or centre points, so
    `--profile quick` on it gives the quick study (2 strokes, 3 centre points), not 4 and 5."""
    target = tmp_path / "my wear study.yaml"
    code, _, _ = run_cli(capsys, "config", "init", str(target))
    assert code == 0
    text = target.read_text()
    assert "# strokes: 4  # set by the profile (quick 2, standard 4, paper 8)" in text
    assert "# center_points: 5  # set by the profile (quick 3, standard 5, paper 5)" in text
    quick = load_study(target, profile="quick")
    assert quick.name == "my-wear-study"
    assert quick == load_study(None, profile="quick", overrides=["name=my-wear-study"])
    assert (quick.sliding.strokes, quick.calibration.center_points) == (2, 3)


def test_every_profile_description_names_exactly_what_it_changes() -> None:
    """The words shown for a profile (front page, the `profile` field, --profile help) name every
    field the profile changes from standard, with its value, and no other field."""
    from bionic.commands.common import ProfileOpt
    from bionic.study.model import PROFILES, Study, describe_profile, profile_fields

    fields = profile_fields()
    assert set(fields) == {"sliding.strokes", "calibration.center_points", "bending.indenter_speed_mm_per_s"}
    help_text = ProfileOpt.__metadata__[0].help
    field_text = Study.model_fields["profile"].description or ""
    for profile in PROFILES:
        line = describe_profile(profile)
        resolved = load_study(None, profile=profile)
        for dotted, values in fields.items():
            assert resolved.get(dotted) == values[profile]
            if profile == "standard" or values[profile] != values["standard"]:
                assert f"{dotted} {values[profile]!r}" in line, line
            else:
                assert dotted not in line, line
        assert f"{profile}: " in help_text and f"{profile}: " in field_text
    assert "not converged" in describe_profile("quick") and "coarse" not in describe_profile("quick")
    for text in (help_text, field_text):
        assert "2 sliding strokes, 3 calibration centre points, the bending indenter at 40 mm/s" in text
        assert "8 strokes" in text


def test_bad_input_is_one_line_on_stderr_with_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run_cli(capsys, "config", "show", "--set", "stalk.strands=2")
    assert code == 2 and out == ""
    assert err.strip() == "error: built-in study: stalk.strands = 2: must be greater than or equal to 3"


def test_doctor_reports_a_missing_binary(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    code, out, _ = run_cli(capsys, "doctor", "--json", "--liggghts", str(tmp_path / "nope"))
    data = flatten(json.loads(out))
    assert code == 1 and data["ok"] is False
    assert any("apt-get install -y --no-install-recommends liggghts" in p for p in data["problems"])


def test_executor_choice_lasts_one_invocation(capsys: pytest.CaptureFixture[str]) -> None:
    from bionic.commands.common import current_executor_choice

    code, _, _ = run_cli(capsys, "--executor", "dask", "--scheduler", "tcp://127.0.0.1:1", "config", "show", "--json")
    assert code == 0
    assert current_executor_choice().kind == "local" and current_executor_choice().scheduler is None
    code, _, err = run_cli(capsys, "--scheduler", "tcp://127.0.0.1:1", "config", "show")
    assert code == 2 and "--scheduler needs --executor dask" in err
    code, _, err = run_cli(capsys, "--executor", "slurm", "config", "show")
    assert code == 2 and "allowed values are local, dask" in err
