"""Shared building blocks of the study schema: strict sections, typed fields with units and sources."""

from __future__ import annotations

from typing import Annotated, Any, ClassVar

from pydantic import BaseModel, ConfigDict, Field, StringConstraints, field_validator, model_validator
from pydantic_core import PydanticCustomError

#: No study number is larger in magnitude: beyond it products of a few fields (r^4, k a r^2)
#: overflow a float (`outer_diameter_mm: 1e308`), so it is refused at the field.
MAX_MAGNITUDE = 1.0e30

#: A name that may reach a file path or a deck: letters, digits, '_' and '-', no dots or slashes.
IDENTIFIER_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9_-]{0,63}$"
Identifier = Annotated[str, StringConstraints(pattern=IDENTIFIER_PATTERN)]


def field(default: Any, description: str, *, source: str = "assumption", **constraints: Any) -> Any:
    """A study field with its description and where its default comes from.

    `source` is "paper <section>" for values the paper gives and "assumption" for values the
    paper does not report (its Tables 1-4 are missing); `bionic config init` prints both.
    """
    return Field(default, description=description, json_schema_extra={"source": source}, **constraints)


class Section(BaseModel):
    """A study section: unknown keys, NaN/inf and silent type coercion are refused.

    Strict mode: "5" is not a number and "yes" or 1 not a boolean (a YAML typo must not become
    a value); an integer is still accepted for a float field, and a YAML list for a tuple field.
    """

    model_config = ConfigDict(
        strict=True,
        extra="forbid",
        allow_inf_nan=False,
        validate_assignment=True,
        validate_default=True,
        frozen=False,
    )

    #: Presets per profile name: {profile: {field: value}}. Profiles change simulated time and
    #: replicates only (today sliding.strokes, calibration.center_points), never physics;
    #: `bionic.study.model.describe_profile` says what each changes, from these presets.
    PROFILE_PRESETS: ClassVar[dict[str, dict[str, Any]]] = {}

    @model_validator(mode="before")
    @classmethod
    def _lossless_inputs(cls, data: Any) -> Any:
        """Inputs strict mode would refuse although nothing is lost: a YAML list for a tuple
        field (YAML has no tuples), a numpy scalar (design tables), an integral float for an
        integer field (a design level 4.0 of `stalk.strands`).  Strings are never converted."""
        if not isinstance(data, dict):
            return data
        out = dict(data)
        for name, info in cls.model_fields.items():
            value = out.get(name)
            if value is not None and type(value).__module__ == "numpy" and hasattr(value, "item"):
                value = out[name] = value.item()
            if isinstance(value, list) and getattr(info.annotation, "__origin__", None) is tuple:
                out[name] = tuple(value)
            elif info.annotation is int and isinstance(value, float) and value.is_integer():
                out[name] = int(value)
        return out

    @field_validator("*", mode="after")
    @classmethod
    def _bounded_magnitude(cls, value: Any) -> Any:
        numbers = value if isinstance(value, tuple) else (value,)
        for number in numbers:
            if isinstance(number, float) and abs(number) > MAX_MAGNITUDE:
                raise PydanticCustomError(
                    "magnitude",
                    f"larger than {MAX_MAGNITUDE:g} in magnitude (no physical value of a study is; overflow)",
                )
        return value
