"""Which tests separate the mechanisms: the separation criterion and the smallest allocation.

Criterion (docs/plan.md).  The lab runs tests; test t with r_t specimens gives the mean mass loss
of its weighings.  Mechanism A predicts the vector p_A with covariance Sigma_A (its fitted
parameters' covariance propagated, plus the model's own scatter); the measurement covariance is
Sigma_y / r_t.  Mechanisms A and B are *separated* by a set of tests when

    delta_AB = sqrt( (p_A - p_B)^T (Sigma_y + Sigma_A + Sigma_B)^-1 (p_A - p_B) ) >= z_(1-alpha) + z_power,

i.e. the likelihood-ratio test between the two predicted outcomes (a Gaussian with both
mechanisms' prediction covariances added: the mean term of Box & Hill's 1967 divergence) at
one-sided level alpha rejects B with the stated power when A is true: power = Phi(delta - z_(1-alpha)).
The plan is the allocation r (0 .. r_max specimens per menu test) of the fewest specimens that
separates every pair; ties go to the larger smallest delta.  The search is exhaustive over all
(r_max + 1)^T allocations (the study section caps their number), so "smallest" is exact.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats as sps


@dataclass(frozen=True)
class Measurement:
    """How one specimen's weighings scatter: relative u (correlated between the weighings of the
    same specimen with `correlation`) and the balance's absolute u [mg]."""

    u_rel: float
    balance_u: float = 0.0
    correlation: float = 0.0

    def covariance(self, level: np.ndarray, specimen: np.ndarray) -> np.ndarray:
        """One specimen's covariance at each observation's `level`; `specimen[i]` names the test of
        observation i (weighings of one test share a specimen)."""
        level = np.asarray(level, float)
        rel = self.u_rel * level
        same = np.equal.outer(specimen, specimen)
        cov = np.where(same, self.correlation * np.outer(rel, rel), 0.0)
        cov[np.diag_indices_from(cov)] = rel**2 + self.balance_u**2
        return cov


@dataclass(frozen=True)
class Prediction:
    """One mechanism's predictions of every menu observation with their covariance."""

    name: str
    mean: np.ndarray
    cov: np.ndarray

    @property
    def u(self) -> np.ndarray:
        return np.sqrt(np.clip(np.diag(self.cov), 0.0, None))


@dataclass(frozen=True)
class Criterion:
    """Level alpha and power of the pairwise test: the distance delta a pair needs."""

    alpha: float = 0.05
    power: float = 0.9

    @property
    def delta(self) -> float:
        return float(sps.norm.ppf(1 - self.alpha) + sps.norm.ppf(self.power))

    def power_of(self, delta: float) -> float:
        return float(sps.norm.cdf(delta - sps.norm.ppf(1 - self.alpha)))


def pairs(predictions: Sequence[Prediction]) -> list[tuple[int, int]]:
    return list(itertools.combinations(range(len(predictions)), 2))


@dataclass(frozen=True)
class Menu:
    """The observations of every menu test: which test each observation belongs to."""

    tests: tuple[str, ...]
    test_of: np.ndarray  # observation -> test index

    def rows(self, test: int) -> np.ndarray:
        return np.flatnonzero(self.test_of == test)


def separation(a: Prediction, b: Prediction, menu: Menu, replicates: Sequence[int], measurement: Measurement) -> float:
    """delta_AB of an allocation (module docstring); 0 when no test is chosen."""
    reps = np.asarray(replicates, int)
    chosen = np.flatnonzero(reps[menu.test_of] > 0)
    if not len(chosen):
        return 0.0
    level = 0.5 * (a.mean + b.mean)
    sy = measurement.covariance(level[chosen], menu.test_of[chosen]) / reps[menu.test_of[chosen]][:, None]
    # averaging r specimens divides each pair of weighings' covariance by r (same specimens)
    cov = sy + a.cov[np.ix_(chosen, chosen)] + b.cov[np.ix_(chosen, chosen)]
    diff = a.mean[chosen] - b.mean[chosen]
    try:
        value = float(diff @ np.linalg.solve(cov, diff))
    except np.linalg.LinAlgError:
        value = float(diff @ np.linalg.pinv(cov) @ diff)
    return math.sqrt(max(value, 0.0))


@dataclass(frozen=True)
class Allocation:
    """Specimens per menu test and the distance of every pair it reaches."""

    replicates: tuple[int, ...]
    deltas: dict[tuple[int, int], float]
    separated: bool

    @property
    def specimens(self) -> int:
        return int(sum(self.replicates))

    @property
    def weakest(self) -> float:
        return min(self.deltas.values()) if self.deltas else math.inf


def evaluate(
    predictions: Sequence[Prediction],
    menu: Menu,
    replicates: Sequence[int],
    measurement: Measurement,
    criterion: Criterion,
) -> Allocation:
    deltas = {
        (i, j): separation(predictions[i], predictions[j], menu, replicates, measurement) for i, j in pairs(predictions)
    }
    return Allocation(tuple(int(r) for r in replicates), deltas, all(d >= criterion.delta for d in deltas.values()))


def smallest_plan(
    predictions: Sequence[Prediction],
    menu: Menu,
    measurement: Measurement,
    criterion: Criterion,
    replicates_max: int,
) -> Allocation:
    """The fewest specimens separating every pair (exhaustive; ties: the larger weakest delta).
    When no allocation separates every pair, the one with the largest weakest delta (its
    `separated` is False)."""
    n_tests = len(menu.tests)
    best: Allocation | None = None
    fallback: Allocation | None = None
    allocations = sorted(itertools.product(range(replicates_max + 1), repeat=n_tests), key=sum)
    for reps in allocations:
        if best is not None and sum(reps) > best.specimens:
            break
        if sum(reps) == 0:
            continue
        alloc = evaluate(predictions, menu, reps, measurement, criterion)
        if alloc.separated:
            if best is None or alloc.weakest > best.weakest:
                best = alloc
        elif best is None and (fallback is None or alloc.weakest > fallback.weakest):
            fallback = alloc
    if best is not None:
        return best
    if fallback is None:
        return evaluate(predictions, menu, (0,) * n_tests, measurement, criterion)
    return fallback
