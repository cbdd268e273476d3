"""The engine stays off the network: while a real run goes (np = 1 singleton, np = 2 under
mpirun), none of its processes listens on anything but loopback.

Listening sockets are read per process from /proc/<pid>/net/tcp{,6} (the process's own
network namespace) and matched to the process's socket inodes; a socket in a private namespace
whose only interface is loopback is reachable through loopback only, so it counts as loopback
(psutil would not even see it: it reads the caller's namespace)."""

from __future__ import annotations

import json
import os
import threading
import time
from pathlib import Path

import psutil
import pytest

from bionic.engine.profile import EngineProfile
from bionic.engine.run import execute_folder, prepare_run
from bionic.kinds.probe import probe_spec

pytestmark = pytest.mark.engine
LISTEN = "0A"


def _inodes(pid: int) -> set[str]:
    found = set()
    for fd in os.listdir(f"/proc/{pid}/fd"):
        try:
            target = os.readlink(f"/proc/{pid}/fd/{fd}")
        except OSError:
            continue
        if target.startswith("socket:["):
            found.add(target[8:-1])
    return found


def _address(hex_addr: str) -> str:
    host = hex_addr.split(":")[0]
    if len(host) == 8:
        return ".".join(str(int(host[i : i + 2], 16)) for i in (6, 4, 2, 0))
    words = [host[i : i + 8] for i in range(0, 32, 8)]
    groups = "".join("".join(w[j : j + 2] for j in (6, 4, 2, 0)) for w in words)
    return ":".join(groups[i : i + 4] for i in range(0, 32, 4))


def _loopback(address: str) -> bool:
    return address.startswith("127.") or address == "0000:0000:0000:0000:0000:0000:0000:0001"


def listeners(pid: int) -> list[dict[str, object]]:
    """Listening TCP sockets of one process, in its own network namespace."""
    mine = _inodes(pid)
    interfaces = {line.split(":")[0].strip() for line in Path(f"/proc/{pid}/net/dev").read_text().splitlines()[2:]}
    out = []
    for table in ("tcp", "tcp6"):
        for line in Path(f"/proc/{pid}/net/{table}").read_text().splitlines()[1:]:
            fields = line.split()
            if fields[3] == LISTEN and fields[9] in mine:
                address = _address(fields[1])
                out.append(
                    {
                        "address": address,
                        "interfaces": sorted(interfaces),
                        "exposed": not _loopback(address) and bool(interfaces - {"lo"}),
                    }
                )
    return out


def _watch(profile: EngineProfile, folder: Path) -> tuple[dict[tuple[str, str], bool], set[str]]:
    """Run the folder in a thread; poll its process tree until it ends."""
    runner = threading.Thread(target=execute_folder, args=(folder, profile, 600), kwargs={"force": True})
    runner.start()
    me, seen, names = psutil.Process(), {}, set()
    while runner.is_alive():
        for child in me.children(recursive=True):
            try:
                names.add(child.name())
                for sock in listeners(child.pid):
                    seen[(child.name(), str(sock["address"]))] = bool(sock["exposed"])
            except (OSError, psutil.Error):
                continue  # the process ended while being read
        time.sleep(0.02)
    runner.join()
    return seen, names


@pytest.mark.parametrize("np_", [1, 2])
def test_a_run_listens_on_loopback_only(engine: EngineProfile, tmp_path: Path, np_: int) -> None:
    profile = engine.with_np(np_)
    folder = prepare_run(probe_spec(steps=30000), tmp_path, "net", profile)
    seen, names = _watch(profile, folder)
    assert "liggghts" in names  # the poll did see the engine running
    exposed = sorted(key for key, bad in seen.items() if bad)
    assert exposed == [], f"listening beyond loopback: {exposed} ({profile.network()})"
    assert json.loads((folder / "done.json").read_text())["engine"]["network"].startswith("none")


def test_the_version_probe_leaves_nothing_in_the_callers_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from bionic.engine import profile as profile_module

    monkeypatch.chdir(tmp_path)
    profile_module._probe.cache_clear()
    assert EngineProfile.from_environment().version().startswith("LIGGGHTS")
    assert list(tmp_path.iterdir()) == []
