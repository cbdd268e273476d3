"""Discretisation table of the wear mechanisms and the plate-independent contact metrics.

Runs (once; cached in the workspace by the run-folder hash) the smooth plate and the paper's
optimum bumped plate (D 2.975 mm, S 1.0 mm) at 3 / 6 / 12 strands (0.5 mm slices) and at
3 strands with half the slice spacing (0.25 mm), quick profile, then prints per case the
contact metrics, the vibration and every wear mechanism's bumped / smooth ratio, and the
spread against the 3-strand / 0.5 mm reference (flag: > 10 %).

    PYTHONPATH=$PWD/cli nice -n 10 .venv/bin/python bench/wear_discretisation.py --workspace /tmp/ws [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from bionic.engine.executors import LocalExecutor, raise_for_failures
from bionic.engine.profile import EngineProfile
from bionic.engine.run import prepare_run
from bionic.geometry.plate import PLATE_TRIANGLES_CSV
from bionic.kinds.sliding import (
    CONTACTS_ATOMS,
    CONTACTS_PAIR,
    CONTACTS_WALL,
    read_setup,
    read_sliding_metrics,
    sliding_spec,
)
from bionic.metrics import mechanisms as mech
from bionic.metrics import sliding as sm
from bionic.metrics.mechanisms.paper import paper_parameter
from bionic.study import load_study

#: the paper's optimum plate (section 3.2)
OPTIMUM = ["plate.bump_diameter_mm=2.975", "plate.bump_spacing_mm=1.0"]
#: discretisations: name -> overrides
DISCRETISATIONS = {
    "3 strands, 0.5 mm": ["stalk.strands=3"],
    "6 strands, 0.5 mm": ["stalk.strands=6"],
    "12 strands, 0.5 mm": ["stalk.strands=12"],
    "3 strands, 0.25 mm": ["stalk.strands=3", "sliding.slice_spacing_mm=0.25"],
}
#: the same table for rigid slices (issue 24): anchors per slice (N, 2N) and two slice spacings
RIGID = "stalk.representation=rigid_slices"
RIGID_DISCRETISATIONS = {
    "rigid, 3 anchors, 0.5 mm": [RIGID, "stalk.strands=3"],
    "rigid, 6 anchors, 0.5 mm": [RIGID, "stalk.strands=6"],
    "rigid, 3 anchors, 0.25 mm": [RIGID, "stalk.strands=3", "sliding.slice_spacing_mm=0.25"],
}
REFERENCE = "3 strands, 0.5 mm"
RIGID_REFERENCE = "rigid, 3 anchors, 0.5 mm"
#: a metric or mechanism moving by more than this between discretisations is flagged
FLAG = 0.10
#: mechanism parameters of the table: the values that give -64 % on the reference discretisation
#: (found by `paper_parameter`), so the table shows how far the -64 % moves
TABLE_PARAMETERS = {"pressure_power": 0.59, "pressure_power_run_in": 0.0, "track_engagement": 1.0e-3}
#: outer radius of the real stalk (study.stalk.outer_diameter_mm / 2): the continuum contact
STALK_RADIUS_M = 2.5e-3


def case_folders(
    workspace: Path, profile: EngineProfile, seed: int = 0, cases: dict[str, list[str]] = DISCRETISATIONS
) -> dict[tuple[str, str], Path]:
    """Prepared run folders {(discretisation, plate): folder} (runs are cached by their hash)."""
    folders = {}
    for name, overrides in cases.items():
        for plate in ("smooth", "bumped"):
            study = load_study(None, profile="quick", overrides=[f"plate.kind={plate}", *OPTIMUM, *overrides])
            folders[(name, plate)] = prepare_run(sliding_spec(study, seed), workspace, "wear-disc", profile)
    return folders


def load_run(folder: Path) -> tuple[dict, dict, mech.RunContacts, pd.DataFrame, sm.Schedule]:
    """(metrics, setup, mechanism inputs, all contacts, schedule) of a done sliding run."""
    metrics = read_sliding_metrics(folder)
    setup = read_setup(folder)
    params = json.loads((folder / "params.json").read_text())["params"]
    schedule = sm.Schedule.from_setup(setup)
    triangles = pd.read_csv(folder / PLATE_TRIANGLES_CSV)
    contacts = sm.read_contacts(
        folder,
        setup,
        triangles["body"].to_numpy(),
        {"atoms": CONTACTS_ATOMS, "pair": CONTACTS_PAIR, "wall": CONTACTS_WALL},
    )
    geometry = mech.ContactGeometry.from_run(setup, params, STALK_RADIUS_M)
    run = mech.RunContacts.build(contacts, schedule.contact_steps(), setup, geometry, metrics["steady_time_s"])
    return metrics, setup, run, contacts, schedule


def support(setup: dict, contacts: pd.DataFrame, schedule: sm.Schedule, column_width_m: float) -> dict:
    steps = schedule.contact_steps()
    y = sm.prescribed_axis_y_m(schedule, steps, setup["y_start_m"])
    bins = sm.support_bins_x_m(np.asarray(setup["contact_columns_x_m"]), setup["stalk_length_m"] / 2, column_width_m)
    return sm.support_metrics(
        contacts,
        steps,
        y,
        np.asarray(setup["bump_centres_m"]),
        setup["bump_radius_m"] or 0.0,
        STALK_RADIUS_M,
        setup["stalk_length_m"] / 2,
        bins,
    )


def discretisation_table(folders: dict[tuple[str, str], Path]) -> pd.DataFrame:
    """One row per discretisation: bumped-plate support and vibration metrics (with their rigid
    baselines), each mechanism's calibrated bumped / smooth ratio at TABLE_PARAMETERS and the
    parameter that gives the paper's -64 %."""
    rows = {}
    pitch = None
    for name in dict.fromkeys(name for name, _ in folders):
        ms, ss, rs, cs, schs = load_run(folders[(name, "smooth")])
        mb, sb, rb, cb, schb = load_run(folders[(name, "bumped")])
        pitch = float(sb["plate"]["bump_pitch_m"])
        col_width = pitch * math.sqrt(3) / 2
        sup_b, sup_s = support(sb, cb, schb, col_width), support(ss, cs, schs, col_width)
        row = {
            "contact_time_fraction_old": mb["contact_time_fraction"],
            "contact_time_fraction": sup_b["contact_time_fraction"],
            "contact_time_fraction_smooth": sup_s["contact_time_fraction"],
            "contact_time_fraction_rigid": sup_b["contact_time_fraction_rigid"],
            "airborne_fraction": sup_b["airborne_fraction"],
            "bump_duty_cycle": sup_b["bump_duty_cycle"],
            "bump_duty_cycle_rigid": sup_b["bump_duty_cycle_rigid"],
            "vibration_amplitude_m": mb["vibration_amplitude_m"],
            "vibration_frequency_Hz": mb["vibration_frequency_Hz"],
            "vibration_com_amplitude_m": mb["vibration_com_amplitude_m"],
            "vibration_rigid_amplitude_m": sup_b["vibration_rigid_amplitude_m"],
            "contact_patches_mean": mb["contact_patches_mean"],
            "normal_force_per_patch_mean_N": mb["normal_force_per_patch_mean_N"],
            "ratio_archard": mech.calibrated_ratio(rs, rb, "archard", 1.0)["ratio"],
        }
        for mechanism, value in TABLE_PARAMETERS.items():
            result = mech.calibrated_ratio(rs, rb, mechanism, value)
            row[f"ratio_{mechanism}"] = result["ratio"]
            if "cap_height_max_m" in result:
                row[f"cap_height_max_m_{mechanism}"] = result["cap_height_max_m"]
            row[f"paper_parameter_{mechanism}"] = paper_parameter(rs, rb, mechanism)
        row.update(
            {
                f"{k}_bumped": v
                for k, v in mech.track_statistics(rb.tracks, rb.steady_steps).items()
                if "bumps" in k or "bump_" in k
            }
        )
        rows[name] = row
    return pd.DataFrame(rows).T


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workspace", type=Path, required=True)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--json", type=Path, default=None)
    parser.add_argument("--run-only", action="store_true")
    parser.add_argument("--seed", type=int, default=0, help="placement seed of every run (scatter)")
    parser.add_argument("--rigid", action="store_true", help="the rigid-slice cases instead of the truss's")
    args = parser.parse_args()
    profile = EngineProfile.from_environment()
    cases, reference = (RIGID_DISCRETISATIONS, RIGID_REFERENCE) if args.rigid else (DISCRETISATIONS, REFERENCE)
    folders = case_folders(args.workspace, profile, args.seed, cases)
    order = sorted(folders.values(), key=lambda f: 0 if "smooth" in str(f) else 1)
    raise_for_failures(LocalExecutor(profile, workers=args.workers, timeout_s=7200, progress=True).run(order))
    print(json.dumps({f"{k[0]} | {k[1]}": str(v) for k, v in folders.items()}, indent=1))
    if args.run_only:
        return
    table = discretisation_table(folders)
    with pd.option_context("display.width", 250, "display.max_columns", 50, "display.float_format", "{:.4g}".format):
        print(table.T.to_string())
        spread = (table.max() - table.min()) / table.loc[reference].abs()
        print("\nlargest change against the reference (flag > 10 %):")
        print(pd.DataFrame({"spread": spread, "flag": spread > FLAG}).to_string())
    if args.json:
        args.json.write_text(table.to_json(orient="index", indent=1))


if __name__ == "__main__":
    main()
