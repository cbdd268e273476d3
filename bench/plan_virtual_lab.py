"""Virtual lab for `bionic plan`: does the plan's set of tests let `bionic reconcile` name the truth?

For each reconcile wear effect: the truth is that mechanism at a parameter off the stored curve grid,
simulated at another placement seed than the model (truth seed 7, model seed 0), K = 3.34e-4 (the
paper's smooth level), plus Gaussian noise of the paper's 5.75 %; "measured" at the paper's two
conditions and at the plan's tests (their 240 h weighing, each specimen a row); then `bionic
reconcile` (the three wear effects, K calibrated on the smooth rows, told nothing else).  The
interrupted weighings (24 / 72 h) are left out here: reconcile runs each weighing time as its own run
and the run-in law they separate is not a reconcile effect (docs/plan.md).

    python bench/plan_virtual_lab.py --workspace DIR [--truth-seed 7]

Cost: the model's runs at the plan's conditions (sliding + sliding_grit, cached by `bionic plan`)
and the same at the truth seed (one sliding and one grit run per condition).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import pandas as pd

from bionic.engine.executors import LocalExecutor
from bionic.engine.profile import EngineProfile
from bionic.reconcile.measured import read_measured
from bionic.reconcile.plan import conditions_of, plan
from bionic.reconcile.synthetic import Synthetic, synthetic_measurements
from bionic.reconcile.workflow import ReconcileOptions, reconcile
from bionic.session import Session
from bionic.study import load_study

EFFECTS = ["wear_pressure_power", "wear_track_engagement", "wear_third_body_grit"]
#: truths off the stored grids (m: 0.1 steps; lambda: 0, 0.03, 0.1, 0.3, 0.5, 1, 2, 3, 5 mm)
CASES = (("wear_pressure_power", 0.63), ("wear_track_engagement", 1.3), ("wear_third_body_grit", 5.5))
#: tolerance the table checks: max(3 se, 15 %) (grit 25 %: its documented discretisation bias)
TOLERANCE = {"wear_pressure_power": 0.15, "wear_track_engagement": 0.15, "wear_third_body_grit": 0.25}
K_TRUE_FACTOR = 33.4  # K = 3.34e-4: the smooth plate near the paper's 142.5 mg
PAPER = Path(__file__).resolve().parents[1] / "examples" / "measured" / "paper_wear_test.csv"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workspace", type=Path, required=True)
    parser.add_argument("--truth-seed", type=int, default=7)
    parser.add_argument("--noise", type=float, default=0.0575)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    engine = EngineProfile.from_environment()
    session = Session(
        load_study(None, profile="quick"),
        args.workspace,
        engine,
        LocalExecutor(engine, workers=args.workers, progress=False),
        progress=False,
    )
    started = time.time()
    result = plan(session, read_measured(PAPER))
    paper = [{"plate_kind": "smooth"}, {"plate_kind": "bumped", "bump_diameter_mm": 2.975, "bump_spacing_mm": 1.0}]
    conditions = list(paper)
    for t in result.tests:
        cond = {k: v for k, v in conditions_of(t.test).items() if v is not None}
        conditions += [cond] * t.specimens
    print(f"plan: {[(t.id, t.specimens) for t in result.tests]} ({time.time() - started:.0f} s)")
    print("| truth | verdict | named | recovered | within tolerance | chi^2 before -> after |")
    print("|---|---|---|---|---|---|")
    for k, (effect, theta) in enumerate(CASES):
        frame, _ = synthetic_measurements(
            session,
            Synthetic(
                "sliding",
                "mass_loss_mg",
                conditions,
                effect,
                theta,
                noise_rel=args.noise,
                rng_seed=40 + k,
                sim_seed=args.truth_seed,
            ),
        )
        frame["mass_loss_mg"] *= K_TRUE_FACTOR
        frame["u_mass_loss_mg"] *= K_TRUE_FACTOR
        path = args.workspace / f"virtual_lab_{effect}.csv"
        pd.DataFrame(frame).to_csv(path, index=False)
        options = ReconcileOptions(out_dir=args.workspace / f"lab_{effect}", effects=EFFECTS)
        p = reconcile(session, path, options).payload()
        fits = {prm["effect"]: (prm["value"], prm["se"]) for prm in p["parameters"]}
        named = ", ".join(fits) or "-"
        value, se = fits.get(effect, (p["candidates"][effect]["theta"], p["candidates"][effect]["theta_se"]))
        ok = abs(value - theta) <= max(3 * se, TOLERANCE[effect] * theta)
        g0, g1 = p["gap_before"], p["gap_after"]
        after = f"{g1['chi2']:.3g}" if g1 else "-"
        print(
            f"| {effect} = {theta:g} | {p['verdict']} | {named} | {value:.3g} ± {se:.2g} | {'yes' if ok else 'NO'} "
            f"(tol max(3 se, {TOLERANCE[effect]:.0%})) | {g0['chi2']:.3g} -> {after} |",
            flush=True,
        )
    print(f"wall {time.time() - started:.0f} s")


if __name__ == "__main__":
    main()
