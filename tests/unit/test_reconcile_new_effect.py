"""A new reconcile effect is one module: an Effect defined here (in the test), registered in the
library, is tried, adopted and judged by the unchanged package on synthetic rows made with it.

A fake simulator stands in for the engine (it records the jobs and invents the friction of a run
from its study), so the whole decision runs: the set-up, the candidates' signature runs, the
forward selection on the real-run path (RealRuns) and the verdict after re-simulation."""

from __future__ import annotations

from collections.abc import Iterator, Sequence

import numpy as np
import pandas as pd
import pytest
from reconcile_fake import FakeSimulator

from bionic.reconcile import selection
from bionic.reconcile.candidates import simulate_candidates
from bionic.reconcile.effects import LIBRARY, Effect, register
from bionic.reconcile.measured import parse_measured
from bionic.reconcile.problem import Verdict
from bionic.reconcile.setup import Setup, set_up
from bionic.reconcile.workflow import ReconcileOptions, choose
from bionic.study import Study, load_study

LOADS_N = (0.5, 1.0, 2.0, 3.0)
TRUE_MU = 0.42


def _loads_stated(study: Study, observations: pd.DataFrame) -> str | None:
    """The effect's own limit on the measured rows: it needs rows with a stated load."""
    if "load_N" not in observations or observations["load_N"].isna().all():
        return "needs sliding rows with a stated load_N"
    return None


#: the new effect: the stalk-steel sliding friction of the study is mis-set (one engine value)
STEEL_FRICTION = Effect(
    name="steel_friction",
    title="stalk-steel sliding friction",
    description="The stalk slides on the steel with another friction coefficient than the study's.",
    parameter="sliding friction coefficient",
    symbol="mu_s",
    unit="-",
    scale=1.0,
    display_unit="",
    kinds=("sliding",),
    responses=("friction_coefficient",),
    prior=lambda s: (0.1, 0.8),
    grid=lambda s: (0.6,),
    engine=lambda mu, s: {"materials.stalk_steel_friction": float(mu)},
    post=lambda mu, s: {},
    coordinate=lambda mu, s: mu,
    neutral_coordinate=lambda s: float(s.materials.stalk_steel_friction),
    neutral_side="low",
    needs_rows=_loads_stated,
    how="materials.stalk_steel_friction: mu_s",
)


def _metrics(kind: str, study: Study) -> dict[str, float]:
    return {"friction_coefficient": _friction(study)}


def _friction(study: Study) -> float:
    """Invented friction of a run: ~ the sliding friction (locked spheres) or the rolling friction
    (free spheres), plus adhesion that matters at small loads."""
    m = study.materials
    mu = m.stalk_steel_friction if study.sliding.sphere_rotation == "locked" else m.stalk_steel_rolling_friction
    return 0.8 * mu + 2e-7 * study.sliding.cohesion_energy_density_J_per_m3 / study.sliding.load_N


@pytest.fixture()
def library_with_the_new_effect() -> Iterator[Effect]:
    """The library with the test's effect registered (removed afterwards: the package is unchanged)."""
    before = dict(LIBRARY)
    register(STEEL_FRICTION)
    yield STEEL_FRICTION
    LIBRARY.clear()
    LIBRARY.update(before)


def _setup(frame: pd.DataFrame) -> Setup:
    study = load_study(None, profile="quick")
    session = type("Session", (), {"study": study})()
    return set_up(session, parse_measured(frame, "new effect"), simulator=FakeSimulator(session, metrics=_metrics))


def _friction_rows(values: Sequence[float] | float, u: float = 0.002) -> pd.DataFrame:
    return pd.DataFrame(
        {
            "kind": "sliding",
            "id": [f"F{load:g}" for load in LOADS_N],
            "load_N": LOADS_N,
            "plate_kind": "smooth",
            "friction_coefficient": values,
            "u_friction_coefficient": u,
        }
    )


def test_a_new_effect_is_adopted_on_rows_made_with_it(library_with_the_new_effect: Effect) -> None:
    effect = library_with_the_new_effect
    tried = [effect.name, "free_rotation", "cohesion"]
    # synthetic rows made with the new effect on (TRUE_MU), plus noise of the stated size
    maker = _setup(_friction_rows(0.25))
    clean = maker.predict(maker.point([(effect, TRUE_MU)]))
    assert clean == pytest.approx(0.8 * TRUE_MU)  # the effect really changes the run: friction ~ mu_s
    noisy = clean + 0.002 * np.random.default_rng(4).standard_normal(len(clean))

    setup = _setup(_friction_rows(list(noisy)))
    options = ReconcileOptions(effects=tried)
    problem = setup.problem(noisy, np.full(len(noisy), 0.002))
    cands = simulate_candidates(setup, options.effects)
    assert set(cands.models) == set(tried) and cands.models[effect.name].runs == len(LOADS_N)  # its grid runs
    base = selection.base_model(problem, cands.base_raw, options.alpha)
    assert base.significant  # 0.8 x 0.3153 vs 0.8 x 0.42: a real gap

    sel, resimulated = choose(setup, problem, cands, options)  # the real-run path: re-simulated with it
    judged = selection.judge(problem, options.criteria, sel, base, resimulated)
    assert sel.first.decision.verdict == Verdict.EFFECT and sel.first.decision.best == effect.name
    assert [a.name for a in sel.adopted] == [effect.name]
    assert judged.verdict == Verdict.EFFECT, judged.reasons
    adopted = sel.adopted[0]
    assert abs(adopted.theta - TRUE_MU) < 4 * adopted.se + 1e-3
    # the re-simulation ran the study with the effect's engine value (the fitted mu_s)
    assert resimulated is not None and resimulated == pytest.approx(0.8 * adopted.theta, rel=1e-9)
    # without the new effect the library has no answer for these rows
    without = ReconcileOptions(effects=tried[1:])
    cands = simulate_candidates(setup, without.effects)
    sel, resimulated = choose(setup, problem, cands, without)
    assert selection.judge(problem, without.criteria, sel, base, resimulated).verdict != Verdict.EFFECT


def test_the_new_effects_own_limit_skips_it(library_with_the_new_effect: Effect) -> None:
    """Rows without a stated load: the effect's needs_rows says why it is not tried."""
    frame = _friction_rows(0.25).drop(columns=["load_N", "id"]).iloc[:1]
    setup = _setup(frame)
    cands = simulate_candidates(setup, [library_with_the_new_effect.name, "cohesion"])
    assert set(cands.models) == {"cohesion"}
    assert cands.skipped == [{"effect": "steel_friction", "reason": "needs sliding rows with a stated load_N"}]
