"""The design of experiments over plate geometry and the response to optimise."""

from __future__ import annotations

from typing import ClassVar, Literal

from pydantic import model_validator

from bionic.metrics.mechanisms import registry
from bionic.study.base import Identifier, Section, field


def wear_responses() -> tuple[str, ...]:
    """design.wear_response's allowed values: a wear column of the design's results table, or "none"
    (the registered wear laws' columns: `bionic.metrics.mechanisms.registry`, import-light)."""
    return registry.wear_responses()


class FactorSpec(Section):
    """One design factor: a study field (dotted path) and its natural range.

    `low` and `high` are the coded -1 and +1 levels (the factorial points); the axial points of
    a rotatable or orthogonal CCD lie outside them, those of a face-centred or inscribed CCD not.
    """

    name: Identifier = field("D", "short factor name used in tables")
    path: str = field(
        "plate.bump_diameter_mm", "dotted study field this factor sets", pattern=r"^[a-z_]+\.[a-z_A-Z0-9]+$"
    )
    low: float = field(2.0, "low level (coded -1) in natural units")
    high: float = field(4.0, "high level (coded +1) in natural units")

    @model_validator(mode="after")
    def _ordered(self) -> FactorSpec:
        if not self.low < self.high:
            raise ValueError(f"low = {self.low}: must be below high ({self.high}) for factor {self.name}")
        return self


class DesignSection(Section):
    """Central composite design over bump diameter and spacing (paper 2.3: 14 runs, 3 levels)."""

    kind: Literal["ccd", "box-behnken", "full-factorial"] = field("ccd", "design family", source="paper 2.3")
    ccd_variant: Literal["face", "rotatable", "orthogonal", "inscribed"] = field(
        "face", "CCD alpha: face-centred gives the paper's 3 levels", source="paper 2.3"
    )
    center_points: int = field(
        6, "centre replicates (4 + 4 + 6 = 14 runs); each has its own seed", source="paper 2.3", ge=0, le=20
    )
    levels: int = field(3, "levels per factor of a full-factorial design", ge=2, le=9)
    factors: list[FactorSpec] = field(
        [
            FactorSpec(name="D", path="plate.bump_diameter_mm", low=2.0, high=4.0),
            FactorSpec(name="S", path="plate.bump_spacing_mm", low=1.0, high=3.0),
        ],
        "factors and ranges (Table 3 missing: D 2-4 mm, S 1-3 mm assumed)",
    )
    response: Identifier = field(
        "normal_force_per_patch_mean_N",
        "metric used as the design response: the paper's mean normal force per contact patch (the "
        "total is fixed by the constant load and flat across the design)",
        source="assumption",
    )
    wear_response: str = field(
        "wear_track_engagement_l1_mass_loss_mg",
        "wear column optimised (goal min) beside the design response, or none: the plate's mass loss at the end "
        "of the test under track engagement at lambda = 1 mm, the law that gives the paper's -64 % and whose rate "
        "does not depend on the caps' shape, so one run holds for the whole test as the caps wear "
        "(docs/wear-evolving.md); the pressure law holds on the initial caps for minutes only, and with the caps "
        "wearing flat no m in [0, 1] gives -64 %; plain Archard (mass_loss_mg) gives a ratio of ~1",
        source="assumption",
    )
    goal: Literal["min", "max", "target"] = field("min", "optimisation goal", source="paper 3.2")
    target: float | None = field(None, "response value sought when goal is 'target'")
    model: Literal["auto", "linear", "2fi", "quadratic", "cubic", "reduced-cubic"] = field(
        "auto", "response-surface model; auto = the fit summary's suggestion", source="setting"
    )
    seed: int = field(1, "seed of the first run; run i (standard order) gets seed + i - 1", ge=0, le=10**9)
    baseline: bool = field(True, "also run the smooth plate (plate.kind = smooth) as the baseline")

    PROFILE_PRESETS: ClassVar[dict] = {}

    @model_validator(mode="after")
    def _consistent(self) -> DesignSection:
        names = [f.name for f in self.factors]
        paths = [f.path for f in self.factors]
        if not names:
            raise ValueError("factors: give at least one factor")
        if len(set(names)) != len(names):
            raise ValueError(f"factors: names {names} must be unique")
        if len(set(paths)) != len(paths):
            raise ValueError(f"factors: paths {paths} must be unique (one factor per study field)")
        if any(p.startswith("design.") for p in paths):
            raise ValueError("factors: a factor cannot set a field of the design section itself")
        if self.kind == "ccd" and not 2 <= len(self.factors) <= 10:
            raise ValueError(f"factors: a central composite design needs 2 to 10 factors, got {len(names)}")
        if self.kind == "box-behnken" and not 3 <= len(self.factors) <= 10:
            raise ValueError(f"factors: a Box-Behnken design needs 3 to 10 factors, got {len(names)}")
        if self.wear_response not in wear_responses():
            raise ValueError(
                f"wear_response = {self.wear_response[:40]!r}: allowed are {registry.wear_responses_text()}"
            )
        if self.goal == "target" and self.target is None:
            raise ValueError("target: goal 'target' needs a target value")
        return self
