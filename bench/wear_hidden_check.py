"""Partial hidden-effect check (docs/wear-mechanisms.md): a mechanism switched on in the 6-strand / 0.25 mm runs of
bench/wear_discretisation.py is fitted with the 3-strand runs. Folder paths: the /tmp workspace of that script (edit)."""
import sys, math
sys.path.insert(0, "bench")
from pathlib import Path
import numpy as np
from scipy.optimize import brentq
from wear_discretisation import load_run
from bionic.metrics import mechanisms as mech
base = {"smooth": "/tmp/wear_ws/wear-disc/sliding/sliding-d9e4a8e695a1", "bumped": "/tmp/wear_ws/wear-disc/sliding/sliding-35f898269e48"}
truth6 = {"smooth": "/tmp/wear_ws/wear-disc/sliding/sliding-2d88fc9fb0f8", "bumped": "/tmp/wear_ws/wear-disc/sliding/sliding-4e36e8443390"}
truth25 = {"smooth": "/tmp/wear_ws/wear-disc/sliding/sliding-569f79caaa90", "bumped": "/tmp/wear_ws/wear-disc/sliding/sliding-541d3c1dd392"}
B = {k: load_run(Path(v))[2] for k, v in base.items()}
for tname, T in (("6 strands", truth6), ("0.25 mm", truth25)):
    R = {k: load_run(Path(v))[2] for k, v in T.items()}
    for name, true, lo, hi in (("pressure_power", 0.5, 0.0, 1.0), ("pressure_power", 0.8, 0.0, 1.0), ("track_engagement", 0.5e-3, 1e-6, 5e-3), ("track_engagement", 2e-3, 1e-6, 5e-3)):
        r_true = mech.calibrated_ratio(R["smooth"], R["bumped"], name, true)["ratio"]
        f = lambda v: mech.calibrated_ratio(B["smooth"], B["bumped"], name, v)["ratio"] - r_true
        fit = brentq(f, lo, hi) if f(lo) * f(hi) < 0 else float("nan")
        print(f"truth {tname} {name} {true:g}: ratio {r_true:.3f} -> fitted on 3 strands {fit:.4g} ({(fit/true-1)*100:+.1f} %)")
    r_null = mech.calibrated_ratio(R["smooth"], R["bumped"], "archard", 1)["ratio"]
    f = lambda v: mech.calibrated_ratio(B["smooth"], B["bumped"], "pressure_power", v)["ratio"] - r_null
    print(f"null (Archard) truth {tname}: ratio {r_null:.3f}; pressure_power on 3 strands reaches it at m {'> 1 (at the neutral bound)' if f(1.0) < 0 else 'in range'}; track: lambda {'0 (neutral)' if mech.calibrated_ratio(B['smooth'], B['bumped'], 'track_engagement', 0)['ratio'] < r_null else '>0'}")
