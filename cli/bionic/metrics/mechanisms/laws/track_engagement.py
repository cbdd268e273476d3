"""track_engagement: abrasive (soft-abrasive micro-cutting / ploughing) engagement that grows with
the continuous sliding length s of a contact track: dV = K/H Fn ds (1 - exp(-s / lambda)).

A track is one bump touched without interruption (any stalk sphere), or one slice on the flat
plate touching without interruption (`contacts.track_lengths`); it restarts when contact is lost
(the stalk leaves the bump): a groove that is interrupted must be re-engaged.  lambda -> 0 is
Archard.  docs/wear-mechanisms.md has the argument and the measurements.

numpy is imported inside the functions (the declaration is read at CLI start-up).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

from bionic.metrics.mechanisms.registry import Parameter, WearLaw, register
from bionic.units import MM

if TYPE_CHECKING:  # pragma: no cover
    import numpy as np
    import pandas as pd

    from bionic.metrics.mechanisms.contacts import RunContacts

#: the engagement length lambda (study wear.engagement_length_mm; curve grid in mm, 0 = Archard)
ENGAGEMENT_LENGTH = Parameter(
    field="engagement_length_mm",
    symbol="lambda",
    unit="mm",
    low=0.0,
    high=100.0,
    neutral=0.0,
    grid=(0.0, 0.03, 0.1, 0.3, 0.5, 1.0, 2.0, 3.0, 5.0),
    token="l",
    setup_key="engagement_length_m",
    si_scale=MM,
)


def engagement(s_m: np.ndarray, engagement_length_m: float, ds_m: np.ndarray | float = 0.0) -> np.ndarray:
    """Abrasive engagement of a sample that slides from s to s + ds on its track, evaluated at
    the middle of that sliding: 1 - exp(-(s + ds/2) / lambda) (lambda <= 0: 1, Archard).

    The midpoint (not the start s: that gave the first sample of every track zero weight, and
    the median bump track is 3 samples) makes the sum over samples a second-order quadrature of
    the track's integral: the error falls 4x per doubling of the contact sampling rate
    (tests/unit/test_wear_evolving.py)."""
    import numpy as np

    s = np.asarray(s_m, float)
    if engagement_length_m <= 0:
        return np.ones_like(s)
    return 1.0 - np.exp(-(s + 0.5 * np.asarray(ds_m, float)) / engagement_length_m)


def sample_slide_m(tracks: pd.DataFrame, sample_dt_s: float) -> np.ndarray:
    """Per row of a track table: how far its track slides during that sample, ds = the track's
    force-weighted slip x the sample interval (the increment `contacts.track_lengths` adds to s)."""
    import numpy as np

    if tracks.empty:
        return np.zeros(0)
    fn = tracks["fn_N"].to_numpy(float)
    fv = fn * tracks["slip_m_per_s"].to_numpy(float)
    keys = [tracks["track"], tracks["step"]]
    fn_sum = _group_sum(fn, tracks.index, keys)
    fv_sum = _group_sum(fv, tracks.index, keys)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(fn_sum > 0, fv_sum / fn_sum, 0.0) * sample_dt_s


def _group_sum(values: np.ndarray, index: pd.Index, keys: list[pd.Series]) -> np.ndarray:
    """Sum of ``values`` over the rows sharing ``keys``, broadcast back to every row."""
    import pandas as pd

    return pd.Series(values, index=index).groupby(keys).transform("sum").to_numpy(float)


def track_engagement_volume_m3(
    tracks: pd.DataFrame, steps: np.ndarray, sample_dt_s: float, K: float, H_Pa: float, engagement_length_m: float
) -> float:
    """K/H sum Fn v_slip (1 - exp(-s_mid/lambda)) dt over the contact samples at ``steps``
    (s_mid: the track length at the middle of the sample's sliding, `engagement`)."""
    import numpy as np

    _, power = engaged_power(tracks, steps, sample_dt_s, engagement_length_m)
    return float(K / H_Pa * np.sum(power) * sample_dt_s)


def engaged_power(
    tracks: pd.DataFrame, steps: np.ndarray, sample_dt_s: float, engagement_length_m: float
) -> tuple[pd.DataFrame, np.ndarray]:
    """The track rows at ``steps`` and each one's Fn v_slip (1 - exp(-s_mid/lambda)) [W]: the law's
    volume is K/H x their sum x dt, a body's share the sum over its rows."""
    import numpy as np

    t = tracks[tracks["step"].isin(np.asarray(steps))]
    g = engagement(t["s_m"].to_numpy(), engagement_length_m, sample_slide_m(t, sample_dt_s))
    return t, t["fn_N"].to_numpy() * t["slip_m_per_s"].to_numpy() * g


# ---- one run ----------------------------------------------------------------------------------


def mass_loss_mg(run: RunContacts, engagement_length_m: float, K: float | None = None) -> float:
    """Mass loss [mg] over the test at engagement length lambda [m] (the run's K unless given)."""
    return run.to_mg(
        track_engagement_volume_m3(
            run.tracks, run.steady_steps, run.sample_dt_s, run.coefficient(K), run.H_Pa, engagement_length_m
        )
    )


def calibrated_ratio(
    smooth: RunContacts, bumped: RunContacts, engagement_length_m: float, smooth_mg: float
) -> dict[str, float]:
    """Bumped / smooth at lambda [m] with K calibrated on the smooth run (linear in K)."""
    s = mass_loss_mg(smooth, engagement_length_m)
    K_cal = smooth.K * smooth_mg / s
    b = mass_loss_mg(bumped, engagement_length_m, K_cal)
    return {"ratio": b / smooth_mg, "K": K_cal, "bumped_mg": b}


def height_left_fraction(run: RunContacts, engagement_length_m: float) -> float:
    """The least fraction of its height a touched bump keeps at the end of the test, with K set so
    the smooth plate under this run's stalk wears at the paper's rate (its flat track never breaks:
    Archard on `pressure_power.smooth_plate_mass_mg` at m = 1).  The rate does not depend on the
    cap's shape (m = 1), so each bump's share of the run times the test is its worn volume."""
    import math

    import numpy as np

    from bionic.geometry.cap import worn_depth_m
    from bionic.metrics.mechanisms.laws.pressure_power import paper_calibrated_K

    if not run.has_smooth_plate:
        return math.nan  # a set-up without the smooth plate's inputs (hand-made)
    h0 = run.geometry.bump_height_m
    t, power = engaged_power(run.tracks, run.steady_steps, run.sample_dt_s, engagement_length_m)
    on_bump = (t["body"] > 0).to_numpy()
    if h0 <= 0 or not on_bump.any():
        return 1.0
    rate = paper_calibrated_K(run, 1.0) / run.H_Pa * power * run.sample_dt_s
    per_bump = np.bincount(t["body"].to_numpy()[on_bump].astype(int), weights=rate[on_bump])
    volumes = per_bump[per_bump > 0] / run.steady_time_s * run.duration_s
    depths = worn_depth_m(volumes, run.geometry.bump_radius_m, h0)
    return float(1.0 - np.max(depths) / h0) if len(depths) else 1.0


def study_metrics(run: RunContacts, values: Mapping[str, float]) -> dict[str, float]:
    """Its study column at the study's lambda."""
    return {LAW.study_column: mass_loss_mg(run, values[ENGAGEMENT_LENGTH.setup_key])}


LAW = register(
    WearLaw(
        name="track_engagement",
        title="abrasive engagement growing with the track length",
        label="Mass loss, track engagement (study's lambda)",
        spread_pct=30.9,  # bench/wear_discretisation.py, midpoint track weights (was 32 % at sample starts)
        parameter=ENGAGEMENT_LENGTH,
        study_column="wear_track_engagement_mass_loss_mg",
        curve_label="Mass loss, track engagement",
        curve=mass_loss_mg,
        height_left=height_left_fraction,
        study_metrics=study_metrics,
        calibrated_ratio=calibrated_ratio,
    )
)
