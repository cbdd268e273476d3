"""Paths in the JSON files a study folder keeps (optimum.json, calibration.json) are stored
relative to the file's folder when they point into the workspace, so a copied or moved workspace
still reads; printed payloads keep absolute paths (the envelope)."""

from __future__ import annotations

from pathlib import Path

from bionic.files import stored_paths


def test_paths_into_the_workspace_are_stored_relative_to_the_files_folder(tmp_path: Path) -> None:
    ws = tmp_path / "ws"
    study = ws / "paper-default-1a2b3c4d"
    (study / "responses" / "wear").mkdir(parents=True)
    (study / "study.json").write_text("{}")
    shared = ws / "paper-default" / "sliding" / "sliding-abc"
    payload = {
        "source": str(study / "results.csv"),
        "confirmation": {"run_folders": [str(shared), str(shared)], "mean": 0.5},
        "outside": str(tmp_path / "elsewhere" / "measured.csv"),
        "text": "not a path",
    }
    stored = stored_paths(payload, study)
    assert stored["source"] == "results.csv"
    assert stored["confirmation"] == {"run_folders": ["../paper-default/sliding/sliding-abc"] * 2, "mean": 0.5}
    assert stored["outside"] == payload["outside"] and stored["text"] == "not a path"
    assert (study / stored["confirmation"]["run_folders"][0]).resolve() == shared.resolve()
    nested = stored_paths(payload, study / "responses" / "wear")  # a response's optimum.json
    assert nested["source"] == "../../results.csv"
    assert payload["source"] == str(study / "results.csv")  # the printed payload is untouched
