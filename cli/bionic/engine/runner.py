"""The one loop every workflow runs engine work through: prepare -> execute -> fail -> read.

A Runner holds where runs go (workspace, group = the study's folder), how the engine is launched
(profile), who executes folders (an injected Executor: a local pool, Dask workers or a test
double), `force` and progress.  `run(kind, [(study, seed), ...])` prepares every folder first (a
bad point fails before any engine time), runs those not done (each distinct folder once; with
`force`, each folder is rerun once per Runner, not again when a later batch reuses it), stops on
any failure (nothing half-done becomes a result) and reads each folder's metrics through the kind.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

from bionic.engine.executors import Executor, raise_for_failures
from bionic.engine.job_index import job_key, lookup, remember
from bionic.engine.profile import EngineProfile
from bionic.engine.run import RunOutcome, prepare_run
from bionic.errors import DataError
from bionic.interrupts import raise_if_interrupted

if TYPE_CHECKING:  # pragma: no cover
    from bionic.kinds.base import RunKind
    from bionic.study import Study


class RunResult(NamedTuple):
    """One job's run folder and its metrics."""

    folder: Path
    metrics: dict[str, Any]


@dataclass
class Batch:
    """What one `Runner.run` did: outcomes by job (in job order), distinct folders, counts."""

    label: str
    outcomes: list[RunOutcome]
    folders: int
    executed: int
    reused: int


#: which study and profile asked for a run folder (not hashed, not an input: `bionic runs` reads it)
ORIGIN = "origin.json"


def record_origin(folder: Path, study: str, profile: str, seed: int) -> None:
    """Add (study, profile) to the folder's origin.json if new: the same run can serve several
    profiles when the profile does not change its parameters."""
    import json

    from bionic.files import atomic_write_text

    path = Path(folder) / ORIGIN
    try:
        known = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        known = {}
    entries = [e for e in known.get("requested_by", []) if isinstance(e, dict)]
    entry = {"study": study, "profile": profile, "seed": seed}
    if entry not in entries:
        atomic_write_text(path, json.dumps({"requested_by": [*entries, entry]}, indent=2, sort_keys=True) + "\n")


@dataclass
class Runner:
    """Runs jobs of a run kind through an injected executor (see the module docstring)."""

    workspace: Path
    group: str
    profile: EngineProfile
    executor: Executor
    force: bool = False
    progress: bool = True
    batches: list[Batch] = field(default_factory=list)
    _touched: set[Path] = field(default_factory=set)

    def prepare(self, kind: RunKind, jobs: Sequence[tuple[Study | None, int]]) -> list[Path]:
        """The run folder of every (study, seed) job, written if new (no engine run)."""
        folders = []
        engine_version = self.profile.version()
        for study, seed in jobs:
            key = job_key(kind, study, int(seed), engine_version)
            known = lookup(self.workspace, self.group, kind, key) if key else None
            if known is not None:
                folder = known  # prepared before from the same job and code: no set-up is built
            else:
                folder = prepare_run(kind.spec(study, int(seed)), self.workspace, self.group, self.profile)
                if key:
                    remember(self.workspace, self.group, kind, key, folder)
            if study is not None and hasattr(study, "profile"):  # test kinds may pass no study
                record_origin(folder, study.name, str(study.profile), int(seed))
            folders.append(folder)
        return folders

    def run(
        self,
        kind: RunKind,
        jobs: Sequence[tuple[Study | None, int]],
        *,
        label: str = "",
        order: Sequence[int] | None = None,
        distinct: bool = False,
    ) -> list[RunResult]:
        """(folder, metrics) of every job, in job order.

        `order`: job indices in the order runs are started (results keep the job order).
        `distinct`: two jobs with the same folder are an error (a design's replicates must differ
        by seed); otherwise the folder is run once and read for both.
        """
        label = label or kind.name
        raise_if_interrupted()  # no new batch after a Ctrl-C, even one swallowed elsewhere
        folders = self.prepare(kind, jobs)
        if distinct and len(set(folders)) < len(folders):
            raise DataError(
                f"{label}: {len(folders) - len(set(folders))} run(s) have exactly the same parameters "
                f"as another run (replicates must differ by seed)"
            )
        started = [folders[i] for i in order] if order is not None else folders
        unique = list(dict.fromkeys(started))
        outcome_of = self._execute(kind, unique, label)
        outcomes = [outcome_of[f] for f in folders]
        raise_for_failures([outcome_of[f] for f in unique])
        executed = sum(1 for f in unique if outcome_of[f].status == "done")
        reused = sum(1 for f in unique if outcome_of[f].status == "cached" and f not in self._touched)
        self._touched.update(unique)
        self.batches.append(Batch(label, outcomes, len(unique), executed, reused))
        return [RunResult(folder, kind.read(folder)) for folder in folders]

    def run_one(self, kind: RunKind, study: Study | None, seed: int = 0, *, label: str = "") -> RunResult:
        """One job: its folder and metrics."""
        return self.run(kind, [(study, seed)], label=label)[0]

    @property
    def touched(self) -> frozenset[Path]:
        """Every distinct folder this runner has run or reused."""
        return frozenset(self._touched)

    @property
    def last(self) -> Batch:
        """The most recent batch."""
        return self.batches[-1]

    def _execute(self, kind: RunKind, folders: list[Path], label: str) -> dict[Path, RunOutcome]:
        # --force reruns a folder once per Runner: not again when a later batch reuses it
        fresh = [f for f in folders if f not in self._touched]
        again = [f for f in folders if f in self._touched]
        outcome_of: dict[Path, RunOutcome] = {}
        for group, force in ((fresh, self.force), (again, False)):
            if group:
                outcome_of.update(zip(group, self.executor.run(group, force=force, label=label, accept=kind.accept)))
        return outcome_of
