"""The `bionic` command line: parses arguments, calls a workflow, prints. No physics here.

Commands live in `bionic.commands.*`, each registering itself; errors of the BionicError family
become one line on stderr and a non-zero exit code.
"""

from __future__ import annotations

import importlib
import pkgutil
import signal
import sys
from collections.abc import Callable
from types import FrameType
from typing import Annotated, Any

import typer

from bionic import __version__
from bionic import commands as commands_pkg
from bionic.commands.common import EXECUTOR_CHOICE, BionicGroup, ExecutorChoice
from bionic.commands.envelope import command_of, dumps, error_envelope
from bionic.errors import BionicError, StudyError

app = typer.Typer(
    name="bionic",
    help="Design bio-inspired bumped surfaces against rice-stalk wear with LIGGGHTS DEM.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
    rich_markup_mode=None,  # Click's plain help: no framed boxes
    cls=BionicGroup,  # Click's type names in the help; `bionic` alone prints the help, exit 0
    context_settings={"help_option_names": ["-h", "--help"]},
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"bionic {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool | None, typer.Option("--version", callback=_version, is_eager=True, help="print the version and exit")
    ] = None,
    executor: Annotated[
        str,
        typer.Option(
            "--executor", envvar="BIONIC_EXECUTOR", metavar="[local|dask]", help="local (process pool here) or dask"
        ),
    ] = "local",
    scheduler: Annotated[
        str | None,
        typer.Option(
            "--scheduler",
            envvar="BIONIC_SCHEDULER",
            metavar="URL",
            help="dask scheduler tcp://HOST:PORT (default: start a LocalCluster on loopback)",
        ),
    ] = None,
    dask_host: Annotated[
        str,
        typer.Option("--dask-host", metavar="HOST", help="interface a LocalCluster listens on (default loopback only)"),
    ] = "127.0.0.1",
    dask_workers: Annotated[
        int, typer.Option("--dask-workers", min=0, max=1024, metavar="N", help="LocalCluster workers (0: cores)")
    ] = 0,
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
#: what signal.signal returns and accepts
SignalHandler = Callable[[int, FrameType | None], Any] | int | signal.Handlers | None
INTERRUPTED_MESSAGE = "interrupted (runs in flight are marked failed: interrupted; rerun to resume)"


def _interrupt(signum: int, frame: FrameType | None) -> None:
    """Ctrl-C / SIGTERM: flag it (bionic.interrupts: the run loops check the flag, so an
    interrupt raised inside a finaliser and swallowed there still stops the study) and raise."""
    from bionic.interrupts import INTERRUPTED

    INTERRUPTED.set()
    raise KeyboardInterrupt


def _sigterm_as_interrupt() -> SignalHandler:
    """SIGTERM (kill, a scheduler's stop) takes the Ctrl-C path: engines are stopped, their run
    folders say "interrupted"; Ctrl-C sets the same flag. Returns the previous SIGTERM handler
    (None off the main thread)."""
    from bionic.interrupts import INTERRUPTED

    INTERRUPTED.clear()
    try:
        previous = signal.signal(signal.SIGTERM, _interrupt)
    except ValueError:  # not the main thread
        return None
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:  # not when the caller ignores Ctrl-C
        signal.signal(signal.SIGINT, _interrupt)
    return previous


def _given(args: list[str], opts: list[str]) -> str | None:
    """The value given to an option on the command line (`--seed -1` or `--seed=-1`)."""
    for i, word in enumerate(args):
        for opt in opts:
            if word == opt and i + 1 < len(args):
                return args[i + 1]
            if word.startswith(opt + "="):
                return word[len(opt) + 1 :]
    return None


def _click_message(exc: Exception, args: list[str]) -> str:
    """One line for a command-line usage error (bad option value, unknown option, missing
    argument): the option, the value given, what is allowed, where help is; never a box."""
    ctx = getattr(exc, "ctx", None)
    param = getattr(exc, "param", None)
    text = " ".join((exc.format_message() if hasattr(exc, "format_message") else str(exc)).split())
    opts = list(getattr(param, "opts", None) or [])
    if isinstance(exc, typer.BadParameter) and opts:
        raw = " ".join(str(getattr(exc, "message", "") or text).split())
        given = _given(args, opts)
        text = f"{opts[0]}{' ' + given if given is not None else ''}: {raw[:1].lower()}{raw[1:]}"
    path = str(getattr(ctx, "command_path", "") or "")
    where = f" (see {path} -h)" if path else ""
    return text + where


def main(argv: list[str] | None = None) -> int:
    """Console-script entry point. Errors are one line on stderr and a non-zero exit code; under
    `--json` the same error is also the one JSON envelope on stdout (`ok: false`)."""
    args = list(sys.argv[1:] if argv is None else argv)
    json_mode = "--json" in args
    token = EXECUTOR_CHOICE.set(ExecutorChoice())
    previous = _sigterm_as_interrupt()
    code, message = 0, ""
    try:
        # not standalone: a usage error (bad option value, unknown option) is one line too
        result = app(args=args, prog_name="bionic", standalone_mode=False)
        code = int(result) if isinstance(result, int) and not isinstance(result, bool) else 0
        if code == INTERRUPTED_EXIT:  # typer turns Ctrl-C (and SIGTERM, above) into this exit code
            message = INTERRUPTED_MESSAGE
    except BionicError as exc:
        message = str(exc).splitlines()[0] if str(exc) else exc.__class__.__name__
        code = exc.exit_code
    except typer.TyperException as exc:  # Click's usage errors: bad option value, unknown option, missing argument
        message, code = _click_message(exc, args)[:300], int(getattr(exc, "exit_code", 2) or 2)
    except (KeyboardInterrupt, typer.Abort):
        message, code = INTERRUPTED_MESSAGE, INTERRUPTED_EXIT
    except SystemExit as exc:  # an explicit sys.exit
        code = int(exc.code or 0) if not isinstance(exc.code, str) else 1
    finally:
        EXECUTOR_CHOICE.reset(token)
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
            if signal.getsignal(signal.SIGINT) is _interrupt:
                signal.signal(signal.SIGINT, signal.default_int_handler)
        from bionic.interrupts import INTERRUPTED

        INTERRUPTED.clear()  # in-process callers (tests, notebooks) start the next command clean
    if message:
        typer.echo(f"error: {message}", err=True)
        if json_mode:
            typer.echo(dumps(error_envelope(command_of(args), message, code)))
    return code


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
