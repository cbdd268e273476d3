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

from bionic.errors import StudyError

if TYPE_CHECKING:  # pragma: no cover - the heavy modules load when a command runs
    from bionic.engine.executors import Executor
    from bionic.engine.profile import EngineProfile
    from bionic.session import Session

console = Console()

#: the profiles `--profile` accepts (= bionic.study.PROFILES; not imported: the app's import stays light)
PROFILE_CHOICES = ("quick", "standard", "paper")

StudyArg = Annotated[Optional[Path], typer.Argument(metavar="STUDY.yaml",
                                                     help="study YAML file (default: the built-in paper study)",
                                                     show_default=False)]
SetOpt = Annotated[Optional[list[str]], typer.Option("--set", metavar="KEY=VALUE",
                                                     help="override one field: dotted.key=value (repeatable)")]
ProfileOpt = Annotated[Optional[str], typer.Option("--profile", metavar="[quick|standard|paper]",
                                                   help="resolution / simulated-time profile  [default: the study "
                                                        "file's profile, else standard]")]
JsonOpt = Annotated[bool, typer.Option("--json", help="print one JSON object (command, ok, study, headline, files, "
                                                      "warnings, details)")]
WorkspaceOpt = Annotated[Path, typer.Option("--workspace", envvar="BIONIC_WORKSPACE", metavar="DIR",
                                            help="folder holding all run folders")]
ForceOpt = Annotated[bool, typer.Option("--force", help="rerun runs that are already done")]
WorkersOpt = Annotated[int, typer.Option("--workers", min=0, max=1024, metavar="N",
                                          help="runs at once (0: study's engine.workers or cores)")]
LiggghtsOpt = Annotated[Optional[str], typer.Option("--liggghts", envvar="BIONIC_LIGGGHTS", metavar="PATH",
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
    if Path(workspace).exists() and not Path(workspace).is_dir():
        raise StudyError(f"--workspace {workspace}: is a file, not a folder")
    engine = EngineProfile.from_environment(np=resolved.engine.np, binary=liggghts)
    chosen = workers or resolved.engine.workers or default_workers(resolved.engine.np)
    progress = os.environ.get("BIONIC_PROGRESS", "1") != "0"
    executor = build_executor(current_executor_choice(), engine, chosen, resolved.engine.timeout_s, progress)
    return Session(resolved, Path(workspace), engine, executor, force=force, progress=progress)


def emit(json_mode: bool, payload: dict[str, Any], human: Callable[[], None], *, command: str,
         study: str | None = None, headline_keys: tuple[str, ...] = (), headline: dict[str, Any] | None = None,
         files: dict[str, Any] | None = None, warnings: list[str] | None = None,
         error: dict[str, Any] | None = None) -> None:
    """Print the one JSON envelope (for scripts: command, ok, study, headline, files, warnings,
    details; `bionic.commands.envelope`) or the human-readable output."""
    if json_mode:
        from bionic.commands.envelope import dumps, to_envelope

        typer.echo(dumps(to_envelope(command, payload, study=study, headline_keys=headline_keys, headline=headline,
                                     files=files, warnings=warnings, error=error)))
    else:
        human()
