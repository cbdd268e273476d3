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
    assert load_study(target) == load_study()
    assert validate_study(yaml.safe_load(text)) == load_study()
    code, _, err = run_cli(capsys, "config", "init", str(target))
    assert code == 2 and "exists; use --force" in err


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
