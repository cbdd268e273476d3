"""The pushed-stalk run spec (run kind sliding_pushed): the deck drives a free stalk with a moving
fork and nothing else, only validated numbers reach it, the fork clears the bumps and pushes
from the first step, bad input is refused in one line."""

from __future__ import annotations

import io
import json
import re

import numpy as np
import pytest
from stl import mesh as stl_mesh

from bionic.decks import check_context
from bionic.errors import SecurityError, StudyError
from bionic.kinds import registry
from bionic.kinds.sliding import DATA_FILE, SETUP_FILE, sliding_spec
from bionic.kinds.sliding_pushed import (
    FORK_CLEARANCE_M,
    FORK_FLOOR_CLEARANCE_M,
    FORK_START_GAP_M,
    PUSHED_FILES,
    sliding_pushed_spec,
)
from bionic.study import load_study

MM = 1e-3
SMALL = ["sliding.stalk_length_mm=12", "plate.bump_diameter_mm=2.975", "plate.bump_spacing_mm=1.0"]


def study(*overrides: str):
    return load_study(None, profile="quick", overrides=[*SMALL, *overrides])


def fork_triangles(spec) -> np.ndarray:
    data = spec.inputs[PUSHED_FILES["fork_stl"]]
    return stl_mesh.Mesh.from_file("fork.stl", fh=io.BytesIO(data)).vectors.astype(float) * MM


def stalk_atoms(spec) -> np.ndarray:
    """x, y, z, diameter of the stalk's atoms (type 1) from the read_data text."""
    rows = [line.split() for line in spec.inputs[DATA_FILE].splitlines()]
    return np.array([[float(v) for v in r[2:6]] for r in rows if len(r) == 8 and r[1] == "1"])


def test_the_deck_integrates_every_stalk_sphere_and_moves_only_the_fork() -> None:
    spec = sliding_pushed_spec(study())
    deck = spec.render()
    assert registry.get("sliding_pushed").template == spec.template == "sliding_pushed.lmp.j2"
    # nothing prescribes the stalk's motion (commands, not comments)
    commands = [line.split() for line in deck.splitlines() if line.strip() and not line.startswith("#")]
    assert not [c for c in commands if c[0] == "velocity" or "setforce" in c]
    assert "fix             integr stalk nve\n" in deck
    # the fork is a stress mesh of type 5, moved per stroke at the stroke speed, +v, -v, ...
    assert "fix             push stalk mesh/surface/stress file fork.stl type 5 scale 0.001" in deck
    moves = re.findall(r"move/mesh mesh push linear 0\.0 (\S+) 0\.0", deck)
    v = study().sliding.speed_mm_per_s * MM
    assert [float(m) for m in moves] == [v * (-1) ** k for k in range(study().sliding.strokes)]
    assert deck.count("unfix           mvpush") == len(moves)
    # five atom types everywhere: data file, material tables (5 x 5)
    assert "5 atom types" in spec.inputs[DATA_FILE]
    assert re.search(r"coefficientFriction peratomtypepair 5 (\S+ ){24}\S+\n", deck)
    check_context({**spec.params, "files": spec.files})  # what reaches the deck is validated


def test_free_rotation_switches_to_nve_sphere_with_rolling_friction() -> None:
    deck = sliding_pushed_spec(study("sliding.sphere_rotation=free")).render()
    assert "fix             integr stalk nve/sphere" in deck
    assert "rolling_friction epsd2" in deck


def test_the_fork_pushes_from_the_first_step_and_clears_the_bumps() -> None:
    spec = sliding_pushed_spec(study())
    setup = json.loads(spec.inputs[SETUP_FILE])
    tris = fork_triangles(spec)
    assert tris.shape == (4, 3, 3) and spec.mesh_triangles["push"] == 4
    atoms = stalk_atoms(spec)
    r = atoms[:, 3] / 2
    rear, front = sorted(set(np.round(tris[:, :, 1].ravel(), 12)))
    assert rear == pytest.approx(np.min(atoms[:, 1] - r) - FORK_START_GAP_M, abs=1e-9)
    assert front - rear == pytest.approx(
        np.ptp(np.r_[atoms[:, 1] - r, atoms[:, 1] + r]) + FORK_CLEARANCE_M + FORK_START_GAP_M, abs=1e-9
    )
    bump_top = setup["plate"]["bump_height_m"]
    assert tris[:, :, 2].min() == pytest.approx(bump_top + FORK_FLOOR_CLEARANCE_M, abs=1e-9)
    # the tines reach the lowest spheres' centres (they push the stalk, not pass under it)
    assert tris[:, :, 2].min() < atoms[:, 2].min()
    assert tris[:, :, 2].max() > (atoms[:, 2] + r).max()
    # on the smooth plate the fork's lower edge is at the clearance above the plate itself
    smooth = fork_triangles(sliding_pushed_spec(study("plate.kind=smooth")))
    assert smooth[:, :, 2].min() == pytest.approx(FORK_FLOOR_CLEARANCE_M, abs=1e-9)


def test_the_rest_of_the_run_is_the_sliding_kinds() -> None:
    s = study()
    pushed, plain = sliding_pushed_spec(s), sliding_spec(s)
    for key in ("timestep_s", "strokes", "settle_steps", "sample_every", "contact_every", "load_per_atom_N"):
        assert pushed.params[key] == plain.params[key]
    a, b = json.loads(pushed.inputs[SETUP_FILE]), json.loads(plain.inputs[SETUP_FILE])
    assert a["bump_centres_m"] == b["bump_centres_m"] and a["stroke_m"] == b["stroke_m"]
    assert a["run_kind"] == "sliding_pushed" and a["pusher_speed_m_per_s"] == pytest.approx(b["speed_m_per_s"])


@pytest.mark.parametrize(
    "override, field",
    [("plate.representation=mesh", "plate.representation"), ("sliding.load_mode=displacement", "sliding.load_mode")],
)
def test_unsupported_set_ups_are_refused_in_one_line(override: str, field: str) -> None:
    with pytest.raises(StudyError, match=re.escape(field)) as info:
        sliding_pushed_spec(study(override))
    assert "\n" not in str(info.value)


def test_a_non_number_cannot_reach_the_deck() -> None:
    spec = sliding_pushed_spec(study())
    with pytest.raises(SecurityError):
        check_context({**spec.params, "strokes": [{"velocity_m_per_s": "0.2\nshell rm x", "steps": 1}]})
