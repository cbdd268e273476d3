"""Error paths of the run layer with a fake engine (a script standing in for liggghts).

These only test how the runner reacts to a crash, a hang, a missing sentinel or a missing
binary; the proof that runs work is in tests/integration with the real engine."""

from __future__ import annotations

import fcntl
import json
import os
import socket
import stat
import subprocess
import sys
import threading
import time
from pathlib import Path

import psutil
import pytest

from bionic.engine.executors import LocalExecutor, raise_for_failures
from bionic.engine.profile import EngineProfile
from bionic.engine.run import (
    DONE,
    FAILED,
    LOCK,
    RUNNING,
    execute_folder,
    prepare_run,
    read_done,
    run_status,
    stop_all_engines,
)
from bionic.errors import EngineError, EngineInterrupted, EngineNotFound, EngineRunError, EngineTimeout
from bionic.kinds.probe import probe_spec

FAKE = """#!{python}
import os, signal, sys, time
if "-h" in sys.argv:
    print("LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0, fake engine for tests)")
    sys.exit(0)
mode = os.environ.get("FAKE_MODE", "ok")
with open("invocations.txt", "a") as f:
    f.write(mode + "\\n")
session = os.environ.get("OMPI_MCA_orte_tmpdir_base", "")
with open("mpi_session.txt", "w") as f:
    f.write(session + " " + str(os.path.isdir(session)))
if mode == "segfault":
    print("Setting up run ...", flush=True)
    os.kill(os.getpid(), signal.SIGSEGV)
if mode == "hang":
    time.sleep(60)
if mode == "slow":
    time.sleep(1.5)
    mode = "ok"
if mode == "no_sentinel":
    print("Loop time of 0.1 on 1 procs for 10 steps with 1 atoms", flush=True)
    sys.exit(0)
if mode == "ok":
    open("force.txt", "w").write("# step fz\\n1 2\\n")
    open("print.txt", "w").write("# step fz\\n1 2\\n")
    print("BIONIC_END_OF_DECK", flush=True)
    sys.exit(0)
"""


@pytest.fixture
def fake_binary(tmp_path: Path) -> Path:
    path = tmp_path / "fake-liggghts"
    path.write_text(FAKE.format(python=sys.executable))
    path.chmod(path.stat().st_mode | stat.S_IEXEC)
    return path


def _profile(binary: Path, mode: str) -> EngineProfile:
    return EngineProfile(binary=str(binary), env=(("FAKE_MODE", mode),))


def test_missing_binary_says_how_to_install(tmp_path: Path) -> None:
    profile = EngineProfile(binary=str(tmp_path / "nope" / "liggghts"))
    with pytest.raises(EngineNotFound, match="apt-get install -y --no-install-recommends liggghts"):
        prepare_run(probe_spec(), tmp_path, "s", profile)


def test_segfault_is_reported_with_signal_and_failed_json(tmp_path: Path, fake_binary: Path) -> None:
    folder = prepare_run(probe_spec(), tmp_path, "s", _profile(fake_binary, "segfault"))
    with pytest.raises(EngineRunError, match="exited with code -11 \\(SIGSEGV\\) - the engine crashed"):
        execute_folder(folder, _profile(fake_binary, "segfault"))
    failed = json.loads((folder / FAILED).read_text())
    assert failed["exit_code"] == -11 and failed["failure"] == "EngineRunError"
    assert "Setting up run" in "\n".join(failed["log_tail"])
    assert not (folder / DONE).exists() and run_status(folder) == "failed"


def test_timeout_kills_the_engine(tmp_path: Path, fake_binary: Path) -> None:
    profile = _profile(fake_binary, "hang")
    folder = prepare_run(probe_spec(), tmp_path, "s", profile)
    with pytest.raises(EngineTimeout, match="killed after the timeout of 0.5 s"):
        execute_folder(folder, profile, timeout_s=0.5)
    assert json.loads((folder / FAILED).read_text())["failure"] == "EngineTimeout"
    assert not (folder / DONE).exists()
    leftover = [
        p.pid for p in psutil.process_iter(["cmdline"]) if str(fake_binary) in " ".join(p.info["cmdline"] or [])
    ]
    assert leftover == []


def test_exit_zero_without_the_end_sentinel_is_not_done(tmp_path: Path, fake_binary: Path) -> None:
    profile = _profile(fake_binary, "no_sentinel")
    folder = prepare_run(probe_spec(), tmp_path, "s", profile)
    with pytest.raises(EngineRunError, match="did not run to its end"):
        execute_folder(folder, profile)
    assert read_done(folder) is None


def test_done_is_rechecked_against_outputs(tmp_path: Path, fake_binary: Path) -> None:
    profile = _profile(fake_binary, "ok")
    folder = prepare_run(probe_spec(), tmp_path, "s", profile)
    assert execute_folder(folder, profile).status == "done"
    assert execute_folder(folder, profile).status == "cached"
    assert (folder / "invocations.txt").read_text().splitlines() == ["ok"]  # launched once
    (folder / "force.txt").write_text("")  # an output changed behind our back
    assert read_done(folder) is None
    assert execute_folder(folder, profile).status == "done"  # so the run is redone
    assert (folder / "invocations.txt").read_text().splitlines() == ["ok", "ok"]


def test_executor_collects_failures_and_raise_for_failures_names_them(tmp_path: Path, fake_binary: Path) -> None:
    good, bad = _profile(fake_binary, "ok"), _profile(fake_binary, "segfault")
    folders = [prepare_run(probe_spec(seed_offset=i * 1e-4), tmp_path, "s", good) for i in range(3)]
    LocalExecutor(good, workers=2, progress=False).run(folders[:1])
    outcomes = LocalExecutor(bad, workers=2, progress=False).run(folders)
    assert [o.status for o in outcomes] == ["cached", "failed", "failed"]
    with pytest.raises(EngineError, match="2 of 3 runs failed"):
        raise_for_failures(outcomes)


def test_every_run_gets_its_own_mpi_session_directory_removed_afterwards(tmp_path: Path, fake_binary: Path) -> None:
    """Concurrent Open MPI singletons must not share a session directory (one finishing removed it
    under another starting: "orte_session_dir failed"): each run sees its own, existing while it
    runs and gone after; a caller's explicit OMPI_MCA_orte_tmpdir_base is kept."""
    ok = _profile(fake_binary, "ok")
    folders = [prepare_run(probe_spec(steps=10 + i), tmp_path / "ws", "t", ok) for i in range(3)]
    outcomes = LocalExecutor(ok, workers=2, progress=False).run(folders)
    assert [o.status for o in outcomes] == ["done"] * 3
    seen = [(f / "mpi_session.txt").read_text().split() for f in folders]
    assert all(existed == "True" for _, existed in seen)
    dirs = [d for d, _ in seen]
    assert len(set(dirs)) == 3 and not any(Path(d).exists() for d in dirs)
    own = tmp_path / "mine"
    own.mkdir()
    profile = EngineProfile(binary=str(fake_binary), env=(("FAKE_MODE", "ok"), ("OMPI_MCA_orte_tmpdir_base", str(own))))
    folder = prepare_run(probe_spec(steps=99), tmp_path / "ws", "t", profile)
    assert execute_folder(folder, profile).status == "done"
    assert (folder / "mpi_session.txt").read_text() == f"{own} True"


def test_run_folder_identity(tmp_path: Path, fake_binary: Path) -> None:
    profile = _profile(fake_binary, "ok")
    a = prepare_run(probe_spec(), tmp_path, "s", profile)
    assert prepare_run(probe_spec(), tmp_path, "s", profile) == a  # same parameters, same folder
    b = prepare_run(probe_spec(steps=4000), tmp_path, "s", profile)
    assert a != b
    params = json.loads((a / "params.json").read_text())
    assert params["hash"].startswith(a.name.split("-")[1]) and params["engine_version"] == "LIGGGHTS-PUBLIC 3.8.0"
    assert (a / "deck.lmp").read_text().rstrip().endswith('print "BIONIC_END_OF_DECK"')


# ------------------------------------------------------------- one process per run folder
def test_two_invocations_on_one_folder_run_the_engine_once(tmp_path: Path, fake_binary: Path) -> None:
    profile = _profile(fake_binary, "slow")
    folder = prepare_run(probe_spec(), tmp_path, "s", profile)
    outcomes: list[str] = []
    threads = [
        threading.Thread(target=lambda: outcomes.append(execute_folder(folder, profile).status)) for _ in range(2)
    ]
    for thread in threads:
        thread.start()
        time.sleep(0.3)  # the second arrives while the first runs
    for thread in threads:
        thread.join()
    assert sorted(outcomes) == ["cached", "done"]
    assert (folder / "invocations.txt").read_text().splitlines() == ["slow"]
    assert (folder / DONE).exists() and not (folder / FAILED).exists()


def test_a_live_holder_is_waited_for_at_most_the_timeout(tmp_path: Path, fake_binary: Path) -> None:
    profile = _profile(fake_binary, "ok")
    folder = prepare_run(probe_spec(), tmp_path, "s", profile)
    (folder / RUNNING).write_text(json.dumps({"pid": os.getpid(), "host": socket.gethostname()}))
    with open(folder / LOCK, "a+b") as held:
        fcntl.flock(held.fileno(), fcntl.LOCK_EX)
        assert run_status(folder) == "running"
        started = time.monotonic()
        with pytest.raises(EngineError, match=f"being run by another bionic \\(pid {os.getpid()}"):
            execute_folder(folder, profile, timeout_s=0.5)
        assert time.monotonic() - started < 3
    assert not (folder / "invocations.txt").exists() and not (folder / FAILED).exists()
    # the holder is gone (its lock with it): the stale running.json says so, the run proceeds
    assert run_status(folder) == "interrupted"
    assert execute_folder(folder, profile).status == "done"


def test_a_running_json_of_a_dead_process_is_not_running(tmp_path: Path, fake_binary: Path) -> None:
    folder = prepare_run(probe_spec(), tmp_path, "s", _profile(fake_binary, "ok"))
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    (folder / RUNNING).write_text(json.dumps({"pid": dead.pid, "host": socket.gethostname()}))
    assert run_status(folder) == "interrupted"
    (folder / RUNNING).write_text(json.dumps({"pid": dead.pid, "host": "another-host"}))
    assert run_status(folder) == "running"  # another host's run is taken at its word
    (folder / RUNNING).write_text("[garbage")
    assert run_status(folder) == "interrupted"


def test_a_stopped_engine_leaves_failed_json_saying_interrupted(tmp_path: Path, fake_binary: Path) -> None:
    profile = _profile(fake_binary, "hang")
    folder = prepare_run(probe_spec(), tmp_path, "s", profile)
    errors: list[BaseException] = []

    def run() -> None:
        try:
            execute_folder(folder, profile, timeout_s=60)
        except BaseException as exc:  # noqa: BLE001 - the test inspects it
            errors.append(exc)

    thread = threading.Thread(target=run)
    thread.start()
    deadline = time.monotonic() + 20
    while not (folder / "invocations.txt").exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert stop_all_engines() == 1  # what Ctrl-C / SIGTERM of the client does
    thread.join(timeout=20)
    assert len(errors) == 1 and isinstance(errors[0], EngineInterrupted)
    failed = json.loads((folder / FAILED).read_text())
    assert failed["failure"] == "EngineInterrupted" and failed["message"].startswith("interrupted")
    assert run_status(folder) == "failed" and not (folder / RUNNING).exists() and not (folder / DONE).exists()


def test_a_damaged_params_json_is_a_clear_error(tmp_path: Path, fake_binary: Path) -> None:
    profile = _profile(fake_binary, "ok")
    folder = prepare_run(probe_spec(), tmp_path, "s", profile)
    for text in ('{"no": "hash"}', "[1]", "{broken"):
        (folder / "params.json").write_text(text)
        with pytest.raises(EngineError, match="params.json missing or damaged"):
            execute_folder(folder, profile)
    assert prepare_run(probe_spec(), tmp_path, "s", profile) == folder  # preparing again repairs it
    assert execute_folder(folder, profile).status == "done"


@pytest.mark.slow
def test_sigterm_of_the_client_marks_the_run_interrupted(tmp_path: Path, fake_binary: Path) -> None:
    env = {**os.environ, "FAKE_MODE": "hang", "BIONIC_PROGRESS": "0"}
    workspace = tmp_path / "runs"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys; from bionic.app import main; sys.exit(main(sys.argv[1:]))",
            "bend",
            "--profile",
            "quick",
            "--liggghts",
            str(fake_binary),
            "--workspace",
            str(workspace),
        ],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 60
    while not list(workspace.glob("*/bending/*/invocations.txt")) and time.monotonic() < deadline:
        time.sleep(0.1)
    proc.terminate()
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and err.strip().splitlines() == [
        "error: interrupted (runs in flight are marked failed: interrupted; rerun to resume)"
    ]
    (folder,) = workspace.glob("*/bending/*")
    assert json.loads((folder / FAILED).read_text())["failure"] == "EngineInterrupted"
    assert run_status(folder) == "failed" and not (folder / RUNNING).exists()


def test_an_engine_whose_client_died_before_the_death_signal_was_armed_never_starts() -> None:
    """The launch wrapper (setpriv --pdeathsig KILL, then the armed-start guard) execs the engine only
    if its parent is still the client whose pid it was given: a client killed between the fork and
    setpriv's prctl (seen once in CI) leaves no orphan engine.  Checked with the guard itself: the
    right parent runs the command, any other pid exits 125 without running it."""
    import shutil

    from bionic.engine.profile import ARMED_START

    sh = shutil.which("sh")
    assert sh is not None
    ran = subprocess.run([sh, "-c", ARMED_START, "guard", str(os.getpid()), "echo", "ran"], capture_output=True)
    assert ran.returncode == 0 and ran.stdout == b"ran\n"
    orphan = subprocess.run([sh, "-c", ARMED_START, "guard", "1", "echo", "ran"], capture_output=True)
    assert orphan.returncode == 125 and orphan.stdout == b""
    argv = EngineProfile.from_environment().command("deck.lmp", "log.lammps")
    if shutil.which("setpriv"):
        assert argv[:4] == [shutil.which("setpriv"), "--pdeathsig", "KILL", "--"]
        assert argv[argv.index(ARMED_START) + 2] == str(os.getpid())
