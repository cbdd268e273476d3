"""The command line's errors and help: one line per error (never a framed box), `-h`, and under
`--json` the error as the one envelope on stdout."""

from __future__ import annotations

import json
import re

import pytest

from bionic.app import main
from bionic.commands.envelope import ENVELOPE_KEYS, command_of, envelope


def test_bad_option_value_is_one_line_naming_option_and_value(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["simulate", "--seed", "-1"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1
    assert err.startswith("error: --seed -1: ") and "greater than or equal to 0" in err and "╭" not in err


def test_usage_error_under_json_is_the_envelope(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["simulate", "--seed=-1", "--json"]) == 2
    out, _ = capsys.readouterr()
    payload = json.loads(out)
    assert set(ENVELOPE_KEYS) <= set(payload) and payload["ok"] is False and payload["command"] == "simulate"
    assert payload["error"]["exit_code"] == 2 and "--seed -1" in payload["error"]["message"]


def test_study_error_under_json_is_the_envelope(capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["report", "--set", "sliding.load_N=-3", "--json"])
    out, err = capsys.readouterr()
    payload = json.loads(out)
    assert code == payload["error"]["exit_code"] != 0 and payload["ok"] is False
    assert "sliding.load_N" in payload["error"]["message"] and err.startswith("error: ")


def test_dash_h_and_plain_help(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["report", "-h"]) == 0
    out, _ = capsys.readouterr()
    assert out.startswith("Usage: bionic report") and "--format" in out and "╭" not in out


def test_envelope_shape_and_command_of() -> None:
    e = envelope("hertz", study="s", headline={"a": 1.0}, files={"png": "/x.png", "none": None}, extra=2)
    assert list(e)[: len(ENVELOPE_KEYS)] == list(ENVELOPE_KEYS) and e["files"] == {"png": "/x.png"} and e["extra"] == 2
    with pytest.raises(ValueError):
        envelope("hertz", ok=False)
    assert command_of(["--executor", "dask", "doe", "--json"]) == "doe" and command_of(["-h"]) is None


def test_to_envelope_lifts_files_and_warnings() -> None:
    from bionic.commands.envelope import to_envelope

    e = to_envelope(
        "doe",
        {"runs": 15, "response_min": 0.5, "files": {"results": "/r.csv"}, "warnings": ["w"], "notes": ["n"]},
        study="paper-default",
        headline_keys=("runs", "response_min", "absent"),
    )
    assert e["headline"] == {"runs": 15, "response_min": 0.5} and e["files"] == {"results": "/r.csv"}
    assert e["warnings"] == ["w"] and e["details"] == {"runs": 15, "response_min": 0.5, "notes": ["n"]}
    assert e["ok"] is True and e["study"] == "paper-default" and e["command"] == "doe"


def _envelope(capsys: pytest.CaptureFixture[str], *args: str) -> dict:
    code = main([*args, "--json"])
    out, err = capsys.readouterr()
    payload = json.loads(out)
    assert set(ENVELOPE_KEYS) <= set(payload), payload.keys()
    assert isinstance(payload["headline"], dict) and isinstance(payload["files"], dict)
    assert isinstance(payload["warnings"], list) and all(isinstance(v, str) for v in payload["files"].values())
    assert (code == 0) == payload["ok"], err
    return payload


@pytest.mark.slow
def test_every_cheap_command_prints_the_envelope(capsys: pytest.CaptureFixture[str], tmp_path) -> None:
    """config show, doctor, hertz, report, runs and reconcile --list-effects without the engine
    (the engine commands are checked in their integration tests: bend, calibrate, simulate, doe,
    optimize, study, reconcile)."""
    ws = ["--workspace", str(tmp_path / "ws")]
    config = _envelope(capsys, "config", "show", "--profile", "quick")
    assert config["command"] == "config show" and config["headline"]["profile"] == "quick"
    doctor = _envelope(capsys, "doctor")
    assert doctor["command"] == "doctor" and "liggghts" in doctor["files"] and "ready" in doctor["headline"]
    hertz = _envelope(capsys, "hertz", "--profile", "quick", *ws)
    assert hertz["study"] == "paper-default" and set(hertz["files"]) >= {"csv", "png", "json"}
    assert hertz["headline"]["stalk_flat_area_mm2"] > 0
    report = _envelope(capsys, "report", "--profile", "quick", *ws)
    assert (
        report["command"] == "report" and "html" in report["files"] and report["details"]["sections"]["hertz"] == "done"
    )
    runs = _envelope(capsys, "runs", *ws)
    assert runs["headline"]["count"] == 0 and runs["details"]["rows"] == []
    effects = _envelope(capsys, "reconcile", "--list-effects")
    assert effects["command"] == "reconcile" and effects["headline"]["effects"]


def test_help_looks_like_clicks(capsys: pytest.CaptureFixture[str]) -> None:
    """No <bool> / <list[str]> type metavars; --profile names its choices and default; --only its steps."""
    from bionic.commands.common import PROFILE_CHOICES
    from bionic.study import PROFILES
    from bionic.workflows.study import plan_steps

    assert PROFILE_CHOICES == PROFILES
    for command in (
        ["simulate"],
        ["report"],
        ["study"],
        ["runs"],
        ["doe"],
        ["optimize"],
        ["bend"],
        ["calibrate"],
        ["hertz"],
        ["reconcile"],
        ["doctor"],
        ["config", "show"],
    ):
        assert main([*command, "-h"]) == 0
        out, _ = capsys.readouterr()
        assert not re.search(r"(--[\w-]+|STUDY\.yaml)\s+<[^>]+>", out), (command, out)  # no <bool>, <list[str]>, <path>
    main(["study", "-h"])
    out, _ = capsys.readouterr()
    assert "[quick|standard|paper]" in out and "default: the study" in out
    assert all(name in out for name, _, _ in plan_steps(0))
