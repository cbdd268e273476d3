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


def engagement(s_m: np.ndarray, engagement_length_m: float) -> np.ndarray:
    """Abrasive engagement of a track slid s: 1 - exp(-s / lambda) (lambda <= 0: 1, Archard).
    Evaluated at the middle of the sample's sliding (s + ds/2 is approximated by s; the sample
    interval is ~20 um at 200 mm/s)."""
    import numpy as np

    if engagement_length_m <= 0:
        return np.ones_like(np.asarray(s_m, float))
    return 1.0 - np.exp(-np.asarray(s_m, float) / engagement_length_m)


def track_engagement_volume_m3(
    tracks: pd.DataFrame, steps: np.ndarray, sample_dt_s: float, K: float, H_Pa: float, engagement_length_m: float
) -> float:
    """K/H sum Fn v_slip (1 - exp(-s/lambda)) dt over the contact samples at ``steps``."""
    import numpy as np

    t = tracks[tracks["step"].isin(np.asarray(steps))]
    g = engagement(t["s_m"].to_numpy(), engagement_length_m)
    return float(K / H_Pa * np.sum(t["fn_N"].to_numpy() * t["slip_m_per_s"].to_numpy() * g) * sample_dt_s)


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


def study_metrics(run: RunContacts, values: Mapping[str, float]) -> dict[str, float]:
    """Its study column at the study's lambda."""
    return {LAW.study_column: mass_loss_mg(run, values[ENGAGEMENT_LENGTH.setup_key])}


LAW = register(
    WearLaw(
        name="track_engagement",
        title="abrasive engagement growing with the track length",
        label="Mass loss, track engagement (study's lambda)",
        spread_pct=32.0,
        parameter=ENGAGEMENT_LENGTH,
        study_column="wear_track_engagement_mass_loss_mg",
        curve_label="Mass loss, track engagement",
        curve=mass_loss_mg,
        study_metrics=study_metrics,
        calibrated_ratio=calibrated_ratio,
    )
)
