"""The next design region after an optimum on the region's edge (issue 21: "an optimum on the
design's edge suggests the next region ... and the study can run it").

An optimum on an edge says the best plate may lie outside the studied range, not where. The
classical next step (Box & Wilson; Myers, Montgomery & Anderson-Cook, ch. 5) moves the region
towards the edge and fits again. Here each factor whose optimum sits at a limit is shifted by
`step` x its range width towards that limit (range width kept, the other factors kept), and
every corner of the new region must be a study the validators accept (a bump diameter above 0,
a flattening below half the diameter, ...): `feasible` answers that for a candidate, and the
step is halved up to `HALVINGS` times until it does. A factor that cannot move at all is at its
physical limit, and the reason is kept.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

from bionic.units import unit_of

#: how many times the shift is halved before a factor counts as at its physical limit
HALVINGS = 4
#: at most this many factors' corners are checked (2^k studies)
MAX_CHECKED_FACTORS = 6


@dataclass(frozen=True)
class FactorRange:
    """A design factor's natural range: its name, the study field it sets, low (coded -1), high (+1)."""

    name: str
    path: str
    low: float
    high: float

    @property
    def width(self) -> float:
        return self.high - self.low


@dataclass(frozen=True)
class Move:
    """What happened to one edge factor: its old and new range, and why it moved less (or not)."""

    factor: str
    side: str  # "low" | "high": the limit the optimum sat at
    old: tuple[float, float]
    new: tuple[float, float]
    limited_by: str = ""  # the validator's line when the full step was refused
    unit: str = ""

    @property
    def moved(self) -> bool:
        return self.new != self.old

    def describe(self) -> str:
        u = f" {self.unit}" if self.unit else ""
        if not self.moved:
            return f"{self.factor} stays {self.old[0]:g}-{self.old[1]:g}{u}: at its physical limit ({self.limited_by})"
        text = f"{self.factor} {self.old[0]:g}-{self.old[1]:g} -> {self.new[0]:g}-{self.new[1]:g}{u}"
        return text + (f" (less than the full step: {self.limited_by})" if self.limited_by else "")


@dataclass(frozen=True)
class NextRegion:
    """The shifted region: every factor's new range and the moves of the edge factors."""

    factors: tuple[FactorRange, ...]
    moves: tuple[Move, ...]

    @property
    def moved(self) -> bool:
        return any(m.moved for m in self.moves)


#: a candidate region's corners (factor path -> value) -> "" if a study accepts every corner, else why not
Feasibility = Callable[[Sequence[Mapping[str, float]]], str]


def corners(factors: Sequence[FactorRange]) -> list[dict[str, float]]:
    """Every corner of the region (factor path -> value); the first MAX_CHECKED_FACTORS factors vary."""
    varied = factors[:MAX_CHECKED_FACTORS]
    fixed = {f.path: f.low for f in factors[MAX_CHECKED_FACTORS:]}
    return [
        {**fixed, **{f.path: v for f, v in zip(varied, values)}}
        for values in itertools.product(*[(f.low, f.high) for f in varied])
    ]


def next_region(
    factors: Sequence[FactorRange], edge: Mapping[str, str], feasible: Feasibility, step: float = 0.5
) -> NextRegion:
    """Shift each factor named in `edge` ({name: "low" | "high"}) by `step` x its width towards
    that side; factors are moved one at a time, each with the largest step (full, then halved up
    to HALVINGS times) that keeps every corner feasible."""
    if not 0 < step <= 1:
        raise ValueError(f"step = {step}: must be in (0, 1] (a fraction of the range width)")
    current = list(factors)
    moves: list[Move] = []
    for i, factor in enumerate(factors):
        side = edge.get(factor.name)
        if side not in ("low", "high"):
            continue
        sign = -1.0 if side == "low" else 1.0
        reason = ""
        chosen = factor
        for halving in range(HALVINGS + 1):
            shift = sign * step * factor.width / 2**halving
            candidate = FactorRange(factor.name, factor.path, _round(factor.low + shift), _round(factor.high + shift))
            trial = [*current[:i], candidate, *current[i + 1 :]]
            why = feasible(corners(trial))
            if not why:
                chosen = candidate
                break
            reason = reason or why
        current[i] = chosen
        moves.append(
            Move(factor.name, side, (factor.low, factor.high), (chosen.low, chosen.high), reason, unit_of(factor.path))
        )
    return NextRegion(tuple(current), tuple(moves))


def _round(value: float) -> float:
    """Ranges written to a study file: 6 significant digits (no 2.9999999999)."""
    return float(f"{value:.6g}")
