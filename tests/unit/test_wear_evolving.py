"""Wear that changes the plate (docs/wear-evolving.md): the track-engagement quadrature, the
worn-cap geometry, the plate state a stage slides on, and the stage bookkeeping; each against an
analytic result with a stated tolerance."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest
from synthetic_contacts import small_bumped_run

from bionic.metrics.mechanisms import contacts
from bionic.metrics.mechanisms.laws import track_engagement as te

H = 165 * 9.80665e6


# ---- track engagement: convergence in the contact sampling rate -------------------------------


def _bump_track(n: int, track_m: float, speed_m_per_s: float, load_N: float) -> pd.DataFrame:
    """One bump touched for ``n`` consecutive samples over a track of ``track_m``: the force rises
    and falls as F0 sin(pi s / L) (sampled at the middle of each sample's sliding), constant slip."""
    dt = track_m / n / speed_m_per_s
    every = 10
    k = np.arange(n)
    return pd.DataFrame(
        {
            "step": 1000 + every * k,
            "atom": 1,
            "body": 5,
            "fn_N": load_N * np.sin(math.pi * (k + 0.5) / n),
            "slip_m_per_s": speed_m_per_s,
            "cx_m": 0.0,
        }
    ), dt


def _engagement_error(n: int, lam: float) -> float:
    """Relative error of the engine-sampled track-engagement volume of one analytic track of n
    samples against the exact integral K/H F0 int_0^L sin(pi s/L) (1 - exp(-s/lambda)) ds."""
    L, v, F0, K = 60e-6, 0.2, 0.05, 1e-5
    c, dt = _bump_track(n, L, v, F0)
    tracks = contacts.track_lengths(c, np.zeros(2, dtype=int), contact_every=10, sample_dt_s=dt)
    got = te.track_engagement_volume_m3(tracks, c["step"].to_numpy(), dt, K, H, lam)
    a, b = math.pi / L, 1.0 / lam
    exact = K / H * F0 * (2.0 / a - a * (1.0 + math.exp(-b * L)) / (a * a + b * b))
    return got / exact - 1.0


@pytest.mark.parametrize("lam", [0.03e-3, 0.1e-3])
def test_track_engagement_converges_at_second_order_in_the_sampling_rate(lam):
    """The median bump track (3 samples of 20 um at 200 mm/s): at 1x, 2x, 4x the sampling rate
    the midpoint rule's error is +3.6 / +0.85 / +0.21 % (lambda 0.03 mm; +4.3 / +1.0 / +0.26 % at
    0.1 mm), falling 4x per doubling; the start-of-sample rule it replaces was -25 / -12 / -5.7 %
    (first order, and a 1-sample track had zero wear).  Tolerances: |error| < 5 %, 1.2 %, 0.3 %,
    and each doubling divides it by 3.5-4.5."""
    errors = [_engagement_error(n, lam) for n in (3, 6, 12)]
    assert abs(errors[0]) < 0.05 and abs(errors[1]) < 0.012 and abs(errors[2]) < 0.003
    for coarse, fine in zip(errors[:-1], errors[1:]):
        assert 3.5 < coarse / fine < 4.5
    # a track touched for a single sample still wears (the start rule gave it zero weight)
    assert _engagement_error(1, lam) > -1.0 + 0.1


# ---- the worn cap -----------------------------------------------------------------------------

R_PAPER = 2.975e-3 / 2  # the paper plate's bump (D 2.975 mm)


def _projected_volume_m3(triangles: np.ndarray) -> float:
    """Volume between a height-field surface and z = 0 (projected area x mean height per facet)."""
    a = triangles[:, 1, :2] - triangles[:, 0, :2]
    b = triangles[:, 2, :2] - triangles[:, 0, :2]
    return float(np.sum(0.5 * (a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]) * triangles[:, :, 2].mean(axis=1)))


@pytest.mark.parametrize("worn_mm", [0.0032, 0.05, 0.25, 0.3])
def test_a_worn_cap_is_the_sphere_cut_flat_at_the_height_left(worn_mm):
    """The worn cap's triangles: the plateau at exactly z = h (coplanar, no interior vertex), every
    other vertex on the sphere; the mesh's volume against the analytic flat-topped cap
    (V(R) - pi c^2 (3R - c)/3) is off by no more than the unworn mesh's own tessellation error
    (-3.5 %) + 0.3 %; the footprint ring is the unworn one."""
    from bionic.geometry import plate as pl
    from bionic.geometry.cap import plateau_radius_m
    from bionic.geometry.worn import worn_cap_volume_m3

    tess = pl.CapTessellation(10e-6)
    c = worn_mm * 1e-3
    h = R_PAPER - c
    unworn, ring0 = pl.worn_cap(R_PAPER, 0.0, R_PAPER, 16, tess)
    cap, ring = pl.worn_cap(R_PAPER, 0.0, h, 16, tess)
    assert np.array_equal(ring, ring0)
    top = np.all(cap[:, :, 2] == h, axis=1)
    assert top.sum() >= 4
    rest = cap[~top].reshape(-1, 3)
    off_plateau = rest[rest[:, 2] < h]
    assert np.linalg.norm(off_plateau, axis=1) == pytest.approx(R_PAPER, rel=1e-12)
    plateau_vertices = np.unique(cap[top].reshape(-1, 3), axis=0)
    r_p = float(plateau_radius_m(R_PAPER, 0.0, h))
    assert np.hypot(plateau_vertices[:, 0], plateau_vertices[:, 1]) == pytest.approx(r_p, rel=1e-12)
    full = float(worn_cap_volume_m3(R_PAPER, R_PAPER))
    unworn_error = _projected_volume_m3(unworn) / full - 1.0  # the tessellation's own (-3.5 %)
    worn_error = _projected_volume_m3(cap) / (full - float(worn_cap_volume_m3(c, R_PAPER))) - 1.0
    assert abs(worn_error) <= abs(unworn_error) + 0.003
    # all facets face up (a height field, counter-clockwise seen from +z)
    a, b = cap[:, 1, :2] - cap[:, 0, :2], cap[:, 2, :2] - cap[:, 0, :2]
    assert np.all(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0] > 0)


def test_an_unworn_state_leaves_the_plate_mesh_byte_identical():
    """K = 0 (no stage has worn anything): the plate mesh built with the unworn state's heights is
    the mesh of an ordinary run, byte for byte (STL and triangle table), for the spheres' map mesh
    and the mesh path; a worn bump changes only its own cap."""
    from bionic.geometry import plate as pl
    from bionic.geometry.worn import PlateState
    from bionic.kinds.sliding import build_plate
    from bionic.study import load_study

    for rep in ("spheres", "mesh"):
        study = load_study(
            None, overrides=["plate.bump_diameter_mm=2.975", "plate.bump_spacing_mm=1.0", f"plate.representation={rep}"]
        )
        plate = build_plate(study)
        state = PlateState.unworn(plate)
        state.check(plate)
        plain = pl.plate_mesh(plate, study.plate.mesh_segments)
        same = pl.plate_mesh(plate, study.plate.mesh_segments, heights_left_m=state.height_left_m)
        assert pl.stl_bytes(same) == pl.stl_bytes(plain)
        assert pl.triangle_csv(same) == pl.triangle_csv(plain)
        # no wear over a stage: the state after it is the same state
        after = state.after(plate, np.zeros(plate.n_bumps), 3600.0)
        assert after.height_left_m == state.height_left_m
        worn = list(state.height_left_m)
        worn[3] -= 0.25e-3
        changed = pl.plate_mesh(plate, study.plate.mesh_segments, heights_left_m=worn)
        assert np.array_equal(changed.triangles_m[changed.body != 4], plain.triangles_m[plain.body != 4])
        assert changed.triangles_m[changed.body == 4].max(axis=(0, 1))[2] == pytest.approx(
            plate.bump_height_m - 0.25e-3
        )


# ---- the plate state and the stages -------------------------------------------------------------


def _paper_plate():
    from bionic.kinds.sliding import build_plate
    from bionic.study import load_study

    return build_plate(load_study(None, overrides=["plate.bump_diameter_mm=2.975", "plate.bump_spacing_mm=1.0"]))


def test_worn_depth_inverts_the_worn_cap_volume():
    """c -> V -> c to 1e-12 over [0, H0]; beyond the whole bump: H0."""
    from bionic.geometry.worn import worn_cap_volume_m3, worn_depth_m

    c = np.array([0.0, 3.2e-6, 1e-4, 0.25e-3, 1.0e-3, R_PAPER])
    back = worn_depth_m(worn_cap_volume_m3(c, R_PAPER), R_PAPER, R_PAPER)
    assert back == pytest.approx(c, rel=1e-12, abs=1e-18)
    assert worn_depth_m(2 * worn_cap_volume_m3(R_PAPER, R_PAPER), R_PAPER, R_PAPER) == pytest.approx(R_PAPER)
    # the numbers: 5e-5 mm^3 is 3.2 um of height; 0.2-0.3 mm worn leaves plateaus of 0.74-0.89 mm
    assert worn_depth_m(5e-14, R_PAPER, R_PAPER) == pytest.approx(3.27e-6, rel=0.01)
    from bionic.geometry.cap import plateau_radius_m

    assert plateau_radius_m(R_PAPER, 0.0, R_PAPER - 0.2e-3) == pytest.approx(0.745e-3, rel=0.005)
    assert plateau_radius_m(R_PAPER, 0.0, R_PAPER - 0.3e-3) == pytest.approx(0.896e-3, rel=0.005)


def test_stage_times_are_log_spaced_from_the_first_stage_to_the_end_of_the_test():
    from bionic.errors import StudyError
    from bionic.geometry.worn import stage_times_s

    t = stage_times_s(240 * 3600.0, 5, 60.0)
    assert t[0] == 0.0 and t[1] == 60.0 and t[-1] == 240 * 3600.0
    ratios = t[2:] / t[1:-1]
    assert ratios == pytest.approx(np.full(4, (240 * 60.0) ** 0.25), rel=1e-12)
    assert stage_times_s(10.0, 1, 1.0).tolist() == [0.0, 10.0]
    with pytest.raises(StudyError):
        stage_times_s(10.0, 0, 1.0)
    with pytest.raises(StudyError):
        stage_times_s(10.0, 3, 20.0)


@pytest.mark.parametrize("n_stages", [1, 2, 7])
def test_the_summed_stage_volumes_equal_the_total_worn_volume(n_stages):
    """Stages of any number with per-bump volumes (rate x each stage's duration, the rate
    changing from stage to stage as the caps flatten): the state after the last stage has lost,
    per bump, the sum of its stage volumes (1e-9); a bump worn flat stays at h = 0 and the excess
    is booked by `worn_beyond_m3`, so bump + excess volume is conserved too."""
    from bionic.geometry.worn import PlateState, stage_times_s, worn_cap_volume_m3

    plate = _paper_plate()
    rng = np.random.default_rng(3)
    base_rate = rng.uniform(0.0, 2e-16, plate.n_bumps)  # m^3/s, some bumps untouched
    base_rate[::4] = 0.0
    base_rate[1] = 2e-12  # wears this bump flat within the test
    full = float(worn_cap_volume_m3(plate.bump_height_m, plate.bump_radius_m))
    times = stage_times_s(240 * 3600.0, n_stages, 120.0)
    state, booked, beyond = PlateState.unworn(plate), np.zeros(plate.n_bumps), np.zeros(plate.n_bumps)
    for k, (t0, t1) in enumerate(zip(times[:-1], times[1:])):
        rate = base_rate * (1.0 + 0.3 * math.sin(k))  # the stage's own rate (any law's)
        dv = rate * (t1 - t0)
        beyond += state.worn_beyond_m3(plate, dv)
        state = state.after(plate, dv, t1 - t0)
        booked += dv
    assert state.time_s == pytest.approx(240 * 3600.0, rel=1e-12)
    assert state.worn_volume_m3(plate) + beyond == pytest.approx(booked, rel=1e-9, abs=1e-24)
    assert state.height_left_m[1] == 0.0 and beyond[1] == pytest.approx(booked[1] - full, rel=1e-9)
    assert all(state.height_left_m[i] == plate.bump_height_m for i in range(0, plate.n_bumps, 4))
    # the state round-trips through its run-input file
    assert PlateState.from_json(state.to_json()) == state


# ---- any law's volume per bump from a stage's contact data ------------------------------------


def _contacts_run():
    """The hand-made bumped run of the wear-law tests as the laws read it (`RunContacts`)."""
    from bionic.metrics.mechanisms.contacts import ContactGeometry, RunContacts

    contacts, steps, setup, params = small_bumped_run()
    geometry = ContactGeometry.from_run(setup, params, 2.5e-3)
    return RunContacts.build(contacts, steps, setup, geometry, 6e-3)


@pytest.mark.parametrize(("law", "value"), [("archard", None), ("pressure_power", 0.586), ("track_engagement", 0.1e-3)])
def test_per_bump_stage_volumes_add_up_to_the_laws_total(law, value):
    """Each law on each body's own contacts: the bodies' volumes over a stage sum to the law's
    volume of the whole run over that stage (1e-12); an untouched bump gets 0; a stage twice as
    long takes twice the volume."""
    from bionic.kinds.wear_stage import stage_volumes_m3
    from bionic.metrics.mechanisms import registry

    run = _contacts_run()
    spec = registry.law(law)
    if value is None:
        from bionic.metrics.mechanisms.laws import archard

        def mass_loss(r):
            return archard.mass_loss_mg(r)
    else:
        assert spec.curve is not None

        def mass_loss(r):
            return spec.curve(r, value)

    duration = 3600.0
    volumes = stage_volumes_m3(run, mass_loss, n_bumps=6, duration_s=duration)
    total_m3 = mass_loss(run) / (run.density_kg_per_m3 * 1e6) / run.duration_s * duration
    assert volumes.sum() == pytest.approx(total_m3, rel=1e-12)
    assert volumes[3] > 0 and volumes[4] > 0 and volumes[0] > 0
    assert volumes[[1, 2, 5, 6]].tolist() == [0.0, 0.0, 0.0, 0.0]
    assert stage_volumes_m3(run, mass_loss, 6, 2 * duration) == pytest.approx(2 * volumes, rel=1e-12)


# ---- a stage run on a worn plate ------------------------------------------------------------------


def _mesh_study():
    from bionic.study import load_study

    return load_study(
        None,
        profile="quick",
        overrides=["plate.bump_diameter_mm=2.975", "plate.bump_spacing_mm=1.0", "plate.representation=mesh"],
    )


def test_k_zero_stages_are_the_ordinary_sliding_run_byte_for_byte():
    """K = 0: a stage takes nothing off (its volumes are rate x duration = 0), the state stays
    unworn and the next stage's spec is the ordinary sliding run's: same deck params, the same
    input files byte for byte (plate STL, triangle table, set-up), the same kind (one run folder)."""
    from bionic.geometry.worn import PlateState
    from bionic.kinds import sliding
    from bionic.kinds.wear_stage import next_state, stage_spec

    study = _mesh_study()
    plate = sliding.build_plate(study)
    state = PlateState.unworn(plate)
    after = next_state(plate, state, np.zeros(plate.n_bumps + 1), 3600.0)
    assert after.is_unworn(plate) and after.time_s == 3600.0
    plain = sliding.sliding_spec(study, 0)
    staged = stage_spec(study, after, 0)
    assert staged.kind == plain.kind and staged.params == plain.params
    assert staged.inputs.keys() == plain.inputs.keys()
    assert all(staged.inputs[name] == plain.inputs[name] for name in plain.inputs)


def test_a_worn_stage_changes_only_the_plate_and_records_its_state():
    """One bump worn 0.25 mm: the stage's deck params are the sliding run's; the inputs differ in
    the plate mesh (only that bump's triangles), the set-up (the state) and the state file."""
    from bionic.geometry.worn import PlateState
    from bionic.kinds import sliding
    from bionic.kinds.wear_stage import PLATE_STATE, stage_spec

    study = _mesh_study()
    plate = sliding.build_plate(study)
    heights = list(PlateState.unworn(plate).height_left_m)
    heights[2] -= 0.25e-3
    state = PlateState(tuple(heights), 60.0)
    plain, staged = sliding.sliding_spec(study, 0), stage_spec(study, state, 0)
    assert staged.kind == "wear_stage" and staged.params == plain.params
    changed = {name for name in plain.inputs if staged.inputs[name] != plain.inputs[name]}
    assert changed == {"plate.stl", "plate_triangles.csv", "sliding_setup.json"}
    assert PlateState.from_json(str(staged.inputs[PLATE_STATE])) == state
    setup = json.loads(str(staged.inputs["sliding_setup.json"]))
    assert setup["plate_state_height_left_m"][2] == pytest.approx(plate.bump_height_m - 0.25e-3)
    from bionic.errors import StudyError
    from bionic.study import load_study

    with pytest.raises(StudyError, match="representation"):
        stage_spec(load_study(None, profile="quick"), PlateState(tuple(heights), 60.0), 0)
