"""Third-body grit wear of a sliding_grit run: grains between the stalk and the steel.

Mechanism (docs/wear-mechanisms.md): hard grains (soil grit, silica) carried by field straw are
dragged or rolled over the steel by the stalk; each grain pressed on the steel abrades it
(three-body abrasion, Rabinowicz 1995: V = K_3 W s / H with s the distance the grain travels
over the surface).  Per grain-steel contact: dV = (K_3 / H) Fn |u_t| dt, u_t the tangential
velocity of the grain's centre relative to the (still) steel - its transit speed, whether it
slides or rolls.  On a bumped plate the valleys between bumps are deeper than a grain, so a grain
lying there is never pressed by the stalk: the valleys trap grit.  The run measures how much of
the load the grains carry and how far they travel under it on each plate.

Atom ids of such a run: stalk 1..n_stalk, bumps the next n_bumps, grains after them.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from bionic.metrics.wear import mass_loss_mg
from bionic.outputs import read_dump_custom, read_dump_local


def _tangential_speed(v: np.ndarray, n: np.ndarray) -> np.ndarray:
    return np.linalg.norm(v - np.sum(v * n, axis=1)[:, None] * n, axis=1)


def grit_flat_contacts(grit_dump: pd.DataFrame, radius_m: float) -> pd.DataFrame:
    """Grain-flat plate contacts (per sample) from the grains' wall-force dump: step, grain,
    fn_N, transit speed u_t of the centre and slip speed of the contact point (rotation)."""
    fz = grit_dump["f_force_wgrit[3]"].to_numpy()
    g = grit_dump[fz != 0.0]
    v = g[["vx", "vy", "vz"]].to_numpy()
    w = g[["omegax", "omegay", "omegaz"]].to_numpy()
    n = np.tile([0.0, 0.0, 1.0], (len(g), 1))
    slip = _tangential_speed(v + np.cross(w, -radius_m * n), n)
    return pd.DataFrame(
        {
            "step": g["timestep"].to_numpy().astype(int),
            "grain": g["id"].to_numpy().astype(int),
            "body": 0,
            "fn_N": np.clip(g["f_force_wgrit[3]"].to_numpy(), 0.0, None),
            "transit_m_per_s": _tangential_speed(v, n),
            "slip_m_per_s": slip,
        }
    )


def grit_pair_contacts(
    pairs: pd.DataFrame, n_stalk: int, n_bumps: int, grit_radius_m: float
) -> dict[str, pd.DataFrame]:
    """From the pair/gran/local dump: grain-bump contacts (as `grit_flat_contacts`, body = bump
    id) and stalk-grain contacts (step, grain, fn_N: the load the grains carry)."""
    col = lambda k: pairs[f"c_cpair[{k}]"].to_numpy()  # noqa: E731
    if pairs.empty:
        empty = pd.DataFrame(columns=["step", "grain", "body", "fn_N", "transit_m_per_s", "slip_m_per_s"])
        return {"bumps": empty, "stalk": pd.DataFrame(columns=["step", "grain", "fn_N"])}
    i, j = col(13).astype(int), col(14).astype(int)
    first_grain = n_stalk + n_bumps + 1
    kind = lambda a: np.where(a <= n_stalk, 0, np.where(a < first_grain, 1, 2))  # noqa: E731
    ki, kj = kind(i), kind(j)
    fn = np.linalg.norm(np.column_stack([col(19), col(20), col(21)]), axis=1)
    steps = pairs["timestep"].to_numpy().astype(int)
    xi, xj = np.column_stack([col(1), col(2), col(3)]), np.column_stack([col(4), col(5), col(6)])
    vi, vj = np.column_stack([col(7), col(8), col(9)]), np.column_stack([col(10), col(11), col(12)])
    out = {}
    gb = ((ki == 2) & (kj == 1)) | ((ki == 1) & (kj == 2))
    grain_first = ki == 2
    xg = np.where(grain_first[:, None], xi, xj)[gb]
    xb = np.where(grain_first[:, None], xj, xi)[gb]
    vg = np.where(grain_first[:, None], vi, vj)[gb]
    n = (xg - xb) / np.linalg.norm(xg - xb, axis=1)[:, None]
    out["bumps"] = pd.DataFrame(
        {
            "step": steps[gb],
            "grain": np.where(grain_first, i, j)[gb],
            "body": np.where(grain_first, j, i)[gb] - n_stalk,
            "fn_N": fn[gb],
            "transit_m_per_s": _tangential_speed(vg, n),
            "slip_m_per_s": np.nan,
        }
    )
    sg = ((ki == 0) & (kj == 2)) | ((ki == 2) & (kj == 0))
    out["stalk"] = pd.DataFrame({"step": steps[sg], "grain": np.where(ki == 2, i, j)[sg], "fn_N": fn[sg]})
    return out


def grit_metrics(
    folder: Path,
    setup: Mapping[str, Any],
    steady_steps: np.ndarray,
    sample_dt_s: float,
    steady_time_s: float,
    archard_volume_m3: float,
    files: Mapping[str, str],
) -> dict[str, float]:
    """Grain load share, transit work and three-body wear volume / mass loss of a sliding_grit
    run (steady window), and the total with the stalk's own (two-body) Archard volume."""
    folder = Path(folder)
    steps = np.asarray(steady_steps)
    n_samples = max(len(steps), 1)
    radius = float(setup["grit_diameter_m"]) / 2
    grit_dump = read_dump_custom(folder / files["contacts_grit"])
    flat = (
        grit_flat_contacts(grit_dump, radius)
        if len(grit_dump)
        else grit_flat_contacts(
            pd.DataFrame(
                columns=["timestep", "id", "vx", "vy", "vz", "omegax", "omegay", "omegaz", "f_force_wgrit[3]"]
            ),
            radius,
        )
    )
    pair_file = folder / files["contacts_pair"]
    pairs = read_dump_local(pair_file) if pair_file.exists() else pd.DataFrame()
    parts = grit_pair_contacts(pairs, int(setup["n_stalk_atoms"]), int(setup["n_bump_atoms"]), radius)
    steel = (
        pd.concat([f for f in (flat, parts["bumps"]) if len(f)], ignore_index=True)
        if (len(flat) or len(parts["bumps"]))
        else flat
    )
    steel = steel[steel["step"].isin(steps)]
    stalk = parts["stalk"][parts["stalk"]["step"].isin(steps)]
    K, H = float(setup["archard_K"]), float(setup["hardness_Pa"])
    K3 = float(setup["third_body_K_ratio"]) * K
    transit_work = float(np.sum(steel["fn_N"].to_numpy() * steel["transit_m_per_s"].to_numpy()) * sample_dt_s)
    slip = steel["slip_m_per_s"].to_numpy(dtype=float)
    slip_work = float(np.nansum(steel["fn_N"].to_numpy() * slip) * sample_dt_s)
    v3 = K3 / H * transit_work

    def to_mg(volume_m3: float) -> float:
        return mass_loss_mg(
            volume_m3, steady_time_s, float(setup["test_duration_h"]), float(setup["steel_density_kg_per_m3"])
        )

    engaged = stalk.loc[stalk["fn_N"] > 0, "grain"].nunique()
    return {
        "grit_grains": float(setup["n_grit"]),
        "grit_load_mean_N": float(stalk["fn_N"].sum() / n_samples),
        "grit_steel_force_mean_N": float(steel["fn_N"].sum() / n_samples),
        "grit_steel_contacts_mean": float(len(steel) / n_samples),
        "grit_engaged_fraction": float(engaged / max(float(setup["n_grit"]), 1.0)),
        "grit_transit_work_N_m": transit_work,
        "grit_slip_work_N_m": slip_work,
        "grit_third_body_volume_m3": v3,
        "wear_third_body_mass_loss_mg": to_mg(v3),
        "wear_grit_total_mass_loss_mg": to_mg(v3 + archard_volume_m3),
        "third_body_K_ratio": float(setup["third_body_K_ratio"]),
    }
