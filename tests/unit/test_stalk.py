"""The bonded-sphere stalk: derivation of the spring constants, geometry, mass, timestep, data file."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.sparse.linalg import spsolve

import bionic.geometry.stalk as stalk_mod
from bionic.errors import StudyError
from bionic.geometry.stalk import (
    build_stalk,
    equivalent_modulus_Pa,
    second_moment_m4,
    timestep_for,
    truss_springs,
)
from bionic.geometry.stalk_data import ExtraAtom, stalk_data_file
from bionic.study import load_study

LAYOUTS = [
    [],
    ["stalk.core_strand=true"],
    ["stalk.strands=4"],
    ["stalk.strands=6", "stalk.core_strand=true"],
    ["stalk.section=hollow"],
    ["stalk.bond.tangential_stiffness_N_per_m3=2.0e11"],
]


def stalk_of(*overrides: str):
    """The truss's own tests name the representation, so they test the truss whatever the default
    is (docs/round-stalk.md section 8: with rigid slices as the default, 22 of them failed)."""
    return load_study(None, overrides=["stalk.representation=truss", *overrides]).stalk


def three_point_stiffness(model, span_m: float) -> float:
    """Linear static three-point bending of the spring network: load on the midspan slice's top
    node, the support slices' bottom nodes held in z (and y); stiffness = F / axis deflection."""
    k = model.stiffness_matrix().tocsr()
    xs = model.slice_positions_m()
    z = model.positions_m[:, 2]
    left, right, mid = (int(np.argmin(abs(xs - x))) for x in (-span_m / 2, span_m / 2, 0.0))
    fixed = []
    for s in (left, right):
        atoms = model.atoms_of_slice(s)
        bottom = atoms[np.isclose(z[atoms], z[atoms].min())]
        fixed += [3 * i + 2 for i in bottom] + [3 * i + 1 for i in bottom]
    mid_atoms = model.atoms_of_slice(mid)
    fixed.append(3 * mid_atoms[0])  # no rigid motion along x
    free = np.setdiff1d(np.arange(3 * model.n_atoms), sorted(set(fixed)))
    force = np.zeros(3 * model.n_atoms)
    top = mid_atoms[np.isclose(z[mid_atoms], z[mid_atoms].max())]
    force[3 * top + 2] = -1.0 / len(top)
    u = np.zeros(3 * model.n_atoms)
    u[free] = spsolve(k[free][:, free].tocsc(), force[free])
    sup = 0.5 * (u[3 * model.atoms_of_slice(left) + 2].mean() + u[3 * model.atoms_of_slice(right) + 2].mean())
    deflection = sup - u[3 * mid_atoms + 2].mean()
    return 1.0 / deflection, xs[right] - xs[left]


@pytest.mark.parametrize("overrides", LAYOUTS, ids=lambda o: ",".join(o) or "default")
def test_truss_reaches_the_bond_targets(overrides):
    springs = truss_springs(stalk_of(*overrides))
    assert springs.EI_ratio == pytest.approx(1.0, rel=1e-9)
    assert springs.GA_ratio == pytest.approx(1.0, rel=1e-9)
    assert springs.k_axial_N_per_m > 0 and springs.k_diagonal_N_per_m > 0


def test_targets_are_those_of_the_parallel_bonded_chain():
    st = stalk_of()
    springs = truss_springs(st)
    a, r_b = 1.0e-3, 2.5e-3
    assert springs.EI_target_N_m2 == pytest.approx(
        2.592e12 * math.pi * r_b**4 / 4 * a, rel=2e-10
    )  # constants kept to 10 digits (machine_independent)
    assert springs.EA_target_N == pytest.approx(
        2.592e12 * math.pi * r_b**2 * a, rel=2e-10
    )  # constants kept to 10 digits (machine_independent)
    assert springs.GA_target_N == pytest.approx(
        2.5e12 * math.pi * r_b**2 * a, rel=2e-10
    )  # constants kept to 10 digits (machine_independent)


def test_rigid_section_limit_is_the_closed_form(monkeypatch):
    """With (nearly) rigid in-section springs the homogenised constants equal the closed-form
    rigid-section derivation (module docstring) to 0.1 %."""
    monkeypatch.setattr(stalk_mod, "SECTION_STIFFNESS_FACTOR", 1.0e4)
    for overrides in ([], ["stalk.strands=5"], ["stalk.strands=6"]):  # the closed form has no core
        springs = truss_springs(stalk_of(*overrides))
        rigid = springs.rigid_section
        assert springs.k_axial_N_per_m == pytest.approx(rigid["k_axial_N_per_m"], rel=1e-3)
        assert springs.k_diagonal_N_per_m == pytest.approx(rigid["k_diagonal_N_per_m"], rel=1e-3)


def test_closed_form_by_hand_for_three_strands(monkeypatch):
    """n = 3, rigid section: GA = a k_d 3 c^2 / l^2 and EI = a [k_ax 3 r^2 / 2 + k_d (a/l)^2 3 r_m^2]."""
    monkeypatch.setattr(stalk_mod, "SECTION_STIFFNESS_FACTOR", 1.0e5)
    springs = truss_springs(stalk_of())
    a, r = 1.0e-3, 1.5e-3
    c = 2 * r * math.sin(math.pi / 3)
    length = math.hypot(a, c)
    k_d = springs.GA_target_N * length**2 / (a * 3 * c**2)
    k_ax = (springs.EI_target_N_m2 / a - k_d * (a / length) ** 2 * 3 * (r * 0.5) ** 2) / (3 * r**2 / 2)
    assert springs.k_diagonal_N_per_m == pytest.approx(k_d, rel=1e-3)
    assert springs.k_axial_N_per_m == pytest.approx(k_ax, rel=1e-3)


@pytest.mark.parametrize("overrides", LAYOUTS, ids=lambda o: ",".join(o) or "default")
def test_finite_truss_bends_like_the_derivation(overrides):
    """Static three-point bending of the built network: F/S = 1 / (L^3/48EI + L/4GA) within 0.5 %."""
    model = build_stalk(stalk_of(*overrides), 0.1)
    springs = model.springs
    stiffness, span = three_point_stiffness(model, 0.07)
    predicted = 1.0 / (span**3 / (48 * springs.EI_target_N_m2) + span / (4 * springs.GA_target_N))
    assert stiffness == pytest.approx(predicted, rel=5e-3)


def test_axial_stiffness_reported_when_not_matchable():
    springs = truss_springs(stalk_of())
    assert not springs.EA_matched
    assert springs.EA_ratio > 1.2
    assert springs.notes and "axial stiffness not matched" in springs.notes[0]


def test_axial_stiffness_matched_with_core_and_outer_strands_far_out():
    springs = truss_springs(
        stalk_of("stalk.core_strand=true", "stalk.sphere_diameter_mm=1.0", "stalk.slice_spacing_mm=0.5")
    )
    assert springs.EA_matched
    assert springs.EA_ratio == pytest.approx(1.0, rel=1e-9)
    assert springs.k_core_N_per_m > 0 and not springs.notes


def test_hollow_bond_uses_the_annulus():
    solid, hollow = truss_springs(stalk_of()), truss_springs(stalk_of("stalk.section=hollow"))
    ratio = second_moment_m4(stalk_of(), "hollow") / second_moment_m4(stalk_of(), "solid")
    assert hollow.EI_target_N_m2 / solid.EI_target_N_m2 == pytest.approx(
        ratio, rel=2e-10
    )  # constants kept to 10 digits (machine_independent)
    # the default wall makes I_hollow / I_solid the paper's 1.814 / 2.164
    assert ratio == pytest.approx(1.814 / 2.164, rel=2e-3)


def test_equivalent_modulus_formula_and_the_paper_numbers():
    st = stalk_of()
    k_n, a, r_b, d = 2.592e12, 1.0e-3, 2.5e-3, 5.0e-3
    assert equivalent_modulus_Pa(st) == pytest.approx(k_n * a * (2 * r_b / d) ** 4, rel=1e-12)


@pytest.mark.parametrize("overrides", [[], ["stalk.section=hollow"], ["stalk.core_strand=true"]])
def test_mass_equals_real_mass_per_length(overrides):
    st = stalk_of(*overrides)
    model = build_stalk(st, 0.05)
    d, w = st.outer_diameter_mm * 1e-3, st.wall_thickness_mm * 1e-3
    area = math.pi / 4 * (d**2 - ((d - 2 * w) ** 2 if st.section == "hollow" else 0.0))
    assert model.length_m == pytest.approx(0.05)
    assert model.mass_kg() == pytest.approx(st.density_kg_per_m3 * area * 0.05, rel=1e-12)


def test_geometry_layout():
    st = stalk_of()
    model = build_stalk(st, 0.1)
    assert model.n_slices == 100 and model.n_atoms == 300
    assert model.positions_m[:, 0].min() == pytest.approx(-0.0495)
    assert model.positions_m[:, 0].max() == pytest.approx(0.0495)
    radius = np.hypot(model.positions_m[:, 1], model.positions_m[:, 2]) + model.diameters_m / 2
    assert radius == pytest.approx(np.full(model.n_atoms, 2.5e-3))  # tangent to the outer diameter
    # rests on a flat side: the two lowest strands are symmetric about y = 0
    first = model.atoms_of_slice(0)
    z = model.positions_m[first, 2]
    low = first[np.isclose(z, z.min())]
    assert len(low) == 2 and model.positions_m[low, 1].sum() == pytest.approx(0.0, abs=1e-15)
    lengths = np.linalg.norm(model.positions_m[model.bonds[:, 2]] - model.positions_m[model.bonds[:, 1]], axis=1)
    rest = np.array([model.bond_coeffs[t - 1][1] for t in model.bonds[:, 0]])
    assert lengths == pytest.approx(rest, rel=2e-9)  # stress-free start (coordinates kept to 1 pm)
    assert model.max_bond_length_m() == pytest.approx(float(lengths.max()))
    assert set(model.strand_of_atom) == {1, 2, 3}


@pytest.mark.parametrize(
    "overrides",
    [
        [],
        ["stalk.strands=4"],
        ["stalk.strands=5"],
        ["stalk.core_strand=true"],
        ["stalk.strands=6", "stalk.core_strand=true"],
    ],
)
def test_truss_is_rigid(overrides):
    """Only the six rigid-body modes have zero stiffness (no mechanism)."""
    model = build_stalk(stalk_of(*overrides), 0.006)
    k = model.stiffness_matrix().toarray()
    eig = np.linalg.eigvalsh(k)
    assert int(np.sum(eig < 1e-8 * eig.max())) == 6


def test_stable_timestep_is_conservative_but_not_too_much():
    for overrides in ([], ["stalk.core_strand=true"], ["stalk.section=hollow"]):
        model = build_stalk(stalk_of(*overrides), 0.03)
        exact = 2.0 / model.max_frequency_rad_per_s()
        assert 0.5 * exact < model.stable_timestep_s() <= exact


def test_timestep_choice_and_explicit_limit():
    model = build_stalk(stalk_of(), 0.03)
    limit = model.stable_timestep_s()
    assert timestep_for(model, 0.5) == pytest.approx(0.5 * limit)
    assert timestep_for(model, 0.5, 0.9 * limit) == pytest.approx(0.9 * limit)
    with pytest.raises(StudyError, match=r"engine\.timestep_s = .*stable limit"):
        timestep_for(model, 0.5, 1.1 * limit)


def test_transformations_keep_the_shape():
    model = build_stalk(stalk_of(), 0.02)

    def lengths(m):
        return np.linalg.norm(m.positions_m[m.bonds[:, 2]] - m.positions_m[m.bonds[:, 1]], axis=1)

    moved = model.translated((0.01, 0.0, 0.002)).rotated_about_axis(0.3)
    assert lengths(moved) == pytest.approx(lengths(model), rel=1e-12)
    assert moved.axis_origin_m == pytest.approx((0.01, 0.0, 0.002))
    assert np.hypot(moved.positions_m[:, 1], moved.positions_m[:, 2] - 0.002) == pytest.approx(
        np.hypot(model.positions_m[:, 1], model.positions_m[:, 2])
    )
    along_y = model.rotated_z(math.pi / 2)
    assert along_y.axis_direction == pytest.approx((0.0, 1.0, 0.0), abs=1e-15)
    assert np.ptp(along_y.positions_m[:, 1]) == pytest.approx(np.ptp(model.positions_m[:, 0]))
    assert lengths(along_y) == pytest.approx(lengths(model), rel=1e-12)


def test_seeded_placement_differs_and_keeps_the_model():
    model = build_stalk(stalk_of(), 0.02)
    assert model.placed(0) is model
    a, b, a2 = model.placed(1, turn=True), model.placed(2, turn=True), model.placed(1, turn=True)
    assert not np.allclose(a.positions_m, b.positions_m)
    assert np.array_equal(a.positions_m, a2.positions_m)
    shift = a.slice_positions_m() - model.slice_positions_m()
    assert np.ptp(shift) < 1e-15 and abs(shift[0]) <= 0.5e-3
    assert np.array_equal(a.bonds, model.bonds) and a.bond_coeffs == model.bond_coeffs
    assert a.mass_kg() == model.mass_kg()


def test_data_file_round_trip():
    model = build_stalk(stalk_of(), 0.01)
    extra = [ExtraAtom(2, 2, (0.0, 0.0, -0.005), 0.01, 7850.0)]
    box = (-0.02, 0.02, -0.02, 0.02, -0.02, 0.02)
    text = stalk_data_file(model, box, n_atom_types=2, extra_atoms=extra)
    lines = text.splitlines()
    assert f"{model.n_atoms + 1} atoms" in lines and f"{len(model.bonds)} bonds" in lines
    assert f"{len(model.bond_coeffs)} bond types" in lines and "2 atom types" in lines
    atoms = lines[lines.index("Atoms") + 2 : lines.index("Bonds") - 1]
    assert len(atoms) == model.n_atoms + 1 and all(len(line.split()) == 8 for line in atoms)
    first = atoms[0].split()
    assert int(first[1]) == 1 and int(first[7]) == 1
    assert float(first[5]) == model.diameters_m[0] and float(first[6]) == model.densities_kg_per_m3[0]
    assert atoms[-1].split()[1] == "2" and atoms[-1].split()[7] == "2"
    bonds = np.array([line.split() for line in lines[lines.index("Bonds") + 2 :]], dtype=int)
    assert len(bonds) == len(model.bonds)
    assert bonds[:, 2:].min() == 1 and bonds[:, 2:].max() <= model.n_atoms
    coeffs = lines[lines.index("Bond Coeffs") + 2 : lines.index("Atoms") - 1]
    assert [float(c.split()[1]) for c in coeffs] == [k for k, _ in model.bond_coeffs]


def test_data_file_refuses_atoms_outside_the_box_and_bad_types():
    model = build_stalk(stalk_of(), 0.01)
    with pytest.raises(ValueError, match="outside the box"):
        stalk_data_file(model, (-0.001, 0.001, -0.02, 0.02, -0.02, 0.02), n_atom_types=1)
    with pytest.raises(ValueError, match="atom types"):
        stalk_data_file(model, (-0.02, 0.02) * 3, n_atom_types=1, stalk_type=2)


def test_bad_discretisation_is_a_clear_error():
    with pytest.raises(StudyError, match=r"stalk\.slice_spacing_mm = 2\.0: must be below sphere_diameter_mm"):
        build_stalk(stalk_of("stalk.slice_spacing_mm=2.0"), 0.05)
    with pytest.raises(StudyError, match=r"stalk\.slice_spacing_mm"):
        build_stalk(stalk_of("stalk.slice_spacing_mm=1.5", "stalk.sphere_diameter_mm=2.0"), 0.003)
    with pytest.raises(StudyError, match=r"stalk\.bond\.tangential_stiffness_N_per_m3"):
        truss_springs(stalk_of("stalk.bond.tangential_stiffness_N_per_m3=1.0e15"))
