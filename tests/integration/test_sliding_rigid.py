"""Rigid slices on the sliding and pushed kinds (real engine; issue 24, docs/round-stalk.md).

A stalk of rigid slices fastened to the slider (y velocity prescribed through fix rigid's force
flags, the turn about its axis held) slides on the smooth quick plate: Coulomb friction says the
drive force is mu times the normal force and reverses with the stroke, and the normal force is the
load plus the weight (tolerances 0.5 %; measured 0.04 % and 0.0001 % on a 20 mm stalk); only the core beads touch
the plate (the anchors and mass atoms lie inside them).  The reversal is real: LIGGGHTS 3.8's
fix rigid reads a body's velocity only when it is defined, so the deck defines the bodies again
at every stroke - a deck that did not would leave the stalk at rest (seen: sliding distance
5e-29 m).  The same stalk, free and pushed by the fork, rolls: a round body pushed through its
centre needs friction only to turn, so it rolls without slip (body roll ratio 1 within 2 %, slip
away from the reversals below 1 %) and wears the plate by sliding only where the fork strikes it
at the reversals - unlike the truss, which glides on its spheres (docs/pushed-stalk.md).  One
quick smooth run of each (the fastened stalk 20 mm long) and the fastened 20 mm stalk on the optimum
bumped plate."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from bionic.engine.executors import LocalExecutor
from bionic.engine.run import prepare_run
from bionic.kinds import registry
from bionic.kinds.sliding import CONTACTS_CSV, TIMESERIES_CSV, read_setup
from bionic.study import load_study

pytestmark = pytest.mark.engine
RIGID = "stalk.representation=rigid_slices"
#: the fastened stalk's Coulomb check and the ride over the bumps hold for any length: a 20 mm stalk
#: costs 0.4x on the smooth plate, 0.24x on the bumps (63 -> 15 s; its amplitude 0.9 % off the rigid
#: cylinder's at 20 mm, 0.7 % at 50 mm). The pushed stalk stays 50 mm: its roll ratio is 1.012 / 1.029 /
#: 0.993 at 20 / 30 / 50 mm (check: 2 %), and at 20 mm its wear away from the reversals is 2.5 % of the
#: total (check: 2 %; 0.32 % at 50 mm)
SHORT = "sliding.stalk_length_mm=20"
#: the paper's optimum plate (D 2.975 mm, S 1 mm): bump-passing frequency v / (p / 2) = 100 Hz
OPTIMUM_PLATE = ["plate.kind=bumped", "plate.bump_diameter_mm=2.975", "plate.bump_spacing_mm=1.0"]


@pytest.fixture(scope="module")
def runs(engine, tmp_path_factory) -> dict[str, tuple]:
    workspace = tmp_path_factory.mktemp("rigid-sliding")
    cases = {
        "fastened": ("sliding", load_study(None, profile="quick", overrides=[RIGID, SHORT, "plate.kind=smooth"])),
        "pushed": ("sliding_pushed", load_study(None, profile="quick", overrides=[RIGID, "plate.kind=smooth"])),
        "bumped": ("sliding", load_study(None, profile="quick", overrides=[RIGID, SHORT, *OPTIMUM_PLATE])),
    }
    folders = {
        name: prepare_run(registry.get(kind).spec(study, 0), workspace, "rigid", engine)
        for name, (kind, study) in cases.items()
    }
    outcomes = LocalExecutor(engine, workers=2, timeout_s=900, progress=False).run(list(folders.values()))
    assert all(o.ok for o in outcomes), [o.message for o in outcomes]
    return {
        name: (registry.get(cases[name][0]).read(folder), read_setup(folder), folder)
        for name, folder in folders.items()
    }


def test_fastened_rigid_slices_slide_with_coulomb_friction(runs):
    metrics, setup, folder = runs["fastened"]
    assert setup["stalk_representation"] == "rigid_slices"
    mu = metrics["sliding_friction"]
    assert metrics["friction_coefficient"] == pytest.approx(mu, rel=5e-3)
    assert metrics["normal_force_total_mean_N"] == pytest.approx(
        metrics["load_N"] + metrics["stalk_weight_N"], rel=5e-3
    )
    # the stroke reverses: the stalk travels its strokes and the friction force changes sign
    assert metrics["sliding_distance_m"] > 0.8 * metrics["strokes"] * metrics["stroke_m"]
    series = pd.read_csv(folder / TIMESERIES_CSV)
    steady = series[series["steady"]]
    per_stroke = steady.groupby("stroke")["F_drive_N"].mean()
    assert len(per_stroke) == 2 and per_stroke.iloc[0] * per_stroke.iloc[1] < 0
    normal = steady["F_normal_N"].mean()
    assert np.abs(per_stroke.to_numpy()) == pytest.approx(mu * normal, rel=5e-3)


def test_rigid_slices_ride_the_bumps_like_a_rigid_cylinder(runs):
    """The micro-vibration of a round stalk is its ride over the bumps: amplitude within 3 % of
    the rigid cylinder's on the same path (measured 0.9 % on the 20 mm stalk, 0.7 % at 50 mm), at
    the bump-passing frequency within half the spectrum's resolution (measured 99.8 Hz, resolution
    28.5 Hz), never airborne; so the discretisation flag is off for rigid slices
    (bench/wear_discretisation.py --rigid: 0.5 % over 0.5/0.25 mm and 3/6 anchors)."""
    metrics, setup, _ = runs["bumped"]
    pitch = float(setup["plate"]["bump_pitch_m"])
    passing_Hz = metrics["speed_m_per_s"] / (pitch / 2)
    assert metrics["vibration_amplitude_m"] == pytest.approx(metrics["vibration_rigid_amplitude_m"], rel=0.03)
    resolution_Hz = metrics["vibration_frequency_resolution_Hz"]  # 1 / the steady window
    assert resolution_Hz == pytest.approx(1.0 / metrics["steady_time_s"], rel=0.02)
    assert metrics["vibration_frequency_Hz"] == pytest.approx(passing_Hz, abs=resolution_Hz / 2)
    assert metrics["airborne_fraction"] == 0.0
    assert metrics["vibration_discretisation_dependent"] == 0.0


def test_only_the_core_beads_touch(runs):
    metrics, setup, folder = runs["fastened"]
    contacts = pd.read_csv(folder / CONTACTS_CSV)
    n_slices = int(round(setup["stalk_length_m"] / setup["slice_spacing_m"]))
    # a line contact of round slices: every slice's bead, nothing else (anchors and mass atoms inside)
    assert contacts["contacts"].max() == n_slices
    assert contacts["patches"].max() == 1


def test_free_rigid_slices_pushed_roll_without_slip(runs):
    pushed, _, _ = runs["pushed"]
    assert pushed["body_roll_ratio"] == pytest.approx(1.0, abs=0.02)  # measured 0.9928
    assert abs(pushed["slip_ratio_away_from_reversals"]) < 1e-2  # measured 1.8e-4
    # sliding wear: a small fraction of what the same contacts would wear at the full pushing
    # speed (measured 5.5 %), and almost all of it at the reversals, where the fork strikes
    # (away from them 0.32 % of the mass loss)
    assert pushed["archard_volume_m3"] < 0.1 * pushed["archard_prescribed_slip_volume_m3"]
    assert pushed["archard_mass_loss_away_from_reversals_mg"] < 0.02 * pushed["archard_mass_loss_mg"]
