"""Sliding physics with the real engine (quick profile, small cases); each test states its tolerance.

The stalk is 20 mm long, not the default 50 mm: no check here depends on the length (load, friction,
Archard, the stroke, the support metrics against the rigid geometry at the same length), and the
smooth run is the one tests/integration/test_reconcile_wear.py uses (the shared workspace runs it
once).  Engine time: ~33 s of the two runs at once on 2 cores, against ~100 s at 50 mm.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from bionic.engine.executors import raise_for_failures
from bionic.engine.run import prepare_run
from bionic.kinds.sliding import read_sliding_metrics, sliding_spec
from bionic.study import load_study

pytestmark = pytest.mark.engine


def run(study, workspace: Path, executor, engine, seed: int = 0) -> dict[str, float]:
    folder = prepare_run(sliding_spec(study, seed), workspace, study.name, engine)
    raise_for_failures(executor.run([folder]))
    return read_sliding_metrics(folder)


def quick(*overrides: str):
    return load_study(None, profile="quick", overrides=list(overrides))


#: the quick profile's two 4 mm strokes on a 20 mm stalk (the same runs as test_reconcile_wear.py's)
SHORT = ("sliding.stalk_length_mm=20", "sliding.strokes=2", "sliding.stroke_mm=4")


@pytest.fixture(scope="module")
def smooth_and_bumped(shared_runs, engine):
    """The quick study on the smooth and on the bumped plate (D 3, S 1 mm), the stalk 20 mm long."""
    from bionic.engine.executors import LocalExecutor

    workspace = shared_runs
    executor = LocalExecutor(engine, workers=2, timeout_s=900, progress=False)
    studies = [quick("plate.kind=smooth", *SHORT), quick("plate.kind=bumped", *SHORT)]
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
    expected = (
        smooth["archard_K"] * smooth["normal_force_total_mean_N"] * smooth["sliding_distance_m"] / smooth["hardness_Pa"]
    )
    assert smooth["archard_volume_m3"] == pytest.approx(expected, rel=0.05)
    assert smooth["mass_loss_mg"] > 0


def test_the_stalk_follows_the_stroke_it_is_driven_on(smooth_and_bumped) -> None:
    """The engine's measured centre of mass (window averages) follows the prescribed
    reciprocating path (settle, then +v, -v, ... one stroke each) within 2 % of the stroke, on
    the smooth and on the bumped plate (where the bumps push back on every sphere): checks the
    deck's drive, the schedule the metrics use and the reversals, none of which is an input of
    the comparison (measured: within 3e-6 of the stroke)."""
    import numpy as np
    import pandas as pd

    from bionic.kinds.sliding import read_setup
    from bionic.metrics import sliding as sm

    (smooth, bumped), folders = smooth_and_bumped
    for _metrics, folder in zip((smooth, bumped), folders):
        setup = read_setup(folder)
        schedule = sm.Schedule.from_setup(setup)
        ts = pd.read_csv(folder / "timeseries.csv")
        # a window average over (s - n, s] sits at the middle of the window
        middle = ts["step"].to_numpy() - schedule.sample_every / 2
        prescribed = sm.prescribed_axis_y_m(schedule, middle, setup["y_start_m"])
        measured = ts["y_m"].to_numpy()
        assert np.abs(measured - prescribed).max() < 0.02 * setup["stroke_m"], folder.name
        assert np.ptp(measured) == pytest.approx(setup["stroke_m"], rel=0.02)


def test_bumps_keep_the_total_but_concentrate_it_on_fewer_contacts(smooth_and_bumped) -> None:
    """Same load on bumps (D 3, S 1): the total stays load + weight (2 %), while contacts drop,
    the force per contact rises, the stalk spends far less time in contact and vibrates.  The time in
    contact is bounded at 0.6 of the smooth plate's: a rigid cylinder on these bumps is in contact
    0.50 (50 mm) to 0.51 (20 mm) of the time, and the DEM stalk 0.45 / 0.51 (the support metrics'
    test compares the two within 20 %)."""
    (smooth, bumped), _ = smooth_and_bumped
    expected = bumped["load_N"] + bumped["stalk_weight_N"]
    assert bumped["normal_force_total_mean_N"] == pytest.approx(expected, rel=0.02)
    assert bumped["contacts_mean"] < 0.3 * smooth["contacts_mean"]
    assert bumped["normal_force_per_contact_mean_N"] > 3 * smooth["normal_force_per_contact_mean_N"]
    assert bumped["contact_time_fraction"] < 0.6 * smooth["contact_time_fraction"]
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
    for name in (
        "timeseries.csv",
        "contacts.csv",
        "spectrum.csv",
        "wear_triangles.csv",
        "wear_bodies.csv",
        "plate.stl",
        "plate_triangles.csv",
    ):
        assert (folder / name).stat().st_size > 0, name
    import pandas as pd

    wear = pd.read_csv(folder / "wear_triangles.csv")
    assert wear["archard_volume_m3"].sum() == pytest.approx(bumped["archard_volume_m3"], rel=1e-6)
    assert (wear.loc[wear["body"] > 0, "archard_volume_m3"] > 0).any()
    # cached: a second read gives the same numbers (NaN where a path has no such metric)
    again = read_sliding_metrics(folder)
    assert again.keys() == bumped.keys()
    assert all(again[k] == bumped[k] or (again[k] != again[k] and bumped[k] != bumped[k]) for k in again)


def test_support_metrics_mean_the_same_on_both_plates_and_sit_at_the_rigid_geometry(smooth_and_bumped) -> None:
    """Smooth: never airborne, every support bin engaged (exactly 1).  Bumped (D 3, S 1): the
    engaged fraction of the column bins and the per-bump duty cycle are those of a rigid
    cylinder on the same path within 20 % (measured 0.52 vs 0.51 and 0.27 vs 0.26 here; 0.45 vs
    0.50 and 0.23 vs 0.25 at D 2.975 on a 50 mm stalk), the stalk is off all supports less than
    15 % of the time, and the vibration amplitude is the rigid ride amplitude within a factor 2
    (measured 0.74) - and flagged as discretisation-dependent."""
    (smooth, bumped), _ = smooth_and_bumped
    assert smooth["airborne_fraction"] == 0.0
    assert smooth["contact_time_fraction"] == 1.0
    assert bumped["contact_time_fraction"] == pytest.approx(bumped["contact_time_fraction_rigid"], rel=0.20)
    assert bumped["bump_duty_cycle"] == pytest.approx(bumped["bump_duty_cycle_rigid"], rel=0.20)
    assert 0.0 <= bumped["airborne_fraction"] < 0.15
    assert 0.5 < bumped["vibration_amplitude_m"] / bumped["vibration_rigid_amplitude_m"] < 2.0
    assert bumped["vibration_discretisation_dependent"] == 1.0


def test_wear_mechanisms_reduce_to_archard_and_bumps_wear_less_only_through_them(smooth_and_bumped) -> None:
    """On the real runs: pressure_power at m = 1 and track_engagement at lambda = 0 are the
    Archard mass loss (1e-9); below m = 1 / above lambda = 0 the bumped plate loses less than the
    smooth one, Archard does not (measured at D 2.975 / S 1: 0.29 at m = 0.5, 0.37 at lambda = 1
    mm, 1.02 for Archard; bounds 0.15-0.6 and 0.9-1.1)."""
    from bionic.metrics.mechanisms import curve_column

    (smooth, bumped), _ = smooth_and_bumped
    for m in (smooth, bumped):
        assert m[curve_column("pressure_power", 1.0)] == pytest.approx(m["archard_mass_loss_mg"], rel=1e-9)
        assert m[curve_column("track_engagement", 0.0)] == pytest.approx(m["archard_mass_loss_mg"], rel=1e-9)
    ratio = lambda column: bumped[column] / smooth[column]  # noqa: E731
    assert 0.9 < ratio("archard_mass_loss_mg") < 1.1
    assert 0.15 < ratio(curve_column("pressure_power", 0.5)) < 0.6
    assert 0.15 < ratio(curve_column("track_engagement", 1.0)) < 0.6


def test_the_run_in_curve_is_calibrated_on_the_smooth_plate_it_would_see(smooth_and_bumped) -> None:
    """The run-in's response curve calibrates K on an ideal smooth plate (one line contact of the
    whole stalk carrying load + weight at the run's speed), so a bumped run alone gives an
    end-of-test answer: on the real smooth run that plate's pressure-law wear is the DEM contacts'
    within 0.5 % at m = 0, 0.5 and 1 (measured 0.02 % on the paper plate's runs), so the smooth run's
    calibrated curve is the paper's 142.5 mg; the bumped plate's caps keep part of their height and
    its run-in ratio lies between the initial-cap law's and Archard's (the caps flatten: the
    pressure falls, m < 1 wears more)."""
    from bionic.kinds.wear_stage import run_contacts
    from bionic.metrics.mechanisms import curve_column
    from bionic.metrics.mechanisms.laws import pressure_power as pp
    from bionic.metrics.mechanisms.registry import PAPER_SMOOTH_MG

    (smooth, bumped), (smooth_folder, _) = smooth_and_bumped
    run = run_contacts(smooth_folder)
    for m in (0.0, 0.5, 1.0):
        assert pp.smooth_plate_mass_mg(run, m) == pytest.approx(pp.mass_loss_mg(run, m), rel=5e-3)
        assert smooth[curve_column("pressure_power_run_in", m)] == pytest.approx(PAPER_SMOOTH_MG, rel=5e-3)
    run_in = curve_column("pressure_power_run_in", 0.5)
    left = bumped["wear_pressure_power_run_in_m0p5_height_left_fraction"]
    assert 0.0 < left < 1.0
    initial = bumped[curve_column("pressure_power", 0.5)] / smooth[curve_column("pressure_power", 0.5)]
    assert initial < bumped[run_in] / smooth[run_in] < bumped["archard_mass_loss_mg"] / smooth["archard_mass_loss_mg"]
