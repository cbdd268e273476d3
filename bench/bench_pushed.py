"""The pushed stalk (run kind `sliding_pushed`) against the prescribed-velocity `sliding` kind:
cost per step and the wear numbers of docs/pushed-stalk.md.

For each stalk cross-section (`--strands`, default 3) and seed (`--seeds`, default 0) the same
study (quick profile unless `--profile`: default study, 50 mm stalk, 2 strokes of 4 mm at 200 mm/s)
is run on the smooth plate and on the paper's optimum D 2.975 / S 1.0, serially, as both kinds.
Prints per case: the engine's loop time per step of each kind and their ratio (goal <= 2) - raw,
and normalised by each run's bond time (identical work in both kinds, so the load of other jobs
cancels) - the
pushed run's slip ratio, friction coefficient, rolling and airborne fractions, and the Archard
mass loss of both kinds; per (strands, seed): the bumped / smooth Archard ratio of both kinds.
Runs are cached by hash in `--workspace` (a cached run keeps the loop time of the run that made
it; `--force` reruns for a cost measured now).  One JSON line at the end.

    PYTHONPATH=$PWD/cli nice -n 10 .venv/bin/python bench/bench_pushed.py [--workspace DIR]
        [--strands 3 6 12] [--seeds 0 1] [--force] [--pushed-only] [--set key=value ...]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import tempfile
from pathlib import Path

from bionic.engine.executors import LocalExecutor
from bionic.engine.profile import EngineProfile
from bionic.engine.run import prepare_run, read_done
from bionic.kinds import registry
from bionic.study import load_study

OPTIMUM = ["plate.bump_diameter_mm=2.975", "plate.bump_spacing_mm=1.0"]
PUSHED_KEYS = (
    "slip_ratio",
    "friction_coefficient",
    "plate_friction_coefficient",
    "friction_coefficient_sliding",
    "rolling_fraction",
    "airborne_fraction",
    "dwell_fraction",
    "body_roll_ratio",
    "stalk_speed_ratio",
    "normal_force_balance_error",
    "pusher_force_mean_N",
    "archard_mass_loss_mg",
    "slip_ratio_away_from_reversals",
    "archard_mass_loss_away_from_reversals_mg",
)


def bond_time_s(folder: Path) -> float:
    """The engine's "Bond time" summed over the deck's runs (log.liggghts).  The bonds are the same
    work in both kinds (same stalk, same steps), so loop time / bond time is a cost that other
    jobs' load on the machine cancels out of."""
    total = 0.0
    for line in (folder / "log.liggghts").read_text(encoding="utf-8", errors="replace").splitlines():
        match = re.match(r"Bond\s+time \(%\) = ([0-9.eE+-]+)", line)
        if match:
            total += float(match.group(1))
    return total


def run(
    kind_name: str,
    overrides: list[str],
    profile_name: str,
    seed: int,
    workspace: Path,
    engine: EngineProfile,
    force: bool,
) -> tuple[dict[str, float], float, float]:
    """(metrics, loop time per step [us], loop time / bond time) of one run (cached by hash
    unless `force`)."""
    kind = registry.get(kind_name)
    spec = kind.spec(load_study(None, profile=profile_name, overrides=overrides), seed)
    folder = prepare_run(spec, workspace, f"bench-{kind_name}", engine)
    outcome = LocalExecutor(engine, workers=1, progress=False, timeout_s=3600).run([folder], force=force)[0]
    if not outcome.ok:
        raise SystemExit(f"bench run {kind_name} failed: {outcome.message}")
    steps = spec.params["settle_steps"] + sum(s["steps"] for s in spec.params["strokes"])
    loop = float((read_done(folder) or {}).get("engine_loop_time_s", 0.0))
    bond = bond_time_s(folder)
    return kind.read(folder), 1e6 * loop / steps, loop / bond if bond > 0 else float("nan")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workspace", type=Path, default=None)
    parser.add_argument("--strands", type=int, nargs="+", default=[3])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0])
    parser.add_argument("--profile", default="quick")
    parser.add_argument("--force", action="store_true", help="rerun cached runs (cost measured now)")
    parser.add_argument(
        "--repeat",
        type=int,
        default=1,
        help="run each case this many times, alternating the kinds (with --force: the cost is "
        "the fastest of the repeats, robust to load spikes from other jobs)",
    )
    parser.add_argument("--pushed-only", action="store_true", help="skip the prescribed-velocity kind (no cost ratio)")
    parser.add_argument("--set", dest="sets", action="append", default=[], help="extra study override key=value")
    args = parser.parse_args()
    workspace = args.workspace or Path(tempfile.mkdtemp(prefix="bench-pushed-"))
    engine = EngineProfile.from_environment()
    result: dict[str, float] = {"load_before": os.getloadavg()[0]}
    for strands in args.strands:
        for seed in args.seeds:
            tag = f"s{strands}_seed{seed}"
            archard: dict[str, float] = {}
            for plate in ("smooth", "bumped"):
                overrides = [f"plate.kind={plate}", f"stalk.strands={strands}", *OPTIMUM, *args.sets]
                key = f"{tag}_{plate}"
                pushed_times, plain_times, pushed_norm, plain_norm = [], [], [], []
                for _ in range(args.repeat):
                    pushed, us, norm = run(
                        "sliding_pushed", overrides, args.profile, seed, workspace, engine, args.force
                    )
                    pushed_times.append(us)
                    pushed_norm.append(norm)
                    if not args.pushed_only:
                        plain, us, norm = run("sliding", overrides, args.profile, seed, workspace, engine, args.force)
                        plain_times.append(us)
                        plain_norm.append(norm)
                pushed_us = min(pushed_times)
                result[f"{key}_pushed_us_per_step"] = pushed_us
                for name in PUSHED_KEYS:
                    result[f"{key}_pushed_{name}"] = pushed[name]
                archard[f"pushed_{plate}"] = pushed["archard_mass_loss_mg"]
                archard[f"pushed_away_{plate}"] = pushed["archard_mass_loss_away_from_reversals_mg"]
                if not args.pushed_only:
                    plain_us = min(plain_times)
                    result[f"{key}_plain_us_per_step"] = plain_us
                    result[f"{key}_cost_ratio"] = pushed_us / plain_us if plain_us else float("nan")
                    result[f"{key}_cost_ratio_bond_normalised"] = min(pushed_norm) / min(plain_norm)
                    result[f"{key}_plain_archard_mass_loss_mg"] = plain["archard_mass_loss_mg"]
                    result[f"{key}_plain_friction_coefficient"] = plain["friction_coefficient"]
                    archard[f"plain_{plate}"] = plain["archard_mass_loss_mg"]
            for k in ("plain", "pushed", "pushed_away"):
                if f"{k}_bumped" in archard:
                    result[f"{tag}_{k}_bumped_over_smooth"] = archard[f"{k}_bumped"] / archard[f"{k}_smooth"]
    result["load_after"] = os.getloadavg()[0]
    for key, value in result.items():
        print(f"{key:52s} {value:.4g}")
    print(json.dumps(result))


if __name__ == "__main__":
    main()
