"""Response surfaces (bionic.rsm): a published textbook example, an independent statsmodels
cross-check to 1e-9, optimisation, canonical analysis and the bad-input errors."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from statsmodels.stats.anova import anova_lm

from bionic import doe, rsm
from bionic.errors import DataError, DesignError

# Montgomery, D. C., Design and Analysis of Experiments, 8th ed., Wiley 2013, Section 11.3,
# Example 11.2 (the chemical process: yield vs reaction time and temperature, a rotatable
# central composite design, alpha = 1.414, five centre points; data in Table 11.6). Coded
# x1 = (time - 85) / 5, x2 = (temperature - 175) / 5.  Published fitted model (Example 11.2):
#   y = 79.94 + 0.995 x1 + 0.515 x2 - 1.376 x1^2 - 1.001 x2^2 + 0.250 x1 x2
# Published stationary point (Section 11.3.4): x1,s = 0.389, x2,s = 0.306, i.e. about 87 min and
# 176.5 F, y_s = 80.21; canonical form y = 80.21 - 0.9634 w1^2 - 1.4141 w2^2 (a maximum).
# Table 11.6 prints the axial runs rounded (1.414, 92.07, 77.93); the published canonical
# coefficients follow from the exact rotatable alpha sqrt(2), which is used here.
A = math.sqrt(2.0)
MONTGOMERY = pd.DataFrame(
    {
        "time_min": [80, 80, 90, 90, 85, 85, 85, 85, 85, 85 + 5 * A, 85 - 5 * A, 85, 85],
        "temp_F": [170, 180, 170, 180, 175, 175, 175, 175, 175, 175, 175, 175 + 5 * A, 175 - 5 * A],
        "x1": [-1, -1, 1, 1, 0, 0, 0, 0, 0, A, -A, 0, 0],
        "x2": [-1, 1, -1, 1, 0, 0, 0, 0, 0, 0, 0, A, -A],
        "yield_pct": [76.5, 77.0, 78.0, 79.5, 79.9, 80.3, 80.0, 79.7, 79.8, 78.4, 75.6, 78.5, 77.0],
    }
)
RANGES = {"time_min": (80.0, 90.0), "temp_F": (170.0, 180.0)}


@pytest.fixture(scope="module")
def chem() -> rsm.ResponseSurface:
    return rsm.fit_response_surface(MONTGOMERY, ["time_min", "temp_F"], "yield_pct", "quadratic", RANGES)


# ------------------------------------------------------------------------- textbook example
def test_montgomery_example_11_2_coefficients(chem: rsm.ResponseSurface) -> None:
    """Published coefficients to the published precision (3 decimals, intercept 2)."""
    coef = chem.coefficients_coded
    published = {
        "Intercept": (79.94, 2),
        "A": (0.995, 3),
        "B": (0.515, 3),
        "A^2": (-1.376, 3),
        "B^2": (-1.001, 3),
        "AB": (0.250, 3),
    }
    for term, (value, digits) in published.items():
        assert round(coef[term], digits) == pytest.approx(value, abs=1e-12), term


def test_montgomery_example_11_2_stationary_point(chem: rsm.ResponseSurface) -> None:
    sp = chem.stationary_point()
    assert round(sp.x_coded["time_min"], 3) == pytest.approx(0.389)
    assert round(sp.x_coded["temp_F"], 3) == pytest.approx(0.306)
    assert round(sp.x["time_min"]) == 87  # "about 87 minutes"
    assert round(sp.x["temp_F"], 1) == pytest.approx(176.5)
    assert round(sp.predicted, 2) == pytest.approx(80.21)
    assert sp.kind == "maximum"
    assert sorted(round(e, 4) for e in sp.eigenvalues) == pytest.approx([-1.4141, -0.9634])
    assert sp.inside_region


def test_montgomery_example_fit_summary_suggests_quadratic_and_flags_cubic() -> None:
    summary = rsm.fit_summary(MONTGOMERY, ["time_min", "temp_F"], "yield_pct", RANGES)
    assert summary.suggested == "quadratic"
    assert "Aliased" in summary.statistics.loc["Cubic", "note"]
    assert "Suggested" in summary.statistics.loc["Quadratic", "note"]
    assert summary.aliases["cubic"]  # 10 cubic terms, 9 distinct design points
    assert not summary.aliases["quadratic"]
    # the quadratic's lack of fit is not significant (p > 0.1): the model is adequate
    assert summary.lack_of_fit.loc["Quadratic", "p"] > 0.1
    assert summary.lack_of_fit.loc["Linear", "p"] < 0.01
    assert summary.lack_of_fit.loc["Pure Error", "df"] == 4


# ------------------------------------------------------------- independent statsmodels check
def _hand_made(data: pd.DataFrame) -> tuple:
    """The same analysis written directly with the statsmodels formula API on coded factors."""
    import statsmodels.formula.api as smf  # here: formulaic + patsy (~0.2 s) only for the worker that runs it

    coded = pd.DataFrame(
        {"x1": (data["time_min"] - 85.0) / 5.0, "x2": (data["temp_F"] - 175.0) / 5.0, "y": data["yield_pct"]}
    )
    full = smf.ols("y ~ x1 + x2 + x1:x2 + I(x1**2) + I(x2**2)", data=coded).fit()
    linear = smf.ols("y ~ x1 + x2", data=coded).fit()
    twofi = smf.ols("y ~ x1 + x2 + x1:x2", data=coded).fit()
    coded["cell"] = [f"{a:.6f}_{b:.6f}" for a, b in zip(coded.x1, coded.x2)]
    cells = smf.ols("y ~ C(cell)", data=coded).fit()  # residual of the cell-means model = pure error
    return coded, full, linear, twofi, cells


def test_cross_check_against_hand_made_statsmodels_1e9(chem: rsm.ResponseSurface) -> None:
    coded, full, linear, twofi, cells = _hand_made(MONTGOMERY)
    tol = dict(rel=1e-9, abs=1e-9)
    mapping = {"Intercept": "Intercept", "A": "x1", "B": "x2", "AB": "x1:x2", "A^2": "I(x1 ** 2)", "B^2": "I(x2 ** 2)"}
    for ours, theirs in mapping.items():
        assert chem.coefficients_coded[ours] == pytest.approx(full.params[theirs], **tol)
        assert chem.coefficient_table().loc[ours, "std_error"] == pytest.approx(full.bse[theirs], **tol)
    assert chem.r2 == pytest.approx(full.rsquared, **tol)
    assert chem.adj_r2 == pytest.approx(full.rsquared_adj, **tol)
    infl = full.get_influence()
    press = float(np.sum((full.resid / (1 - infl.hat_matrix_diag)) ** 2))
    assert chem.press == pytest.approx(press, **tol)
    assert chem.pred_r2 == pytest.approx(1 - press / full.centered_tss, **tol)
    # ANOVA: partial (type III) SS of each term, model, residual
    typ3 = anova_lm(full, typ=3)
    anova = chem.anova()
    for ours, theirs in mapping.items():
        if ours != "Intercept":
            assert anova.loc[ours, "sum_sq"] == pytest.approx(typ3.loc[theirs, "sum_sq"], **tol)
            assert anova.loc[ours, "p"] == pytest.approx(typ3.loc[theirs, "PR(>F)"], **tol)
    assert anova.loc["Model", "sum_sq"] == pytest.approx(full.ess, **tol)
    assert anova.loc["Model", "F"] == pytest.approx(full.fvalue, **tol)
    assert anova.loc["Residual", "sum_sq"] == pytest.approx(full.ssr, **tol)
    # lack of fit: pure error = residual of the cell-means model
    assert anova.loc["Pure Error", "sum_sq"] == pytest.approx(cells.ssr, **tol)
    assert anova.loc["Pure Error", "df"] == cells.df_resid
    lof_f = ((full.ssr - cells.ssr) / (full.df_resid - cells.df_resid)) / (cells.ssr / cells.df_resid)
    assert anova.loc["Lack of Fit", "F"] == pytest.approx(lof_f, **tol)
    # prediction and intervals at a new point
    point = {"time_min": 87.3, "temp_F": 172.1}
    frame = full.get_prediction(pd.DataFrame({"x1": [(87.3 - 85) / 5], "x2": [(172.1 - 175) / 5]})).summary_frame(0.05)
    assert chem.predict(point)[0] == pytest.approx(frame["mean"].iloc[0], **tol)
    np.testing.assert_allclose(
        chem.prediction_interval(point)[0], frame[["obs_ci_lower", "obs_ci_upper"]].iloc[0], rtol=1e-9
    )
    np.testing.assert_allclose(
        chem.confidence_interval(point)[0], frame[["mean_ci_lower", "mean_ci_upper"]].iloc[0], rtol=1e-9
    )
    # fit summary: sequential SS are the differences of residual SS of nested models
    summary = rsm.fit_summary(MONTGOMERY, ["time_min", "temp_F"], "yield_pct", RANGES)
    seq = summary.sequential
    assert seq.loc["Linear vs Mean", "sum_sq"] == pytest.approx(full.centered_tss - linear.ssr, **tol)
    assert seq.loc["2FI vs Linear", "sum_sq"] == pytest.approx(linear.ssr - twofi.ssr, **tol)
    assert seq.loc["Quadratic vs 2FI", "sum_sq"] == pytest.approx(twofi.ssr - full.ssr, **tol)
    f_quad = ((twofi.ssr - full.ssr) / 2) / (full.ssr / full.df_resid)
    assert seq.loc["Quadratic vs 2FI", "F"] == pytest.approx(f_quad, **tol)
    assert summary.statistics.loc["Linear", "adj_r2"] == pytest.approx(linear.rsquared_adj, **tol)


def test_design_expert_statistics_formulas(chem: rsm.ResponseSurface) -> None:
    """Std dev = sqrt(MSE); C.V. % = 100 sd / mean; adequate precision = range of the fitted
    values / sqrt(p MSE / n) (Design-Expert's definitions), from first principles."""
    y = MONTGOMERY["yield_pct"].to_numpy()
    fitted = chem.fitted
    mse = float(np.sum((y - fitted) ** 2) / (len(y) - 6))
    assert chem.std_dev == pytest.approx(math.sqrt(mse), rel=1e-12)
    assert chem.cv_percent == pytest.approx(100 * math.sqrt(mse) / y.mean(), rel=1e-12)
    assert chem.adeq_precision == pytest.approx(np.ptp(fitted) / math.sqrt(6 * mse / len(y)), rel=1e-12)
    assert chem.adeq_precision > 4  # Design-Expert: > 4 is an adequate signal


def test_natural_coefficients_reproduce_predictions(chem: rsm.ResponseSurface) -> None:
    nat = chem.coefficients_natural
    rng = np.random.default_rng(3)
    t, T = rng.uniform(78, 92, 20), rng.uniform(168, 182, 20)
    by_hand = (
        nat["Intercept"]
        + nat["time_min"] * t
        + nat["temp_F"] * T
        + nat["time_min*temp_F"] * t * T
        + nat["time_min^2"] * t**2
        + nat["temp_F^2"] * T**2
    )
    np.testing.assert_allclose(chem.predict({"time_min": t, "temp_F": T}), by_hand, rtol=1e-9)
    assert nat["time_min*temp_F"] == pytest.approx(0.25 / 25, rel=1e-12)  # b12 / (h1 h2)


def test_coding_from_data_range_gives_the_same_surface() -> None:
    """Default coding (data min/max) changes the coded coefficients, not the predictions."""
    default = rsm.fit_response_surface(MONTGOMERY, ["time_min", "temp_F"], "yield_pct")
    given = rsm.fit_response_surface(MONTGOMERY, ["time_min", "temp_F"], "yield_pct", ranges=RANGES)
    pts = {"time_min": [80.0, 86.0, 91.0], "temp_F": [171.0, 176.0, 180.0]}
    np.testing.assert_allclose(default.predict(pts), given.predict(pts), rtol=1e-10)
    assert default.low[0] == pytest.approx(85 - 5 * A)


# -------------------------------------------------------------------------- optimisation
def _exact(poly, design: np.ndarray, noise: float = 0.0, seed: int = 0) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    natural = doe.to_natural(design, [2.0, 1.0], [4.0, 3.0])
    y = np.array([poly(*row) for row in design]) + rng.normal(0, noise, len(design))
    return pd.DataFrame({"D": natural[:, 0], "S": natural[:, 1], "y": y})


def test_optimize_finds_interior_minimum_of_a_bowl() -> None:
    design = doe.central_composite(2, "face", 5)
    data = _exact(lambda a, b: 1.0 + (a - 0.3) ** 2 + 2 * (b + 0.2) ** 2 + 0.3 * a * b, design, 1e-4)
    surface = rsm.fit_response_surface(data, ["D", "S"], "y")
    opt = surface.optimize("min")
    sp = surface.stationary_point()
    assert sp.kind == "minimum"
    assert opt.x["D"] == pytest.approx(sp.x["D"], abs=1e-6)
    assert opt.x["S"] == pytest.approx(sp.x["S"], abs=1e-6)
    assert not opt.on_edge and opt.edge == {}
    lo, hi = opt.interval
    assert lo < opt.predicted < hi
    assert opt.confidence[0] > lo and opt.confidence[1] < hi  # the PI is wider than the CI


def test_optimize_reports_an_edge_optimum() -> None:
    design = doe.central_composite(2, "face", 5)
    data = _exact(lambda a, b: 0.5 - 0.2 * a + 0.1 * b + 0.02 * a * a, design, 1e-4)
    surface = rsm.fit_response_surface(data, ["D", "S"], "y")
    opt = surface.optimize("min")
    assert opt.on_edge
    assert opt.edge == {"D": "high", "S": "low"}
    assert opt.x == pytest.approx({"D": 4.0, "S": 1.0})
    assert any("edge of the design region" in n for n in opt.notes)
    assert surface.optimize("max").x == pytest.approx({"D": 2.0, "S": 3.0})
    as_dict = opt.to_dict()
    assert set(as_dict) >= {"goal", "x", "predicted", "interval", "on_edge"}


def test_solve_target_reaches_target_inside_region_and_respects_fixed() -> None:
    design = doe.central_composite(2, "rotatable", 5)
    data = _exact(lambda a, b: 2.0 + 0.8 * a + 0.3 * b - 0.1 * a * a, design, 1e-3)
    surface = rsm.fit_response_surface(data, ["D", "S"], "y", ranges={"D": (2.0, 4.0), "S": (1.0, 3.0)})
    for target in (1.5, 2.0, 2.6):
        x = surface.solve_target(target)
        assert surface.predict(x)[0] == pytest.approx(target, abs=1e-8)
        assert 2.0 <= x["D"] <= 4.0 and 1.0 <= x["S"] <= 3.0
    x = surface.solve_target(2.2, fixed={"S": 2.5})
    assert x["S"] == 2.5
    assert surface.predict(x)[0] == pytest.approx(2.2, abs=1e-8)
    centre_pick = surface.solve_target(2.0)
    # closest to the centre (3, 2) of all points on the contour y = 2: scan the contour densely
    a = np.linspace(-1, 1, 201)[:, None] * np.ones((1, 201))
    b = np.ones((201, 1)) * np.linspace(-1, 1, 201)[None, :]
    grid = np.column_stack([a.ravel(), b.ravel()])
    near = grid[np.abs(surface.predict_coded(grid) - 2.0) < 2e-3]
    coded = doe.to_coded([centre_pick["D"], centre_pick["S"]], [2, 1], [4, 3])
    assert float(coded @ coded) <= float(np.min(np.sum(near**2, axis=1))) + 1e-4


def test_solve_target_outside_reach_names_the_range() -> None:
    design = doe.central_composite(2, "rotatable", 5)
    data = _exact(lambda a, b: 2.0 + 0.8 * a + 0.3 * b, design, 1e-3)
    surface = rsm.fit_response_surface(data, ["D", "S"], "y", ranges={"D": (2.0, 4.0), "S": (1.0, 3.0)})
    lo, hi = surface.reachable_range()
    assert lo == pytest.approx(2.0 - 1.1, abs=0.01) and hi == pytest.approx(2.0 + 1.1, abs=0.01)
    with pytest.raises(DesignError, match=r"target y = 5 is outside the range .* \[0\.9.*, 3\.1.*\]"):
        surface.solve_target(5.0)
    opt = surface.optimize(("target", 5.0))
    assert opt.predicted == pytest.approx(hi)
    assert any("outside the reachable range" in n for n in opt.notes)


def test_calibration_use_case_13_run_rotatable_ccd() -> None:
    """What the bond-stiffness calibration does: 4 + 4 + 5 rotatable CCD, fit, solve a target."""
    design = doe.central_composite(2, "rotatable", 5)
    natural = doe.to_natural(design, [1e12, 1e12], [4e12, 4e12])
    rng = np.random.default_rng(7)
    e_pa = 0.7e9 * natural[:, 0] / 1e12 + 0.05e9 * natural[:, 1] / 1e12 + rng.normal(0, 5e6, 13)
    data = pd.DataFrame({"Sn": natural[:, 0], "St": natural[:, 1], "E_eq_Pa": e_pa})
    surface = rsm.fit_response_surface(data, ["Sn", "St"], "E_eq_Pa", ranges={"Sn": (1e12, 4e12), "St": (1e12, 4e12)})
    x = surface.solve_target(1.814e9, fixed={"St": 2.5e12})
    assert surface.predict(x)[0] == pytest.approx(1.814e9, rel=1e-9)
    assert x["Sn"] == pytest.approx((1.814e9 - 0.05e9 * 2.5) / 0.7e9 * 1e12, rel=0.02)
    anova = surface.anova()
    assert anova.loc["A", "p"] < 1e-6 and anova.loc["B", "p"] < anova.loc["A", "p"] + 1


@pytest.mark.parametrize(
    "poly,kind",
    [
        (lambda a, b: a * a + b * b + 0.2 * a, "minimum"),
        (lambda a, b: -a * a - 2 * b * b + 0.1 * b, "maximum"),
        (lambda a, b: a * a - b * b + 0.1 * a * b, "saddle"),
    ],
)
def test_stationary_point_kind(poly, kind: str) -> None:
    data = _exact(poly, doe.central_composite(2, "rotatable", 3), 1e-4)
    assert rsm.fit_response_surface(data, ["D", "S"], "y").stationary_point().kind == kind


def test_stationary_point_of_linear_model_is_an_error() -> None:
    data = _exact(lambda a, b: a + b, doe.central_composite(2, "face", 3), 1e-3)
    with pytest.raises(DesignError, match="no stationary point"):
        rsm.fit_response_surface(data, ["D", "S"], "y", "linear").stationary_point()


def test_backward_elimination_drops_insignificant_terms_keeping_hierarchy() -> None:
    data = _exact(lambda a, b: 1 + a + 0.5 * b + 0.8 * a * a, doe.central_composite(2, "face", 5), 0.01, seed=2)
    full = rsm.fit_response_surface(data, ["D", "S"], "y", "quadratic")
    reduced = full.backward(alpha_out=0.1)
    assert "A^2" in reduced.term_names and "A" in reduced.term_names
    assert "AB" not in reduced.term_names and "B^2" not in reduced.term_names
    assert reduced.model.startswith("quadratic (backward")
    assert all(p <= 0.1 for p in reduced.result.pvalues[1:])


@pytest.mark.slow
def test_desirability_balances_two_responses() -> None:
    design = doe.central_composite(2, "face", 5)
    y1 = rsm.fit_response_surface(_exact(lambda a, b: 1 + a + 0.1 * a * a, design, 1e-3), ["D", "S"], "y")
    data2 = _exact(lambda a, b: 1 - a + b + 0.1 * b * b, design, 1e-3, seed=1).rename(columns={"y": "z"})
    y2 = rsm.fit_response_surface(data2, ["D", "S"], "z")
    best = rsm.optimize_desirability([y1, y2], ["min", "min"])
    assert best.x["S"] == pytest.approx(1.0, abs=1e-6)  # S only hurts z
    assert 2.0 < best.x["D"] < 4.0  # D trades y against z
    assert 0 < best.desirability < 1
    assert set(best.responses) == {"y", "z"}


def test_reduced_cubic_on_face_ccd_drops_aliased_cubes() -> None:
    design = doe.central_composite(2, "face", 6)
    data = _exact(lambda a, b: 1 + a + b + a * a * b, design, 1e-3)
    surface = rsm.fit_response_surface(data, ["D", "S"], "y", "reduced-cubic")
    assert surface.term_names == ["Intercept", "A", "B", "AB", "A^2", "B^2", "A^2B", "AB^2"]
    assert surface.coefficients_coded["A^2B"] == pytest.approx(1.0, abs=0.01)


def test_parse_goal() -> None:
    assert rsm.parse_goal("min") == ("min", None)
    assert rsm.parse_goal("target:0.15") == ("target", 0.15)
    assert rsm.parse_goal(("target", 2)) == ("target", 2.0)
    with pytest.raises(DesignError, match="allowed are min, max, target:VALUE"):
        rsm.parse_goal("minimise")


def test_explicit_terms() -> None:
    data = _exact(lambda a, b: 1 + a + a * a, doe.central_composite(2, "face", 3), 1e-3)
    surface = rsm.fit_response_surface(data, ["D", "S"], "y", terms=["A", "B", "A^2"])
    assert surface.term_names == ["Intercept", "A", "B", "A^2"]
    with pytest.raises(DesignError, match="'C' is not a factor letter"):
        rsm.fit_response_surface(data, ["D", "S"], "y", terms=["A", "C"])


# -------------------------------------------------------------------------- bad input
@pytest.fixture
def paper_like() -> pd.DataFrame:
    return _exact(lambda a, b: 0.3 - 0.1 * a + 0.05 * b + 0.02 * a * a, doe.central_composite(2, "face", 6), 0.003)


def test_missing_column(paper_like: pd.DataFrame) -> None:
    with pytest.raises(DataError, match=r"column 'force' is missing from the data \(columns: D, S, y\)"):
        rsm.fit_response_surface(paper_like, ["D", "S"], "force")


def test_non_numeric_cell(paper_like: pd.DataFrame) -> None:
    bad = paper_like.astype(object)
    bad.loc[3, "S"] = "1,5"
    with pytest.raises(DataError, match=r"column 'S', data row 4: the cell = '1,5' is not a finite number"):
        rsm.fit_response_surface(bad, ["D", "S"], "y")


def test_empty_cell(paper_like: pd.DataFrame) -> None:
    bad = paper_like.copy()
    bad.loc[5, "y"] = np.nan
    with pytest.raises(DataError, match=r"column 'y', data row 6: the cell is empty"):
        rsm.fit_response_surface(bad, ["D", "S"], "y")


def test_fewer_runs_than_terms(paper_like: pd.DataFrame) -> None:
    with pytest.raises(DesignError, match="model quadratic has 6 terms but the data have 5 runs"):
        rsm.fit_response_surface(paper_like.iloc[[0, 1, 2, 3, 8]], ["D", "S"], "y")
    with pytest.raises(DesignError, match="needs at least 7 runs"):  # saturated: no residual df
        rsm.fit_response_surface(paper_like.iloc[[0, 1, 2, 3, 4, 6]], ["D", "S"], "y")


def test_factor_with_one_level(paper_like: pd.DataFrame) -> None:
    data = paper_like.assign(S=2.0)
    with pytest.raises(DesignError, match=r"factor 'S' has one level \(2\) in the data"):
        rsm.fit_response_surface(data, ["D", "S"], "y")


def test_aliased_model_refused_with_the_aliases(paper_like: pd.DataFrame) -> None:
    """The paper's model (quadratic + A^2B, AB^2, A^3, B^3) cannot be estimated on a 3-level
    design: A^3 = A and B^3 = B there."""
    with pytest.raises(DesignError, match=r"model cubic is aliased in this design \(A\^3 = A; B\^3 = B\)"):
        rsm.fit_response_surface(paper_like, ["D", "S"], "y", "cubic")
    summary = rsm.fit_summary(paper_like, ["D", "S"], "y")
    assert summary.aliases["cubic"] == {"A^3": "A^3 = A", "B^3": "B^3 = B"}
    assert summary.suggested != "cubic"


def test_constant_response(paper_like: pd.DataFrame) -> None:
    with pytest.raises(DataError, match="constant"):
        rsm.fit_response_surface(paper_like.assign(y=1.0), ["D", "S"], "y")


def test_unknown_model(paper_like: pd.DataFrame) -> None:
    with pytest.raises(DesignError, match="model = 'quartic': allowed are linear, 2fi, quadratic, cubic"):
        rsm.fit_response_surface(paper_like, ["D", "S"], "y", "quartic")


def test_warnings_low_residual_df_and_zero_pure_error() -> None:
    design = doe.central_composite(2, "face", 3)  # 11 runs, reduced cubic 8 terms -> 3 df; quadratic 5
    data = _exact(lambda a, b: 1 + a + b * b + a * a * b, design)  # deterministic: identical replicates
    data["y"] += np.where(np.any(design != 0, axis=1), np.random.default_rng(0).normal(0, 1e-3, len(design)), 0.0)
    surface = rsm.fit_response_surface(data.iloc[:10], ["D", "S"], "y", "reduced-cubic")
    assert any("2 residual degree(s) of freedom" in w for w in surface.warnings)
    assert any("pure error is zero" in w for w in surface.warnings)
    summary = rsm.fit_summary(data, ["D", "S"], "y")
    assert any("pure error is zero" in w for w in summary.warnings)


def test_leverage_one_warns_and_press_undefined() -> None:
    """A run alone at its level of A, with A and A^2 in the model, is fitted exactly (h = 1)."""
    coded = np.array([[-1, -1], [-1, 1], [0, 0], [0, 0], [0, 1], [1, 0]], dtype=float)
    data = _exact(lambda a, b: 1 + a + b, coded, 1e-3)
    surface = rsm.fit_response_surface(data, ["D", "S"], "y", terms=["A", "B", "A^2"])
    assert surface.leverage[5] == pytest.approx(1.0)
    assert math.isnan(surface.press) and math.isnan(surface.pred_r2)
    assert any("run(s) 6 have leverage 1" in w for w in surface.warnings)


def test_fit_summary_suggests_reduced_cubic_when_estimable_cubic_terms_matter() -> None:
    """Design-Expert's rule stops at the aliased cubic; when its estimable terms (A^2B, AB^2 on a
    face CCD) are significant and 3+ residual df remain, bionic suggests the reduced cubic."""
    data = _exact(
        lambda a, b: 1 + 0.2 * a + 0.1 * b + 0.5 * a * a * b - 0.4 * a * b * b,
        doe.central_composite(2, "face", 6),
        0.005,
    )
    summary = rsm.fit_summary(data, ["D", "S"], "y")
    assert summary.suggested == "reduced-cubic"
    assert "Design-Expert's rule alone would give" in summary.reason
    assert summary.statistics.loc["Cubic", "note"].startswith("Suggested (reduced)")
    surface = rsm.fit_response_surface(data, ["D", "S"], "y", summary.suggested)
    assert surface.coefficients_coded["A^2B"] == pytest.approx(0.5, abs=0.02)
    assert surface.coefficients_coded["AB^2"] == pytest.approx(-0.4, abs=0.02)
