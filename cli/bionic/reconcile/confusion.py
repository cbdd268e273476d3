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
from typing import TYPE_CHECKING, Any, Sequence

import numpy as np
import pandas as pd

from bionic.reconcile import selection, stats
from bionic.reconcile.effects import LIBRARY
from bionic.reconcile.measured import RESPONSES, parse_measured
from bionic.reconcile.scales import SCALES, Calibrator
from bionic.reconcile.simulate import Simulator, row_study

if TYPE_CHECKING:  # pragma: no cover
    from bionic.session import Session

NAMED = ("effect", "prior edge", "partly explained")
OUTCOMES = ("correct", "wrong", "ambiguous", "unexplained", "no missing effect")


def outcome(truth: str | None, verdict: str, named: Sequence[str]) -> str:
    """One replicate's outcome (module docstring)."""
    if verdict in NAMED:
        if truth is None:
            return "wrong"
        return "correct" if named and named[0] == truth else "wrong"
    return verdict


def confusion_matrix(session: "Session", kind: str, response: str | Sequence[str], conditions: Sequence[dict[str, Any]],
                     truths: dict[str | None, float | None], noise_levels: Sequence[float], replicates: int,
                     rng_seed: int = 0, effects: list[str] | None = None, alpha: float = stats.ALPHA,
                     bic_margin: float = stats.BIC_MARGIN, max_effects: int = 2) -> tuple[pd.DataFrame, dict[str, Any]]:
    """(table of outcome fractions per truth and noise level, costs)."""
    from bionic.reconcile.workflow import ReconcileOptions, simulate_candidates

    started = time.time()
    frame = pd.DataFrame([{"kind": kind, "id": f"c{i + 1}", **c} for i, c in enumerate(conditions)])
    for name in ([response] if isinstance(response, str) else list(response)):
        frame[name] = RESPONSES[name].low * 2 or 1.0
        frame[f"u_{name}"] = 1.0
    data = parse_measured(frame, "confusion")
    obs = data.observations
    n = data.n
    labels = [str(v) for v in obs["label"]]
    base = session.study
    rows = [row_study(base, data.condition_values(i), labels[i]) for i in range(n)]
    sim = Simulator(session, seed=0)
    options = ReconcileOptions(effects=effects, alpha=alpha, bic_margin=bic_margin, max_effects=max_effects)
    base_raw, _, models, _, _ = simulate_candidates(sim, data, rows, options)
    clean: dict[str | None, np.ndarray] = {}
    for truth, theta in truths.items():
        if truth is None:
            clean[truth] = base_raw
            continue
        if truth in models and models[truth].effect.exact:  # post-processing: exact from the base runs
            clean[truth] = models[truth].model(float(theta))
            continue
        truth_study = LIBRARY[truth].apply(base, float(theta))
        truth_rows = [row_study(truth_study, data.condition_values(i), labels[i]) for i in range(n)]
        values, _ = sim.predict(data, truth_rows, truth_rows, f"confusion: truth {truth}")
        clean[truth] = np.array(values)
    cond_frame = obs[data.conditions].copy()
    responses = list(obs["response"])
    rng = np.random.default_rng(rng_seed)
    records = []
    stats_started = time.time()
    for noise in noise_levels:
        for truth, values in clean.items():
            counts = dict.fromkeys(OUTCOMES, 0)
            for _ in range(replicates):
                y = values * (1.0 + noise * rng.standard_normal(n))
                s = noise * np.abs(values)
                calibrate = Calibrator(y, s, responses, rows, list(SCALES.values()), True)
                calibrate = calibrate if calibrate.k else None
                gap0, _, signif, _ = selection.model_gap(y, s, base_raw, responses, cond_frame, True, calibrate, 0, alpha)
                crit = stats.base_criteria(y, s, base_raw, True, calibrate)
                sel = selection.select(y, s, True, responses, cond_frame, base_raw, models, calibrate, alpha,
                                       bic_margin, stats.COLLINEAR, max_effects, loo=False)
                judged = selection.judge(y, s, True, responses, cond_frame, labels, sel, signif["significant"], crit,
                                         sel.raw if sel.adopted else None, calibrate, alpha, bic_margin)
                counts[outcome(truth, judged.verdict, [a.name for a in sel.adopted])] += 1
            records.append({"truth": truth or "none (null)", "theta": truths[truth], "noise_rel": noise,
                            "replicates": replicates, **{k: v / replicates for k, v in counts.items()}})
    costs = {"engine_runs_executed": sim.executed, "engine_runs_reused": sim.cached,
             "distinct_runs": len(sim._seen), "wall_time_s": time.time() - started,
             "statistics_time_s": time.time() - stats_started, "conditions": n}
    return pd.DataFrame.from_records(records), costs
