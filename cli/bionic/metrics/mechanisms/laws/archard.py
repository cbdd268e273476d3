"""archard: plain linear Archard, dV = K/H Fn ds, the law every other one reduces to at its
neutral parameter.  Its wear column is the run's mass_loss_mg (metrics.wear, with the Finnie
term); here it is evaluated on the continuum patches (= pressure_power at m = 1) for the
calibrated bumped/smooth ratio and the patch check ``wear_archard_patch_mass_loss_mg``.  Not a
``wear.mechanisms`` choice: it is always computed.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

from bionic.metrics.mechanisms.laws import pressure_power
from bionic.metrics.mechanisms.registry import ARCHARD_COLUMN, WearLaw, register

if TYPE_CHECKING:  # pragma: no cover
    from bionic.metrics.mechanisms.contacts import RunContacts


def mass_loss_mg(run: RunContacts, K: float | None = None) -> float:
    """Archard mass loss [mg] over the test on the run's patches."""
    return pressure_power.mass_loss_mg(run, 1.0, K)


def calibrated_ratio(smooth: RunContacts, bumped: RunContacts, value: float, smooth_mg: float) -> dict[str, float]:
    """Bumped / smooth (no parameter: ``value`` is ignored); K calibrated on the smooth run."""
    s, b = mass_loss_mg(smooth), mass_loss_mg(bumped)
    K_cal = smooth.K * smooth_mg / s
    return {"ratio": b / s, "K": K_cal, "bumped_mg": b * smooth_mg / s}


def study_metrics(run: RunContacts, values: Mapping[str, float]) -> dict[str, float]:
    """The patch Archard mass loss (a check: equals the run's Archard mass loss)."""
    return {"wear_archard_patch_mass_loss_mg": mass_loss_mg(run)}


LAW = register(
    WearLaw(
        name="archard",
        title="plain Archard",
        label="Mass loss over the test duration",
        spread_pct=1.3,
        study_column=ARCHARD_COLUMN,
        selectable=False,
        study_metrics=study_metrics,
        calibrated_ratio=calibrated_ratio,
    )
)
