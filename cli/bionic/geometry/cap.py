"""A bump's cap worn down from its top: volume from worn depth and back, and the plateau it leaves.

Why its own module: the wear laws (metrics) ask it without the plate's geometry, which imports the
study schema (`geometry.worn` re-exports both for the stage loop).
"""

from __future__ import annotations

import math

import numpy as np


def worn_cap_volume_m3(worn_depth_m: np.ndarray | float, radius_m: float) -> np.ndarray:
    """Volume taken off the top of a bump of radius R worn down by c: pi c^2 (3R - c) / 3."""
    c = np.asarray(worn_depth_m, float)
    return math.pi * c * c * (3.0 * radius_m - c) / 3.0


def plateau_radius_m(radius: float, flattening: float, height_left_m: np.ndarray | float) -> np.ndarray:
    """Radius of the flat top of a bump cap worn down to ``height_left_m`` above the plate (the
    sphere of radius R centred at z = -f cut at z = h): sqrt(R^2 - (h + f)^2); 0 when unworn."""
    h = np.asarray(height_left_m, float)
    return np.sqrt(np.clip(radius * radius - (h + flattening) ** 2, 0.0, None))


def worn_depth_m(volume_m3: np.ndarray | float, radius_m: float, full_height_m: float) -> np.ndarray:
    """Inverse of `worn_cap_volume_m3` on [0, H0] (Newton on the cubic from the small-c guess,
    exact to 1e-12 relative); volumes beyond the whole bump give H0."""
    v = np.clip(np.asarray(volume_m3, float), 0.0, None)
    v_full = float(worn_cap_volume_m3(full_height_m, radius_m))
    c = np.minimum(np.sqrt(v / (math.pi * radius_m)), full_height_m)
    for _ in range(60):
        f = worn_cap_volume_m3(c, radius_m) - np.minimum(v, v_full)
        df = math.pi * c * (2.0 * radius_m - c)
        with np.errstate(divide="ignore", invalid="ignore"):
            step = np.where(df > 0, f / df, 0.0)
        c = np.clip(c - step, 0.0, full_height_m)
        if np.all(np.abs(step) <= 1e-15 * max(full_height_m, 1e-300)):
            break
    return np.where(v >= v_full, full_height_m, c)
