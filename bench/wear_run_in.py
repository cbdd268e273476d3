"""The pressure law with the caps wearing flat (run-in) on the paper's plate: which exponent gives
the paper's -64 % once the caps evolve, how far the caps wear, and how the per-run calibration
(the ideal smooth plate, no smooth run) compares with the smooth DEM run (issue 21).

Reads the smooth and bumped (D 2.975 / S 1.0) quick runs of `bench/wear_discretisation.py` (run
there first, same workspace; cached by the run-folder hash), and prints per discretisation:
- the run-in's bumped / smooth ratio over m with K calibrated on the smooth DEM run (what
  `bionic reconcile` and the -64 % search use) and on the ideal smooth plate (the response curve
  every run stores); the m that gives -64 % (or "none in [0, 1]") against the initial-cap law's;
- per touched bump, the worn depth and the height left at the end of the test (at the initial-cap
  law's -64 % exponent and at m = 0), against the ~0.2-0.3 mm the measured mass implies;
- the ideal smooth plate against the smooth DEM run at m = 0, 0.5, 1;
- the mass loss against time (10 min to 240 h) of both plates under Archard, the pressure law with
  the caps wearing flat (at the initial-cap law's -64 % exponent) and track engagement (lambda =
  1 mm), K calibrated so the smooth plate loses the paper's 142.5 mg in 240 h;
- the cost of one run-in solve;
- the level curves reconcile's wear_run_in reads (the run-in at any K): the K x T law (one solve
  for every K against a solve per K) and the stored curves read back against the ODE at random
  (m, K) inside their range.

    PYTHONPATH=$PWD/cli .venv/bin/python bench/wear_run_in.py --workspace /tmp/ws [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

from bionic.engine.profile import EngineProfile
from bionic.metrics import mechanisms as mech
from bionic.metrics.mechanisms.laws import pressure_power as pp
from bionic.metrics.mechanisms.laws import pressure_power_run_in as ppr
from bionic.metrics.mechanisms.paper import paper_parameter
from wear_discretisation import DISCRETISATIONS, case_folders, load_run

GRID = tuple(round(0.1 * k, 1) for k in range(11))


def one_case(smooth_folder: Path, bumped_folder: Path) -> dict:
    _, _, smooth, _, _ = load_run(smooth_folder)
    _, _, bumped, _, _ = load_run(bumped_folder)
    m_initial = paper_parameter(smooth, bumped, "pressure_power")
    m_run_in = paper_parameter(smooth, bumped, "pressure_power_run_in")
    dem = {m: mech.calibrated_ratio(smooth, bumped, "pressure_power_run_in", m)["ratio"] for m in GRID}
    ideal = {m: ppr.calibrated_mass_loss_mg(bumped, m) / mech.PAPER_SMOOTH_MG for m in GRID}
    smooth_vs_ideal = {
        m: pp.mass_loss_mg(smooth, m) / pp.smooth_plate_mass_mg(smooth, m) - 1.0 for m in (0.0, 0.5, 1.0)
    }
    caps = {}
    for label, m in (("initial-cap m", m_initial), ("m = 0", 0.0)):
        K_cal = smooth.K * mech.PAPER_SMOOTH_MG / pp.mass_loss_mg(smooth, m)
        depths = ppr.worn_depths_m(bumped, ppr.bump_volumes_m3(bumped, m, K_cal))
        h0 = bumped.geometry.bump_height_m
        caps[f"{label} {m:.3f}"] = {
            "touched_bumps": len(depths),
            "worn_depth_median_mm": float(np.median(depths)) * 1e3,
            "worn_depth_max_mm": float(depths.max()) * 1e3,
            "height_left_min_fraction": float(1 - depths.max() / h0),
            "bumps_worn_0p2_to_0p3_mm": int(((depths >= 0.2e-3) & (depths <= 0.3e-3)).sum()),
            "worn_depths_mm": sorted(round(float(d) * 1e3, 4) for d in depths),
        }
    history = mass_loss_history(smooth, bumped, m_initial)
    levels = level_curve_errors(bumped)
    started = time.perf_counter()
    ppr.mass_loss_mg(bumped, 0.3)
    solve_s = time.perf_counter() - started
    return {
        "m_for_paper_initial_caps": m_initial,
        "m_for_paper_run_in": m_run_in,
        "ratio_run_in_dem_smooth": dem,
        "ratio_run_in_ideal_smooth": ideal,
        "smooth_dem_over_ideal_minus_1": smooth_vs_ideal,
        "caps": caps,
        "mass_loss_against_time_mg": history,
        "run_in_solve_s": solve_s,
        "level_curves": levels,
    }


def level_curve_errors(bumped, draws: int = 30, seed: int = 0) -> dict[str, float]:
    """Largest relative error of (a) one solve at the run's K read at K x T for factors 1e-2..1e3
    against a solve at each K, (b) `evaluate.level_mass_loss_mg` on the run's stored curves against
    the ODE at `draws` random (m in [0, 1], K within 100x of the paper-rate K)."""
    from bionic.metrics.mechanisms import evaluate

    factors = (1e-2, 1.0, 30.0, 1e3)
    worst_kt = 0.0
    for m in (0.0, 0.5):
        one_solve, _ = ppr.masses_at_K_factors(bumped, m, factors)
        direct = [ppr.mass_loss_mg(bumped, m, f * bumped.K)[0] for f in factors]
        worst_kt = max(worst_kt, float(np.max(np.abs(np.asarray(one_solve) / np.asarray(direct) - 1.0))))
    metrics = {
        **evaluate.mechanism_curves(bumped),
        "hardness_Pa": bumped.H_Pa,
        "test_duration_h": bumped.duration_s / 3600.0,
    }
    rng = np.random.default_rng(seed)
    errors = []
    for _ in range(draws):
        m = float(rng.uniform(0.0, 1.0))
        K = pp.paper_calibrated_K(bumped, m) * math.exp(float(rng.uniform(math.log(1e-2), math.log(1e2))))
        got = evaluate.level_mass_loss_mg(metrics, "pressure_power_run_in", m, K, bumped.H_Pa, bumped.duration_s / 3600)
        errors.append(got / ppr.mass_loss_mg(bumped, m, K)[0] - 1.0)
    return {
        "K_times_T_max_rel_error": worst_kt,
        "level_read_max_rel_error": float(np.max(np.abs(errors))),
        "level_read_median_rel_error": float(np.median(np.abs(errors))),
    }


HOURS = (1 / 6, 1.0, 10.0, 100.0, 240.0)


def mass_loss_history(smooth, bumped, m: float) -> dict[str, dict[float, float]]:
    """Mass loss [mg] at each of HOURS of the smooth and the bumped plate, K calibrated on the
    smooth DEM run (142.5 mg at 240 h): Archard and track engagement grow linearly in time (their
    rate does not depend on the caps), the run-in is integrated to each time."""
    from dataclasses import replace

    from bionic.metrics.mechanisms.laws import track_engagement as te

    out: dict[str, dict[float, float]] = {}
    K_archard = smooth.K * mech.PAPER_SMOOTH_MG / pp.mass_loss_mg(smooth, 1.0)
    K_track = smooth.K * mech.PAPER_SMOOTH_MG / te.mass_loss_mg(smooth, 1e-3)
    K_run_in = smooth.K * mech.PAPER_SMOOTH_MG / pp.mass_loss_mg(smooth, m)
    for plate, run in (("smooth", smooth), ("bumped", bumped)):
        at = {h: replace(run, duration_s=h * 3600.0) for h in HOURS}
        out[f"{plate} archard"] = {h: pp.mass_loss_mg(r, 1.0, K_archard) for h, r in at.items()}
        out[f"{plate} track lambda 1 mm"] = {h: te.mass_loss_mg(r, 1e-3, K_track) for h, r in at.items()}
        out[f"{plate} run-in m {m:.3f}"] = {h: ppr.mass_loss_mg(r, m, K_run_in)[0] for h, r in at.items()}
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workspace", type=Path, required=True)
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    folders = case_folders(args.workspace, EngineProfile.from_environment(), 0, DISCRETISATIONS)
    out = {}
    for name in DISCRETISATIONS:
        result = one_case(folders[(name, "smooth")], folders[(name, "bumped")])
        out[name] = result
        m = result["m_for_paper_run_in"]
        print(f"== {name}")
        print(
            f"  m for -64 %: initial caps {result['m_for_paper_initial_caps']:.3f}, caps wearing flat "
            + ("none in [0, 1]" if not math.isfinite(m) else f"{m:.3f}")
        )
        print("  run-in bumped/smooth over m (smooth DEM calibration | ideal smooth):")
        for g in GRID:
            dem, ideal = result["ratio_run_in_dem_smooth"][g], result["ratio_run_in_ideal_smooth"][g]
            print(f"    m {g:.1f}: {dem:.4f} | {ideal:.4f}")
        print(
            "  smooth DEM / ideal smooth - 1 at m 0 / 0.5 / 1: "
            + " / ".join(f"{v:+.4f}" for v in result["smooth_dem_over_ideal_minus_1"].values())
        )
        for label, cap in result["caps"].items():
            print(
                f"  caps at {label}: {cap['touched_bumps']} touched, worn depth median "
                f"{cap['worn_depth_median_mm']:.3f} mm, max {cap['worn_depth_max_mm']:.3f} mm, least height left "
                f"{100 * cap['height_left_min_fraction']:.1f} %, {cap['bumps_worn_0p2_to_0p3_mm']} bumps 0.2-0.3 mm"
            )
        print("  mass loss [mg] at " + " / ".join(f"{h:g} h" for h in HOURS) + " (K on the smooth run):")
        for label, series in result["mass_loss_against_time_mg"].items():
            print(f"    {label}: " + " / ".join(f"{v:.4g}" for v in series.values()))
        print(f"  one run-in solve: {result['run_in_solve_s']:.2f} s")
        lv = result["level_curves"]
        print(
            f"  level curves: K x T law {lv['K_times_T_max_rel_error']:.1e}; stored curves against the ODE: "
            f"max {lv['level_read_max_rel_error']:.1e}, median {lv['level_read_median_rel_error']:.1e}"
        )
    if args.json:
        args.json.write_text(json.dumps(out, indent=1, default=float))


if __name__ == "__main__":
    main()
