"""Progress inside one engine run: how far the engine is, read from its growing screen output.

The deck says how many steps it will take (the sum of its `run N` commands, which continue the
step counter) and its `timestep`; the engine prints a thermo row (first column: the step) every
`thermo_every` steps to `stdout.txt` (unbuffered through `stdbuf`). `RunProgress.poll()` reads
the tail of that file and returns the latest step, the simulated time and the fraction done; the
executor turns that into a rich progress bar with an ETA. Only bionic's own rendered decks are
parsed (every line comes from a template); the parsers are tested on real output.
"""

from __future__ import annotations

import re
import time
from dataclasses import dataclass, field
from pathlib import Path

_RUN = re.compile(r"^run\s+(\d+)\s*$")
_TIMESTEP = re.compile(r"^timestep\s+(\S+)\s*$")
_ROW = re.compile(r"^\s*(\d+)\s+\S")
_HEADER = re.compile(r"^\s*Step\s")
#: bytes of the output's tail read per poll (thermo rows are < 200 characters)
TAIL_BYTES = 16384


@dataclass(frozen=True)
class DeckPlan:
    """What a deck will do: total steps over all its `run` commands and the time step [s]."""

    total_steps: int
    timestep_s: float


def plan_of_deck(text: str) -> DeckPlan:
    """Sum of the deck's `run N` lines and its (last) `timestep` value; 0 / nan if absent."""
    total, dt = 0, float("nan")
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        run = _RUN.match(line)
        if run:
            total += int(run.group(1))
            continue
        step = _TIMESTEP.match(line)
        if step:
            try:
                dt = float(step.group(1))
            except ValueError:
                pass
    return DeckPlan(total, dt)


def latest_step(text: str) -> int | None:
    """The step of the last thermo row in a piece of screen output: the rows of the last
    `Step ...` header's block (integer first column, until "Loop time of ..."), else of the
    block before it; None if no row is in the text."""
    lines = text.splitlines()
    header = max((i for i, line in enumerate(lines) if _HEADER.match(line)), default=None)
    if header is None:
        return None
    last = None
    for line in lines[header + 1 :]:
        row = _ROW.match(line)
        if not row:
            break  # the block ended ("Loop time of ...")
        last = int(row.group(1))
    if last is None:
        # a new block has only its header yet: the last row of the block before it
        previous = latest_step("\n".join(lines[:header]))
        return previous
    return last


@dataclass
class Snapshot:
    """One reading of a run's progress."""

    step: int
    total_steps: int
    simulated_s: float
    fraction: float
    eta_s: float | None


@dataclass
class RunProgress:
    """Reads a run folder's growing `stdout.txt` against its deck's plan."""

    folder: Path
    deck: str = "deck.lmp"
    output: str = "stdout.txt"
    started: float = field(default_factory=time.monotonic)
    plan: DeckPlan | None = None

    def __post_init__(self) -> None:
        if self.plan is None:
            try:
                self.plan = plan_of_deck((Path(self.folder) / self.deck).read_text(encoding="utf-8"))
            except OSError:
                self.plan = DeckPlan(0, float("nan"))

    def poll(self) -> Snapshot | None:
        """The latest step the engine printed, or None if nothing yet."""
        path = Path(self.folder) / self.output
        try:
            with path.open("rb") as handle:
                handle.seek(0, 2)
                size = handle.tell()
                handle.seek(max(0, size - TAIL_BYTES))
                tail = handle.read().decode("utf-8", errors="replace")
        except OSError:
            return None
        step = latest_step(tail)
        plan = self.plan or DeckPlan(0, float("nan"))
        if step is None or plan.total_steps <= 0:
            return None
        fraction = min(1.0, step / plan.total_steps)
        elapsed = time.monotonic() - self.started
        eta = elapsed * (1.0 - fraction) / fraction if fraction > 0.01 else None
        return Snapshot(step, plan.total_steps, step * plan.timestep_s, fraction, eta)
