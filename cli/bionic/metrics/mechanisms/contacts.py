"""What every wear law reads of one sliding run: the continuum contact geometry, the contact
patches of each sample, the contact tracks, and the run's time base (`RunContacts`).

Why one module: the patches and tracks are built once per run from its contact samples and
shared by all laws (`laws/`); the laws only integrate their own wear rate over them.

* a patch is a bump touched (a Hertz cylinder-on-sphere ellipse) or a contiguous stretch of
  slices on the flat plate (a 2-D Hertz strip), with the force summed from the simulation;
* a track is one bump touched without interruption, or one slice on the flat plate touching
  without interruption (it restarts when contact is lost); its continuous sliding length s is
  what track_engagement's abrasion grows with.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from bionic.geometry import hertz
from bionic.units import SECONDS_PER_HOUR


@dataclass(frozen=True)
class ContactGeometry:
    """What the continuum contact needs: stalk outer radius, bump radius and cap height, the
    effective moduli of stalk-plate and stalk-bump contact, slice spacing; on a worn plate (a
    wear stage, `kinds/wear_stage.py`) the plateau radius of each bump's worn top (plate bump
    order, 0 = unworn; empty = every bump unworn)."""

    stalk_radius_m: float
    bump_radius_m: float
    bump_height_m: float
    E_eq_plate_Pa: float
    E_eq_bump_Pa: float
    slice_spacing_m: float
    bump_plateau_radius_m: tuple[float, ...] = ()

    @property
    def worn(self) -> bool:
        """True if any bump has a worn (flat) top."""
        return any(r > 0 for r in self.bump_plateau_radius_m)

    def plateau_radius_of_bodies_m(self, body: np.ndarray) -> np.ndarray:
        """The plateau radius of each body id (k = bump k-1; 0 for the flat plate, unworn bumps
        and ids beyond the state)."""
        radii = np.concatenate([[0.0], np.asarray(self.bump_plateau_radius_m, float)])
        b = np.asarray(body, dtype=int)
        inside = (b > 0) & (b < len(radii))
        return np.where(inside, radii[np.where(inside, b, 0)], 0.0)

    @classmethod
    def from_run(cls, setup: Mapping[str, Any], params: Mapping[str, Any], stalk_radius_m: float) -> ContactGeometry:
        """From a run's sliding_setup.json and params.json (types 1 stalk, 2 bumps, 3 plate)."""
        E, nu = params["youngs_Pa"], params["poisson"]
        plate = setup["plate"]
        radius = float(setup.get("bump_radius_m") or 0.0)
        full = float(plate.get("bump_height_m") or 0.0)
        return cls(
            float(stalk_radius_m),
            radius,
            full,
            hertz.effective_modulus_Pa(E[0], nu[0], E[2], nu[2]),
            hertz.effective_modulus_Pa(E[0], nu[0], E[1], nu[1]),
            float(setup["slice_spacing_m"]),
            worn_plateau_radii_m(setup.get("plate_state_height_left_m") or (), radius, full),
        )


def worn_plateau_radii_m(height_left_m: Sequence[float], radius_m: float, full_height_m: float) -> tuple[float, ...]:
    """Plateau radius of each bump of a worn state (its sphere, centred at z = -(R - H0), cut at
    the height h left: `geometry.cap.plateau_radius_m`); 0 for a bump at full height."""
    from bionic.geometry.cap import plateau_radius_m

    flattening = radius_m - full_height_m
    return tuple(
        float(plateau_radius_m(radius_m, flattening, float(h))) if float(h) < full_height_m else 0.0
        for h in height_left_m
    )


# --------------------------------------------------------------------------------------------
# patches: the continuum contacts of each sample
# --------------------------------------------------------------------------------------------


def _numeric(contacts: pd.DataFrame) -> pd.DataFrame:
    """The columns the mechanisms use, typed (an empty contact table has object columns), with
    tensile (negative) normal forces clipped to 0."""
    c = contacts[["step", "atom", "body", "fn_N", "slip_m_per_s"]].copy()
    c = c.astype({"step": int, "atom": int, "body": int, "fn_N": float, "slip_m_per_s": float})
    c["fn_N"] = c["fn_N"].clip(lower=0.0)
    return c


def contact_patches(contacts: pd.DataFrame, slice_of_atom: np.ndarray, slice_spacing_m: float) -> pd.DataFrame:
    """One row per (sample step, patch): a bump touched (patch = body id), or a contiguous
    stretch of slices on the flat plate (patch = -(first slice + 1)).  Columns: step, body,
    patch, force_N (sum of contact normal forces), slip_m_per_s (force-weighted mean slip),
    length_m (flat: touching slices x spacing; bumps: 0)."""
    if contacts.empty:
        return pd.DataFrame(
            {
                "step": pd.Series(dtype=int),
                "body": pd.Series(dtype=int),
                "patch": pd.Series(dtype=int),
                "force_N": pd.Series(dtype=float),
                "slip_m_per_s": pd.Series(dtype=float),
                "length_m": pd.Series(dtype=float),
            }
        )
    c = _numeric(contacts)
    c["fv"] = c["fn_N"] * c["slip_m_per_s"]
    sl = np.asarray(slice_of_atom, dtype=int)
    flat = c[c["body"] == 0].copy()
    rows = []
    if len(flat):
        flat["slice"] = sl[flat["atom"].to_numpy().astype(int) - 1]
        per_slice = flat.groupby(["step", "slice"], as_index=False).agg(fn=("fn_N", "sum"), fv=("fv", "sum"))
        per_slice = per_slice.sort_values(["step", "slice"])
        new = (per_slice["step"].diff().fillna(1) != 0) | (per_slice["slice"].diff().fillna(2) > 1)
        per_slice["run"] = np.cumsum(new.to_numpy())
        g = per_slice.groupby("run").agg(
            step=("step", "first"),
            first=("slice", "first"),
            n=("slice", "size"),
            force_N=("fn", "sum"),
            fv=("fv", "sum"),
        )
        rows.append(
            pd.DataFrame(
                {
                    "step": g["step"],
                    "body": 0,
                    "patch": -(g["first"] + 1),
                    "force_N": g["force_N"],
                    "fv": g["fv"],
                    "length_m": g["n"] * slice_spacing_m,
                }
            )
        )
    bumps = c[c["body"] > 0]
    if len(bumps):
        g = bumps.groupby(["step", "body"], as_index=False).agg(force_N=("fn_N", "sum"), fv=("fv", "sum"))
        rows.append(
            pd.DataFrame(
                {
                    "step": g["step"],
                    "body": g["body"],
                    "patch": g["body"],
                    "force_N": g["force_N"],
                    "fv": g["fv"],
                    "length_m": 0.0,
                }
            )
        )
    out = pd.concat(rows, ignore_index=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        out["slip_m_per_s"] = np.where(out["force_N"] > 0, out["fv"] / out["force_N"], 0.0)
    return out.drop(columns="fv").sort_values(["step", "patch"]).reset_index(drop=True)


# --------------------------------------------------------------------------------------------
# tracks: the continuous sliding length of each contact
# --------------------------------------------------------------------------------------------


def track_lengths(
    contacts: pd.DataFrame,
    slice_of_atom: np.ndarray,
    contact_every: int,
    sample_dt_s: float,
    established_until_step: int = 0,
) -> pd.DataFrame:
    """Per contact sample: the continuous sliding length s [m] of its track at that sample.

    A track is a bump touched without interruption (by any stalk sphere; keyed by the bump), or
    a slice touching the flat plate without interruption (keyed by the slice); it is interrupted
    when the key has no contact at a sample.  s grows by the track's (force-weighted) slip x the
    sample interval.  Returns the contacts' step, body, fn_N, slip_m_per_s and s_m (the track
    length *before* this sample's sliding: the engagement the sample slides with).

    A track already in contact at or before ``established_until_step`` (the end of settling: a
    contact that was never broken since the stalk was put down, e.g. the whole line contact on a
    smooth plate) stands for a track of the real test that has been sliding for hours: s = inf."""
    c = _numeric(contacts)
    sl = np.asarray(slice_of_atom, dtype=int)
    if c.empty:
        return c.assign(
            key=pd.Series(dtype=int), fv=pd.Series(dtype=float), s_m=pd.Series(dtype=float), track=pd.Series(dtype=int)
        )
    c["key"] = np.where(c["body"] > 0, c["body"], -(sl[c["atom"].to_numpy().astype(int) - 1] + 1))
    c["fv"] = c["fn_N"] * c["slip_m_per_s"]
    per_key = c.groupby(["key", "step"], as_index=False).agg(fn=("fn_N", "sum"), fv=("fv", "sum"))
    per_key = per_key.sort_values(["key", "step"]).reset_index(drop=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        slip = np.where(per_key["fn"] > 0, per_key["fv"] / per_key["fn"], 0.0)
    new_track = (per_key["key"].diff().fillna(1) != 0) | (per_key["step"].diff().fillna(0) != contact_every)
    track = np.cumsum(new_track.to_numpy())
    ds = slip * sample_dt_s
    cumulative = pd.Series(ds).groupby(track).cumsum().to_numpy()
    per_key["s_m"] = cumulative - ds
    per_key["track"] = track
    start_step = per_key.groupby(track)["step"].transform("min").to_numpy()
    per_key.loc[start_step <= established_until_step, "s_m"] = np.inf
    return c.merge(per_key[["key", "step", "s_m", "track"]], on=["key", "step"], how="left")


def track_statistics(tracks: pd.DataFrame, steps: np.ndarray) -> dict[str, float]:
    """Force-weighted mean track length of the bump and of the flat contacts (steady samples)."""
    t = tracks[tracks["step"].isin(np.asarray(steps))]
    out = {}
    for name, sel in (("bumps", t["body"] > 0), ("flat", t["body"] == 0)):
        w = t.loc[sel, "fn_N"].to_numpy() * t.loc[sel, "slip_m_per_s"].to_numpy()
        s = t.loc[sel, "s_m"].to_numpy()
        finite = np.isfinite(s)
        out[f"track_length_{name}_mean_m"] = (
            float(np.sum(w[finite] * s[finite]) / w[finite].sum()) if w[finite].sum() > 0 else math.nan
        )
        out[f"track_established_{name}_fraction"] = float(w[~finite].sum() / w.sum()) if w.sum() > 0 else math.nan
    ended = tracks.groupby("track").agg(body=("body", "first"), s=("s_m", "max"))
    ended = ended[(ended["body"] > 0) & np.isfinite(ended["s"])]
    out["bump_track_length_median_m"] = float(ended["s"].median()) if len(ended) else math.nan
    return out


# ---- the bump caps ---------------------------------------------------------------------------


def cap_volume_m3(h_m: np.ndarray, radius_m: float) -> np.ndarray:
    """Volume of a spherical cap of height h cut off a sphere of radius R: pi h^2 (3R - h) / 3."""
    h = np.asarray(h_m, float)
    return math.pi * h**2 * (3.0 * radius_m - h) / 3.0


def cap_height_m(volume_m3: np.ndarray, radius_m: float, max_height_m: float) -> np.ndarray:
    """Inverse of `cap_volume_m3` on [0, max_height_m] (table interpolation; beyond: max)."""
    table_h = np.linspace(0.0, max_height_m, 2001)
    return np.interp(np.asarray(volume_m3, float), cap_volume_m3(table_h, radius_m), table_h)


# --------------------------------------------------------------------------------------------
# one run
# --------------------------------------------------------------------------------------------


@dataclass
class RunContacts:
    """What the mechanisms need of one run: steady patches and track table, time base, geometry."""

    patches: pd.DataFrame
    tracks: pd.DataFrame
    steady_steps: np.ndarray
    sample_dt_s: float
    steady_time_s: float
    geometry: ContactGeometry
    K: float
    H_Pa: float
    density_kg_per_m3: float
    duration_s: float
    #: what the smooth plate under the same stalk would carry (`pressure_power.smooth_plate_mass_mg`):
    #: load + stalk weight [N], stalk length [m], sliding speed [m/s]; NaN when the set-up has none
    normal_load_N: float = math.nan
    stalk_length_m: float = math.nan
    speed_m_per_s: float = math.nan

    @property
    def has_smooth_plate(self) -> bool:
        """Whether the set-up gave the smooth plate's inputs (load, stalk length, speed)."""
        return self.normal_load_N > 0 and self.stalk_length_m > 0 and self.speed_m_per_s > 0

    @classmethod
    def build(
        cls,
        contacts_all: pd.DataFrame,
        steady_steps: np.ndarray,
        setup: Mapping[str, Any],
        geometry: ContactGeometry,
        steady_time_s: float,
    ) -> RunContacts:
        """From all contact samples of a run (transient included: tracks start there) and its set-up."""
        sample_dt = int(setup["contact_every"]) * float(setup["timestep_s"])
        sl = np.asarray(setup["slice_of_atom"], dtype=int)
        steady = contacts_all[contacts_all["step"].isin(steady_steps)]
        return cls(
            contact_patches(steady, sl, geometry.slice_spacing_m),
            track_lengths(contacts_all, sl, int(setup["contact_every"]), sample_dt, int(setup["settle_steps"])),
            np.asarray(steady_steps),
            sample_dt,
            float(steady_time_s),
            geometry,
            float(setup["archard_K"]),
            float(setup["hardness_Pa"]),
            float(setup["steel_density_kg_per_m3"]),
            float(setup["test_duration_h"]) * SECONDS_PER_HOUR,
            float(setup.get("load_N", math.nan)) + float(setup.get("stalk_weight_N", math.nan)),
            float(setup.get("stalk_length_m", math.nan)),
            float(setup.get("speed_m_per_s", math.nan)),
        )

    def to_mg(self, volume_m3: float, over_test: bool = False) -> float:
        """Mass loss [mg] of a simulated volume (scaled to the test) or of a test volume."""
        rate_volume = volume_m3 if over_test else volume_m3 / self.steady_time_s * self.duration_s
        return float(rate_volume * self.density_kg_per_m3 * 1.0e6)

    def coefficient(self, K: float | None) -> float:
        """The wear coefficient K to use: the one given (a calibrated K) or the run's."""
        return self.K if K is None else K
