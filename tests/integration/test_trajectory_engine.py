"""Fig. 9a from a real engine run: the trajectory dump (sliding.trajectory_rate_Hz) read back by
the report's reader, drawn as snapshot frames and written as VTK frames meshio reads; without a
rate the deck is today's (same run hash)."""

from __future__ import annotations

import json
from pathlib import Path

import meshio
import pytest
from matplotlib.image import imread

from bionic.app import main
from bionic.commands.envelope import flatten
from bionic.kinds.sliding import KIND
from bionic.report import trajectory as traj
from bionic.study import load_study

pytestmark = pytest.mark.engine

TINY = ["--profile", "quick", "--set", "sliding.stalk_length_mm=12", "--set", "sliding.strokes=1"]
RATE_HZ = 2000.0


def test_no_rate_renders_todays_deck() -> None:
    plain = KIND.spec(load_study(None, profile="quick"), 1)
    dumped = KIND.spec(load_study(None, profile="quick", overrides=["sliding.trajectory_rate_Hz=500"]), 1)
    assert "trajectory_every" not in plain.params and "dtraj" not in plain.render()
    assert "dtraj" in dumped.render() and traj.TRAJECTORY_DUMP in dumped.outputs
    assert plain.render() == dumped.render().replace(
        dumped.render()[dumped.render().index("# ---- trajectory") : dumped.render().index("# ---- settle")], ""
    )


def test_trajectory_dump_read_back_and_drawn(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    ws = ["--workspace", str(tmp_path / "ws")]
    args = ["simulate", *TINY, *ws, "--plate", "bumped", "--set", f"sliding.trajectory_rate_Hz={RATE_HZ}", "--json"]
    assert main(args) == 0
    run = flatten(json.loads(capsys.readouterr().out))
    folder = Path(run["run_folder"])
    frames = traj.read_trajectory(folder / traj.TRAJECTORY_DUMP)
    setup = json.loads((folder / "sliding_setup.json").read_text())
    params = json.loads((folder / "params.json").read_text())["params"]
    every = params["trajectory_every"]
    total = setup["settle_steps"] + setup["strokes"] * setup["stroke_steps"]
    assert every == round(1.0 / (RATE_HZ * setup["timestep_s"]))
    assert [f.timestep for f in frames] == list(range(0, total + 1, every))  # one frame per `every` steps
    for frame in frames:  # every atom in every frame, once: the stalk and the bump spheres
        assert len(frame.stalk) == setup["n_stalk_atoms"]
        assert len(frame.atoms) == setup["n_stalk_atoms"] + setup["n_bump_atoms"]
    assert max(f.contacts for f in frames) > 0  # the stalk lands on the bumps
    assert frames[-1].stalk["z"].min() > 0  # above the plate

    payload = flatten(
        json.loads((capsys.readouterr(), main(["report", *TINY, *ws, "--json"]), capsys.readouterr().out)[2])
    )
    report = Path(payload["report_dir"])
    png = report / "sliding_snapshots_bumped.png"
    assert imread(png).shape[0] > 300
    vtks = sorted(report.glob("trajectory_bumped_*.vtk"))
    assert 2 <= len(vtks) <= 4
    mesh = meshio.read(str(vtks[0]))
    assert len(mesh.points) == setup["n_stalk_atoms"] + setup["n_bump_atoms"]
    assert {"radius", "type", "contacts", "in_contact", "plate_force_N"} <= set(mesh.point_data)
