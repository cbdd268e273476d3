"""Statistics of the reconcile on small numeric fixtures (no engine): gap, trends, fits,
criteria, the decision rules and the false-positive rate of the whole decision on null data."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from bionic.reconcile import stats
from bionic.reconcile.effects import LIBRARY
from bionic.reconcile.problem import Problem


def _known(y: np.ndarray, s: np.ndarray) -> Problem:
    """Observations y with stated uncertainties s (no conditions, no scales)."""
    return Problem(
        np.asarray(y, float),
        np.asarray(s, float),
        True,
        ("a",) * len(y),
        pd.DataFrame(index=range(len(y))),
        tuple(f"r{i}" for i in range(len(y))),
    )


def test_gap_summary_by_hand() -> None:
    y = np.array([10.0, 12.0, 14.0])
    m = np.array([9.0, 12.0, 16.0])
    s = np.array([1.0, 1.0, 2.0])
    gap = stats.gap_summary(y, m, s, ["a"] * 3, sigma_known=True)
    # r = [1, 0, -2]; z = [1, 0, -1]
    assert gap["per_response"]["a"]["rmse"] == pytest.approx(math.sqrt(5 / 3), rel=1e-12)
    assert gap["per_response"]["a"]["bias"] == pytest.approx(-1 / 3, rel=1e-12)
    assert gap["chi2"] == pytest.approx(2.0) and gap["max_abs_z"] == pytest.approx(1.0)
    assert gap["p_value"] == pytest.approx(0.5724067, rel=1e-6)  # chi2(3).sf(2)


def test_trend_detected_only_when_present() -> None:
    rng = np.random.default_rng(3)
    x = np.repeat([30.0, 50.0, 70.0], 4)
    s = np.full(12, 0.01)
    flat = 0.01 * rng.standard_normal(12)
    sloped = flat + 0.002 * (x - 50)
    conds = pd.DataFrame({"span_mm": x})
    (t_flat,) = stats.trend_tests(flat, s, conds, sigma_known=True)
    (t_slope,) = stats.trend_tests(sloped, s, conds, sigma_known=True)
    assert t_flat["p_value"] > 0.01
    assert t_slope["p_value"] < 1e-6 and t_slope["slope"] == pytest.approx(0.002, rel=0.1)
    # unknown sigma: t test on the same data
    (t_unknown,) = stats.trend_tests(sloped, s, conds, sigma_known=False)
    assert t_unknown["p_value"] < 1e-4


def test_reciprocal_interpolation_is_exact_for_added_compliance() -> None:
    # y = 1 / (a + b x): 1/y linear in x, two points reproduce it exactly
    a, b = 0.4, 0.05
    curve = stats.RowCurve(np.array([1.0, 8.0]), 1 / (a + b * np.array([1.0, 8.0])), reciprocal=True)
    for x in (1.0, 3.3, 7.9):
        assert curve(x) == pytest.approx(1 / (a + b * x), rel=1e-12)


def test_row_curve_evaluates_scipys_pchip_inside_outside_and_at_the_breaks() -> None:
    """RowCurve evaluates the PCHIP's pieces itself (a fit calls it ~10^5 times); it must be scipy's
    PchipInterpolator with extrapolate=True to rounding, reciprocal or not, at the breaks too."""
    from scipy.interpolate import PchipInterpolator

    rng = np.random.default_rng(4)
    coords = np.sort(rng.uniform(0.0, 2.0, 7))
    values = 1.0 + rng.uniform(0.0, 3.0, 7)
    points = np.concatenate([rng.uniform(-0.5, 2.5, 200), coords, [coords[0] - 1.0, coords[-1] + 1.0]])
    for reciprocal in (False, True):
        curve = stats.RowCurve(coords, values, reciprocal=reciprocal)
        target = 1.0 / values if reciprocal else values
        expected = PchipInterpolator(coords, target, extrapolate=True)(points)
        expected = 1.0 / expected if reciprocal else expected
        got = np.array([curve(x) for x in points])
        np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12)
    assert math.isnan(stats.RowCurve(coords, values)(math.nan))
    assert stats.RowCurve(np.array([1.0]), np.array([5.0]))(3.0) == 5.0


def test_fit_recovers_parameter_and_its_standard_error() -> None:
    """Monte Carlo: the fitted theta scatters with the reported standard error (within 15 %)."""
    x = np.linspace(30, 70, 6)
    s = np.full(6, 0.01)

    def model(theta: float) -> np.ndarray:
        return 1.0 / (1.0 + theta * 100.0 / x**2)

    truth = 0.8
    rng = np.random.default_rng(11)
    thetas, ses = [], []
    for _ in range(300):
        y = model(truth) + s * rng.standard_normal(6)
        fit = stats.fit_candidate(_known(y, s), model, (0.0, 3.0), loo=False)
        thetas.append(fit.theta)
        ses.append(fit.se)
    assert np.mean(thetas) == pytest.approx(truth, abs=3 * np.std(thetas) / math.sqrt(300))
    assert np.std(thetas) == pytest.approx(np.mean(ses), rel=0.15)


def test_loo_and_criteria() -> None:
    x = np.array([1.0, 2.0, 3.0, 4.0])
    s = np.full(4, 0.1)
    y = 2.0 * x

    def model(theta: float) -> np.ndarray:
        return theta * x

    fit = stats.fit_candidate(_known(y, s), model, (0.0, 5.0))
    assert fit.theta == pytest.approx(2.0, abs=1e-6)
    assert fit.loo_rmse_z == pytest.approx(0.0, abs=1e-4)
    bic, aicc = stats.criteria(fit.neg2loglik, 4, 1)
    assert bic == pytest.approx(fit.chi2 + math.log(4))
    assert aicc == pytest.approx(fit.chi2 + 2 + 4 / 2)


def test_nested_tests() -> None:
    lr = stats.nested_test(20.0, 4.0, 6, sigma_known=True)
    assert lr["p_value"] == pytest.approx(6.334e-5, rel=1e-3)  # chi2(1).sf(16)
    f = stats.nested_test(20.0, 4.0, 6, sigma_known=False)
    assert f["statistic"] == pytest.approx(16 / (4 / 5))


def test_decide_rules() -> None:
    base = {"bic": 100.0}
    sig = {"a": np.array([1.0, 2.0, 3.0]), "b": np.array([1.0, 2.1, 2.9]), "c": np.array([3.0, -1.0, 0.5])}
    assert stats.decide(False, base, {"a": {"bic": 10.0, "p_value": 1e-9}}, sig).verdict == "no missing effect"
    clear = stats.decide(True, base, {"a": {"bic": 10.0, "p_value": 1e-9}, "c": {"bic": 40.0, "p_value": 1e-9}}, sig)
    assert clear.verdict == "effect" and clear.best == "a"
    tie = stats.decide(True, base, {"a": {"bic": 10.0, "p_value": 1e-9}, "b": {"bic": 12.0, "p_value": 1e-9}}, sig)
    assert tie.verdict == "ambiguous" and tie.tied == ["b"] and tie.similarity["b"] > 0.95
    none = stats.decide(True, base, {"a": {"bic": 99.0, "p_value": 0.3}}, sig)
    assert none.verdict == "unexplained"


def test_separating_condition_names_span_for_shear_vs_indentation() -> None:
    conds = pd.DataFrame({"span_mm": [30.0, 50.0, 70.0]})
    text = stats.separating_condition(
        LIBRARY["shear_compliance"], LIBRARY["indentation"], conds, ["bending_modulus_Pa"]
    )
    assert "stalk_diameter_mm" in text or "span_mm" in text
    hollow = stats.separating_condition(
        LIBRARY["hollow_section"], LIBRARY["shear_compliance"], conds, ["bending_modulus_Pa"]
    )
    assert "span_mm" in hollow and "normal_force_N" in hollow


def _null_run(rng: np.random.Generator, x: np.ndarray, d: np.ndarray, s: np.ndarray) -> str:
    """One null data set through the full decision with three candidate signatures shaped like
    the bending library (uniform/diameter, 1/L^2, 1/L^3)."""
    base = np.ones(len(x))
    models = {
        "hollow": lambda t: base * (1 - t * (d / 5) ** 2),
        "shear": lambda t: base / (1 + t * (d / x) ** 2 * 100),
        "indent": lambda t: base / (1 + t * (d / 5) ** 3.7 * (30 / x) ** 3),
    }
    y = base + s * rng.standard_normal(len(x))
    gap = stats.gap_summary(y, base, s, ["E"] * len(x), sigma_known=True)
    trends = stats.trend_tests(y - base, s, pd.DataFrame({"span": x, "d": d}), sigma_known=True)
    sig = stats.significance(gap, trends)
    bc = stats.base_criteria(y, s, base, True)
    cands, sigs = {}, {}
    for name, model in models.items():
        fit = stats.fit_candidate(_known(y, s), model, (0.0, 0.5), loo=False)
        cands[name] = {"bic": fit.bic, "p_value": stats.nested_test(bc["chi2"], fit.chi2, len(x), True)["p_value"]}
        sigs[name] = (fit.predictions - base) / s
    return stats.decide(sig["significant"], bc, cands, sigs).verdict


@pytest.mark.slow
def test_false_positive_rate_on_null_data() -> None:
    """The decision names an effect in at most ~alpha of null data sets (400 sets, alpha = 0.01)."""
    rng = np.random.default_rng(2024)
    x = np.repeat([30.0, 50.0, 70.0], 2)
    d = np.tile([4.0, 6.0], 3)
    s = np.full(6, 0.01)
    verdicts = [_null_run(rng, x, d, s) for _ in range(400)]
    named = sum(v in ("effect", "ambiguous") for v in verdicts)
    # binomial(400, 0.01): mean 4, P(X > 12) < 1e-3
    assert named <= 12, f"{named} of 400 null data sets named an effect"
