"""The reconcile's inner loop: the two interpolations a fit evaluates ~10^5 times, against how they
were done before (no engine).

- level: the run-in's mass loss read from a run's level curves (`evaluate.level_mass_loss_mg`) with
  its PCHIP built once per curve, against building it on every call (as before: 70 % of a wear
  reconcile's time, ~20 s -> 1.3-2.0 s for one `bionic reconcile` of the hidden-effect tests on
  cached runs);
- row curve: an effect's per-row interpolated response (`stats.RowCurve`) from its cubic pieces,
  against scipy's PchipInterpolator called with one coordinate (half a bending reconcile's time).

Prints the ratios (old / new, both measured here); the values are checked equal first.
"""

from __future__ import annotations

import json
import math
import time

import numpy as np
from scipy.interpolate import PchipInterpolator

from bionic.metrics.mechanisms import evaluate, registry
from bionic.reconcile.stats import RowCurve

LAW = "pressure_power_run_in"


def _metrics(rng: np.random.Generator) -> dict[str, float]:
    """A run's level curves (smooth in log K, as the ODE gives them) at every grid value."""
    law = registry.law(LAW)
    if law.parameter is None or law.levels is None:
        raise RuntimeError(f"{LAW} stores no level curves")
    metrics: dict[str, float] = {"hardness_Pa": 2.0e9, "test_duration_h": 240.0}
    for g in law.parameter.grid:
        metrics[law.level_reference_column(g)] = 1.0e-5 * (1.0 + g)
        base = rng.uniform(20.0, 60.0)
        for k in law.levels.factors:
            metrics[law.level_column(g, k)] = base * k ** (0.6 + 0.3 * g)
    return metrics


def _uncached_level(metrics: dict[str, float], m: float, K: float) -> float:
    evaluate._log_mass_interpolant.cache_clear()
    return evaluate.level_mass_loss_mg(metrics, LAW, m, K, 2.0e9, 240.0)


def _time(fn, repeats: int) -> float:
    started = time.perf_counter()
    for _ in range(repeats):
        fn()
    return (time.perf_counter() - started) / repeats


def measure(calls: int = 2000) -> dict[str, float]:
    rng = np.random.default_rng(0)
    metrics = _metrics(rng)
    points = [(float(rng.uniform(0.0, 1.0)), float(1.0e-5 * math.exp(rng.uniform(-3.0, 3.0)))) for _ in range(calls)]
    cached = [evaluate.level_mass_loss_mg(metrics, LAW, m, K, 2.0e9, 240.0) for m, K in points]
    cold = [_uncached_level(metrics, m, K) for m, K in points]
    np.testing.assert_allclose(cached, cold, rtol=1e-12)
    t_cached = _time(lambda: [evaluate.level_mass_loss_mg(metrics, LAW, m, K, 2.0e9, 240.0) for m, K in points], 3)
    t_cold = _time(lambda: [_uncached_level(metrics, m, K) for m, K in points], 1)

    coords = np.sort(rng.uniform(0.0, 2.0, 6))
    values = rng.uniform(1.0, 4.0, 6)
    curve = RowCurve(coords, values)
    scipy_curve = PchipInterpolator(coords, values, extrapolate=True)
    xs = [float(x) for x in rng.uniform(-0.2, 2.2, 20 * calls)]
    np.testing.assert_allclose([curve(x) for x in xs], [float(scipy_curve(x)) for x in xs], rtol=1e-12, atol=1e-12)
    t_pieces = _time(lambda: [curve(x) for x in xs], 3)
    t_scipy = _time(lambda: [float(scipy_curve(x)) for x in xs], 3)
    return {
        "level_calls": calls,
        "level_cached_us_per_call": 1e6 * t_cached / calls,
        "level_rebuilt_us_per_call": 1e6 * t_cold / calls,
        "level_ratio_rebuilt_over_cached": t_cold / t_cached,
        "row_curve_calls": len(xs),
        "row_curve_pieces_us_per_call": 1e6 * t_pieces / len(xs),
        "row_curve_scipy_us_per_call": 1e6 * t_scipy / len(xs),
        "row_curve_ratio_scipy_over_pieces": t_scipy / t_pieces,
    }


if __name__ == "__main__":
    print(json.dumps(measure(), indent=2))
