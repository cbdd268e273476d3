"""The experiment menu of `bionic plan` (docs/plan.md): which wear tests a lab could run next.

Each menu test is one plate at one load (and speed), run for the study's test duration and weighed
at every `weighings_h` (interrupted weighing: the specimen is taken out, weighed and put back);
`bionic plan` picks how many specimens of each test (0 .. `replicates_max`) separate every pair
of surviving wear mechanisms.  What the lab cannot set or the model cannot predict is not in the
menu (docs/plan.md says why: stroke, grit dose, washed stalks).
"""

from __future__ import annotations

from typing import Literal

from pydantic import model_validator

from bionic.study.base import Section, field

#: the largest menu the exhaustive allocation search accepts: (replicates_max + 1) ** tests
MAX_ALLOCATIONS = 20_000


class PlanTest(Section):
    """One test of the menu: a plate at a load and speed (None: the study's value)."""

    plate_kind: Literal["smooth", "bumped"] = field("bumped", "smooth or bumped plate")
    bump_diameter_mm: float | None = field(None, "bump diameter D [mm] of a bumped plate", gt=0, le=30)
    bump_spacing_mm: float | None = field(None, "bump spacing S [mm] of a bumped plate", gt=0, le=30)
    load_N: float | None = field(None, "normal load [N] (None: sliding.load_N)", ge=1e-4, le=1e3)
    speed_mm_per_s: float | None = field(None, "sliding speed [mm/s] (None: sliding.speed_mm_per_s)", ge=1e-3, le=1e4)

    @model_validator(mode="after")
    def _plate(self) -> PlanTest:
        geometry = (self.bump_diameter_mm, self.bump_spacing_mm)
        if self.plate_kind == "bumped" and None in geometry:
            raise ValueError("bump_diameter_mm and bump_spacing_mm: a bumped plate needs both")
        if self.plate_kind == "smooth" and geometry != (None, None):
            raise ValueError("bump_diameter_mm: a smooth plate has no bumps (leave D and S out)")
        return self


def _default_tests() -> list[PlanTest]:
    return [
        PlanTest(plate_kind="smooth"),
        PlanTest(plate_kind="bumped", bump_diameter_mm=2.975, bump_spacing_mm=1.0),
        PlanTest(plate_kind="bumped", bump_diameter_mm=2.0, bump_spacing_mm=3.0),
        PlanTest(plate_kind="bumped", bump_diameter_mm=5.0, bump_spacing_mm=1.0),
        PlanTest(plate_kind="smooth", load_N=1.0),
        PlanTest(plate_kind="bumped", bump_diameter_mm=2.975, bump_spacing_mm=1.0, load_N=1.0),
    ]


class PlanSection(Section):
    """The menu of feasible wear tests and the power the plan must reach."""

    tests: list[PlanTest] = field(
        _default_tests(),
        "menu tests: the paper's two plates, the design corner D 2 / S 3, a plate outside the design "
        "region (D 5 / S 1), the smooth and the optimum plate at a second load (1 N)",
    )
    weighings_h: tuple[float, ...] = field(
        (24.0, 72.0, 240.0),
        "interrupted weighing: hours at which every specimen is weighed (the last is the test's end)",
    )
    replicates_max: int = field(3, "most specimens of one menu test", ge=1, le=10)
    power: float = field(0.9, "power each pair of mechanisms must be separated with", gt=0.5, lt=1)
    alpha: float = field(0.05, "level of the test between two mechanisms (one-sided)", gt=0, lt=0.5)
    u_rel: float = field(
        0.0575,
        "relative standard uncertainty of one specimen's mass loss (the paper's 8.2 / 142.5 mg)",
        source="paper 3.3",
        gt=0,
        lt=1,
    )
    balance_u_mg: float = field(0.1, "standard uncertainty of one weighing [mg] (an analytical balance)", ge=0, le=100)
    weighing_correlation: float = field(
        0.5,
        "correlation of one specimen's scatter between its weighings (0: independent, 1: one factor per specimen)",
        ge=0,
        le=0.99,
    )
    model_u_rel: float = field(
        0.05,
        "relative model uncertainty of a prediction at a new condition (the seed-to-seed scatter of the "
        "contact statistics, ~5 %, docs/sliding.md); common to every weighing of that condition's run",
        ge=0,
        lt=1,
    )

    @model_validator(mode="after")
    def _menu(self) -> PlanSection:
        if not self.tests:
            raise ValueError("tests: give at least one menu test")
        if not self.weighings_h:
            raise ValueError("weighings_h: give at least one weighing time")
        hours = list(self.weighings_h)
        for h in hours:
            if not 0.01 <= h <= 1e5:
                raise ValueError(f"weighings_h = {h}: allowed range is 0.01 to 100000 h")
        if hours != sorted(set(hours)):
            raise ValueError(f"weighings_h = {hours}: must be increasing, without repeats")
        count = (self.replicates_max + 1) ** len(self.tests)
        if count > MAX_ALLOCATIONS:
            raise ValueError(
                f"tests: {len(self.tests)} tests with replicates_max = {self.replicates_max} give {count} "
                f"allocations (at most {MAX_ALLOCATIONS}): fewer tests or a smaller replicates_max"
            )
        return self
