"""Size caps: every derived size is checked against engine.limits before it is built, with one
line naming the field, the count and the limit to raise (test_adversarial runs the same through
the CLI under a memory limit)."""

from __future__ import annotations

import time

import pytest

from bionic.errors import StudyError
from bionic.geometry.plate import plate_geometry, plate_mesh
from bionic.geometry.stalk import build_stalk
from bionic.kinds.bending import bending_spec
from bionic.study import PROFILES, load_study
from bionic.study.limits import study_sizes


@pytest.mark.parametrize("profile", PROFILES)
def test_the_shipped_profiles_are_well_within_every_limit(profile: str) -> None:
    study = load_study(None, profile=profile)
    for size in study_sizes(study):
        assert size.count <= study.get(size.limit) / 10, size


def test_the_sphere_estimate_is_the_built_count() -> None:
    for overrides in ([], ["stalk.core_strand=true", "stalk.strands=5"], ["stalk.slice_spacing_mm=0.3"]):
        study = load_study(None, overrides=overrides)
        estimate = next(s.count for s in study_sizes(study) if s.what == "stalk spheres")
        built = build_stalk(study.stalk, study.bending.sample_length_mm * 1e-3)
        assert built.n_atoms <= estimate <= built.n_atoms + built.n_atoms / built.n_slices * 2
        bonds = next(s.count for s in study_sizes(study) if s.what == "bonds")
        assert len(built.bonds) <= bonds


@pytest.mark.parametrize(
    "override, names",
    [
        (
            "stalk.slice_spacing_mm=1e-6",
            ("stalk.slice_spacing_mm = 1e-06", "3e+08 stalk spheres", "max_spheres = 200000"),
        ),
        ("sliding.stalk_length_mm=1e6", ("sliding.stalk_length_mm = 1e+06", "max_spheres")),
        ("plate.length_mm=1e9", ("plate.length_mm = 1e+09", "bump sites", "max_bumps")),
        ("plate.mesh_flat_cell_mm=1e-4", ("plate.mesh_flat_cell_mm", "max_triangles")),
        ("engine.timestep_s=1e-30", ("engine.timestep_s = 1e-30", "bending steps", "max_steps")),
        ("sliding.sample_rate_Hz=1e9", ("sliding.sample_rate_Hz = 1e+09", "force samples", "max_samples")),
        ("sliding.speed_mm_per_s=1e-9", ("sliding.speed_mm_per_s = 1e-09", "max_samples")),
        ("design.levels=9", ("design runs", "max_runs")),
    ],
)
def test_each_size_class_is_refused_before_building(override: str, names: tuple[str, ...]) -> None:
    extra = ["design.kind=full-factorial"] if override.startswith("design") else []
    paths = (
        "plate.bump_diameter_mm",
        "plate.bump_spacing_mm",
        "sliding.load_N",
        "sliding.stroke_mm",
        "stalk.density_kg_per_m3",
    )
    entries = ", ".join(f"{{name: f{i}, path: {p}, low: 1, high: 2}}" for i, p in enumerate(paths))
    factors = [f"design.factors=[{entries}]"] if override.startswith("design") else []
    started = time.perf_counter()
    with pytest.raises(StudyError) as info:
        load_study(None, overrides=[*extra, *factors, override])
    assert time.perf_counter() - started < 2.0
    message = str(info.value)
    assert "\n" not in message and len(message) < 400
    for name in names:
        assert name in message, message


def test_a_limit_raised_on_purpose_lets_the_bigger_model_through() -> None:
    with pytest.raises(StudyError, match="max_spheres"):
        load_study(None, overrides=["stalk.slice_spacing_mm=0.0004"])
    study = load_study(
        None,
        overrides=[
            "stalk.slice_spacing_mm=0.0004",
            "engine.limits.max_spheres=1000000",
            "engine.limits.max_bonds=10000000",
            "engine.limits.max_rows=1000000000",
        ],
    )
    assert study.stalk.slice_spacing_mm == 0.0004


def test_a_tiny_derived_timestep_is_refused_before_the_deck_is_rendered() -> None:
    # light spheres on stiff bonds: a stable timestep of ~1e-13 s, ~1e11 steps
    study = load_study(None, profile="quick", overrides=["stalk.density_kg_per_m3=1e-9"])
    with pytest.raises(StudyError, match="bending steps, above the limit engine.limits.max_steps"):
        bending_spec(study)


def test_the_mesh_checks_its_triangles_once_one_cap_is_known() -> None:
    study = load_study(None, overrides=["plate.bumps_in=plate"])
    geom = plate_geometry(study.plate)
    mesh = plate_mesh(geom, study.plate.mesh_segments)
    with pytest.raises(StudyError, match="mesh triangles, above the limit engine.limits.max_triangles = 1000"):
        plate_mesh(geom, study.plate.mesh_segments, max_triangles=1000)
    assert mesh.n_triangles > 1000
