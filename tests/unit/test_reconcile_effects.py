"""The effect library: every effect is a complete, valid extension of the study, and the
post-processing effects and responses compute what they say (no engine)."""

from __future__ import annotations

import math

import pytest

from bionic.errors import StudyError
from bionic.geometry.stalk import second_moment_m4
from bionic.reconcile.effects import LIBRARY, select_effects
from bionic.reconcile.measured import RESPONSES
from bionic.reconcile.simulate import predict_response, row_study
from bionic.study import Study, load_study


@pytest.fixture(scope="module")
def study() -> Study:
    return load_study(None, profile="quick")


@pytest.mark.parametrize("name", list(LIBRARY))
def test_effect_is_complete_and_applies(study: Study, name: str) -> None:
    effect = LIBRARY[name]
    assert effect.title and effect.description.endswith(".") and effect.parameter and effect.unit and effect.how
    assert set(effect.responses) <= set(RESPONSES)
    assert {RESPONSES[r].kind for r in effect.responses} <= set(effect.kinds)
    lo, hi = effect.prior(study)
    assert lo < hi
    flo, fhi = effect.fit_range(study)
    assert lo <= flo < fhi <= hi
    theta = 0.5 * (flo + fhi)
    changed = effect.apply(study, theta)
    values = {**effect.engine(theta, study), **effect.post(theta, study)}
    assert values, "an effect must change the study"
    for path, value in values.items():
        assert changed.get(path) == value
    # the words a user reads: title, parameter, value +- uncertainty, unit
    text = effect.describe(theta, 0.05 * theta if theta else 0.01)
    assert text.startswith(effect.title + ": " + effect.parameter) and "±" in text


def test_describe_format() -> None:
    assert LIBRARY["hollow_section"].describe(0.45, 0.05) == "hollow cross-section: wall thickness 0.45 ± 0.05 mm"


def test_at_least_four_effects_and_selection() -> None:
    assert len(LIBRARY) >= 4
    assert [e.name for e in select_effects(["shear_compliance"])] == ["shear_compliance"]
    with pytest.raises(StudyError, match="unknown effect"):
        select_effects(["magic"])


def _bending_metrics(stiffness: float, crosshead: float) -> dict[str, float]:
    return {"stiffness_N_per_m": stiffness, "crosshead_stiffness_N_per_m": crosshead}


def test_hollow_modulus_is_the_moment_of_inertia_correction(study: Study) -> None:
    """Referring the solid model's modulus to the tube's I multiplies it by I_solid / I_hollow:
    w = 0.915 mm on d = 5 mm turns 1.814 GPa into the paper's 2.164 GPa (within 0.2 %)."""
    row = row_study(study, {"stalk_diameter_mm": 5.0, "span_mm": 70.0})
    span = 0.07
    i_solid = second_moment_m4(row.stalk, "solid")
    k = 1.814e9 * 48 * i_solid / span**3  # a stiffness that gives 1.814 GPa on the solid I
    metrics = _bending_metrics(k, 0.5 * k)
    assert predict_response("bending_modulus_Pa", metrics, row) == pytest.approx(1.814e9, rel=1e-12)
    hollow = LIBRARY["hollow_modulus"].apply(row, 0.915)
    assert predict_response("bending_modulus_Pa", metrics, hollow) == pytest.approx(2.164e9, rel=2e-3)
    assert LIBRARY["hollow_modulus"].exact


def test_indentation_reads_the_crosshead_stiffness(study: Study) -> None:
    row = row_study(study, {"span_mm": 50.0})
    metrics = _bending_metrics(1000.0, 800.0)
    assert predict_response("bending_stiffness_N_per_m", metrics, row) == 1000.0
    assert predict_response("bending_stiffness_N_per_m", metrics, LIBRARY["indentation"].apply(row, 1e8)) == 800.0


def test_finnie_weight_adds_linearly_to_the_mass_loss(study: Study) -> None:
    metrics = {"archard_mass_loss_mg": 2.0, "archard_volume_m3": 1e-17, "archard_K": study.wear.archard_K,
               "hardness_Pa": study.wear.hardness_Pa, "finnie_integral_N_m": 4e-13}
    assert predict_response("mass_loss_mg", metrics, study) == pytest.approx(2.0)
    w = 1e9
    k_h = study.wear.archard_K / study.wear.hardness_Pa
    expected = 2.0 * (1e-17 + w * k_h * 4e-13) / 1e-17
    assert predict_response("mass_loss_mg", metrics, LIBRARY["finnie_wear"].apply(study, w)) == pytest.approx(expected)


def test_row_conditions_set_the_study(study: Study) -> None:
    row = row_study(study, {"stalk_diameter_mm": 6.0, "span_mm": 40.0})
    assert row.stalk.outer_diameter_mm == 6.0 and row.stalk.bond.radius_mm == 3.0 and row.bending.span_mm == 40.0
    assert math.isclose(LIBRARY["hollow_section"].coordinate(3.0, row), 1.0)


def test_applicable_effects_follow_the_measured_kinds_and_plates(study: Study) -> None:
    import pandas as pd

    from bionic.reconcile.effects import select_effects
    from bionic.reconcile.measured import parse_measured
    from bionic.reconcile.workflow import applicable

    bending = parse_measured(pd.DataFrame({"kind": ["bending"], "bending_modulus_Pa": ["2e9"]}), u_rel=0.02)
    chosen, skipped = applicable(select_effects(None), study, bending)
    assert {e.name for e in chosen} == {"hollow_section", "hollow_modulus", "shear_compliance", "indentation"}
    assert {s["effect"] for s in skipped} == {"free_rotation", "cohesion", "finnie_wear", "bump_flattening",
                                             "wear_pressure_power", "wear_track_engagement"}
    smooth = parse_measured(pd.DataFrame({"kind": ["sliding"], "plate_kind": ["smooth"], "friction_coefficient": ["0.3"]}),
                            u_rel=0.02)
    chosen, skipped = applicable(select_effects(None), study, smooth)
    assert {e.name for e in chosen} == {"free_rotation", "cohesion"}
    assert any(s["effect"] == "bump_flattening" and "smooth" in s["reason"] for s in skipped)
