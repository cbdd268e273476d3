"""Launch settings that keep MPI off the network (the listening-socket proof with the real
engine is tests/integration/test_network.py)."""

from __future__ import annotations

import pytest

from bionic.engine.profile import MPI_INTERFACE_ENV, EngineProfile
from bionic.errors import StudyError


def test_single_host_runs_use_shared_memory_and_an_isolated_singleton(monkeypatch: pytest.MonkeyPatch) -> None:
    for key in ("OMPI_MCA_btl", "OMPI_MCA_ess_singleton_isolated", MPI_INTERFACE_ENV):
        monkeypatch.delenv(key, raising=False)
    env = EngineProfile.from_environment().environment()
    assert env["OMPI_MCA_btl"] == "self,vader" and env["OMPI_MCA_ess_singleton_isolated"] == "1"


def test_a_cluster_interface_is_chosen_by_the_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(MPI_INTERFACE_ENV, "10.0.0.0/8")
    monkeypatch.delenv("OMPI_MCA_btl", raising=False)
    profile = EngineProfile.from_environment(np=4)
    env = profile.environment()
    assert env["OMPI_MCA_btl_tcp_if_include"] == env["OMPI_MCA_oob_tcp_if_include"] == "10.0.0.0/8"
    assert "tcp" in env["OMPI_MCA_btl"] and "unshare" not in " ".join(profile.command("deck.lmp", "log"))
    assert profile.with_np(2).mpi_interface == "10.0.0.0/8"


@pytest.mark.parametrize("value", ["eth0; rm -rf /", "a" * 40, "$(id)"])
def test_an_interface_value_is_a_plain_name(monkeypatch: pytest.MonkeyPatch, value: str) -> None:
    monkeypatch.setenv(MPI_INTERFACE_ENV, value)
    with pytest.raises(StudyError, match=MPI_INTERFACE_ENV):
        EngineProfile.from_environment()
