"""The paper's wear test through `bionic reconcile` (issue 13): the wear coefficient K is a scale
the measurement calibrates (on the smooth plate), so the gap judged is the one that matters --
bumped vs smooth.  Short sliding runs (20 mm stalk, 2 strokes of 4 mm) keep it cheap; the full
study's numbers are in docs/reconcile.md.
"""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from bionic.engine.executors import LocalExecutor
from bionic.reconcile.workflow import ReconcileOptions, reconcile
from bionic.session import Session
from bionic.study import load_study

pytestmark = pytest.mark.engine

SHORT = ["sliding.stalk_length_mm=20", "sliding.strokes=2", "sliding.stroke_mm=4"]
PAPER = Path(__file__).resolve().parents[2] / "examples" / "measured" / "paper_wear_test.csv"


def test_paper_wear_test_calibrates_K_and_keeps_the_bump_gap(engine, tmp_path: Path, shared_runs: Path) -> None:
    session = Session(
        load_study(None, profile="quick", overrides=SHORT),
        shared_runs,
        engine,
        LocalExecutor(engine, workers=2, progress=False),
        progress=False,
    )
    started = time.time()
    # the post-processing Finnie effect and cohesion (one run per condition) keep this short; the
    # whole library on the full study is the documented run
    p = reconcile(
        session, PAPER, ReconcileOptions(out_dir=tmp_path / "out", effects=["finnie_wear", "cohesion"])
    ).payload()
    (k,) = p["scales"]
    print(
        f"\nK = {k['value']:.4g} ± {k['se']:.2g}; verdict {p['verdict']}: {p['words']}\n"
        f"runs executed {p['engine_runs']['executed']}, wall {time.time() - started:.1f} s"
    )
    assert k["field"] == "wear.archard_K" and k["calibrated_on"] == ["smooth"]
    # K scales the mass loss linearly: the calibrated smooth prediction is the measured 142.5 mg
    assert k["value"] > 0 and k["se"] == pytest.approx(k["value"] * 8.2 / 142.5, rel=1e-6)
    rows = {r["label"]: r for r in _rows(p)}
    assert abs(rows["smooth"]["z_base"]) <= 2
    assert rows["smooth"]["base"] == pytest.approx(142.5, rel=1e-9)
    # the model's bumped plate wears about as much as the smooth one: the test's -64 % is the gap
    assert rows["bumped_optimum"]["base"] > 100 and rows["bumped_optimum"]["z_base"] < -5
    assert p["significance"]["significant"]
    assert p["verdict"] not in ("effect", "prior edge")
    assert p["verdict"] == "unexplained", p["verdict_reasons"]
    (law,) = p["discrepancy"]["base"]
    assert law["chosen"]["condition"] == "plate_kind" and law["chosen"]["ratio"] < 0.5
    assert "bumped" in p["words"]


def _rows(p: dict) -> list[dict]:
    import pandas as pd

    return pd.read_csv(p["files"]["rows"]).to_dict("records")
