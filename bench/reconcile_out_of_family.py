"""The out-of-family table, the confusion matrix (truth x verdict, in and out of family) and the
reconcilers' scores of docs/reconcile.md, regenerated without the engine:

    PYTHONPATH=cli nice -n 19 python bench/reconcile_out_of_family.py --replicates 50 --seed 0

The model is the simulator's stored runs (tests/unit/data/stored_wear_runs.json, written by
bench/stored_wear_runs.py), the cases, their expected verdicts and the three reconcilers are those
of tests/unit/out_of_family.py (the tests use the same); every replicate draws its own 3 % Gaussian
noise (numpy default_rng([seed, replicate])) and goes through the whole decision.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "unit"))

from out_of_family import NOISE, markdown_tables  # noqa: E402  (the test-support module, after its path)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--replicates", type=int, default=50)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    started = time.time()
    print(markdown_tables(args.replicates, args.seed))
    print(
        f"\n(noise {100 * NOISE:g} %, u = the noise, {args.replicates} replicates per truth, seed {args.seed}; "
        f"{time.time() - started:.0f} s)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
