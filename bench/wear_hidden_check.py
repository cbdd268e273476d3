"""Partial hidden-effect check of the contact-data wear mechanisms (docs/wear-mechanisms.md):
truth = a mechanism switched on in the 6-strand or 0.25 mm-slice runs of bench/wear_discretisation.py
(bumped / smooth at D 2.975 / S 1.0, K calibrated on the smooth plate); model = the 3-strand,
0.5 mm runs; prints the parameter that makes the model's ratio equal the truth's, and the null
case (Archard truth).  Needs the runs of bench/wear_discretisation.py in the same workspace.

    PYTHONPATH=$PWD/cli .venv/bin/python bench/wear_hidden_check.py --workspace /tmp/ws
"""

from __future__ import annotations

import argparse
from pathlib import Path

from scipy.optimize import brentq

from bionic.engine.profile import EngineProfile
from bionic.metrics import mechanisms as mech
from wear_discretisation import REFERENCE, case_folders, load_run  # bench/ is on sys.path

CASES = (("pressure_power", 0.5, 0.0, 1.0), ("pressure_power", 0.8, 0.0, 1.0),
         ("track_engagement", 0.5e-3, 1e-6, 5e-3), ("track_engagement", 2e-3, 1e-6, 5e-3))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workspace", type=Path, required=True)
    args = parser.parse_args()
    folders = case_folders(args.workspace, EngineProfile.from_environment())
    model = {plate: load_run(folders[(REFERENCE, plate)])[2] for plate in ("smooth", "bumped")}
    for truth_name in ("6 strands, 0.5 mm", "3 strands, 0.25 mm"):
        truth = {plate: load_run(folders[(truth_name, plate)])[2] for plate in ("smooth", "bumped")}
        for name, true, lo, hi in CASES:
            target = mech.calibrated_ratio(truth["smooth"], truth["bumped"], name, true)["ratio"]
            gap = lambda v: mech.calibrated_ratio(model["smooth"], model["bumped"], name, v)["ratio"] - target  # noqa: E731
            fitted = brentq(gap, lo, hi) if gap(lo) * gap(hi) < 0 else float("nan")
            print(f"truth {truth_name}: {name} {true:g} (ratio {target:.3f}) -> fitted {fitted:.4g} "
                  f"({(fitted / true - 1) * 100:+.1f} %)")
        null = mech.calibrated_ratio(truth["smooth"], truth["bumped"], "archard", 1.0)["ratio"]
        at_bound = mech.calibrated_ratio(model["smooth"], model["bumped"], "pressure_power", 1.0)["ratio"] < null
        print(f"truth {truth_name}: Archard (ratio {null:.3f}) -> pressure_power needs m "
              f"{'> 1: at its neutral bound' if at_bound else '< 1'}")


if __name__ == "__main__":
    main()
