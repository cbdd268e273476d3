"""MPI inside a run: `engine.np` launches mpirun; results do not depend on the process count
beyond round-off, and the process count is recorded in the run's provenance."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from bionic.engine.profile import EngineProfile
from bionic.engine.run import DONE, execute_folder, prepare_run
from bionic.kinds.probe import probe_spec
from bionic.outputs import read_log, read_table_file

pytestmark = pytest.mark.engine


def test_two_processes_give_the_serial_result(engine: EngineProfile, tmp_path: Path) -> None:
    spec = probe_spec(spheres=6, steps=6000)  # spheres on both sides of the 2-process domain split
    results = {}
    for np_ in (1, 2):
        profile = engine.with_np(np_)
        folder = prepare_run(spec, tmp_path / f"np{np_}", "m", profile)
        assert execute_folder(folder, profile).status == "done"
        assert json.loads((folder / DONE).read_text())["engine"]["np"] == np_
        grid = [line.split() for line in (folder / "stdout.txt").read_text().splitlines() if "processor grid" in line]
        assert len(grid) == 1 and int(grid[0][0]) * int(grid[0][2]) * int(grid[0][4]) == np_
        results[np_] = (read_table_file(folder / "force.txt"), read_log(folder / "stdout.txt").thermo[0])
    (force1, thermo1), (force2, thermo2) = results[1], results[2]
    np.testing.assert_allclose(force2["c_fz"], force1["c_fz"], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(thermo2["KinEng"], thermo1["KinEng"], rtol=1e-6, atol=1e-15)
