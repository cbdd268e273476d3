"""Analytic Hertz contact analysis (paper Fig. 7): inputs of `bionic hertz`.

The stalk's radius comes from `stalk.outer_diameter_mm`, the stalk's and the steel's elastic
constants from `materials`; this section holds the load, the contact length, the grain and the
bump-radius sweep. See docs/hertz.md for definitions.
"""

from __future__ import annotations

from pydantic import model_validator

from bionic.study.base import Section, field


class HertzSection(Section):
    """Stalk (cylinder) and grain (ellipsoid) pressed on a flat plate or a single spherical bump."""

    load_N: float = field(0.5, "normal load Q, the same in every case [N]", gt=0)
    stalk_contact_length_mm: float = field(
        50.0, "length of the stalk's line contact on the flat plate [mm] (the wear test's 50 mm segments)", gt=0
    )
    grain_semi_axes_mm: tuple[float, float, float] = field(
        (3.5, 1.5, 1.0),
        "rice grain ellipsoid semi-axes a >= b >= c [mm]; it rests on its c pole (Table 1 missing)",
    )
    grain_youngs_modulus_Pa: float = field(3.0e8, "rice grain Young's modulus [Pa]", gt=0)
    grain_poisson_ratio: float = field(0.3, "rice grain Poisson ratio", gt=0, lt=0.5)
    bump_radius_min_mm: float = field(
        0.1, "smallest bump radius of the sweep [mm]; R = 0 itself is singular (A -> 0, p0 -> inf)", gt=0
    )
    bump_radius_max_mm: float = field(10.0, "largest bump radius of the sweep [mm]", source="paper 2.3", gt=0)
    bump_radius_points: int = field(100, "number of bump radii in the sweep (evenly spaced)", ge=2, le=5000)

    @model_validator(mode="after")
    def _consistent(self) -> HertzSection:
        a, b, c = self.grain_semi_axes_mm
        if not (a > 0 and b > 0 and c > 0):
            raise ValueError(f"grain_semi_axes_mm = [{a}, {b}, {c}]: every semi-axis must be > 0")
        if not a >= b >= c:
            raise ValueError(f"grain_semi_axes_mm = [{a}, {b}, {c}]: must be ordered a >= b >= c")
        if self.bump_radius_min_mm >= self.bump_radius_max_mm:
            raise ValueError(
                f"bump_radius_min_mm = {self.bump_radius_min_mm}: must be below "
                f"bump_radius_max_mm ({self.bump_radius_max_mm})"
            )
        return self
