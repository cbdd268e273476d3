"""Do the short sensitivity runs' spreads carry over to full length? (docs/sensitivity.md)

`bionic sensitivity` measures each fitted parameter's spread on short runs (the section's 20 mm stalk,
1 stroke) and adds it to the se of full-length fits.  This measures, at the contact-modulus extremes
(the input with the largest mu* on m and lambda; everything else at the study's values, seed 0), the
pressure law's m and track engagement's lambda for the paper's -64 % (`pair_responses`, as the
sensitivity reads every sample) from short and from full-length runs (the quick profile's own stalk
length and strokes), and prints each one's change from the low to the high modulus: the short runs'
difference carries over when the full runs' difference is the same within the seed scatter.

    python bench/sensitivity_carry_over.py --workspace DIR [--set materials.stalk_youngs_modulus_Pa=2e9 ...]

Cost: one smooth + one paper-optimum sliding pair per point and length (8 runs; the short ones and the
full-length base are cached when the workspace holds `bionic sensitivity`'s and `bionic plan`'s runs).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import yaml

from bionic.engine.executors import LocalExecutor
from bionic.engine.profile import EngineProfile
from bionic.kinds.sliding import KIND
from bionic.session import Session
from bionic.study import load_study
from bionic.workflows.sensitivity import pair_jobs, pair_responses, short_base

DEFAULT_POINTS = ("materials.stalk_youngs_modulus_Pa=1e8", "materials.stalk_youngs_modulus_Pa=2e9")


def point(pair: str) -> dict[str, object]:
    key, sep, value = pair.partition("=")
    if not sep:
        raise SystemExit(f"--set {pair!r}: expected KEY=VALUE")
    try:
        return {key.strip(): float(value)}  # "1e8" too (YAML 1.1 reads it as a string)
    except ValueError:
        return {key.strip(): yaml.safe_load(value)}


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--workspace", type=Path, required=True)
    parser.add_argument("--set", action="append", default=None, metavar="KEY=VALUE", help="one point per --set")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    points = [point(p) for p in (args.set or DEFAULT_POINTS)]
    engine = EngineProfile.from_environment()
    study = load_study(None, profile="quick")
    session = Session(
        study, args.workspace, engine, LocalExecutor(engine, workers=args.workers, progress=False), progress=False
    )
    started = time.time()
    lengths = {"short": short_base(study), "full": study}
    jobs = [job for values in points for base in lengths.values() for job in pair_jobs(base, values, 0)]
    results = session.runner.run(KIND, jobs, label="carry-over")
    batch = session.runner.last
    print(f"{len(jobs)} runs: {batch.executed} executed, {batch.reused} cached ({time.time() - started:.0f} s)")
    found: dict[tuple[int, str], tuple[float, float]] = {}
    k = 0
    for i in range(len(points)):
        for name in lengths:
            smooth, bumped = results[k], results[k + 1]
            r = pair_responses(smooth.folder, bumped.folder, bumped.metrics)
            found[(i, name)] = (r.pressure_exponent, r.engagement_length_mm)
            k += 2
    print("| point | m short | m full | lambda short [mm] | lambda full [mm] |")
    print("|---|---|---|---|---|")
    for i, values in enumerate(points):
        (ms, ls), (mf, lf) = found[(i, "short")], found[(i, "full")]
        label = ", ".join(f"{key} = {v:g}" if isinstance(v, float) else f"{key} = {v}" for key, v in values.items())
        print(f"| {label} | {ms:.4g} | {mf:.4g} | {ls:.4g} | {lf:.4g} |")
    for i in range(1, len(points)):
        (ms0, ls0), (mf0, lf0) = found[(0, "short")], found[(0, "full")]
        (ms, ls), (mf, lf) = found[(i, "short")], found[(i, "full")]
        print(
            f"point {i + 1} - point 1: m short {ms - ms0:+.4f}, full {mf - mf0:+.4f}; "
            f"lambda short {ls - ls0:+.3f} mm, full {lf - lf0:+.3f} mm"
        )
    print(f"wall {time.time() - started:.0f} s")


if __name__ == "__main__":
    main()
