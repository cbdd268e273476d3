"""The third-body grit kind's pieces without the engine: grain placement and the grit contact
kinematics (metrics/grit.py); the data file and pair tables: test_sliding_grit_spec.py."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from bionic.errors import StudyError
from bionic.kinds.sliding_grit import place_grit
from bionic.metrics.grit import grit_flat_contacts, grit_pair_contacts

SETUP = {
    "stalk_length_m": 0.02,
    "y_start_m": -0.002,
    "stroke_m": 0.004,
    "bump_centres_m": [[0.0, 0.0, 0.0], [0.004, 0.002, 0.0]],
    "bump_radius_m": 1.5e-3,
}


def test_grains_cover_the_swept_strip_at_the_coverage_without_touching_bumps_or_each_other():
    """count = coverage x strip area / footprint (round); every grain on the flat (z = r + gap),
    inside the strip, clear of the bump spheres and of each other."""
    d = 0.3e-3
    grains = place_grit(SETUP, d, 0.05, seed=3, stalk_radius_m=2.5e-3)
    area = 0.02 * (0.004 + 2 * 2.5e-3)
    assert len(grains) == round(0.05 * area / (math.pi * (d / 2) ** 2))
    assert np.allclose(grains[:, 2], d / 2 + 0.5e-6)
    assert (np.abs(grains[:, 0]) <= 0.01).all()
    assert (grains[:, 1] >= -0.002 - 2.5e-3).all() and (grains[:, 1] <= 0.002 + 2.5e-3).all()
    bumps = np.asarray(SETUP["bump_centres_m"])
    assert np.min(np.linalg.norm(grains[:, None, :] - bumps[None], axis=2)) >= 1.5e-3 + d / 2
    gaps = np.linalg.norm(grains[:, None, :] - grains[None], axis=2) + np.eye(len(grains))
    assert gaps.min() >= d
    # seeded: the same seed gives the same grains, another seed other grains
    assert np.array_equal(grains, place_grit(SETUP, d, 0.05, seed=3, stalk_radius_m=2.5e-3))
    assert not np.array_equal(grains, place_grit(SETUP, d, 0.05, seed=4, stalk_radius_m=2.5e-3))


def test_too_many_grains_is_a_study_error_naming_the_field():
    with pytest.raises(StudyError, match="wear.grit_coverage"):
        place_grit({**SETUP, "stalk_length_m": 0.09}, 0.05e-3, 0.3, seed=0, stalk_radius_m=2.5e-3)


def test_a_rolling_grain_transits_without_slipping():
    """Grain of radius r rolling at v = omega r: contact slip 0, transit v; a sliding one: both v."""
    r, v = 0.15e-3, 0.1
    dump = pd.DataFrame(
        {
            "timestep": [10, 10],
            "id": [7, 8],
            "vx": [0.0, 0.0],
            "vy": [v, v],
            "vz": [0.0, 0.0],
            "omegax": [-v / r, 0.0],
            "omegay": [0.0, 0.0],
            "omegaz": [0.0, 0.0],
            "f_force_wgrit[3]": [0.01, 0.02],
        }
    )
    c = grit_flat_contacts(dump, r)
    assert c["transit_m_per_s"].to_numpy() == pytest.approx([v, v])
    assert c["slip_m_per_s"].to_numpy() == pytest.approx([0.0, v], abs=1e-12)


def test_pair_contacts_are_split_into_grain_bump_and_stalk_grain():
    """ids: stalk 1-3, bump 4, grains 5-6; a grain-bump pair gives the bump as body 1, a
    stalk-grain pair the load on the grain; a grain-grain pair is neither."""
    rows = []
    for i, j, fn in ((5, 4, 0.1), (2, 6, 0.2), (5, 6, 0.3)):
        row = {f"c_cpair[{k}]": 0.0 for k in range(1, 22)}
        row.update(
            {
                "c_cpair[13]": i,
                "c_cpair[14]": j,
                "c_cpair[21]": fn,
                "c_cpair[3]": 1e-3,
                "c_cpair[9]": 0.0,
                "c_cpair[8]": 0.05,
            }
        )
        rows.append(row)
    pairs = pd.DataFrame(rows).assign(timestep=20)
    parts = grit_pair_contacts(pairs, n_stalk=3, n_bumps=1, grit_radius_m=0.15e-3)
    assert parts["bumps"][["grain", "body"]].values.tolist() == [[5, 1]]
    assert parts["bumps"]["fn_N"].tolist() == pytest.approx([0.1])
    assert parts["stalk"]["grain"].tolist() == [6]
    assert parts["stalk"]["fn_N"].tolist() == pytest.approx([0.2])
