"""The settings of `bionic sensitivity` (docs/sensitivity.md): which inputs the paper never reports are
varied, over which ranges (each with its argument), how many Morris trajectories, the seed replicates
and the discretisation variants at the base point, and the short sliding runs that make it affordable.

Every input is an existing numeric study field: a sample is the study with those fields replaced
(`Study.with_values`, validated like any study), so only validated numbers reach a deck.
"""

from __future__ import annotations

from pydantic import model_validator

from bionic.study.base import Section, field

#: the study fields an input may vary (numeric fields of the sliding run the paper does not report)
VARIABLE_FIELDS: tuple[str, ...] = (
    "materials.stalk_youngs_modulus_Pa",
    "materials.stalk_steel_restitution",
    "materials.stalk_steel_friction",
    "sliding.stroke_mm",
    "sliding.speed_mm_per_s",
    "sliding.load_N",
)

#: the study fields a discretisation variant may set (how finely the same stalk is resolved)
DISCRETISATION_FIELDS: tuple[str, ...] = ("sliding.slice_spacing_mm", "stalk.strands")


class SensitivityInput(Section):
    """One unknown input: a study field, its range and why that range."""

    name: str = field("input", "short name of the input (tables, sensitivity.csv)", source="setting")
    study_field: str = field("sliding.load_N", "dotted study field the input sets", source="setting")
    low: float = field(0.0, "lowest value (the field's unit)", source="setting")
    high: float = field(1.0, "highest value (the field's unit)", source="setting")
    log: bool = field(False, "sample on a log scale (a range over more than a factor ~3)", source="setting")
    why: str = field("", "the argument for the range", source="setting")

    @model_validator(mode="after")
    def _range(self) -> SensitivityInput:
        if self.study_field not in VARIABLE_FIELDS:
            raise ValueError(f"study_field = {self.study_field!r}: allowed are {', '.join(VARIABLE_FIELDS)}")
        if not self.low < self.high:
            raise ValueError(f"{self.name}: low = {self.low:g} must be below high = {self.high:g}")
        if self.log and self.low <= 0:
            raise ValueError(f"{self.name}: a log-scale range needs low > 0 (low = {self.low:g})")
        return self


def _default_inputs() -> list[SensitivityInput]:
    # each range's argument in full: docs/sensitivity.md (kept short here: one YAML line each)
    return [
        SensitivityInput(
            name="stalk_modulus",
            study_field="materials.stalk_youngs_modulus_Pa",
            low=1.0e8,
            high=2.0e9,
            log=True,
            why="model 1e8 Pa (softened); stalk rind of order 1-2 GPa",
        ),
        SensitivityInput(
            name="restitution",
            study_field="materials.stalk_steel_restitution",
            low=0.3,
            high=0.7,
            why="not reported; a setting around the model 0.5",
        ),
        SensitivityInput(
            name="friction",
            study_field="materials.stalk_steel_friction",
            low=0.25,
            high=0.45,
            why="paper 0.3153 is static; straw on steel slides 0.25-0.45",
        ),
        SensitivityInput(
            name="stroke",
            study_field="sliding.stroke_mm",
            low=3.0,
            high=5.0,
            why="not reported; >= half the largest pitch; cost above 5 mm",
        ),
        SensitivityInput(
            name="speed",
            study_field="sliding.speed_mm_per_s",
            low=150.0,
            high=300.0,
            why="not reported; quasi-static 50-200 mm/s; cost ~ 1/speed",
        ),
        SensitivityInput(
            name="load",
            study_field="sliding.load_N",
            low=0.4,
            high=0.6,
            why="not reported; 0.5047 N smooth force implies ~0.5 N, +-20 %",
        ),
    ]


class DiscretisationVariant(Section):
    """One discretisation variant of the base point: a study field and its value there."""

    study_field: str = field("sliding.slice_spacing_mm", "dotted study field the variant sets", source="setting")
    value: float = field(0.25, "its value at the variant (the field's unit)", source="setting", gt=0)

    @model_validator(mode="after")
    def _known(self) -> DiscretisationVariant:
        if self.study_field not in DISCRETISATION_FIELDS:
            raise ValueError(f"study_field = {self.study_field!r}: allowed are {', '.join(DISCRETISATION_FIELDS)}")
        return self

    @property
    def label(self) -> str:
        return f"{self.study_field} = {self.value:g}"


def _default_variants() -> list[DiscretisationVariant]:
    # two finer slice spacings (the study's 0.5 mm): the same stalk, only resolved more finely; a
    # strand-count variant changes the uncalibrated stalk's bending stiffness too (a model change)
    return [
        DiscretisationVariant(study_field="sliding.slice_spacing_mm", value=0.25),
        DiscretisationVariant(study_field="sliding.slice_spacing_mm", value=0.35),
    ]


class SensitivitySection(Section):
    """The global sensitivity analysis of the wear headline to the unreported inputs."""

    inputs: list[SensitivityInput] = field(_default_inputs(), "the unknown inputs and their ranges")
    trajectories: int = field(4, "Morris trajectories (each costs inputs + 1 samples of 2 runs)", ge=2, le=50)
    levels: int = field(4, "Morris grid levels per input", ge=2, le=10)
    sample_seed: int = field(0, "seed of the Morris sample", ge=0)
    seed_replicates: tuple[int, ...] = field(
        (1, 2), "placement seeds of the extra runs at the base point (seed scatter; the base is seed 0)"
    )
    discretisation: list[DiscretisationVariant] = field(
        _default_variants(),
        "the discretisation variants at the base point (each one study field; the spread is the rms of "
        "their differences from the base)",
    )
    stalk_length_mm: float = field(
        20.0, "stalk length of the short runs [mm] (sliding.stalk_length_mm)", source="setting", gt=0
    )
    strokes: int = field(1, "strokes of the short runs (sliding.strokes)", source="setting", ge=1, le=8)
    grit: bool = field(
        True,
        "also run every sample with grit (sliding_grit, ~1.6x a sliding run) for the spread of K_3/K",
        source="setting",
    )

    @model_validator(mode="after")
    def _inputs(self) -> SensitivitySection:
        if len(self.inputs) < 2:
            raise ValueError("inputs: give at least two inputs")
        names = [i.name for i in self.inputs]
        fields = [i.study_field for i in self.inputs]
        if len(set(names)) < len(names) or len(set(fields)) < len(fields):
            raise ValueError("inputs: every input needs its own name and study field")
        if len(self.seed_replicates) != len(set(self.seed_replicates)) or 0 in self.seed_replicates:
            raise ValueError("seed_replicates: distinct seeds other than 0 (the base point's seed)")
        if not self.discretisation:
            raise ValueError("discretisation: give at least one variant (the discretisation spread needs one)")
        labels = [v.label for v in self.discretisation]
        if len(set(labels)) < len(labels):
            raise ValueError("discretisation: every variant must differ")
        return self
