"""An evolving-wear test in stages on the paper's optimum plate (D 2.975 mm, S 1.0 mm), quick
profile, mesh path: each stage is a sliding run on the plate the previous stages left
(`kinds/wear_stage.py`); a law (Archard on the contact patches, the study's K) gives each bump's
volume from the stage's contact data x the stage's real duration; the caps are cut flat by it.

Prints per stage its span, the volume taken off the bumps and the flat plate, the run's wall
time; then the bookkeeping check (summed stage volumes = the plate's worn volume), the height
left and plateau radius of the touched bumps, and the cost against one single-stage run.

    PYTHONPATH=$PWD/cli nice -n 19 .venv/bin/python bench/wear_stages.py --workspace /tmp/ws --stages 2
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from bionic.engine.profile import EngineProfile
from bionic.engine.run import execute_folder, prepare_run, read_done
from bionic.geometry.worn import PlateState, stage_times_s
from bionic.kinds import sliding
from bionic.kinds.wear_stage import next_state, run_contacts, stage_spec, stage_volumes_m3
from bionic.metrics.mechanisms.laws import archard
from bionic.study import load_study
from bionic.units import SECONDS_PER_HOUR

OPTIMUM = ["plate.bump_diameter_mm=2.975", "plate.bump_spacing_mm=1.0", "plate.representation=mesh"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workspace", type=Path, required=True)
    ap.add_argument("--stages", type=int, default=2)
    ap.add_argument("--first-s", type=float, default=600.0, help="end of the first stage [s]")
    ap.add_argument("--set", action="append", default=[], help="extra study overrides")
    args = ap.parse_args()
    study = load_study(None, profile="quick", overrides=[*OPTIMUM, *args.set])
    engine = EngineProfile.from_environment()
    plate = sliding.build_plate(study)
    duration = study.wear.test_duration_h * SECONDS_PER_HOUR
    times = stage_times_s(duration, args.stages, args.first_s)
    state = PlateState.unworn(plate)
    booked, flat, beyond, walls = np.zeros(plate.n_bumps), 0.0, np.zeros(plate.n_bumps), []
    print(f"{plate.n_bumps} bumps in reach, stages at {[round(t / SECONDS_PER_HOUR, 3) for t in times]} h")
    for k, (t0, t1) in enumerate(zip(times[:-1], times[1:])):
        folder = prepare_run(stage_spec(study, state, 0), args.workspace, "stages", engine)
        started = time.perf_counter()
        if read_done(folder) is None:
            execute_folder(folder, engine)
        walls.append(float(read_done(folder)["wall_time_s"]))
        run = run_contacts(folder)
        volumes = stage_volumes_m3(run, archard.mass_loss_mg, plate.n_bumps, t1 - t0)
        beyond += state.worn_beyond_m3(plate, volumes[1:])
        state = next_state(plate, state, volumes, t1 - t0)
        booked += volumes[1:]
        flat += volumes[0]
        print(
            f"stage {k + 1}: {t0 / 3600:.3f}-{t1 / 3600:.3f} h  bumps {volumes[1:].sum() * 1e9:.4f} mm^3  flat "
            f"{volumes[0] * 1e9:.4f} mm^3  run {folder.name} wall {walls[-1]:.0f} s "
            f"(this session {time.perf_counter() - started:.0f} s)",
            flush=True,
        )
    worn = state.worn_volume_m3(plate)
    print(
        f"summed stage volumes (bumps) {booked.sum() * 1e9:.6f} mm^3 = worn {worn.sum() * 1e9:.6f} + beyond "
        f"{beyond.sum() * 1e9:.6f}; relative gap {abs(booked.sum() - worn.sum() - beyond.sum()) / booked.sum():.1e}"
    )
    touched = np.flatnonzero(worn > 0)
    depth = state.worn_depth_m(plate)[touched] * 1e3
    radius = state.plateau_radius_m(plate)[touched] * 1e3
    print(
        f"touched bumps {len(touched)}: worn depth {depth.min():.3f}-{depth.max():.3f} mm (median "
        f"{np.median(depth):.3f}), plateau radius {radius.min():.3f}-{radius.max():.3f} mm"
    )
    print("height left [mm] per touched bump: " + ", ".join(f"{k}:{state.height_left_m[k] * 1e3:.3f}" for k in touched))
    print(
        f"cost: {sum(walls):.0f} s for {args.stages} stages vs {walls[0]:.0f} s single-stage: "
        f"{sum(walls) / walls[0]:.2f}x"
    )


if __name__ == "__main__":
    main()
