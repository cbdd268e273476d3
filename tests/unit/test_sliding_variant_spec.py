"""A new sliding variant is one module and its template: tests/unit/sliding_variant_kind.py adds
inert marker spheres through the sliding kind's hooks; its spec is the sliding spec plus exactly
what the hooks add (data file, pair tables, deck block, set-up record, outputs)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from sliding_variant_kind import MARKER_MOL, MARKER_TYPE, SlidingMarkers

from bionic.kinds import registry
from bionic.kinds.sliding import DATA_FILE, SETUP_FILE, sliding_spec
from bionic.study import load_study


@pytest.fixture
def markers():
    kind = registry.register(SlidingMarkers())
    yield kind
    registry.unregister(kind.name)


def _atoms(data: str) -> list[str]:
    lines = data.split("\n")
    return lines[lines.index("Atoms") + 2 : lines.index("Bonds") - 1]


def test_a_variant_outside_the_package_adds_its_type_atoms_block_and_outputs(markers) -> None:
    study = load_study(None, profile="quick")
    base, spec = sliding_spec(study, 3), registry.get("sliding_markers").spec(study, 3)
    assert spec.kind == "sliding_markers" and spec.template_dir.endswith("kind_templates")
    # data file: the base atoms unchanged, then the two markers; five atom types
    base_atoms, atoms = _atoms(base.inputs[DATA_FILE]), _atoms(spec.inputs[DATA_FILE])
    assert atoms[:-2] == base_atoms
    assert [a.split()[1] for a in atoms[-2:]] == [str(MARKER_TYPE)] * 2
    assert [a.split()[7] for a in atoms[-2:]] == [str(MARKER_MOL)] * 2
    assert "5 atom types" in spec.inputs[DATA_FILE].split("\n")
    # pair tables grown by the marker row, the base 4 x 4 block kept
    p, b = spec.params, base.params
    assert p["n_types"] == 5 and "n_types" not in b
    friction = np.asarray(p["friction"]).reshape(5, 5)
    assert np.array_equal(friction[:4, :4], np.asarray(b["friction"]).reshape(4, 4))
    assert np.array_equal(friction[4], np.zeros(5)) and np.array_equal(friction[:, 4], np.zeros(5))
    # every other param is the base run's
    grown = {
        "youngs_Pa",
        "poisson",
        "restitution",
        "friction",
        "rolling_friction",
        "cohesion_J_per_m3",
        "k_finnie",
        "n_types",
    }
    assert {k: v for k, v in p.items() if k not in grown} == {k: v for k, v in b.items() if k not in grown}
    # the deck: the sliding deck with the variant's block and five-type material tables
    deck, base_deck = spec.render(), base.render()
    assert "group           markers type 5\n" in deck
    assert f"dump            dmarkers markers custom {p['settle_steps']} markers.dump id x y z\n" in deck
    assert "coefficientFriction peratomtypepair 5 " in deck and "coefficientFriction peratomtypepair 4 " in base_deck
    extra = [line for line in deck.splitlines() if line not in base_deck.splitlines()]
    assert all(
        line.startswith(("#", "group           markers", "dump            dmarkers", "fix             m")) or not line
        for line in extra
    ), extra
    # set-up record and outputs: the base's plus the variant's
    setup, base_setup = json.loads(spec.inputs[SETUP_FILE]), json.loads(base.inputs[SETUP_FILE])
    assert setup == {**base_setup, "run_kind": "sliding_markers", "n_markers": 2}
    assert spec.outputs == (*base.outputs, "markers.dump")


def test_the_variant_refuses_what_its_check_hook_refuses(markers) -> None:
    with pytest.raises(ValueError, match="fixed-sphere"):
        markers.spec(load_study(None, profile="quick", overrides=["plate.representation=mesh"]))
