"""Dask executor with the real engine: a real scheduler and two workers on loopback run the same
folders as the local pool and give the same results; a LocalCluster listens on loopback only."""

from __future__ import annotations

import socket
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest

from bionic.commands.envelope import flatten
from bionic.engine.dask_executor import DaskExecutor
from bionic.engine.executors import LocalExecutor
from bionic.engine.profile import EngineProfile
from bionic.engine.run import prepare_run
from bionic.kinds.probe import probe_spec
from bionic.outputs import read_table_file

pytestmark = pytest.mark.engine


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def _listening_ips(process: psutil.Process) -> set[str]:
    ips = set()
    for proc in [process, *process.children(recursive=True)]:
        try:
            ips |= {c.laddr.ip for c in proc.net_connections(kind="tcp") if c.status == psutil.CONN_LISTEN}
        except psutil.NoSuchProcess:
            continue
    return ips


@pytest.fixture
def dask_cluster(tmp_path: Path):
    """`dask scheduler` + two `dask worker` processes, all bound to 127.0.0.1."""
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    dask = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
    scheduler = subprocess.Popen(
        [*dask, "--host", "127.0.0.1", "--port", str(port), "--dashboard-address", "127.0.0.1:0"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    workers = [
        subprocess.Popen(
            [
                sys.executable,
                "-m",
                "distributed.cli.dask_worker",
                address,
                "--nthreads",
                "1",
                "--host",
                "127.0.0.1",
                "--no-dashboard",
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        for _ in range(2)
    ]
    from dask.distributed import Client

    deadline = time.time() + 60
    while True:
        try:
            with Client(address, timeout="5s") as client:
                if len(client.scheduler_info()["workers"]) == 2:
                    break
        except OSError:
            pass
        if time.time() > deadline:
            raise RuntimeError("dask scheduler/workers did not start")
        time.sleep(0.5)
    yield address, scheduler
    for proc in [*workers, scheduler]:
        proc.terminate()
    for proc in [*workers, scheduler]:
        proc.wait(timeout=30)


def _batch(workspace: Path, engine: EngineProfile) -> list[Path]:
    return [prepare_run(probe_spec(steps=4000, seed_offset=i * 2e-4), workspace, "d", engine) for i in range(4)]


def test_scheduler_and_two_workers_give_the_local_results(engine: EngineProfile, tmp_path: Path, dask_cluster) -> None:
    address, scheduler = dask_cluster
    assert _listening_ips(psutil.Process(scheduler.pid)) <= {"127.0.0.1"}
    local = _batch(tmp_path / "local", engine)
    remote = _batch(tmp_path / "dask", engine)
    assert [o.status for o in LocalExecutor(engine, workers=2, progress=False).run(local)] == ["done"] * 4
    outcomes = DaskExecutor(engine, scheduler=address, progress=False).run(remote)
    assert [o.status for o in outcomes] == ["done"] * 4
    for a, b in zip(local, remote):
        assert a.name == b.name  # same identity
        assert read_table_file(a / "force.txt").equals(read_table_file(b / "force.txt"))
    again = DaskExecutor(engine, scheduler=address, progress=False).run(remote)
    assert [o.status for o in again] == ["cached"] * 4


#: the smallest design the doe command runs (2 x 2 + the smooth baseline) on the shortest runs that
#: still have a steady window: the test compares two executors, not the physics
TINY_DOE = [
    "--profile",
    "quick",
    "--set",
    "design.kind=full-factorial",
    "--set",
    "design.levels=2",
    "--set",
    "design.center_points=0",
    "--set",
    "sliding.strokes=1",
    "--set",
    "sliding.stroke_mm=2",
    "--set",
    "sliding.stalk_length_mm=8",
    "--json",
]


def test_a_design_through_dask_gives_the_local_results_csv(
    tmp_path: Path, dask_cluster, capsys: pytest.CaptureFixture[str]
) -> None:
    """`bionic --executor dask --scheduler ... doe` and the local pool write the same results.csv."""
    import json

    import pandas as pd

    from bionic.app import main

    address, _ = dask_cluster
    tables = {}
    for name, prefix in (("local", []), ("dask", ["--executor", "dask", "--scheduler", address])):
        code = main([*prefix, "doe", *TINY_DOE, "--workspace", str(tmp_path / name), "--workers", "2"])
        out, err = capsys.readouterr()
        assert code == 0, err
        tables[name] = pd.read_csv(flatten(json.loads(out))["files"]["results"])
    local, remote = tables["local"], tables["dask"]
    assert len(local) == 5  # 2x2 factorial + the smooth baseline
    assert [Path(p).name for p in local["run_folder"]] == [Path(p).name for p in remote["run_folder"]]
    pd.testing.assert_frame_equal(local.drop(columns="run_folder"), remote.drop(columns="run_folder"))


def test_local_cluster_listens_on_loopback_only(engine: EngineProfile) -> None:
    executor = DaskExecutor(engine, workers=1, progress=False)
    client, cluster = executor._client()
    try:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        assert "127.0.0.1" in cluster.dashboard_link
        assert _listening_ips(psutil.Process()) <= {"127.0.0.1"}
    finally:
        client.close()
        cluster.close()


def test_scheduler_address_is_validated(engine: EngineProfile) -> None:
    from bionic.errors import StudyError

    with pytest.raises(StudyError, match="expected tcp://HOST:PORT"):
        DaskExecutor(engine, scheduler="http://evil", progress=False)._client()
