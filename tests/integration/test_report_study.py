"""`bionic report` on a tiny real study: `bionic simulate` smooth + bumped (quick profile, 20 mm
stalk, 2 strokes of 4 mm), `bionic hertz`, then the report.

Engine time: two runs of ~10-15 s each on an idle 2-core machine (one at a time).
"""

from __future__ import annotations

import json
from pathlib import Path

import meshio
import numpy as np
import pandas as pd
import pytest
from matplotlib.image import imread
from stl import mesh as stl_mesh

from bionic.app import main
from bionic.commands.envelope import flatten
from bionic.report.vtk import read_vtk_polydata

pytestmark = pytest.mark.engine

TINY = [
    "--profile",
    "quick",
    "--set",
    "sliding.strokes=2",
    "--set",
    "sliding.stroke_mm=4",
    "--set",
    "sliding.stalk_length_mm=20",
]


def cli(capsys: pytest.CaptureFixture[str], *args: str) -> dict:
    code = main(list(args))
    out, err = capsys.readouterr()
    assert code == 0, err
    return flatten(json.loads(out))


def test_tiny_real_study_report(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    ws = ["--workspace", str(tmp_path / "ws")]
    runs = {
        plate: cli(capsys, "simulate", *TINY, *ws, "--workers", "1", "--plate", plate, "--json")
        for plate in ("smooth", "bumped")
    }
    cli(capsys, "hertz", *TINY, *ws, "--json")
    payload = cli(capsys, "report", *TINY, *ws, "--format", "png,svg,pdf", "--dpi", "150", "--json")

    # every section that these commands feed is complete; the others name their command
    assert payload["sections"] == {
        "paper": "partial",
        "calibration": "missing",
        "sliding": "done",
        "response_surface": "missing",
        "optimum": "missing",
        "plates": "missing",
        "wear": "done",
        "wear_stages": "missing",
        "hertz": "done",
        "reconcile": "missing",
        "definitions": "done",
    }
    assert any("bionic wear-stages" in t for t in payload["not_run_yet"]["wear_stages"])
    assert any("bionic calibrate" in t for t in payload["not_run_yet"]["calibration"])
    assert any("bionic optimize" in t for t in payload["not_run_yet"]["optimum"])
    assert any(
        "--response wear_track_engagement_l1_mass_loss_mg --goal min" in t for t in payload["not_run_yet"]["plates"]
    )
    assert payload["problems"] == {}
    assert payload["smooth_run"] == runs["smooth"]["run_folder"]
    assert payload["bumped_run"] == runs["bumped"]["run_folder"]
    report = Path(payload["report_dir"])
    pngs = {p.name for p in report.glob("*.png")}
    assert pngs == {
        "sliding_time_series.png",
        "sliding_spectrum.png",
        "wear_bars.png",
        "wear_map.png",
        "bump_wear_bumped.png",
        "hertz.png",
    }
    for png in report.glob("*.png"):  # every figure the report draws, in every format asked for
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert imread(png).shape[0] > 200, png.name
        assert png.with_suffix(".pdf").read_bytes()[:4] == b"%PDF", png.name
        assert "<svg" in png.with_suffix(".svg").read_text()[:2000], png.name
    page = Path(payload["html"]).read_text()
    assert page.count("<img ") == len(pngs) and 'src="http' not in page

    # physics, as the report shows it: under the constant load the steady mean total normal
    # force of both plates is load + stalk weight (2 %); the Fig. 9 series is exactly the window
    # metrics.json averages (1e-6)
    series = pd.read_csv(report / "sliding_time_series.csv")
    for plate, run in runs.items():
        metrics = json.loads((Path(run["run_folder"]) / "metrics.json").read_text())
        expected = metrics["load_N"] + metrics["stalk_weight_N"]
        assert metrics["normal_force_total_mean_N"] == pytest.approx(expected, rel=0.02)
        plotted = series.loc[series["case"] == plate, "normal_force_N"].mean()
        assert plotted == pytest.approx(metrics["normal_force_total_mean_N"], rel=1e-6)
        # the VTK is the run's plate, triangle for triangle
        plate_stl = stl_mesh.Mesh.from_file(str(Path(run["run_folder"]) / "plate.stl"))
        vtk = read_vtk_polydata(report / f"plate_wear_{plate}.vtk")
        assert vtk.triangles.shape[0] == len(plate_stl.vectors)
        np.testing.assert_allclose(
            vtk.points[vtk.triangles].mean(axis=1), plate_stl.vectors.mean(axis=1) * 1e-3, atol=1e-9
        )
        assert vtk.cell_data["archard_volume_m3"].sum() == pytest.approx(metrics["archard_volume_m3"], rel=1e-6)
        # meshio on its own reads every array of it
        mesh = meshio.read(str(report / f"plate_wear_{plate}.vtk"))
        assert (
            set(mesh.cell_data)
            == set(vtk.cell_data)
            >= {"archard_depth_m", "archard_depth_test_m", "body", "contact_time_s", "finnie_integral_N_m"}
        )
    # bumps vibrate the stalk, the smooth plate does not (the spectrum's reason to exist)
    disp = series.groupby("case")["displacement_mm"].std()
    assert disp["smooth"] < 1e-6 < 1e-3 < disp["bumped"]
