"""The third-body grit kind's pieces without the engine: grain placement, the data file, the
pair tables and the grit contact kinematics (metrics/grit.py)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from bionic.errors import StudyError
from bionic.kinds.sliding_grit import _table, place_grit, with_atoms
from bionic.metrics.grit import grit_flat_contacts, grit_pair_contacts

SETUP = {"stalk_length_m": 0.02, "y_start_m": -0.002, "stroke_m": 0.004,
         "bump_centres_m": [[0.0, 0.0, 0.0], [0.004, 0.002, 0.0]], "bump_radius_m": 1.5e-3}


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


def test_grains_are_appended_to_the_data_file_as_type_5():
    data = "\n".join(["title", "", "2 atoms", "0 bonds", "4 atom types", "", "Atoms", "",
                      "1 1 0.0 0.0 0.001 0.002 1000 1", "2 2 0.0 0.0 0.0 0.003 7850 2", "", "Bonds", ""])
    out = with_atoms(data, np.array([[0.001, 0.0, 0.00015]]), 0.3e-3, 2650.0).split("\n")
    assert "3 atoms" in out and "5 atom types" in out
    atoms = out[out.index("Atoms") + 2: out.index("Atoms") + 5]
    assert atoms[2].split() == ["3", "5", "0.001", "0.0", "0.00015", "0.0003", "2650.0", "3"]
    assert out[out.index("Atoms") + 5] == ""  # the blank line before the next section stays


def test_pair_tables_grow_to_five_types_symmetrically():
    base = list(np.arange(16, dtype=float))
    t = np.asarray(_table(base, {1: 0.5, 3: 0.7}, 0.9)).reshape(5, 5)
    assert np.array_equal(t[:4, :4], np.arange(16).reshape(4, 4))
    assert t[4, 0] == t[0, 4] == 0.5 and t[4, 2] == t[2, 4] == 0.7 and t[4, 3] == 0.0 and t[4, 4] == 0.9


def test_a_rolling_grain_transits_without_slipping():
    """Grain of radius r rolling at v = omega r: contact slip 0, transit v; a sliding one: both v."""
    r, v = 0.15e-3, 0.1
    dump = pd.DataFrame({"timestep": [10, 10], "id": [7, 8], "vx": [0.0, 0.0], "vy": [v, v], "vz": [0.0, 0.0],
                         "omegax": [-v / r, 0.0], "omegay": [0.0, 0.0], "omegaz": [0.0, 0.0],
                         "f_force_wgrit[3]": [0.01, 0.02]})
    c = grit_flat_contacts(dump, r)
    assert c["transit_m_per_s"].to_numpy() == pytest.approx([v, v])
    assert c["slip_m_per_s"].to_numpy() == pytest.approx([0.0, v], abs=1e-12)


def test_pair_contacts_are_split_into_grain_bump_and_stalk_grain():
    """ids: stalk 1-3, bump 4, grains 5-6; a grain-bump pair gives the bump as body 1, a
    stalk-grain pair the load on the grain; a grain-grain pair is neither."""
    rows = []
    for i, j, fn in ((5, 4, 0.1), (2, 6, 0.2), (5, 6, 0.3)):
        row = {f"c_cpair[{k}]": 0.0 for k in range(1, 22)}
        row.update({"c_cpair[13]": i, "c_cpair[14]": j, "c_cpair[21]": fn, "c_cpair[3]": 1e-3, "c_cpair[9]": 0.0,
                    "c_cpair[8]": 0.05})
        rows.append(row)
    pairs = pd.DataFrame(rows).assign(timestep=20)
    parts = grit_pair_contacts(pairs, n_stalk=3, n_bumps=1, grit_radius_m=0.15e-3)
    assert parts["bumps"][["grain", "body"]].values.tolist() == [[5, 1]]
    assert parts["bumps"]["fn_N"].tolist() == pytest.approx([0.1])
    assert parts["stalk"]["grain"].tolist() == [6]
    assert parts["stalk"]["fn_N"].tolist() == pytest.approx([0.2])
