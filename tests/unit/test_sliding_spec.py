"""The sliding run spec: deck rendering for every mode, timeline, placement, bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest

from bionic.errors import StudyError
from bionic.geometry.stalk import build_stalk, timestep_for, truss_springs
from bionic.kinds.sliding import (
    ARCHARD_DECK,
    CONTACTS_PAIR,
    CONTACTS_WALL,
    DATA_FILE,
    FINNIE_VTK,
    LOAD_PLATE_STL,
    SETUP_FILE,
    TIMESERIES_FILE,
    sliding_spec,
    sliding_stalk_section,
)
from bionic.study import load_study

MM = 1e-3


def study(*overrides: str):
    return load_study(None, profile="quick", overrides=list(overrides))


def setup_of(spec) -> dict:
    return json.loads(spec.inputs[SETUP_FILE])


def test_default_spec_is_fixed_spheres_on_a_plane_with_addforce() -> None:
    s = study()
    spec = sliding_spec(s)
    deck = spec.render()
    assert "primitive type 3 zplane 0.0 store_force yes" in deck
    assert "fix             load stalk addforce 0.0 0.0" in deck
    assert "mesh/surface" not in deck and "rolling_friction" not in deck and "cohesion" not in deck
    assert "fix             integr stalk nve\n" in deck
    assert set(spec.outputs) == {TIMESERIES_FILE, "contacts_atoms.dump", CONTACTS_PAIR}
    setup = setup_of(spec)
    # every bump of the swept strip is a fixed sphere of diameter D centred on the plate surface
    assert setup["n_bump_atoms"] == setup["plate"]["n_bumps"] > 0
    data = spec.inputs[DATA_FILE]
    bump_lines = [line.split() for line in data.splitlines() if len(line.split()) == 8 and line.split()[1] == "2"]
    assert len(bump_lines) == setup["n_bump_atoms"]
    assert all(float(b[4]) == 0.0 and float(b[5]) == pytest.approx(3 * MM) for b in bump_lines)


def test_load_is_shared_equally_and_the_timestep_comes_from_the_stalk() -> None:
    s = study()
    spec = sliding_spec(s)
    setup = setup_of(spec)
    p = spec.params
    assert p["load_per_atom_N"] * setup["n_stalk_atoms"] == pytest.approx(s.sliding.load_N)
    model = build_stalk(sliding_stalk_section(s), s.sliding.stalk_length_mm * MM)
    assert p["timestep_s"] == pytest.approx(timestep_for(model, s.engine.timestep_safety, s.engine.timestep_s))
    assert setup["stalk_weight_N"] == pytest.approx(model.mass_kg() * 9.81)


def test_strokes_alternate_and_are_whole_sample_windows() -> None:
    s = study("sliding.strokes=4")
    p = sliding_spec(s).params
    velocities = [st["velocity_m_per_s"] for st in p["strokes"]]
    v = s.sliding.speed_mm_per_s * MM
    assert velocities == pytest.approx([v, -v, v, -v])
    for st in p["strokes"]:
        assert st["steps"] % p["sample_every"] == 0
        assert st["steps"] * p["timestep_s"] * v == pytest.approx(s.sliding.stroke_mm * MM, rel=0.01)
    assert p["contact_every"] % p["sample_every"] == 0 and p["settle_steps"] % p["sample_every"] == 0


def test_stalk_starts_just_above_the_bump_tops_at_the_stroke_start() -> None:
    for kind, top in (("smooth", 0.0), ("bumped", 1.5 * MM)):
        spec = sliding_spec(study(f"plate.kind={kind}"))
        rows = [
            line.split()
            for line in spec.inputs[DATA_FILE].splitlines()
            if len(line.split()) == 8 and line.split()[1] == "1"
        ]
        z = np.array([float(r[4]) for r in rows])
        d = np.array([float(r[5]) for r in rows])
        y = np.array([float(r[3]) for r in rows])
        assert (z - d / 2).min() == pytest.approx(top + 1e-6, abs=1e-9)
        assert y.mean() == pytest.approx(-2 * MM, abs=1e-9)  # stroke 4 mm centred on the plate


def test_seed_moves_only_the_placement() -> None:
    s = study()
    a, b = sliding_spec(s, seed=0), sliding_spec(s, seed=3)
    assert a.inputs[DATA_FILE] != b.inputs[DATA_FILE]
    physics = {k: v for k, v in a.params.items() if k != "seed"}
    assert physics == {k: v for k, v in b.params.items() if k != "seed"}


def test_mesh_representation_reads_the_plate_stl_with_finnie_and_in_deck_archard() -> None:
    spec = sliding_spec(study("plate.representation=mesh", "plate.mesh_segments=8"))
    deck = spec.render()
    assert "mesh/surface/stress file plate.stl type 3 scale 0.001" in deck and "wear finnie" in deck
    assert "c_arch file archard_deck.txt" in deck and "mesh/vtk 1 wear_finnie.vtk" in deck
    assert spec.inputs["plate.stl"].startswith(b"solid ")
    assert spec.mesh_triangles["bot"] == setup_of(spec)["mesh_triangles"]
    assert {CONTACTS_WALL, FINNIE_VTK, ARCHARD_DECK} <= set(spec.outputs)
    assert setup_of(spec)["n_bump_atoms"] == 0


@pytest.mark.parametrize("mode", ["servo", "displacement"])
def test_load_plate_modes(mode: str) -> None:
    spec = sliding_spec(study(f"sliding.load_mode={mode}"))
    deck = spec.render()
    assert "mesh/surface/stress/servo file load_plate.stl" in deck and "addforce" not in deck
    assert ("servo/integrate stop" in deck) == (mode == "displacement")
    assert LOAD_PLATE_STL in spec.inputs and spec.mesh_triangles["top"] == 2


def test_hooks_switch_on_rotation_rolling_friction_and_cohesion() -> None:
    spec = sliding_spec(study("sliding.sphere_rotation=free", "sliding.cohesion_energy_density_J_per_m3=1000"))
    deck = spec.render()
    assert "nve/sphere" in deck
    assert "model hertz tangential history cohesion sjkr rolling_friction epsd2" in deck
    assert "coefficientRollingFriction peratomtypepair 4" in deck and "cohesionEnergyDensity" in deck
    assert "omegax" in deck and "thresh" not in deck


def test_neutral_hooks_change_nothing() -> None:
    base = sliding_spec(study())
    same = sliding_spec(
        study("wear.finnie_weight=0", "sliding.cohesion_energy_density_J_per_m3=0", "plate.bump_flattening_mm=0")
    )
    assert base.render() == same.render()


def test_stroke_that_leaves_the_plate_is_a_study_error() -> None:
    with pytest.raises(StudyError, match=r"sliding\.stroke_mm = 40\.0.*at most"):
        sliding_spec(study("sliding.stroke_mm=40"))


def test_stalk_longer_than_the_plate_is_a_study_error() -> None:
    with pytest.raises(StudyError, match=r"sliding\.stalk_length_mm = 120"):
        sliding_spec(study("sliding.stalk_length_mm=120"))


def test_too_sparse_sampling_is_a_study_error() -> None:
    with pytest.raises(StudyError, match=r"sliding\.sample_rate_Hz = 100"):
        study("sliding.sample_rate_Hz=100", "sliding.contact_sample_rate_Hz=50")


def test_sliding_stalk_is_the_same_beam_at_a_finer_spacing() -> None:
    """k_n a and k_t a are kept: EI, EA and GA targets of the re-discretised stalk are the study's."""
    s = study("stalk.slice_spacing_mm=1.0", "sliding.slice_spacing_mm=0.5")
    fine = sliding_stalk_section(s)
    assert fine.slice_spacing_mm == 0.5
    assert fine.bond.normal_stiffness_N_per_m3 == pytest.approx(2 * s.stalk.bond.normal_stiffness_N_per_m3)
    a, b = truss_springs(s.stalk), truss_springs(fine)
    for name in ("EI_target_N_m2", "EA_target_N", "GA_target_N", "EI_truss_N_m2", "GA_truss_N"):
        assert getattr(b, name) == pytest.approx(getattr(a, name), rel=1e-9), name
    assert sliding_stalk_section(study("sliding.slice_spacing_mm=null")) == study().stalk


def test_setup_carries_the_support_bins_and_the_mechanisms_only_when_selected() -> None:
    """The support bins are the study lattice's column spacing p sqrt(3)/2 on both plates (one
    contact-time definition), the continuum contact radius is half the stalk's outer diameter;
    the mechanism parameters reach the set-up (the run's identity) only when a mechanism is
    selected, so default runs keep their hash."""
    import math

    for kind in ("smooth", "bumped"):
        setup = json.loads(
            sliding_spec(load_study(None, overrides=[f"plate.kind={kind}"])).inputs["sliding_setup.json"]
        )
        assert setup["contact_bin_width_m"] == pytest.approx(4e-3 * math.sqrt(3) / 2, rel=1e-12)
        assert setup["stalk_contact_radius_m"] == pytest.approx(2.5e-3, rel=1e-12)
        assert "wear_mechanisms" not in setup
    chosen = load_study(None, overrides=["wear.mechanisms=[track_engagement]", "wear.engagement_length_mm=1.5"])
    setup = json.loads(sliding_spec(chosen).inputs["sliding_setup.json"])
    assert setup["wear_mechanisms"] == ["track_engagement"]
    assert setup["engagement_length_m"] == pytest.approx(1.5e-3)
