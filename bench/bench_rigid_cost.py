"""Cost per simulated second of a rigid-slice stalk against the 3-strand truss (issue 24, goal <= 2x).

The same sliding run (quick profile, the paper's optimum plate D 2.975 / S 1.0, one stroke,
seed 0) with `stalk.representation` truss and rigid_slices, started together on two workers so
both see the same machine load; per run the engine's loop time (wall, one core each) per
simulated second and per step, and the ratio rigid / truss.  `--force` reruns cached runs (a
cached run keeps the loop time of the run that made it).  One JSON line at the end.

    PYTHONPATH=$PWD/cli nice -n 10 .venv/bin/python bench/bench_rigid_cost.py [--workspace DIR] [--force]
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

from bionic.engine.executors import LocalExecutor, raise_for_failures
from bionic.engine.profile import EngineProfile
from bionic.engine.run import prepare_run, read_done
from bionic.kinds.sliding import read_setup, sliding_spec
from bionic.study import load_study

CASE = ["plate.bump_diameter_mm=2.975", "plate.bump_spacing_mm=1.0", "sliding.strokes=1"]
REPRESENTATIONS = ("truss", "rigid_slices")
GOAL_RATIO = 2.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workspace", type=Path, default=None)
    parser.add_argument("--force", action="store_true")
    args = parser.parse_args()
    workspace = args.workspace or Path(tempfile.mkdtemp(prefix="bionic-rigid-cost-"))
    engine = EngineProfile.from_environment()
    folders = {
        rep: prepare_run(
            sliding_spec(load_study(None, profile="quick", overrides=[*CASE, f"stalk.representation={rep}"])),
            workspace,
            "rigid-cost",
            engine,
        )
        for rep in REPRESENTATIONS
    }
    outcomes = LocalExecutor(engine, workers=2, timeout_s=3600, progress=False).run(
        list(folders.values()), force=args.force
    )
    raise_for_failures(outcomes)
    result: dict[str, float | str] = {}
    for rep, folder in folders.items():
        done, setup = read_done(folder) or {}, read_setup(folder)
        steps = int(setup["settle_steps"]) + int(setup["strokes"]) * int(setup["stroke_steps"])
        simulated_s = steps * float(setup["timestep_s"])
        loop_s = float(done["engine_loop_time_s"])
        result[f"{rep}_atoms"] = float(setup["n_stalk_atoms"])
        result[f"{rep}_timestep_s"] = float(setup["timestep_s"])
        result[f"{rep}_loop_s_per_simulated_s"] = loop_s / simulated_s
        result[f"{rep}_loop_us_per_step"] = loop_s / steps * 1e6
        print(
            f"{rep:13s} {int(setup['n_stalk_atoms']):5d} stalk atoms, dt {float(setup['timestep_s']):.3g} s, "
            f"{loop_s / steps * 1e6:6.1f} us/step, {loop_s / simulated_s:7.1f} s per simulated s"
        )
    ratio = float(result["rigid_slices_loop_s_per_simulated_s"]) / float(result["truss_loop_s_per_simulated_s"])
    result["ratio_rigid_per_truss"] = ratio
    result["goal"] = f"<= {GOAL_RATIO}"
    verdict = "met" if ratio <= GOAL_RATIO else "NOT met"
    print(f"rigid / truss per simulated second: {ratio:.2f} (goal <= {GOAL_RATIO}: {verdict})")
    print(json.dumps(result))


if __name__ == "__main__":
    main()
