"""Seed-to-seed scatter of the wear mechanisms' bumped / smooth ratios on the paper's optimum.

The discretisation table (bench/wear_discretisation.py) is measured on one seed; this runs the
smooth plate and the paper's optimum (D 2.975 mm, S 1.0 mm) at the reference discretisation
(3 strands, 0.5 mm slices, quick profile) for several seeds (each seed places and perturbs the
stalk differently) and prints, per mechanism, the calibrated ratio at the -64 % parameters of
seed 0 and the parameter that gives -64 % on each seed: mean, standard deviation, and the
relative spread (max - min) / mean, flagged like the discretisation table (> 10 %).

    PYTHONPATH=$PWD/cli nice -n 10 .venv/bin/python bench/wear_seeds.py --workspace /tmp/ws --seeds 0 1 2 3
    ... --seeds 0 --set sliding.strokes=8        # the steady window four times longer (7 -> 31 mm)
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from bionic.engine.executors import LocalExecutor, raise_for_failures
from bionic.engine.profile import EngineProfile
from bionic.engine.run import prepare_run
from bionic.kinds.sliding import sliding_spec
from bionic.metrics import mechanisms as mech
from bionic.study import load_study
from wear_discretisation import FLAG, OPTIMUM, TABLE_PARAMETERS, load_run, paper_parameter


def seed_folders(
    workspace: Path, profile: EngineProfile, seeds: list[int], overrides: list[str] | None = None
) -> dict[tuple[int, str], Path]:
    """Prepared run folders {(seed, plate): folder}, cached by their hash (`overrides`: study
    values on top, e.g. sliding.strokes=8 for a four times longer steady window)."""
    folders = {}
    for seed in seeds:
        for plate in ("smooth", "bumped"):
            study = load_study(None, profile="quick", overrides=[f"plate.kind={plate}", *OPTIMUM, *(overrides or [])])
            folders[(seed, plate)] = prepare_run(sliding_spec(study, seed), workspace, "wear-seeds", profile)
    return folders


def seed_table(folders: dict[tuple[int, str], Path], seeds: list[int]) -> pd.DataFrame:
    """One row per seed: Archard's ratio, each mechanism's ratio at TABLE_PARAMETERS and its -64 % parameter."""
    rows = {}
    for seed in seeds:
        smooth, bumped = load_run(folders[(seed, "smooth")])[2], load_run(folders[(seed, "bumped")])[2]
        row = {"ratio_archard": mech.calibrated_ratio(smooth, bumped, "archard", 1.0)["ratio"]}
        for mechanism, value in TABLE_PARAMETERS.items():
            row[f"ratio_{mechanism}"] = mech.calibrated_ratio(smooth, bumped, mechanism, value)["ratio"]
            row[f"paper_parameter_{mechanism}"] = paper_parameter(smooth, bumped, mechanism)
        rows[seed] = row
    return pd.DataFrame(rows).T


def summary(table: pd.DataFrame) -> pd.DataFrame:
    """Mean, standard deviation and relative spread per column; flag above FLAG."""
    mean = table.mean()
    spread = (table.max() - table.min()) / mean.abs()
    return pd.DataFrame({"mean": mean, "std": table.std(ddof=1), "spread": spread, "flag": spread > FLAG})


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workspace", type=Path, required=True)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3])
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--json", type=Path, default=None)
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        help="study value on top of the quick profile, e.g. sliding.strokes=8 (repeatable)",
    )
    args = parser.parse_args()
    profile = EngineProfile.from_environment()
    folders = seed_folders(args.workspace, profile, args.seeds, args.overrides)
    raise_for_failures(
        LocalExecutor(profile, workers=args.workers, timeout_s=7200, progress=True).run(list(folders.values()))
    )
    table = seed_table(folders, args.seeds)
    with pd.option_context("display.width", 200, "display.float_format", "{:.4g}".format):
        print(table.T.to_string())
        print("\nover seeds (flag: spread > 10 %):")
        print(summary(table).to_string())
    if args.json:
        args.json.write_text(table.to_json(orient="index", indent=1))


if __name__ == "__main__":
    main()
