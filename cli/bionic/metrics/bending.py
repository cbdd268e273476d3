"""Three-point bending metrics: the slope of the linear part and the paper's Eq. (2).

E = F L^3 / (48 S I): F the midspan load, L the support span, S the midspan deflection, I the
second moment of area of the section the study names (solid-equivalent or hollow).  F/S is the
slope of a straight line fitted to the loading curve between two fractions of the peak force
(the linear part: after the first-contact transient, before the peak).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from bionic.errors import EngineOutputError


@dataclass
class BendingCurve:
    """Samples of one bending run (SI units)."""

    step: np.ndarray
    force_N: np.ndarray  # force on the indenter (upward, from the stalk)
    support_force_N: np.ndarray  # force on both supports (negative: the stalk pushes down)
    deflection_m: np.ndarray  # midspan deflection of the stalk's axis relative to the supports
    indenter_travel_m: np.ndarray  # crosshead travel (includes contact compliance)
    timestep_s: float

    def to_frame(self) -> pd.DataFrame:
        return pd.DataFrame(
            {
                "time_s": self.step * self.timestep_s,
                "force_N": self.force_N,
                "support_force_N": self.support_force_N,
                "deflection_m": self.deflection_m,
                "indenter_travel_m": self.indenter_travel_m,
            }
        )


def fit_window(force_N: np.ndarray, fraction: tuple[float, float]) -> np.ndarray:
    """Indices of the loading samples (up to the peak) with force in the given fractions of the peak."""
    peak_index = int(np.argmax(force_N))
    peak = float(force_N[peak_index])
    low, high = fraction
    index = np.arange(peak_index + 1)
    chosen = index[(force_N[: peak_index + 1] >= low * peak) & (force_N[: peak_index + 1] <= high * peak)]
    return chosen


def bending_metrics(
    curve: BendingCurve, span_m: float, second_moment_m4: float, fit_force_fraction: tuple[float, float] = (0.2, 0.9)
) -> dict[str, float]:
    """Slope, E_eq (Eq. 2) and quality numbers of one force-deflection curve."""
    force, deflection = np.asarray(curve.force_N, float), np.asarray(curve.deflection_m, float)
    if len(force) < 10 or not np.isfinite(force).all() or not np.isfinite(deflection).all():
        raise EngineOutputError("bending curve: fewer than 10 finite samples")
    peak = float(force.max())
    if peak <= 0:
        raise EngineOutputError("bending curve: the indenter never touched the stalk (peak force <= 0)")
    window = fit_window(force, fit_force_fraction)
    if len(window) < 8:
        raise EngineOutputError(
            f"bending curve: only {len(window)} samples in the fit window {fit_force_fraction} of the "
            f"peak force; record more samples or a longer travel"
        )
    from scipy import stats  # here, not at import: scipy.stats costs ~1.5 s and `bionic bend` validates first

    fit = stats.linregress(deflection[window], force[window])
    slope = float(fit.slope)
    if slope <= 0:
        raise EngineOutputError(f"bending curve: non-positive slope {slope:g} N/m on the linear part")
    half = len(window) // 2
    lower = stats.linregress(deflection[window[:half]], force[window[:half]]).slope
    upper = stats.linregress(deflection[window[half:]], force[window[half:]]).slope
    crosshead = stats.linregress(np.asarray(curve.indenter_travel_m)[window], force[window]).slope
    factor = span_m**3 / (48.0 * second_moment_m4)
    return {
        "E_eq_Pa": slope * factor,
        "E_eq_stderr_Pa": float(fit.stderr) * factor,
        "stiffness_N_per_m": slope,
        "stiffness_r2": float(fit.rvalue**2),
        "linearity_ratio": float(upper / lower) if lower > 0 else float("nan"),
        "crosshead_stiffness_N_per_m": float(crosshead),
        "E_eq_crosshead_Pa": float(crosshead) * factor,
        "span_m": float(span_m),
        "second_moment_m4": float(second_moment_m4),
        "peak_force_N": peak,
        "max_deflection_m": float(deflection.max()),
        "fit_points": int(len(window)),
        "fit_force_low_N": float(force[window].min()),
        "fit_force_high_N": float(force[window].max()),
    }
