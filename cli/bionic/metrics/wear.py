"""Wear of the bottom plate from the sampled contacts: Archard volume per triangle / bump, mass
loss scaled to the test duration, and Finnie wear (the engine's and the same formula applied to
the contact samples) for comparison.

Archard (paper 2.3): dV = (K / H) Fn |v_slip| dt for each contact, Fn the normal force and
v_slip the tangential relative velocity of the contact points (engine tangential forces are not
used: the facts file shows them unreliable).  The sampled contacts stand for their sampling
interval (``contact_every`` steps): V = (K/H) sum Fn |v_slip| * dt_sample.

Finnie as LIGGGHTS-PUBLIC computes it (mesh module stress, ``wear finnie``): for each contact
whose particle approaches the wall (v_rel . n <= 0) the triangle accumulates
2 k |v_rel| |F| f(gamma) dt / A_tri, with Finnie's angle function f (gamma: the angle of v_rel
to the surface, 0 for pure sliding, so grazing contacts do not wear), k = k_finnie, A_tri the
triangle area.  With k = 1, the sum of wear x area is the "Finnie integral" [N m]; the same
formula applied to the contact samples gives it for the fixed-sphere bumps too (the engine
has Finnie only on meshes).
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from bionic.errors import ParseError
from bionic.units import SECONDS_PER_HOUR


def archard_rates(contacts: pd.DataFrame) -> np.ndarray:
    """Per-contact Archard integrand Fn |v_slip| [N m/s] (compressive normal force only)."""
    return np.clip(contacts["fn_N"].to_numpy(), 0.0, None) * contacts["slip_m_per_s"].to_numpy()


def finnie_angle_factor(sin_gamma: np.ndarray) -> np.ndarray:
    """Finnie's f(gamma): sin(2 gamma) - 3 sin^2(gamma) for tan(gamma) < 1/3, else cos^2(gamma) / 3
    (gamma: impact angle of the relative velocity to the surface; 0 for pure sliding)."""
    sin_g = np.clip(np.asarray(sin_gamma, dtype=float), 0.0, 1.0)
    cos_g = np.sqrt(1.0 - sin_g**2)
    shallow = sin_g < cos_g / 3.0
    return np.where(shallow, 2.0 * sin_g * cos_g - 3.0 * sin_g**2, cos_g**2 / 3.0)


def finnie_rates(contacts: pd.DataFrame, k_finnie: float = 1.0) -> np.ndarray:
    """Per-contact Finnie integrand 2 k |v_rel| |F| f(gamma) on approaching contacts."""
    vrel = contacts["vrel_m_per_s"].to_numpy()
    vn = contacts["vn_m_per_s"].to_numpy()
    with np.errstate(invalid="ignore", divide="ignore"):
        sin_g = np.where(vrel > 0, np.abs(vn) / np.where(vrel > 0, vrel, 1.0), 0.0)
    approaching = vn <= 0.0
    return np.where(approaching, 2.0 * k_finnie * vrel * contacts["f_N"].to_numpy() * finnie_angle_factor(sin_g), 0.0)


def archard_volume_m3(contacts: pd.DataFrame, sample_dt_s: float, archard_K: float, hardness_Pa: float) -> float:
    """Archard wear volume [m^3] of all given contact samples."""
    return float(archard_K / hardness_Pa * archard_rates(contacts).sum() * sample_dt_s)


def per_element_wear(
    contacts: pd.DataFrame,
    triangles: pd.DataFrame,
    triangle_of_contact: np.ndarray,
    sample_dt_s: float,
    archard_K: float,
    hardness_Pa: float,
) -> pd.DataFrame:
    """Per-triangle Archard volume and depth (volume / area), plus contact time, Finnie integral."""
    vol = archard_K / hardness_Pa * archard_rates(contacts) * sample_dt_s
    fin = finnie_rates(contacts) * sample_dt_s
    n = len(triangles)
    idx = np.asarray(triangle_of_contact, dtype=int)
    ok = (idx >= 0) & (idx < n)
    volume = np.bincount(idx[ok], weights=vol[ok], minlength=n)
    finnie = np.bincount(idx[ok], weights=fin[ok], minlength=n)
    touches = np.bincount(idx[ok], minlength=n) * sample_dt_s
    out = triangles.copy()
    out["archard_volume_m3"] = volume
    out["archard_depth_m"] = volume / triangles["area_m2"].to_numpy()
    out["contact_time_s"] = touches
    out["finnie_integral_N_m"] = finnie
    return out


def per_body_wear(
    contacts: pd.DataFrame,
    n_bodies: int,
    sample_dt_s: float,
    archard_K: float,
    hardness_Pa: float,
    centres_xy_m: np.ndarray,
) -> pd.DataFrame:
    """Per-body (0 flat plate, k bump k-1) Archard volume, mean normal force while touched,
    contact time and Finnie integral."""
    body = contacts["body"].to_numpy().astype(int)
    vol = archard_K / hardness_Pa * archard_rates(contacts) * sample_dt_s
    fin = finnie_rates(contacts) * sample_dt_s
    frame = pd.DataFrame({"body": np.arange(n_bodies)})
    frame["x_m"] = np.r_[np.nan, centres_xy_m[:, 0]] if len(centres_xy_m) else [np.nan]
    frame["y_m"] = np.r_[np.nan, centres_xy_m[:, 1]] if len(centres_xy_m) else [np.nan]
    frame["archard_volume_m3"] = np.bincount(body, weights=vol, minlength=n_bodies)[:n_bodies]
    frame["finnie_integral_N_m"] = np.bincount(body, weights=fin, minlength=n_bodies)[:n_bodies]
    frame["contact_samples"] = np.bincount(body, minlength=n_bodies)[:n_bodies]
    frame["normal_impulse_N_s"] = np.bincount(
        body, weights=np.clip(contacts["fn_N"].to_numpy(), 0, None) * sample_dt_s, minlength=n_bodies
    )[:n_bodies]
    return frame


def mass_loss_mg(volume_m3: float, simulated_time_s: float, test_duration_h: float, density_kg_per_m3: float) -> float:
    """Mass loss [mg] over the test duration from the simulated wear rate V / t."""
    if simulated_time_s <= 0:
        return math.nan
    rate = volume_m3 / simulated_time_s
    return float(rate * test_duration_h * SECONDS_PER_HOUR * density_kg_per_m3 * 1.0e6)


def read_vtk_cell_data(path: Path) -> pd.DataFrame:
    """Cell scalars of a legacy ASCII VTK POLYDATA / UNSTRUCTURED_GRID file (the engine's
    `dump mesh/vtk`), one column per scalar field, in cell order."""
    try:
        text = Path(path).read_text(encoding="utf-8", errors="replace")
    except OSError as exc:
        raise ParseError(f"{path}: cannot read ({exc.strerror})") from None
    match = re.search(r"^CELL_DATA\s+(\d+)", text, flags=re.M)
    if not match:
        raise ParseError(f"{path}: no CELL_DATA section")
    n = int(match.group(1))
    tokens = text[match.end() :].split()
    out: dict[str, np.ndarray] = {}
    i = 0
    while i < len(tokens):
        word = tokens[i].upper()
        if word in ("POINT_DATA", "CELL_DATA"):
            break
        if word == "SCALARS":
            name, ncomp = tokens[i + 1], 1
            i += 3
            if i < len(tokens) and tokens[i].isdigit():
                ncomp = int(tokens[i])
                i += 1
            if tokens[i].upper() == "LOOKUP_TABLE":
                i += 2
            values = np.array(tokens[i : i + n * ncomp], dtype=float)
            if len(values) != n * ncomp:
                raise ParseError(f"{path}: field {name} has {len(values)} of {n * ncomp} values")
            out[name] = values if ncomp == 1 else values.reshape(n, ncomp)[:, 0]
            i += n * ncomp
        elif word == "VECTORS":
            name = tokens[i + 1]
            i += 3
            values = np.array(tokens[i : i + 3 * n], dtype=float).reshape(n, 3)
            for k, axis in enumerate("xyz"):
                out[f"{name}_{axis}"] = values[:, k]
            i += 3 * n
        elif word == "FIELD":
            count = int(tokens[i + 2])
            i += 3
            for _ in range(count):
                name, ncomp, ntup = tokens[i], int(tokens[i + 1]), int(tokens[i + 2])
                i += 4
                values = np.array(tokens[i : i + ncomp * ntup], dtype=float)
                out[name] = values if ncomp == 1 else values.reshape(ntup, ncomp)[:, 0]
                i += ncomp * ntup
        else:
            i += 1
    if not out:
        raise ParseError(f"{path}: no cell scalars found")
    return pd.DataFrame(out)


def engine_finnie_integral_N_m(path: Path, areas_m2: np.ndarray | None = None) -> float:
    """The engine's accumulated Finnie wear (k_finnie = 1) as an integral [N m]: the sum over
    triangles of the dumped per-area ``wear`` times the triangle area (the engine's value is
    already integrated over time; measured against `finnie_rates` in tests)."""
    cells = read_vtk_cell_data(path)
    if "wear" not in cells:
        raise ParseError(f"{path}: no 'wear' cell field")
    area = cells["area"].to_numpy() if "area" in cells else np.asarray(areas_m2, dtype=float)
    return float(np.sum(cells["wear"].to_numpy() * area))


def wear_summary(
    contacts: pd.DataFrame, setup: Mapping[str, Any], steady_time_s: float, sample_dt_s: float
) -> dict[str, float]:
    """Archard volume, Finnie integral (post-processed), combined volume and mass loss."""
    K, H = float(setup["archard_K"]), float(setup["hardness_Pa"])
    archard = archard_volume_m3(contacts, sample_dt_s, K, H)
    finnie = float(finnie_rates(contacts).sum() * sample_dt_s)
    weight = float(setup.get("finnie_weight", 0.0))
    combined = archard + weight * K / H * finnie
    rho = float(setup["steel_density_kg_per_m3"])
    duration = float(setup["test_duration_h"])
    return {
        "archard_volume_m3": archard,
        "archard_rate_m3_per_s": archard / steady_time_s if steady_time_s > 0 else math.nan,
        "finnie_integral_N_m": finnie,
        "wear_volume_m3": combined,
        "mass_loss_mg": mass_loss_mg(combined, steady_time_s, duration, rho),
        "archard_mass_loss_mg": mass_loss_mg(archard, steady_time_s, duration, rho),
    }
