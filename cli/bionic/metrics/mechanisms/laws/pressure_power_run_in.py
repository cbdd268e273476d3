"""pressure_power_run_in: the pressure power law with the bump caps wearing flat as the test goes on.

Per bump, dV/dt = its simulated rate re-evaluated on a cap whose worn top is a plateau of radius
r(h) = sqrt(2 R h - h^2) (a line contact of the mean chord pi r / 2 once that is longer than the
Hertz ellipse), integrated over the test duration with K calibrated; a law integrated on the
initial geometry for 240 h is not consistent with the ~0.3 mm flattening the measured mass
implies (paper digest, "Scale facts for wear").  No response curve: it is nonlinear in K and
costs an ODE per value.

numpy/pandas/scipy are imported inside the functions (the declaration is read at CLI start-up).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING

from bionic.metrics.mechanisms.laws.pressure_power import (
    PRESSURE_EXPONENT,
    ellipse_pressure_factor,
    line_pressure_integral,
    pressure_power_volume_m3,
)
from bionic.metrics.mechanisms.laws.pressure_power import mass_loss_mg as pressure_power_mg
from bionic.metrics.mechanisms.registry import WearLaw, register

if TYPE_CHECKING:  # pragma: no cover
    import numpy as np
    import pandas as pd

    from bionic.geometry import hertz
    from bionic.metrics.mechanisms.contacts import ContactGeometry, RunContacts


def worn_bump_pressure_integral(
    force_N: np.ndarray, h_m: float, geometry: ContactGeometry, m: float, unit: hertz.EllipticalContact | None = None
) -> np.ndarray:
    """int p^m dA of the stalk on a bump whose top is worn flat by h: the plateau of radius
    r = sqrt(2 R h - h^2) carries a line contact over its mean chord pi r / 2 once that is longer
    than the initial Hertz ellipse (2a); below that the spherical Hertz contact holds.  ``unit``:
    the 1 N cylinder-on-sphere ellipse (computed if not given)."""
    import numpy as np

    from bionic.geometry import hertz

    F = np.clip(np.asarray(force_N, float), 0.0, None)
    if unit is None:
        unit = hertz.cylinder_on_sphere(1.0, geometry.stalk_radius_m, geometry.bump_radius_m, geometry.E_eq_bump_Pa)
    scale = F ** (1.0 / 3.0)
    sphere = (
        math.pi
        * unit.semi_major_m
        * unit.semi_minor_m
        * scale**2
        * (unit.max_pressure_Pa * scale) ** m
        * ellipse_pressure_factor(m)
    )
    if h_m <= 0:
        return sphere
    R = geometry.bump_radius_m
    chord = math.pi * math.sqrt(max(2.0 * R * h_m - h_m * h_m, 0.0)) / 2.0
    line = line_pressure_integral(F, np.full(len(F), chord), geometry.stalk_radius_m, geometry.E_eq_bump_Pa, m)
    return np.where(chord > 2.0 * unit.semi_major_m * scale, line, sphere)


def run_in_bump_volumes_m3(
    patches: pd.DataFrame,
    geometry: ContactGeometry,
    steady_time_s: float,
    sample_dt_s: float,
    K: float,
    H_Pa: float,
    m: float,
    duration_s: float,
) -> pd.Series:
    """Per-bump worn volume after ``duration_s`` of the test with the caps wearing flat.

    The simulated samples of a bump (force, slip, how often it is touched) are taken as its
    steady duty; only the cap shape changes with its worn volume V (h = cap height of V).
    dV/dt = K / H^m sum_samples v int p^m dA(F, h) dt_sample / T_steady, integrated by scipy
    (LSODA); at m = 1 the rate does not depend on h (Archard)."""
    import numpy as np
    import pandas as pd
    from scipy import integrate

    from bionic.geometry import hertz
    from bionic.metrics.mechanisms.contacts import cap_height_m

    bumps = patches[patches["body"] > 0]
    if bumps.empty:
        return pd.Series(dtype=float)
    ids, index = np.unique(bumps["body"].to_numpy().astype(int), return_inverse=True)
    F = np.clip(bumps["force_N"].to_numpy(), 0.0, None)
    v = bumps["slip_m_per_s"].to_numpy()
    R, h_max = geometry.bump_radius_m, geometry.bump_height_m
    scale = K / H_Pa**m * sample_dt_s / steady_time_s
    unit = hertz.cylinder_on_sphere(1.0, geometry.stalk_radius_m, R, geometry.E_eq_bump_Pa)
    cube = F ** (1.0 / 3.0)
    sphere = v * (
        math.pi
        * unit.semi_major_m
        * unit.semi_minor_m
        * cube**2
        * (unit.max_pressure_Pa * cube) ** m
        * ellipse_pressure_factor(m)
    )
    E, Rs = geometry.E_eq_bump_Pa, geometry.stalk_radius_m
    half_length = 2.0 * unit.semi_major_m * cube  # the initial ellipse's length 2a

    def rates(volumes: np.ndarray) -> np.ndarray:
        """Worn-cap rate of every bump (vectorised over all its samples; `worn_bump_pressure_integral`)."""
        h = cap_height_m(np.clip(volumes, 0.0, None), R, h_max)[index]
        chord = math.pi * np.sqrt(np.clip(2.0 * R * h - h * h, 0.0, None)) / 2.0
        line = v * line_pressure_integral(F, chord, Rs, E, m)
        per_sample = np.where((h > 0) & (chord > half_length), line, sphere)
        return scale * np.bincount(index, weights=per_sample, minlength=len(ids))

    if abs(m - 1.0) < 1e-12:
        return pd.Series(rates(np.zeros(len(ids))) * duration_s, index=ids)
    sol = integrate.solve_ivp(
        lambda t, v: rates(v), (0.0, duration_s), np.zeros(len(ids)), method="LSODA", rtol=1e-4, atol=1e-18
    )
    return pd.Series(sol.y[:, -1], index=ids)


# ---- one run ----------------------------------------------------------------------------------


def mass_loss_mg(run: RunContacts, m: float, K: float | None = None) -> tuple[float, float]:
    """(mass loss over the test with the caps wearing flat [mg], largest cap height worn [m])."""
    import numpy as np

    from bionic.metrics.mechanisms.contacts import cap_height_m

    K = run.coefficient(K)
    flat = run.patches[run.patches["body"] == 0]
    v_flat = (
        pressure_power_volume_m3(flat, run.geometry, run.sample_dt_s, K, run.H_Pa, m)
        / run.steady_time_s
        * run.duration_s
    )
    bumps = run_in_bump_volumes_m3(
        run.patches, run.geometry, run.steady_time_s, run.sample_dt_s, K, run.H_Pa, m, run.duration_s
    )
    h = cap_height_m(bumps.to_numpy(), run.geometry.bump_radius_m, run.geometry.bump_height_m) if len(bumps) else [0.0]
    return run.to_mg(v_flat + float(bumps.sum()), over_test=True), float(np.max(h))


def calibrated_ratio(smooth: RunContacts, bumped: RunContacts, m: float, smooth_mg: float) -> dict[str, float]:
    """K found on the smooth run (its rate does not depend on the caps), the run-in integrated with it."""
    s = pressure_power_mg(smooth, m)
    K_cal = smooth.K * smooth_mg / s
    b, h = mass_loss_mg(bumped, m, K_cal)
    return {"ratio": b / smooth_mg, "K": K_cal, "bumped_mg": b, "cap_height_max_m": h}


def study_metrics(run: RunContacts, values: Mapping[str, float]) -> dict[str, float]:
    """Its study column and the largest cap height worn at the study's m."""
    mass, h_max = mass_loss_mg(run, values[PRESSURE_EXPONENT.setup_key])
    return {LAW.study_column: mass, "wear_pressure_power_run_in_cap_height_max_m": h_max}


def _hardness_exponent(m: float) -> float:
    return m


LAW = register(
    WearLaw(
        name="pressure_power_run_in",
        title="pressure power law with the caps wearing flat (run-in)",
        label="Mass loss, pressure power law with run-in",
        spread_pct=10.9,
        parameter=PRESSURE_EXPONENT,
        study_column="wear_pressure_power_run_in_mass_loss_mg",
        study_metrics=study_metrics,
        calibrated_ratio=calibrated_ratio,
        hardness_exponent=_hardness_exponent,
    )
)
