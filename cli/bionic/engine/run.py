"""One engine run as a self-describing folder (signac-style) with signac-flow post-conditions.

A run folder is named by the hash of its canonical parameters, its rendered deck (template text),
its input files and the engine version.  It holds `params.json`, `deck.lmp`, the input files,
`stdout.txt`, `log.liggghts` and the outputs.  It is *done* only when the engine exited 0,
printed no ERROR, printed the deck's end sentinel and wrote every expected output (non-empty, mesh
triangle counts as written); then `done.json` is written atomically.  Otherwise `failed.json`
records the exit code, the error line and the log tail, and a typed EngineError is raised.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import math
import os
import signal
import socket
import subprocess
import tempfile
import threading
import time
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from bionic import __version__
from bionic.decks import END_SENTINEL, SAFE_TOKEN, render
from bionic.engine.profile import MPI_SESSION_DIR_ENV, EngineProfile
from bionic.errors import (
    EngineError,
    EngineInterrupted,
    EngineOutputError,
    EngineRunError,
    EngineTimeout,
    SecurityError,
)
from bionic.files import atomic_write_bytes, atomic_write_text
from bionic.outputs import read_log

DECK = "deck.lmp"
LOG = "log.liggghts"
STDOUT = "stdout.txt"
PARAMS = "params.json"
DONE = "done.json"
FAILED = "failed.json"
RUNNING = "running.json"
LOCK = "run.lock"
TAIL_LINES = 40
_RESERVED = {DECK, LOG, STDOUT, PARAMS, DONE, FAILED, RUNNING, LOCK}
#: seconds between two attempts to take a run folder's lock held by another live process
LOCK_POLL_S = 0.25

#: Engine processes running in this client, so an interrupted client can stop them all.
_LIVE: set[subprocess.Popen] = set()
_LIVE_LOCK = threading.Lock()
#: Engine processes this client stopped itself (Ctrl-C, SIGTERM): their runs are "interrupted".
_STOPPED: set[int] = set()


def stop_all_engines() -> int:
    """Terminate every engine process this client started (on Ctrl-C); returns how many."""
    with _LIVE_LOCK:
        live = list(_LIVE)
    for proc in live:
        _STOPPED.add(proc.pid)
        _kill_group(proc)
    return len(live)


@dataclass
class RunSpec:
    """Everything that defines one engine run.

    `params` are the validated plain values the template receives (SI numbers, booleans, fixed
    identifiers); they and the files in `inputs` define the run's identity.  `outputs` are the
    files the deck must write; `mesh_triangles` maps a mesh fix ID to the triangle count written,
    checked against the engine's log (a truncated STL loads silently).  `files` (role -> file
    name, the kind's) reaches the template as `files`, not as params: the names enter the run's
    identity through the rendered deck only.  `template_dir` is the template's folder ("" = the
    package's templates).
    """

    kind: str
    template: str
    params: dict[str, Any]
    inputs: dict[str, str | bytes] = field(default_factory=dict)
    outputs: tuple[str, ...] = ()
    mesh_triangles: dict[str, int] = field(default_factory=dict)
    files: dict[str, str] = field(default_factory=dict)
    template_dir: str = ""

    def __post_init__(self) -> None:
        if not SAFE_TOKEN.match(self.kind) or "." in self.kind:
            raise SecurityError(f"run kind {self.kind!r}: must be an identifier")
        for name in [*self.inputs, *self.outputs, *self.files.values()]:
            _check_file_name(name)

    def render(self) -> str:
        """The deck: the template with the params and the kind's file names (`files`)."""
        return render(self.template, {**self.params, "files": self.files}, self.template_dir)


@dataclass
class RunOutcome:
    """The result of asking for one run: done now, cached (done before) or failed."""

    folder: Path
    run_hash: str
    status: str  # "done" | "cached" | "failed"
    message: str = ""
    wall_time_s: float = 0.0
    engine_loop_time_s: float = 0.0

    @property
    def ok(self) -> bool:
        return self.status in ("done", "cached")


def _check_file_name(name: str) -> None:
    if not SAFE_TOKEN.match(name) or ".." in name or name in _RESERVED:
        raise SecurityError(f"run file name {name!r}: must be a plain file name (letters, digits, _ . -)")


def canonical_json(value: Any) -> str:
    """Canonical serialisation used for hashing: sorted keys, no whitespace, exact floats."""
    return json.dumps(_plain(value), sort_keys=True, separators=(",", ":"), allow_nan=False)


def _plain(value: Any) -> Any:
    """Convert numpy scalars/arrays and tuples to plain JSON types."""
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if hasattr(value, "tolist"):
        return _plain(value.tolist())
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError(f"non-finite number {value} in run parameters")
    return value


def _write_json(path: Path, payload: Mapping[str, Any]) -> None:
    atomic_write_text(path, json.dumps(_plain(payload), indent=2, sort_keys=True) + "\n")


def _write_input(path: Path, data: str | bytes) -> None:
    if isinstance(data, bytes):
        atomic_write_bytes(path, data)
    else:
        atomic_write_text(path, data)


def safe_folder(workspace: Path, *parts: str) -> Path:
    """A folder inside the workspace; refuse any part that would leave it."""
    root = Path(workspace).resolve()
    for part in parts:
        if not SAFE_TOKEN.match(part) or part in (".", "..") or ".." in part or "/" in part:
            raise SecurityError(f"run folder part {part!r}: must be an identifier")
    folder = root.joinpath(*parts).resolve()
    if not folder.is_relative_to(root):
        raise SecurityError(f"run folder {folder} is outside the workspace {root}")
    return folder


def run_hash(spec: RunSpec, deck: str, engine_version: str) -> str:
    """Identity of a run: parameters, rendered deck (template text), inputs, outputs, engine."""
    inputs = {
        name: hashlib.sha256(data if isinstance(data, bytes) else data.encode()).hexdigest()
        for name, data in sorted(spec.inputs.items())
    }
    identity = {
        "kind": spec.kind,
        "params": spec.params,
        "deck": deck,
        "inputs": inputs,
        "outputs": sorted(spec.outputs),
        "mesh_triangles": spec.mesh_triangles,
        "engine": engine_version,
    }
    return hashlib.sha256(canonical_json(identity).encode()).hexdigest()


def prepare_run(spec: RunSpec, workspace: Path, group: str, profile: EngineProfile) -> Path:
    """Render the deck and write the run folder (idempotent); return the folder.

    `group` is the study name; folders are ``workspace/group/kind/kind-<hash12>``.
    """
    deck = spec.render()
    version = profile.version()
    digest = run_hash(spec, deck, version)
    folder = safe_folder(workspace, group, spec.kind, f"{spec.kind}-{digest[:12]}")
    folder.mkdir(parents=True, exist_ok=True)
    if (folder / PARAMS).exists() and _read_json(folder / PARAMS).get("hash") == digest:
        return folder  # already prepared: the same identity means the same content
    for name, data in spec.inputs.items():
        _write_input(folder / name, data)
    atomic_write_text(folder / DECK, deck)
    _write_json(
        folder / PARAMS,
        {
            "hash": digest,
            "kind": spec.kind,
            "template": spec.template,
            "params": spec.params,
            "inputs": sorted(spec.inputs),
            "outputs": list(spec.outputs),
            "mesh_triangles": spec.mesh_triangles,
            "engine_version": version,
            "bionic_version": __version__,
        },
    )
    return folder


def _read_json(path: Path) -> dict[str, Any]:
    """A JSON object from a run folder; {} when missing, unreadable or not an object."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def read_done(folder: Path) -> dict[str, Any] | None:
    """`done.json` if the run is really done: it matches params.json and outputs still exist."""
    done = _read_json(folder / DONE)
    params = _read_json(folder / PARAMS)
    if not done or not params or done.get("hash") != params.get("hash"):
        return None
    for name, size in done.get("outputs", {}).items():
        path = folder / name
        if not path.is_file() or path.stat().st_size != size:
            return None
    return done


def _tail(path: Path, lines: int = TAIL_LINES) -> list[str]:
    try:
        text = path.read_bytes().decode("utf-8", errors="replace")
    except OSError:
        return []
    return text.splitlines()[-lines:]


def _signal_name(code: int) -> str:
    number = -code if code < 0 else code - 128 if code > 128 else 0
    try:
        return f" ({signal.Signals(number).name})" if number else ""
    except ValueError:
        return ""


def _clear(folder: Path, names: list[str]) -> None:
    for name in names:
        try:
            (folder / name).unlink()
        except FileNotFoundError:
            pass


#: a kind's check that a finished run's outputs parse (raises if they do not)
AcceptHook = Callable[[Path], Any]


def execute_folder(
    folder: Path,
    profile: EngineProfile,
    timeout_s: float = 3600.0,
    force: bool = False,
    accept: AcceptHook | None = None,
) -> RunOutcome:
    """Run a prepared folder unless it is done; check the post-conditions; record the result.

    Raises EngineError subclasses on failure (after writing `failed.json`).  Safe to call from a
    worker process or another machine: everything it needs is in the folder.
    """
    folder = Path(folder)
    with _folder_lock(folder, wait_s=timeout_s):
        return _execute_locked(folder, profile, timeout_s, force, accept)


def _execute_locked(
    folder: Path, profile: EngineProfile, timeout_s: float, force: bool, accept: AcceptHook | None
) -> RunOutcome:
    """execute_folder's body, holding the folder's lock (so the done check is not racy)."""
    params = _read_json(folder / PARAMS)
    if not isinstance(params.get("hash"), str) or not isinstance(params.get("outputs", []), list):
        raise EngineError(
            f"{folder}: not a prepared run folder (params.json missing or damaged; "
            f"rerun the command to prepare it again)",
            str(folder),
        )
    digest = params["hash"]
    if not force and (done := read_done(folder)) is not None:
        return RunOutcome(
            folder, digest, "cached", wall_time_s=0.0, engine_loop_time_s=float(done.get("engine_loop_time_s", 0.0))
        )
    outputs: list[str] = list(params.get("outputs", []))
    _clear(folder, [DONE, FAILED, LOG, STDOUT, *outputs])
    started = time.time()
    _write_json(folder / RUNNING, {"pid": os.getpid(), "host": socket.gethostname(), "started": started})
    argv = profile.command(DECK, LOG)
    timed_out = False
    env = profile.environment()
    # Open MPI's session directory, private to this run: singletons started at the same moment
    # share /tmp/ompi.<host>.<uid> by default, and one finishing can remove it under another
    # starting ("orte_session_dir failed", exit 1 before MPI_Init: seen with 4 engines at once)
    session_dir = tempfile.TemporaryDirectory(prefix="bionic-mpi-")
    env.setdefault(MPI_SESSION_DIR_ENV, session_dir.name)  # a caller's own choice is kept
    try:
        with open(folder / STDOUT, "wb") as stdout:
            proc = subprocess.Popen(
                argv,
                cwd=folder,
                stdout=stdout,
                stderr=subprocess.STDOUT,
                stdin=subprocess.DEVNULL,
                env=env,
                start_new_session=True,
            )
            with _LIVE_LOCK:
                _LIVE.add(proc)
            try:
                code = proc.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                timed_out = True
                _kill_group(proc)
                code = proc.returncode if proc.returncode is not None else -9
            except BaseException:
                _STOPPED.add(proc.pid)
                _kill_group(proc)  # interrupted client: never leave an orphan engine behind
                _record_interrupted(folder, digest, proc, started)
                raise
            finally:
                with _LIVE_LOCK:
                    _LIVE.discard(proc)
    finally:
        _clear(folder, [RUNNING])
        session_dir.cleanup()
    wall = time.time() - started
    if _record_interrupted(folder, digest, proc, started):
        raise EngineInterrupted(f"run {folder.name} {INTERRUPTED}", str(folder))
    return _check_postconditions(folder, params, code, wall, timed_out, timeout_s, profile, accept)


INTERRUPTED = "interrupted: the client stopped the engine (Ctrl-C or SIGTERM); rerun to redo it"


def _record_interrupted(folder: Path, digest: str, proc: subprocess.Popen, started: float) -> bool:
    """failed.json saying "interrupted" if this client stopped the engine; True if it did."""
    if proc.pid not in _STOPPED:
        return False
    _STOPPED.discard(proc.pid)
    for leftover in folder.glob("restart_forced_*"):  # LIGGGHTS dumps a restart on SIGTERM; never used
        leftover.unlink(missing_ok=True)
    _write_json(
        folder / FAILED,
        {
            "hash": digest,
            "failure": EngineInterrupted.__name__,
            "message": INTERRUPTED,
            "exit_code": proc.returncode,
            "error_line": None,
            "wall_time_s": time.time() - started,
            "log_tail": _tail(folder / STDOUT),
            "finished": time.time(),
        },
    )
    return True


@contextmanager
def _folder_lock(folder: Path, wait_s: float) -> Iterator[None]:
    """Hold the run folder's lock (flock on run.lock): one process per run folder.

    The kernel drops the lock when its holder dies, so a stale lock of a killed process is
    simply taken over; a live holder is waited for at most `wait_s` (then its result is
    usually there to reuse), else a one-line EngineError names it."""
    if not folder.is_dir():
        raise EngineError(f"{folder}: not a prepared run folder (missing)", str(folder))
    handle = open(folder / LOCK, "a+b")
    try:
        deadline = time.monotonic() + wait_s
        while True:
            try:
                fcntl.flock(handle.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                if time.monotonic() >= deadline:
                    holder = _read_json(folder / RUNNING)
                    raise EngineError(
                        f"run {folder.name} is being run by another bionic (pid {holder.get('pid', '?')} on "
                        f"{holder.get('host', '?')}); waited {wait_s:g} s - wait for it or stop it",
                        str(folder),
                    ) from None
                time.sleep(LOCK_POLL_S)
        yield
    finally:
        handle.close()  # releases the lock


def _lock_is_held(folder: Path) -> bool:
    """True while some process holds the folder's run lock."""
    try:
        with open(folder / LOCK, "rb") as handle:
            try:
                fcntl.flock(handle.fileno(), fcntl.LOCK_SH | fcntl.LOCK_NB)
            except BlockingIOError:
                return True
            return False
    except OSError:
        return False


def _pid_alive(pid: Any) -> bool:
    if not isinstance(pid, int) or pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _kill_group(proc: subprocess.Popen, grace_s: float = 5.0) -> None:
    """Stop the engine's whole process group (mpirun and its ranks): SIGTERM, then SIGKILL.

    Returns once no process of the group is left (or after the grace periods): the launcher
    exiting first does not mean its ranks have, and a run folder must not keep a live engine."""
    for sig in (signal.SIGTERM, signal.SIGKILL):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            return
        try:
            proc.wait(timeout=grace_s)
        except subprocess.TimeoutExpired:
            continue
        if _group_gone(proc.pid, grace_s):
            return


def _group_gone(pgid: int, within_s: float) -> bool:
    """True once the process group `pgid` has no member left (polled for at most `within_s`)."""
    deadline = time.monotonic() + within_s
    while True:
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return True
        except PermissionError:
            return False
        if time.monotonic() >= deadline:
            return False
        time.sleep(0.02)


def _check_postconditions(
    folder: Path,
    params: dict[str, Any],
    code: int,
    wall: float,
    timed_out: bool,
    timeout_s: float,
    profile: EngineProfile,
    accept: AcceptHook | None = None,
) -> RunOutcome:
    digest = params["hash"]
    stdout_log = read_log(folder / STDOUT) if (folder / STDOUT).exists() else None
    file_log = read_log(folder / LOG) if (folder / LOG).exists() else None
    errors = (stdout_log.errors if stdout_log else []) or (file_log.errors if file_log else [])
    screen = (folder / STDOUT).read_bytes().decode("utf-8", errors="replace") if (folder / STDOUT).exists() else ""
    problem: tuple[type[EngineError], str] | None = None
    if timed_out:
        problem = (EngineTimeout, f"killed after the timeout of {timeout_s:g} s")
    elif code != 0:
        first = errors[0] if errors else "no ERROR line printed"
        crash = " - the engine crashed" if code < 0 or code > 128 else ""
        problem = (EngineRunError, f"liggghts exited with code {code}{_signal_name(code)}{crash}: {first}")
    elif errors:
        problem = (EngineRunError, f"liggghts printed an error: {errors[0]}")
    elif END_SENTINEL not in screen:
        problem = (EngineRunError, "the deck did not run to its end (no end sentinel printed)")
    else:
        problem = _output_problem(folder, params, stdout_log.mesh_triangles if stdout_log else {}, accept)
    loop_time = stdout_log.loop_time_s if stdout_log else 0.0
    if problem is not None:
        kind, message = problem
        _write_json(
            folder / FAILED,
            {
                "hash": digest,
                "failure": kind.__name__,
                "message": message,
                "exit_code": code,
                "error_line": errors[0] if errors else None,
                "wall_time_s": wall,
                "log_tail": _tail(folder / STDOUT),
                "finished": time.time(),
            },
        )
        raise kind(f"run {folder.name} failed: {message} (see {folder / FAILED})", str(folder))
    _write_json(
        folder / DONE,
        {
            "hash": digest,
            "exit_code": code,
            "wall_time_s": wall,
            "engine_loop_time_s": loop_time,
            "engine": {
                "np": profile.np,
                "binary": profile.resolve_binary(),
                "version": params.get("engine_version"),
                "host": socket.gethostname(),
                "network": profile.network(),
            },
            "warnings": (stdout_log.warnings if stdout_log else [])[:20],
            "outputs": {name: (folder / name).stat().st_size for name in params.get("outputs", [])},
            "finished": time.time(),
        },
    )
    return RunOutcome(folder, digest, "done", wall_time_s=wall, engine_loop_time_s=loop_time)


def _output_problem(
    folder: Path, params: dict[str, Any], mesh_seen: Mapping[str, int], accept: AcceptHook | None
) -> tuple[type[EngineError], str] | None:
    """Of a run that ended cleanly: every expected output non-empty, every mesh read whole, and
    (parse before done) the outputs readable by the kind; else what is wrong."""
    for name in params.get("outputs", []):
        path = folder / name
        if not path.is_file() or path.stat().st_size == 0:
            return EngineOutputError, f"expected output {name} is missing or empty"
    for mesh_id, expected in params.get("mesh_triangles", {}).items():
        if mesh_seen.get(mesh_id) != expected:
            return EngineOutputError, (
                f"mesh {mesh_id}: engine read {mesh_seen.get(mesh_id, 0)} "
                f"triangles, {expected} were written (truncated mesh file?)"
            )
    if accept is not None:
        try:
            accept(folder)
        except Exception as exc:  # noqa: BLE001 - any parse failure means the outputs are not a result
            first = str(exc).splitlines()[0] if str(exc) else ""
            return EngineOutputError, f"the outputs cannot be parsed ({exc.__class__.__name__}: {first})"
    return None


def run_status(folder: Path) -> str:
    """done | failed | running | interrupted | pending, from the folder alone.

    A running.json left by a client killed with SIGKILL (or a crashed host) is "interrupted"
    once its process is gone and nobody holds the folder's lock (checked on this host; a run
    of another host is taken at its word)."""
    if read_done(folder) is not None:
        return "done"
    if (folder / FAILED).exists():
        return "failed"
    if (folder / RUNNING).exists():
        holder = _read_json(folder / RUNNING)
        if holder.get("host") not in (None, socket.gethostname()):
            return "running"
        return "running" if _pid_alive(holder.get("pid")) and _lock_is_held(folder) else "interrupted"
    return "pending"
