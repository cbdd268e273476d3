"""Metrics of a pushed-stalk run (run kind ``sliding_pushed``): the emergent slip, roll, lift and
the fork's force, from the contact data, with one definition on both plates.

Definitions (docs/pushed-stalk.md); "steady" is the sliding kind's steady window, v the fork's
speed (the stroke speed), v_push(t) = +-v its velocity along y:

* a contact is a (stalk sphere, body) pair in touch (flat plate or one bump sphere), as in the
  sliding kind (`metrics.sliding.read_contacts`); its slip is |v_t| at the contact point: the
  tangential part of v_sphere + omega_sphere x (-R n) (the sphere's own spin enters when it is
  free; with locked spheres it is 0), the plate being still;
* ``slip_speed_mean_m_per_s`` = sum Fn |v_t| / sum Fn over the steady contact samples (force-
  weighted: the Archard integrand divided by the force), ``slip_ratio`` = that / v - the ratio of
  the Archard wear with the emergent slip to the Archard wear of the same contacts slipping at the
  stroke speed (the prescribed kind's assumption); ``slip_speed_contact_mean_m_per_s``
  unweighted;
* ``rolling_fraction``: the share of the steady contact normal force carried by contacts that
  do not slip (|v_t| < ``ROLL_SLIP_FRACTION`` v) while the stalk moves (|v_cm,y| > ``MOVING_FRACTION``
  v) - rolling or stuck contacts of a moving body; ``dwell_fraction``: share of the steady samples
  with the stalk at rest (|v_cm,y| < ``ROLL_SLIP_FRACTION`` v, e.g. in the fork's clearance after a
  reversal);
* ``body_roll_ratio``: mean of -omega_x h / v_push over the steady samples, omega_x the body's
  angular velocity about its axis (rigid-section fit of the spheres' velocities about the centre of
  mass) and h the axis height above the plate: 1 for a body rolling without slip, 0 for a body
  sliding without turning, either sign for rocking; ``body_roll_rms_ratio`` its r.m.s.;
* ``airborne_fraction``, ``contact_time_fraction``, ``bump_duty_cycle`` and their rigid
  baselines: `metrics.sliding.support_metrics` along the *measured* path of the stalk's axis
  (centre of mass y of each sample), not the prescribed one;
* pusher force ``pusher_force_mean_N``: the fork's force on the stalk along its own motion
  (F_y sign(v_push)), time-averaged over the steady window; ``pusher_force_sliding_mean_N`` the
  same over the windows in which the stalk moves with the fork (|v_cm,y - v_push| < ``WITH_FORK``
  v: steady pushing, no reversal transient); ``friction_coefficient`` = pusher_force_mean /
  normal_force_total_mean (the denominator of the sliding kind's friction coefficient),
  ``friction_coefficient_sliding`` the same with the sliding windows' force and normal force,
  ``pusher_force_per_load`` = pusher_force_mean / load; ``plate_friction_coefficient``: the
  plate's force opposing the stalk's own motion over the normal force (the sliding kind's
  ``friction_coefficient``; equal to the fork's in steady pushing);
* force balance: ``pusher_vertical_force_mean_N`` (0 for the frictionless fork) and
  ``normal_force_balance_error`` = normal_force_total_mean / (load + weight + pusher vertical) - 1;
* Archard: `metrics.wear.wear_summary` on these contacts (``archard_volume_m3``, ``mass_loss_mg``
  ...), ``archard_prescribed_slip_volume_m3`` the same contacts at slip v,
  ``archard_expected_m3`` = K (load + weight) v t_steady / H; ``*_away_from_reversals``: the mass
  loss and slip ratio without the first ``sliding.transient_mm`` of fork travel after each
  reversal (the fork's impact on the stalk and its bounce), on both plates alike.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from bionic.errors import ParseError
from bionic.metrics import sliding as sm
from bionic.metrics import wear as wm
from bionic.outputs import read_dump_custom, read_table_file

#: a contact "does not slip" below this fraction of the fork speed; the stalk "is at rest" below it
ROLL_SLIP_FRACTION = 0.1
#: the stalk "moves" above this fraction of the fork speed
MOVING_FRACTION = 0.5
#: a window is "pushing steadily" when the stalk's speed is within this fraction of the fork's
WITH_FORK = 0.05
#: extra time-series columns of the pushed deck -> metric column
PUSHER_COLUMNS = {
    "v_fpx": "Fx_pusher_N",
    "v_fpy": "Fy_pusher_N",
    "v_fpz": "Fz_pusher_N",
    "v_wxs": "omega_x_body_deck_rad_per_s",
}


def pusher_velocity(schedule: sm.Schedule, steps: np.ndarray) -> np.ndarray:
    """The fork's y velocity at the given steps (window ending at the step): +v in even strokes,
    -v in odd ones, 0 while settling."""
    stroke = schedule.stroke_of_step(np.asarray(steps))
    v = schedule.speed_m_per_s
    return np.where(stroke < 0, 0.0, np.where(stroke % 2 == 0, v, -v))


def body_motion(atoms: pd.DataFrame) -> pd.DataFrame:
    """Per dump step: the stalk's centre of mass (equal sphere masses), its velocity and the body's
    angular velocity about x, omega_x = sum[dy dvz - dz dvy] / sum[dy^2 + dz^2] (relative to the
    centre of mass: the rigid-section rotation that best fits the spheres' velocities)."""
    if atoms.empty:
        return pd.DataFrame(
            columns=[
                "step",
                "x_com_m",
                "y_com_m",
                "z_com_m",
                "vy_com_m_per_s",
                "vz_com_m_per_s",
                "omega_x_body_rad_per_s",
            ]
        )
    a = atoms[["timestep", "x", "y", "z", "vx", "vy", "vz"]].copy()
    g = a.groupby("timestep")
    com = g[["x", "y", "z", "vy", "vz"]].transform("mean")
    dy, dz = a["y"] - com["y"], a["z"] - com["z"]
    dvy, dvz = a["vy"] - com["vy"], a["vz"] - com["vz"]
    a["num"] = dy * dvz - dz * dvy
    a["den"] = dy * dy + dz * dz
    out = (
        a.groupby("timestep")
        .agg(
            x_com_m=("x", "mean"),
            y_com_m=("y", "mean"),
            z_com_m=("z", "mean"),
            vy_com_m_per_s=("vy", "mean"),
            vz_com_m_per_s=("vz", "mean"),
            num=("num", "sum"),
            den=("den", "sum"),
        )
        .reset_index()
    )
    out["omega_x_body_rad_per_s"] = np.where(out["den"] > 0, out["num"] / out["den"].where(out["den"] > 0, 1.0), 0.0)
    return out.rename(columns={"timestep": "step"}).drop(columns=["num", "den"]).astype({"step": int})


def slip_metrics(contacts: pd.DataFrame, body: pd.DataFrame, v_m_per_s: float) -> dict[str, float]:
    """Slip speed, slip ratio and rolling fraction of the given (steady) contacts; ``body`` is the
    per-step body motion of the same steps (for the stalk's speed)."""
    fn = np.clip(contacts["fn_N"].to_numpy(float), 0.0, None)
    slip = contacts["slip_m_per_s"].to_numpy(float)
    total = float(fn.sum())
    speed = body.set_index("step")["vy_com_m_per_s"].abs()
    moving = contacts["step"].map(speed).to_numpy(float) > MOVING_FRACTION * v_m_per_s
    still = slip < ROLL_SLIP_FRACTION * v_m_per_s
    weighted = float((fn * slip).sum() / total) if total > 0 else math.nan
    return {
        "slip_speed_mean_m_per_s": weighted,
        "slip_speed_contact_mean_m_per_s": float(slip.mean()) if len(slip) else math.nan,
        "slip_ratio": weighted / v_m_per_s if v_m_per_s > 0 else math.nan,
        "rolling_fraction": float(fn[still & moving].sum() / total) if total > 0 else math.nan,
        "slipping_fraction": float(fn[~still].sum() / total) if total > 0 else math.nan,
    }


def body_metrics(body: pd.DataFrame, v_push: np.ndarray, v_m_per_s: float, axis_height_m: float) -> dict[str, float]:
    """The stalk's own motion over the given samples: speed ratio, dwell, roll, lift."""
    if body.empty:
        return {
            k: math.nan
            for k in (
                "stalk_speed_ratio",
                "dwell_fraction",
                "body_roll_ratio",
                "body_roll_rms_ratio",
                "lift_amplitude_m",
            )
        }
    vy = body["vy_com_m_per_s"].to_numpy(float)
    push = np.asarray(v_push, float)
    sign = np.sign(push)
    roll = -body["omega_x_body_rad_per_s"].to_numpy(float) * axis_height_m * sign / v_m_per_s
    z = body["z_com_m"].to_numpy(float)
    return {
        "stalk_speed_ratio": float(np.mean(vy * sign) / v_m_per_s),
        "dwell_fraction": float(np.mean(np.abs(vy) < ROLL_SLIP_FRACTION * v_m_per_s)),
        "body_roll_ratio": float(np.mean(roll)),
        "body_roll_rms_ratio": float(np.sqrt(np.mean(roll**2))),
        "lift_amplitude_m": float(math.sqrt(2.0) * np.std(z)),
    }


def pusher_force_metrics(
    ts: pd.DataFrame, schedule: sm.Schedule, normal_force_N: float, load_N: float
) -> dict[str, float]:
    """The fork's force on the stalk along its motion, over the steady windows and over the
    windows in which the stalk moves with the fork."""
    st = ts[ts["steady"]]
    v = schedule.speed_m_per_s
    push = pusher_velocity(schedule, st["step"].to_numpy())
    sign = np.sign(push)
    force = st["Fy_pusher_N"].to_numpy(float) * sign
    with_fork = np.abs(st["vy_m_per_s"].to_numpy(float) - push) < WITH_FORK * v
    mean = float(force.mean()) if len(force) else math.nan
    sliding = float(force[with_fork].mean()) if with_fork.any() else math.nan
    normal_sliding = float(st["F_normal_N"].to_numpy(float)[with_fork].mean()) if with_fork.any() else math.nan
    return {
        "pusher_force_mean_N": mean,
        "pusher_force_sliding_mean_N": sliding,
        "pusher_force_max_N": float(force.max()) if len(force) else math.nan,
        "pusher_vertical_force_mean_N": float(st["Fz_pusher_N"].mean()),
        "pusher_axial_force_mean_N": float(st["Fx_pusher_N"].mean()),
        "pusher_contact_fraction": float(np.mean(np.abs(force) > 0)) if len(force) else math.nan,
        "pushing_steadily_fraction": float(with_fork.mean()) if len(force) else math.nan,
        "friction_coefficient": mean / normal_force_N if normal_force_N > 0 else math.nan,
        "friction_coefficient_sliding": sliding / normal_sliding if normal_sliding > 0 else math.nan,
        "pusher_force_per_load": mean / load_N if load_N > 0 else math.nan,
    }


def away_from_reversals(schedule: sm.Schedule, steps: np.ndarray) -> np.ndarray:
    """True for the steps at which the fork has travelled more than the transient distance since
    its last reversal (or the start): the reversal's impact and bounce are over."""
    steps = np.asarray(steps, dtype=int)
    transient = schedule.stroke_steps if schedule.transient_steps < 0 else schedule.transient_steps
    into_stroke = (steps - 1 - schedule.settle_steps) % schedule.stroke_steps + 1
    return (steps > schedule.settle_steps) & (into_stroke > transient)


def read_pushed_timeseries(path: Path, schedule: sm.Schedule) -> pd.DataFrame:
    """The sliding kind's time series (`metrics.sliding.read_timeseries`) plus the fork's force
    on the stalk and the deck's body angular velocity."""
    ts = sm.read_timeseries(path, schedule)
    raw = read_table_file(path)
    missing = [c for c in PUSHER_COLUMNS if c not in raw.columns]
    if missing:
        raise ParseError(f"{path}: missing pusher columns {missing} (not a sliding_pushed run?)")
    extra = raw.rename(columns={**sm.TIMESERIES_COLUMNS, **PUSHER_COLUMNS})
    extra = extra.drop_duplicates(subset="step", keep="last").astype({"step": int})
    ts = ts.merge(extra[["step", *PUSHER_COLUMNS.values()]], on="step", how="left")
    ts["v_pusher_m_per_s"] = pusher_velocity(schedule, ts["step"].to_numpy())
    return ts


def pushed_metrics(
    folder: Path, setup: Mapping[str, Any], files: Mapping[str, str]
) -> tuple[dict[str, float], dict[str, pd.DataFrame]]:
    """Every metric of a pushed run folder and its derived tables (file name -> frame; nothing
    written)."""
    folder = Path(folder)
    schedule = sm.Schedule.from_setup(setup)
    ts = read_pushed_timeseries(folder / files["timeseries"], schedule)
    metrics: dict[str, float] = {}
    metrics.update(sm.force_metrics(ts))
    # the plate's friction force over the normal force (the sliding kind's friction coefficient);
    # ``friction_coefficient`` below is the fork's force over the normal force
    metrics["plate_friction_coefficient"] = metrics.pop("friction_coefficient")
    vib, spectrum = sm.vibration_metrics(ts, schedule)
    metrics.update(vib)
    triangles = pd.read_csv(folder / files["plate_triangles"])
    contacts = sm.read_contacts(
        folder,
        setup,
        triangles["body"].to_numpy(),
        {"atoms": files["contacts_atoms"], "pair": files["contacts_pair"], "wall": files["contacts_wall"]},
    )
    steps = schedule.contact_steps()
    sample_dt = schedule.contact_every * schedule.timestep_s
    contacts = contacts[contacts["step"].isin(steps)].reset_index(drop=True)
    body_all = body_motion(read_dump_custom(folder / files["contacts_atoms"]))
    body = body_all[body_all["step"].isin(steps)].reset_index(drop=True)
    if len(body) != len(steps):
        raise ParseError(f"{folder / files['contacts_atoms']}: {len(body)} of {len(steps)} steady samples")
    v = schedule.speed_m_per_s
    v_push = pusher_velocity(schedule, body["step"].to_numpy())
    cm, per_step = sm.contact_metrics(
        contacts,
        steps,
        np.asarray(setup["bottom_atom_ids"]),
        np.asarray(setup["slice_of_atom"]),
        np.asarray(setup["contact_columns_x_m"]),
    )
    metrics.update(cm)
    half_length = float(setup["stalk_length_m"]) / 2
    bins = sm.support_bins_x_m(
        np.asarray(setup["contact_columns_x_m"], float), half_length, float(setup["contact_bin_width_m"])
    )
    metrics.update(
        sm.support_metrics(
            contacts,
            steps,
            body["y_com_m"].to_numpy(float),
            np.asarray(setup["bump_centres_m"], float),
            float(setup.get("bump_radius_m") or 0.0),
            float(setup["stalk_contact_radius_m"]),
            half_length,
            bins,
        )
    )
    metrics.update(slip_metrics(contacts, body, v))
    metrics.update(body_metrics(body, v_push, v, float(setup["stalk_axis_height_m"])))
    load, weight = float(setup["load_N"]), float(setup["stalk_weight_N"])
    metrics.update(pusher_force_metrics(ts, schedule, metrics["normal_force_total_mean_N"], load))
    supported = load + weight + metrics["pusher_vertical_force_mean_N"]
    metrics["normal_force_balance_error"] = metrics["normal_force_total_mean_N"] / supported - 1.0
    steady_time = metrics["steady_time_s"]
    metrics.update(wm.wear_summary(contacts, setup, steady_time, sample_dt))
    K, H = float(setup["archard_K"]), float(setup["hardness_Pa"])
    fn = np.clip(contacts["fn_N"].to_numpy(float), 0.0, None)
    metrics["archard_prescribed_slip_volume_m3"] = float(K / H * fn.sum() * v * sample_dt)
    metrics["archard_expected_m3"] = K * (load + weight) * v * steady_time / H
    metrics["pusher_distance_m"] = v * steady_time
    # the same wear away from the reversals (each stroke's first transient distance left out on
    # both plates): how much of it the fork's impacts at the reversals make
    away = away_from_reversals(schedule, contacts["step"].to_numpy())
    away_time = float(np.count_nonzero(away_from_reversals(schedule, steps))) * sample_dt
    away_volume = wm.archard_volume_m3(contacts[away], sample_dt, K, H)
    metrics["archard_mass_loss_away_from_reversals_mg"] = wm.mass_loss_mg(
        away_volume, away_time, float(setup["test_duration_h"]), float(setup["steel_density_kg_per_m3"])
    )
    metrics["slip_ratio_away_from_reversals"] = slip_metrics(contacts[away], body, v)["slip_ratio"]
    plate = setup["plate"]
    metrics.update(
        {
            "load_N": load,
            "stalk_weight_N": weight,
            "sliding_friction": float(setup["sliding_friction"]),
            "rolling_friction": float(setup["rolling_friction"]),
            "archard_K": K,
            "hardness_Pa": H,
            "test_duration_h": float(setup["test_duration_h"]),
            "timestep_s": schedule.timestep_s,
            "speed_m_per_s": v,
            "stroke_m": float(setup["stroke_m"]),
            "strokes": float(schedule.strokes),
            "n_bumps": float(plate["n_bumps"]),
            "bump_diameter_m": float(plate["bump_diameter_m"]) if plate["n_bumps"] else 0.0,
            "bump_pitch_m": float(plate["bump_pitch_m"]) if plate["n_bumps"] else 0.0,
            "stalk_atoms": float(setup["n_stalk_atoms"]),
            "slice_spacing_m": float(setup["slice_spacing_m"]),
            "seed": float(setup["seed"]),
            "plate_smooth": 1.0 if plate["plate_kind"] == "smooth" else 0.0,
            "fork_clearance_m": float(setup["fork_clearance_m"]),
            "fork_friction": float(setup["fork_friction"]),
            "sphere_rotation_free": 1.0 if setup.get("sphere_rotation") == "free" else 0.0,
        }
    )
    body_table = body_all.assign(
        t_s=body_all["step"] * schedule.timestep_s,
        v_pusher_m_per_s=pusher_velocity(schedule, body_all["step"].to_numpy()),
    )
    tables = {
        files["timeseries_csv"]: ts,
        files["contacts_csv"]: per_step.assign(t_s=per_step["step"] * schedule.timestep_s),
        files["spectrum_csv"]: spectrum,
        files["body_csv"]: body_table,
    }
    return {k: float(v) for k, v in metrics.items()}, tables
