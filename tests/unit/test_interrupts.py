"""An interrupt is a flag as well as an exception: one swallowed by a finaliser still stops the
study at the run loop's next turn (bionic.interrupts)."""

from __future__ import annotations

import signal
from pathlib import Path

import pytest
from engine_stand_in import version_only_binary

from bionic import app
from bionic.engine.executors import LocalExecutor
from bionic.engine.profile import EngineProfile
from bionic.engine.runner import Runner
from bionic.interrupts import INTERRUPTED
from bionic.kinds.probe import KIND as PROBE


def _profile(tmp_path: Path) -> EngineProfile:
    return EngineProfile(binary=version_only_binary(tmp_path))


@pytest.fixture
def interrupted():
    INTERRUPTED.set()
    yield
    INTERRUPTED.clear()


def test_the_handler_flags_and_raises() -> None:
    try:
        with pytest.raises(KeyboardInterrupt):
            app._interrupt(signal.SIGINT, None)
        assert INTERRUPTED.is_set()
    finally:
        INTERRUPTED.clear()


def test_a_swallowed_interrupt_stops_the_next_batch_before_any_folder(tmp_path: Path, interrupted) -> None:
    profile = _profile(tmp_path)
    runner = Runner(tmp_path / "runs", "s", profile, LocalExecutor(profile, workers=1, progress=False))
    with pytest.raises(KeyboardInterrupt):
        runner.run(PROBE, [(None, 0)])
    assert not list((tmp_path / "runs").rglob("params.json"))


def test_a_swallowed_interrupt_stops_a_batch_in_progress(tmp_path: Path, interrupted) -> None:
    from bionic.engine.run import prepare_run

    profile = _profile(tmp_path)
    folder = prepare_run(PROBE.spec(None), tmp_path / "runs", "s", profile)
    with pytest.raises(KeyboardInterrupt):
        LocalExecutor(profile, workers=1, progress=False).run([folder])


def test_main_starts_clean_and_leaves_the_flag_and_the_handlers_as_found(
    capsys: pytest.CaptureFixture[str], interrupted
) -> None:
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    assert app.main(["--version"]) == 0
    assert not INTERRUPTED.is_set()
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before


@pytest.mark.parametrize(
    ("at_start", "while_running"),
    [(signal.SIG_IGN, signal.SIG_IGN), (signal.default_int_handler, app._interrupt)],
    ids=["ignored-stays-ignored", "default-flags"],
)
def test_the_ctrl_c_handler_while_a_command_runs(
    capsys: pytest.CaptureFixture[str], at_start: object, while_running: object
) -> None:
    """Started with SIGINT ignored (nohup, a background job) a command keeps ignoring it; started
    with Python's default, Ctrl-C takes the flagging handler."""
    previous = signal.signal(signal.SIGINT, at_start)  # type: ignore[arg-type]
    seen: list[object] = []
    original = app.app

    def spy(*args: object, **kwargs: object) -> object:
        seen.append(signal.getsignal(signal.SIGINT))
        return original(*args, **kwargs)

    try:
        app.app = spy  # type: ignore[assignment]  # observe the handler while the command runs
        assert app.main(["--version"]) == 0
    finally:
        app.app = original
        signal.signal(signal.SIGINT, previous)
    assert seen == [while_running]
