"""One exception type per failure kind; only `app.py` turns them into exit codes and messages."""

from __future__ import annotations


class BionicError(Exception):
    """Base class: every error a user can meet, with a one-line message."""

    exit_code = 1


class StudyError(BionicError):
    """Invalid study file, override or command-line value (user input)."""

    exit_code = 2


class DesignError(BionicError):
    """An experimental design or a response-surface fit that cannot be built or trusted."""

    exit_code = 2


class DataError(BionicError):
    """A user-supplied data file (CSV of results or measurements) that cannot be used."""

    exit_code = 2


class ParseError(BionicError):
    """Engine output that does not have the expected format."""

    exit_code = 3


class EngineError(BionicError):
    """A LIGGGHTS run that did not produce a trustworthy result."""

    exit_code = 3

    def __init__(self, message: str, folder: str | None = None) -> None:
        super().__init__(message)
        self.folder = folder


class EngineNotFound(EngineError):
    """The LIGGGHTS binary (or the MPI launcher) is not installed or not executable."""


class EngineRunError(EngineError):
    """The engine exited non-zero, printed ERROR, or crashed."""


class EngineTimeout(EngineError):
    """The engine ran longer than the run's timeout and was killed."""


class EngineInterrupted(EngineError):
    """The client stopped the engine (Ctrl-C, SIGTERM) before the run finished."""


class EngineOutputError(EngineError):
    """The engine exited cleanly but its outputs are missing, empty or inconsistent."""


class SecurityError(BionicError):
    """Untrusted input tried to reach a deck or escape the workspace."""

    exit_code = 2
