"""The generic design machinery (`run_design`) with the real engine on the tiny probe deck:
a 2x2 factorial over sphere diameter and density runs in parallel, every run's wall force equals
the weight of its spheres (force balance, 1 %), a second call is served from the cache, and the
response surface of the table recovers the physics."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from bionic import doe, rsm
from bionic.engine.executors import LocalExecutor
from bionic.engine.profile import EngineProfile
from bionic.engine.runner import Runner
from bionic.kinds.probe import ProbeKind, probe_spec
from bionic.workflows import doe as doe_flow

pytestmark = pytest.mark.engine


def test_run_design_parallel_cached_and_physical(engine: EngineProfile, workspace: Path) -> None:
    factors = [doe.Factor("diameter_m", 0.0016, 0.0024), doe.Factor("density", 800.0, 1600.0)]
    table = doe.design_table(factors, "full-factorial", levels=2, center_points=0)

    class ProbeDesign(ProbeKind):
        """The probe deck with a design row's diameter and density (the row is the 'study')."""

        def spec(self, row, seed=0):
            return probe_spec(spheres=2, steps=6000, diameter_m=float(row["diameter_m"]), density=float(row["density"]))

    table = table.assign(seed=0)
    runner = Runner(workspace, "probe-design", engine, LocalExecutor(engine, workers=2, progress=False))
    first = doe_flow.run_design(runner, table, ProbeDesign(), lambda row: row, label="probe design")
    assert list(first["status"]) == ["done"] * 4
    np.testing.assert_allclose(first["wall_force_N"], first["weight_N"], rtol=0.01)
    again = doe_flow.run_design(runner, table, ProbeDesign(), lambda row: row, label="probe design")
    assert list(again["status"]) == ["cached"] * 4
    pd.testing.assert_series_equal(first["wall_force_N"], again["wall_force_N"])
    # weight = 2 rho pi/6 d^3 g is linear in density: a 2FI fit in (d^3, rho) is exact up to noise
    data = first.assign(d3=first["diameter_m"] ** 3)
    surface = rsm.fit_response_surface(data.assign(y=data["wall_force_N"]), ["d3", "density"], "y", "linear")
    slope_rho = surface.coefficients_natural["density"]
    mean_d3 = float(data["d3"].mean())
    assert slope_rho == pytest.approx(2 * math.pi / 6 * mean_d3 * 9.81, rel=0.05)
