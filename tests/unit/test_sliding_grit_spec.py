"""The grit kind's spec through the sliding kind's hooks: the grains are atoms of the data file
(type 5, molecule 3, after the stalk and the bumps) and the pair tables grow to five types."""

from __future__ import annotations

import json

import numpy as np
import pytest

from bionic.errors import StudyError
from bionic.kinds.sliding import DATA_FILE, SETUP_FILE, AtomType, PairTables, sliding_spec
from bionic.kinds.sliding_grit import GRIT_MOL, GRIT_TYPE, KIND, sliding_grit_spec
from bionic.study import load_study


def study(*overrides: str):
    return load_study(None, profile="quick", overrides=list(overrides))


def atoms_of(data: str) -> list[list[str]]:
    lines = data.split("\n")
    start = lines.index("Atoms") + 2
    end = lines.index("Bonds") - 1
    return [line.split() for line in lines[start:end]]


def test_grains_follow_the_stalk_and_bumps_in_the_data_file_as_type_5() -> None:
    s = study()
    spec = sliding_grit_spec(s, seed=2)
    setup = json.loads(spec.inputs[SETUP_FILE])
    data = spec.inputs[DATA_FILE]
    assert isinstance(data, str)
    assert "5 atom types" in data.split("\n")
    atoms = atoms_of(data)
    n_stalk, n_bump, n_grit = setup["n_stalk_atoms"], setup["n_bump_atoms"], setup["n_grit"]
    assert n_grit > 0 and len(atoms) == n_stalk + n_bump + n_grit
    assert f"{len(atoms)} atoms" in data.split("\n")
    grains = atoms[n_stalk + n_bump :]
    assert int(grains[0][0]) == setup["grit_first_id"] == n_stalk + n_bump + 1
    assert all(g[1] == str(GRIT_TYPE) and g[7] == str(GRIT_MOL) for g in grains)
    assert all(float(g[5]) == pytest.approx(s.wear.grit_diameter_mm * 1e-3) for g in grains)
    # the base atoms are the sliding kind's, unchanged
    base = atoms_of(sliding_spec(s, seed=2).inputs[DATA_FILE])
    assert atoms[: n_stalk + n_bump] == base


def test_pair_tables_grow_to_five_types_symmetrically() -> None:
    base = PairTables(*(tuple(float(i) for i in range(4)),) * 2, *(tuple(float(i) for i in range(16)),) * 5)
    grown = base.with_type(
        AtomType(
            9.0,
            0.3,
            restitution=(0.5, 0.0, 0.7, 0.0, 0.9),
            friction=(1, 2, 3, 4, 5),
            rolling_friction=(0.0,) * 5,
            cohesion_J_per_m3=(0.0,) * 5,
        )
    )
    t = np.asarray(grown.restitution).reshape(5, 5)
    assert np.array_equal(t[:4, :4], np.arange(16).reshape(4, 4))
    assert t[4, 0] == t[0, 4] == 0.5 and t[4, 2] == t[2, 4] == 0.7 and t[4, 3] == 0.0 and t[4, 4] == 0.9
    assert np.array_equal(np.asarray(grown.friction).reshape(5, 5)[4], [1, 2, 3, 4, 5])
    assert grown.n_types == 5 and grown.youngs_Pa[-1] == 9.0 and grown.params()["n_types"] == 5
    assert len(grown.k_finnie) == 16  # not grown when the type gives no row (read on the mesh path only)
    assert "n_types" not in base.params()  # the base deck's default of four types


def test_grit_params_extend_the_sliding_params() -> None:
    s = study()
    base, grit = sliding_spec(s).params, KIND.spec(s).params
    assert grit["grit"] is True and grit["n_types"] == 5
    assert len(grit["friction"]) == 25 and grit["friction"][:4] == base["friction"][:4]
    assert grit["grit_end_step"] == base["settle_steps"] + sum(st["steps"] for st in base["strokes"])
    shared = {
        k
        for k in base
        if k not in ("youngs_Pa", "poisson", "restitution", "friction", "rolling_friction", "cohesion_J_per_m3")
    }
    assert {k: grit[k] for k in shared} == {k: base[k] for k in shared}


def test_grit_refuses_the_mesh_and_the_servo_plate() -> None:
    with pytest.raises(StudyError, match="plate.representation"):
        KIND.spec(study("plate.representation=mesh"))
    with pytest.raises(StudyError, match="sliding.load_mode"):
        KIND.spec(study("sliding.load_mode=servo"))
