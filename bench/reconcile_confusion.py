"""The measured confusion matrix of `bionic reconcile` (docs/reconcile.md), run once by hand:

    PYTHONPATH=cli nice -n 10 python bench/reconcile_confusion.py --workspace /tmp/confusion --replicates 200

Six bending conditions (spans 30/50/70 mm x d 4/6 mm, quick profile), every bending effect of
the library at a stated parameter and a null; noisy replicates at two noise levels.  The engine
runs (base, candidate grids, each truth) are cached in the workspace: a second call only repeats
the statistics.  Prints the table as Markdown and writes it as CSV next to the workspace.
Not part of `make bench` (it measures correctness, not speed).
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
from pathlib import Path

from bionic.engine.executors import LocalExecutor
from bionic.engine.profile import EngineProfile
from bionic.reconcile.confusion import OUTCOMES, Design, Trial, confusion_matrix
from bionic.session import Session
from bionic.study import load_study

CONDITIONS = [
    {"span_mm": span, "stalk_diameter_mm": d, "sample_length_mm": span + 20.0}
    for span, d in itertools.product([30.0, 50.0, 70.0], [4.0, 6.0])
]
TRUTHS = {
    None: None,
    "hollow_section": 0.8,
    "hollow_modulus": 0.6,
    "shear_compliance": 0.25 * 2.5e12,
    "indentation": 5.0e7,
}
# sliding: short stalk (20 mm, 2 strokes of 4 mm), smooth and bumped plates at two loads, friction
# and mass loss (K calibrated on the smooth rows)
SLIDING_SHORT = ["sliding.stalk_length_mm=20", "sliding.strokes=2", "sliding.stroke_mm=4"]
SLIDING_CONDITIONS = [{"plate_kind": plate, "load_N": load} for plate in ("smooth", "bumped") for load in (0.5, 1.0)]
SLIDING_TRUTHS = {None: None, "free_rotation": 0.1, "cohesion": 1.5e5, "finnie_wear": 5.0e10, "bump_flattening": 0.6}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workspace", type=Path, default=Path("/tmp/bionic-confusion"))
    ap.add_argument("--replicates", type=int, default=200)
    ap.add_argument("--noise", type=float, nargs="+", default=[0.01, 0.03])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--kind", choices=["bending", "sliding"], default="bending")
    args = ap.parse_args()
    engine = EngineProfile.from_environment()
    if args.kind == "bending":
        session = Session(
            load_study(None, profile="quick"),
            args.workspace,
            engine,
            LocalExecutor(engine, workers=2, progress=False),
            progress=False,
        )
        table, costs = confusion_matrix(
            session,
            Design("bending", ["bending_modulus_Pa"], CONDITIONS),
            Trial(
                TRUTHS,
                args.noise,
                args.replicates,
                rng_seed=args.seed,
                effects=["hollow_section", "hollow_modulus", "shear_compliance", "indentation"],
            ),
        )
    else:
        session = Session(
            load_study(None, profile="quick", overrides=SLIDING_SHORT),
            args.workspace,
            engine,
            LocalExecutor(engine, workers=2, progress=False),
            progress=False,
        )
        table, costs = confusion_matrix(
            session,
            Design("sliding", ["friction_coefficient", "mass_loss_mg"], SLIDING_CONDITIONS),
            Trial(
                SLIDING_TRUTHS,
                args.noise,
                args.replicates,
                rng_seed=args.seed,
                effects=["free_rotation", "cohesion", "finnie_wear", "bump_flattening"],
            ),
        )
    out = args.workspace / f"confusion_{args.kind}.csv"
    table.to_csv(out, index=False)
    cols = ["truth", "theta", "noise_rel", *OUTCOMES]
    print("| " + " | ".join(cols) + " |")
    print("|" + "---|" * len(cols))
    for _, row in table.iterrows():
        cells = [
            str(row["truth"]),
            f"{row['theta']:.3g}" if row["theta"] == row["theta"] and row["theta"] is not None else "-",
            f"{100 * row['noise_rel']:g} %",
        ] + [f"{100 * row[c]:.1f} %" for c in OUTCOMES]
        print("| " + " | ".join(cells) + " |")
    print(json.dumps(costs))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
