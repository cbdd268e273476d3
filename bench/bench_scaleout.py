"""Scale-out benchmarks, printed as ratios and wall times:

1. speed-up of the 14-run quick design (+ smooth baseline) with 2 local workers vs 1
   (goal >= 1.8x on 2 cores);
2. wall time of the whole paper study at the standard profile, step by step
   (calibrate -> doe -> optimize + 2 confirmations -> hertz -> report; goal < 20 min on 2 cores;
   the calibration step alone: goal < 3 min).

Each measurement starts from an empty workspace, so nothing is cached.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

from bionic.commands.common import SessionOptions
from bionic.workflows.doe import run_doe
from bionic.workflows.study import run_study


def design_wall_time(workers: int) -> float:
    with tempfile.TemporaryDirectory(prefix="bionic-bench-doe-") as tmp:
        session = SessionOptions(profile="quick", workspace=Path(tmp), workers=workers).open_session()
        session.progress = session.executor.progress = False
        started = time.perf_counter()
        result = run_doe(session)
        elapsed = time.perf_counter() - started
        if result.counts.get("done") != len(result.table):
            raise RuntimeError(f"design runs not all done: {result.counts}")
        return elapsed


def study_wall_time(profile: str) -> dict[str, float]:
    with tempfile.TemporaryDirectory(prefix="bionic-bench-study-") as tmp:
        session = SessionOptions(profile=profile, workspace=Path(tmp)).open_session()
        session.progress = session.executor.progress = False
        started = time.perf_counter()
        result = run_study(session, confirm_runs=2)
        total = time.perf_counter() - started
        return {"total_s": total, **{f"{s.name}_s": s.seconds for s in result.steps}}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--skip-design", action="store_true", help="skip the 1 vs 2 workers design speed-up")
    parser.add_argument("--skip-study", action="store_true", help="skip the standard-profile study")
    args = parser.parse_args()
    os.environ.setdefault("BIONIC_PROGRESS", "0")
    out: dict[str, object] = {"bench": "scaleout", "cores": os.cpu_count(), "load_before": os.getloadavg()[0]}
    if not args.skip_design:
        one, two = design_wall_time(1), design_wall_time(2)
        out.update({"design_1_worker_s": one, "design_2_workers_s": two, "design_speedup": one / two})
        print(
            f"quick 14-run design + baseline: 1 worker {one:.1f} s, 2 workers {two:.1f} s, "
            f"speed-up {one / two:.2f}x (goal >= 1.8x on 2 cores)",
            flush=True,
        )
    if not args.skip_study:
        times = study_wall_time("standard")
        out.update({f"standard_study_{k}": v for k, v in times.items()})
        steps = ", ".join(f"{k[:-2]} {v:.0f} s" for k, v in times.items() if k != "total_s")
        print(
            f"whole paper study, standard profile: {times['total_s'] / 60:.1f} min (goal < 20 min; {steps}); "
            f"calibration {times['calibrate_s']:.0f} s (goal < 180 s)",
            flush=True,
        )
    print(json.dumps(out))


if __name__ == "__main__":
    main()
