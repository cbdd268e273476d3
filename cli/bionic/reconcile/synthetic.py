"""Synthetic measured data from the real simulator, for honesty tests of the reconcile.

`synthetic_measurements` simulates given conditions with one effect switched on (or none: a
null data set), adds Gaussian noise of a known relative size and returns a measured-data table
(with the stated uncertainty u = noise size) that `bionic reconcile` reads like a lab's CSV.
Every row carries ``data_origin = synthetic`` (measured.py): the reconcile and the report mark the
data as made by a model; the truth itself is not written (the hidden-effect tests keep it).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from bionic.reconcile.effects import LIBRARY
from bionic.reconcile.measured import parse_measured
from bionic.reconcile.responses import RESPONSES
from bionic.reconcile.setup import set_up

if TYPE_CHECKING:  # pragma: no cover
    from bionic.session import Session


@dataclass(frozen=True)
class Synthetic:
    """What to make: `response` of `kind` runs at `conditions`, with `effect` at `theta` (None: the
    base model), relative noise `noise_rel` drawn with `rng_seed`, runs placed with `sim_seed`."""

    kind: str
    response: str
    conditions: Sequence[dict[str, Any]]
    effect: str | None = None
    theta: float | None = None
    noise_rel: float = 0.01
    rng_seed: int = 1
    sim_seed: int = 0


def synthetic_measurements(session: Session, spec: Synthetic) -> tuple[pd.DataFrame, np.ndarray]:
    """(measured table, noise-free values): the study of `session` with the spec's effect (or the
    base model), simulated at each condition, plus noise."""
    frame = pd.DataFrame([{"kind": spec.kind, "id": f"s{i + 1}", **c} for i, c in enumerate(spec.conditions)])
    placeholder = {spec.response: RESPONSES[spec.response].low * 2 or 1.0, f"u_{spec.response}": 1.0}
    setup = set_up(session, parse_measured(frame.assign(**placeholder), "synthetic"), seed=spec.sim_seed)
    # the runs need only the effect's engine values (post values change how a run is read), in the
    # run kind the effect asks for: post-processing truths share one set of runs
    if spec.effect and spec.theta is None:
        raise ValueError(f"synthetic data with {spec.effect}: a parameter value (theta) is required")
    used = [(LIBRARY[spec.effect], float(spec.theta or 0.0))] if spec.effect else []
    point = setup.point(used, f"synthetic data ({spec.effect or 'no effect'})")
    clean = setup.predict(point)
    rng = np.random.default_rng(spec.rng_seed)
    noisy = clean * (1.0 + spec.noise_rel * rng.standard_normal(len(clean)))
    frame[spec.response] = noisy
    frame[f"u_{spec.response}"] = spec.noise_rel * np.abs(clean)
    frame["data_origin"] = "synthetic"
    return frame, clean
