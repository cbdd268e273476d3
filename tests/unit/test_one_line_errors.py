"""Bad command-line values and damaged files are one line on stderr with exit 2, never a
traceback (in-process; test_adversarial runs the same in a memory-limited subprocess)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from bionic.app import main
from bionic.calibration import check_calibration
from bionic.errors import DataError

GOOD = {
    "EI_N_m2": 1.0,
    "GA_N": 2.0,
    "stalk": {},
    "normal_stiffness_N_per_m3": 3.0,
    "tangential_stiffness_N_per_m3": 4.0,
}


def _one_line(capsys: pytest.CaptureFixture[str]) -> str:
    lines = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(lines) == 1, lines
    return lines[0]


@pytest.mark.parametrize(
    "argv, message",
    [
        (
            ["bend", "--workers", "-5"],
            "error: --workers -5: input should be greater than or equal to 0 (see bionic bend -h)",
        ),
        (["bend", "--workers", "x"], "error: --workers x: input should be a valid integer"),
        (["--dask-workers", "-5", "bend"], "error: --dask-workers -5: input should be greater than or equal to 0"),
        (["bend", "--no-such-option"], "error: No such option: --no-such-option (see bionic bend -h)"),
        (["no-such-command"], "error: No such command 'no-such-command'"),
    ],
)
def test_usage_errors_are_one_line(argv: list[str], message: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(argv) == 2
    assert _one_line(capsys).startswith(message)


def test_config_init_into_a_missing_folder_or_onto_a_folder(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["config", "init", str(tmp_path / "missing" / "study.yaml")]) == 2
    assert "folder" in _one_line(capsys) and not (tmp_path / "missing").exists()
    assert main(["config", "init", str(tmp_path)]) == 2
    assert "is a folder" in _one_line(capsys)
    assert main(["config", "init", str(tmp_path / "study.yaml")]) == 0
    assert "engine" in (tmp_path / "study.yaml").read_text()


def test_a_workspace_that_is_a_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "runs").write_text("x")
    assert main(["bend", "--profile", "quick", "--workspace", str(tmp_path / "runs")]) == 2
    assert "is a file, not a folder" in _one_line(capsys)


@pytest.mark.parametrize(
    "change, field",
    [
        ({"EI_N_m2": "lots"}, "EI_N_m2"),
        ({"GA_N": -1.0}, "GA_N"),
        ({"GA_N": True}, "GA_N"),
        ({"normal_stiffness_N_per_m3": float("nan")}, "normal_stiffness_N_per_m3"),
        ({"tangential_stiffness_N_per_m3": None}, "tangential_stiffness_N_per_m3"),
        ({"stalk": [1]}, "stalk"),
    ],
)
def test_a_tampered_calibration_names_the_field(tmp_path: Path, change: dict, field: str) -> None:
    with pytest.raises(DataError, match=field):
        check_calibration({**GOOD, **change}, tmp_path / "calibration.json")
    with pytest.raises(DataError, match="a JSON object expected"):
        check_calibration([GOOD], tmp_path / "calibration.json")
    assert check_calibration(dict(GOOD), tmp_path) == GOOD


def test_damaged_params_json_is_listed_as_damaged(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    for name, text in (
        ("bending-000000000001", "[1, 2"),
        ("bending-000000000002", "[]"),
        ("bending-000000000003", json.dumps({"params": 5})),
    ):
        folder = tmp_path / "s" / "bending" / name
        folder.mkdir(parents=True)
        (folder / "params.json").write_text(text)
    assert main(["runs", "--workspace", str(tmp_path), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["headline"]["by_status"] == {"damaged": 3}
