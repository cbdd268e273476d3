"""pressure_power_run_in: the pressure power law with the bump caps wearing flat as the test goes on.

Per bump, dV/dt = its simulated rate re-evaluated on a cap whose worn top is a plateau of radius
r(c) = sqrt(2 R c - c^2) at worn depth c (the contact the stage loop uses on a worn cap:
`pressure_power.worn_bump_pressure_integral`), integrated over the test duration; a law
integrated on the initial geometry for 240 h is not consistent with the ~0.3 mm flattening the
measured mass implies (paper digest, "Scale facts for wear").  It is nonlinear in K (K's level sets
how far the caps wear), so its response curve is at K calibrated on the smooth plate's rate (the
paper's 142.5 mg per 240 h; `end_of_test`), with the height the most worn touched bump keeps.

numpy/pandas/scipy are imported inside the functions (the declaration is read at CLI start-up).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from bionic.metrics.mechanisms.laws.pressure_power import (
    PRESSURE_EXPONENT,
    bump_pressure_integral,
    paper_calibrated_K,
    pressure_power_volume_m3,
    worn_bump_pressure_integral,
)
from bionic.metrics.mechanisms.laws.pressure_power import mass_loss_mg as pressure_power_mg
from bionic.metrics.mechanisms.registry import LevelCurves, WearLaw, register

if TYPE_CHECKING:  # pragma: no cover
    import numpy as np
    import pandas as pd

    from bionic.metrics.mechanisms.contacts import ContactGeometry, RunContacts


def run_in_bump_volumes_m3(
    patches: pd.DataFrame,
    geometry: ContactGeometry,
    steady_time_s: float,
    sample_dt_s: float,
    K: float,
    H_Pa: float,
    m: float,
    durations_s: Sequence[float],
) -> pd.DataFrame:
    """Per-bump worn volume (rows: body id) at each of ``durations_s`` (columns, in the order
    given) of the test with the caps wearing flat; one ODE solve serves every time.

    The simulated samples of a bump (force, slip, how often it is touched) are taken as its
    steady duty; only the cap shape changes with its worn volume V (worn depth c of V, plateau
    radius sqrt(2 R c - c^2)).  The contact on the worn cap is the stage loop's
    (`pressure_power.worn_bump_pressure_integral`: the unworn ellipse, then a strip of the
    plateau's chord, then a flat punch), so this is the stage loop's limit of many stages with
    the contact duty of the initial run.  dV/dt = K / H^m sum_samples v int p^m dA dt_sample /
    T_steady, integrated by scipy (LSODA); at m = 1 the rate does not depend on the cap (Archard).
    Each bump's rate is tabulated once against its worn volume (`_rate_table`), so a solve costs
    table look-ups, not the contact law at every step."""
    import numpy as np
    import pandas as pd
    from scipy import integrate

    times = np.asarray(durations_s, float)
    bumps = patches[patches["body"] > 0]
    if bumps.empty:
        return pd.DataFrame(index=pd.Index([], dtype=int), columns=range(len(times)), dtype=float)
    ids, index = np.unique(bumps["body"].to_numpy().astype(int), return_inverse=True)
    scale = K / H_Pa**m * sample_dt_s / steady_time_s
    if abs(m - 1.0) < 1e-12:
        F = np.clip(bumps["force_N"].to_numpy(), 0.0, None)
        v = bumps["slip_m_per_s"].to_numpy()
        per_sample = v * bump_pressure_integral(
            F, geometry.stalk_radius_m, geometry.bump_radius_m, geometry.E_eq_bump_Pa, m
        )
        rate = scale * np.bincount(index, weights=per_sample, minlength=len(ids))
        return pd.DataFrame(np.outer(rate, times), index=ids)
    volume_grid, table = _rate_table(bumps, index, len(ids), geometry, m)
    table *= scale
    rows = np.arange(len(ids))
    last = len(volume_grid) - 2

    def rates(volumes: np.ndarray) -> np.ndarray:
        """Every bump's rate at its worn volume, linear between the table's volumes (the whole cap
        worn: the rate of a cap worn flat)."""
        V = np.clip(volumes, 0.0, volume_grid[-1])
        j = np.clip(np.searchsorted(volume_grid, V, side="right") - 1, 0, last)
        t = (V - volume_grid[j]) / (volume_grid[j + 1] - volume_grid[j])
        return table[rows, j] * (1.0 - t) + table[rows, j + 1] * t

    order = np.argsort(times)
    sol = integrate.solve_ivp(
        lambda t, v: rates(v),
        (0.0, float(times[order[-1]])),
        np.zeros(len(ids)),
        method="LSODA",
        rtol=1e-4,
        atol=1e-18,
        t_eval=times[order],
    )
    out = np.empty((len(ids), len(times)))
    out[:, order] = sol.y
    return pd.DataFrame(out, index=ids)


#: worn volumes of the rate table: 0, then log-spaced from 1e-9 of the whole cap's to all of it
#: (the contact changes regime in the first ~5 um of wear, a volume ~1e-4 of the cap's)
TABLE_POINTS = 150
TABLE_SMALLEST = 1e-9


def _rate_table(
    bumps: pd.DataFrame, index: np.ndarray, n_bumps: int, geometry: ContactGeometry, m: float
) -> tuple[np.ndarray, np.ndarray]:
    """(worn volumes [m^3], bumps x volumes table of sum_samples v int p^m dA) on the worn cap of
    each volume: the stage loop's contact (`worn_bump_pressure_integral`) for all of a bump's
    samples, computed in blocks of volumes to bound the memory."""
    import numpy as np

    from bionic.geometry.cap import plateau_radius_m, worn_cap_volume_m3, worn_depth_m

    R, h_max = geometry.bump_radius_m, geometry.bump_height_m
    E, Rs = geometry.E_eq_bump_Pa, geometry.stalk_radius_m
    full = float(worn_cap_volume_m3(h_max, R))
    volumes = np.concatenate([[0.0], np.geomspace(TABLE_SMALLEST * full, full, TABLE_POINTS)])
    depths = worn_depth_m(volumes, R, h_max)
    radii = np.where(depths > 0, plateau_radius_m(R, R - h_max, h_max - depths), 0.0)
    F = np.clip(bumps["force_N"].to_numpy(), 0.0, None)
    v = bumps["slip_m_per_s"].to_numpy()
    ellipse = bump_pressure_integral(F, Rs, R, E, m)
    area = bump_pressure_integral(F, Rs, R, E, 0.0)
    table = np.zeros((n_bumps, len(volumes)))
    block = max(1, 200_000 // max(len(F), 1))
    for start in range(0, len(volumes), block):
        r = radii[start : start + block]
        shape = (len(F), len(r))
        per_sample = worn_bump_pressure_integral(
            np.broadcast_to(F[:, None], shape).copy(),
            np.broadcast_to(r[None, :], shape).copy(),
            Rs,
            R,
            E,
            m,
            unworn=(np.broadcast_to(ellipse[:, None], shape), np.broadcast_to(area[:, None], shape)),
        )
        for col in range(len(r)):
            table[:, start + col] = np.bincount(index, weights=v * per_sample[:, col], minlength=n_bumps)
    return volumes, table


# ---- one run ----------------------------------------------------------------------------------


def bump_volumes_m3(run: RunContacts, m: float, K: float | None = None) -> pd.Series:
    """Worn volume [m^3] of every bump the run touches over the whole test (by body id)."""
    K = run.coefficient(K)
    volumes = run_in_bump_volumes_m3(
        run.patches, run.geometry, run.steady_time_s, run.sample_dt_s, K, run.H_Pa, m, (run.duration_s,)
    )
    return volumes.iloc[:, 0].rename(None)


def worn_depths_m(run: RunContacts, volumes_m3: pd.Series) -> pd.Series:
    """Worn depth [m] of each bump of `bump_volumes_m3` (the bump height once worn flat)."""
    import pandas as pd

    from bionic.geometry.cap import worn_depth_m

    if volumes_m3.empty:
        return pd.Series(dtype=float)
    depths = worn_depth_m(volumes_m3.to_numpy(), run.geometry.bump_radius_m, run.geometry.bump_height_m)
    return pd.Series(depths, index=volumes_m3.index)


def mass_loss_mg(run: RunContacts, m: float, K: float | None = None) -> tuple[float, float]:
    """(mass loss over the test with the caps wearing flat [mg], largest cap height worn [m]).
    A bump worn flat keeps its ODE's volume (the stage loop books the excess on the flat plate)."""
    masses, depths = masses_at_K_factors(run, m, (run.coefficient(K) / run.K,))
    return float(masses[0]), float(depths[0])


def masses_at_K_factors(run: RunContacts, m: float, factors: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    """Mass loss over the test [mg] and largest cap height worn [m] at K = factor x the run's K, per
    factor.  Every rate is proportional to K (dV/dt = K g(V)), so the run-in depends on K and the
    duration only through K x t: the wear at f K over the test is the wear at K over f x the test,
    and one ODE solve serves every factor."""
    import numpy as np

    f = np.asarray(factors, float)
    flat = run.patches[run.patches["body"] == 0]
    v_flat = (
        pressure_power_volume_m3(flat, run.geometry, run.sample_dt_s, run.K, run.H_Pa, m)
        / run.steady_time_s
        * run.duration_s
    )
    volumes = run_in_bump_volumes_m3(
        run.patches, run.geometry, run.steady_time_s, run.sample_dt_s, run.K, run.H_Pa, m, f * run.duration_s
    )
    masses = np.array([run.to_mg(v_flat * fi + float(volumes[j].sum()), over_test=True) for j, fi in enumerate(f)])
    depths = np.array([float(worn_depths_m(run, volumes[j]).max()) if len(volumes) else 0.0 for j in range(len(f))])
    return masses, depths


def calibrated_ratio(smooth: RunContacts, bumped: RunContacts, m: float, smooth_mg: float) -> dict[str, float]:
    """K found on the smooth run (its rate does not depend on the caps), the run-in integrated with it."""
    s = pressure_power_mg(smooth, m)
    K_cal = smooth.K * smooth_mg / s
    b, h = mass_loss_mg(bumped, m, K_cal)
    return {"ratio": b / smooth_mg, "K": K_cal, "bumped_mg": b, "cap_height_max_m": h}


@dataclass(frozen=True)
class EndOfTest:
    """The run-in on one run at one m: with K calibrated on the smooth plate's rate (`reference_K`),
    the mass loss over the test [mg] and the least fraction of its height any touched bump keeps;
    and the mass loss at each of `K_LEVELS` x that K (the level curve a fit of K reads)."""

    mass_loss_mg: float
    height_left_fraction: float
    reference_K: float
    level_masses_mg: tuple[float, ...]


#: the K levels of the stored level curve, as factors on the K at which the smooth plate under the
#: run's stalk wears at the paper's rate (`reference_K`): factor 4 apart, 4^-7 to 4^7.  That K is
#: 0.006 to 33 x the study's default 1e-5 over m = 0-1 (the unit of K / H^m changes with m), so the
#: span holds the study's K and a K calibrated within 100x of it at every m; read log-log (PCHIP)
#: by `evaluate.level_mass_loss_mg`
K_LEVELS = tuple(4.0**k for k in range(-7, 8))

#: the last run and its answers by m: the mass-loss, height-left and level columns of a grid value
#: read one ODE (the run itself is held, so an equal id can never be another run's)
_last: list[tuple[RunContacts, dict[float, EndOfTest]]] = []


def end_of_test(run: RunContacts, m: float) -> EndOfTest:
    """The run-in at m with K set so the smooth plate under this run's stalk and load
    (`pressure_power.smooth_plate_mass_mg`) wears at the paper's rate (142.5 mg per 240 h): how far
    the caps wear depends on K's level, so the study's uncalibrated K (1e-5) would leave them almost
    unworn; and at each of `K_LEVELS` x that K.  One ODE per (run, m) (`masses_at_K_factors`),
    kept for the columns that read it; NaN for a set-up without the smooth plate's inputs."""
    if not (_last and _last[0][0] is run):
        _last[:] = [(run, {})]
    answers = _last[0][1]
    if m in answers:
        return answers[m]
    if not run.has_smooth_plate:  # a hand-made set-up: no reference level
        answer = EndOfTest(math.nan, math.nan, math.nan, tuple(math.nan for _ in K_LEVELS))
    else:
        reference = paper_calibrated_K(run, m)
        masses, worn_max_m = masses_at_K_factors(run, m, [reference / run.K * k for k in K_LEVELS])
        at = K_LEVELS.index(1.0)
        h0 = run.geometry.bump_height_m
        left = float(1.0 - worn_max_m[at] / h0) if h0 > 0 else 1.0
        answer = EndOfTest(float(masses[at]), left, reference, tuple(float(x) for x in masses))
    answers[m] = answer
    return answer


def level_masses_mg(run: RunContacts, m: float) -> tuple[float, ...]:
    """Its level curve at m: the end-of-test mass loss [mg] at each of `K_LEVELS` x `reference_K`."""
    return end_of_test(run, m).level_masses_mg


def reference_K(run: RunContacts, m: float) -> float:
    """The K its level curve's factors multiply at m (`end_of_test`)."""
    return end_of_test(run, m).reference_K


def calibrated_mass_loss_mg(run: RunContacts, m: float) -> float:
    """Its response curve: the end-of-test mass loss [mg] at m, K calibrated (`end_of_test`)."""
    return end_of_test(run, m).mass_loss_mg


def height_left_fraction(run: RunContacts, m: float) -> float:
    """The least fraction of its height a touched bump keeps at the end of the test (`end_of_test`)."""
    return end_of_test(run, m).height_left_fraction


def study_metrics(run: RunContacts, values: Mapping[str, float]) -> dict[str, float]:
    """Its study column and the largest cap height worn at the study's m (at the study's K)."""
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
        curve_label="Mass loss at the end of the test, caps wearing flat (K calibrated)",
        curve=calibrated_mass_loss_mg,
        calibrated_curve=True,
        height_left=height_left_fraction,
        levels=LevelCurves(K_LEVELS, level_masses_mg, reference_K),
        stage_law=False,
        study_metrics=study_metrics,
        calibrated_ratio=calibrated_ratio,
        hardness_exponent=_hardness_exponent,
    )
)
