"""Synthetic measured data from the real simulator, for honesty tests of the reconcile.

`synthetic_measurements` simulates given conditions with one effect switched on (or none: a
null data set), adds Gaussian noise of a known relative size and returns a measured-data table
(with the stated uncertainty u = noise size) that `bionic reconcile` reads like a lab's CSV.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Sequence

import numpy as np
import pandas as pd

from bionic.reconcile.effects import LIBRARY
from bionic.reconcile.measured import RESPONSES, MeasuredData, parse_measured
from bionic.reconcile.simulate import Simulator, engine_study, row_study, run_kind_of

if TYPE_CHECKING:  # pragma: no cover
    from bionic.session import Session


def synthetic_measurements(session: "Session", kind: str, response: str, conditions: Sequence[dict[str, Any]],
                           effect: str | None = None, theta: float | None = None, noise_rel: float = 0.01,
                           rng_seed: int = 1, sim_seed: int = 0) -> tuple[pd.DataFrame, np.ndarray]:
    """(measured table, noise-free values): the study of `session` with `effect` at `theta` (or the
    base model), simulated at each condition with placement seed `sim_seed`, plus noise."""
    base = session.study
    truth = LIBRARY[effect].apply(base, float(theta)) if effect else base
    rows = [row_study(truth, dict(c), f"synthetic {i + 1}") for i, c in enumerate(conditions)]
    # the runs need only the effect's engine values (post values change how a run is read), in the
    # run kind the effect asks for: post-processing truths share one set of runs
    used = [(LIBRARY[effect], float(theta))] if effect else []
    run_study = engine_study(base, used)
    engine_rows = [row_study(run_study, dict(c), f"synthetic {i + 1}") for i, c in enumerate(conditions)]
    frame = pd.DataFrame([{"kind": kind, "id": f"s{i + 1}", **c} for i, c in enumerate(conditions)])
    frame[response] = 1.0  # placeholder: only the conditions are used here
    data: MeasuredData = parse_measured(frame.assign(**{response: RESPONSES[response].low * 2 or 1.0, f"u_{response}": 1.0}), "synthetic")
    sim = Simulator(session, seed=sim_seed)
    values, _ = sim.predict(data, engine_rows, rows, f"synthetic data ({effect or 'no effect'})",
                            run_kind_of([e for e, _ in used]))
    clean = np.array(values)
    rng = np.random.default_rng(rng_seed)
    noisy = clean * (1.0 + noise_rel * rng.standard_normal(len(clean)))
    frame[response] = noisy
    frame[f"u_{response}"] = noise_rel * np.abs(clean)
    return frame, clean
