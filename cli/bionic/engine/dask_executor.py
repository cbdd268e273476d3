"""Dask executor: the same run folders, executed on Dask workers (a cluster or a LocalCluster).

A worker only needs the folder path (on a shared file system) and the engine profile; the client
reads results back from the folders.  A LocalCluster started here listens on loopback only
(scheduler, workers and dashboard) unless the user passes another host explicitly.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from bionic.engine.executors import ProgressTracker, split_cached
from bionic.engine.profile import EngineProfile
from bionic.engine.run import AcceptHook, RunOutcome, execute_folder
from bionic.errors import EngineError, StudyError

if TYPE_CHECKING:  # dask is imported only when this executor runs (a slow import)
    from dask.distributed import Client, LocalCluster

LOOPBACK = "127.0.0.1"


def run_on_worker(
    folder: str, profile: EngineProfile, timeout_s: float, force: bool, accept: AcceptHook | None = None
) -> RunOutcome:
    """Task executed on a Dask worker: run one folder, never raise for an engine failure."""
    try:
        return execute_folder(Path(folder), profile, timeout_s, force, accept)
    except EngineError as exc:
        return RunOutcome(Path(folder), Path(folder).name.rsplit("-", 1)[-1], "failed", message=str(exc))


@dataclass
class DaskExecutor:
    """Runs folders on Dask workers: `scheduler` = tcp://HOST:PORT, or None for a LocalCluster."""

    profile: EngineProfile
    scheduler: str | None = None
    workers: int = 2
    timeout_s: float = 3600.0
    progress: bool = True
    host: str = LOOPBACK

    def _client(self) -> tuple[Client, LocalCluster | None]:
        from dask.distributed import Client, LocalCluster

        if self.scheduler:
            if not self.scheduler.startswith(("tcp://", "tls://", "inproc://")):
                raise StudyError(f"--scheduler {self.scheduler!r}: expected tcp://HOST:PORT or tls://HOST:PORT")
            return Client(self.scheduler, timeout="30s"), None
        cluster = LocalCluster(
            n_workers=max(1, self.workers),
            threads_per_worker=1,
            processes=True,
            host=self.host,
            dashboard_address=f"{self.host}:0",
            scheduler_port=0,
            silence_logs=40,
        )
        return Client(cluster), cluster

    def run(
        self, folders: Sequence[Path], *, force: bool = False, label: str = "runs", accept: AcceptHook | None = None
    ) -> list[RunOutcome]:
        from dask.distributed import as_completed

        folders = [Path(f).resolve() for f in folders]
        outcomes, todo = split_cached(folders, force)
        tracker = ProgressTracker(f"{label} (dask)", len(folders), enabled=self.progress)
        tracker.start(cached=len(outcomes))
        client, cluster = self._client() if todo else (None, None)
        try:
            if client is not None:  # set exactly when there is something to do
                futures = {
                    client.submit(
                        run_on_worker,
                        str(folders[i]),
                        self.profile,
                        self.timeout_s,
                        force,
                        accept,
                        pure=False,
                        key=f"bionic-{folders[i].name}-{i}",
                    ): i
                    for i in todo
                }
                for future in as_completed(futures):
                    index = futures[future]
                    try:
                        outcomes[index] = future.result()
                    except Exception as exc:  # a worker died: record, never take it as done
                        outcomes[index] = RunOutcome(folders[index], "", "failed", message=f"dask worker: {exc}")
                    tracker.advance(outcomes[index])
        finally:
            tracker.stop()
            if client is not None:
                client.close()
            if cluster is not None:
                cluster.close()
        ordered = [outcomes[i] for i in range(len(folders))]
        tracker.summarize(ordered)
        return ordered
