"""The pushed stalk (run kind sliding_pushed) with the real engine: a 12 mm stalk, one stroke,
quick profile; the smooth plate with locked spheres, with free spheres of low rolling friction
and with the servo load plate, and the paper's optimum D 2.975 / S 1.0 (four small runs, two at
once).  Nothing here is prescribed: the slip, the stalk's speed, the fork's force and the plate's
reaction are what the free body does.  Each test states its tolerance."""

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
]
#: rolling resistance far below the sliding friction (0.3153)
LOW_ROLLING = 0.05
CASES = {
    "smooth": ["plate.kind=smooth"],
    "bumped": ["plate.kind=bumped"],
    "free": [
        "plate.kind=smooth",
        "sliding.sphere_rotation=free",
        f"materials.stalk_steel_rolling_friction={LOW_ROLLING}",
    ],
    "servo": ["plate.kind=smooth", "sliding.load_mode=servo"],
}


@pytest.fixture(scope="module")
def pushed_runs(shared_runs, engine) -> dict[str, dict[str, float]]:
    kind = registry.get("sliding_pushed")
    workspace = shared_runs
    folders = {
        name: prepare_run(
            kind.spec(load_study(None, profile="quick", overrides=[*SMALL, *extra])), workspace, "pushed", engine
        )
        for name, extra in CASES.items()
    }
    raise_for_failures(LocalExecutor(engine, workers=2, timeout_s=900, progress=False).run(list(folders.values())))
    return {name: kind.read(folder) for name, folder in folders.items()}


def test_a_pushed_stalk_slides_on_the_smooth_plate_with_coulomb_friction(pushed_runs) -> None:
    """Locked spheres on the smooth plate: the fork's mean force along its motion is
    mu (load + weight) within 2 % (steady window, time average), and the stalk slides as a body:
    it keeps up with the fork (speed ratio within 2 % of 1), its contacts slip at the body's speed
    (force-weighted slip ratio within 2 % of the measured speed ratio), none rolls (< 5 % of the
    force)."""
    m = pushed_runs["smooth"]
    supported = m["load_N"] + m["stalk_weight_N"]
    assert m["pusher_force_mean_N"] == pytest.approx(m["sliding_friction"] * supported, rel=0.02)
    assert m["friction_coefficient"] == pytest.approx(m["sliding_friction"], rel=0.02)
    assert m["stalk_speed_ratio"] == pytest.approx(1.0, abs=0.02)
    assert m["slip_ratio"] == pytest.approx(m["stalk_speed_ratio"], rel=0.02)
    assert m["rolling_fraction"] < 0.05
    assert m["airborne_fraction"] == 0.0


def test_the_plate_carries_load_plus_weight(pushed_runs) -> None:
    """Force balance (time averages over the steady window): the plate's normal reaction equals
    load + weight + the fork's vertical force within 1 % on the smooth plate and 3 % on the bumps
    (the stalk rides over them: the centre of mass moves up and down); with the servo load plate,
    the plate's own measured force + weight equals the reaction within 2 %."""
    for name, tolerance in (("smooth", 0.01), ("bumped", 0.03)):
        m = pushed_runs[name]
        supported = m["load_N"] + m["stalk_weight_N"] + m["pusher_vertical_force_mean_N"]
        assert m["normal_force_total_mean_N"] == pytest.approx(supported, rel=tolerance), name
    servo = pushed_runs["servo"]
    assert servo["normal_force_total_mean_N"] == pytest.approx(
        servo["load_plate_force_mean_N"] + servo["stalk_weight_N"], rel=0.02
    )
    assert servo["load_plate_force_mean_N"] == pytest.approx(servo["load_N"], rel=0.02)


def test_free_spheres_with_low_rolling_resistance_roll_instead_of_slipping(pushed_runs) -> None:
    """Free sphere rotation, rolling friction 0.05 << sliding friction 0.3153: the contacts roll
    (slip ratio below 0.2, more than 80 % of the contact force on non-slipping contacts of the
    moving stalk) and the fork's force drops from mu (load + weight) to the rolling resistance
    mu_r (load + weight) (friction coefficient = mu_r within 10 %)."""
    m = pushed_runs["free"]
    assert m["stalk_speed_ratio"] == pytest.approx(1.0, abs=0.05)
    assert m["slip_ratio"] < 0.2
    assert m["rolling_fraction"] > 0.8
    assert m["friction_coefficient"] == pytest.approx(LOW_ROLLING, rel=0.10)


def test_on_the_bumps_the_stalk_is_pushed_over_them_and_the_slip_is_measured(pushed_runs) -> None:
    """The paper's optimum: the fork keeps the stalk moving (speed ratio within 10 % of 1), its
    force averages above the smooth plate's Coulomb force (the bump slopes add apparent friction;
    within 0.9 - 1.5 x mu (load + weight)), and the Archard wear is the emergent slip's: the ratio of
    the contacts' wear to the same contacts at the stroke speed is the slip ratio (within 1e-9)."""
    m = pushed_runs["bumped"]
    supported = m["load_N"] + m["stalk_weight_N"]
    assert m["stalk_speed_ratio"] == pytest.approx(1.0, abs=0.10)
    assert 0.9 * m["sliding_friction"] * supported < m["pusher_force_mean_N"] < 1.5 * m["sliding_friction"] * supported
    assert m["archard_volume_m3"] / m["archard_prescribed_slip_volume_m3"] == pytest.approx(m["slip_ratio"], rel=1e-9)
    assert m["n_bumps"] > 0 and m["contact_patches_mean"] > 1
