"""`bionic doe` end to end with real sliding simulations (quick profile, reduced design), then
`bionic optimize --confirm` on its results.csv.

Reduced to stay inside the test budget: a 2x2 factorial over D and S plus 2 centre points
(+ the smooth baseline), a 12 mm stalk and one stroke of 4 mm (a 3 mm steady window: the
force balance and the bump patches need no reversal). The full 14-run design is
`make demo`. Physics checked on every row: under a constant load the time-averaged total normal
force on the bottom plate equals load + stalk weight (2 %), whatever the plate.
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest

from bionic.app import main
from bionic.commands.envelope import flatten

pytestmark = pytest.mark.engine

REDUCED = [
    "--profile",
    "quick",
    "--set",
    "design.kind=full-factorial",
    "--set",
    "design.levels=2",
    "--set",
    "design.center_points=2",
    "--set",
    "sliding.strokes=1",
    "--set",
    "sliding.stroke_mm=4",
    "--set",
    "sliding.stalk_length_mm=12",
]


def run_cli(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def test_doe_then_optimize_with_confirmation(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    ws = tmp_path / "ws"
    code, out, err = run_cli(capsys, "doe", *REDUCED, "--workspace", str(ws), "--workers", "2", "--json")
    assert code == 0, err
    payload = flatten(json.loads(out))
    assert payload["envelope_command"] == "doe" and payload["envelope_ok"] is True and "results" in payload["files"]
    assert payload["runs"] == 4 + 2 + 1 and payload["status"] == {"done": 7}
    results = pd.read_csv(payload["files"]["results"])
    assert list(results["point_type"]) == ["factorial"] * 4 + ["center"] * 2 + ["baseline"]
    assert results["seed"].nunique() == 6  # every design run has its own seed (baseline reuses seed 1)
    assert results["run_folder"].nunique() == 7
    for column in (
        "coded_D",
        "coded_S",
        "D",
        "S",
        "normal_force_total_mean_N",
        "contacts_mean",
        "normal_force_per_contact_mean_N",
        "archard_volume_m3",
        "load_N",
        "stalk_weight_N",
    ):
        assert column in results.columns, column
    expected = results["load_N"] + results["stalk_weight_N"]
    assert ((results["normal_force_total_mean_N"] / expected - 1).abs() < 0.02).all()
    centre = results[results["point_type"] == "center"]["normal_force_per_contact_mean_N"]
    assert centre.iloc[0] != centre.iloc[1]  # replicates differ by seed: pure error is not zero

    # resumable: a second call runs nothing
    code, out, err = run_cli(capsys, "doe", *REDUCED, "--workspace", str(ws), "--workers", "2", "--json")
    assert code == 0, err
    assert flatten(json.loads(out))["status"] == {"cached": 7}

    code, out, err = run_cli(capsys, "optimize", *REDUCED, "--workspace", str(ws), "--workers", "2", "--confirm", "2")
    assert code == 0, err
    for heading in (
        "Fit summary: sequential model sums of squares",
        "Lack-of-fit tests",
        "Model summary statistics",
        "Suggested model:",
        "ANOVA for the",
        "Optimum (min) within the design region",
        "smooth plate (baseline)",
        "Confirmation at the optimum: 2 runs",
    ):
        assert heading in out, heading
    study_dir = ws / "paper-default"
    optimum = json.loads((study_dir / "optimum.json").read_text())
    assert {"goal", "x", "predicted", "interval", "on_edge"} <= set(optimum)
    conf = optimum["confirmation"]
    assert conf["runs"] == 2 and len(set(conf["values"])) == 2
    assert optimum["response"] == "normal_force_per_patch_mean_N"  # the default design response
    assert conf["baseline"] == pytest.approx(results["normal_force_per_patch_mean_N"].iloc[-1])
    assert conf["change_vs_baseline_percent"] < -20  # bump patches share the load (measured -73 %)
    confirmed = pd.read_csv(study_dir / "confirmation.csv")
    expected = confirmed["load_N"] + confirmed["stalk_weight_N"]
    assert ((confirmed["normal_force_total_mean_N"] / expected - 1).abs() < 0.02).all()  # constant load
    for name in ("response_surface.png", "predicted_vs_actual.png", "residuals.png", "confirmation.csv"):
        assert (study_dir / name).stat().st_size > 0

    # the total normal force is flat under a constant load: refused, with the numbers, in one line
    code, out, err = run_cli(
        capsys, "optimize", *REDUCED, "--workspace", str(ws), "--response", "normal_force_total_mean_N"
    )
    assert code == 2 and len(err.strip().splitlines()) == 1, (out, err)
    assert "normal_force_total_mean_N is flat" in err and "less than 1 % of its mean" in err
    # pointed to responses that move: each named one is a results column whose design rows vary
    # far more (relative range) than the flat total's, ranked by the printed signal/noise
    import re

    named = re.findall(r"(\w+) \(([0-9.e+-]+)\)", err.split("responses that move", 1)[1].split(";", 1)[0])
    assert len(named) >= 3, err
    design = results[results["point_type"] != "baseline"]
    flat_range = float(design["normal_force_total_mean_N"].pipe(lambda s: (s.max() - s.min()) / s.abs().mean()))
    for name, _ in named:
        column = design[name]
        assert (column.max() - column.min()) / column.abs().mean() > 5 * flat_range, (name, err)
    ratios = [float(value) for _, value in named]
    assert ratios == sorted(ratios, reverse=True) and ratios[-1] > 1, err

    # the wear response beside the force (bionic study's optimize_wear step, one confirmation run
    # at the wear optimum; the smooth baseline is the cached design run), then the report's three
    # plates; the force optimum's files are left as they were
    wear = "wear_track_engagement_l1_mass_loss_mg"  # the default design.wear_response
    before = {name: (study_dir / name).read_bytes() for name in ("optimum.json", "confirmation.csv")}
    code, out, err = run_cli(
        capsys,
        "study",
        *REDUCED,
        "--workspace",
        str(ws),
        "--workers",
        "2",
        "--only",
        "optimize_wear",
        "--confirm",
        "1",
        "--json",
    )
    assert code == 0, err
    step = flatten(json.loads(out))["steps"]["optimize_wear"]
    assert step["status"] == "ran" and step["headline"]["response"] == wear
    assert {name: (study_dir / name).read_bytes() for name in before} == before
    confirmed = pd.read_csv(study_dir / "responses" / wear / "confirmation.csv")
    expected = confirmed["load_N"] + confirmed["stalk_weight_N"]
    assert ((confirmed["normal_force_total_mean_N"] / expected - 1).abs() < 0.02).all()  # constant load (2 %)
    code, out, err = run_cli(capsys, "report", *REDUCED, "--workspace", str(ws), "--json")
    assert code == 0, err
    report = flatten(json.loads(out))
    assert report["sections"]["plates"] == "done", report["problems"]
    table = pd.read_csv(report["files"]["which_plate.csv"]).set_index("plate")
    run = confirmed[confirmed["point_type"] == "confirmation"]
    assert table.loc["wear-optimal", "wear_confirmed_mg"] == pytest.approx(run[wear].mean(), rel=1e-9)
    assert table.loc["force-optimal", "force_confirmed_N"] == pytest.approx(conf["mean"], rel=1e-9)
    assert table.loc["smooth", "wear_confirmed_mg"] == pytest.approx(results[wear].iloc[-1], rel=1e-9)
    # physics: plain Archard (same load, same sliding distance) gives no drop on bumps (measured
    # 1.02-1.16 on the quick profile: asserted > 0.9); track engagement at lambda = 1 mm wears less
    # where the bumps interrupt the contact tracks (0.38 measured on the paper's plate: asserted < 0.8)
    assert report["archard_ratio_at_wear_optimum"] > 0.9
    assert table.loc["wear-optimal", "wear_confirmed_mg"] < 0.8 * table.loc["smooth", "wear_confirmed_mg"]
