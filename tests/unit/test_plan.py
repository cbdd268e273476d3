"""bionic plan without the engine: the separation criterion on hand-made mechanisms with known
answers, the fit's covariance on a linear model, the template's round trip through reconcile's
reader, and bad menu input as one line."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps

from bionic.errors import DataError, StudyError
from bionic.reconcile import plan_design as pdz
from bionic.reconcile import plan_models as pm
from bionic.reconcile.measured import parse_measured, read_measured
from bionic.reconcile.plan import PlannedTest, PlanResult, template_frame
from bionic.study import load_study
from bionic.study.plan import PlanTest

CRIT = pdz.Criterion(alpha=0.05, power=0.9)


def _pred(name: str, mean: list[float]) -> pdz.Prediction:
    return pdz.Prediction(name, np.array(mean, float), np.zeros((len(mean), len(mean))))


def test_criterion_distance_is_the_sum_of_the_two_normal_quantiles() -> None:
    assert CRIT.delta == pytest.approx(1.6449 + 1.2816, abs=1e-3)
    assert CRIT.power_of(CRIT.delta) == pytest.approx(0.9)


def test_two_mechanisms_need_the_replicates_the_hand_calculation_gives() -> None:
    """A and B agree on test 0 and differ by 6 mg on test 1; a balance of 3 mg per specimen:
    delta = 6 sqrt(r) / 3 = 2 sqrt(r) reaches 2.93 first at r = 3 (2.83 at r = 2): three specimens
    of test 1, none of test 0, power Phi(2 sqrt 3 - 1.645) = 0.966."""
    menu = pdz.Menu(("same", "differs"), np.array([0, 1]))
    meas = pdz.Measurement(u_rel=1e-12, balance_u=3.0)
    a, b = _pred("A", [100.0, 100.0]), _pred("B", [100.0, 106.0])
    assert pdz.separation(a, b, menu, [0, 2], meas) == pytest.approx(2 * math.sqrt(2))
    alloc = pdz.smallest_plan([a, b], menu, meas, CRIT, replicates_max=4)
    assert alloc.replicates == (0, 3)
    assert alloc.separated
    assert CRIT.power_of(alloc.deltas[(0, 1)]) == pytest.approx(sps.norm.cdf(2 * math.sqrt(3) - 1.6449), abs=1e-4)


def test_three_mechanisms_need_both_tests_when_each_test_separates_only_some_pairs() -> None:
    """Test 0 tells A from B and C (B = C there), test 1 tells C from A and B: one specimen of each."""
    menu = pdz.Menu(("t0", "t1"), np.array([0, 1]))
    meas = pdz.Measurement(u_rel=1e-12, balance_u=1.0)
    preds = [_pred("A", [10.0, 20.0]), _pred("B", [20.0, 20.0]), _pred("C", [20.0, 30.0])]
    alloc = pdz.smallest_plan(preds, menu, meas, CRIT, replicates_max=3)
    assert alloc.replicates == (1, 1)
    one = pdz.evaluate(preds, menu, (1, 0), meas, CRIT)
    assert not one.separated and one.deltas[(1, 2)] == 0.0


def test_prediction_uncertainty_and_unseparable_pair_are_reported_not_hidden() -> None:
    """A prediction covariance of 10 mg on a 6 mg difference: no allocation reaches the power; the
    plan says so (separated False) and keeps the allocation with the largest weakest delta."""
    menu = pdz.Menu(("only",), np.array([0]))
    meas = pdz.Measurement(u_rel=1e-12, balance_u=3.0)
    a = pdz.Prediction("A", np.array([100.0]), np.array([[100.0]]))
    b = _pred("B", [106.0])
    alloc = pdz.smallest_plan([a, b], menu, meas, CRIT, replicates_max=5)
    assert not alloc.separated
    assert alloc.replicates == (5,)
    assert alloc.deltas[(0, 1)] == pytest.approx(6 / math.sqrt(100 + 9 / 5))


def test_correlated_weighings_of_one_specimen_separate_a_shape_the_levels_do_not() -> None:
    """Interrupted weighing: both mechanisms end at 100 mg, A is at 30 mg after 24 h, B at 10 mg.  With
    the specimen's scatter fully correlated between its weighings (rho -> 1) the shape is measured
    better than with independent weighings."""
    menu = pdz.Menu(("one",), np.array([0, 0]))
    a, b = _pred("A", [30.0, 100.0]), _pred("B", [10.0, 100.0])
    independent = pdz.separation(a, b, menu, [1], pdz.Measurement(0.3, 0.0, 0.0))
    correlated = pdz.separation(a, b, menu, [1], pdz.Measurement(0.3, 0.0, 0.9))
    # independent: only the first weighing differs, u = 0.3 x 20 mg = 6 mg -> 20 / 6
    assert independent == pytest.approx(20 / 6)
    assert correlated > independent


def test_fit_and_propagation_on_a_linear_two_row_model() -> None:
    """pred = f (a + b theta): two rows exactly determine theta and f; a menu row's variance from
    the delta method matches the analytic propagation."""
    a_rows, b_rows = np.array([10.0, 10.0]), np.array([0.0, 5.0])
    a_menu, b_menu = np.array([10.0]), np.array([20.0])
    menu = pm.MenuRows(np.array([0]), np.array([240.0]), 240.0)

    def predict(theta: float, log_f: float, which: str) -> np.ndarray:
        f = math.exp(log_f)
        return f * (a_rows + b_rows * theta) if which == "data" else f * (a_menu + b_menu * theta)[menu.condition]

    mech = pm.Mechanism("lin", "t", "", (0.0, 10.0), 1.0, predict)
    y, u = np.array([20.0, 30.0]), np.array([1.0, 1.0])
    fit = pm.fit(mech, y, u, np.array([True, False]))
    # f = 2 from row 0; theta from row 1: 2 (10 + 5 t) = 30 -> t = 1
    assert fit.factor == pytest.approx(2.0, rel=1e-6)
    assert fit.theta == pytest.approx(1.0, rel=1e-6)
    assert fit.dof == 0
    mean, cov = pm.menu_prediction(fit, np.ones((1, 1), bool), 0.0)
    assert mean[0] == pytest.approx(2 * (10 + 20))
    # analytic: J = d(pred)/d(t, ln f) at the rows; C = (J'J)^-1; g at the menu row
    J = np.array([[0.0, 20.0], [10.0, 30.0]])
    g = np.array([40.0, 60.0])
    assert cov[0, 0] == pytest.approx(g @ np.linalg.inv(J.T @ J) @ g, rel=1e-4)


def _result_with(tests: list[PlannedTest]) -> PlanResult:
    return PlanResult("paper.csv", [], ["A", "B"], CRIT, tests, {}, {}, True, 0, tests, {}, pd.DataFrame())


def test_template_filled_in_goes_straight_back_into_reconciles_reader(tmp_path) -> None:
    """The template's rows with the responses filled are read by `bionic reconcile`'s reader: every
    specimen and weighing arrives with its conditions; the replicate specimens of one weighing are
    grouped as replicates (n = 2)."""
    bumped = PlanTest(plate_kind="bumped", bump_diameter_mm=2.975, bump_spacing_mm=1.0)
    smooth_1N = PlanTest(plate_kind="smooth", load_N=1.0)
    hours = (24.0, 72.0, 240.0)
    tests = [
        PlannedTest("D2.975-S1-F0.5N", bumped, True, 2, hours, {}, []),
        PlannedTest("smooth-F1N", smooth_1N, None, 1, hours, {}, []),
    ]
    measured = pd.DataFrame(
        {
            "kind": ["sliding", "sliding"],
            "id": ["smooth", "bumped_optimum"],
            "plate_kind": ["smooth", "bumped"],
            "bump_diameter_mm": ["", "2.975"],
            "bump_spacing_mm": ["", "1.0"],
            "mass_loss_mg": ["142.5", "51.3"],
            "u_mass_loss_mg": ["8.2", "2.95"],
        }
    )
    frame = template_frame(_result_with(tests), measured)
    blank = frame["mass_loss_mg"].iloc[2:]
    assert (blank == "").all() and len(blank) == 2 * 3 + 1 * 3
    filled = frame.copy()
    new = filled.index >= 2
    filled.loc[new, "mass_loss_mg"] = [f"{v:.2f}" for v in np.linspace(5, 60, int(new.sum()))]
    filled.loc[new, "u_mass_loss_mg"] = "1.0"
    path = tmp_path / "filled.csv"
    path.write_text("# filled by the lab\n" + filled.to_csv(index=False))
    data = read_measured(path)
    obs = data.observations
    assert "test_duration_h" in data.conditions
    assert data.n == 2 + 3 + 3  # paper rows + 3 weighings of the bumped test (2 specimens each) + 3
    bumped_24 = obs[(obs["plate_kind"] == "bumped") & (obs["test_duration_h"] == 24.0)]
    assert list(bumped_24["n"]) == [2]
    assert sorted(obs.loc[obs["load_N"] == 1.0, "test_duration_h"]) == [24.0, 72.0, 240.0]
    # the paper rows keep the study's duration (blank)
    assert obs.loc[obs["label"] == "smooth", "test_duration_h"].isna().all()


def test_template_blank_is_refused_by_the_reader_with_a_line_naming_it(tmp_path) -> None:
    tests = [PlannedTest("smooth-F1N", PlanTest(plate_kind="smooth", load_N=1.0), None, 1, (24.0,), {}, [])]
    frame = template_frame(_result_with(tests))
    with pytest.raises(DataError, match="no response value"):
        parse_measured(frame, "template.csv")


@pytest.mark.parametrize(
    ("override", "words"),
    [
        ("plan.replicates_max=0", "plan.replicates_max = 0: must be greater than or equal to 1"),
        ("plan.weighings_h=[72, 24]", "plan.weighings_h = [72.0, 24.0]: must be increasing"),
        ("plan.weighings_h=[0, 24]", "plan.weighings_h = 0.0: allowed range is 0.01 to 100000 h"),
        ("plan.tests=[{plate_kind: bumped, bump_diameter_mm: 2}]", "plan.tests.0.bump_diameter_mm and bump_spacing"),
        ("plan.tests=[{plate_kind: smooth, bump_diameter_mm: 2}]", "a smooth plate has no bumps"),
        ("plan.tests.0.load_N=-1", "plan.tests.0.load_N = -1: must be greater than or equal to 0.0001"),
        ("plan.power=1.5", "plan.power = 1.5: must be less than 1"),
        ("plan.replicates_max=10", "allocations (at most 20000)"),
    ],
)
def test_bad_menu_input_is_one_line_naming_field_and_range(override: str, words: str) -> None:
    with pytest.raises(StudyError) as err:
        load_study(None, profile="quick", overrides=[override])
    text = str(err.value)
    assert "\n" not in text
    assert words in text


def test_the_menu_is_not_part_of_the_study_key() -> None:
    """Changing the menu does not move the study to another folder (its runs and results are the same)."""
    from bionic.study.folder import study_key

    base = load_study(None, profile="quick")
    other = load_study(None, profile="quick", overrides=["plan.replicates_max=2"])
    assert study_key(base) == study_key(other)


def test_input_variance_moves_theta_and_refits_the_scale_along_the_fit() -> None:
    """theta's variance grows by exactly the extra; ln f's variance given theta (what the rows fix)
    does not change; without a fitted correlation only theta's variance grows."""
    cov = np.array([[0.03**2, -0.6 * 0.03 * 0.2], [-0.6 * 0.03 * 0.2, 0.2**2]])
    out = pm.with_parameter_variance(cov, 0.04**2)
    assert out[0, 0] == pytest.approx(0.03**2 + 0.04**2)

    def conditional(c: np.ndarray) -> float:
        return float(c[1, 1] - c[1, 0] ** 2 / c[0, 0])

    assert conditional(out) == pytest.approx(conditional(cov), rel=1e-12)
    assert out[1, 1] > cov[1, 1]  # the scale's own variance grows with theta's
    diagonal = pm.with_parameter_variance(np.diag([0.01, 0.04]), 0.02)
    assert np.allclose(diagonal, np.diag([0.03, 0.04]))
