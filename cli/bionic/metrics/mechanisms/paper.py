"""The parameter at which a mechanism gives the paper's bumped / smooth ratio (51.3 / 142.5 mg).

Why: the headline number of every wear law is "which parameter value gives the paper's -64 %";
the discretisation and seed benches and `bionic sensitivity` (how far that value moves with the
inputs the paper does not report) all find it the same way, so it is one function here.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from bionic.metrics.mechanisms.contacts import RunContacts
from bionic.metrics.mechanisms.evaluate import calibrated_ratio
from bionic.metrics.mechanisms.registry import PAPER_BUMPED_MG, PAPER_SMOOTH_MG

#: searched range [SI] of each law's parameter and whether the search is on a log scale (an
#: engagement length spans decades; lambda -> 0 is Archard, so the log range starts at 1 um)
PAPER_SEARCH: dict[str, tuple[float, float, bool]] = {
    "pressure_power": (0.0, 1.0, False),
    "pressure_power_run_in": (0.0, 1.0, False),
    "track_engagement": (1e-6, 1e-1, True),
}


def paper_parameter(smooth: RunContacts, bumped: RunContacts, mechanism: str) -> float:
    """The mechanism parameter [SI] at which the calibrated bumped / smooth ratio is the paper's
    51.3 / 142.5 (NaN if it is not reached inside the searched range, `PAPER_SEARCH`)."""
    from scipy.optimize import brentq

    if mechanism not in PAPER_SEARCH:
        raise ValueError(f"paper_parameter: no search range for {mechanism!r}; known: {', '.join(PAPER_SEARCH)}")
    target = PAPER_BUMPED_MG / PAPER_SMOOTH_MG
    lo, hi, log = PAPER_SEARCH[mechanism]

    def gap(value: float) -> float:
        return calibrated_ratio(smooth, bumped, mechanism, value)["ratio"] - target

    f: Callable[[float], float] = (lambda q: gap(math.exp(q))) if log else gap
    a, b = (math.log(lo), math.log(hi)) if log else (lo, hi)
    fa, fb = f(a), f(b)
    if not (math.isfinite(fa) and math.isfinite(fb)) or fa * fb >= 0:
        return math.nan
    root = float(brentq(f, a, b, xtol=1e-4))
    return math.exp(root) if log else root
