"""`bionic sensitivity`'s one sample on the real engine: the short smooth + paper-optimum pair (the
section's 20 mm stalk, 1 stroke; the same runs as the wear hidden-effect tests' model at seed 0, so
shared through `shared_runs`) read as the sensitivity reads every sample (`pair_responses`)."""

from __future__ import annotations

from pathlib import Path

import pytest

from bionic.engine.executors import LocalExecutor
from bionic.kinds.sliding import KIND
from bionic.session import Session
from bionic.study import load_study
from bionic.workflows import sensitivity as ws

pytestmark = pytest.mark.engine


def test_the_base_pair_gives_the_documented_parameters(engine, shared_runs: Path) -> None:
    study = ws.short_base(load_study(None, profile="quick"))
    session = Session(study, shared_runs, engine, LocalExecutor(engine, workers=2, progress=False), progress=False)
    smooth, bumped = session.runner.run(KIND, ws.pair_jobs(study, {}, 0), label="sensitivity test")
    r = ws.pair_responses(smooth.folder, bumped.folder, bumped.metrics)
    # linear Archard: the same volume on both plates under one load and distance (+2 % on full runs,
    # docs/wear-mechanisms.md); a 3 mm steady window: within 10 %
    assert r.archard_ratio == pytest.approx(1.0, abs=0.10)
    # -64 % at m 0.57-0.59 and lambda ~1.0 mm on full quick runs (docs/wear-mechanisms.md); the short
    # runs move them by the seed scatter and the window (docs/sensitivity.md): m within 0.1, lambda a factor 2
    assert r.pressure_exponent == pytest.approx(0.58, abs=0.10)
    assert 0.5 < r.engagement_length_mm < 2.0
    # the load is shared by the patches: the mean per patch is positive and below the whole load
    assert 0 < r.normal_force_per_patch_N < study.sliding.load_N + 0.05


def test_the_base_grit_pair_gives_k3_over_k_for_the_paper_change(engine, shared_runs: Path) -> None:
    """The same pair run with grit (the wear hidden-effect tests' model grit runs, shared): K_3/K for
    the paper's -64 % above the reconcile's physical floor (grains abrade at least what the stalk
    contact they replace did: 2.25 on these runs, docs/reconcile.md) and within 25 % of the full
    quick runs' 6.37 (the short runs' 3 mm window moves m by 5 %; the slice spacing moves K_3/K by
    11-19 %, docs/sensitivity.md)."""
    from bionic.kinds.sliding_grit import KIND as GRIT

    study = ws.short_base(load_study(None, profile="quick"))
    session = Session(study, shared_runs, engine, LocalExecutor(engine, workers=2, progress=False), progress=False)
    smooth, bumped = session.runner.run(GRIT, ws.pair_jobs(study, {}, 0), label="sensitivity grit test")
    ratio = ws.grit_ratio_for_paper(smooth.metrics, bumped.metrics, study)
    assert 2.25 < ratio < 30.0
    assert ratio == pytest.approx(6.37, rel=0.25)
