"""`bionic runs` names the study a run was made for from the records (the run's origin.json, else
the study.json of the folder it lives in), not from the folder's name alone."""

from __future__ import annotations

import json
from pathlib import Path

from bionic.engine.catalog import describe_runs


def _run(ws: Path, group: str, name: str, origin: list[dict] | None = None) -> Path:
    folder = ws / group / "sliding" / name
    folder.mkdir(parents=True)
    (folder / "params.json").write_text(json.dumps({"kind": "sliding", "hash": name, "params": {"seed": 1}}))
    if origin is not None:
        (folder / "origin.json").write_text(json.dumps({"requested_by": origin}))
    return folder


def test_the_study_of_a_run_comes_from_its_records(tmp_path: Path) -> None:
    ws = tmp_path / "ws"
    _run(ws, "paper-default", "sliding-a", [{"study": "paper-default", "profile": "quick", "seed": 1}])
    _run(ws, "renamed", "sliding-b")  # no origin.json: the folder's study.json names it
    (ws / "renamed" / "study.json").write_text(json.dumps({"name": "my-study", "key": "k"}))
    _run(ws, "bare", "sliding-c")  # neither: the folder's name
    table = describe_runs(ws).set_index("run")
    assert table.loc["sliding-a", "study"] == "paper-default" and table.loc["sliding-a", "profile"] == "quick"
    assert table.loc["sliding-b", "study"] == "my-study"
    assert table.loc["sliding-c", "study"] == "bare"
