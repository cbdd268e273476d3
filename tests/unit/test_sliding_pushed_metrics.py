"""The pushed-stalk metrics (bionic.metrics.pushed) on synthetic data with known answers: the
body's roll from its spheres' velocities, the slip at the contact point with the spheres' own
spin, force weighting, the fork's velocity schedule and the sign of its force."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from bionic.metrics import pushed as pm
from bionic.metrics import sliding as sm

R = 1.0e-3  # sphere radius [m]


def schedule(strokes: int = 3) -> sm.Schedule:
    return sm.Schedule(
        timestep_s=1e-6,
        settle_steps=100,
        stroke_steps=1000,
        strokes=strokes,
        sample_every=10,
        contact_every=10,
        speed_m_per_s=0.2,
        transient_steps=200,
    )


def test_the_fork_moves_plus_minus_v_per_stroke_and_rests_while_settling() -> None:
    s = schedule()
    steps = np.array([50, 100, 101, 1100, 1101, 2100, 2101, 3100])
    assert pm.pusher_velocity(s, steps).tolist() == [0.0, 0.0, 0.2, 0.2, -0.2, -0.2, 0.2, 0.2]


def test_body_roll_is_recovered_from_a_rigid_rotation_plus_translation() -> None:
    """A rigid section (3 spheres) turning at omega_x about its centre of mass while it translates
    at v along y: omega_x and v come back exactly, whatever the centre of mass position."""
    rng = np.random.default_rng(1)
    yz = rng.normal(size=(3, 2)) * 1e-3
    centre = np.array([0.004, 0.0017])
    omega, v = -80.0, 0.15
    rel = yz - yz.mean(axis=0)
    vel = v * np.array([1.0, 0.0]) + omega * np.column_stack([-rel[:, 1], rel[:, 0]])  # omega x r in the yz plane
    atoms = pd.DataFrame(
        {
            "timestep": 7,
            "x": [0.0, 1e-3, 2e-3],
            "y": rel[:, 0] + centre[0],
            "z": rel[:, 1] + centre[1],
            "vx": 0.0,
            "vy": vel[:, 0],
            "vz": vel[:, 1],
        }
    )
    body = pm.body_motion(atoms)
    assert body["omega_x_body_rad_per_s"].iloc[0] == pytest.approx(omega, rel=1e-12)
    assert body["vy_com_m_per_s"].iloc[0] == pytest.approx(v, rel=1e-12)
    assert body["y_com_m"].iloc[0] == pytest.approx(centre[0], rel=1e-12)
    # a body rolling forward without slip at axis height h: ratio 1
    h = v / -omega
    metrics = pm.body_metrics(body, np.array([0.2]), 0.2, h)
    assert metrics["body_roll_ratio"] == pytest.approx(v / 0.2, rel=1e-12)


def test_slip_at_the_contact_point_includes_the_spheres_spin() -> None:
    """Flat-plate contacts from the atoms dump (the sliding kind's reader, used by the pushed kind):
    a sphere rolling forward on the plate (omega_x = -v / R) does not slip, a locked one slips at
    v, a sphere spinning the other way slips at 2 v."""
    v = 0.2
    atoms = pd.DataFrame(
        {
            "timestep": [10, 10, 10],
            "id": [1, 2, 3],
            "x": 0.0,
            "y": 0.0,
            "z": R,
            "vx": 0.0,
            "vy": v,
            "vz": 0.0,
            "omegax": [-v / R, 0.0, v / R],
            "omegay": 0.0,
            "omegaz": 0.0,
            "f_force_wbot[1]": 0.0,
            "f_force_wbot[2]": 0.0,
            "f_force_wbot[3]": [0.1, 0.2, 0.3],
        }
    )
    contacts = sm.flat_contacts(atoms, R, sm._omega_lookup(atoms))
    assert contacts["slip_m_per_s"].tolist() == pytest.approx([0.0, v, 2 * v], abs=1e-15)
    body = pd.DataFrame({"step": [10], "vy_com_m_per_s": [v]})
    m = pm.slip_metrics(contacts, body, v)
    # force-weighted: (0.1 * 0 + 0.2 v + 0.3 * 2 v) / 0.6 = 4/3 v
    assert m["slip_speed_mean_m_per_s"] == pytest.approx(0.8 / 0.6 * v)
    assert m["slip_ratio"] == pytest.approx(0.8 / 0.6)
    assert m["slip_speed_contact_mean_m_per_s"] == pytest.approx(v)
    assert m["rolling_fraction"] == pytest.approx(0.1 / 0.6)  # the rolling sphere's share of the force
    # the same contacts on a stalk at rest are not "rolling" (stuck, not moving)
    still = pm.slip_metrics(contacts, body.assign(vy_com_m_per_s=0.0), v)
    assert still["rolling_fraction"] == 0.0


def test_pusher_force_follows_the_forks_direction_and_the_steady_pushing_windows() -> None:
    """The fork's force along its motion: +F in a +v stroke, -F... in a -v stroke (both positive
    pushing); windows where the stalk lags the fork (reversal) do not count as steady pushing."""
    s = schedule(strokes=2)
    steps = np.arange(s.steady_start_step + 10, s.total_steps + 1, 10)
    push = pm.pusher_velocity(s, steps)
    lag = np.zeros(len(steps), dtype=bool)
    lag[len(steps) // 2 : len(steps) // 2 + 5] = True  # just after the reversal
    ts = pd.DataFrame(
        {
            "step": steps,
            "steady": True,
            "Fy_pusher_N": np.where(lag, 0.0, 0.1 * np.sign(push)),
            "Fz_pusher_N": 0.0,
            "Fx_pusher_N": 0.0,
            "vy_m_per_s": np.where(lag, 0.0, push),
            "F_normal_N": 0.5,
        }
    )
    m = pm.pusher_force_metrics(ts, s, normal_force_N=0.5, load_N=0.49)
    assert m["pusher_force_sliding_mean_N"] == pytest.approx(0.1)
    assert m["pusher_force_mean_N"] == pytest.approx(0.1 * (1 - 5 / len(steps)))
    assert m["friction_coefficient_sliding"] == pytest.approx(0.2)
    assert m["friction_coefficient"] == pytest.approx(m["pusher_force_mean_N"] / 0.5)
    assert m["pusher_force_per_load"] == pytest.approx(m["pusher_force_mean_N"] / 0.49)
    assert m["pushing_steadily_fraction"] == pytest.approx(1 - 5 / len(steps))


def test_away_from_reversals_leaves_out_each_strokes_first_transient() -> None:
    s = schedule(strokes=3)  # settle 100, strokes of 1000, transient 200 steps
    steps = np.array([150, 300, 301, 1100, 1299, 1300, 1301, 2301, 3100])
    assert pm.away_from_reversals(s, steps).tolist() == [False, False, True, True, False, False, True, True, True]
