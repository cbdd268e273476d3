"""The calibration workflow without the engine: design, pre-checks, identifiability, using a calibration."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from bionic import rsm
from bionic.calibration import CALIBRATION_JSON, apply_calibration, carried_stiffness, load_calibration
from bionic.errors import DataError, StudyError
from bionic.files import write_json
from bionic.geometry.stalk import truss_springs
from bionic.study import load_study
from bionic.workflows.calibrate import (
    KN,
    KT,
    check_target_reachable,
    design_region,
    factor_effects,
    identifiability,
    plan_calibration,
    shear_share,
)


def test_default_design_is_the_papers_13_run_ccd():
    table = plan_calibration(load_study(None))
    assert len(table) == 13
    assert table["point_type"].value_counts().to_dict() == {"factorial": 4, "axial": 4, "center": 5}
    assert list(table["seed"]) == list(range(1, 14))  # every run, centre replicates included, has its own seed
    assert table[KN].min() > 0 and table[KT].min() > 0
    centre = table[table["point_type"] == "center"]
    assert np.allclose(centre[KN], 2.5e12) and np.allclose(centre[KT], 2.5e12)
    assert table[KN].max() == pytest.approx(2.5e12 + 1.5e12 * 2**0.5)  # rotatable alpha


def test_quick_profile_has_fewer_centre_points():
    assert len(plan_calibration(load_study(None, profile="quick"))) == 11


def test_negative_axial_points_are_refused():
    study = load_study(None, overrides=["calibration.normal_stiffness_range_N_per_m3=[1.0e11, 4.0e12]"])
    with pytest.raises(StudyError, match=r"^calibration\.normal_stiffness_range_N_per_m3: .*must stay positive"):
        plan_calibration(study)


def test_unreachable_target_is_refused_before_any_run():
    study = load_study(None, overrides=["bending.target_modulus_Pa=9.0e9"])
    with pytest.raises(StudyError, match=r"^bending\.target_modulus_Pa = 9e\+09: outside what the design range"):
        check_target_reachable(study, plan_calibration(study))
    check_target_reachable(load_study(None), plan_calibration(load_study(None)))


def synthetic_results(study) -> tuple[pd.DataFrame, dict]:
    """E_eq of the ideal truss in three-point bending at the design points, with 0.1 % scatter."""
    table = plan_calibration(study)
    rng = np.random.default_rng(3)
    span = study.bending.span_mm * 1e-3
    values = []
    for _, row in table.iterrows():
        point = study.with_values(
            {"stalk.bond.normal_stiffness_N_per_m3": row[KN], "stalk.bond.tangential_stiffness_N_per_m3": row[KT]}
        )
        springs = truss_springs(point.stalk)
        k = 1 / (span**3 / (48 * springs.EI_target_N_m2) + span / (4 * springs.GA_target_N))
        values.append(k * span**3 / (48 * np.pi * 0.005**4 / 64) * (1 + 1e-3 * rng.standard_normal()))
    table["E_eq_Pa"] = values
    return table, design_region(table)


def test_tangential_stiffness_is_not_identifiable_by_bending():
    study = load_study(None)
    table, region = synthetic_results(study)
    surface = rsm.fit_response_surface(
        table, [KN, KT], "E_eq_Pa", "quadratic", ranges={KN: (1e12, 4e12), KT: (1e12, 4e12)}, region=region
    )
    effects = factor_effects(surface, region, {KN: 2.5e12, KT: 2.5e12})
    assert effects[KN]["effect_percent"] > 100
    assert effects[KT]["effect_percent"] < 5
    verdict = identifiability(effects, shear_share(study))
    assert verdict[KN] and not verdict[KT]
    assert "cannot identify the tangential stiffness" in verdict["statement"]
    assert 0.001 < shear_share(study) < 0.01  # a few tenths of a percent at span 70 mm


def test_short_span_makes_shear_visible():
    long, short = load_study(None), load_study(None, overrides=["bending.span_mm=15"])
    assert shear_share(short) > 10 * shear_share(long)


def write_calibration(folder, study, k_n: float, k_t: float) -> None:
    point = study.with_values(
        {"stalk.bond.normal_stiffness_N_per_m3": k_n, "stalk.bond.tangential_stiffness_N_per_m3": k_t}
    )
    write_json(
        {
            "normal_stiffness_N_per_m3": k_n,
            "tangential_stiffness_N_per_m3": k_t,
            "stalk": point.stalk.model_dump(mode="json"),
            **carried_stiffness(point),
        },
        folder / CALIBRATION_JSON,
    )


def test_no_calibration_leaves_the_study_unchanged(tmp_path):
    study = load_study(None)
    assert load_calibration(tmp_path) is None
    assert apply_calibration(study, tmp_path) is study


def test_apply_calibration_same_discretisation(tmp_path):
    study = load_study(None)
    write_calibration(tmp_path, study, 1.8e12, 2.5e12)
    out = apply_calibration(study, tmp_path)
    assert out.stalk.bond.normal_stiffness_N_per_m3 == pytest.approx(1.8e12, rel=1e-12)
    assert out.stalk.bond.tangential_stiffness_N_per_m3 == pytest.approx(2.5e12, rel=1e-12)


def test_apply_calibration_keeps_EI_and_GA_for_another_slice_spacing(tmp_path):
    study = load_study(None)
    write_calibration(tmp_path, study, 1.8e12, 2.5e12)
    fine = load_study(None, overrides=["stalk.slice_spacing_mm=0.5"])
    out = apply_calibration(fine, tmp_path)
    assert out.stalk.bond.normal_stiffness_N_per_m3 == pytest.approx(3.6e12, rel=1e-12)
    a = truss_springs(apply_calibration(study, tmp_path).stalk)
    b = truss_springs(out.stalk)
    assert b.EI_truss_N_m2 == pytest.approx(a.EI_truss_N_m2, rel=1e-9)
    assert b.GA_truss_N == pytest.approx(a.GA_truss_N, rel=1e-9)


def test_apply_calibration_refuses_another_stalk(tmp_path):
    write_calibration(tmp_path, load_study(None), 1.8e12, 2.5e12)
    with pytest.raises(StudyError, match=r"^stalk\.outer_diameter_mm = 6\.0: the calibration"):
        apply_calibration(load_study(None, overrides=["stalk.outer_diameter_mm=6.0"]), tmp_path)


def test_broken_calibration_files_are_data_errors(tmp_path):
    (tmp_path / CALIBRATION_JSON).write_text("{not json", encoding="utf-8")
    with pytest.raises(DataError, match="not a readable calibration"):
        load_calibration(tmp_path)
    (tmp_path / CALIBRATION_JSON).write_text(json.dumps({"EI_N_m2": 1.0}), encoding="utf-8")
    with pytest.raises(DataError, match="missing"):
        load_calibration(tmp_path)
