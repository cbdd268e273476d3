"""Three-point bending of a stalk of rigid slices with the real engine (one run, 100 mm stalk,
100 slices of 4 atoms, ~0.12 M steps, ~15 s of engine CPU).

At the bond stiffness `bionic calibrate` found for rigid slices (k_n = 1.816e12 N/m^3, k_t
kept; docs/round-stalk.md) the measured E_eq is the target 1.814 GPa within 1 %, and the
force/deflection slope is the one the rigid-section springs predict, 1 / (L^3/48EI + L/4GA),
within 1 % (measured: -0.07 % and +0.08 %).
"""

from __future__ import annotations

import pytest

from bionic.engine.executors import LocalExecutor
from bionic.engine.run import prepare_run
from bionic.kinds.bending import bending_spec, read_bending_metrics
from bionic.study import load_study

pytestmark = pytest.mark.engine


def test_rigid_slices_bend_to_the_calibrated_modulus(engine, tmp_path):
    study = load_study(
        None, overrides=["stalk.representation=rigid_slices", "stalk.bond.normal_stiffness_N_per_m3=1.816e12"]
    )
    folder = prepare_run(bending_spec(study), tmp_path, "rigid", engine)
    outcome = LocalExecutor(engine, workers=1, timeout_s=600, progress=False).run([folder])[0]
    assert outcome.ok, outcome.message
    m = read_bending_metrics(folder)
    assert m["E_eq_Pa"] == pytest.approx(study.bending.target_modulus_Pa, rel=0.01)
    assert m["stiffness_N_per_m"] == pytest.approx(m["predicted_stiffness_N_per_m"], rel=0.01)
    assert m["stiffness_r2"] > 0.999
