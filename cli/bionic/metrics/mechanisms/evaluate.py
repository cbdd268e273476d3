"""Every registered wear law on one run (or a smooth/bumped pair): the response curves, the
study-parameter columns, the calibrated ratios, and the mass loss read back from stored curves.

Why: this is the one place that loops over the registry; a law's own arithmetic is in its module
(`laws/`), so no function here knows a mechanism by name.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
import pandas as pd

from bionic.metrics.mechanisms import registry
from bionic.metrics.mechanisms.contacts import ContactGeometry, RunContacts, track_statistics
from bionic.metrics.mechanisms.registry import PAPER_SMOOTH_MG

if TYPE_CHECKING:
    from scipy.interpolate import PchipInterpolator

#: track statistics a run's metrics.json leaves out (`mechanism_metrics` has them)
UNSTORED_TRACK_STATISTICS = ("track_established_bumps_fraction", "track_established_flat_fraction")


@dataclass(frozen=True)
class MechanismParameters:
    """The built-in laws' parameters in SI (sliding_setup.json keys): pressure exponent m, engagement length."""

    pressure_exponent: float = 0.5
    engagement_length_m: float = 1.0e-3


class WearChoice(Protocol):
    """What `study_mechanism_mass_loss_mg` reads of a study's wear section (plus each law's parameter
    field, and ``test_duration_h`` and ``run_in_level`` when it has them)."""

    mechanisms: Sequence[str]
    archard_K: float
    hardness_Pa: float


def _values(parameters: Mapping[str, float] | MechanismParameters) -> dict[str, float]:
    raw = asdict(parameters) if isinstance(parameters, MechanismParameters) else dict(parameters)
    return {p.setup_key: float(raw[p.setup_key]) for p in registry.parameters() if p.setup_key in raw}


def mechanism_curves(run: RunContacts) -> dict[str, float]:
    """Mass loss [mg] at the study's K of every law with a curve at every value of its grid: each a
    column, so a design's results table holds them (``bionic optimize --response <column>``) and a
    fit can interpolate them."""
    out: dict[str, float] = {}
    for law in registry.curve_laws():
        if law.parameter is None or law.curve is None:
            continue
        out.update({law.curve_column(v): law.curve(run, v * law.parameter.si_scale) for v in law.parameter.grid})
        if law.height_left is not None:
            out.update(
                {
                    law.height_left_column(v): law.height_left(run, v * law.parameter.si_scale)
                    for v in law.parameter.grid
                }
            )
        if law.levels is not None:
            levels = law.levels
            for v in law.parameter.grid:
                si = v * law.parameter.si_scale
                out[law.level_reference_column(v)] = float(levels.reference_K(run, si))
                out.update({law.level_column(v, k): float(x) for k, x in zip(levels.factors, levels.masses(run, si))})
    return out


def mechanism_metrics(
    run: RunContacts, parameters: Mapping[str, float] | MechanismParameters, names: Sequence[str] | None = None
) -> dict[str, float]:
    """Mass loss of the named laws (default: every law) at the study's K (uncalibrated scale) and
    parameters (SI, by setup key), the parameters' values and the track statistics."""
    values = _values(parameters)
    chosen = registry.laws() if names is None else tuple(registry.law(n) for n in names)
    out: dict[str, float] = {}
    for law in chosen:
        if law.study_metrics is not None:
            out.update(law.study_metrics(run, values))
    out.update({p.metric: values[p.setup_key] for p in registry.parameters() if p.setup_key in values})
    out.update(track_statistics(run.tracks, run.steady_steps))
    return out


def calibrated_ratio(
    smooth: RunContacts, bumped: RunContacts, mechanism: str, value: float, smooth_mg: float = PAPER_SMOOTH_MG
) -> dict[str, float]:
    """Bumped / smooth mass loss of a mechanism at parameter ``value`` (SI) with K calibrated so the
    smooth plate loses ``smooth_mg`` (the smooth plate's rate does not depend on the cap geometry,
    so K is found on it in closed form; a law nonlinear in K integrates with the calibrated K)."""
    law = registry.law(mechanism)
    if law.calibrated_ratio is None:
        raise ValueError(f"wear mechanism {mechanism!r} has no calibrated ratio")
    return law.calibrated_ratio(smooth, bumped, value, smooth_mg)


def run_mechanism_metrics(
    contacts_all: pd.DataFrame,
    steady_steps: np.ndarray,
    setup: Mapping[str, Any],
    params: Mapping[str, Any],
    steady_time_s: float,
) -> dict[str, float]:
    """Every sliding run's wear-mechanism columns: the response curves (`mechanism_curves`) and,
    for the mechanisms the run's set-up names (``wear_mechanisms``), their study columns at the
    study's parameters (at the study's K, uncalibrated) with the parameters and track statistics.
    ``contacts_all``: every contact sample of the run (tracks begin while settling);
    ``params``: the run's params.json (the moduli)."""
    geometry = ContactGeometry.from_run(setup, params, float(setup["stalk_contact_radius_m"]))
    run = RunContacts.build(contacts_all, steady_steps, setup, geometry, steady_time_s)
    curves = mechanism_curves(run)
    names = tuple(setup.get("wear_mechanisms", ()))
    if not names:
        return curves
    values = {p.setup_key: float(setup[p.setup_key]) for p in registry.parameters()}
    everything = mechanism_metrics(run, values, names)
    return {**curves, **{k: float(v) for k, v in everything.items() if k not in UNSTORED_TRACK_STATISTICS}}


def mass_loss_from_curves(metrics: Mapping[str, float], mechanism: str, value: float) -> float:
    """A mechanism's mass loss at parameter ``value`` (its study field's unit: m, lambda in mm)
    interpolated on the run's stored curve: log-linear in the mass (the curves are close to
    exponential in their parameter); NaN outside the grid."""
    law = registry.law(mechanism)
    if law.parameter is None or law.curve is None:
        raise ValueError(f"wear mechanism {mechanism!r} stores no response curve")
    grid = law.parameter.grid
    if not grid[0] <= value <= grid[-1]:
        return math.nan
    ys = np.array([float(metrics[law.curve_column(g)]) for g in grid])
    if np.any(ys <= 0):
        return float(np.interp(value, grid, ys))
    return float(np.exp(np.interp(value, grid, np.log(ys))))


def test_hours(metrics: Mapping[str, float], wear: object) -> tuple[float, float]:
    """(the study's test duration, the run's) [h]: a run's metrics are over its own duration, a
    study may read them at another (an interrupted weighing); either missing (hand-made metrics or
    wear sections) takes the other's, both missing 1 (no rescaling)."""
    given = getattr(wear, "test_duration_h", None)
    stored = metrics.get("test_duration_h", given)
    run_hours = float(stored) if stored is not None else 1.0
    return (float(given) if given is not None else run_hours), run_hours


def study_mechanism_mass_loss_mg(metrics: Mapping[str, float], wear: WearChoice) -> float | None:
    """The mass loss [mg] of the curve-storing mechanism a study's wear section selects
    (``wear.mechanisms``, at most one), at the study's K and H, from the run's stored curves (made
    at the run's K and H, rescaled as K / H^e, e the law's hardness exponent); None when the study
    selects none (plain Archard).  Post-processing only: the same run serves every parameter value
    (reconcile's post effects)."""
    with_curves = [law.name for law in registry.curve_laws()]
    chosen = [name for name in wear.mechanisms if name in with_curves]
    if not chosen:
        return None
    if len(chosen) > 1:
        raise ValueError(
            f"wear.mechanisms = {list(wear.mechanisms)}: at most one of {', '.join(with_curves)} defines the mass loss"
        )
    law = registry.law(chosen[0])
    if law.parameter is None:
        return None
    value = float(getattr(wear, law.parameter.field))
    hours, run_hours = test_hours(metrics, wear)
    if law.calibrated_curve and getattr(wear, "run_in_level", "paper_smooth_rate") == "archard_K":
        return level_mass_loss_mg(metrics, law.name, value, wear.archard_K, wear.hardness_Pa, hours)
    if law.calibrated_curve:  # K calibrated on the smooth plate's rate: the study's K and H do not enter
        if hours == run_hours:
            return mass_loss_from_curves(metrics, law.name, value)
        return level_mass_loss_mg(metrics, law.name, value, None, wear.hardness_Pa, hours)
    exponent = law.hardness_exponent(value)
    scale = (wear.archard_K / float(metrics["archard_K"])) * (
        float(metrics["hardness_Pa"]) / wear.hardness_Pa
    ) ** exponent
    # every other law's loss is linear in the test duration (the run's curves are over the run's own)
    return mass_loss_from_curves(metrics, law.name, value) * scale * hours / run_hours


@functools.cache
def _level_columns(mechanism: str, value: float) -> tuple[str, tuple[str, ...]]:
    """The reference-K column and the level columns of a law at one grid value (built once: the
    reconcile's fits read them thousands of times)."""
    law = registry.law(mechanism)
    if law.levels is None:
        raise ValueError(f"wear mechanism {mechanism!r} stores no level curve")
    return law.level_reference_column(value), tuple(law.level_column(value, k) for k in law.levels.factors)


@functools.lru_cache(maxsize=8192)
def _log_mass_interpolant(log_levels: tuple[float, ...], log_masses: tuple[float, ...]) -> PchipInterpolator:
    """PCHIP of log mass over log level for one run's level curve at one grid value: built once per
    curve (a reconcile evaluates the same few curves thousands of times; building it was 70 % of a
    wear reconcile's time)."""
    from scipy.interpolate import PchipInterpolator

    return PchipInterpolator(np.asarray(log_levels), np.asarray(log_masses))


def level_mass_loss_mg(
    metrics: Mapping[str, float], mechanism: str, value: float, K: float | None, hardness_Pa: float, duration_h: float
) -> float:
    """A law nonlinear in K (the run-in) at parameter ``value``, wear coefficient K, hardness H and
    test duration T, from the run's level curves: every rate is K / H^m x the run's, so the wear
    depends on them only through K H^-m T, which sets the level q = (K / K_ref) (H_run / H)^m
    (T / T_run) on the curve of each neighbouring grid value (K_ref: its reference K; K None: K_ref
    itself, the paper's smooth rate, q = T / T_run); the mass is
    PCHIP-interpolated in log mass over log q there (1e-3 of an ODE solve between the levels, which
    are a factor 4 apart) and log-linearly between the two grid values, as the other curves.  NaN
    outside the grid or the levels, and for metrics without level curves (a hand-made run)."""
    law = registry.law(mechanism)
    if law.parameter is None or law.levels is None:
        raise ValueError(f"wear mechanism {mechanism!r} stores no level curve")
    grid = law.parameter.grid
    if not grid[0] <= value <= grid[-1] or law.level_reference_column(grid[0]) not in metrics:
        return math.nan  # outside the grid, or a run that stores no level curves
    j = min(int(np.searchsorted(grid, value, side="right")) - 1, len(grid) - 2)
    log_levels = tuple(math.log(k) for k in law.levels.factors)
    H_run, T_run = float(metrics["hardness_Pa"]), float(metrics["test_duration_h"])
    at_grid = []
    for g in (grid[j], grid[j + 1]):
        exponent = law.hardness_exponent(g)
        reference_column, columns = _level_columns(mechanism, g)
        ref = float(metrics[reference_column])
        q = (1.0 if K is None else K / ref * (H_run / hardness_Pa) ** exponent) * duration_h / T_run
        masses = [float(metrics[c]) for c in columns]
        if not (all(m > 0 for m in masses) and q > 0 and log_levels[0] <= math.log(q) <= log_levels[-1]):
            return math.nan
        interpolant = _log_mass_interpolant(log_levels, tuple(math.log(m) for m in masses))
        at_grid.append(math.exp(float(interpolant(math.log(q)))))
    t = (value - grid[j]) / (grid[j + 1] - grid[j])
    return float(np.exp((1.0 - t) * math.log(at_grid[0]) + t * math.log(at_grid[1])))
