"""Pipeline overhead: wall time spent outside LIGGGHTS / total, for a batch of short real runs.

Outside = everything bionic does around the engine (render + hash + write the folder, launch,
check the post-conditions, parse the outputs).  Inside = the engine processes' own wall time
(measured around each process).  Goal: at most 3 %.  Serial (1 worker) so the ratio is clean.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from bionic.engine.executors import LocalExecutor
from bionic.engine.profile import EngineProfile
from bionic.engine.run import prepare_run
from bionic.kinds.probe import probe_spec, read_probe


def measure(runs: int, steps: int) -> dict[str, float]:
    profile = EngineProfile.from_environment()
    profile.version()  # warm the version cache: one `liggghts -h` per process, not per run
    with tempfile.TemporaryDirectory(prefix="bionic-bench-") as tmp:
        started = time.perf_counter()
        specs = [probe_spec(steps=steps, seed_offset=i * 1e-5) for i in range(runs)]
        folders = [prepare_run(spec, Path(tmp), "bench", profile) for spec in specs]
        outcomes = LocalExecutor(profile, workers=1, progress=False).run(folders)
        for folder, spec in zip(folders, specs):
            read_probe(folder, spec)
        total = time.perf_counter() - started
    inside = sum(o.wall_time_s for o in outcomes)
    return {
        "runs": runs,
        "steps_per_run": steps,
        "total_s": total,
        "engine_s": inside,
        "outside_s": total - inside,
        "overhead_fraction": (total - inside) / total,
        "engine_s_per_run": inside / runs,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--runs", type=int, default=10)
    parser.add_argument("--steps", type=int, default=200_000)
    args = parser.parse_args()
    result = measure(args.runs, args.steps)
    print(
        f"overhead: {result['overhead_fraction'] * 100:.2f} % of wall time outside LIGGGHTS "
        f"({result['outside_s']:.3f} s of {result['total_s']:.2f} s, {result['runs']} runs of "
        f"{result['engine_s_per_run']:.2f} s each; goal <= 3 %)"
    )
    print(json.dumps({"bench": "overhead", **result}))


if __name__ == "__main__":
    main()
