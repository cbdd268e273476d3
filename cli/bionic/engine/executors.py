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
from rich.markup import escape
from rich.progress import (
    BarColumn,
    Progress,
    TaskID,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
from rich.table import Column, Table

from bionic.engine.profile import EngineProfile
from bionic.engine.run import AcceptHook, RunOutcome, execute_folder, read_done, stop_all_engines
from bionic.errors import EngineError
from bionic.interrupts import raise_if_interrupted

if TYPE_CHECKING:  # imported lazily at run time (only when a bar is shown)
    from bionic.engine.progress import RunProgress

stderr_console = Console(stderr=True)
#: widths of the progress columns so a bar line fits 80 columns (label, bar, "n/N", detail, times)
DESCRIPTION_WIDTH = 24
BAR_WIDTH = 12
DETAIL_WIDTH = 14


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
                raise_if_interrupted()  # an interrupt swallowed elsewhere still stops the batch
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
        tracker.summarize(ordered)
        return ordered


class ProgressTracker:
    """Progress of a batch on stderr. On a terminal: a bar (runs n of N, elapsed, ETA) and one
    line per run in flight with its fraction and simulated time, read from the run's growing
    screen output (`bionic.engine.progress`), laid out to fit 80 columns. Anywhere else (a file,
    a pipe, a CI log): one plain line per milestone (batch started, run started, a quarter of a
    long run done, run finished n of N, batch finished), since bars redrawn in place leave only
    their last frame in a file."""

    #: plain lines: a run's progress (each quarter) at most this often, so short runs give only started/done
    plain_every_s = 30.0

    def __init__(self, label: str, total: int, enabled: bool = True, console: Console | None = None) -> None:
        self.label, self.total, self.enabled = label, total, enabled and total > 0
        self.console = console if console is not None else stderr_console
        self.counts = {"done": 0, "failed": 0, "cached": 0}
        self._progress: Progress | None = None
        self._task: TaskID | None = None
        self._started = time.time()
        self._runs: dict[Path, tuple[RunProgress, TaskID | None]] = {}  # folder -> (watcher, rich task id)
        self._fractions: dict[Path, float] = {}  # folder in flight -> fraction of its steps done
        self._quarters: dict[Path, int] = {}  # plain lines: quarters of a run already reported
        self._said: dict[Path, float] = {}  # plain lines: when a run's last line was printed

    @property
    def plain(self) -> bool:
        """One line per milestone instead of bars: the console is not a terminal."""
        return not self.console.is_terminal

    def _say(self, text: str) -> None:
        self.console.print(text, markup=False, highlight=False, soft_wrap=True)

    def _counts_text(self) -> str:
        c = self.counts
        parts = [f"{c['failed']} failed"] if c["failed"] else []
        if c["cached"]:
            parts.append(f"{c['cached']} cached")
        return ", ".join(parts)

    def _finished(self) -> int:
        return sum(self.counts.values())

    def start(self, cached: int = 0) -> None:
        self.counts["cached"] = cached
        self._started = time.time()
        if not self.enabled:
            return
        if self.plain:
            todo = self.total - cached
            self._say(f"{self.label}: {self.total} runs, {cached} cached, {todo} to run")
            return
        self._progress = Progress(
            TextColumn("{task.description}", table_column=Column(no_wrap=True, max_width=DESCRIPTION_WIDTH)),
            BarColumn(bar_width=BAR_WIDTH),
            TextColumn("{task.fields[count]}", table_column=Column(no_wrap=True)),
            TextColumn("{task.fields[detail]}", table_column=Column(no_wrap=True, max_width=DETAIL_WIDTH)),
            TimeElapsedColumn(),
            TextColumn("ETA"),
            TimeRemainingColumn(),
            console=self.console,
            transient=False,
        )
        self._progress.start()
        self._task = self._progress.add_task(
            self.label, total=self.total, completed=cached, count=f"{cached}/{self.total}", detail=self._counts_text()
        )

    def poll(self, folders: Iterable[Path]) -> None:
        """Update the in-flight lines of these (pending) folders: a folder counts as running once
        its screen output was written after this batch started."""
        if not self.enabled:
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
                task = None
                if self._progress is not None:
                    task = self._progress.add_task(
                        f"  {Path(folder).name}", total=total or None, count="", detail="starting"
                    )
                else:
                    self._say(f"{self.label}: {Path(folder).name} started")
                    self._said[folder] = time.monotonic()
                self._runs[folder] = (watcher, task)
            watcher, task = self._runs[folder]
            snap = watcher.poll()
            self._fractions[folder] = snap.fraction if snap is not None else 0.0
            if snap is None:
                continue
            simulated = f"{snap.simulated_s * 1e3:.3g} ms sim."
            if self._progress is not None and task is not None:
                self._progress.update(
                    task,
                    completed=snap.step,
                    total=snap.total_steps,
                    count=f"{100 * snap.fraction:.0f} %",
                    detail=simulated,
                )
            elif self._progress is None:
                quarter = int(4 * snap.fraction)
                quiet = time.monotonic() - self._said.get(folder, 0.0) < self.plain_every_s
                if 0 < quarter < 4 and quarter > self._quarters.get(folder, 0) and not quiet:
                    self._quarters[folder] = quarter
                    self._said[folder] = time.monotonic()
                    self._say(
                        f"{self.label}: {Path(folder).name} {25 * quarter} % (step {snap.step:,} of "
                        f"{snap.total_steps:,}, {snap.simulated_s * 1e3:.3g} ms simulated)"
                    )
        # the batch bar moves with the runs in flight too, so its ETA is not blank during one long run
        if self._progress is not None and self._task is not None:
            self._progress.update(self._task, completed=self._finished() + sum(self._fractions.values()))

    def advance(self, outcome: RunOutcome) -> None:
        self.counts[outcome.status if outcome.status in self.counts else "failed"] += 1
        self._fractions.pop(Path(outcome.folder), None)
        self._quarters.pop(Path(outcome.folder), None)
        self._said.pop(Path(outcome.folder), None)
        entry = self._runs.pop(Path(outcome.folder), None)
        if not self.enabled:
            return
        if self._progress is not None and self._task is not None:
            done = self._finished() + sum(self._fractions.values())
            self._progress.update(
                self._task, completed=done, count=f"{self._finished()}/{self.total}", detail=self._counts_text()
            )
            if entry is not None and entry[1] is not None:
                self._progress.remove_task(entry[1])
        elif self._progress is None:
            why = f": {outcome.message[:100]}" if outcome.message else ""
            self._say(
                f"{self.label}: {Path(outcome.folder).name} {outcome.status} in {outcome.wall_time_s:.1f} s "
                f"({self._finished()} of {self.total}){why}"
            )

    def stop(self) -> None:
        if self._progress is not None:
            self._progress.stop()
        elif self.enabled and self.plain:
            c = self.counts
            self._say(
                f"{self.label}: finished {self._finished()} of {self.total} runs ({c['done']} done, "
                f"{c['failed']} failed, {c['cached']} cached) in {time.time() - self._started:.0f} s"
            )

    def summarize(self, outcomes: Sequence[RunOutcome]) -> None:
        """The batch's table of runs on a terminal (a plain log has had a line per run already)."""
        if self.enabled and not self.plain:
            print_summary(outcomes, self.label, self.console)


def print_summary(outcomes: Iterable[RunOutcome], label: str = "runs", console: Console | None = None) -> None:
    """A summary table of a batch on stderr: run, status, wall time [s], and the message column
    only when a run has one (a failure's reason)."""
    outcomes = list(outcomes)
    table = Table(title=f"{label}: {len(outcomes)} runs", show_lines=False)
    with_message = any(o.message for o in outcomes)
    table.add_column("run", no_wrap=True)
    table.add_column("status", no_wrap=True)
    table.add_column(escape("wall [s]"), justify="right", no_wrap=True)  # escaped: [s] is rich markup
    if with_message:
        table.add_column("message")
    for outcome in outcomes:
        cells = [outcome.folder.name, outcome.status, f"{outcome.wall_time_s:.1f}"]
        table.add_row(*(escape(c) for c in cells), *([escape(outcome.message[:120])] if with_message else []))
    (console if console is not None else stderr_console).print(table)


def raise_for_failures(outcomes: Sequence[RunOutcome]) -> None:
    """Stop a workflow when any run failed: nothing half-done is taken as a result."""
    failed = [o for o in outcomes if not o.ok]
    if failed:
        raise EngineError(
            f"{len(failed)} of {len(outcomes)} runs failed; first: {failed[0].message}", str(failed[0].folder)
        )
