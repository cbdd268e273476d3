"""The run-in (pressure law with the caps wearing flat) as a reconcile effect: the K x T law its
level curves rest on, the level curves against the ODE, and the scale fitted where the response is
proportional to it with the other rows predicted at the fitted value (scales.ScaleDependent)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from test_wear_mechanisms import GEOMETRY, H  # the hand-made contacts' geometry (its own checks)

from bionic.metrics.mechanisms import contacts, evaluate, registry
from bionic.metrics.mechanisms.laws import pressure_power as pp
from bionic.metrics.mechanisms.laws import pressure_power_run_in as ppr
from bionic.reconcile import selection
from bionic.reconcile.effects import LIBRARY
from bionic.reconcile.scales import ARCHARD_K, Calibrator, scale_response, with_scale_response
from bionic.study import Study


def bumped_run() -> contacts.RunContacts:
    """Ten samples: a line contact on the flat plate and two bumps touched at different forces."""
    steps = np.arange(10, 110, 10)
    flat = pd.DataFrame({"step": steps, "body": 0, "patch": 0, "force_N": 0.2, "slip_m_per_s": 0.2, "length_m": 20e-3})
    bump4 = pd.DataFrame({"step": steps, "body": 4, "patch": 4, "force_N": 0.2, "slip_m_per_s": 0.2, "length_m": 0.0})
    bump7 = pd.DataFrame(
        {"step": steps[::2], "body": 7, "patch": 7, "force_N": 0.11, "slip_m_per_s": 0.2, "length_m": 0.0}
    )
    return contacts.RunContacts(
        pd.concat([flat, bump4, bump7], ignore_index=True),
        pd.DataFrame(columns=["step", "body", "track", "s_m", "fn_N", "slip_m_per_s"]),
        steps,
        1e-3,
        len(steps) * 1e-3,
        GEOMETRY,
        1e-5,
        H,
        7850.0,
        240 * 3600.0,
        normal_load_N=0.51,
        stalk_length_m=50e-3,
        speed_m_per_s=0.2,
    )


@pytest.mark.parametrize("m", [0.0, 0.4, 0.8])
def test_the_run_in_depends_on_K_and_the_duration_only_through_their_product(m):
    """Every rate is proportional to K, so the wear at f K over T is the wear at K over f T: the one
    solve of `masses_at_K_factors` against a solve at each K (1e-4, the ODE's rtol; measured 2e-6 on
    a quick DEM run), and the mass grows faster than K when the caps flatten (m < 1)."""
    run = bumped_run()
    factors = (0.01, 1.0, 30.0, 3000.0)
    masses, depths = ppr.masses_at_K_factors(run, m, factors)
    for f, mass, depth in zip(factors, masses, depths):
        direct_mass, direct_depth = ppr.mass_loss_mg(run, m, f * run.K)
        assert mass == pytest.approx(direct_mass, rel=1e-4)
        assert depth == pytest.approx(direct_depth, rel=1e-4, abs=1e-12)
    elasticity = np.diff(np.log(masses)) / np.diff(np.log(factors))
    assert np.all(elasticity > 1.0 - 1e-9)  # flattening caps wear faster per unit K (m < 1)


def test_level_curves_read_back_the_ode_at_any_K_hardness_and_duration():
    """The stored level curves (15 K levels, factor 4 apart) read log-log by PCHIP give the ODE's
    mass within 1 % at K between the levels, on and between the grid's m, at another hardness and
    duration (the K H^-m T law); the level of 1 is the calibrated curve; outside the levels: NaN."""
    run = bumped_run()
    law = registry.law("pressure_power_run_in")
    metrics = {**evaluate.mechanism_curves(run), "hardness_Pa": H, "test_duration_h": 240.0}
    assert set(law.level_columns()) <= set(metrics)
    for v in law.parameter.grid:
        assert metrics[law.level_column(v, 1.0)] == pytest.approx(metrics[law.curve_column(v)], rel=1e-12)
    for m, ref_factor, H_study, hours in ((0.3, 3.0, H, 240.0), (0.55, 0.37, 1.3 * H, 100.0), (0.9, 41.0, H, 24.0)):
        K = ref_factor * pp.paper_calibrated_K(run, m)
        got = evaluate.level_mass_loss_mg(metrics, law.name, m, K, H_study, hours)
        # the same K H^-m T at the run's H and duration
        K_equivalent = K * (H / H_study) ** m * hours / 240.0
        exact = ppr.mass_loss_mg(run, m, K_equivalent)[0]
        assert got == pytest.approx(exact, rel=0.01), (m, ref_factor)
    too_far = 4.0**8 * pp.paper_calibrated_K(run, 0.5)
    assert math.isnan(evaluate.level_mass_loss_mg(metrics, law.name, 0.5, too_far, H, 240.0))


def test_a_study_asks_for_the_run_in_at_its_own_K_and_the_default_stays_the_paper_level():
    """wear.run_in_level: paper_smooth_rate (the default, the stored calibrated curve) or archard_K
    (the level curves at the study's K: what reconcile's wear_run_in sets); the default stays out of
    the study key."""
    from bionic.metrics.mechanisms import study_mechanism_mass_loss_mg
    from bionic.study.folder import study_key

    run = bumped_run()
    metrics = {**evaluate.mechanism_curves(run), "hardness_Pa": H, "test_duration_h": 240.0, "archard_K": 1e-5}
    base = Study().with_values({"wear.mechanisms": ("pressure_power_run_in",), "wear.pressure_exponent": 0.6})
    paper = study_mechanism_mass_loss_mg(metrics, base.wear)
    assert paper == pytest.approx(metrics["wear_pressure_power_run_in_m0p6_mass_loss_mg"], rel=1e-12)
    K = 2.0 * pp.paper_calibrated_K(run, 0.6)
    own = base.with_values({"wear.run_in_level": "archard_K", "wear.archard_K": K})
    assert study_mechanism_mass_loss_mg(metrics, own.wear) == pytest.approx(ppr.mass_loss_mg(run, 0.6, K)[0], rel=0.01)
    assert study_key(Study()) == study_key(Study().with_values({"wear.run_in_level": "paper_smooth_rate"}))
    assert study_key(Study()) != study_key(Study().with_values({"wear.run_in_level": "archard_K"}))


def _rows(kinds: list[str]) -> list[Study]:
    return [Study().with_values({"plate.kind": k}) for k in kinds]


def test_the_scale_is_fitted_on_the_reference_rows_and_the_others_predicted_at_it():
    """Two smooth rows (proportional to K) and two bumped rows growing as c^1.2: the factor is the
    smooth rows' weighted ratio, the bumped rows are their curve at it (not c x their value), and
    their residual's uncertainty carries var(c) through the derivative 1.2 B c^0.2; the same
    predictions as a plain array would be scaled linearly (the old, wrong answer for such a law)."""
    y = np.array([30.0, 60.0, 17.0, 25.0])
    s = np.array([1.0, 2.0, 0.5, 0.8])
    smooth, bumped = np.array([1.0, 2.0]), np.array([0.4, 0.6])

    def at_scale(name: str, factor: float) -> np.ndarray:
        assert name == ARCHARD_K.name
        return np.concatenate([factor * smooth, bumped * factor**1.2])

    raw = with_scale_response(at_scale(ARCHARD_K.name, 1.0), at_scale)
    calibrate = Calibrator(y, s, ["mass_loss_mg"] * 4, _rows(["smooth", "smooth", "bumped", "bumped"]))
    cal = calibrate(raw)
    w = 1.0 / s[:2] ** 2
    c = float(np.sum(w * y[:2] * smooth) / np.sum(w * smooth**2))
    var_c = 1.0 / float(np.sum(w * smooth**2))
    assert cal.fits[0].factor == pytest.approx(c, rel=1e-12)
    assert cal.predictions[2:] == pytest.approx(bumped * c**1.2, rel=1e-12)
    slope = 1.2 * bumped * c**0.2
    assert cal.u_total[2:] == pytest.approx(np.sqrt(s[2:] ** 2 + var_c * slope**2), rel=1e-5)
    cov = np.diag(s[2:] ** 2) + var_c * np.outer(slope, slope)
    r_ref = (y[:2] - c * smooth) / s[:2]
    r = y[2:] - bumped * c**1.2
    assert cal.chi2 == pytest.approx(float(r_ref @ r_ref + r @ np.linalg.solve(cov, r)), rel=1e-5)
    linear = calibrate(np.asarray(raw, float))
    assert linear.predictions[2:] == pytest.approx(bumped * c, rel=1e-12)
    # leaving a smooth row out: the other calibrates, the left-out one is predicted at that factor
    keep = np.array([False, True, True, True])
    assert calibrate(raw, keep).predictions[0] == pytest.approx(smooth[0] * y[1] / smooth[1], rel=1e-12)
    # no reference row kept (leave-one-out of a single smooth row): the factor is fitted on the bumped
    # rows' own curves, not as a ratio (noise-free bumped data at c0 = 7 give c0 back)
    exact = np.concatenate([y[:2], bumped * 7.0**1.2])
    only_bumped = Calibrator(exact, s, ["mass_loss_mg"] * 4, _rows(["smooth", "smooth", "bumped", "bumped"]))
    refit = only_bumped(raw, np.array([False, False, True, True]))
    assert refit.fits[0].factor == pytest.approx(7.0, rel=1e-5)
    assert refit.predictions[:2] == pytest.approx(7.0 * smooth, rel=1e-5)


def test_a_reference_row_that_is_not_proportional_to_its_scale_is_refused():
    raw_values = np.array([1.0, 0.5])

    def at_scale(name: str, factor: float) -> np.ndarray:
        return raw_values * factor**1.1  # the smooth row too: a library error, not a fit

    calibrate = Calibrator(np.array([3.0, 1.0]), np.ones(2), ["mass_loss_mg"] * 2, _rows(["smooth", "bumped"]))
    with pytest.raises(ValueError, match="reference rows 0 are not proportional"):
        calibrate(with_scale_response(raw_values, at_scale))


def test_a_product_of_signatures_keeps_the_rows_at_any_scale_factor():
    """On the curve path a candidate on top of others is the product of relative signatures; the
    factor nonlinear in K keeps its dependence (its rows at f times the others' ratios)."""
    base = np.array([1.0, 2.0, 4.0])
    other = np.array([1.0, 3.0, 2.0])  # a linear effect: its ratio does not depend on the factor

    def at_scale(name: str, factor: float) -> np.ndarray:
        return np.array([1.0, 1.5, 2.5]) * factor**1.3

    nonlinear = with_scale_response(at_scale("archard_K", 1.0), at_scale)
    out = selection.product([(nonlinear, base), (other, base)], base)
    assert scale_response(out) is not None
    assert np.asarray(out) == pytest.approx(np.array([1.0, 1.5, 2.5]) * other / base)
    assert scale_response(out)("archard_K", 2.0) == pytest.approx(at_scale("archard_K", 2.0) * other / base)
    assert scale_response(selection.product([(other, base)], base)) is None
    assert scale_response(np.asarray(nonlinear) * 2.0) is None  # arithmetic drops it: product carries it


def test_the_run_in_effect_is_post_processing_needs_smooth_and_bumped_mass_loss_and_is_adopted_alone():
    effect = LIBRARY["wear_run_in"]
    assert effect.exact and effect.scale_nonlinear
    study = effect.apply(Study(), 0.4)
    assert study.wear.mechanisms == ("pressure_power_run_in",)
    assert study.wear.run_in_level == "archard_K" and study.wear.pressure_exponent == 0.4
    only_bumped = pd.DataFrame({"kind": ["sliding"], "response": ["mass_loss_mg"], "plate_kind": ["bumped"]})
    assert "needs a smooth plate's mass loss" in effect.why_not(Study(), only_bumped)
    both = pd.DataFrame({"kind": ["sliding"] * 2, "response": ["mass_loss_mg"] * 2, "plate_kind": ["smooth", "bumped"]})
    assert effect.why_not(Study(), both) is None
    # it writes the pressure law's fields: never combined with it (selection.conflict)
    assert selection.conflict(effect, LIBRARY["wear_pressure_power"])


def test_a_weighing_time_is_read_from_the_run_not_part_of_it():
    """An interrupted weighing at 24 h of a condition reuses its 240 h run: the row's run is built at
    the base study's duration and the Archard loss scales linearly to the row's (the run-in reads its
    level curves at K x T: the test above)."""
    from types import SimpleNamespace

    from bionic.reconcile.responses import two_body_mass_loss_mg
    from bionic.reconcile.simulate import Simulator

    base = Study()
    sim = Simulator(SimpleNamespace(study=base))  # type: ignore[arg-type]
    row = base.with_values({"wear.test_duration_h": 24.0, "plate.kind": "smooth"})
    assert sim.run_study(row) == base.with_values({"plate.kind": "smooth"})
    metrics = {
        "archard_mass_loss_mg": 10.0,
        "archard_volume_m3": 1e-12,
        "archard_K": base.wear.archard_K,
        "hardness_Pa": base.wear.hardness_Pa,
        "finnie_integral_N_m": 0.0,
        "test_duration_h": base.wear.test_duration_h,
    }
    assert two_body_mass_loss_mg(metrics, row) == pytest.approx(10.0 * 24.0 / base.wear.test_duration_h)
