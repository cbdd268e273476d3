"""Scale parameters, forward selection, verdicts after re-simulation and discrepancy laws on
numeric fixtures (no engine).  Signatures are shaped like the bending library's."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps

from bionic.reconcile import selection, stats
from bionic.reconcile.discrepancy import characterise
from bionic.reconcile.effects import LIBRARY
from bionic.reconcile.problem import Criteria, Problem
from bionic.reconcile.scales import ARCHARD_K, Calibrator
from bionic.study import load_study

SPAN = np.repeat([30.0, 50.0, 70.0], 3)
D = np.tile([4.0, 5.0, 6.0], 3)
CONDS = pd.DataFrame({"span_mm": SPAN, "stalk_diameter_mm": D})


def _models(base: np.ndarray) -> dict[str, selection.CandidateModel]:
    """Three bending-like candidates: a level that grows with d (hollow), 1/L^2 (shear), 1/L^3 (indentation)."""
    shapes = {
        "hollow_section": lambda t: base * (1 - t * (D / 5) ** 2),
        "shear_compliance": lambda t: base / (1 + t * (D / SPAN) ** 2 * 100),
        "indentation": lambda t: base / (1 + t * (D / 5) ** 3.7 * (30 / SPAN) ** 3),
    }
    return {
        nm: selection.CandidateModel(
            replace(LIBRARY[nm], log_scale=False, neutral_side="low", scale=1.0), f, (0.0, 0.5)
        )
        for nm, f in shapes.items()
    }


def _problem(y: np.ndarray, s: np.ndarray) -> Problem:
    return Problem(y, s, True, ("bending_modulus_Pa",) * len(y), CONDS, tuple(f"r{i}" for i in range(len(y))))


def _run(
    y: np.ndarray, s: np.ndarray, base: np.ndarray, max_effects: int = 2
) -> tuple[selection.Selection, selection.Judged]:
    models = _models(base)
    problem = _problem(y, s)
    before = selection.base_model(problem, base, 0.01)
    assert before.criteria == stats.base_criteria(y, s, base, True)
    sel = selection.select(problem, Criteria(), base, models, max_effects=max_effects, loo=False)
    judged = selection.judge(problem, Criteria(), sel, before, sel.raw if sel.adopted else None)
    return sel, judged


# ---------------------------------------------------------------------------- scales
@pytest.fixture(scope="module")
def rows():
    study = load_study(None, profile="quick")
    return [study.with_values({"plate.kind": "smooth"}), study.with_values({"plate.kind": "bumped"})]


def test_wear_coefficient_is_calibrated_on_the_smooth_row(rows) -> None:
    """The paper's two numbers: K from the smooth row alone (z = 0 there); the bumped row carries
    K's uncertainty; chi^2 has 1 dof and equals that row's z^2."""
    y, s = np.array([142.5, 51.3]), np.array([8.2, 2.95])
    pred = np.array([4.3, 4.4])
    cal = Calibrator(y, s, ["mass_loss_mg"] * 2, rows, [ARCHARD_K])(pred)
    factor = 142.5 / 4.3
    assert cal.fits[0].factor == pytest.approx(factor, rel=1e-12)
    assert math.sqrt(cal.fits[0].factor_var) == pytest.approx(8.2 / 4.3, rel=1e-12)
    assert cal.z[0] == pytest.approx(0.0, abs=1e-12)
    u_b = math.hypot(2.95, 4.4 * 8.2 / 4.3)
    assert cal.z[1] == pytest.approx((51.3 - factor * 4.4) / u_b, rel=1e-10)
    assert cal.chi2 == pytest.approx(cal.z[1] ** 2, rel=1e-10)


def test_scale_without_reference_rows_is_weighted_least_squares(rows) -> None:
    y, s, m = np.array([10.0, 12.0]), np.array([1.0, 2.0]), np.array([1.0, 1.1])
    bumped = [rows[1], rows[1]]
    cal = Calibrator(y, s, ["mass_loss_mg"] * 2, bumped, [ARCHARD_K])(m)
    w = 1 / s**2
    c = np.sum(w * y * m) / np.sum(w * m * m)
    assert cal.fits[0].factor == pytest.approx(c)
    assert cal.chi2 == pytest.approx(np.sum(((y - c * m) / s) ** 2))


def test_calibrated_chi2_has_n_minus_one_dof(rows) -> None:
    """Monte Carlo: 1 reference + 3 test rows, the generalised chi^2 has mean 3 and the chi^2(3) tail."""
    four = [rows[0], rows[1], rows[1], rows[1]]
    m = np.array([4.0, 4.2, 3.9, 4.5])
    s = np.array([0.3, 0.2, 0.25, 0.2])
    rng = np.random.default_rng(5)
    chi = []
    for _ in range(4000):
        y = 10 * m + s * rng.standard_normal(4)
        chi.append(Calibrator(y, s, ["mass_loss_mg"] * 4, four, [ARCHARD_K])(m).chi2)
    chi = np.array(chi)
    assert chi.mean() == pytest.approx(3.0, abs=0.15)
    assert np.mean(chi > sps.chi2.ppf(0.95, 3)) == pytest.approx(0.05, abs=0.012)


# ---------------------------------------------------------------------------- selection and verdicts
def test_two_hidden_effects_are_both_found() -> None:
    base = np.full(9, 2.5)
    s = 0.005 * base
    truth = _models(base)
    y = base * (truth["hollow_section"].model(0.15) / base) * (truth["shear_compliance"].model(0.2) / base)
    y = y + s * np.random.default_rng(1).standard_normal(9)
    sel, judged = _run(y, s, base)
    assert sorted(a.name for a in sel.adopted) == ["hollow_section", "shear_compliance"]
    assert judged.verdict == "effect", judged.reasons
    fitted = {a.name: a for a in sel.adopted}
    assert abs(fitted["hollow_section"].theta - 0.15) < 4 * fitted["hollow_section"].se + 0.005


def test_cap_reports_the_second_effect_as_remaining_gap() -> None:
    base = np.full(9, 2.5)
    s = 0.005 * base
    truth = _models(base)
    y = base * (truth["hollow_section"].model(0.15) / base) * (truth["shear_compliance"].model(0.2) / base)
    sel, judged = _run(y, s, base, max_effects=1)
    assert len(sel.adopted) == 1
    assert judged.verdict == "partly explained", judged.reasons
    assert "remains" in " ".join(judged.reasons)


def test_out_of_library_gap_is_not_an_effect_and_its_law_names_the_diameter() -> None:
    """A modulus falling as d^-0.3: hollow_section helps (it also falls with d) but cannot close it."""
    base = np.full(9, 2.5)
    s = 0.01 * base
    y = base * (D / 5.0) ** -0.3 * (1 + 0.01 * np.random.default_rng(4).standard_normal(9))
    sel, judged = _run(y, s, base)
    assert judged.verdict in ("partly explained", "unexplained"), judged.reasons
    laws = characterise(_problem(y, s), s, base, Criteria(0.01, 6.0))
    chosen = laws[0]["chosen"]
    assert chosen["condition"] == "stalk_diameter_mm" and chosen["law"] == "power"
    assert abs(chosen["exponent"] + 0.3) < 3 * chosen["exponent_se"]


def test_parameter_at_the_edge_is_never_a_plain_effect() -> None:
    base = np.full(9, 2.5)
    s = 0.01 * base
    # indentation far stronger than its range (0..0.5) allows, but the gap closes within noise at the edge
    y = _models(base)["indentation"].model(0.52)
    sel, judged = _run(y, s, base)
    assert sel.adopted and sel.adopted[0].at_bound
    assert judged.verdict in ("prior edge", "partly explained")
    assert any("edge of its range" in r and "truth lies above" in r for r in judged.reasons), judged.reasons


def test_null_gives_no_missing_effect() -> None:
    base = np.full(9, 2.5)
    s = 0.01 * base
    y = base + s * np.random.default_rng(9).standard_normal(9)
    _, judged = _run(y, s, base)
    assert judged.verdict == "no missing effect"


def test_power_law_exponent_and_its_standard_error() -> None:
    """Monte Carlo: the fitted exponent scatters with its reported se (within 20 %)."""
    rng = np.random.default_rng(2)
    exps, ses = [], []
    for _ in range(300):
        q = (D / 5) ** 0.5 * (1 + 0.01 * rng.standard_normal(9))
        (out,) = characterise(
            Problem(q, np.full(9, 0.01), True, ("x",) * 9, CONDS, ("",) * 9),
            np.full(9, 0.01),
            np.ones(9),
            Criteria(0.01, 6.0),
        )
        law = next(l for l in out["laws"] if l["law"] == "power" and l["condition"] == "stalk_diameter_mm")
        exps.append(law["exponent"])
        ses.append(law["exponent_se"])
    assert np.mean(exps) == pytest.approx(0.5, abs=3 * np.std(exps) / math.sqrt(300))
    assert np.std(exps) == pytest.approx(np.mean(ses), rel=0.2)


def test_confusion_outcomes() -> None:
    from bionic.reconcile.confusion import outcome

    assert outcome("hollow_section", "effect", ["hollow_section"]) == "correct"
    assert outcome("hollow_section", "partly explained", ["shear_compliance", "hollow_section"]) == "wrong"
    assert outcome(None, "effect", ["indentation"]) == "wrong"
    assert outcome(None, "no missing effect", []) == "no missing effect"
    assert outcome("indentation", "ambiguous", ["indentation"]) == "ambiguous"


def test_two_level_law_is_relative_to_the_level_the_model_matches() -> None:
    """The paper's wear numbers after K: smooth ratio 1, bumped 0.354: 'bumped is 0.354 of smooth'."""
    conds = pd.DataFrame({"plate_kind": ["smooth", "bumped"]})
    y, u = np.array([142.5, 51.3]), np.array([8.2, 8.85])
    (out,) = characterise(
        Problem(y, u, True, ("mass_loss_mg",) * 2, conds, ("smooth", "bumped")),
        u,
        np.array([142.5, 144.9]),
        Criteria(0.01, 6.0),
    )
    law = out["chosen"]
    assert law["levels"] == ["smooth", "bumped"]
    assert law["ratio"] == pytest.approx(51.3 / 144.9, rel=1e-6)
    assert "plate_kind = bumped is 0.354 of that at plate_kind = smooth" in out["words"]


def test_effects_that_set_the_same_value_are_not_combined() -> None:
    assert selection.conflict(LIBRARY["hollow_section"], LIBRARY["hollow_modulus"])  # both set the wall
    assert not selection.conflict(LIBRARY["hollow_section"], LIBRARY["shear_compliance"])


def test_a_non_finite_prediction_is_no_valid_fit(rows) -> None:
    """A candidate point whose prediction is not finite gets chi^2 = inf (the fit avoids it), no crash."""
    three = [rows[0], rows[1], rows[1]]
    cal = Calibrator(np.array([10.0, 4.0, 5.0]), np.array([1.0, 0.5, 0.5]), ["mass_loss_mg"] * 3, three, [ARCHARD_K])(
        np.array([1.0, np.nan, 0.5])
    )
    assert cal.chi2 == math.inf
