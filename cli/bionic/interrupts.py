"""Ctrl-C and SIGTERM as a flag as well as an exception, so an interrupt is never lost.

Python raises the KeyboardInterrupt of a signal in whatever the main thread is executing; when
that is a finaliser or a callback (a `__del__`, a weakref callback), the exception is printed as
"ignored" and the study would carry on.  The CLI's handlers also set `INTERRUPTED`, and the run
loops call `raise_if_interrupted()` on every turn, so the interrupt takes effect at the next one.
Standard library only (the CLI's start-up stays light).
"""

from __future__ import annotations

import threading

INTERRUPTED = threading.Event()


def raise_if_interrupted() -> None:
    """Raise KeyboardInterrupt if a Ctrl-C or SIGTERM arrived (even one swallowed elsewhere)."""
    if INTERRUPTED.is_set():
        raise KeyboardInterrupt
