"""Running many prepared run folders: one interface, a local pool now, Dask later.

The run folders are the single source of truth: an executor only calls `execute_folder` on a
folder (locally or on a worker) and the client reads results back from the folders.
"""

from __future__ import annotations

import os
import time
from collections.abc import Iterable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ThreadPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Protocol

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TaskID,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
from rich.table import Table

from bionic.engine.profile import EngineProfile
from bionic.engine.run import AcceptHook, RunOutcome, execute_folder, read_done, stop_all_engines
from bionic.errors import EngineError

if TYPE_CHECKING:  # imported lazily at run time (only when a bar is shown)
    from bionic.engine.progress import RunProgress

stderr_console = Console(stderr=True)


class Executor(Protocol):
    """Runs prepared folders; returns one outcome per folder, in order; never raises per run.
    `accept` (the run kind's parse check) is passed to `execute_folder`: a run whose outputs do not
    parse is failed, not done."""

    def run(
        self, folders: Sequence[Path], *, force: bool = False, label: str = "runs", accept: AcceptHook | None = None
    ) -> list[RunOutcome]: ...


def default_workers(np: int = 1) -> int:
    """Runs at once on this machine: cores / MPI processes per run, at least 1."""
    return max(1, (os.cpu_count() or 1) // max(1, np))


def split_cached(folders: Sequence[Path], force: bool) -> tuple[dict[int, RunOutcome], list[int]]:
    """Outcomes of the folders that are done already (by index) and the indices still to run."""
    outcomes: dict[int, RunOutcome] = {}
    todo: list[int] = []
    for index, folder in enumerate(folders):
        done = None if force else read_done(folder)
        if done is not None:
            outcomes[index] = RunOutcome(
                folder,
                str(done.get("hash", "")),
                "cached",
                engine_loop_time_s=float(done.get("engine_loop_time_s", 0.0)),
            )
        else:
            todo.append(index)
    return outcomes, todo


def _failed_outcome(folder: Path, exc: BaseException) -> RunOutcome:
    params_hash = folder.name.rsplit("-", 1)[-1]
    return RunOutcome(folder, params_hash, "failed", message=str(exc))


@dataclass
class LocalExecutor:
    """A pool of threads, each driving one engine process at a time on this machine."""

    profile: EngineProfile
    workers: int = 0
    timeout_s: float = 3600.0
    progress: bool = True

    def run(
        self, folders: Sequence[Path], *, force: bool = False, label: str = "runs", accept: AcceptHook | None = None
    ) -> list[RunOutcome]:
        folders = [Path(f) for f in folders]
        outcomes, todo = split_cached(folders, force)
        tracker = ProgressTracker(label, len(folders), enabled=self.progress)
        tracker.start(cached=len(outcomes))
        workers = self.workers or default_workers(self.profile.np)
        pool = ThreadPoolExecutor(max_workers=max(1, min(workers, len(todo) or 1)))
        try:
            pending: dict[Future, int] = {
                pool.submit(execute_folder, folders[i], self.profile, self.timeout_s, force, accept): i for i in todo
            }
            while pending:
                finished, _ = wait(list(pending), timeout=0.5, return_when=FIRST_COMPLETED)
                tracker.poll(folders[i] for f, i in pending.items() if f not in finished)
                for future in finished:
                    index = pending.pop(future)
                    try:
                        outcomes[index] = future.result()
                    except EngineError as exc:
                        outcomes[index] = _failed_outcome(folders[index], exc)
                    tracker.advance(outcomes[index])
        except BaseException:
            # Ctrl-C (or any error here): stop queued work and the engines in flight; their folders
            # get failed.json, never done.json, and are redone by the next invocation.
            pool.shutdown(wait=False, cancel_futures=True)
            stop_all_engines()
            raise
        finally:
            pool.shutdown(wait=True)
            tracker.stop()
        ordered = [outcomes[i] for i in range(len(folders))]
        if self.progress:
            print_summary(ordered, label)
        return ordered


class ProgressTracker:
    """Progress bar on stderr: runs done / failed / cached, elapsed, ETA; and one line per run
    in flight with its engine step, the simulated time and its own ETA, read from the run's
    growing screen output (`bionic.engine.progress`)."""

    def __init__(self, label: str, total: int, enabled: bool = True) -> None:
        self.label, self.total, self.enabled = label, total, enabled and total > 0
        self.counts = {"done": 0, "failed": 0, "cached": 0}
        self._progress: Progress | None = None
        self._task: TaskID | None = None
        self._started = time.time()
        self._runs: dict[Path, tuple[RunProgress, TaskID]] = {}  # folder -> (watcher, rich task id)
        self._fractions: dict[Path, float] = {}  # folder in flight -> fraction of its steps done

    def _text(self) -> str:
        c = self.counts
        return f"{self.label}: {c['done']} done, {c['failed']} failed, {c['cached']} cached"

    def start(self, cached: int = 0) -> None:
        self.counts["cached"] = cached
        self._started = time.time()
        if not self.enabled:
            return
        self._progress = Progress(
            TextColumn("{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TimeElapsedColumn(),
            TextColumn("ETA"),
            TimeRemainingColumn(),
            console=stderr_console,
            transient=False,
        )
        self._progress.start()
        self._task = self._progress.add_task(self._text(), total=self.total, completed=cached)

    def poll(self, folders: Iterable[Path]) -> None:
        """Update the in-flight lines of these (pending) folders: a folder counts as running once
        its screen output was written after this batch started."""
        if self._progress is None or self._task is None:
            return
        from bionic.engine.progress import RunProgress
        from bionic.engine.run import STDOUT

        for folder in folders:
            out = Path(folder) / STDOUT
            try:
                fresh = out.stat().st_mtime >= self._started - 1.0
            except OSError:
                fresh = False
            if not fresh:
                continue
            if folder not in self._runs:
                watcher = RunProgress(Path(folder))
                total = watcher.plan.total_steps if watcher.plan else 0
                task = self._progress.add_task(f"  {Path(folder).name}: starting", total=total or None)
                self._runs[folder] = (watcher, task)
            watcher, task = self._runs[folder]
            snap = watcher.poll()
            self._fractions[folder] = snap.fraction if snap is not None else 0.0
            if snap is not None:
                self._progress.update(
                    task,
                    completed=snap.step,
                    total=snap.total_steps,
                    description=f"  {Path(folder).name}: step {snap.step:,} of "
                    f"{snap.total_steps:,}, {snap.simulated_s * 1e3:.3g} ms simulated",
                )
        # the batch bar moves with the runs in flight too, so its ETA is not blank during one long run
        finished = sum(self.counts.values())
        self._progress.update(self._task, completed=finished + sum(self._fractions.values()))

    def advance(self, outcome: RunOutcome) -> None:
        self.counts[outcome.status if outcome.status in self.counts else "failed"] += 1
        if self._progress is not None and self._task is not None:
            self._fractions.pop(Path(outcome.folder), None)
            done = sum(self.counts.values()) + sum(self._fractions.values())
            self._progress.update(self._task, completed=done, description=self._text())
            entry = self._runs.pop(Path(outcome.folder), None)
            if entry is not None:
                self._progress.remove_task(entry[1])

    def stop(self) -> None:
        if self._progress is not None:
            self._progress.stop()


def print_summary(outcomes: Iterable[RunOutcome], label: str = "runs") -> None:
    """A summary table of a batch on stderr (failures with their message)."""
    outcomes = list(outcomes)
    table = Table(title=f"{label}: {len(outcomes)} runs", show_lines=False)
    for column in ("run", "status", "wall [s]", "message"):
        table.add_column(column)
    for outcome in outcomes:
        table.add_row(outcome.folder.name, outcome.status, f"{outcome.wall_time_s:.1f}", outcome.message[:120])
    stderr_console.print(table)


def raise_for_failures(outcomes: Sequence[RunOutcome]) -> None:
    """Stop a workflow when any run failed: nothing half-done is taken as a result."""
    failed = [o for o in outcomes if not o.ok]
    if failed:
        raise EngineError(
            f"{len(failed)} of {len(outcomes)} runs failed; first: {failed[0].message}", str(failed[0].folder)
        )
