"""Sliding with the real engine: load modes, free rotation, discretisation, the two bump
representations and in-deck Archard.  Small cases (short stalks, one or two strokes); each test
states its tolerance.  Engine time: about 75 s on a 2-core machine (load ~1.5)."""

from __future__ import annotations

from pathlib import Path

import pytest

from bionic.engine.executors import LocalExecutor, raise_for_failures
from bionic.engine.run import prepare_run
from bionic.kinds.sliding import read_sliding_metrics, sliding_spec
from bionic.study import load_study

pytestmark = pytest.mark.engine


def quick(*overrides: str):
    return load_study(None, profile="quick", overrides=list(overrides))


def run_all(studies, workspace: Path, engine) -> list[dict[str, float]]:
    executor = LocalExecutor(engine, workers=2, timeout_s=900, progress=False)
    folders = [prepare_run(sliding_spec(s), workspace, s.name, engine) for s in studies]
    raise_for_failures(executor.run(folders))
    return [read_sliding_metrics(f) for f in folders]


SHORT = ("sliding.stalk_length_mm=12", "sliding.strokes=1")
#: a plate just large enough for the short stalk's stroke: the five bumps it rides (of the 25 within
#: reach on the full plate, 7 touched) and their flat surround, so the mesh has ~1/4 of the triangles;
#: a mesh run's step costs in proportion to them (docs/sliding.md)
SMALL_PLATE = ("plate.length_mm=16", "plate.width_mm=10")


def test_servo_load_plate_and_displacement_control(workspace: Path, engine) -> None:
    """A force-controlled servo plate gives load + weight on the smooth plate within 2 %; frozen
    after settling (displacement control), on bumps the stalk is squeezed over the crests and
    free in the valleys: the mean normal force is far from the load (more than 50 % off - what
    a constant load cannot give)."""
    servo, frozen = run_all(
        [
            quick("plate.kind=smooth", "sliding.load_mode=servo", *SHORT),
            quick("plate.kind=bumped", "sliding.load_mode=displacement", *SHORT),
        ],
        workspace,
        engine,
    )
    assert servo["normal_force_total_mean_N"] == pytest.approx(servo["load_N"] + servo["stalk_weight_N"], rel=0.02)
    assert servo["load_plate_force_mean_N"] == pytest.approx(servo["load_N"], rel=0.02)
    assert servo["friction_coefficient"] == pytest.approx(servo["sliding_friction"], rel=0.05)
    assert abs(frozen["normal_force_total_mean_N"] / frozen["load_N"] - 1.0) > 0.5
    assert frozen["normal_force_std_N"] > frozen["load_N"]


def test_free_rotation_rolls_with_the_rolling_friction(workspace: Path, engine) -> None:
    """Hook `sliding.sphere_rotation: free`: the spheres roll, the resistance falls from the
    sliding friction (0.3153) to about the rolling friction (0.21, within 10 %), and with no
    slip there is almost no Archard wear (below 5 % of K W s / H)."""
    (free,) = run_all([quick("plate.kind=smooth", "sliding.sphere_rotation=free", *SHORT)], workspace, engine)
    assert free["normal_force_total_mean_N"] == pytest.approx(free["load_N"] + free["stalk_weight_N"], rel=0.02)
    assert free["friction_coefficient"] == pytest.approx(free["rolling_friction"], rel=0.10)
    assert free["archard_volume_m3"] < 0.05 * free["archard_expected_m3"]


def test_halving_the_slice_spacing_changes_the_headline_metrics_by_at_most_5_percent(workspace: Path, engine) -> None:
    """Washboard check: the same stalk (k_n a and k_t a kept, so EI, EA, GA are the same) at
    0.5 and 0.25 mm slice spacing on D 3 / S 1 bumps, one stroke.  Discretisation-independent
    headline metrics within 5 % (measured: at most 0.8 % with one stroke, 0.4 % with two); the
    vibration frequency within a tenth of a periodogram bin (measured 0.43 Hz of a 67 Hz bin; one
    stroke's bin is wide, so the peak sits 8 % below the 100 Hz bump passing that two strokes
    resolve: the check is that both discretisations see the same peak, not where it is)."""
    base, fine = run_all(
        [
            quick(
                "plate.kind=bumped", "sliding.stalk_length_mm=20", "sliding.strokes=1", f"sliding.slice_spacing_mm={a}"
            )
            for a in (0.5, 0.25)
        ],
        workspace,
        engine,
    )
    assert fine["stalk_atoms"] == 2 * base["stalk_atoms"]
    for key in (
        "normal_force_total_mean_N",
        "friction_coefficient",
        "archard_volume_m3",
        "mass_loss_mg",
        "contact_patches_mean",
        "normal_force_per_patch_mean_N",
        "contact_time_fraction",
        "vibration_amplitude_m",
    ):
        assert fine[key] == pytest.approx(base[key], rel=0.05), key
    resolution = 1.0 / base["steady_time_s"]
    assert abs(fine["vibration_frequency_Hz"] - base["vibration_frequency_Hz"]) <= 0.1 * resolution


def test_mesh_and_sphere_bumps_agree_and_in_deck_archard_matches_the_contacts(workspace: Path, engine) -> None:
    """The STL mesh path (default tessellation: 10 um chordal tolerance) against the exact
    fixed-sphere bumps (D 3 / S 1): mean total normal force within 2 %, force per contact patch,
    friction coefficient and Archard volume within 5 %.  The force per (stalk sphere, bump)
    contact is guarded within 20 % only: measured +11 % on the full plate, +12 % on this small one
    (the other four +0.4 / +1.3 / -0.6 / -0.1 %, 942 triangles, 29 s against 78 s for the full plate's
    4682), and no tessellation brings it within 5 % (the engine's facet contacts, docs/sliding.md
    "Do they agree?").  On the mesh, the
    in-deck Archard integral equals the per-contact post-processing within 2 %, and the
    engine's Finnie wear the Finnie formula applied to the contact samples within 10 %."""
    common = ("plate.kind=bumped", *SMALL_PLATE, *SHORT)
    spheres, mesh = run_all([quick(*common), quick(*common, "plate.representation=mesh")], workspace, engine)
    assert mesh["normal_force_total_mean_N"] == pytest.approx(spheres["normal_force_total_mean_N"], rel=0.02)
    assert mesh["normal_force_per_patch_mean_N"] == pytest.approx(spheres["normal_force_per_patch_mean_N"], rel=0.05)
    assert mesh["normal_force_per_contact_mean_N"] == pytest.approx(
        spheres["normal_force_per_contact_mean_N"], rel=0.20
    )
    assert mesh["friction_coefficient"] == pytest.approx(spheres["friction_coefficient"], rel=0.05)
    assert mesh["archard_volume_m3"] == pytest.approx(spheres["archard_volume_m3"], rel=0.05)
    assert mesh["archard_volume_deck_m3"] == pytest.approx(mesh["archard_volume_m3"], rel=0.02)
    # Finnie over the whole run: the engine's per-triangle wear vs the formula on the samples
    assert mesh["finnie_integral_engine_N_m"] == pytest.approx(mesh["finnie_integral_run_N_m"], rel=0.10)
