"""Study files: defaults, profiles, overrides and one-line validation errors."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from bionic.errors import StudyError
from bionic.study import PROFILES, load_study, study_to_yaml
from bionic.study.model import validate_study


def test_builtin_default_is_the_paper_setup() -> None:
    study = load_study()
    assert study.profile == "standard"
    assert study.bending.target_modulus_Pa == pytest.approx(1.814e9)
    assert study.bending.measured_modulus_Pa == pytest.approx(2.164e9)
    assert study.stalk.bond.normal_stiffness_N_per_m3 == pytest.approx(2.592e12)
    assert study.materials.stalk_steel_friction == pytest.approx(0.3153)
    assert study.materials.stalk_steel_rolling_friction == pytest.approx(0.21)
    assert (study.plate.length_mm, study.plate.width_mm) == (100.0, 33.3)
    assert study.wear.hardness_Pa == pytest.approx(165 * 9.80665e6)


def test_wall_thickness_default_reproduces_the_papers_inertia_correction() -> None:
    """I_hollow / I_solid = 1 - (1 - 2w/d)^4 must equal 1.814 / 2.164 (paper 2.2) within 0.5 %."""
    s = load_study().stalk
    ratio = 1 - (1 - 2 * s.wall_thickness_mm / s.outer_diameter_mm) ** 4
    assert ratio == pytest.approx(1.814 / 2.164, rel=5e-3)


@pytest.mark.parametrize("profile", PROFILES)
def test_profiles_resolve_and_change_no_physics(profile: str) -> None:
    base, other = load_study(profile="standard"), load_study(profile=profile)
    for section in ("stalk", "materials", "plate", "wear"):
        assert getattr(base, section) == getattr(other, section), section
    assert other.profile == profile


def test_file_then_override_precedence(tmp_path: Path) -> None:
    path = tmp_path / "s.yaml"
    path.write_text("name: mine\nplate:\n  bump_diameter_mm: 2.5\nsliding:\n  strokes: 6\n")
    study = load_study(path, profile="quick", overrides=["plate.bump_diameter_mm=3.5"])
    assert study.name == "mine"
    assert study.plate.bump_diameter_mm == 3.5  # --set beats the file
    assert study.sliding.strokes == 6  # the file beats the profile preset


def test_override_into_a_list_of_factors() -> None:
    study = load_study(overrides=["design.factors.1.high=2.5"])
    assert study.design.factors[1].high == 2.5


def test_yaml_round_trip_of_the_commented_template(tmp_path: Path) -> None:
    study = load_study(profile="quick")
    text = study_to_yaml(study, comments=True)
    assert "(paper 3.1)" in text and "(assumption)" in text
    assert validate_study(yaml.safe_load(text)) == study


def test_yaml_round_trip_keeps_a_long_string_inside_a_list_of_sections() -> None:
    """A string longer than YAML's default 80-column wrap, in a list item (`sensitivity.inputs`),
    comes back whole: the writer puts every scalar on one line."""
    long_why = "a range argued at length, " + " ".join(f"reason-{i}" for i in range(40))
    study = load_study(overrides=[f"sensitivity.inputs.0.why={long_why}"])
    assert len(long_why) > 200 and study.sensitivity.inputs[0].why == long_why
    text = study_to_yaml(study, comments=True)
    assert validate_study(yaml.safe_load(text)) == study


@pytest.mark.parametrize(
    ("overrides", "expected"),
    [
        (["stalk.outer_diameter_mm=-5"], "stalk.outer_diameter_mm = -5: must be greater than 0"),
        (["stalk.diamter_mm=3"], "unknown field 'stalk.diamter_mm' (allowed here: outer_diameter_mm"),
        (["stalk.strands=abc"], "stalk.strands = 'abc': must be a valid integer"),
        (
            ["plate.spacing_mode=pitch", "plate.bump_spacing_mm=1"],
            "plate.bump_spacing_mm = 1.0: with spacing_mode 'pitch' it must be at least bump_diameter_mm",
        ),
        (["bending.span_mm=120"], "bending.span_mm = 120.0: must be shorter than sample_length_mm (100.0)"),
        (["name=../../etc"], "name = '../../etc': must match"),
        (["materials.stalk_steel_friction=.nan"], "materials.stalk_steel_friction = nan: must be a finite number"),
        (["design.factors.0.low=9"], "design.factors.0.low = 9.0: must be below high (4.0)"),
        (["design.factors.7.low=1"], "design.factors.7: index must be 0..1"),
        (["engine.np=0"], "engine.np = 0: must be greater than or equal to 1"),
        (["sliding.load_N"], "expected dotted.key=value"),
    ],
)
def test_bad_input_gives_one_line_naming_field_value_and_range(overrides: list[str], expected: str) -> None:
    with pytest.raises(StudyError) as info:
        load_study(overrides=overrides)
    message = str(info.value)
    assert expected in message
    assert "\n" not in message


def test_unknown_profile_and_bad_files(tmp_path: Path) -> None:
    with pytest.raises(StudyError, match="allowed profiles are quick, standard, paper"):
        load_study(profile="fast")
    bad = tmp_path / "bad.yaml"
    bad.write_text("stalk: [1, 2\n")
    with pytest.raises(StudyError, match="not valid YAML"):
        load_study(bad)
    listy = tmp_path / "list.yaml"
    listy.write_text("- 1\n- 2\n")
    with pytest.raises(StudyError, match="top level must be a mapping"):
        load_study(listy)
    with pytest.raises(StudyError, match="cannot read"):
        load_study(tmp_path / "missing.yaml")


def test_with_values_validates_the_copy() -> None:
    study = load_study()
    point = study.with_values({"plate.bump_diameter_mm": 2.5, "plate.bump_spacing_mm": 1.5})
    assert (point.plate.bump_diameter_mm, point.plate.bump_spacing_mm) == (2.5, 1.5)
    assert study.plate.bump_diameter_mm == 3.0  # the original is untouched
    with pytest.raises(StudyError, match="plate.bump_diameter_mm"):
        study.with_values({"plate.bump_diameter_mm": -1.0})
