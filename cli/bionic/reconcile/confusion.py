"""The measured confusion matrix of the reconcile decision.

For every truth (a library effect at a stated parameter, or none: the null) the real simulator
predicts the measured conditions once (cached run folders); many noisy replicate data sets are
drawn from those predictions, and each goes through the whole decision (scales, forward selection,
the verdict).  Only the statistics repeat: the candidates' signature runs are the same for every
replicate.  The "re-simulated" model of a replicate is its interpolated fit (a real re-simulation
per replicate would cost n runs each); docs/reconcile.md says so next to the table.

Outcome of one replicate: ``correct`` (the truth is the named effect: verdict effect, prior edge
or partly explained), ``wrong`` (another effect named), ``ambiguous``, ``unexplained`` and
``no missing effect``; for the null, ``no missing effect`` is the correct answer and any named
effect (or ambiguous) is a false positive.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from bionic.reconcile import selection
from bionic.reconcile.candidates import simulate_candidates
from bionic.reconcile.effects import LIBRARY
from bionic.reconcile.measured import parse_measured
from bionic.reconcile.problem import Criteria, Verdict
from bionic.reconcile.responses import RESPONSES
from bionic.reconcile.setup import set_up
from bionic.reconcile.simulate import Point

if TYPE_CHECKING:  # pragma: no cover
    from bionic.session import Session

OUTCOMES = ("correct", "wrong", str(Verdict.AMBIGUOUS), str(Verdict.UNEXPLAINED), str(Verdict.NO_MISSING_EFFECT))


def outcome(truth: str | None, verdict: Verdict, named: Sequence[str]) -> str:
    """One replicate's outcome (module docstring)."""
    if Verdict(verdict).names_effect:
        if truth is None:
            return "wrong"
        return "correct" if named and named[0] == truth else "wrong"
    return str(verdict)


@dataclass(frozen=True)
class Design:
    """The measured design a confusion matrix is made for: one run kind, its responses, the conditions."""

    kind: str
    responses: Sequence[str]
    conditions: Sequence[dict[str, Any]]


@dataclass(frozen=True)
class Trial:
    """What is drawn and decided: truths {effect or None: theta}, relative noise levels, replicates
    per level, the random seed, the library effects tried, the criteria and the selection cap."""

    truths: dict[str | None, float | None]
    noise_levels: Sequence[float]
    replicates: int
    rng_seed: int = 0
    effects: list[str] | None = None
    criteria: Criteria = field(default_factory=Criteria)
    max_effects: int = 2


def _theta(truth: str, theta: float | None) -> float:
    if theta is None:
        raise ValueError(f"truth {truth!r}: a parameter value is required")
    return float(theta)


def confusion_matrix(session: Session, design: Design, trial: Trial) -> tuple[pd.DataFrame, dict[str, Any]]:
    """(table of outcome fractions per truth and noise level, costs)."""
    started = time.time()
    frame = pd.DataFrame([{"kind": design.kind, "id": f"c{i + 1}", **c} for i, c in enumerate(design.conditions)])
    for name in [design.responses] if isinstance(design.responses, str) else design.responses:
        frame[name] = RESPONSES[name].low * 2 or 1.0
        frame[f"u_{name}"] = 1.0
    setup = set_up(session, parse_measured(frame, "confusion"), seed=0)
    n = setup.data.n
    cands = simulate_candidates(setup, trial.effects)
    base_raw, models = cands.base_raw, cands.models
    clean: dict[str | None, np.ndarray] = {}
    for truth, theta in trial.truths.items():
        if truth is None:
            clean[truth] = base_raw
            continue
        if truth in models and models[truth].effect.exact:  # post-processing: exact from the base runs
            clean[truth] = models[truth].model(_theta(truth, theta))
            continue
        truth_rows = setup.rows_of(LIBRARY[truth].apply(setup.base, _theta(truth, theta)))
        clean[truth] = setup.predict(Point(truth_rows, truth_rows, label=f"confusion: truth {truth}"))
    rng = np.random.default_rng(trial.rng_seed)
    criteria = trial.criteria
    records = []
    stats_started = time.time()
    for noise in trial.noise_levels:
        for truth, values in clean.items():
            counts = dict.fromkeys(OUTCOMES, 0)
            for _ in range(trial.replicates):
                y = values * (1.0 + noise * rng.standard_normal(n))
                problem = setup.problem(y, noise * np.abs(values))
                base = selection.base_model(problem, base_raw, criteria.alpha)
                sel = selection.select(problem, criteria, base_raw, models, max_effects=trial.max_effects, loo=False)
                judged = selection.judge(problem, criteria, sel, base, sel.raw if sel.adopted else None)
                counts[outcome(truth, judged.verdict, [a.name for a in sel.adopted])] += 1
            records.append(
                {
                    "truth": truth or "none (null)",
                    "theta": trial.truths[truth],
                    "noise_rel": noise,
                    "replicates": trial.replicates,
                    **{k: v / trial.replicates for k, v in counts.items()},
                }
            )
    sim = setup.sim
    costs = {
        "engine_runs_executed": sim.executed,
        "engine_runs_reused": sim.cached,
        "distinct_runs": len(sim._seen),
        "wall_time_s": time.time() - started,
        "statistics_time_s": time.time() - stats_started,
        "conditions": n,
    }
    return pd.DataFrame.from_records(records), costs
