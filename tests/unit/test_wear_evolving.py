"""Wear that changes the plate (docs/wear-evolving.md): the track-engagement quadrature, the
worn-cap geometry, the plate state a stage slides on, and the stage bookkeeping; each against an
analytic result with a stated tolerance."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from bionic.metrics.mechanisms import contacts
from bionic.metrics.mechanisms.laws import track_engagement as te

H = 165 * 9.80665e6


# ---- track engagement: convergence in the contact sampling rate -------------------------------


def _bump_track(n: int, track_m: float, speed_m_per_s: float, load_N: float) -> pd.DataFrame:
    """One bump touched for ``n`` consecutive samples over a track of ``track_m``: the force rises
    and falls as F0 sin(pi s / L) (sampled at the middle of each sample's sliding), constant slip."""
    dt = track_m / n / speed_m_per_s
    every = 10
    k = np.arange(n)
    return pd.DataFrame(
        {
            "step": 1000 + every * k,
            "atom": 1,
            "body": 5,
            "fn_N": load_N * np.sin(math.pi * (k + 0.5) / n),
            "slip_m_per_s": speed_m_per_s,
            "cx_m": 0.0,
        }
    ), dt


def _engagement_error(n: int, lam: float) -> float:
    """Relative error of the engine-sampled track-engagement volume of one analytic track of n
    samples against the exact integral K/H F0 int_0^L sin(pi s/L) (1 - exp(-s/lambda)) ds."""
    L, v, F0, K = 60e-6, 0.2, 0.05, 1e-5
    c, dt = _bump_track(n, L, v, F0)
    tracks = contacts.track_lengths(c, np.zeros(2, dtype=int), contact_every=10, sample_dt_s=dt)
    got = te.track_engagement_volume_m3(tracks, c["step"].to_numpy(), dt, K, H, lam)
    a, b = math.pi / L, 1.0 / lam
    exact = K / H * F0 * (2.0 / a - a * (1.0 + math.exp(-b * L)) / (a * a + b * b))
    return got / exact - 1.0


@pytest.mark.parametrize("lam", [0.03e-3, 0.1e-3])
def test_track_engagement_converges_at_second_order_in_the_sampling_rate(lam):
    """The median bump track (3 samples of 20 um at 200 mm/s): at 1x, 2x, 4x the sampling rate
    the midpoint rule's error is +3.6 / +0.85 / +0.21 % (lambda 0.03 mm; +4.3 / +1.0 / +0.26 % at
    0.1 mm), falling 4x per doubling; the start-of-sample rule it replaces was -25 / -12 / -5.7 %
    (first order, and a 1-sample track had zero wear).  Tolerances: |error| < 5 %, 1.2 %, 0.3 %,
    and each doubling divides it by 3.5-4.5."""
    errors = [_engagement_error(n, lam) for n in (3, 6, 12)]
    assert abs(errors[0]) < 0.05 and abs(errors[1]) < 0.012 and abs(errors[2]) < 0.003
    for coarse, fine in zip(errors[:-1], errors[1:]):
        assert 3.5 < coarse / fine < 4.5
    # a track touched for a single sample still wears (the start rule gave it zero weight)
    assert _engagement_error(1, lam) > -1.0 + 0.1
