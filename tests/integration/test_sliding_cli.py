"""`bionic simulate` end to end with the real engine (a 12 mm stalk, one stroke: a few seconds)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from bionic.app import main
from bionic.commands.envelope import flatten

pytestmark = pytest.mark.engine


@pytest.mark.smoke
def test_simulate_json_prints_headline_metrics_and_every_output(tmp_path: Path, capsys, engine) -> None:
    args = [
        "simulate",
        "--plate",
        "bumped",
        "--profile",
        "quick",
        "--workspace",
        str(tmp_path / "runs"),
        "--set",
        "sliding.stalk_length_mm=12",
        "--set",
        "sliding.strokes=1",
        "--json",
    ]
    assert main(args) == 0
    envelope = json.loads(capsys.readouterr().out)
    assert envelope["command"] == "simulate" and envelope["ok"] is True
    assert envelope["headline"]["run_folder"] and "normal_force_total_mean_N" in envelope["headline"]
    payload = flatten(envelope)
    assert payload["plate"] == "bumped" and payload["representation"] == "spheres"
    folder = Path(payload["run_folder"])
    assert (folder / "done.json").exists()
    metrics = payload["metrics"]
    weight_and_load = json.loads((folder / "metrics.json").read_text())
    expected = weight_and_load["load_N"] + weight_and_load["stalk_weight_N"]
    assert metrics["normal_force_total_mean_N"] == pytest.approx(expected, rel=0.02)
    for name in ("metrics.json", "timeseries.csv", "wear_triangles.csv", "plate.stl", "plate_cad.stl"):
        assert name in payload["files"] and Path(payload["files"][name]).stat().st_size > 0
    # the CAD export is the whole plate as a closed solid
    from stl import mesh as stl_mesh

    cad = stl_mesh.Mesh.from_file(payload["files"]["plate_cad.stl"])
    assert cad.is_closed(exact=True)
    # ... written beside the run folders: a done run folder holds only what its run wrote
    assert not Path(payload["files"]["plate_cad.stl"]).is_relative_to(folder)
    assert not (folder / "plate_cad.stl").exists()
    # a second call is served from the cache and prints the same numbers (human output)
    assert main(args[:-1]) == 0
    out = capsys.readouterr().out
    assert str(folder) in out and "normal_force_total_mean_N" in out


def test_simulate_rejects_an_unknown_plate(capsys) -> None:
    assert main(["simulate", "--plate", "wavy"]) == 2
    assert "--plate 'wavy'" in capsys.readouterr().err
