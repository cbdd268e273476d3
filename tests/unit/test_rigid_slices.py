"""Rigid slices (stalk.representation = rigid_slices): springs, mass and inertia, timestep,
data and rigid-body files, decks, and the rolling law the incline kind compares with."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bionic.errors import StudyError
from bionic.geometry.stalk import (
    RING_ATOMS,
    build_stalk,
    cell_stiffness,
    mass_per_length_kg_per_m,
    rigid_slice_springs,
    section_topology,
    truss_springs,
)
from bionic.geometry.stalk_data import rigid_body_file, stalk_data_file
from bionic.kinds.bending import bending_spec
from bionic.kinds.rolling import RollingSetup, rolling_inertia, rolling_laws, rolling_spec
from bionic.study import load_study
from bionic.study.folder import study_key

RIGID = "stalk.representation=rigid_slices"
LAYOUTS = [[], ["stalk.strands=4"], ["stalk.strands=6"], ["stalk.section=hollow"]]


def stalk_of(*overrides: str):
    return load_study(None, overrides=[RIGID, *overrides]).stalk


@pytest.mark.parametrize("overrides", LAYOUTS, ids=lambda o: ",".join(o) or "default")
def test_closed_form_is_exact_for_rigid_sections(overrides):
    """The homogenised cell with (nearly) rigid in-section springs has the closed form's EI, GA, EA."""
    springs = rigid_slice_springs(stalk_of(*overrides))
    assert springs.EI_ratio == pytest.approx(1.0, rel=1e-12)
    assert springs.GA_ratio == pytest.approx(1.0, rel=1e-12)
    topology = section_topology(springs.strands, False, springs.strand_radius_m, springs.slice_spacing_m)
    stiff = 1e6 * springs.k_axial_N_per_m
    k = {"axial": springs.k_axial_N_per_m, "diagonal": springs.k_diagonal_N_per_m, "chord": stiff, "chord2": stiff}
    ei, ea, ga = cell_stiffness(topology, springs.slice_spacing_m, k)
    assert ei == pytest.approx(springs.EI_target_N_m2, rel=1e-5)
    assert ga == pytest.approx(springs.GA_target_N, rel=1e-5)
    assert ea == pytest.approx(springs.EA_truss_N, rel=1e-5)


def three_point_stiffness(model, span_m: float) -> tuple[float, float]:
    """Static three-point bending of the rigid-slice network: the support slices held in y, z at
    their centres, a unit load on the midspan slice's centre; stiffness = F / deflection."""
    k = model.rigid_stiffness_matrix()
    xs = model.slice_positions_m()
    left, right, mid = (int(np.argmin(abs(xs - x))) for x in (-span_m / 2, span_m / 2, 0.0))
    fixed = [6 * left + 1, 6 * left + 2, 6 * right + 1, 6 * right + 2, 6 * mid, 6 * mid + 3]
    free = np.setdiff1d(np.arange(6 * model.n_slices), fixed)
    force = np.zeros(6 * model.n_slices)
    force[6 * mid + 2] = -1.0
    u = np.zeros(6 * model.n_slices)
    u[free] = np.linalg.solve(k[np.ix_(free, free)], force[free])
    return -1.0 / u[6 * mid + 2], float(xs[right] - xs[left])


@pytest.mark.parametrize("overrides", LAYOUTS, ids=lambda o: ",".join(o) or "default")
def test_rigid_slices_bend_like_the_derivation(overrides):
    """F/S = 1 / (L^3/48EI + L/4GA) of the built 100 mm stalk within 0.5 %, as for the truss."""
    model = build_stalk(stalk_of(*overrides), 0.1)
    springs = model.springs
    stiffness, span = three_point_stiffness(model, 0.07)
    predicted = 1.0 / (span**3 / (48 * springs.EI_target_N_m2) + span / (4 * springs.GA_target_N))
    assert stiffness == pytest.approx(predicted, rel=5e-3)


def test_layout_mass_and_inertia():
    """One core bead of the stalk's diameter per slice plus n anchors on the truss's strand circle;
    the atoms carry the real mass; the slices have a cylinder slice's inertia."""
    st = stalk_of()
    model = build_stalk(st, 0.02)
    per = st.strands + 1 + RING_ATOMS  # bead, anchors, the mass ring
    assert model.n_atoms == per * model.n_slices
    beads = ~model.rigid.anchor_of_atom
    assert np.allclose(model.diameters_m[beads], st.outer_diameter_mm * 1e-3)
    assert np.all(model.diameters_m[~beads] < st.sphere_diameter_mm * 1e-3)
    anchors = model.strand_of_atom >= 1
    r = np.hypot(model.positions_m[anchors, 1], model.positions_m[anchors, 2])
    assert np.allclose(r, truss_springs(load_study(None).stalk).strand_radius_m)
    assert np.allclose(model.positions_m[beads, 1:], 0.0)
    # no atom reaches beyond its bead: only the beads ever touch a plate, a bump or a tool
    radial = np.hypot(model.positions_m[:, 1], model.positions_m[:, 2]) + model.diameters_m / 2
    assert np.all(radial <= st.outer_diameter_mm * 1e-3 / 2 + 1e-12)
    assert model.mass_kg() == pytest.approx(mass_per_length_kg_per_m(st) * model.length_m, rel=1e-9)
    m, radius = model.rigid.slice_mass_kg, model.rigid.contact_radius_m
    assert model.rigid.axial_inertia_kg_m2 == pytest.approx(m * radius**2 / 2, rel=1e-12)


def test_the_limits_count_every_atom_of_a_rigid_slice():
    """The study's size estimate (study.limits, refused before any deck is built) counts a rigid
    slice's atoms as the model builds them."""
    from bionic.study.limits import RIGID_SLICE_MASS_ATOMS, _spheres_per_slice

    study = load_study(None, overrides=[RIGID])
    model = build_stalk(study.stalk, 0.02)
    assert RIGID_SLICE_MASS_ATOMS == RING_ATOMS
    assert _spheres_per_slice(study) == model.n_atoms // model.n_slices


@pytest.mark.parametrize("override", ["stalk.section=solid", "stalk.section=hollow", "stalk.strands=6"])
@pytest.mark.parametrize("spacing_mm", [1.0, 0.5, 0.25])
def test_atoms_alone_carry_a_cylinder_slices_inertia(override, spacing_mm):
    """`fix rigid` without an infile takes a body's mass, centre and inertia from its atoms (each
    sphere 2/5 m r^2 about its centre plus m d^2): they must be the cylinder slice's, so the
    sliding deck can define the bodies again at every reversal.  Tolerance 1e-8 (the masses are
    kept to 10 digits)."""
    st = stalk_of(override, f"stalk.slice_spacing_mm={spacing_mm}")
    model = build_stalk(st, 0.02)
    masses, rigid = model.masses_kg(), model.rigid
    for s in (0, model.n_slices // 2):
        atoms = model.atoms_of_slice(s)
        m, pos, d = masses[atoms], model.positions_m[atoms], model.diameters_m[atoms]
        centre = (m[:, None] * pos).sum(axis=0) / m.sum()
        rel = pos - centre
        tensor = sum(
            mi * (ri @ ri * np.eye(3) - np.outer(ri, ri)) + 0.4 * mi * (di / 2) ** 2 * np.eye(3)
            for mi, ri, di in zip(m, rel, d)
        )
        assert m.sum() == pytest.approx(rigid.slice_mass_kg, rel=1e-8)
        assert centre == pytest.approx(pos[0], abs=1e-12)  # the bead's centre, on the axis
        assert tensor == pytest.approx(
            rigid.inertia_tensor_kg_m2(model.axis_direction), rel=1e-8, abs=1e-8 * tensor[0, 0]
        )
    # bonds only between neighbouring slices
    slices = model.slice_of_atom[model.bonds[:, 1:]]
    assert np.all(slices[:, 1] - slices[:, 0] == 1)
    assert not np.any(model.rigid.anchor_of_atom[model.bonds[:, 1:]] == 0)


def test_rigid_body_file_is_in_the_global_frame():
    """fix rigid's infile: one line per slice (molecule first + s), mass, centre, the inertia
    tensor with the stalk's axis wherever the stalk points (here along y)."""
    model = build_stalk(stalk_of(), 0.01).rotated_z(math.pi / 2).translated((0.0, 0.0, 0.002))
    lines = rigid_body_file(model, 7).splitlines()
    assert lines[0].startswith("#") and int(lines[1]) == model.n_slices == len(lines) - 2
    values = np.array([[float(v) for v in line.split()] for line in lines[2:]])
    assert values[:, 0].tolist() == list(range(7, 7 + model.n_slices))
    assert np.allclose(values[:, 1], model.rigid.slice_mass_kg)
    assert np.allclose(values[:, 2:5], model.slice_centres_m())
    ixx, iyy, izz, ixy, ixz, iyz = values[0, 5:]
    assert iyy == pytest.approx(model.rigid.axial_inertia_kg_m2, rel=1e-9)
    assert ixx == pytest.approx(model.rigid.transverse_inertia_kg_m2, rel=1e-9) == izz
    assert max(abs(ixy), abs(ixz), abs(iyz)) < 1e-12 * iyy


def test_stable_timestep_is_conservative_but_not_too_much():
    """The block-Gershgorin bound lies below the exact limit 2 / omega_max (6 degrees of freedom
    per slice) and within 2 % of it (tests/integration/test_rolling.py: the engine fails just
    above the exact one)."""
    for overrides in ([], ["stalk.strands=6"], ["stalk.section=hollow"]):
        model = build_stalk(stalk_of(*overrides), 0.02)
        exact = 2.0 / model.max_frequency_rad_per_s()
        assert 0.98 * exact < model.stable_timestep_s() <= exact


def test_data_file_has_a_molecule_per_slice_and_anchor_type():
    model = build_stalk(stalk_of(), 0.005)
    box = (-0.01, 0.01, -0.01, 0.01, -0.01, 0.01)
    with pytest.raises(ValueError, match="anchor_type"):
        stalk_data_file(model, box, n_atom_types=3)
    text = stalk_data_file(model, box, n_atom_types=3, stalk_molecule=4, anchor_type=3)
    atoms = text.split("Atoms\n\n")[1].split("\n\nBonds")[0].splitlines()
    rows = [line.split() for line in atoms]
    types = [int(r[1]) for r in rows]
    mols = [int(r[7]) for r in rows]
    assert types == np.where(model.rigid.anchor_of_atom, 3, 1).tolist()
    assert mols == (4 + model.slice_of_atom).tolist()


def test_representation_choice_and_study_key():
    """The default is the truss and leaves the study key as before the field existed; rigid
    slices change it; a core strand is refused with rigid slices."""
    plain = load_study(None)
    assert plain.stalk.representation == "truss"
    assert study_key(load_study(None, overrides=["stalk.representation=truss"])) == study_key(plain)
    assert study_key(load_study(None, overrides=[RIGID])) != study_key(plain)
    with pytest.raises(StudyError, match="core_strand"):
        load_study(None, overrides=[RIGID, "stalk.core_strand=true"])


def test_bending_deck_of_rigid_slices():
    study = load_study(None, overrides=[RIGID, "bending.sample_length_mm=30", "bending.span_mm=20"])
    spec = bending_spec(study)
    deck = spec.render()
    assert "fix             integr stalk rigid molecule infile rigid_bodies.txt" in deck
    assert "exclude type 1 1" in deck and "exclude type 3 3" in deck
    assert "nve" not in deck and "peratomtype 100000000.0 210000000000.0 100000000.0" in deck
    assert "rigid_bodies.txt" in spec.inputs
    truss = bending_spec(load_study(None, overrides=["bending.sample_length_mm=30", "bending.span_mm=20"]))
    assert "rigid" not in truss.render() and "rigid_slices" not in truss.params


def test_rolling_laws_by_hand():
    """theta = 10 deg, solid cylinder (I / m r^2 = 1/2): rolls at g sin / 1.5 above mu = tan / 3."""
    laws = rolling_laws(10.0, 0.5, 0.5)
    th = math.radians(10.0)
    assert laws["regime"] == "rolling"
    assert laws["expected_m_per_s2"] == pytest.approx(9.81 * math.sin(th) / 1.5)
    assert laws["critical_friction"] == pytest.approx(math.tan(th) / 3)
    slide = rolling_laws(10.0, 0.03, 0.5)
    assert slide["regime"] == "sliding"
    assert slide["expected_m_per_s2"] == pytest.approx(9.81 * (math.sin(th) - 0.03 * math.cos(th)))


def test_rolling_spec_both_representations():
    for overrides in ([RIGID], []):
        study = load_study(None, overrides=overrides)
        spec = rolling_spec(study, 0, RollingSetup(duration_s=0.001))
        deck = spec.render()
        assert "zplane 0.0" in deck and "gravity 9.81 vector 0.0 0.17364817766693033" in deck
        assert ("rigid molecule infile" in deck) == bool(overrides)
    model = build_stalk(stalk_of(), 0.02)
    mass, inertia, radius = rolling_inertia(model)
    assert inertia / (mass * radius**2) == pytest.approx(0.5)
    with pytest.raises(StudyError, match="incline"):
        RollingSetup(incline_deg=90.0)


def test_a_wall_too_thin_for_the_mass_ring_is_refused_with_the_fields_to_change():
    """A 0.25 mm hollow wall at 1 mm slices would need the mass ring's spheres to reach outside the
    bead: refused in one message that names the two fields; at 0.5 mm slices the same wall builds,
    and so does a 0.4 mm wall at 1 mm slices (refused by the first, fixed-radius split)."""
    thin = ["stalk.section=hollow", "stalk.wall_thickness_mm=0.25"]
    with pytest.raises(StudyError, match=r"slice_spacing_mm.*wall_thickness_mm"):
        build_stalk(stalk_of(*thin, "stalk.slice_spacing_mm=1.0"), 0.02)
    for wall, spacing in ((0.25, 0.5), (0.4, 1.0)):
        model = build_stalk(
            stalk_of("stalk.section=hollow", f"stalk.wall_thickness_mm={wall}", f"stalk.slice_spacing_mm={spacing}"),
            0.02,
        )
        assert model.n_atoms == (3 + 1 + RING_ATOMS) * model.n_slices
