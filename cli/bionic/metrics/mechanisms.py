"""Wear mechanisms beyond linear Archard, computed from the contact data of a sliding run.

Why: under a constant load and the same sliding distance linear Archard (dV = K/H Fn ds) gives
the same volume on a smooth and on a bumped plate (+2 % measured), so it can never say why the
bumped plate of the paper lost 64 % less.  Each mechanism here is a model extension with a
physical argument; all reduce to Archard at a neutral parameter value, so a calibrated K keeps
its meaning (docs/wear-mechanisms.md has the arguments, references and the measurements).

* ``pressure_power`` - a local wear law dh/ds = K (p / H)^m (generalised Archard; m = 1 is
  Archard) evaluated on the *continuum* contact patches of the run, not on the DEM spheres:
  the stalk's line contact on the flat plate (a stretch of touching slices, Hertz 2-D contact of
  the stalk's outer radius over the stretch's length) and the stalk crossing a bump (Hertz
  cylinder on sphere, `geometry.hertz.cylinder_on_sphere`), each with the patch force summed
  from the simulation.  Volume rate of a patch = K/H^m v_slip int p^m dA, with the Hertz
  pressure p = p0 sqrt(1 - ...) integrated in closed form.  Independent of how many spheres
  touch (only the patch force and length enter).
* ``pressure_power`` with ``geometry = run_in`` - the same law with the bump caps wearing flat
  as the test goes on: per bump, dV/dt = its simulated rate re-evaluated on a cap whose worn top
  is a plateau of radius r(h) = sqrt(2 R h - h^2) (a line contact of the mean chord pi r / 2
  once that is longer than the Hertz ellipse), integrated over the test duration with K
  calibrated; a law integrated on the initial geometry for 240 h is not consistent with the
  ~0.3 mm flattening the measured mass implies (paper digest, "Scale facts for wear").
* ``track_engagement`` - abrasive (soft-abrasive micro-cutting / ploughing) engagement that grows
  with the continuous sliding length s of a contact track: dV = K/H Fn ds (1 - exp(-s / lambda)).
  A track is one bump touched without interruption (any stalk sphere), or one slice on the flat
  plate touching without interruption; it restarts when contact is lost (the stalk leaves the
  bump): a groove that is interrupted must be re-engaged.  lambda -> 0 is Archard.

All functions take plain arrays/tables (the run's contact samples, its set-up and materials) so
they can be used by the run's metrics and re-evaluated by reconcile at other parameters.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np
import pandas as pd
from scipy import integrate, special

from bionic.geometry import hertz

SECONDS_PER_HOUR = 3600.0
#: the paper's wear test (section 2.4 / 3.3): smooth 142.5 +- 8.2 mg, bumped D 2.975 / S 1.0 51.3 mg
PAPER_SMOOTH_MG = 142.5
PAPER_BUMPED_MG = 51.3
#: mechanisms this module computes (the study's ``wear.mechanisms`` names)
MECHANISMS = ("pressure_power", "pressure_power_run_in", "track_engagement")


@dataclass(frozen=True)
class ContactGeometry:
    """What the continuum contact needs: stalk outer radius, bump radius and cap height, the
    effective moduli of stalk-plate and stalk-bump contact, slice spacing."""

    stalk_radius_m: float
    bump_radius_m: float
    bump_height_m: float
    E_eq_plate_Pa: float
    E_eq_bump_Pa: float
    slice_spacing_m: float

    @classmethod
    def from_run(cls, setup: Mapping[str, Any], params: Mapping[str, Any], stalk_radius_m: float) -> "ContactGeometry":
        """From a run's sliding_setup.json and params.json (types 1 stalk, 2 bumps, 3 plate)."""
        E, nu = params["youngs_Pa"], params["poisson"]
        plate = setup["plate"]
        return cls(float(stalk_radius_m), float(setup.get("bump_radius_m") or 0.0),
                   float(plate.get("bump_height_m") or 0.0),
                   hertz.effective_modulus_Pa(E[0], nu[0], E[2], nu[2]),
                   hertz.effective_modulus_Pa(E[0], nu[0], E[1], nu[1]), float(setup["slice_spacing_m"]))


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
        return pd.DataFrame({"step": pd.Series(dtype=int), "body": pd.Series(dtype=int), "patch": pd.Series(dtype=int),
                             "force_N": pd.Series(dtype=float), "slip_m_per_s": pd.Series(dtype=float),
                             "length_m": pd.Series(dtype=float)})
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
        g = per_slice.groupby("run").agg(step=("step", "first"), first=("slice", "first"), n=("slice", "size"),
                                         force_N=("fn", "sum"), fv=("fv", "sum"))
        rows.append(pd.DataFrame({"step": g["step"], "body": 0, "patch": -(g["first"] + 1),
                                  "force_N": g["force_N"], "fv": g["fv"], "length_m": g["n"] * slice_spacing_m}))
    bumps = c[c["body"] > 0]
    if len(bumps):
        g = bumps.groupby(["step", "body"], as_index=False).agg(force_N=("fn_N", "sum"), fv=("fv", "sum"))
        rows.append(pd.DataFrame({"step": g["step"], "body": g["body"], "patch": g["body"], "force_N": g["force_N"],
                                  "fv": g["fv"], "length_m": 0.0}))
    out = pd.concat(rows, ignore_index=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        out["slip_m_per_s"] = np.where(out["force_N"] > 0, out["fv"] / out["force_N"], 0.0)
    return out.drop(columns="fv").sort_values(["step", "patch"]).reset_index(drop=True)


# --------------------------------------------------------------------------------------------
# (a) pressure power law on Hertz patches
# --------------------------------------------------------------------------------------------


def line_pressure_factor(m: float) -> float:
    """int_0^1 (1 - u^2)^(m/2) du: int p^m dA = 2 b L p0^m x this for a 2-D Hertz strip."""
    return float(math.sqrt(math.pi) / 2 * special.gamma(m / 2 + 1) / special.gamma(m / 2 + 1.5))


def ellipse_pressure_factor(m: float) -> float:
    """int p^m dA = pi a b p0^m x this for a Hertz ellipse (p = p0 sqrt(1 - x^2/a^2 - y^2/b^2))."""
    return 2.0 / (m + 2.0)


def line_pressure_integral(force_N: np.ndarray, length_m: np.ndarray, radius_m: float, E_eq_Pa: float,
                           m: float) -> np.ndarray:
    """int p^m dA [Pa^m m^2] of a cylinder of radius R on a flat over a length L (Johnson 1985,
    2-D Hertz: b = sqrt(4 P' R / pi E*), p0 = 2 P' / pi b)."""
    P = np.clip(np.asarray(force_N, float), 0.0, None)
    L = np.asarray(length_m, float)
    with np.errstate(invalid="ignore", divide="ignore"):
        per_length = np.where(L > 0, P / np.where(L > 0, L, 1.0), 0.0)
        b = np.sqrt(4.0 * per_length * radius_m / (math.pi * E_eq_Pa))
        p0 = np.where(b > 0, 2.0 * per_length / (math.pi * np.where(b > 0, b, 1.0)), 0.0)
    return 2.0 * b * L * p0**m * line_pressure_factor(m)


def bump_pressure_integral(force_N: np.ndarray, stalk_radius_m: float, bump_radius_m: float, E_eq_Pa: float,
                           m: float) -> np.ndarray:
    """int p^m dA of the stalk (cylinder) crossing a spherical bump: the Hertz ellipse of
    `hertz.cylinder_on_sphere`, solved once at 1 N and scaled (a, b, p0 ~ P^(1/3))."""
    unit = hertz.cylinder_on_sphere(1.0, stalk_radius_m, bump_radius_m, E_eq_Pa)
    P = np.clip(np.asarray(force_N, float), 0.0, None)
    scale = P ** (1.0 / 3.0)
    return (math.pi * unit.semi_major_m * unit.semi_minor_m * scale**2 * (unit.max_pressure_Pa * scale) ** m
            * ellipse_pressure_factor(m))


def patch_pressure_integral(patches: pd.DataFrame, geometry: ContactGeometry, m: float) -> np.ndarray:
    """int p^m dA of every patch (flat strips and bump ellipses)."""
    out = np.zeros(len(patches))
    flat = (patches["body"] == 0).to_numpy()
    if flat.any():
        out[flat] = line_pressure_integral(patches.loc[flat, "force_N"].to_numpy(), patches.loc[flat, "length_m"].to_numpy(),
                                           geometry.stalk_radius_m, geometry.E_eq_plate_Pa, m)
    if (~flat).any():
        out[~flat] = bump_pressure_integral(patches.loc[~flat, "force_N"].to_numpy(), geometry.stalk_radius_m,
                                            geometry.bump_radius_m, geometry.E_eq_bump_Pa, m)
    return out


def pressure_power_volume_m3(patches: pd.DataFrame, geometry: ContactGeometry, sample_dt_s: float, K: float,
                             H_Pa: float, m: float) -> float:
    """Volume of dh/ds = K (p/H)^m over the patches: K / H^m sum v_slip int p^m dA dt.  At m = 1
    it is the Archard volume K/H sum F v dt (int p dA = F) whatever the patch shapes."""
    integral = patch_pressure_integral(patches, geometry, m)
    return float(K / H_Pa**m * np.sum(patches["slip_m_per_s"].to_numpy() * integral) * sample_dt_s)


def pressure_power_per_body(patches: pd.DataFrame, geometry: ContactGeometry, sample_dt_s: float, K: float,
                            H_Pa: float, m: float) -> pd.Series:
    """The same volume per body (0 flat, k bump)."""
    vol = K / H_Pa**m * patches["slip_m_per_s"].to_numpy() * patch_pressure_integral(patches, geometry, m) * sample_dt_s
    return pd.Series(vol, index=patches.index).groupby(patches["body"].to_numpy()).sum()


# ---- geometry evolution of the caps (run-in) ------------------------------------------------


def cap_volume_m3(h_m: np.ndarray, radius_m: float) -> np.ndarray:
    """Volume of a spherical cap of height h cut off a sphere of radius R: pi h^2 (3R - h) / 3."""
    h = np.asarray(h_m, float)
    return math.pi * h**2 * (3.0 * radius_m - h) / 3.0


def cap_height_m(volume_m3: np.ndarray, radius_m: float, max_height_m: float) -> np.ndarray:
    """Inverse of `cap_volume_m3` on [0, max_height_m] (table interpolation; beyond: max)."""
    table_h = np.linspace(0.0, max_height_m, 2001)
    return np.interp(np.asarray(volume_m3, float), cap_volume_m3(table_h, radius_m), table_h)


def worn_bump_pressure_integral(force_N: np.ndarray, h_m: float, geometry: ContactGeometry, m: float,
                                unit: hertz.EllipticalContact | None = None) -> np.ndarray:
    """int p^m dA of the stalk on a bump whose top is worn flat by h: the plateau of radius
    r = sqrt(2 R h - h^2) carries a line contact over its mean chord pi r / 2 once that is longer
    than the initial Hertz ellipse (2a); below that the spherical Hertz contact holds.  ``unit``:
    the 1 N cylinder-on-sphere ellipse (computed if not given)."""
    F = np.clip(np.asarray(force_N, float), 0.0, None)
    if unit is None:
        unit = hertz.cylinder_on_sphere(1.0, geometry.stalk_radius_m, geometry.bump_radius_m, geometry.E_eq_bump_Pa)
    scale = F ** (1.0 / 3.0)
    sphere = (math.pi * unit.semi_major_m * unit.semi_minor_m * scale**2 * (unit.max_pressure_Pa * scale) ** m
              * ellipse_pressure_factor(m))
    if h_m <= 0:
        return sphere
    R = geometry.bump_radius_m
    chord = math.pi * math.sqrt(max(2.0 * R * h_m - h_m * h_m, 0.0)) / 2.0
    line = line_pressure_integral(F, np.full(len(F), chord), geometry.stalk_radius_m, geometry.E_eq_bump_Pa, m)
    return np.where(chord > 2.0 * unit.semi_major_m * scale, line, sphere)


def run_in_bump_volumes_m3(patches: pd.DataFrame, geometry: ContactGeometry, steady_time_s: float,
                           sample_dt_s: float, K: float, H_Pa: float, m: float, duration_s: float) -> pd.Series:
    """Per-bump worn volume after ``duration_s`` of the test with the caps wearing flat.

    The simulated samples of a bump (force, slip, how often it is touched) are taken as its
    steady duty; only the cap shape changes with its worn volume V (h = cap height of V).
    dV/dt = K / H^m sum_samples v int p^m dA(F, h) dt_sample / T_steady, integrated by scipy
    (LSODA); at m = 1 the rate does not depend on h (Archard)."""
    bumps = patches[patches["body"] > 0]
    if bumps.empty:
        return pd.Series(dtype=float)
    ids, index = np.unique(bumps["body"].to_numpy().astype(int), return_inverse=True)
    F = np.clip(bumps["force_N"].to_numpy(), 0.0, None)
    v = bumps["slip_m_per_s"].to_numpy()
    R, h_max = geometry.bump_radius_m, geometry.bump_height_m
    scale = K / H_Pa**m * sample_dt_s / steady_time_s
    unit = hertz.cylinder_on_sphere(1.0, geometry.stalk_radius_m, R, geometry.E_eq_bump_Pa)
    cube = F ** (1.0 / 3.0)
    sphere = v * (math.pi * unit.semi_major_m * unit.semi_minor_m * cube**2 * (unit.max_pressure_Pa * cube) ** m
                  * ellipse_pressure_factor(m))
    E, Rs = geometry.E_eq_bump_Pa, geometry.stalk_radius_m
    half_length = 2.0 * unit.semi_major_m * cube  # the initial ellipse's length 2a

    def rates(volumes: np.ndarray) -> np.ndarray:
        """Worn-cap rate of every bump (vectorised over all its samples; `worn_bump_pressure_integral`)."""
        h = cap_height_m(np.clip(volumes, 0.0, None), R, h_max)[index]
        chord = math.pi * np.sqrt(np.clip(2.0 * R * h - h * h, 0.0, None)) / 2.0
        line = v * line_pressure_integral(F, chord, Rs, E, m)
        per_sample = np.where((h > 0) & (chord > half_length), line, sphere)
        return scale * np.bincount(index, weights=per_sample, minlength=len(ids))

    if abs(m - 1.0) < 1e-12:
        return pd.Series(rates(np.zeros(len(ids))) * duration_s, index=ids)
    sol = integrate.solve_ivp(lambda t, v: rates(v), (0.0, duration_s), np.zeros(len(ids)), method="LSODA",
                              rtol=1e-4, atol=1e-18)
    return pd.Series(sol.y[:, -1], index=ids)


# --------------------------------------------------------------------------------------------
# (b) abrasive engagement growing with the continuous track length
# --------------------------------------------------------------------------------------------


def track_lengths(contacts: pd.DataFrame, slice_of_atom: np.ndarray, contact_every: int,
                  sample_dt_s: float, established_until_step: int = 0) -> pd.DataFrame:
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
        return c.assign(key=pd.Series(dtype=int), fv=pd.Series(dtype=float), s_m=pd.Series(dtype=float),
                        track=pd.Series(dtype=int))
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


def track_engagement_volume_m3(tracks: pd.DataFrame, steps: np.ndarray, sample_dt_s: float, K: float,
                               H_Pa: float, engagement_length_m: float) -> float:
    """K/H sum Fn v_slip (1 - exp(-s/lambda)) dt over the contact samples at ``steps``."""
    t = tracks[tracks["step"].isin(np.asarray(steps))]
    g = engagement(t["s_m"].to_numpy(), engagement_length_m)
    return float(K / H_Pa * np.sum(t["fn_N"].to_numpy() * t["slip_m_per_s"].to_numpy() * g) * sample_dt_s)


def engagement(s_m: np.ndarray, engagement_length_m: float) -> np.ndarray:
    """Abrasive engagement of a track slid s: 1 - exp(-s / lambda) (lambda <= 0: 1, Archard).
    Evaluated at the middle of the sample's sliding (s + ds/2 is approximated by s; the sample
    interval is ~20 um at 200 mm/s)."""
    if engagement_length_m <= 0:
        return np.ones_like(np.asarray(s_m, float))
    return 1.0 - np.exp(-np.asarray(s_m, float) / engagement_length_m)


def track_statistics(tracks: pd.DataFrame, steps: np.ndarray) -> dict[str, float]:
    """Force-weighted mean track length of the bump and of the flat contacts (steady samples)."""
    t = tracks[tracks["step"].isin(np.asarray(steps))]
    out = {}
    for name, sel in (("bumps", t["body"] > 0), ("flat", t["body"] == 0)):
        w = t.loc[sel, "fn_N"].to_numpy() * t.loc[sel, "slip_m_per_s"].to_numpy()
        s = t.loc[sel, "s_m"].to_numpy()
        finite = np.isfinite(s)
        out[f"track_length_{name}_mean_m"] = (float(np.sum(w[finite] * s[finite]) / w[finite].sum())
                                              if w[finite].sum() > 0 else math.nan)
        out[f"track_established_{name}_fraction"] = float(w[~finite].sum() / w.sum()) if w.sum() > 0 else math.nan
    ended = tracks.groupby("track").agg(body=("body", "first"), s=("s_m", "max"))
    ended = ended[(ended["body"] > 0) & np.isfinite(ended["s"])]
    out["bump_track_length_median_m"] = float(ended["s"].median()) if len(ended) else math.nan
    return out


# --------------------------------------------------------------------------------------------
# one run: all mechanisms
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class MechanismParameters:
    """Parameters of the mechanisms (study ``wear``): pressure exponent m, engagement length."""

    pressure_exponent: float = 0.5
    engagement_length_m: float = 1.0e-3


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

    @classmethod
    def build(cls, contacts_all: pd.DataFrame, steady_steps: np.ndarray, setup: Mapping[str, Any],
              geometry: ContactGeometry, steady_time_s: float) -> "RunContacts":
        """From all contact samples of a run (transient included: tracks start there) and its set-up."""
        sample_dt = int(setup["contact_every"]) * float(setup["timestep_s"])
        sl = np.asarray(setup["slice_of_atom"], dtype=int)
        steady = contacts_all[contacts_all["step"].isin(steady_steps)]
        return cls(contact_patches(steady, sl, geometry.slice_spacing_m),
                   track_lengths(contacts_all, sl, int(setup["contact_every"]), sample_dt,
                                 int(setup["settle_steps"])),
                   np.asarray(steady_steps), sample_dt, float(steady_time_s), geometry,
                   float(setup["archard_K"]), float(setup["hardness_Pa"]), float(setup["steel_density_kg_per_m3"]),
                   float(setup["test_duration_h"]) * SECONDS_PER_HOUR)

    def to_mg(self, volume_m3: float, over_test: bool = False) -> float:
        """Mass loss [mg] of a simulated volume (scaled to the test) or of a test volume."""
        rate_volume = volume_m3 if over_test else volume_m3 / self.steady_time_s * self.duration_s
        return float(rate_volume * self.density_kg_per_m3 * 1.0e6)

    def archard_mg(self, K: float | None = None) -> float:
        return self.pressure_power_mg(1.0, K)

    def pressure_power_mg(self, m: float, K: float | None = None) -> float:
        return self.to_mg(pressure_power_volume_m3(self.patches, self.geometry, self.sample_dt_s,
                                                   self.K if K is None else K, self.H_Pa, m))

    def run_in_mg(self, m: float, K: float | None = None) -> tuple[float, float]:
        """(mass loss over the test with the caps wearing flat [mg], largest cap height worn [m])."""
        K = self.K if K is None else K
        flat = self.patches[self.patches["body"] == 0]
        v_flat = pressure_power_volume_m3(flat, self.geometry, self.sample_dt_s, K, self.H_Pa, m) \
            / self.steady_time_s * self.duration_s
        bumps = run_in_bump_volumes_m3(self.patches, self.geometry, self.steady_time_s, self.sample_dt_s, K,
                                       self.H_Pa, m, self.duration_s)
        h = cap_height_m(bumps.to_numpy(), self.geometry.bump_radius_m, self.geometry.bump_height_m) if len(bumps) else [0.0]
        return self.to_mg(v_flat + float(bumps.sum()), over_test=True), float(np.max(h))

    def track_engagement_mg(self, engagement_length_m: float, K: float | None = None) -> float:
        return self.to_mg(track_engagement_volume_m3(self.tracks, self.steady_steps, self.sample_dt_s,
                                                     self.K if K is None else K, self.H_Pa, engagement_length_m))

    def initial_cap_height_m(self, m: float, K: float) -> float:
        """Largest cap height a bump would lose if its initial-geometry rate held for the whole
        test (the inconsistency the run-in removes; > the bump height: impossible)."""
        per_body = pressure_power_per_body(self.patches, self.geometry, self.sample_dt_s, K, self.H_Pa, m)
        bumps = per_body[per_body.index > 0] / self.steady_time_s * self.duration_s
        if bumps.empty:
            return 0.0
        return float(cap_height_m(np.array([bumps.max()]), self.geometry.bump_radius_m,
                                  2.0 * self.geometry.bump_radius_m)[0])


def mechanism_metrics(run: RunContacts, parameters: MechanismParameters, run_in: bool = True) -> dict[str, float]:
    """Mass loss of every mechanism at the study's K (uncalibrated scale) and parameters (the
    run-in integration only if ``run_in``)."""
    m, lam = parameters.pressure_exponent, parameters.engagement_length_m
    out = {
        "wear_archard_patch_mass_loss_mg": run.archard_mg(),
        "wear_pressure_power_mass_loss_mg": run.pressure_power_mg(m),
        "wear_track_engagement_mass_loss_mg": run.track_engagement_mg(lam),
        "wear_pressure_exponent": m,
        "wear_engagement_length_m": lam,
    }
    if run_in:
        mass, h_max = run.run_in_mg(m)
        out["wear_pressure_power_run_in_mass_loss_mg"] = mass
        out["wear_pressure_power_run_in_cap_height_max_m"] = h_max
    out.update(track_statistics(run.tracks, run.steady_steps))
    return out


# --------------------------------------------------------------------------------------------
# calibrated ratios (the paper's wear test)
# --------------------------------------------------------------------------------------------


def calibrated_ratio(smooth: RunContacts, bumped: RunContacts, mechanism: str, value: float,
                     smooth_mg: float = PAPER_SMOOTH_MG) -> dict[str, float]:
    """Bumped / smooth mass loss of a mechanism at parameter ``value`` with K calibrated so the
    smooth plate loses ``smooth_mg`` (the smooth plate's rate does not depend on the cap
    geometry, so K is found on it in closed form; the run-in is nonlinear in K, so it is
    integrated with the calibrated K)."""
    if mechanism == "archard":
        s, b = smooth.archard_mg(), bumped.archard_mg()
        K_cal = smooth.K * smooth_mg / s
        return {"ratio": b / s, "K": K_cal, "bumped_mg": b * smooth_mg / s}
    if mechanism == "pressure_power":
        s = smooth.pressure_power_mg(value)
        K_cal = smooth.K * smooth_mg / s
        b = bumped.pressure_power_mg(value, K_cal)
        return {"ratio": b / smooth_mg, "K": K_cal, "bumped_mg": b,
                "cap_height_max_m": bumped.initial_cap_height_m(value, K_cal)}
    if mechanism == "pressure_power_run_in":
        s = smooth.pressure_power_mg(value)
        K_cal = smooth.K * smooth_mg / s
        b, h = bumped.run_in_mg(value, K_cal)
        return {"ratio": b / smooth_mg, "K": K_cal, "bumped_mg": b, "cap_height_max_m": h}
    if mechanism == "track_engagement":
        s = smooth.track_engagement_mg(value)
        K_cal = smooth.K * smooth_mg / s
        b = bumped.track_engagement_mg(value, K_cal)
        return {"ratio": b / smooth_mg, "K": K_cal, "bumped_mg": b}
    raise ValueError(f"unknown mechanism {mechanism!r}; known: archard, {', '.join(MECHANISMS)}")


def run_mechanism_metrics(contacts_all: pd.DataFrame, steady_steps: np.ndarray, setup: Mapping[str, Any],
                          params: Mapping[str, Any], steady_time_s: float) -> dict[str, float]:
    """Every sliding run's wear-mechanism columns: the response curves (`mechanism_curves`) and,
    for the mechanisms the run's set-up names (``wear_mechanisms``), ``wear_<mechanism>_mass_loss_mg``
    at the study's parameters (at the study's K, uncalibrated) with the track statistics.
    ``contacts_all``: every contact sample of the run (tracks begin while settling);
    ``params``: the run's params.json (the moduli)."""
    geometry = ContactGeometry.from_run(setup, params, float(setup["stalk_contact_radius_m"]))
    run = RunContacts.build(contacts_all, steady_steps, setup, geometry, steady_time_s)
    curves = mechanism_curves(run)
    names = tuple(setup.get("wear_mechanisms", ()))
    if not names:
        return curves
    parameters = MechanismParameters(float(setup["pressure_exponent"]), float(setup["engagement_length_m"]))
    everything = mechanism_metrics(run, parameters, run_in="pressure_power_run_in" in names)
    keep = {"wear_pressure_exponent", "wear_engagement_length_m", "track_length_bumps_mean_m",
            "track_length_flat_mean_m", "bump_track_length_median_m"}
    for name in names:
        keep |= {k for k in everything if k.startswith(f"wear_{name}_")}
    if "pressure_power" not in names:
        keep -= {"wear_pressure_power_mass_loss_mg"}
    return {**curves, **{k: float(v) for k, v in everything.items() if k in keep}}


# --------------------------------------------------------------------------------------------
# response curves: every mechanism at a grid of its parameter, as metrics.json columns
# --------------------------------------------------------------------------------------------

#: pressure exponents m of the stored pressure_power curve
PRESSURE_EXPONENT_GRID = tuple(round(0.1 * k, 1) for k in range(11))
#: engagement lengths lambda [mm] of the stored track_engagement curve (0: Archard)
ENGAGEMENT_LENGTH_GRID_MM = (0.0, 0.03, 0.1, 0.3, 0.5, 1.0, 2.0, 3.0, 5.0)


def _token(value: float) -> str:
    return f"{value:g}".replace(".", "p")


def curve_columns() -> tuple[str, ...]:
    """Every response-curve column a sliding run stores (a parameter scan of each mechanism, for
    reconcile's interpolation; not responses of their own)."""
    return (tuple(curve_column("pressure_power", m) for m in PRESSURE_EXPONENT_GRID)
            + tuple(curve_column("track_engagement", lam) for lam in ENGAGEMENT_LENGTH_GRID_MM))


def curve_column(mechanism: str, value: float) -> str:
    """metrics.json column of a mechanism's mass loss at a grid value, e.g.
    wear_pressure_power_m0p6_mass_loss_mg, wear_track_engagement_l1_mass_loss_mg (lambda in mm)."""
    if mechanism == "pressure_power":
        return f"wear_pressure_power_m{_token(value)}_mass_loss_mg"
    if mechanism == "track_engagement":
        return f"wear_track_engagement_l{_token(value)}_mass_loss_mg"
    raise ValueError(f"unknown mechanism {mechanism!r} (curves: pressure_power, track_engagement)")


def mechanism_curves(run: RunContacts) -> dict[str, float]:
    """Mass loss [mg] at the study's K of pressure_power on PRESSURE_EXPONENT_GRID and of
    track_engagement on ENGAGEMENT_LENGTH_GRID_MM: each a column, so a design's results table
    holds them (``bionic optimize --response <column>``) and a fit can interpolate them."""
    out = {curve_column("pressure_power", m): run.pressure_power_mg(m) for m in PRESSURE_EXPONENT_GRID}
    out.update({curve_column("track_engagement", lam): run.track_engagement_mg(lam * 1e-3)
                for lam in ENGAGEMENT_LENGTH_GRID_MM})
    return out


def mass_loss_from_curves(metrics: Mapping[str, float], mechanism: str, value: float) -> float:
    """A mechanism's mass loss at parameter ``value`` (m, or lambda in mm) interpolated on the
    run's stored curve: log-linear in the mass (both curves are close to exponential in their
    parameter); NaN outside the grid."""
    grid = PRESSURE_EXPONENT_GRID if mechanism == "pressure_power" else ENGAGEMENT_LENGTH_GRID_MM
    if not grid[0] <= value <= grid[-1]:
        return math.nan
    ys = np.array([float(metrics[curve_column(mechanism, g)]) for g in grid])
    if np.any(ys <= 0):
        return float(np.interp(value, grid, ys))
    return float(np.exp(np.interp(value, grid, np.log(ys))))


def study_mechanism_mass_loss_mg(metrics: Mapping[str, float], wear: Any) -> float | None:
    """The mass loss [mg] of the contact-data mechanism a study's wear section selects
    (``wear.mechanisms``: pressure_power or track_engagement, at most one), at the study's K and
    H, from the run's stored curves (made at the run's K and H: pressure_power scales as K / H^m,
    track_engagement as K / H); None when the study selects neither (plain Archard).
    Post-processing only: the same run serves every parameter value (reconcile's post effects)."""
    chosen = [name for name in wear.mechanisms if name in ("pressure_power", "track_engagement")]
    if not chosen:
        return None
    if len(chosen) > 1:
        raise ValueError(f"wear.mechanisms = {list(wear.mechanisms)}: at most one of pressure_power, "
                         "track_engagement defines the mass loss")
    name = chosen[0]
    value = wear.pressure_exponent if name == "pressure_power" else wear.engagement_length_mm
    exponent = wear.pressure_exponent if name == "pressure_power" else 1.0
    scale = (wear.archard_K / float(metrics["archard_K"])) * (float(metrics["hardness_Pa"]) / wear.hardness_Pa) ** exponent
    return mass_loss_from_curves(metrics, name, value) * scale
