"""The sliding path of `bionic reconcile` against the real simulator: a smooth-plate friction
measurement made with free sphere rotation (rolling friction 0.1) hidden in it, one short run
per model (12 mm stalk, one stroke of 4 mm: its 3 mm steady window gives the friction coefficient).
The runs go to the session's shared workspace: the base model's run is the smooth run of
tests/integration/test_reconcile_wear_hidden.py's model, simulated once."""

from __future__ import annotations

from pathlib import Path

import pytest

from bionic.engine.executors import LocalExecutor
from bionic.reconcile.synthetic import Synthetic, synthetic_measurements
from bionic.reconcile.workflow import ReconcileOptions, reconcile
from bionic.session import Session
from bionic.study import load_study

pytestmark = pytest.mark.engine

SHORT = ["sliding.stalk_length_mm=12", "sliding.strokes=1", "sliding.stroke_mm=4", "plate.kind=smooth"]


def test_hidden_free_rotation_lowers_friction(engine, shared_runs: Path, tmp_path: Path) -> None:
    study = load_study(None, profile="quick", overrides=SHORT)
    session = Session(study, shared_runs, engine, LocalExecutor(engine, workers=2, progress=False), progress=False)
    frame, clean = synthetic_measurements(
        session,
        Synthetic(
            "sliding", "friction_coefficient", [{"load_N": 0.5}], "free_rotation", 0.1, noise_rel=0.02, rng_seed=3
        ),
    )
    measured = tmp_path / "friction.csv"
    frame.to_csv(measured, index=False)
    p = reconcile(session, measured, ReconcileOptions(out_dir=tmp_path / "out")).payload()
    assert p["verdict"] == "effect", p["decision"]["reasons"]
    assert p["effect"] == "free_rotation"
    # one measurement, one parameter: the fit is exact; mu_r within 3 se + 0.02 of the hidden 0.1
    assert abs(p["parameter"]["value"] - 0.1) <= 3 * p["parameter"]["se"] + 0.02
    before = p["gap_before"]["per_response"]["friction_coefficient"]["rmse"]
    after = p["gap_after"]["per_response"]["friction_coefficient"]["rmse"]
    assert after <= 0.5 * before
    assert "cohesion" in p["candidates"] and p["candidates"]["cohesion"]["p_value"] > 0.01
