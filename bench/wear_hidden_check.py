"""Hidden-effect table of the wear mechanisms through `bionic reconcile` (docs/wear-mechanisms.md).

Per mechanism (pressure_power m, track_engagement lambda, third-body grit K_3/K) and the null
(Archard): truth = the simulator with the mechanism on at another discretisation, seed and K than
the model (default truth 0.25 mm slices, seed 7, K 3e-4; model the study's 0.5 mm, seed 0, K 1e-5),
at four design points (smooth; bumped D 2.975 / S 1, D 2 / S 3, D 4 / S 2), plus seeded Gaussian
noise (u given); the reconcile (all three wear effects) is told nothing.  Prints one markdown row
per case: verdict, recovered parameter ± se, calibrated K, chi^2 before / after, separating
measurement, engine runs.  The defaults are the test's (tests/integration/test_reconcile_wear_hidden.py:
20 mm stalk, one stroke); this script takes the stalk length, strokes and truth as options.

    PYTHONPATH=$PWD/cli .venv/bin/python bench/wear_hidden_check.py --workspace /tmp/ws [--stalk-length-mm 50]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from bionic.engine.executors import LocalExecutor
from bionic.engine.profile import EngineProfile
from bionic.reconcile.synthetic import Synthetic, synthetic_measurements
from bionic.reconcile.workflow import ReconcileOptions, reconcile
from bionic.session import Session
from bionic.study import load_study

CONDITIONS = [
    {"plate_kind": "smooth"},
    {"plate_kind": "bumped", "bump_diameter_mm": 2.975, "bump_spacing_mm": 1.0},
    {"plate_kind": "bumped", "bump_diameter_mm": 2.0, "bump_spacing_mm": 3.0},
    {"plate_kind": "bumped", "bump_diameter_mm": 4.0, "bump_spacing_mm": 2.0},
]
EFFECTS = ["wear_pressure_power", "wear_track_engagement", "wear_third_body_grit"]
CASES = (("wear_pressure_power", 0.6), ("wear_track_engagement", 1.0), ("wear_third_body_grit", 6.0), (None, None))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workspace", type=Path, required=True)
    parser.add_argument("--stalk-length-mm", type=float, default=20.0)
    parser.add_argument("--strokes", type=int, default=1)
    parser.add_argument(
        "--truth-set",
        action="append",
        default=None,
        help="truth study overrides (default: sliding.slice_spacing_mm=0.25, wear.archard_K=3e-4)",
    )
    parser.add_argument("--truth-seed", type=int, default=7)
    parser.add_argument("--noise", type=float, default=0.03)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    engine = EngineProfile.from_environment()
    common = [f"sliding.stalk_length_mm={args.stalk_length_mm:g}", f"sliding.strokes={args.strokes}"]
    truth_set = args.truth_set or ["sliding.slice_spacing_mm=0.25", "wear.archard_K=3e-4"]

    def session(overrides: list[str]) -> Session:
        return Session(
            load_study(None, profile="quick", overrides=overrides),
            args.workspace,
            engine,
            LocalExecutor(engine, workers=args.workers, progress=False),
            progress=False,
        )

    truth, model = session(common + truth_set), session(common)
    print(
        f"truth {', '.join(common + truth_set)}, seed {args.truth_seed}; model {', '.join(common)}, seed 0; "
        f"noise {args.noise:g}"
    )
    print("| truth | value | verdict | recovered | K | chi^2 before -> after | separating | runs executed / wall |")
    print("|---|---|---|---|---|---|---|---|")
    for k, (effect, theta) in enumerate(CASES):
        started = time.time()
        frame, clean = synthetic_measurements(
            truth,
            Synthetic(
                "sliding",
                "mass_loss_mg",
                CONDITIONS,
                effect,
                theta,
                noise_rel=args.noise,
                rng_seed=20 + k,
                sim_seed=args.truth_seed,
            ),
        )
        path = args.workspace / f"hidden_{effect or 'null'}.csv"
        frame.to_csv(path, index=False)
        p = reconcile(
            model, path, ReconcileOptions(out_dir=args.workspace / f"out_{effect or 'null'}", effects=EFFECTS)
        ).payload()
        fits = {prm["effect"]: (prm["value"], prm["se"]) for prm in p["parameters"]}
        if effect and effect not in fits and effect in p["candidates"]:
            c = p["candidates"][effect]
            fits[effect] = (c["theta"], c["theta_se"])
        rec = "; ".join(f"{nm} {v:.3g} ± {se:.2g}" for nm, (v, se) in fits.items()) or "-"
        (sc,) = p["scales"]
        g0, g1 = p["gap_before"], p["gap_after"]
        after = f"{g1['chi2']:.3g}" if g1 else "-"
        sep = "; ".join(p["separating_conditions"].values()) or "-"
        ratios = ", ".join(f"{v / clean[0]:.3f}" for v in clean[1:])
        print(
            f"| {effect or 'Archard (null)'} | {theta if theta is not None else '-'} (ratios {ratios}) | "
            f"{p['verdict']} {p['effects']} | {rec} | {sc['value']:.3g} ± {sc['se']:.2g} | "
            f"{g0['chi2']:.3g} (p {g0['p_value']:.2g}) -> {after} | {sep} | "
            f"{p['engine_runs']['executed']} / {time.time() - started:.0f} s |",
            flush=True,
        )


if __name__ == "__main__":
    main()
