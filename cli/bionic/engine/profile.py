"""How to launch the engine: binary path, MPI launcher and process count, environment.

Kept apart from any run (ASE's "profile"). The binary, the launcher and the MPI network come
from the command line or the environment (BIONIC_LIGGGHTS, BIONIC_MPIRUN, BIONIC_MPI_INTERFACE),
never from a study file.

The engine stays off the network by default (docs/security.md).  Measured with Open MPI 4.1:
a plain run listens on 0.0.0.0 and [::] (the liggghts ranks' TCP transport, the singleton's
orted or mpirun's out-of-band channel, whose listener binds every interface whatever
`oob_tcp_if_include` says).  So: np = 1 runs as an *isolated* singleton (no orted, no TCP
transport: nothing listens); np > 1 uses shared memory between the ranks (btl self,vader) and
runs mpirun in a private network namespace holding only loopback (`unshare --net`, or with a
user namespace when not root).  For a real cluster set BIONIC_MPI_INTERFACE to the interface or
CIDR the ranks should use (e.g. eth0 or 10.0.0.0/8): TCP is then allowed on that network only.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from functools import lru_cache

from bionic.errors import EngineNotFound, StudyError

INSTALL_HINT = "install it with: apt-get install -y --no-install-recommends liggghts"
ROOT_MPI_ENV = {"OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1"}
#: Open MPI's session-directory root; each run gets its own (engine/run.py)
MPI_SESSION_DIR_ENV = "OMPI_MCA_orte_tmpdir_base"
#: the environment variable naming the network MPI may use (unset: none, single host)
MPI_INTERFACE_ENV = "BIONIC_MPI_INTERFACE"
_INTERFACE = re.compile(r"^[A-Za-z0-9_.:-]{1,32}(/[0-9]{1,3})?$")
#: single host: ranks talk over shared memory, a singleton starts no orted daemon
SINGLE_HOST_MPI_ENV = {
    "OMPI_MCA_btl": "self,vader",
    "OMPI_MCA_ess_singleton_isolated": "1",
    "OMPI_MCA_oob_tcp_if_include": "lo",
    "PMIX_MCA_ptl_tcp_if_include": "lo",
}
#: run inside `unshare --net`: bring the namespace's loopback up, then exec the launcher (a
#: constant program, argv passed through; no shell)
LOOPBACK_UP_EXEC = (
    "import fcntl, os, socket, struct, sys\n"
    "s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)\n"
    "flags = struct.unpack('16sH14s', fcntl.ioctl(s, 0x8913, struct.pack('16sH14s', b'lo', 0, b'')))[1]\n"
    "fcntl.ioctl(s, 0x8914, struct.pack('16sH14s', b'lo', flags | 1, b''))\n"
    "os.execvp(sys.argv[1], sys.argv[1:])\n"
)


#: after setpriv armed the parent-death signal: exec the engine only if the parent is still the client
#: whose pid is $1 (else it died before the signal was armed: exit 125, nothing runs)
ARMED_START = 'test "$PPID" = "$1" || exit 125; shift; exec "$@"'


@dataclass(frozen=True)
class EngineProfile:
    """A launch profile for LIGGGHTS."""

    binary: str = "liggghts"
    mpirun: str = "mpirun"
    np: int = 1
    unbuffered: bool = True
    env: tuple[tuple[str, str], ...] = field(default_factory=tuple)
    #: network interface or CIDR the MPI ranks may use; "" = single host, off the network
    mpi_interface: str = ""

    def __post_init__(self) -> None:
        if self.mpi_interface and not _INTERFACE.match(self.mpi_interface):
            raise StudyError(
                f"{MPI_INTERFACE_ENV}={self.mpi_interface[:40]!r}: an interface name or CIDR (e.g. eth0 or 10.0.0.0/8)"
            )

    @classmethod
    def from_environment(cls, np: int = 1, binary: str | None = None, mpirun: str | None = None) -> EngineProfile:
        """Profile from explicit values, else BIONIC_LIGGGHTS / BIONIC_MPIRUN /
        BIONIC_MPI_INTERFACE, else PATH and no network."""
        return cls(
            binary=binary or os.environ.get("BIONIC_LIGGGHTS", "liggghts"),
            mpirun=mpirun or os.environ.get("BIONIC_MPIRUN", "mpirun"),
            np=np,
            mpi_interface=os.environ.get(MPI_INTERFACE_ENV, ""),
        )

    def with_np(self, np: int) -> EngineProfile:
        return EngineProfile(self.binary, self.mpirun, np, self.unbuffered, self.env, self.mpi_interface)

    def resolve_binary(self) -> str:
        """Absolute path of the engine binary, or EngineNotFound with how to install it."""
        found = shutil.which(self.binary)
        if not found:
            raise EngineNotFound(
                f"LIGGGHTS binary '{self.binary}' not found on PATH; {INSTALL_HINT} "
                f"or set BIONIC_LIGGGHTS=/path/to/liggghts"
            )
        return found

    def resolve_mpirun(self) -> str:
        found = shutil.which(self.mpirun)
        if not found:
            raise EngineNotFound(
                f"MPI launcher '{self.mpirun}' not found (needed for engine.np > 1); "
                f"install it with: apt-get install -y --no-install-recommends openmpi-bin"
            )
        return found

    def environment(self) -> dict[str, str]:
        """Process environment of a run: the caller's, root-safe for OpenMPI, plus the profile's."""
        env = dict(os.environ)
        env.update(ROOT_MPI_ENV)
        env.setdefault("OMPI_MCA_btl_vader_single_copy_mechanism", "none")
        for key, value in self.mpi_environment().items():
            env.setdefault(key, value)  # an explicit OMPI_MCA_* of the caller is a deliberate choice
        env.update(dict(self.env))
        return env

    def mpi_environment(self) -> dict[str, str]:
        """Open MPI settings: off the network (default) or TCP on the chosen interface only."""
        if not self.mpi_interface:
            return dict(SINGLE_HOST_MPI_ENV)
        return {
            "OMPI_MCA_btl": "self,vader,tcp",
            "OMPI_MCA_btl_tcp_if_include": self.mpi_interface,
            "OMPI_MCA_oob_tcp_if_include": self.mpi_interface,
            "PMIX_MCA_ptl_tcp_if_include": self.mpi_interface,
        }

    def network(self) -> str:
        """How the run reaches the network: none (singleton), isolated namespace, or an interface."""
        if self.mpi_interface:
            return f"interface {self.mpi_interface}"
        if self.np == 1:
            return "none (isolated singleton)"
        return (
            "none (private network namespace)"
            if _netns_prefix()
            else "loopback advertised; mpirun's out-of-band listener on all interfaces (no network namespace here)"
        )

    def command(self, deck: str, log: str) -> list[str]:
        """argv of one run (never a shell string); stdout is redirected by the caller, so the
        engine runs unbuffered (`stdbuf -o0`) to keep error lines that the log file misses."""
        argv = [self.resolve_binary(), "-in", deck, "-log", log, "-nocite"]
        if self.unbuffered and shutil.which("stdbuf"):
            argv = [shutil.which("stdbuf") or "stdbuf", "-o0", "-e0", *argv]
        if self.np > 1:
            argv = [self.resolve_mpirun(), "-np", str(self.np), "--oversubscribe", *argv]
            if not self.mpi_interface:
                argv = [*_netns_prefix(), *argv]
        setpriv, sh = shutil.which("setpriv"), shutil.which("sh")
        if setpriv and sh:
            # The engine gets SIGKILL when the client dies, even by SIGKILL, so a killed study
            # never leaves an orphan engine writing into a run folder.  A client killed between
            # the fork and setpriv's prctl would not be seen (the signal is armed for the parent
            # alive at that moment: seen once in CI, a study killed as it started its next run), so
            # once armed, the engine starts only if its parent is still this client.  The script is
            # a constant; the client's pid and the argv are its arguments, never parsed as shell.
            client = str(os.getpid())
            argv = [setpriv, "--pdeathsig", "KILL", "--", sh, "-c", ARMED_START, "bionic-engine", client, *argv]
        return argv

    def version(self) -> str:
        """Engine version string, e.g. 'LIGGGHTS-PUBLIC 3.8.0' (part of every run's identity)."""
        path = self.resolve_binary()
        return _probe(path, os.path.getmtime(path))[0]

    def styles(self) -> dict[str, set[str]]:
        """Compiled styles by category ('Fix styles' -> {'wall/gran', ...})."""
        path = self.resolve_binary()
        return _probe(path, os.path.getmtime(path))[1]

    def describe(self) -> dict[str, object]:
        """Provenance recorded in each run: what ran it."""
        return {
            "binary": self.resolve_binary(),
            "version": self.version(),
            "np": self.np,
            "mpirun": self.resolve_mpirun() if self.np > 1 else None,
            "network": self.network(),
        }


@lru_cache(maxsize=1)
def _netns_prefix() -> tuple[str, ...]:
    """argv prefix that runs a command in a private network namespace with loopback up, or ()
    when this machine does not allow it (no unshare, no privilege, no user namespaces)."""
    unshare = shutil.which("unshare")
    if not unshare:
        return ()
    flags = ["--net"] if os.geteuid() == 0 else ["--user", "--map-root-user", "--net"]
    prefix = (unshare, *flags, "--", sys.executable, "-I", "-S", "-c", LOOPBACK_UP_EXEC)
    try:
        proc = subprocess.run([*prefix, "true"], capture_output=True, timeout=20, stdin=subprocess.DEVNULL)
    except (OSError, subprocess.TimeoutExpired):
        return ()
    return prefix if proc.returncode == 0 else ()


#: `liggghts -h` is run again this many times when its output holds no version: seen once in CI's
#: engine tier (two `bionic bend` started 0.3 s apart on a loaded machine), not reproduced in 180
#: concurrent probes under load; a real non-LIGGGHTS binary fails every attempt the same way
PROBE_ATTEMPTS = 3


def _help_text(path: str) -> tuple[int, str]:
    """Exit code and output of `liggghts -h`, run in a scratch folder (the engine writes
    log.liggghts into its working folder, Open MPI its session directory) as an isolated singleton."""
    try:
        with tempfile.TemporaryDirectory(prefix="bionic-probe-") as scratch:
            proc = subprocess.run(
                [path, "-h"],
                capture_output=True,
                text=True,
                timeout=60,
                cwd=scratch,
                env={**os.environ, **ROOT_MPI_ENV, **SINGLE_HOST_MPI_ENV, MPI_SESSION_DIR_ENV: scratch},
                stdin=subprocess.DEVNULL,
            )
    except (OSError, subprocess.TimeoutExpired) as exc:
        raise EngineNotFound(f"LIGGGHTS binary '{path}' cannot be run: {exc}") from None
    return proc.returncode, proc.stdout + proc.stderr


@lru_cache(maxsize=8)
def _probe(path: str, mtime: float) -> tuple[str, dict[str, set[str]]]:
    """The version and the style lists of `liggghts -h`, once per binary (cached on path + mtime);
    a run whose output holds no version is tried again (PROBE_ATTEMPTS), then refused with its
    exit code and the start of its output."""
    for attempt in range(PROBE_ATTEMPTS):
        code, text = _help_text(path)
        match = re.search(r"Version ([^,)]+)", text)
        if match:
            break
        if attempt + 1 < PROBE_ATTEMPTS:
            time.sleep(0.5 * (attempt + 1))
    else:
        start = " ".join(text.split())[:160] or "nothing"
        raise EngineNotFound(
            f"'{path}' does not look like LIGGGHTS (no version in `-h` output; exit code {code}, printed: {start})"
        )
    styles: dict[str, set[str]] = {}
    current: str | None = None
    for line in text.splitlines():
        head = re.match(r"^\* (.+?):?$", line.strip())
        if head:
            current = head.group(1)
            styles[current] = set()
        elif current and line.strip() and not line.startswith("Command"):
            styles[current].update(line.split())
    return match.group(1).strip(), styles
