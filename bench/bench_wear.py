"""Cost of the wear mechanisms: a sliding_grit run (third-body grit in the deck) and the
post-processing of the contact-data mechanisms, each against a plain sliding run.

Engine: the same study (quick profile, one stroke, the paper's optimum D 2.975 / S 1.0 and the
smooth plate) run serially as the plain `sliding` kind and as `sliding_grit`; the ratio is the
engine's loop time per step (LIGGGHTS' "Loop time": start-up excluded), goal <= 2.  Post-
processing: the time of `parse_sliding` (the run's metrics from its outputs) vs the same plus every contact-data
mechanism (pressure_power, its run-in, track_engagement).  Prints the ratios and one JSON line;
quote them with the machine load (printed).

    PYTHONPATH=$PWD/cli nice -n 10 .venv/bin/python bench/bench_wear.py [--workspace DIR]
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

from bionic.engine.executors import LocalExecutor
from bionic.engine.profile import EngineProfile
from bionic.engine.run import prepare_run
from bionic.kinds.sliding import parse_sliding, sliding_spec
from bionic.kinds.sliding_grit import sliding_grit_spec
from bionic.metrics.mechanisms import MechanismParameters, mechanism_metrics
from bionic.study import load_study
from wear_discretisation import load_run  # bench/ (the script's folder) is on sys.path

CASE = ["plate.bump_diameter_mm=2.975", "plate.bump_spacing_mm=1.0", "sliding.strokes=1", "sliding.transient_mm=0.5"]


def run(spec, workspace: Path, profile: EngineProfile) -> tuple[Path, float, int]:
    folder = prepare_run(spec, workspace, "bench-wear", profile)
    outcome = LocalExecutor(profile, workers=1, progress=False, timeout_s=3600).run([folder], force=True)[0]
    if not outcome.ok:
        raise SystemExit(f"bench run failed: {outcome.message}")
    steps = spec.params["settle_steps"] + sum(s["steps"] for s in spec.params["strokes"])
    return folder, float(outcome.engine_loop_time_s), steps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workspace", type=Path, default=None)
    args = parser.parse_args()
    workspace = args.workspace or Path(tempfile.mkdtemp(prefix="bench-wear-"))
    profile = EngineProfile.from_environment()
    result: dict[str, float] = {"load_before": os.getloadavg()[0]}
    for plate in ("smooth", "bumped"):
        study = load_study(None, profile="quick", overrides=[f"plate.kind={plate}", *CASE])
        plain_folder, plain_s, plain_steps = run(sliding_spec(study), workspace, profile)
        _, grit_s, grit_steps = run(sliding_grit_spec(study), workspace, profile)
        result[f"{plate}_plain_us_per_step"] = 1e6 * plain_s / plain_steps
        result[f"{plate}_grit_us_per_step"] = 1e6 * grit_s / grit_steps
        result[f"{plate}_grit_ratio"] = (grit_s / grit_steps) / (plain_s / plain_steps)
        if plate == "bumped":
            t0 = time.perf_counter()
            parse_sliding(plain_folder)
            t1 = time.perf_counter()
            _, _, contacts_run, _, _ = load_run(plain_folder)
            mechanism_metrics(contacts_run, MechanismParameters(0.5, 1e-3))
            t2 = time.perf_counter()
            result["post_metrics_s"] = t1 - t0
            result["post_mechanisms_s"] = t2 - t1
            result["post_ratio"] = (t2 - t0) / (t1 - t0)
    result["load_after"] = os.getloadavg()[0]
    for key, value in result.items():
        print(f"{key:28s} {value:.4g}")
    print(json.dumps(result))


if __name__ == "__main__":
    main()
