"""Third-body grit (run kind sliding_grit) with the real engine: a 12 mm stalk, one stroke, quick
profile, on the smooth plate and on the paper's optimum D 2.975 / S 1.0 (two small runs at once,
~20-40 s of engine time on 2 cores).  Each test states its tolerance."""

from __future__ import annotations

import pytest

from bionic.engine.executors import LocalExecutor, raise_for_failures
from bionic.engine.run import prepare_run
from bionic.kinds import registry
from bionic.study import load_study

pytestmark = pytest.mark.engine

SMALL = [
    "sliding.stalk_length_mm=12",
    "sliding.strokes=1",
    "sliding.transient_mm=0.5",
    "plate.bump_diameter_mm=2.975",
    "plate.bump_spacing_mm=1.0",
    "wear.grit_coverage=0.04",
]


@pytest.fixture(scope="module")
def grit_runs(shared_runs, engine):
    kind = registry.get("sliding_grit")
    workspace = shared_runs
    folders = [
        prepare_run(
            kind.spec(load_study(None, profile="quick", overrides=[f"plate.kind={p}", *SMALL])),
            workspace,
            "grit",
            engine,
        )
        for p in ("smooth", "bumped")
    ]
    raise_for_failures(LocalExecutor(engine, workers=2, timeout_s=900, progress=False).run(folders))
    return [kind.read(f) for f in folders]


def test_on_the_smooth_plate_the_grains_carry_the_stalk_and_abrade(grit_runs) -> None:
    """Smooth plate: the grains carry load + weight (within 5 %, time average over the steady
    window), the stalk itself does not touch the steel (< 2 % of the load on the flat), the grains
    move over the steel (transit work > 0) mostly rolling (slip work < 30 % of transit work), so
    the three-body volume is positive and the stalk's own Archard volume nearly zero."""
    smooth, _ = grit_runs
    load = smooth["load_N"] + smooth["stalk_weight_N"]
    assert smooth["grit_load_mean_N"] == pytest.approx(load, rel=0.05)
    assert smooth["grit_steel_force_mean_N"] == pytest.approx(load, rel=0.05)
    assert smooth["normal_force_flat_mean_N"] < 0.02 * load
    assert smooth["grit_transit_work_N_m"] > 0
    assert smooth["grit_slip_work_N_m"] < 0.3 * smooth["grit_transit_work_N_m"]
    assert smooth["wear_third_body_mass_loss_mg"] > 0


def test_the_valleys_of_the_bumped_plate_trap_the_grit(grit_runs) -> None:
    """Bumped plate: the stalk rides the bump tops (load + weight on the bumps within 5 %), no
    grain in the valleys is pressed by it (grain load < 1 % of the load, no grain engaged), so the
    wear is the two-body Archard wear alone."""
    _, bumped = grit_runs
    load = bumped["load_N"] + bumped["stalk_weight_N"]
    assert bumped["normal_force_bumps_mean_N"] == pytest.approx(load, rel=0.05)
    assert bumped["grit_load_mean_N"] < 0.01 * load
    assert bumped["grit_engaged_fraction"] == 0.0
    assert bumped["wear_third_body_mass_loss_mg"] == pytest.approx(0.0, abs=1e-6 * bumped["archard_mass_loss_mg"])
    assert bumped["wear_grit_total_mass_loss_mg"] == pytest.approx(bumped["archard_mass_loss_mg"], rel=1e-6)
