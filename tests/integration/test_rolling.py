"""A free stalk of rigid slices on an incline rolls and slides like a rigid cylinder (real engine).

Two 20 mm stalks (20 slices, 80 atoms, ~0.24 M steps, ~4 s of engine CPU each) on a steel plane
tilted 10 deg (tilted gravity): at mu = 0.5 (above tan(th)/3 = 0.059) the solid cylinder slice
(I = m r^2 / 2, set through fix rigid's infile) must roll without slip at g sin(th) / 1.5, at
mu = 0.03 slide at g (sin(th) - mu cos(th)).  Tolerance 0.5 % on the acceleration (measured:
-0.001 % and -0.0002 %, docs/round-stalk.md).  The springs' exact stable timestep is real for
rigid bodies too: at 0.95x it runs, at 1.1x the bonds fly apart.
"""

from __future__ import annotations

import math

import pytest

from bionic.engine.executors import LocalExecutor
from bionic.engine.run import prepare_run
from bionic.geometry.stalk import build_stalk
from bionic.kinds.bending import bending_spec, read_bending_metrics
from bionic.kinds.rolling import KIND, RollingSetup, rolling_spec
from bionic.study import load_study

pytestmark = pytest.mark.engine
RIGID = "stalk.representation=rigid_slices"


@pytest.fixture(scope="module")
def incline(engine, tmp_path_factory) -> dict[float, dict]:
    workspace = tmp_path_factory.mktemp("rolling")
    study = load_study(None, overrides=[RIGID])
    folders = {
        mu: prepare_run(rolling_spec(study, 0, RollingSetup(friction=mu)), workspace, "roll", engine)
        for mu in (0.5, 0.03)
    }
    outcomes = LocalExecutor(engine, workers=2, timeout_s=600, progress=False).run(list(folders.values()))
    assert all(o.ok for o in outcomes), [o.message for o in outcomes]
    return {mu: KIND.read(folder) for mu, folder in folders.items()}


def test_rigid_slices_roll_without_slip(incline):
    m = incline[0.5]
    assert m["regime"] == "rolling" and m["inertia_ratio"] == pytest.approx(0.5)
    assert m["acceleration_m_per_s2"] == pytest.approx(9.81 * math.sin(math.radians(10)) / 1.5, rel=5e-3)
    assert abs(m["slip_mean"]) < 1e-3


def test_rigid_slices_slide_below_the_critical_friction(incline):
    m = incline[0.03]
    th = math.radians(10)
    assert m["regime"] == "sliding"
    assert m["acceleration_m_per_s2"] == pytest.approx(9.81 * (math.sin(th) - 0.03 * math.cos(th)), rel=5e-3)
    assert m["slip_mean"] > 0.1  # the slices turn, but slower than rolling


def test_stable_timestep_limit_is_real_for_rigid_slices(engine, tmp_path):
    study = load_study(None, overrides=[RIGID, "bending.sample_length_mm=20", "bending.span_mm=15"])
    model = build_stalk(study.stalk, 0.02)
    exact = 2.0 / model.max_frequency_rad_per_s()
    assert model.stable_timestep_s() < exact
    executor = LocalExecutor(engine, workers=2, timeout_s=120, progress=False)
    folders = {}
    for factor in (0.95, 1.1):
        spec = bending_spec(study)
        spec.params.update(timestep_s=factor * exact, steps=20000, sample_every=100)
        folders[factor] = prepare_run(spec, tmp_path, "limit", engine)
    ok, blown = executor.run([folders[0.95], folders[1.1]])
    assert ok.ok, ok.message
    assert math.isfinite(read_bending_metrics(folders[0.95])["E_eq_Pa"])
    assert not blown.ok and "Bond atoms" in blown.message
