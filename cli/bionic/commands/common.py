"""Options shared by every command and the small glue between the CLI and the workflows: the
CLI builds the session (study, workspace, profile and the executor chosen by the root options)
and hands it down; nothing below `bionic.commands` imports this module."""

from __future__ import annotations

import json
import os
from contextvars import ContextVar
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Callable, Optional

import typer
from rich.console import Console

if TYPE_CHECKING:  # pragma: no cover - the heavy modules load when a command runs
    from bionic.engine.executors import Executor
    from bionic.engine.profile import EngineProfile
    from bionic.session import Session

console = Console()

StudyArg = Annotated[Optional[Path], typer.Argument(help="study YAML file (default: the built-in paper study)",
                                                     show_default=False)]
SetOpt = Annotated[Optional[list[str]], typer.Option("--set", help="override one field: dotted.key=value (repeatable)")]
ProfileOpt = Annotated[Optional[str], typer.Option("--profile", help="quick | standard | paper")]
JsonOpt = Annotated[bool, typer.Option("--json", help="print one JSON object (headline numbers, output paths)")]
WorkspaceOpt = Annotated[Path, typer.Option("--workspace", envvar="BIONIC_WORKSPACE",
                                            help="folder holding all run folders")]
ForceOpt = Annotated[bool, typer.Option("--force", help="rerun runs that are already done")]
WorkersOpt = Annotated[int, typer.Option("--workers", help="runs at once (0: study's engine.workers or cores)")]
LiggghtsOpt = Annotated[Optional[str], typer.Option("--liggghts", envvar="BIONIC_LIGGGHTS",
                                                    help="LIGGGHTS binary (default: liggghts on PATH)")]

DEFAULT_WORKSPACE = Path("runs")


@dataclass(frozen=True)
class ExecutorChoice:
    """Set by the root options `bionic --executor dask --scheduler tcp://HOST:PORT ...` for one
    invocation; `app.main` discards it afterwards, so it never leaks into the next call."""

    kind: str = "local"
    scheduler: Optional[str] = None
    host: str = "127.0.0.1"
    dask_workers: int = 0


EXECUTOR_CHOICE: ContextVar[ExecutorChoice] = ContextVar("bionic_executor_choice", default=ExecutorChoice())


def current_executor_choice() -> ExecutorChoice:
    """The executor chosen on the command line of the running invocation (local otherwise)."""
    return EXECUTOR_CHOICE.get()


def build_executor(choice: ExecutorChoice, profile: EngineProfile, workers: int, timeout_s: float,
                   progress: bool) -> "Executor":
    """The executor the user chose on the command line: a local pool (default) or Dask workers."""
    from bionic.engine.executors import LocalExecutor

    if choice.kind == "dask":
        from bionic.engine.dask_executor import DaskExecutor

        return DaskExecutor(profile, scheduler=choice.scheduler, workers=choice.dask_workers or workers,
                            timeout_s=timeout_s, progress=progress, host=choice.host)
    return LocalExecutor(profile, workers=workers, timeout_s=timeout_s, progress=progress)


def open_session(study: Optional[Path], overrides: Optional[list[str]], profile: Optional[str],
                 workspace: Path = DEFAULT_WORKSPACE, workers: int = 0, force: bool = False,
                 liggghts: Optional[str] = None, json_mode: bool = False) -> Session:
    """Load and validate the study, set up the engine profile and the executor the user chose."""
    from bionic.engine.executors import default_workers
    from bionic.engine.profile import EngineProfile
    from bionic.session import Session
    from bionic.study import load_study

    resolved = load_study(study, profile=profile, overrides=list(overrides or []))
    engine = EngineProfile.from_environment(np=resolved.engine.np, binary=liggghts)
    chosen = workers or resolved.engine.workers or default_workers(resolved.engine.np)
    progress = os.environ.get("BIONIC_PROGRESS", "1") != "0"
    executor = build_executor(current_executor_choice(), engine, chosen, resolved.engine.timeout_s, progress)
    return Session(resolved, Path(workspace), engine, executor, force=force, progress=progress)


def emit(json_mode: bool, payload: dict[str, Any], human: Callable[[], None]) -> None:
    """Print the JSON object (for scripts) or the human-readable output."""
    if json_mode:
        from bionic.files import json_plain

        typer.echo(json.dumps(json_plain(payload), indent=2, sort_keys=True, allow_nan=False))
    else:
        human()
