"""Sliding physics with the real engine (quick profile, small cases); each test states its tolerance.

Engine time of this module: about 25 s (two quick runs at once) on a 2-core machine.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from bionic.engine.run import prepare_run
from bionic.engine.executors import raise_for_failures
from bionic.study import load_study
from bionic.kinds.sliding import read_sliding_metrics, sliding_spec

pytestmark = pytest.mark.engine


def run(study, workspace: Path, executor, engine, seed: int = 0) -> dict[str, float]:
    folder = prepare_run(sliding_spec(study, seed), workspace, study.name, engine)
    raise_for_failures(executor.run([folder]))
    return read_sliding_metrics(folder)


def quick(*overrides: str):
    return load_study(None, profile="quick", overrides=list(overrides))


@pytest.fixture(scope="module")
def smooth_and_bumped(tmp_path_factory, engine):
    """The default study (quick profile) on the smooth and on the bumped plate (D 3, S 1 mm)."""
    from bionic.engine.executors import LocalExecutor

    workspace = tmp_path_factory.mktemp("sliding")
    executor = LocalExecutor(engine, workers=2, timeout_s=900, progress=False)
    studies = [quick("plate.kind=smooth"), quick("plate.kind=bumped")]
    folders = [prepare_run(sliding_spec(s), workspace, s.name, engine) for s in studies]
    raise_for_failures(executor.run(folders))
    return [read_sliding_metrics(f) for f in folders], folders


def test_smooth_plate_carries_load_plus_weight_with_the_configured_friction(smooth_and_bumped) -> None:
    """Constant load: mean total normal force = load + stalk weight within 2 %; the friction
    coefficient = the configured sliding friction within 5 % (spheres without rotation)."""
    (smooth, _), _ = smooth_and_bumped
    expected = smooth["load_N"] + smooth["stalk_weight_N"]
    assert smooth["normal_force_total_mean_N"] == pytest.approx(expected, rel=0.02)
    assert smooth["friction_coefficient"] == pytest.approx(smooth["sliding_friction"], rel=0.05)
    # the drive (the slider) carries the same friction force
    assert smooth["drive_force_mean_N"] == pytest.approx(smooth["friction_force_mean_N"], rel=0.01)


def test_smooth_plate_archard_volume_is_K_W_s_over_H(smooth_and_bumped) -> None:
    """Archard from per-contact normal force x slip equals K W s / H within 5 % (W: the mean
    total normal force, s: the sliding distance of the steady strokes)."""
    (smooth, _), _ = smooth_and_bumped
    expected = smooth["archard_K"] * smooth["normal_force_total_mean_N"] * smooth["sliding_distance_m"] / smooth["hardness_Pa"]
    assert smooth["archard_volume_m3"] == pytest.approx(expected, rel=0.05)
    assert smooth["sliding_distance_m"] == pytest.approx(smooth["speed_m_per_s"] * smooth["steady_time_s"], rel=1e-3)
    assert smooth["mass_loss_mg"] > 0


def test_bumps_keep_the_total_but_concentrate_it_on_fewer_contacts(smooth_and_bumped) -> None:
    """Same load on bumps (D 3, S 1): the total stays load + weight (2 %), while contacts drop,
    the force per contact rises, the stalk spends far less time in contact and vibrates."""
    (smooth, bumped), _ = smooth_and_bumped
    expected = bumped["load_N"] + bumped["stalk_weight_N"]
    assert bumped["normal_force_total_mean_N"] == pytest.approx(expected, rel=0.02)
    assert bumped["contacts_mean"] < 0.3 * smooth["contacts_mean"]
    assert bumped["normal_force_per_contact_mean_N"] > 3 * smooth["normal_force_per_contact_mean_N"]
    assert bumped["contact_time_fraction"] < 0.5 * smooth["contact_time_fraction"]
    assert smooth["vibration_amplitude_m"] < 1e-8 < 1e-6 < bumped["vibration_amplitude_m"]
    # bump passing: the stalk crosses a row every half pitch; its vibration is at v / (p/2) or a
    # harmonic of it
    passing = bumped["speed_m_per_s"] / (bumped["bump_pitch_m"] / 2)
    ratio = bumped["vibration_frequency_Hz"] / passing
    assert abs(ratio - round(ratio)) < 0.1 and round(ratio) >= 1
    # Archard with the same load and distance is nearly the same (bumps only tilt the contacts)
    assert bumped["archard_volume_m3"] == pytest.approx(smooth["archard_volume_m3"], rel=0.10)


def test_metrics_json_and_tables_are_written(smooth_and_bumped) -> None:
    (_, bumped), folders = smooth_and_bumped
    folder = folders[1]
    stored = json.loads((folder / "metrics.json").read_text())
    assert stored["normal_force_total_mean_N"] == pytest.approx(bumped["normal_force_total_mean_N"])
    for name in ("timeseries.csv", "contacts.csv", "spectrum.csv", "wear_triangles.csv", "wear_bodies.csv",
                 "plate.stl", "plate_triangles.csv"):
        assert (folder / name).stat().st_size > 0, name
    import pandas as pd

    wear = pd.read_csv(folder / "wear_triangles.csv")
    assert wear["archard_volume_m3"].sum() == pytest.approx(bumped["archard_volume_m3"], rel=1e-6)
    assert (wear.loc[wear["body"] > 0, "archard_volume_m3"] > 0).any()
    # cached: a second read gives the same numbers (NaN where a path has no such metric)
    again = read_sliding_metrics(folder)
    assert again.keys() == bumped.keys()
    assert all(again[k] == bumped[k] or (again[k] != again[k] and bumped[k] != bumped[k]) for k in again)
