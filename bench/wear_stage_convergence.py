"""Stage-count convergence of the evolving-wear loop (issue 21): N against 2N stages per stalk
representation and seed, on the paper's optimum plate (D 2.975 / S 1.0, mesh path, 12-segment
caps), quick profile, 20 mm stalks, one stroke per run, the trapezoid rule, Archard wearing the caps.

Each (representation, seed, N) is one `bionic wear-stages --json` (cached in the workspace, so a
rerun only reads); prints the end-of-test bumped mass per mechanism and its change from N / 2,
with the 2 % goal (`workflows.wear_stages.STAGE_COUNT_TOLERANCE`). One JSON line at the end.
Measured 22 Dec 2026 (docs/wear-evolving.md): ~50 s per mesh run, 4 -> 8 stages within 2 % for
every mechanism on rigid slices at seeds 0 and 1; 8 stages alone are 9 runs.

    nice -n 10 .venv/bin/python bench/wear_stage_convergence.py --workspace /tmp/ws \
        [--stages 4 8] [--seeds 0 1] [--representations rigid_slices truss]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

from bionic.workflows.wear_stages import STAGE_COUNT_TOLERANCE

CASE = (
    "plate.bump_diameter_mm=2.975",
    "plate.bump_spacing_mm=1.0",
    "plate.representation=mesh",
    "plate.mesh_chord_tolerance_um=0",
    "plate.mesh_segments=12",
    "sliding.strokes=1",
    "sliding.stalk_length_mm=20",
    "wear.pressure_exponent=0.586",
    "wear.engagement_length_mm=0.1",
    "wear.stage_rule=trapezoid",
)


def end_masses(workspace: Path, representation: str, seed: int, stages: int) -> dict[str, float]:
    """Mechanism -> end-of-test bumped mass [mg] of one loop (its runs cached in ``workspace``)."""
    bionic = str(Path(sys.executable).with_name("bionic"))
    overrides = [*CASE, f"stalk.representation={representation}", f"wear.stages={stages}"]
    command = [bionic, "wear-stages", "--profile", "quick", "--workspace", str(workspace), "--workers", "1"]
    command += ["--seed", str(seed), "--json"] + [arg for o in overrides for arg in ("--set", o)]
    done = subprocess.run(command, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(command)} failed ({done.returncode}): {done.stderr.strip()[-400:]}")
    headline = json.loads(done.stdout)["headline"]
    suffix = "_mass_loss_mg"
    return {k[len("bumped_") : -len(suffix)]: float(v) for k, v in headline.items() if k.startswith("bumped_")}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workspace", type=Path, required=True)
    parser.add_argument("--stages", type=int, nargs="+", default=[4, 8])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    parser.add_argument("--representations", nargs="+", default=["rigid_slices", "truss"])
    args = parser.parse_args()
    result: dict[str, dict[str, float]] = {}
    for representation in args.representations:
        for seed in args.seeds:
            previous: dict[str, float] | None = None
            for stages in sorted(args.stages):
                masses = end_masses(args.workspace / representation, representation, seed, stages)
                for mechanism, mass in masses.items():
                    line = f"{representation:13s} seed {seed} N {stages:3d} {mechanism:18s} {mass:9.4f} mg"
                    if previous is not None and previous.get(mechanism, 0) > 0:
                        change = mass / previous[mechanism] - 1
                        flag = "ok" if abs(change) <= STAGE_COUNT_TOLERANCE else "over"
                        line += f"  {100 * change:+6.2f} % from the previous N ({flag})"
                        result.setdefault(f"{representation}_seed{seed}_{mechanism}", {})[str(stages)] = change
                    print(line, flush=True)
                previous = masses
    print(json.dumps({"changes": result, "tolerance": STAGE_COUNT_TOLERANCE}))


if __name__ == "__main__":
    main()
