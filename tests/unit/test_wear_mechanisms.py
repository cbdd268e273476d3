"""Wear mechanisms from contact data (metrics/mechanisms/) and the plate-independent support
metrics (metrics/sliding.py): each against an analytic result with a stated tolerance."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest
from scipy import integrate

from bionic.geometry import cap, hertz, worn
from bionic.metrics import mechanisms as mech
from bionic.metrics import sliding as sm
from bionic.metrics.mechanisms import contacts
from bionic.metrics.mechanisms.laws import pressure_power as pp
from bionic.metrics.mechanisms.laws import pressure_power_run_in as ppr
from bionic.metrics.mechanisms.laws import track_engagement as te

H = 165 * 9.80665e6
GEOMETRY = contacts.ContactGeometry(
    stalk_radius_m=2.5e-3,
    bump_radius_m=1.4875e-3,
    bump_height_m=1.4875e-3,
    E_eq_plate_Pa=1.1e8,
    E_eq_bump_Pa=1.1e8,
    slice_spacing_m=0.5e-3,
)


def contact_table(rows) -> pd.DataFrame:
    """rows of (step, atom, body, fn, slip, cx)."""
    a = np.array(rows, dtype=float)
    return pd.DataFrame(
        {
            "step": a[:, 0].astype(int),
            "atom": a[:, 1].astype(int),
            "body": a[:, 2].astype(int),
            "fn_N": a[:, 3],
            "slip_m_per_s": a[:, 4],
            "cx_m": a[:, 5],
        }
    )


# ---- Hertz pressure integrals ----------------------------------------------------------------


@pytest.mark.parametrize("m", [0.0, 0.3, 1.0, 1.7])
def test_line_pressure_integral_is_the_integral_of_the_hertz_strip(m):
    """int p^m dA of the 2-D Hertz strip vs a numerical quadrature of p0^m (1 - x^2/b^2)^(m/2)
    over the width (1e-6); at m = 1 it is the load (1e-12)."""
    P, L = 0.5, 0.05
    c = hertz.line_contact(P, L, GEOMETRY.stalk_radius_m, GEOMETRY.E_eq_plate_Pa)
    numeric = (
        L
        * integrate.quad(
            lambda x: (c.max_pressure_Pa * math.sqrt(max(0.0, 1 - (x / c.half_width_m) ** 2))) ** m,
            -c.half_width_m,
            c.half_width_m,
        )[0]
    )
    value = pp.line_pressure_integral(np.array([P]), np.array([L]), GEOMETRY.stalk_radius_m, GEOMETRY.E_eq_plate_Pa, m)[
        0
    ]
    assert value == pytest.approx(numeric, rel=1e-6)
    if m == 1.0:
        assert value == pytest.approx(P, rel=1e-12)


@pytest.mark.parametrize("m", [0.0, 0.5, 1.0])
def test_bump_pressure_integral_scales_the_unit_ellipse_like_a_direct_hertz_solution(m):
    """The scaled unit-load ellipse equals `cylinder_on_sphere` at 0.07 N (1e-9) and gives
    pi a b p0^m 2/(m+2); at m = 1 the load."""
    P = 0.07
    c = hertz.cylinder_on_sphere(P, GEOMETRY.stalk_radius_m, GEOMETRY.bump_radius_m, GEOMETRY.E_eq_bump_Pa)
    direct = math.pi * c.semi_major_m * c.semi_minor_m * c.max_pressure_Pa**m * 2 / (m + 2)
    value = pp.bump_pressure_integral(
        np.array([P]), GEOMETRY.stalk_radius_m, GEOMETRY.bump_radius_m, GEOMETRY.E_eq_bump_Pa, m
    )[0]
    assert value == pytest.approx(direct, rel=1e-9)
    if m == 1.0:
        assert value == pytest.approx(P, rel=1e-9)


def test_patches_do_not_depend_on_how_many_spheres_touch():
    """A flat stretch of 4 touching slices carried by 4 or by 8 spheres (two per slice) and a
    bump touched by 1 or 3 spheres give the same patches, so the same pressure-law volume (1e-12);
    a gap in the stretch makes two patches."""
    slice_of_atom = np.repeat(np.arange(10), 2)  # atoms 1..20, two per slice
    few = contact_table(
        [
            (10, 1, 0, 0.4, 0.2, 0),
            (10, 3, 0, 0.4, 0.2, 0),
            (10, 5, 0, 0.4, 0.2, 0),
            (10, 7, 0, 0.4, 0.2, 0),
            (10, 9, 5, 0.3, 0.2, 0),
        ]
    )
    many = contact_table(
        [(10, a, 0, 0.2, 0.2, 0) for a in range(1, 9)]
        + [(10, 9, 5, 0.1, 0.2, 0), (10, 11, 5, 0.1, 0.2, 0), (10, 13, 5, 0.1, 0.2, 0)]
    )
    p_few = contacts.contact_patches(few, slice_of_atom, 0.5e-3)
    p_many = contacts.contact_patches(many, slice_of_atom, 0.5e-3)
    assert len(p_few) == len(p_many) == 2
    assert p_few["length_m"].max() == pytest.approx(4 * 0.5e-3)
    for m in (0.0, 0.5, 1.0):
        assert pp.pressure_power_volume_m3(p_few, GEOMETRY, 1e-4, 1e-5, H, m) == pytest.approx(
            pp.pressure_power_volume_m3(p_many, GEOMETRY, 1e-4, 1e-5, H, m), rel=1e-12
        )
    gap = contact_table([(10, 1, 0, 0.4, 0.2, 0), (10, 7, 0, 0.4, 0.2, 0)])
    assert len(contacts.contact_patches(gap, slice_of_atom, 0.5e-3)) == 2


def test_pressure_power_at_m_1_is_archard_and_below_1_favours_large_contacts():
    """m = 1: K/H sum F v dt whatever the patch shapes; m < 1: the same force on a long line
    wears more than on a point (the line has the lower pressure)."""
    line = pd.DataFrame(
        {"step": [1], "body": [0], "patch": [-1], "force_N": [0.5], "slip_m_per_s": [0.2], "length_m": [0.05]}
    )
    point = line.assign(body=[3], patch=[3], length_m=[0.0])
    v_line = pp.pressure_power_volume_m3(line, GEOMETRY, 1e-3, 1e-5, H, 1.0)
    assert v_line == pytest.approx(1e-5 / H * 0.5 * 0.2 * 1e-3, rel=1e-12)
    assert pp.pressure_power_volume_m3(point, GEOMETRY, 1e-3, 1e-5, H, 1.0) == pytest.approx(v_line, rel=1e-9)
    assert pp.pressure_power_volume_m3(point, GEOMETRY, 1e-3, 1e-5, H, 0.5) < pp.pressure_power_volume_m3(
        line, GEOMETRY, 1e-3, 1e-5, H, 0.5
    )


# ---- run-in of the caps ----------------------------------------------------------------------


def test_cap_volume_and_height_are_inverse_and_the_digest_numbers_hold():
    """A 0.30 mm cap of a 2.975 mm bump is ~0.38 mm^3 (paper digest: 3 mg of steel); the inverse
    recovers h within 1e-4 relative."""
    R = 2.975e-3 / 2
    v = contacts.cap_volume_m3(np.array([0.3e-3]), R)[0]
    assert v * 7850 * 1e6 == pytest.approx(3.0, rel=0.05)
    assert contacts.cap_height_m(np.array([v]), R, R)[0] == pytest.approx(0.3e-3, rel=1e-4)


def test_run_in_at_m_1_is_archard_and_below_1_wear_grows_as_the_cap_flattens():
    """m = 1: the worn volume is rate x duration (geometry independent, 1e-9); m = 0: the rate of
    a flattened cap (larger contact) exceeds the initial one, so the run-in volume exceeds
    initial rate x duration; the worn cap stays below the bump height."""
    patches = pd.DataFrame(
        {
            "step": [1, 2],
            "body": [4, 4],
            "patch": [4, 4],
            "force_N": [0.07, 0.07],
            "slip_m_per_s": [0.2, 0.2],
            "length_m": [0.0, 0.0],
        }
    )
    dt, T, duration = 1e-4, 2e-4, 240 * 3600.0
    for m, K in ((1.0, 1e-5), (0.0, 1e-7)):  # K of the calibrated scale (K / H^m differs by m)
        initial = pp.pressure_power_volume_m3(patches, GEOMETRY, dt, K, H, m) / T * duration
        run_in = float(ppr.run_in_bump_volumes_m3(patches, GEOMETRY, T, dt, K, H, m, (duration,)).sum().iloc[0])
        if m == 1.0:
            assert run_in == pytest.approx(initial, rel=1e-9)
        else:
            assert run_in > 1.5 * initial
            h = contacts.cap_height_m(np.array([run_in]), GEOMETRY.bump_radius_m, GEOMETRY.bump_height_m)[0]
            assert 0 < h < GEOMETRY.bump_height_m
            # the same ODE by explicit Euler on the stage loop's worn-cap contact (2 %)
            volume, n = 0.0, 4000
            R = GEOMETRY.bump_radius_m
            for _ in range(n):
                c = worn.worn_depth_m(volume, R, GEOMETRY.bump_height_m)
                h0 = GEOMETRY.bump_height_m
                r_p = np.full(2, float(cap.plateau_radius_m(R, R - h0, h0 - c)) if c > 0 else 0.0)
                integral = pp.worn_bump_pressure_integral(
                    np.array([0.07, 0.07]), r_p, GEOMETRY.stalk_radius_m, R, GEOMETRY.E_eq_bump_Pa, m
                )
                volume += K / H**m * dt / T * np.sum(0.2 * integral) * duration / n
            assert run_in == pytest.approx(volume, rel=0.02)


# ---- track engagement ------------------------------------------------------------------------


def test_track_length_grows_while_in_contact_and_restarts_when_contact_is_lost():
    """A bump touched at samples 10, 20, 30, (gap), 50, 60 at 0.1 m/s with 1 ms samples: s before
    each sample is 0, 0.1, 0.2 mm, then 0, 0.1 mm after the interruption; a flat-plate contact
    that already touched while settling (step 0) is an established track (s = inf)."""
    slice_of_atom = np.arange(20)
    c = contact_table(
        [(s, 1, 7, 0.1, 0.1, 0) for s in (10, 20, 30, 50, 60)] + [(s, 5, 0, 0.1, 0.1, 0) for s in (0, 10, 20, 30)]
    )
    t = contacts.track_lengths(c, slice_of_atom, contact_every=10, sample_dt_s=1e-3, established_until_step=0)
    bump = t[t["body"] == 7].sort_values("step")
    assert bump["s_m"].to_numpy() == pytest.approx([0.0, 1e-4, 2e-4, 0.0, 1e-4], abs=1e-15)
    assert np.isinf(t.loc[t["body"] == 0, "s_m"]).all()
    # engagement: long lambda -> only the established flat track wears fully; each bump sample
    # slides 0.1 mm and is weighted at the middle of that sliding (s + 0.05 mm)
    lam = 1e-3
    v = te.track_engagement_volume_m3(t, np.array([10, 20, 30, 50, 60]), 1e-3, 1e-5, H, lam)
    g = 1 - np.exp(-(np.array([0.0, 1e-4, 2e-4, 0.0, 1e-4]) + 0.5e-4) / lam)
    expected = 1e-5 / H * 0.1 * 0.1 * 1e-3 * (g.sum() + 3)
    assert v == pytest.approx(expected, rel=1e-12)
    assert te.track_engagement_volume_m3(t, np.array([10, 20, 30, 50, 60]), 1e-3, 1e-5, H, 0.0) == pytest.approx(
        1e-5 / H * 0.1 * 0.1 * 1e-3 * 8, rel=1e-12
    )


# ---- support metrics ---------------------------------------------------------------------------


def test_prescribed_axis_follows_the_strokes():
    sched = sm.Schedule(
        timestep_s=1e-3,
        settle_steps=10,
        stroke_steps=100,
        strokes=3,
        sample_every=10,
        contact_every=10,
        speed_m_per_s=0.01,
    )
    y = sm.prescribed_axis_y_m(sched, np.array([0, 10, 60, 110, 160, 210, 260, 310]), -0.5e-3)
    assert y == pytest.approx(np.array([-0.5, -0.5, 0.0, 0.5, 0.0, -0.5, 0.0, 0.5]) * 1e-3, abs=1e-15)


def test_rigid_stalk_rests_on_the_nearest_bump_row():
    """Two bump rows at y = 0 and y = 2 mm: a rigid cylinder at y = 0.5 mm rests on row 0 only,
    at y = 1 mm (midway) on both; far from the bumps on the flat plate (none)."""
    centres = np.array([[0.0, 0.0, 0.0], [3e-3, 2e-3, 0.0]])
    touch = sm.rigid_stalk_contacts(np.array([0.5e-3, 1e-3, 10e-3]), centres, 1.5e-3, 2.5e-3)
    assert touch.tolist() == [[True, False], [True, True], [False, False]]
    ride = sm.rigid_ride_height_m(np.array([0.0, 1e-3, 10e-3]), centres, 1.5e-3, 2.5e-3)
    assert ride == pytest.approx([4e-3, math.sqrt(16e-6 - 1e-6), 2.5e-3], rel=1e-12)


def test_support_metrics_mean_the_same_on_both_plates():
    """Smooth plate with full line contact: contact time 1, never airborne; a sample without any
    contact counts as airborne on both plates; a bump in reach touched half of the samples has
    duty cycle 0.5."""
    bins = sm.support_bins_x_m(np.array([]), 10e-3, 5e-3)
    assert bins.tolist() == pytest.approx([-10e-3, -5e-3, 0.0, 5e-3, 10e-3])
    steps = np.array([10, 20, 30, 40])
    line = contact_table(
        [(s, a, 0, 0.1, 0.2, x) for s in (10, 20, 30) for a, x in enumerate(np.linspace(-10e-3, 10e-3, 21))]
    )
    smooth = sm.support_metrics(line, steps, np.zeros(4), np.zeros((0, 3)), 0.0, 2.5e-3, 10e-3, bins)
    assert smooth["airborne_fraction"] == pytest.approx(0.25)
    assert smooth["contact_time_fraction"] == pytest.approx(0.75)
    centres = np.array([[0.0, 0.0, 0.0]])
    bumped = contact_table([(10, 1, 1, 0.3, 0.2, 0.0), (30, 1, 1, 0.3, 0.2, 0.0)])
    out = sm.support_metrics(bumped, steps, np.zeros(4), centres, 1.5e-3, 2.5e-3, 10e-3, np.array([0.0]))
    assert out["bump_duty_cycle"] == pytest.approx(0.5)
    assert out["bump_duty_cycle_rigid"] == pytest.approx(1.0)
    assert out["airborne_fraction"] == pytest.approx(0.5)
    assert out["contact_time_fraction"] == pytest.approx(0.5)


def test_curves_interpolate_log_linearly_and_select_by_the_study():
    """A curve that is exactly exponential in m is interpolated exactly; outside the grid NaN;
    no contact-data mechanism selected -> None (Archard); a calibrated curve is not rescaled."""
    metrics = {
        mech.curve_column("pressure_power", m): 4.0 * math.exp(2.0 * (m - 1.0)) for m in pp.PRESSURE_EXPONENT.grid
    }
    metrics.update({mech.curve_column("track_engagement", lam): 4.0 / (1.0 + lam) for lam in te.ENGAGEMENT_LENGTH.grid})
    assert mech.mass_loss_from_curves(metrics, "pressure_power", 0.55) == pytest.approx(4.0 * math.exp(-0.9), rel=1e-12)
    assert math.isnan(mech.mass_loss_from_curves(metrics, "pressure_power", 1.5))
    from types import SimpleNamespace

    metrics.update(archard_K=1e-5, hardness_Pa=H)
    wear = lambda names, m=1.0, lam=0.0, K=1e-5, Hs=H: SimpleNamespace(  # noqa: E731
        mechanisms=names, pressure_exponent=m, engagement_length_mm=lam, archard_K=K, hardness_Pa=Hs
    )
    assert mech.study_mechanism_mass_loss_mg(metrics, wear(("pressure_power",), 0.55)) == pytest.approx(
        4.0 * math.exp(-0.9), rel=1e-12
    )
    # K x 3 and H x 2: pressure_power scales as K / H^m, track_engagement as K / H
    assert mech.study_mechanism_mass_loss_mg(
        metrics, wear(("pressure_power",), 0.5, K=3e-5, Hs=2 * H)
    ) == pytest.approx(4.0 * math.exp(-1.0) * 3 / 2**0.5, rel=1e-12)
    assert mech.study_mechanism_mass_loss_mg(
        metrics, wear(("track_engagement",), lam=1.0, K=3e-5, Hs=2 * H)
    ) == pytest.approx(2.0 * 1.5, rel=1e-12)
    assert mech.study_mechanism_mass_loss_mg(metrics, wear(())) is None
    # weighed at 24 h of a run made for 240 h: a law linear in time scales by 0.1 (the run does not change)
    at_24h = wear(("track_engagement",), lam=1.0)
    at_24h.test_duration_h = 24.0
    assert mech.study_mechanism_mass_loss_mg({**metrics, "test_duration_h": 240.0}, at_24h) == pytest.approx(0.2)
    # the run-in's curve is at K calibrated on the smooth plate's rate: the study's K and H do not scale it
    metrics.update({mech.curve_column("pressure_power_run_in", m): 50.0 + 10 * m for m in pp.PRESSURE_EXPONENT.grid})
    assert mech.study_mechanism_mass_loss_mg(
        metrics, wear(("pressure_power_run_in",), 0.5, K=3e-5, Hs=2 * H)
    ) == pytest.approx(55.0, rel=1e-12)


def test_a_run_without_any_stalk_contact_has_zero_mechanism_wear():
    """An empty contact table (the stalk rests on grit only): no patches, no tracks, zero volume."""
    empty = pd.DataFrame(columns=["step", "atom", "body", "fn_N", "slip_m_per_s", "cx_m"])
    patches = contacts.contact_patches(empty, np.arange(10), 0.5e-3)
    tracks = contacts.track_lengths(empty, np.arange(10), 10, 1e-3, 0)
    assert patches.empty and tracks.empty
    assert pp.pressure_power_volume_m3(patches, GEOMETRY, 1e-3, 1e-5, H, 0.5) == 0.0
    assert te.track_engagement_volume_m3(tracks, np.array([10, 20]), 1e-3, 1e-5, H, 1e-3) == 0.0


def test_wear_effects_are_post_processing_and_switch_the_mechanism_on():
    """The reconcile effects of the mechanisms cost no run (post only) and set wear.mechanisms and
    the parameter; at their neutral value they give the Archard mass loss."""
    from bionic.reconcile.effects import WEAR_PRESSURE_POWER, WEAR_TRACK_ENGAGEMENT

    WEAR_EFFECTS = (WEAR_PRESSURE_POWER, WEAR_TRACK_ENGAGEMENT)
    from bionic.study import load_study

    study = load_study(None)
    curves = {mech.curve_column("pressure_power", m): 4.0 * math.exp(m - 1.0) for m in pp.PRESSURE_EXPONENT.grid}
    curves.update({mech.curve_column("track_engagement", lam): 4.0 / (1.0 + lam) for lam in te.ENGAGEMENT_LENGTH.grid})
    curves.update(archard_K=study.wear.archard_K, hardness_Pa=study.wear.hardness_Pa)
    for effect in WEAR_EFFECTS:
        assert effect.exact and not effect.engine(0.5, study)
        neutral = 1.0 if effect.name == "wear_pressure_power" else 0.0
        on = effect.apply(study, neutral)
        assert on.wear.mechanisms and mech.study_mechanism_mass_loss_mg(curves, on.wear) == pytest.approx(4.0)


def test_the_ideal_smooth_plate_is_a_run_of_one_line_contact_and_calibrates_the_run_in():
    """`smooth_plate_mass_mg` is the pressure law on a run whose every sample is one line contact
    of the whole stalk (load + weight, slip = speed) (1e-12 at m = 0, 0.5, 1); the run-in's curve on
    that run is the paper's smooth rate (142.5 mg per 240 h, here over 24 h); a run without the
    smooth plate's inputs has no calibrated answer (NaN), and the ideal plate refuses it."""
    steps = np.arange(10, 110, 10)
    W, L, v, dt = 0.51, 50e-3, 0.2, 1e-3
    patches = pd.DataFrame({"step": steps, "body": 0, "patch": 0, "force_N": W, "slip_m_per_s": v, "length_m": L})
    run = contacts.RunContacts(
        patches,
        pd.DataFrame(columns=["step", "body", "track", "s_m", "fn_N", "slip_m_per_s"]),
        steps,
        dt,
        len(steps) * dt,
        GEOMETRY,
        1e-5,
        H,
        7850.0,
        24 * 3600.0,
        normal_load_N=W,
        stalk_length_m=L,
        speed_m_per_s=v,
    )
    for m in (0.0, 0.5, 1.0):
        assert pp.smooth_plate_mass_mg(run, m) == pytest.approx(pp.mass_loss_mg(run, m), rel=1e-12)
        assert ppr.calibrated_mass_loss_mg(run, m) == pytest.approx(142.5 / 10, rel=1e-9)
        assert ppr.height_left_fraction(run, m) == 1.0  # no bump touched
    assert pp.smooth_plate_mass_mg(run, 1.0) == pytest.approx(
        run.to_mg(1e-5 / H * W * v * 24 * 3600.0, over_test=True), rel=1e-12
    )
    without = replace(run, normal_load_N=math.nan, stalk_length_m=math.nan, speed_m_per_s=math.nan)
    assert math.isnan(ppr.calibrated_mass_loss_mg(without, 0.5))  # no load, length or speed: no answer
    with pytest.raises(ValueError, match="no load, stalk length or speed"):
        pp.smooth_plate_mass_mg(without, 0.5)
