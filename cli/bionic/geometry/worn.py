"""The worn plate: how much of each bump is left, as a stage of an evolving-wear test slides on it.

A bump of radius R (sphere centred at z = -f, full height H0 = R - f) that has lost a volume V is
a flat-topped cap: the sphere cut flat at the height h left above the plate, where the worn-away
part is the spherical cap of height c = H0 - h, V = pi c^2 (3R - c) / 3 (wear removes material
where the stalk presses, the top; the flat is what a worn bump in the paper's photographs shows).
Its plateau radius is sqrt(R^2 - (h + f)^2).  `PlateState` holds h per bump (the plate's bump
order); `plate.plate_mesh(..., heights_left_m=state.height_left_m)` turns it into the mesh a stage
slides on.  An unworn state (K = 0, or before the first stage) gives the plate of an ordinary run.

A stage adds the volume each bump lost over its duration (`after`); a bump worn to the plate
stays at h = 0 (what is worn beyond it comes off the flat plate and is counted there by the
caller: `worn_beyond_m3`).  Stage times are log-spaced (`stage_times_s`): the caps change fastest
at the start (a cap's initial Hertz ellipse is gone in minutes, issue 21).
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from bionic.errors import DataError, StudyError
from bionic.geometry.cap import plateau_radius_m, worn_cap_volume_m3, worn_depth_m
from bionic.geometry.plate import PlateGeometry

__all__ = ["PlateState", "stage_times_s", "worn_cap_volume_m3", "worn_depth_m"]


@dataclass(frozen=True)
class PlateState:
    """The height [m] left above the plate of each bump (in the plate's bump order) and the
    elapsed test time [s] the state belongs to."""

    height_left_m: tuple[float, ...]
    time_s: float = 0.0

    @classmethod
    def unworn(cls, plate: PlateGeometry) -> PlateState:
        """Every bump at its full height (the plate of an ordinary run)."""
        return cls(tuple([plate.bump_height_m] * plate.n_bumps), 0.0)

    def check(self, plate: PlateGeometry) -> None:
        """Refuse a state that does not belong to the plate (count, heights within [0, H0])."""
        if len(self.height_left_m) != plate.n_bumps:
            raise StudyError(
                f"plate state: {len(self.height_left_m)} bump heights, the plate has {plate.n_bumps} bumps"
            )
        h = np.asarray(self.height_left_m, float)
        if len(h) and (not np.all(np.isfinite(h)) or h.min() < 0 or h.max() > plate.bump_height_m * (1 + 1e-12)):
            raise StudyError(f"plate state: bump heights must lie in [0, {plate.bump_height_m} m]")

    def is_unworn(self, plate: PlateGeometry) -> bool:
        return all(h >= plate.bump_height_m for h in self.height_left_m)

    def worn_depth_m(self, plate: PlateGeometry) -> np.ndarray:
        """c = H0 - h per bump."""
        return np.clip(plate.bump_height_m - np.asarray(self.height_left_m, float), 0.0, plate.bump_height_m)

    def worn_volume_m3(self, plate: PlateGeometry) -> np.ndarray:
        """Volume each bump has lost."""
        return worn_cap_volume_m3(self.worn_depth_m(plate), plate.bump_radius_m)

    def plateau_radius_m(self, plate: PlateGeometry) -> np.ndarray:
        """Radius of each bump's flat top (0 for an unworn bump)."""
        return np.array(
            [
                plateau_radius_m(plate.bump_radius_m, plate.flattening_m, h) if h < plate.bump_height_m else 0.0
                for h in self.height_left_m
            ]
        )

    def after(
        self, plate: PlateGeometry, stage_volume_m3: Sequence[float] | np.ndarray, duration_s: float
    ) -> PlateState:
        """The state after a stage that took ``stage_volume_m3`` off each bump over ``duration_s``."""
        dv = np.asarray(stage_volume_m3, float)
        if dv.shape != (plate.n_bumps,) or (len(dv) and (not np.all(np.isfinite(dv)) or dv.min() < 0)):
            raise DataError(f"stage volumes: {plate.n_bumps} finite volumes >= 0 needed, got shape {dv.shape}")
        total = self.worn_volume_m3(plate) + dv
        c = worn_depth_m(total, plate.bump_radius_m, plate.bump_height_m)
        h = np.where(c >= plate.bump_height_m, 0.0, plate.bump_height_m - c)
        return PlateState(tuple(float(x) for x in h), self.time_s + float(duration_s))

    def worn_beyond_m3(self, plate: PlateGeometry, stage_volume_m3: Sequence[float] | np.ndarray) -> np.ndarray:
        """Per bump, the part of a stage's volume a bump no longer had (worn flat): the caller
        books it on the flat plate, so the stage's volume is conserved."""
        full = float(worn_cap_volume_m3(plate.bump_height_m, plate.bump_radius_m))
        return np.clip(self.worn_volume_m3(plate) + np.asarray(stage_volume_m3, float) - full, 0.0, None)

    def to_json(self) -> str:
        """The state as a run input file (its bytes are part of the stage run's identity)."""
        return json.dumps({"time_s": self.time_s, "height_left_m": list(self.height_left_m)}, indent=1) + "\n"

    @classmethod
    def from_json(cls, text: str) -> PlateState:
        try:
            data = json.loads(text)
            return cls(tuple(float(h) for h in data["height_left_m"]), float(data["time_s"]))
        except (ValueError, KeyError, TypeError) as exc:
            raise DataError(f"plate state: not a state file ({exc})") from exc


def stage_times_s(duration_s: float, n_stages: int, first_s: float) -> np.ndarray:
    """Boundaries 0 = t_0 < t_1 < ... < t_N = duration of N stages, the first ending at
    ``first_s`` and the rest log-spaced (t_k = first (duration / first)^((k-1)/(N-1))): the caps
    change fastest at the start.  N = 1 is one stage over the whole test."""
    if n_stages < 1:
        raise StudyError(f"wear stages = {n_stages}: must be at least 1")
    if not (0 < first_s <= duration_s and math.isfinite(duration_s)):
        raise StudyError(f"first stage = {first_s} s: must lie in (0, {duration_s} s]")
    if n_stages == 1:
        return np.array([0.0, float(duration_s)])
    inner = first_s * (duration_s / first_s) ** (np.arange(n_stages) / (n_stages - 1))
    inner[-1] = duration_s
    return np.concatenate([[0.0], inner])
