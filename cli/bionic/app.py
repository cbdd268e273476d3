"""The `bionic` command line: parses arguments, calls a workflow, prints. No physics here.

Commands live in `bionic.commands.*`, each registering itself; errors of the BionicError family
become one line on stderr and a non-zero exit code.
"""

from __future__ import annotations

import importlib
import pkgutil
import signal
import sys
from typing import Annotated, Optional

import typer
from typer._click import exceptions as click_exceptions

from bionic import __version__
from bionic import commands as commands_pkg
from bionic.commands.common import EXECUTOR_CHOICE, ExecutorChoice
from bionic.errors import BionicError, StudyError

app = typer.Typer(
    name="bionic",
    help="Design bio-inspired bumped surfaces against rice-stalk wear with LIGGGHTS DEM.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"bionic {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[Optional[bool], typer.Option("--version", callback=_version, is_eager=True,
                                                    help="print the version and exit")] = None,
    executor: Annotated[str, typer.Option("--executor", envvar="BIONIC_EXECUTOR",
                                          help="local (process pool here) or dask")] = "local",
    scheduler: Annotated[Optional[str], typer.Option("--scheduler", envvar="BIONIC_SCHEDULER",
                                                     help="dask scheduler tcp://HOST:PORT (default: start a "
                                                          "LocalCluster on loopback)")] = None,
    dask_host: Annotated[str, typer.Option("--dask-host", help="interface a LocalCluster listens on "
                                                                  "(default loopback only)")] = "127.0.0.1",
    dask_workers: Annotated[int, typer.Option("--dask-workers", min=0, max=1024,
                                                     help="LocalCluster workers (0: cores)")] = 0,
) -> None:
    """bionic: calibrate a bonded stalk, simulate sliding on bumped plates, design and optimise."""
    if executor not in ("local", "dask"):
        raise StudyError(f"--executor {executor!r}: allowed values are local, dask")
    if scheduler and executor != "dask":
        raise StudyError("--scheduler needs --executor dask")
    EXECUTOR_CHOICE.set(ExecutorChoice(executor, scheduler, dask_host, dask_workers))


def _register_commands() -> None:
    modules = []
    for info in pkgutil.iter_modules(commands_pkg.__path__):
        if info.name == "common":
            continue
        module = importlib.import_module(f"{commands_pkg.__name__}.{info.name}")
        if hasattr(module, "register"):
            modules.append(module)
    for module in sorted(modules, key=lambda m: getattr(m, "ORDER", 50)):
        module.register(app)


_register_commands()


INTERRUPTED_EXIT = 130
INTERRUPTED_MESSAGE = "error: interrupted (runs in flight are marked failed: interrupted; rerun to resume)"


def _sigterm_as_interrupt() -> object | None:
    """SIGTERM (kill, a scheduler's stop) takes the Ctrl-C path: engines are stopped, their run
    folders say "interrupted". Returns the previous handler (None off the main thread)."""
    def interrupt(signum: int, frame: object) -> None:
        raise KeyboardInterrupt

    try:
        return signal.signal(signal.SIGTERM, interrupt)
    except ValueError:  # not the main thread
        return None


def main(argv: list[str] | None = None) -> int:
    """Console-script entry point."""
    token = EXECUTOR_CHOICE.set(ExecutorChoice())
    previous = _sigterm_as_interrupt()
    try:
        # not standalone: a usage error (bad option value, unknown option) is one line too
        code = app(args=argv, prog_name="bionic", standalone_mode=False)
    except BionicError as exc:
        message = str(exc).splitlines()[0] if str(exc) else exc.__class__.__name__
        typer.echo(f"error: {message}", err=True)
        return exc.exit_code
    except click_exceptions.NoArgsIsHelpError as exc:
        typer.echo(exc.ctx.get_help() if exc.ctx else "", err=True)
        return 2
    except click_exceptions.UsageError as exc:
        where = f"{exc.ctx.command_path}: " if exc.ctx else ""
        message = (exc.format_message().splitlines() or [exc.__class__.__name__])[0]
        typer.echo(f"error: {where}{message[:300]}", err=True)
        return exc.exit_code
    except SystemExit as exc:  # an explicit sys.exit
        return int(exc.code or 0) if not isinstance(exc.code, str) else 1
    except (KeyboardInterrupt, typer.Abort):
        typer.echo(INTERRUPTED_MESSAGE, err=True)
        return INTERRUPTED_EXIT
    finally:
        EXECUTOR_CHOICE.reset(token)
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    if code == INTERRUPTED_EXIT:  # typer turns Ctrl-C (and SIGTERM, above) into this exit code
        typer.echo(INTERRUPTED_MESSAGE, err=True)
    return int(code) if isinstance(code, int) else 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
