"""Any wear law's volume rate per plate body (0 = flat plate, k = bump k-1) from one run's
contact data: what a stage of the evolving-wear loop takes off each bump (docs/wear-evolving.md).

Why per body works for every law: each law is a sum over contact patches (pressure laws) or
contact samples (track engagement, Archard) and every patch and sample belongs to one body, so
the law on the body's own patches and tracks is that body's share, and the shares add up to the
law's total (tests/unit/test_wear_evolving.py)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from bionic.metrics.mechanisms.contacts import RunContacts

#: a law's mass loss [mg] over the test on a run (its parameter and K bound by the caller)
MassLoss = Callable[["RunContacts"], float]


def body_contacts(run: RunContacts, body: int) -> RunContacts:
    """The run's contact data of one body only (same time base, geometry and K)."""
    return replace(run, patches=run.patches[run.patches["body"] == body], tracks=run.tracks[run.tracks["body"] == body])


def body_rates_m3_per_s(run: RunContacts, mass_loss: MassLoss, n_bumps: int) -> np.ndarray:
    """Volume rate [m^3/s] of the law on each body (index 0 flat plate, k bump k-1): the law's
    test mass loss on the body's contacts / (density x test duration); 0 for untouched bodies."""
    rates = np.zeros(n_bumps + 1)
    touched = set(run.patches["body"].astype(int)) | set(run.tracks["body"].astype(int))
    per_s = 1.0 / (run.density_kg_per_m3 * 1.0e6 * run.duration_s)
    for body in sorted(b for b in touched if 0 <= b <= n_bumps):
        rates[body] = mass_loss(body_contacts(run, body)) * per_s
    return rates
