"""Store the real sliding runs the out-of-family reconcile tests read (tests/unit/data/stored_wear_runs.json).

    PYTHONPATH=cli nice -n 19 python bench/stored_wear_runs.py --workspace /tmp/oof-ws

The quick profile's model (seed 0) at the rows of tests/unit/out_of_family.py: the smooth plate and
bumped plates on and beyond the edges of the design region (D 2 / 2.975 / 4 / 5 mm, S 1 / 3 mm),
the smooth and the paper's plate also at 1 N; each as a `sliding` run and a `sliding_grit` run (the
grit candidate's own kind).  Runs missing from the workspace are executed (about 200 s each on one
core); the numeric metrics of every run are written with its run folder name (the hash of its
deck and parameters), so the unit tests predict with the simulator's own response curves without
the engine.  Re-run after a change to the sliding kinds or the wear laws (the test that reads the
file checks the folder names against the current code's).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from bionic.engine.executors import LocalExecutor
from bionic.engine.profile import EngineProfile
from bionic.reconcile.simulate import Simulator, row_study
from bionic.session import Session
from bionic.study import load_study

OUT = Path(__file__).resolve().parents[1] / "tests" / "unit" / "data" / "stored_wear_runs.json"
BUMPED = [(2.975, 1.0), (2.0, 1.0), (2.0, 3.0), (4.0, 3.0), (5.0, 1.0)]
CONDITIONS: list[dict[str, Any]] = [
    {"plate_kind": "smooth", "load_N": 0.5},
    *({"plate_kind": "bumped", "bump_diameter_mm": d, "bump_spacing_mm": s, "load_N": 0.5} for d, s in BUMPED),
    {"plate_kind": "smooth", "load_N": 1.0},
    {"plate_kind": "bumped", "bump_diameter_mm": 2.975, "bump_spacing_mm": 1.0, "load_N": 1.0},
]
KINDS = ("sliding", "sliding_grit")


def _numbers(metrics: dict[str, Any]) -> dict[str, float]:
    return {k: float(v) for k, v in sorted(metrics.items()) if isinstance(v, (int, float)) and not isinstance(v, bool)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workspace", type=Path, required=True)
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args()
    engine = EngineProfile.from_environment()
    study = load_study(None, profile="quick")
    session = Session(study, args.workspace, engine, LocalExecutor(engine, workers=1, progress=False), progress=False)
    sim = Simulator(session, seed=0)
    runs = []
    for conditions in CONDITIONS:
        row = row_study(study, conditions)
        for kind in KINDS:
            (folder,) = sim.run([(kind, row)], "stored wear runs")
            runs.append(
                {
                    "kind": kind,
                    "conditions": conditions,
                    "folder": folder.name,
                    "metrics": _numbers(sim.read(kind, folder)),
                }
            )
            print(kind, conditions, folder.name, flush=True)
    payload = {
        "what": "real sliding / sliding_grit runs of the quick profile (seed 0) at the out-of-family rows; "
        "written by bench/stored_wear_runs.py",
        "profile": "quick",
        "seed": 0,
        "engine_runs_executed": sim.executed,
        "runs": runs,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(payload, indent=1) + "\n", encoding="utf-8")
    print(f"wrote {args.out} ({len(runs)} runs, {sim.executed} executed)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
