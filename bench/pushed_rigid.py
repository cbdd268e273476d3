"""The pushed stalk on rigid slices (issue 24, docs/round-stalk.md section 7): discretisation and seed.

Runs (cached in the workspace by the run-folder hash) the `sliding_pushed` kind with
`stalk.representation: rigid_slices` on the smooth plate and the paper's optimum D 2.975 / S 1.0,
quick profile, at 0.5 mm slices (seeds 0 and 1) and 0.25 mm (seed 0), then prints the body's
roll, slip, airborne and wear metrics per run and the bumped / smooth Archard ratio per case.

    PYTHONPATH=$PWD/cli nice -n 10 .venv/bin/python bench/pushed_rigid.py --workspace /tmp/ws [--json out.json]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pandas as pd

from bionic.engine.executors import LocalExecutor, raise_for_failures
from bionic.engine.profile import EngineProfile
from bionic.engine.run import prepare_run
from bionic.kinds import registry
from bionic.study import load_study

OPTIMUM = ["plate.bump_diameter_mm=2.975", "plate.bump_spacing_mm=1.0"]
RIGID = "stalk.representation=rigid_slices"
#: case -> (overrides, seeds)
CASES = {
    "rigid 0.5 mm": ([RIGID], (0, 1)),
    "rigid 0.25 mm": ([RIGID, "sliding.slice_spacing_mm=0.25"], (0,)),
}
KEYS = (
    "body_roll_ratio",
    "slip_ratio",
    "slip_ratio_away_from_reversals",
    "rolling_fraction",
    "airborne_fraction",
    "lift_amplitude_m",
    "vibration_amplitude_m",
    "contact_time_fraction",
    "archard_mass_loss_mg",
    "archard_mass_loss_away_from_reversals_mg",
    "friction_coefficient",
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workspace", type=Path, required=True)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    engine = EngineProfile.from_environment()
    kind = registry.get("sliding_pushed")
    folders = {}
    for name, (overrides, seeds) in CASES.items():
        for plate in ("smooth", "bumped"):
            study = load_study(None, profile="quick", overrides=[f"plate.kind={plate}", *OPTIMUM, *overrides])
            for seed in seeds:
                folders[(name, plate, seed)] = prepare_run(kind.spec(study, seed), args.workspace, "push", engine)
    raise_for_failures(
        LocalExecutor(engine, workers=args.workers, timeout_s=7200, progress=True).run(list(folders.values()))
    )
    rows = {" | ".join(map(str, key)): {k: kind.read(folder).get(k) for k in KEYS} for key, folder in folders.items()}
    with pd.option_context("display.width", 250, "display.float_format", "{:.4g}".format):
        print(pd.DataFrame(rows).to_string())
    for name, plate, seed in folders:
        if plate == "bumped":
            bumped, smooth = rows[f"{name} | bumped | {seed}"], rows[f"{name} | smooth | {seed}"]
            ratio = bumped["archard_mass_loss_mg"] / smooth["archard_mass_loss_mg"]
            print(f"{name}, seed {seed}: Archard bumped / smooth {ratio:.3f}")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
