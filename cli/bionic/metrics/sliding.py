"""Sliding metrics of one run: normal and friction forces, contacts, stalk vibration.

Definitions (docs/sliding.md):

* steady window: from the end of the transient (``sliding.transient_mm`` of sliding after
  settling) to the end of the run;
* time averages are means over the deck's window averages (`fix ave/time` over every step of
  each window), i.e. exact time integrals of the engine's forces divided by the steady time;
* normal force on the stalk from the bottom = flat plate + bumps (z components);
* friction force = the bottom's force component opposing the sliding velocity (for bumps it
  includes the slope share of the normal forces: the *apparent* friction of the surface);
* a contact is one (stalk sphere, body) pair in touch, a body being the flat plate or one bump
  (several mesh triangles of the same bump touched by one sphere count once); a contact patch
  is one bump touched, or one contiguous stretch of the stalk on the flat plate (independent of
  the stalk's discretisation); contact numbers and the per-contact / per-patch normal force
  (the magnitude along the contact normal, so on inclined bump contacts the sum exceeds the
  vertical load) come from the sampled contact dumps;
* contact time fraction: the bumps under the stalk stand in columns (equal x, one every
  p sqrt(3)/2 along the stalk for rows along y); the fraction of (column, contact sample) pairs
  in which the column carries the stalk (any of its bumps touches) - how much of the time a
  bump column under the stalk is engaged (1 on a smooth plate: any contact).  A bump contact is
  a point (~0.3 mm wide along the stalk), so a per-sphere or per-millimetre fraction would
  depend on the discretisation;
* vibration: the normal (z) displacement of one sphere of the bottom strand at mid-length (the
  paper's Fig. 9b "a particle on the stalk"): amplitude = sqrt(2) x its standard deviation about
  a linear trend (the amplitude of a sine of the same power), dominant frequency = the peak of
  its Hann-windowed periodogram above the stroke frequency.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from bionic.errors import DataError, ParseError
from bionic.outputs import read_dump_custom, read_dump_local, read_table_file

#: below this amplitude [m] the stalk does not vibrate (its frequency is reported as 0)
NO_VIBRATION_M = 1.0e-9
#: deck column -> metric column of the time series
TIMESERIES_COLUMNS = {
    "TimeStep": "step",
    "v_t": "t_s",
    "v_ys": "y_m",
    "v_vys": "vy_m_per_s",
    "v_zcom": "z_com_m",
    "v_ztrack": "z_track_m",
    "c_fwall[1]": "Fx_wall_N",
    "c_fwall[2]": "Fy_wall_N",
    "c_fwall[3]": "Fz_wall_N",
    "v_fxb": "Fx_bumps_N",
    "v_fyb": "Fy_bumps_N",
    "v_fzb": "Fz_bumps_N",
    "v_fdrive": "F_drive_N",
    "v_fload": "F_load_N",
    "v_zload": "z_load_m",
}


@dataclass(frozen=True)
class Schedule:
    """The run's time line in steps: settle, then strokes of equal length."""

    timestep_s: float
    settle_steps: int
    stroke_steps: int
    strokes: int
    sample_every: int
    contact_every: int
    speed_m_per_s: float
    transient_steps: int = -1  # -1: the whole first stroke

    @classmethod
    def from_setup(cls, setup: Mapping[str, Any]) -> Schedule:
        return cls(
            float(setup["timestep_s"]),
            int(setup["settle_steps"]),
            int(setup["stroke_steps"]),
            int(setup["strokes"]),
            int(setup["sample_every"]),
            int(setup["contact_every"]),
            float(setup["speed_m_per_s"]),
            int(setup.get("transient_steps", -1)),
        )

    @property
    def steady_start_step(self) -> int:
        transient = self.stroke_steps if self.transient_steps < 0 else self.transient_steps
        return self.settle_steps + transient

    @property
    def total_steps(self) -> int:
        return self.settle_steps + self.strokes * self.stroke_steps

    @property
    def steady_time_s(self) -> float:
        return (self.total_steps - self.steady_start_step) * self.timestep_s

    def stroke_of_step(self, steps: np.ndarray) -> np.ndarray:
        """0-based stroke of the window ending at each step (-1 while settling)."""
        steps = np.asarray(steps)
        start = steps - 1  # a window ending at step s covers steps (s - n, s]
        index = np.floor((start - self.settle_steps) / self.stroke_steps).astype(int)
        return np.where(start < self.settle_steps, -1, np.minimum(index, self.strokes - 1))

    def contact_steps(self) -> np.ndarray:
        """Steps of the contact samples inside the steady window (the dumps write every
        ``contact_every`` steps, also when nothing touches)."""
        first = int(math.ceil((self.steady_start_step + 1) / self.contact_every)) * self.contact_every
        return np.arange(first, self.total_steps + 1, self.contact_every)


def read_timeseries(path: Path, schedule: Schedule) -> pd.DataFrame:
    """The deck's window-averaged time series with SI column names and derived columns:
    ``F_normal_N`` (flat + bumps), ``F_friction_N`` (opposing the motion), ``stroke``, ``steady``."""
    raw = read_table_file(path)
    missing = [c for c in TIMESERIES_COLUMNS if c not in raw.columns]
    if missing:
        raise ParseError(f"{path}: missing time series columns {missing}")
    ts = raw.rename(columns=TIMESERIES_COLUMNS)[list(TIMESERIES_COLUMNS.values())].copy()
    ts = ts.drop_duplicates(subset="step", keep="last").sort_values("step").reset_index(drop=True)
    ts["step"] = ts["step"].astype(int)
    ts["F_normal_N"] = ts["Fz_wall_N"] + ts["Fz_bumps_N"]
    direction = np.sign(ts["vy_m_per_s"].to_numpy())
    ts["F_friction_N"] = -(ts["Fy_wall_N"] + ts["Fy_bumps_N"]) * direction
    ts["stroke"] = schedule.stroke_of_step(ts["step"].to_numpy())
    ts["steady"] = (ts["step"] - schedule.sample_every >= schedule.steady_start_step) & (direction != 0)
    return ts


def force_metrics(ts: pd.DataFrame) -> dict[str, float]:
    """Time-averaged forces over the steady window."""
    st = ts[ts["steady"]]
    if st.empty:
        raise ParseError("the time series has no steady samples (run shorter than two strokes?)")
    normal = st["F_normal_N"]
    friction = st["F_friction_N"]
    drive = -st["F_drive_N"] * np.sign(st["vy_m_per_s"])
    n_mean = float(normal.mean())
    return {
        "normal_force_total_mean_N": n_mean,
        "normal_force_flat_mean_N": float(st["Fz_wall_N"].mean()),
        "normal_force_bumps_mean_N": float(st["Fz_bumps_N"].mean()),
        "normal_force_std_N": float(normal.std(ddof=0)),
        "normal_force_max_N": float(normal.max()),
        "normal_force_min_N": float(normal.min()),
        "friction_force_mean_N": float(friction.mean()),
        "friction_coefficient": float(friction.mean()) / n_mean if n_mean > 0 else math.nan,
        "drive_force_mean_N": float(drive.mean()),
        "load_plate_force_mean_N": float(st["F_load_N"].mean()),
        "sliding_distance_m": float(np.abs(st["vy_m_per_s"]).mean() * steady_duration(ts)),
        "steady_time_s": steady_duration(ts),
    }


def steady_duration(ts: pd.DataFrame) -> float:
    """Length of the steady window [s] (steady windows x window length)."""
    st = ts[ts["steady"]]
    if len(ts) < 2:
        return 0.0
    window = float(np.median(np.diff(ts["t_s"].to_numpy())))
    return window * len(st)


#: zero padding of the displacement spectrum (x its length): the peak found between bins; the
#: report's plotted spectrum uses the same, so its labelled peak is vibration_frequency_Hz
SPECTRUM_ZERO_PAD = 8


def amplitude_spectrum(time_s: Sequence[float], values: Sequence[float], pad: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Single-sided amplitude spectrum of a uniformly sampled signal (mean removed, Hann window):
    the one spectrum of the stalk's displacement (`vibration` finds its peak, the report plots it).

    The window's coherent gain is divided out, so a sine of amplitude A on a frequency bin shows
    a peak of height A. ``pad`` > 1 zero-pads to ``pad`` x the length: the same spectrum
    interpolated between bins, so an off-bin peak shows at its frequency (as the metric
    `vibration_frequency_Hz` finds it, SPECTRUM_ZERO_PAD x padded). Returns (frequency [Hz],
    amplitude [units of `values`]).
    """
    if not (isinstance(pad, int) and 1 <= pad <= 64):
        raise DataError(f"spectrum: pad = {pad!r}: must be an integer in [1, 64]")
    t = np.asarray(time_s, float)
    x = np.asarray(values, float)
    if t.ndim != 1 or t.shape != x.shape:
        raise DataError(f"spectrum: time and values must be 1-D of equal length, got {t.shape} and {x.shape}")
    if t.size < 8:
        raise DataError(f"spectrum: need at least 8 samples, got {t.size}")
    if not (np.isfinite(t).all() and np.isfinite(x).all()):
        raise DataError("spectrum: time or values contain NaN/inf")
    dt = np.diff(t)
    step = float(np.median(dt))
    if step <= 0 or np.max(np.abs(dt - step)) > 1e-6 * step:
        raise DataError(f"spectrum: samples must be uniformly spaced in time (median step {step:g} s)")
    return _hann_amplitude(x - x.mean(), step, pad)


def _hann_amplitude(x: np.ndarray, step_s: float, pad: int) -> tuple[np.ndarray, np.ndarray]:
    """The amplitude spectrum of an already centred signal (no checks): periodic Hann window,
    coherent gain divided out, single-sided."""
    from scipy import signal  # here, not at import: scipy.signal costs seconds a rerun never needs

    window = signal.get_window("hann", x.size, fftbins=True)  # periodic Hann: exact for on-bin tones
    n = pad * x.size
    spectrum = np.abs(np.fft.rfft(x * window, n=n)) / window.sum()
    spectrum[1:] *= 2.0
    if n % 2 == 0:
        spectrum[-1] /= 2.0  # the Nyquist bin has no mirror image
    return np.fft.rfftfreq(n, step_s), spectrum


def _amplitude_to_psd(amplitude: np.ndarray, samples: int, n_fft: int, fs_Hz: float) -> np.ndarray:
    """The single-sided power spectral density (scipy.signal.periodogram's: Hann window, density
    scaling) of the amplitude spectrum `_hann_amplitude` gives for `samples` samples, `n_fft` long."""
    from scipy import signal

    window = signal.get_window("hann", samples, fftbins=True)
    magnitude = amplitude * window.sum()  # |FFT|, x 2 in the bins with a mirror image
    psd = magnitude**2 / (fs_Hz * float(np.sum(window**2)))
    psd[1 : -1 if n_fft % 2 == 0 else None] /= 2.0  # (2|X|)^2 / 2: the periodogram doubles |X|^2 there
    return psd


def spectral_resolution_Hz(t_s: np.ndarray) -> float:
    """Frequency resolution of a spectrum of samples at times ``t_s``: 1 / the window's length."""
    sample_rate_Hz = 1.0 / float(np.median(np.diff(t_s)))
    return sample_rate_Hz / len(t_s)


def vibration(t_s: np.ndarray, z_m: np.ndarray, min_frequency_Hz: float = 0.0) -> tuple[float, float, pd.DataFrame]:
    """(amplitude [m], dominant frequency [Hz], spectrum) of a displacement signal.

    Amplitude: sqrt(2) x the standard deviation about a linear trend; frequency: the peak above
    ``min_frequency_Hz`` (and above the lowest bin) of the amplitude spectrum about that trend,
    zero-padded SPECTRUM_ZERO_PAD x (`amplitude_spectrum`'s, the one the report plots); spectrum:
    the same as a power spectral density (the run's spectrum.csv)."""
    t_s, z_m = np.asarray(t_s, float), np.asarray(z_m, float)
    if len(z_m) < 8:
        return math.nan, math.nan, pd.DataFrame({"frequency_Hz": [], "psd_m2_per_Hz": []})
    from scipy import signal

    detrended = signal.detrend(z_m, type="linear")
    amplitude = float(math.sqrt(2.0) * np.std(detrended))
    fs = 1.0 / float(np.median(np.diff(t_s)))
    freq, amp = _hann_amplitude(detrended, 1.0 / fs, SPECTRUM_ZERO_PAD)
    psd = _amplitude_to_psd(amp, len(z_m), SPECTRUM_ZERO_PAD * len(z_m), fs)
    valid = freq > max(min_frequency_Hz, spectral_resolution_Hz(t_s))
    frequency = float(freq[valid][np.argmax(psd[valid])]) if valid.any() and psd[valid].max() > 0 else math.nan
    if amplitude < NO_VIBRATION_M:
        frequency = 0.0  # nothing moves (smooth plate): no dominant frequency
    return amplitude, frequency, pd.DataFrame({"frequency_Hz": freq, "psd_m2_per_Hz": psd})


def vibration_metrics(ts: pd.DataFrame, schedule: Schedule) -> tuple[dict[str, float], pd.DataFrame]:
    """Vibration of the tracked sphere and of the stalk's centre of mass over the steady window."""
    st = ts[ts["steady"]]
    stroke_frequency = 1.0 / (2.0 * schedule.stroke_steps * schedule.timestep_s) if schedule.stroke_steps else 0.0
    amp, freq, spectrum = vibration(st["t_s"].to_numpy(), st["z_track_m"].to_numpy(), stroke_frequency)
    amp_com, freq_com, spec_com = vibration(st["t_s"].to_numpy(), st["z_com_m"].to_numpy(), stroke_frequency)
    spectrum = spectrum.rename(columns={"psd_m2_per_Hz": "psd_track_m2_per_Hz"})
    if len(spec_com):
        spectrum["psd_com_m2_per_Hz"] = spec_com["psd_m2_per_Hz"].to_numpy()
    t = st["t_s"].to_numpy()
    # the spectrum's resolution (a peak frequency means nothing finer); no spectrum below 8 samples
    resolution = spectral_resolution_Hz(t) if len(t) >= 8 else math.nan
    return (
        {
            "vibration_amplitude_m": amp,
            "vibration_frequency_Hz": freq,
            "vibration_frequency_resolution_Hz": resolution,
            "vibration_com_amplitude_m": amp_com,
            "vibration_com_frequency_Hz": freq_com,
            "stroke_frequency_Hz": stroke_frequency,
        },
        spectrum,
    )


# --------------------------------------------------------------------------------------------
# contacts
# --------------------------------------------------------------------------------------------

CONTACT_COLUMNS = (
    "step",
    "atom",
    "body",
    "triangle",
    "fn_N",
    "f_N",
    "nx",
    "ny",
    "nz",
    "cx_m",
    "cy_m",
    "cz_m",
    "slip_m_per_s",
    "vrel_m_per_s",
    "vn_m_per_s",
)


def _tangential(v: np.ndarray, n: np.ndarray) -> np.ndarray:
    return v - np.sum(v * n, axis=1)[:, None] * n


def _omega_lookup(atoms: pd.DataFrame | None) -> dict[tuple[int, int], np.ndarray] | None:
    if atoms is None or "omegax" not in atoms.columns:
        return None
    keys = zip(atoms["timestep"].astype(int), atoms["id"].astype(int))
    values = atoms[["omegax", "omegay", "omegaz"]].to_numpy()
    return dict(zip(keys, values))


def _omega(lookup: dict | None, steps: np.ndarray, atoms: np.ndarray) -> np.ndarray:
    if lookup is None:
        return np.zeros((len(steps), 3))
    return np.array([lookup.get((int(s), int(a)), np.zeros(3)) for s, a in zip(steps, atoms)]).reshape(-1, 3)


def flat_contacts(atoms: pd.DataFrame, radius_m: float, omega: dict | None) -> pd.DataFrame:
    """Contacts with the flat primitive plane z = 0, from the per-atom wall-force dump."""
    f = atoms[["f_force_wbot[1]", "f_force_wbot[2]", "f_force_wbot[3]"]].to_numpy()
    touching = f[:, 2] != 0.0
    a = atoms[touching]
    f = f[touching]
    steps, ids = a["timestep"].to_numpy().astype(int), a["id"].to_numpy().astype(int)
    v = a[["vx", "vy", "vz"]].to_numpy()
    w = _omega(omega, steps, ids)
    n = np.tile([0.0, 0.0, 1.0], (len(a), 1))
    v_contact = v + np.cross(w, -radius_m * n)
    slip = np.linalg.norm(_tangential(v_contact, n), axis=1)
    return pd.DataFrame(
        {
            "step": steps,
            "atom": ids,
            "body": 0,
            "triangle": -1,
            "fn_N": f[:, 2],
            "f_N": np.linalg.norm(f, axis=1),
            "nx": n[:, 0],
            "ny": n[:, 1],
            "nz": n[:, 2],
            "cx_m": a["x"].to_numpy(),
            "cy_m": a["y"].to_numpy(),
            "cz_m": np.zeros(len(a)),
            "slip_m_per_s": slip,
            "vrel_m_per_s": np.linalg.norm(v_contact, axis=1),
            "vn_m_per_s": v[:, 2],
        }
    )


def bump_contacts(
    pairs: pd.DataFrame,
    n_stalk: int,
    radius_m: float,
    bump_radius_m: float,
    omega: dict | None,
    n_bumps: int | None = None,
) -> pd.DataFrame:
    """Contacts of stalk spheres with fixed bump spheres, from the pair/gran/local dump (atom ids:
    stalk 1..n_stalk, bumps the next n_bumps; pairs with other atoms, e.g. grit, are left out)."""
    c = pairs
    col = lambda k: c[f"c_cpair[{k}]"].to_numpy()  # noqa: E731
    id_i, id_j = col(13).astype(int), col(14).astype(int)
    xi = np.column_stack([col(1), col(2), col(3)])
    xj = np.column_stack([col(4), col(5), col(6)])
    vi = np.column_stack([col(7), col(8), col(9)])
    vj = np.column_stack([col(10), col(11), col(12)])
    stalk_first = id_i <= n_stalk
    keep = stalk_first ^ (id_j <= n_stalk)  # exactly one stalk atom
    if n_bumps is not None:  # and the other one a bump (not e.g. a grit particle)
        other = np.where(stalk_first, id_j, id_i)
        keep &= (other > n_stalk) & (other <= n_stalk + n_bumps)
    s_id = np.where(stalk_first, id_i, id_j)
    b_id = np.where(stalk_first, id_j, id_i)
    xs, xb = np.where(stalk_first[:, None], xi, xj), np.where(stalk_first[:, None], xj, xi)
    vs = np.where(stalk_first[:, None], vi, vj)
    d = xs - xb
    n = d / np.linalg.norm(d, axis=1)[:, None]
    fn = np.linalg.norm(np.column_stack([col(19), col(20), col(21)]), axis=1)
    f = np.linalg.norm(np.column_stack([col(16), col(17), col(18)]), axis=1)
    steps = c["timestep"].to_numpy().astype(int)
    w = _omega(omega, steps, s_id)
    v_contact = vs + np.cross(w, -radius_m * n)
    slip = np.linalg.norm(_tangential(v_contact, n), axis=1)
    point = xb + bump_radius_m * n
    frame = pd.DataFrame(
        {
            "step": steps,
            "atom": s_id,
            "body": b_id - n_stalk,
            "triangle": -1,
            "fn_N": fn,
            "f_N": f,
            "nx": n[:, 0],
            "ny": n[:, 1],
            "nz": n[:, 2],
            "cx_m": point[:, 0],
            "cy_m": point[:, 1],
            "cz_m": point[:, 2],
            "slip_m_per_s": slip,
            "vrel_m_per_s": np.linalg.norm(v_contact, axis=1),
            "vn_m_per_s": np.sum(v_contact * n, axis=1),
        }
    )
    return frame[keep].reset_index(drop=True)


def mesh_contacts(
    wall: pd.DataFrame, body_of_triangle: np.ndarray, radius_m: float, omega: dict | None
) -> pd.DataFrame:
    """Contacts of stalk spheres with the plate mesh, from the wall/gran/local dump (columns
    1-3 wall contact point, 4-6 particle, 7-9 wall velocity, 10-12 particle velocity, 13 mesh,
    14 triangle, 15 atom, 16-18 force, 19-21 normal force)."""
    c = wall
    col = lambda k: c[f"c_cwall[{k}]"].to_numpy()  # noqa: E731
    tri = col(14).astype(int)
    atom = col(15).astype(int)
    fnv = np.column_stack([col(19), col(20), col(21)])
    fn = np.linalg.norm(fnv, axis=1)
    n = np.divide(fnv, fn[:, None], out=np.tile([0.0, 0.0, 1.0], (len(c), 1)), where=fn[:, None] > 0)
    v_rel = np.column_stack([col(10), col(11), col(12)]) - np.column_stack([col(7), col(8), col(9)])
    steps = c["timestep"].to_numpy().astype(int)
    w = _omega(omega, steps, atom)
    v_contact = v_rel + np.cross(w, -radius_m * n)
    slip = np.linalg.norm(_tangential(v_contact, n), axis=1)
    xp = np.column_stack([col(4), col(5), col(6)])
    point = xp - radius_m * n
    body = np.asarray(body_of_triangle)[np.clip(tri, 0, len(body_of_triangle) - 1)]
    return pd.DataFrame(
        {
            "step": steps,
            "atom": atom,
            "body": body,
            "triangle": tri,
            "fn_N": fn,
            "f_N": np.linalg.norm(np.column_stack([col(16), col(17), col(18)]), axis=1),
            "nx": n[:, 0],
            "ny": n[:, 1],
            "nz": n[:, 2],
            "cx_m": point[:, 0],
            "cy_m": point[:, 1],
            "cz_m": point[:, 2],
            "slip_m_per_s": slip,
            "vrel_m_per_s": np.linalg.norm(v_contact, axis=1),
            "vn_m_per_s": np.sum(v_contact * n, axis=1),
        }
    )


def read_contacts(
    folder: Path, setup: Mapping[str, Any], body_of_triangle: np.ndarray, files: Mapping[str, str]
) -> pd.DataFrame:
    """All sampled contacts of a run as one table (CONTACT_COLUMNS), from whichever dumps its
    representation writes (flat plane + bump spheres, or the plate mesh)."""
    radius = float(setup["stalk_sphere_radius_m"])
    atoms = read_dump_custom(folder / files["atoms"])
    omega = _omega_lookup(atoms)
    parts = []
    if setup["representation"] == "mesh":
        parts.append(mesh_contacts(read_dump_local(folder / files["wall"]), body_of_triangle, radius, omega))
    else:
        parts.append(flat_contacts(atoms, radius, omega))
        if int(setup["n_bump_atoms"]) > 0:
            parts.append(
                bump_contacts(
                    read_dump_local(folder / files["pair"]),
                    int(setup["n_stalk_atoms"]),
                    radius,
                    float(setup["bump_radius_m"]),
                    omega,
                    int(setup["n_bump_atoms"]),
                )
            )
    frame = (
        pd.concat([p for p in parts if len(p)], ignore_index=True)
        if any(len(p) for p in parts)
        else pd.DataFrame(columns=list(CONTACT_COLUMNS))
    )
    return frame.drop_duplicates(subset=["step", "atom", "body", "triangle"]).reset_index(drop=True)


def contact_pairs(contacts: pd.DataFrame) -> pd.DataFrame:
    """One row per (step, stalk sphere, body): mesh triangles of the same bump merged (forces
    added)."""
    if contacts.empty:
        return contacts.assign(n_elements=[])
    grouped = contacts.groupby(["step", "atom", "body"], as_index=False).agg(
        fn_N=("fn_N", "sum"), n_elements=("fn_N", "size")
    )
    return grouped


def _flat_patches(slices: np.ndarray) -> int:
    """Number of runs of consecutive slice indices (contiguous stretches of line contact)."""
    if len(slices) == 0:
        return 0
    u = np.unique(slices)
    return int(1 + np.count_nonzero(np.diff(u) > 1))


def contact_metrics(
    contacts: pd.DataFrame,
    steps: np.ndarray,
    bottom_ids: np.ndarray,
    slice_of_atom: np.ndarray | None = None,
    columns_x_m: np.ndarray | None = None,
) -> tuple[dict[str, float], pd.DataFrame]:
    """Contact numbers, per-contact force and contact time fraction over the sampled steps;
    also a per-sample table (step, contacts, patches, flat, bumps, forces from the contacts).

    Two counts: ``contacts`` = (stalk sphere, body) pairs (what the engine sees; depends on the
    stalk's discretisation) and ``patches`` = contact patches: each bump touched counts once and
    the flat plate counts once per contiguous stretch of touching slices (independent of the
    discretisation, a real stalk's contact count).  The contact time fraction is taken over the
    bump columns under the stalk (``columns_x_m``: the distinct x of the bumps within the
    stalk's length; a contact engages the column nearest its contact point) if given, over the
    whole stalk if the array is empty (smooth plate), else over the spheres in ``bottom_ids``."""
    steps = np.asarray(steps, dtype=int)
    sel = contacts[contacts["step"].isin(steps)]
    pairs = contact_pairs(sel)
    n_samples = len(steps)
    per_step = pd.DataFrame({"step": steps})
    if len(pairs):
        agg = pairs.groupby("step").agg(contacts=("fn_N", "size"), normal_force_N=("fn_N", "sum"))
        flat = (
            pairs[pairs["body"] == 0]
            .groupby("step")
            .agg(contacts_flat=("fn_N", "size"), normal_force_flat_N=("fn_N", "sum"))
        )
        bump = (
            pairs[pairs["body"] > 0]
            .groupby("step")
            .agg(
                contacts_bumps=("fn_N", "size"), normal_force_bumps_N=("fn_N", "sum"), patches_bumps=("body", "nunique")
            )
        )
        per_step = (
            per_step.merge(agg, on="step", how="left")
            .merge(flat, on="step", how="left")
            .merge(bump, on="step", how="left")
        )
        if slice_of_atom is not None:
            sl = np.asarray(slice_of_atom, dtype=int)
            flat_pairs = pairs[pairs["body"] == 0]
            runs = {
                int(step): _flat_patches(sl[g["atom"].to_numpy().astype(int) - 1])
                for step, g in flat_pairs.groupby("step")
            }
            per_step["patches_flat"] = per_step["step"].map(runs)
        else:
            per_step["patches_flat"] = (per_step.get("contacts_flat", 0) > 0).astype(float)
    for column in (
        "contacts",
        "normal_force_N",
        "contacts_flat",
        "normal_force_flat_N",
        "contacts_bumps",
        "normal_force_bumps_N",
        "patches_flat",
        "patches_bumps",
    ):
        if column not in per_step:
            per_step[column] = 0.0
        per_step[column] = per_step[column].fillna(0.0)
    per_step["patches"] = per_step["patches_flat"] + per_step["patches_bumps"]
    total_contacts = float(per_step["contacts"].sum())
    total_patches = float(per_step["patches"].sum())
    total_force = float(per_step["normal_force_N"].sum())
    bottom = np.asarray(bottom_ids, dtype=int)
    if columns_x_m is not None and len(sel):
        cols = np.sort(np.asarray(columns_x_m, dtype=float))
        if len(cols):
            nearest = np.argmin(np.abs(sel["cx_m"].to_numpy()[:, None] - cols[None, :]), axis=1)
        else:
            nearest = np.zeros(len(sel), dtype=int)
        touched = pd.DataFrame({"step": sel["step"].to_numpy(), "column": nearest}).drop_duplicates()
        fraction = len(touched) / (max(len(cols), 1) * n_samples) if n_samples else math.nan
    elif len(pairs):
        touched = pairs[pairs["atom"].isin(bottom)].drop_duplicates(subset=["step", "atom"])
        fraction = len(touched) / (len(bottom) * n_samples) if n_samples and len(bottom) else math.nan
    else:
        fraction = 0.0 if n_samples else math.nan
    mean = (lambda c: float(per_step[c].mean())) if n_samples else (lambda c: math.nan)
    metrics = {
        "contacts_mean": mean("contacts"),
        "contacts_flat_mean": mean("contacts_flat"),
        "contacts_bumps_mean": mean("contacts_bumps"),
        "contact_patches_mean": mean("patches"),
        "normal_force_per_contact_mean_N": total_force / total_contacts if total_contacts else math.nan,
        "normal_force_per_patch_mean_N": total_force / total_patches if total_patches else math.nan,
        "normal_force_contacts_mean_N": mean("normal_force_N"),
        "contact_time_fraction": float(fraction),
        "bumps_touched": float(pairs.loc[pairs["body"] > 0, "body"].nunique()) if len(pairs) else 0.0,
        "contact_samples": float(n_samples),
    }
    return metrics, per_step


# --------------------------------------------------------------------------------------------
# support metrics that mean the same on both plates
# --------------------------------------------------------------------------------------------


def prescribed_axis_y_m(schedule: Schedule, steps: np.ndarray, y_start_m: float) -> np.ndarray:
    """y of the stalk's axis at the given steps: every sphere moves at the prescribed +v, -v, ...
    one stroke each after settling (the first stroke in +y), so the axis position is exact."""
    steps = np.asarray(steps, dtype=float)
    sliding = np.clip(steps - schedule.settle_steps, 0.0, schedule.strokes * schedule.stroke_steps)
    full, part = np.divmod(sliding, schedule.stroke_steps)
    # completed strokes alternate +1, -1: their sum is 1 for an odd count, 0 for an even one
    net_strokes = np.where(full % 2 == 1, 1.0, 0.0) * schedule.stroke_steps + np.where(full % 2 == 0, part, -part)
    return y_start_m + net_strokes * schedule.timestep_s * schedule.speed_m_per_s


def rigid_ride_height_m(
    axis_y_m: np.ndarray, bump_centres_m: np.ndarray, bump_radius_m: float, stalk_radius_m: float
) -> np.ndarray:
    """Axis height of a rigid straight horizontal cylinder (radius R_s, along x) resting on the
    highest support at each axis position y: the flat plate (R_s) or a bump."""
    y = np.asarray(axis_y_m, float)[:, None]
    centres = np.asarray(bump_centres_m, float).reshape(-1, 3)
    d2 = (y - centres[None, :, 1]) ** 2
    reach2 = (stalk_radius_m + bump_radius_m) ** 2
    height = np.where(d2 < reach2, centres[None, :, 2] + np.sqrt(np.clip(reach2 - d2, 0.0, None)), -np.inf)
    return np.maximum(stalk_radius_m, height.max(axis=1, initial=-np.inf))


def rigid_stalk_contacts(
    axis_y_m: np.ndarray,
    bump_centres_m: np.ndarray,
    bump_radius_m: float,
    stalk_radius_m: float,
    tolerance_m: float = 1.0e-9,
) -> np.ndarray:
    """(samples x bumps) booleans: which bumps carry a rigid, straight, horizontal cylinder of
    radius R_s lying along x at each axis position y (the geometric baseline).  The cylinder
    resting on bump b (centre (y_b, z_b), radius R_b) has its axis at z_b + sqrt((R_s + R_b)^2 -
    d^2), d = |y - y_b|; it rests at the highest of these and the flat plate's R_s; the bumps
    within ``tolerance_m`` of that height touch."""
    y = np.asarray(axis_y_m, float)[:, None]
    centres = np.asarray(bump_centres_m, float).reshape(-1, 3)
    d2 = (y - centres[None, :, 1]) ** 2
    reach2 = (stalk_radius_m + bump_radius_m) ** 2
    height = np.where(d2 < reach2, centres[None, :, 2] + np.sqrt(np.clip(reach2 - d2, 0.0, None)), -np.inf)
    rest = rigid_ride_height_m(axis_y_m, centres, bump_radius_m, stalk_radius_m)
    return height >= rest[:, None] - tolerance_m


def support_metrics(
    contacts: pd.DataFrame,
    steps: np.ndarray,
    axis_y_m: np.ndarray,
    bump_centres_m: np.ndarray,
    bump_radius_m: float,
    stalk_radius_m: float,
    stalk_half_length_m: float,
    bin_centres_x_m: np.ndarray,
) -> dict[str, float]:
    """Contact-time metrics with one definition on both plates.

    * ``airborne_fraction``: fraction of the steady contact samples in which the stalk touches
      nothing at all (flat plate or bump);
    * ``contact_time_fraction``: fraction of (support bin, sample) pairs in which the bin carries
      the stalk - the stalk's length is split into bins centred on ``bin_centres_x_m`` (the bump
      columns on a bumped plate; bins of the same width on a smooth one) and a bin carries the
      stalk when any contact point (flat or bump) lies in it (nearest centre);
    * ``bump_duty_cycle``: fraction of (bump, sample) pairs with the bump in reach (horizontal
      distance from the axis below R_s + R_b, within the stalk's length) in which it touches;
    * ``*_rigid``: the same two for a rigid straight cylinder on the same trajectory
      (`rigid_stalk_contacts`): the pure hexagonal geometry, against which lift-off and
      bending are judged; ``vibration_rigid_amplitude_m``: sqrt(2) x the standard deviation of
      that cylinder's ride height (`rigid_ride_height_m`), the geometric baseline of the
      vibration amplitude (0 on a smooth plate).
    """
    steps = np.asarray(steps, dtype=int)
    n = len(steps)
    sel = contacts[contacts["step"].isin(steps)]
    touching_steps = set(sel["step"].astype(int))
    out: dict[str, float] = {"airborne_fraction": 1.0 - len(touching_steps) / n if n else math.nan}
    bins = np.sort(np.asarray(bin_centres_x_m, dtype=float))
    if n and len(bins):
        b = np.argmin(np.abs(sel["cx_m"].to_numpy()[:, None] - bins[None, :]), axis=1)
        engaged = pd.DataFrame({"step": sel["step"].to_numpy(), "bin": b}).drop_duplicates()
        out["contact_time_fraction"] = len(engaged) / (len(bins) * n)
    else:
        out["contact_time_fraction"] = math.nan
    centres = np.asarray(bump_centres_m, float).reshape(-1, 3)
    inside = np.abs(centres[:, 0]) <= stalk_half_length_m
    centres_in = centres[inside]
    ids_in = np.flatnonzero(inside) + 1  # body ids of the bumps within the stalk's length
    if not n or not len(centres_in):
        out.update(
            bump_duty_cycle=math.nan,
            bump_duty_cycle_rigid=math.nan,
            vibration_rigid_amplitude_m=0.0,
            contact_time_fraction_rigid=1.0 if n and len(bins) else math.nan,
        )
        return out
    y = np.asarray(axis_y_m, float)
    in_reach = np.abs(y[:, None] - centres_in[None, :, 1]) < stalk_radius_m + bump_radius_m
    step_index = {int(s): i for i, s in enumerate(steps)}
    body_index = {int(bid): j for j, bid in enumerate(ids_in)}
    touched = np.zeros_like(in_reach)
    bumps = sel[sel["body"] > 0][["step", "body"]].drop_duplicates()
    for s, bid in zip(bumps["step"].astype(int), bumps["body"].astype(int)):
        if bid in body_index:
            touched[step_index[s], body_index[bid]] = True
    rigid = rigid_stalk_contacts(y, centres_in, bump_radius_m, stalk_radius_m)
    ride = rigid_ride_height_m(y, centres_in, bump_radius_m, stalk_radius_m)
    out["vibration_rigid_amplitude_m"] = float(math.sqrt(2.0) * np.std(ride))
    reach = in_reach.sum()
    out["bump_duty_cycle"] = float((touched & in_reach).sum() / reach) if reach else math.nan
    out["bump_duty_cycle_rigid"] = float((rigid & in_reach).sum() / reach) if reach else math.nan
    column = (
        np.argmin(np.abs(centres_in[:, 0][:, None] - bins[None, :]), axis=1)
        if len(bins)
        else np.zeros(len(centres_in), int)
    )
    rigid_bins = np.zeros((n, max(len(bins), 1)), dtype=bool)
    for j, c in enumerate(column):
        rigid_bins[:, c] |= rigid[:, j]
    out["contact_time_fraction_rigid"] = float(rigid_bins.mean())
    return out


def support_bins_x_m(columns_x_m: np.ndarray, stalk_half_length_m: float, bin_width_m: float) -> np.ndarray:
    """Bin centres of `support_metrics`: the bump columns if there are any, else bins of
    ``bin_width_m`` covering the stalk (centred on x = 0, as the lattice's central column)."""
    columns = np.asarray(columns_x_m, dtype=float)
    if len(columns):
        return columns
    k = int(math.floor(stalk_half_length_m / bin_width_m + 0.5))
    return np.arange(-k, k + 1) * bin_width_m


#: measured (docs/sliding.md, bench/wear_discretisation.py): the vibration amplitude and frequency
#: of the tracked sphere move by more than 10 % between 3, 6 and 12 strands - reported with this
#: flag set (1.0) in metrics.json; quote them with stalk.strands and sliding.slice_spacing_mm
VIBRATION_DISCRETISATION_DEPENDENT = True
#: stalk representations whose vibration converged (docs/round-stalk.md section 6, bench/
#: wear_discretisation.py --rigid): rigid slices at 0.5 and 0.25 mm, 3 and 6 anchors move the
#: amplitude by 0.5 % and the frequency by 0.4 %, and match the rigid cylinder's ride within 1 %
VIBRATION_CONVERGED_REPRESENTATIONS = frozenset({"rigid_slices"})


def run_support_metrics(
    contacts: pd.DataFrame, steps: np.ndarray, schedule: Schedule, setup: Mapping[str, Any]
) -> dict[str, float]:
    """`support_metrics` of a sliding run from its set-up (the prescribed axis path, the bump
    centres, the stalk's contact radius and the support bins), plus the vibration flag."""
    half_length = float(setup["stalk_length_m"]) / 2
    bins = support_bins_x_m(
        np.asarray(setup.get("contact_columns_x_m", []), dtype=float), half_length, float(setup["contact_bin_width_m"])
    )
    out = support_metrics(
        contacts,
        steps,
        prescribed_axis_y_m(schedule, steps, float(setup["y_start_m"])),
        np.asarray(setup["bump_centres_m"], dtype=float),
        float(setup.get("bump_radius_m") or 0.0),
        float(setup["stalk_contact_radius_m"]),
        half_length,
        bins,
    )
    converged = setup.get("stalk_representation", "truss") in VIBRATION_CONVERGED_REPRESENTATIONS
    out["vibration_discretisation_dependent"] = 1.0 if VIBRATION_DISCRETISATION_DEPENDENT and not converged else 0.0
    return out
