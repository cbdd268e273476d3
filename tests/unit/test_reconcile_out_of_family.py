"""The reconcile on truths it has never seen, and degenerate reconcilers failing the same checks
(no engine: the model is the simulator's stored runs, tests/unit/out_of_family.py says how).

Each case's expected verdict is written in out_of_family.py before it is run; `truths.score` is the
one check, applied to the command's own answer (`workflow.reconcile`, reconcile.json) for the
out-of-family truths and to all three reconcilers for the degenerate-reconciler test.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest
from out_of_family import (
    EFFECTS,
    NOISE,
    RECONCILERS,
    Case,
    FakeSession,
    cases,
    in_family,
    label,
    measured,
    out_of_family,
    outcome_of_payload,
    prepare,
    real,
    stored,
)
from reconcile_fake import FakeSimulator

from bionic.reconcile import truths, workflow
from bionic.reconcile.problem import Verdict
from bionic.reconcile.setup import set_up
from bionic.reconcile.simulate import Simulator, row_study

PAPER = {"plate_kind": "bumped", "bump_diameter_mm": 2.975, "bump_spacing_mm": 1.0}


# ------------------------------------------------------------------------------ the truths themselves
def test_the_rigid_cylinder_model_is_archard_at_m_1_and_hertz_below() -> None:
    """At m = 1 the patch integral is the load (Archard), on the bumps times the flank factor
    <1 / cos^2 phi> (+2.2 % on the paper plate); at m < 1 the high-pressure caps wear less per unit load
    than the line contact; the smooth plate's level grows as F^((1+m)/2)."""
    base = stored().base
    smooth, bumped = row_study(base, {"plate_kind": "smooth"}), row_study(base, PAPER)
    smooth_1n = row_study(base, {"plate_kind": "smooth", "load_N": 1.0})
    assert truths.pressure_integral(smooth, 1.0) == pytest.approx(0.5, rel=1e-9)
    assert truths.pressure_integral(bumped, 1.0) / 0.5 == pytest.approx(1.0215, abs=5e-4)
    low = truths.pressure_integral(bumped, 0.55) / truths.pressure_integral(smooth, 0.55)
    assert low < 0.6
    assert truths.pressure_integral(smooth_1n, 0.55) / truths.pressure_integral(smooth, 0.55) == pytest.approx(
        2.0 ** ((1 + 0.55) / 2), rel=1e-9
    )


def test_contact_fatigue_makes_bumps_wear_more() -> None:
    """Fatigue per cap passage: bumped / smooth 1.79 on the paper plate at 0.5 N, above 1 on every plate."""
    base = stored().base
    law = truths.contact_fatigue(row_study(base, PAPER))
    smooth = law(row_study(base, {"plate_kind": "smooth"}))
    # 1.79, not 1.80: the smooth plate's line contact fatigues a little too
    assert law(row_study(base, PAPER)) / smooth == pytest.approx(1.79, abs=0.005)
    for conditions in stored().conditions:
        if conditions["plate_kind"] == "bumped":
            same_load = row_study(base, {"plate_kind": "smooth", "load_N": conditions["load_N"]})
            assert law(row_study(base, conditions)) > 1.1 * law(same_load), label(conditions)


def test_the_score_is_strict_about_what_is_named() -> None:
    expected = truths.Expected(frozenset({Verdict.EFFECT}), "wear_pressure_power", 0.6, 0.05)
    good = truths.Outcome(Verdict.EFFECT, ("wear_pressure_power",), (), {"wear_pressure_power": 0.62})
    assert truths.score(expected, good).passed
    extra = truths.Outcome(Verdict.EFFECT, ("wear_pressure_power", "wear_track_engagement"), (), good.parameters)
    assert "exactly" in truths.score(expected, extra).why
    off = truths.Outcome(Verdict.EFFECT, ("wear_pressure_power",), (), {"wear_pressure_power": 0.7})
    assert not truths.score(expected, off).passed
    tie = truths.Outcome(Verdict.AMBIGUOUS, (), ("wear_pressure_power", "wear_third_body_grit"), {})
    assert "verdict ambiguous" in truths.score(expected, tie).why
    never = truths.Expected(frozenset({Verdict.PARTLY_EXPLAINED}), forbidden=frozenset({"wear_third_body_grit"}))
    assert not truths.score(never, truths.Outcome(Verdict.PARTLY_EXPLAINED, ("wear_third_body_grit",))).passed


# ------------------------------------------------------------------------------ the command on them
@pytest.fixture()
def stored_engine(monkeypatch: pytest.MonkeyPatch) -> Iterator[list[FakeSimulator]]:
    """Every reconcile in the test predicts with the stored real runs."""
    made: list[FakeSimulator] = []

    def fake_set_up(session: Any, data: Any, *, seed: int = 0, simulator: Simulator | None = None) -> Any:
        sim = FakeSimulator(session, metrics=stored().metrics)
        made.append(sim)
        return set_up(session, data, seed=seed, simulator=sim)

    monkeypatch.setattr(workflow, "set_up", fake_set_up)
    yield made


def _csv(case: Case, values: np.ndarray, path: Path) -> Path:
    by_label = {label(c): c for c in stored().conditions}
    frame = pd.DataFrame([{"kind": "sliding", "id": r, **by_label[r]} for r in case.rows])
    frame["mass_loss_mg"] = values
    frame["u_mass_loss_mg"] = NOISE * values
    frame["data_origin"] = "synthetic"
    frame.to_csv(path, index=False)
    return path


@pytest.mark.slow  # 3-4 CPU-s each, 13-17 s wall at load 8: the whole command (outputs, discrepancy laws, plot)
@pytest.mark.parametrize("index", range(len(out_of_family())), ids=[c.truth.name for c in out_of_family()])
def test_an_out_of_family_truth_gets_its_expected_verdict(index: int, tmp_path: Path, stored_engine) -> None:
    """`bionic reconcile` (the workflow, reconcile.json) on replicate 0 of a truth that is not the
    simulator: the expected verdict written in out_of_family.py; the in-memory reconciler the
    degenerate test compares with answers the same."""
    case = out_of_family()[index]
    values = measured(case, 0)
    path = _csv(case, values, tmp_path / "truth.csv")
    result = workflow.reconcile(
        FakeSession(stored().base, tmp_path / "study"), path, workflow.ReconcileOptions(effects=EFFECTS)
    )
    p = result.payload()
    got = outcome_of_payload(p)
    check = truths.score(case.expected, got)
    assert check.passed, (check.why, p["words"])
    assert p["significance"]["significant"], "an out-of-family truth here must leave a gap in the base model"
    same = real(prepare(case, values))
    assert (same.verdict, same.named) == (got.verdict, got.named)
    for nm in got.named:
        assert math.isclose(same.parameters[nm], got.parameters[nm], rel_tol=1e-6, abs_tol=1e-9)


@pytest.mark.parametrize("index", range(len(in_family())), ids=[c.truth.name for c in in_family()])
def test_an_in_family_truth_gets_its_expected_verdict(index: int) -> None:
    case = in_family()[index]
    got = real(prepare(case, measured(case, 0)))
    check = truths.score(case.expected, got)
    assert check.passed, check.why


# ------------------------------------------------------------------------------ degenerate reconcilers
@pytest.mark.slow  # 7.7 CPU-s, 23 s wall at load 8: three reconcilers on every case
def test_degenerate_reconcilers_fail_the_checks_the_real_one_passes() -> None:
    """The same score over every case (in and out of family), on replicate 1 (the tests above use
    replicate 0): the real reconcile passes them all; one that always answers "ambiguous" (the truth
    always among its tied) passes only the paper's exactly determined rows; one that always names
    the largest model fails them all."""
    every = cases()
    passed: dict[str, list[bool]] = {name: [] for name in RECONCILERS}
    for case in every:
        prepared = prepare(case, measured(case, 1))
        for name, reconciler in RECONCILERS.items():
            passed[name].append(truths.score(case.expected, reconciler(prepared)).passed)
    assert all(passed["real reconcile"]), passed["real reconcile"]
    only_ties = [Verdict.AMBIGUOUS in c.expected.verdicts for c in every]
    assert passed["always ambiguous"] == only_ties and sum(only_ties) == 1
    assert not any(passed["most parameters"])
