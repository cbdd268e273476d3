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
    metrics = {
        "archard_mass_loss_mg": 2.0,
        "archard_volume_m3": 1e-17,
        "archard_K": study.wear.archard_K,
        "hardness_Pa": study.wear.hardness_Pa,
        "finnie_integral_N_m": 4e-13,
    }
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

    from bionic.reconcile.candidates import applicable
    from bionic.reconcile.effects import select_effects
    from bionic.reconcile.measured import parse_measured

    bending = parse_measured(pd.DataFrame({"kind": ["bending"], "bending_modulus_Pa": ["2e9"]}), u_rel=0.02)
    chosen, skipped = applicable(select_effects(None), study, bending)
    assert {e.name for e in chosen} == {"hollow_section", "hollow_modulus", "shear_compliance", "indentation"}
    assert {s["effect"] for s in skipped} == {
        "free_rotation",
        "cohesion",
        "finnie_wear",
        "bump_flattening",
        "wear_pressure_power",
        "wear_track_engagement",
        "wear_run_in",
        "wear_third_body_grit",
    }
    smooth = parse_measured(
        pd.DataFrame({"kind": ["sliding"], "plate_kind": ["smooth"], "friction_coefficient": ["0.3"]}), u_rel=0.02
    )
    chosen, skipped = applicable(select_effects(None), study, smooth)
    assert {e.name for e in chosen} == {"free_rotation", "cohesion"}
    assert any(s["effect"] == "bump_flattening" and "smooth" in s["reason"] for s in skipped)


def _grit_metrics(study: Study, transit_work_N_m: float, archard_volume_m3: float) -> dict[str, float]:
    """Metrics of a sliding_grit run made at the study's K, H (archard_mass_loss_mg consistent)."""
    steady_s = 0.035
    to_mg = study.wear.test_duration_h * 3600.0 / steady_s * study.materials.steel_density_kg_per_m3 * 1e6
    return {
        "archard_mass_loss_mg": archard_volume_m3 * to_mg,
        "archard_volume_m3": archard_volume_m3,
        "archard_K": study.wear.archard_K,
        "hardness_Pa": study.wear.hardness_Pa,
        "finnie_integral_N_m": 0.0,
        "steady_time_s": steady_s,
        "grit_transit_work_N_m": transit_work_N_m,
    }


def test_third_body_grit_switches_the_run_kind_and_is_linear_in_its_ratio(study: Study) -> None:
    """The grit effect runs sliding rows as sliding_grit; its mass loss is the two-body Archard of
    that run plus K_3/H x the grains' transit work (linear in K_3/K); a grit-free run (no grit
    metrics) is read as before."""
    grit = LIBRARY["wear_third_body_grit"]
    assert grit.run_kind("sliding") == "sliding_grit" and grit.run_kind("bending") == "bending"
    assert grit.switches_kind("sliding") and not LIBRARY["wear_pressure_power"].switches_kind("sliding")
    assert grit.exact and grit.neutral_coordinate(study) is None  # the grit-free base is not on its curve
    assert grit.fit_range(study) == (1.0, 30.0)  # K_3 >= K: a hard grain cuts at least as the stalk (prior)
    card = grit.card(study)
    assert card["run_kind"] == {"sliding": "sliding_grit"} and "sliding_grit run per condition" in card["engine_cost"]
    metrics = _grit_metrics(study, transit_work_N_m=1.5e-3, archard_volume_m3=2e-17)
    two_body = predict_response(
        "mass_loss_mg", {k: v for k, v in metrics.items() if k != "grit_transit_work_N_m"}, study, "sliding"
    )
    assert two_body == pytest.approx(metrics["archard_mass_loss_mg"], rel=1e-12)
    steady_to_mg = metrics["archard_mass_loss_mg"] / metrics["archard_volume_m3"]
    k_h = study.wear.archard_K / study.wear.hardness_Pa
    for ratio in (0.0, 1.0, 6.4):
        expected = two_body + ratio * k_h * 1.5e-3 * steady_to_mg
        assert predict_response("mass_loss_mg", metrics, grit.apply(study, ratio), "sliding_grit") == pytest.approx(
            expected, rel=1e-12
        )
    # K is a scale: the whole prediction is proportional to it
    doubled = grit.apply(study, 6.4).with_values({"wear.archard_K": 2 * study.wear.archard_K})
    assert predict_response("mass_loss_mg", metrics, doubled, "sliding_grit") == pytest.approx(
        2 * predict_response("mass_loss_mg", metrics, grit.apply(study, 6.4), "sliding_grit"), rel=1e-12
    )


def test_engine_study_keeps_only_engine_values_and_run_kinds_compose(study: Study) -> None:
    """The runs of a reconciled model need only the adopted effects' engine values (post values are
    how a run is read): a post-processing effect reuses the base run; kind switches compose."""
    from bionic.reconcile.simulate import engine_study, run_kind_of

    pressure, rot = LIBRARY["wear_pressure_power"], LIBRARY["free_rotation"]
    assert engine_study(study, [(pressure, 0.6)]) == study
    rotated = engine_study(study, [(pressure, 0.6), (rot, 0.1)])
    assert rotated.sliding.sphere_rotation == "free" and rotated.wear.mechanisms == study.wear.mechanisms
    kind_of = run_kind_of([pressure, LIBRARY["wear_third_body_grit"]])
    assert kind_of("sliding") == "sliding_grit" and kind_of("bending") == "bending"
    assert run_kind_of([])("sliding") == "sliding"


def test_separating_condition_names_a_switch_off_measurement() -> None:
    import pandas as pd

    from bionic.reconcile.stats import separating_condition

    words = separating_condition(
        LIBRARY["wear_third_body_grit"],
        LIBRARY["wear_pressure_power"],
        pd.DataFrame({"plate_kind": ["smooth", "bumped"]}),
        ["mass_loss_mg"],
    )
    assert "grit-free (washed) stalks" in words and "switches wear_third_body_grit off" in words
