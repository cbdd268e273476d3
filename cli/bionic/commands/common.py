"""The options every command shares, declared once, and the small glue between the CLI and the
workflows: the CLI builds the session (study, workspace, profile and the executor chosen by the root
options) and hands it down; nothing below `bionic.commands` imports this module.

A command takes the session options it needs as one typed `SessionOptions`:

    @session_options(*RUN_OPTIONS)
    def doe(options: SessionOptions, dry_run: Annotated[bool, typer.Option("--dry-run")] = False) -> None:
        session = options.open_session()

and is registered with `add_command(app, "doe", doe)` (Click-style help, see `BionicCommand`).
"""

from __future__ import annotations

import inspect
import os
import re
import typing
from collections.abc import Callable
from contextvars import ContextVar
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Concatenate, Literal, ParamSpec, TypeVar

import typer
from typer.core import TyperCommand, TyperGroup

from bionic.errors import StudyError

if TYPE_CHECKING:  # pragma: no cover - the heavy modules load when a command runs
    from rich.console import Console

    from bionic.engine.executors import Executor
    from bionic.engine.profile import EngineProfile
    from bionic.session import Session
    from bionic.study import Study
    from bionic.study.folder import StudyOrigin

#: the profiles `--profile` accepts (= bionic.study.PROFILES; not imported: the app's import stays light)
PROFILE_CHOICES = ("quick", "standard", "paper")
DEFAULT_WORKSPACE = Path("runs")

StudyArg = Annotated[
    Path | None,
    typer.Argument(
        metavar="STUDY.yaml", help="study YAML file (default: the built-in paper study)", show_default=False
    ),
]
SetOpt = Annotated[
    list[str] | None,
    typer.Option("--set", metavar="KEY=VALUE", help="override one field: dotted.key=value (repeatable)"),
]
ProfileOpt = Annotated[
    str | None,
    typer.Option(
        "--profile",
        metavar="[quick|standard|paper]",
        help="quick: 2 sliding strokes, 3 calibration centre points, the bending indenter at 40 mm/s; "
        "standard: 4, 5 and 20 mm/s; paper: 8 strokes  [default: the study file's profile, else standard]",
    ),
]
JsonOpt = Annotated[
    bool, typer.Option("--json", help="print one JSON object (command, ok, study, headline, files, warnings, details)")
]
WorkspaceOpt = Annotated[
    Path, typer.Option("--workspace", envvar="BIONIC_WORKSPACE", metavar="DIR", help="folder holding all run folders")
]
ForceOpt = Annotated[bool, typer.Option("--force", help="rerun runs that are already done")]
#: `bionic reconcile` and `bionic plan`: the input uncertainty carried into their standard errors
InputUncertaintyOpt = Annotated[
    Path | None,
    typer.Option(
        "--input-uncertainty",
        help="sensitivity.json of `bionic sensitivity` (default: the study folder's, if there is one)",
    ),
]
WorkersOpt = Annotated[
    int,
    typer.Option("--workers", min=0, max=1024, metavar="N", help="runs at once (0: study's engine.workers or cores)"),
]
LiggghtsOpt = Annotated[
    str | None,
    typer.Option(
        "--liggghts", envvar="BIONIC_LIGGGHTS", metavar="PATH", help="LIGGGHTS binary (default: liggghts on PATH)"
    ),
]

#: a session option by its `SessionOptions` field name
SessionOptionName = Literal["study", "overrides", "profile", "workspace", "workers", "force", "liggghts", "json"]

#: each session option once: its typer declaration and default, in the order `-h` lists them
_DECLARED: dict[SessionOptionName, tuple[object, object]] = {
    "study": (StudyArg, None),
    "overrides": (SetOpt, None),
    "profile": (ProfileOpt, None),
    "workspace": (WorkspaceOpt, DEFAULT_WORKSPACE),
    "workers": (WorkersOpt, 0),
    "force": (ForceOpt, False),
    "liggghts": (LiggghtsOpt, None),
    "json": (JsonOpt, False),
}
#: the session options that are positional arguments (listed before the command's own parameters)
_ARGUMENTS: tuple[SessionOptionName, ...] = ("study",)

#: a command that runs the engine: bend, calibrate, simulate, doe, optimize, reconcile, study
RUN_OPTIONS: tuple[SessionOptionName, ...] = (
    "study",
    "overrides",
    "profile",
    "workspace",
    "workers",
    "force",
    "liggghts",
    "json",
)
#: a command that reads the study and writes files without the engine: hertz, report
STUDY_OPTIONS: tuple[SessionOptionName, ...] = ("study", "overrides", "profile", "workspace", "json")


@dataclass(frozen=True)
class SessionOptions:
    """The session options of one invocation (`--set` as `overrides`); a command that does not
    declare an option sees its default."""

    study: Path | None = None
    overrides: tuple[str, ...] = ()
    profile: str | None = None
    workspace: Path = DEFAULT_WORKSPACE
    workers: int = 0
    force: bool = False
    liggghts: str | None = None
    json: bool = False

    def load_study(self) -> Study:
        """The resolved study (defaults <- profile <- file <- --set), validated."""
        from bionic.study import load_study

        return load_study(self.study, profile=self.profile, overrides=list(self.overrides))

    def origin(self) -> StudyOrigin:
        """The inputs the study is resolved from, as the study folder's study.json records them."""
        from bionic.study.folder import StudyOrigin

        return StudyOrigin(str(self.study) if self.study is not None else None, self.profile, self.overrides)

    def open_session(self) -> Session:
        """Load and validate the study, set up the engine profile and the executor the user chose.
        The study and the workspace first: a bad one gets its one-line error before the
        session's imports (the executors, the runner, pandas: ~0.8 s)."""
        resolved = self.load_study()
        workspace = Path(self.workspace)
        if workspace.exists() and not workspace.is_dir():
            raise StudyError(f"--workspace {workspace}: is a file, not a folder")
        from bionic.engine.executors import default_workers
        from bionic.engine.profile import EngineProfile
        from bionic.session import Session

        engine = EngineProfile.from_environment(np=resolved.engine.np, binary=self.liggghts)
        chosen = self.workers or resolved.engine.workers or default_workers(resolved.engine.np)
        progress = os.environ.get("BIONIC_PROGRESS", "1") != "0"
        executor = build_executor(current_executor_choice(), engine, chosen, resolved.engine.timeout_s, progress)
        return Session(
            resolved,
            workspace,
            engine,
            executor,
            force=self.force,
            progress=progress,
            origin=self.origin(),
            notify=notice,
        )


def notice(line: str) -> None:
    """A one-line notice (e.g. which study folder a command writes to) on stderr, so `--json`
    output on stdout stays one object."""
    typer.echo(line, err=True)


P = ParamSpec("P")
R = TypeVar("R")


def session_options(
    *names: SessionOptionName,
) -> Callable[[Callable[Concatenate[SessionOptions, P], R]], Callable[..., R]]:
    """Give a command the named session options: typer sees them as the command's own parameters
    (so `bionic CMD -h` lists them), the command gets them as its first argument, a
    `SessionOptions`.  Order in `-h`: the STUDY argument, the command's own parameters, the rest."""
    unknown = sorted(set(names) - set(_DECLARED))
    if unknown:
        raise TypeError(f"session_options: unknown option(s) {unknown}")
    chosen = [name for name in _DECLARED if name in names]

    def declared(name: SessionOptionName) -> inspect.Parameter:
        annotation, default = _DECLARED[name]
        return inspect.Parameter(name, inspect.Parameter.KEYWORD_ONLY, default=default, annotation=annotation)

    def decorate(func: Callable[Concatenate[SessionOptions, P], R]) -> Callable[..., R]:
        hints = typing.get_type_hints(func, include_extras=True)
        _options, *own = inspect.signature(func).parameters.values()
        clash = sorted({p.name for p in own} & set(chosen))
        if clash:
            raise TypeError(f"{func.__name__}: parameter(s) {clash} are session options")
        own_params = [
            p.replace(kind=inspect.Parameter.KEYWORD_ONLY, annotation=hints.get(p.name, p.annotation)) for p in own
        ]
        params = (
            [declared(n) for n in chosen if n in _ARGUMENTS]
            + own_params
            + [declared(n) for n in chosen if n not in _ARGUMENTS]
        )

        call: Callable[..., R] = func  # the command's own parameters arrive by name

        def command(**values: Any) -> R:
            given: dict[str, Any] = {name: values.pop(name) for name in chosen}
            if "overrides" in given:
                given["overrides"] = tuple(given["overrides"] or ())
            return call(SessionOptions(**given), **values)

        command.__signature__ = inspect.Signature(params, return_annotation=hints.get("return"))  # type: ignore[attr-defined]
        command.__annotations__ = {p.name: p.annotation for p in params}
        for attribute in ("__module__", "__name__", "__qualname__", "__doc__"):
            setattr(command, attribute, getattr(func, attribute))
        return command

    return decorate


_TYPER_LABEL = re.compile(r"<([^<>]+)>")
_CLICK_NAMES = {"int": "INTEGER", "float": "FLOAT", "str": "TEXT", "bool": "BOOLEAN", "path": "PATH"}


def click_label(label: str) -> str:
    """Typer's type label (`int`, `int range`, `list[str]`, `path`, `a|b`) as Click names it
    (INTEGER, INTEGER RANGE, TEXT, PATH, [a|b]); an explicit metavar is never a label."""
    if label.startswith("list[") and label.endswith("]"):
        label = label[5:-1]
    if label.endswith(" range"):
        return f"{_CLICK_NAMES.get(label[:-6], label[:-6].upper())} RANGE"
    if "|" in label:
        return f"[{label}]"
    return _CLICK_NAMES.get(label, label.upper())


#: the context Click's hooks receive (typer exports only its subclass, `typer.Context`)
ClickContext = Any


def _format_parameters(command: TyperCommand | TyperGroup, ctx: ClickContext, formatter: Any) -> None:
    """The Arguments and Options sections as Click writes them: `--seed INTEGER RANGE`, not
    typer's `--seed <int range>`."""
    sections: dict[str, list[tuple[str, str]]] = {"Arguments": [], "Options": []}
    for param in command.get_params(ctx):
        record = param.get_help_record(ctx)
        if record is None:
            continue
        name = _TYPER_LABEL.sub(lambda m: click_label(m.group(1)), record[0])
        sections["Arguments" if param.param_type_name == "argument" else "Options"].append((name, record[1]))
    for title, rows in sections.items():
        if rows:
            with formatter.section(title):
                formatter.write_dl(rows)


class BionicCommand(TyperCommand):
    """A command with Click's plain help labels (INTEGER, TEXT, PATH, [a|b])."""

    def format_options(self, ctx: ClickContext, formatter: Any) -> None:
        _format_parameters(self, ctx, formatter)


class BionicGroup(TyperGroup):
    """A command group with Click's plain help labels whose bare invocation (`bionic`, `bionic
    config`) prints its help and exits 0 (Click's no_args_is_help is a usage error, exit 2)."""

    def format_options(self, ctx: ClickContext, formatter: Any) -> None:
        _format_parameters(self, ctx, formatter)
        self.format_commands(ctx, formatter)

    def parse_args(self, ctx: ClickContext, args: list[str]) -> list[str]:
        if not args and self.no_args_is_help and not ctx.resilient_parsing:
            typer.echo(ctx.get_help())
            raise typer.Exit(0)
        return super().parse_args(ctx, args)


def add_command(
    app: typer.Typer, name: str, command: Callable[..., object], cls: type[BionicCommand] = BionicCommand
) -> None:
    """Register a command under `name` with Click's plain help (`BionicCommand`, or a subclass)."""
    app.command(name, cls=cls)(command)


_console: Console | None = None


def console() -> Console:
    """The rich console of the human-readable output (rich loads when a command first prints)."""
    global _console
    if _console is None:
        from rich.console import Console

        _console = Console()
    return _console


@dataclass(frozen=True)
class ExecutorChoice:
    """Set by the root options `bionic --executor dask --scheduler tcp://HOST:PORT ...` for one
    invocation; `app.main` discards it afterwards, so it never leaks into the next call."""

    kind: str = "local"
    scheduler: str | None = None
    host: str = "127.0.0.1"
    dask_workers: int = 0


#: frozen, so one shared default is safe
EXECUTOR_CHOICE: ContextVar[ExecutorChoice] = ContextVar("bionic_executor_choice", default=ExecutorChoice())  # noqa: B039


def current_executor_choice() -> ExecutorChoice:
    """The executor chosen on the command line of the running invocation (local otherwise)."""
    return EXECUTOR_CHOICE.get()


def build_executor(
    choice: ExecutorChoice, profile: EngineProfile, workers: int, timeout_s: float, progress: bool
) -> Executor:
    """The executor the user chose on the command line: a local pool (default) or Dask workers."""
    from bionic.engine.executors import LocalExecutor

    if choice.kind == "dask":
        from bionic.engine.dask_executor import DaskExecutor

        return DaskExecutor(
            profile,
            scheduler=choice.scheduler,
            workers=choice.dask_workers or workers,
            timeout_s=timeout_s,
            progress=progress,
            host=choice.host,
        )
    return LocalExecutor(profile, workers=workers, timeout_s=timeout_s, progress=progress)


def emit(
    json_mode: bool,
    payload: dict[str, Any],
    human: Callable[[], None],
    *,
    command: str,
    study: str | None = None,
    headline_keys: tuple[str, ...] = (),
    headline: dict[str, Any] | None = None,
    files: dict[str, Any] | None = None,
    warnings: list[str] | None = None,
    error: dict[str, Any] | None = None,
) -> None:
    """Print the one JSON envelope (for scripts: command, ok, study, headline, files, warnings,
    details; `bionic.commands.envelope`) or the human-readable output."""
    if json_mode:
        from bionic.commands.envelope import dumps, to_envelope

        typer.echo(
            dumps(
                to_envelope(
                    command,
                    payload,
                    study=study,
                    headline_keys=headline_keys,
                    headline=headline,
                    files=files,
                    warnings=warnings,
                    error=error,
                )
            )
        )
    else:
        human()
