"""The study root, loading with profiles and overrides, one-line validation errors, YAML export."""

from __future__ import annotations

import copy
import re
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import BaseModel, ValidationError, model_validator
from pydantic_core import ErrorDetails

from bionic.errors import StudyError
from bionic.study.base import Identifier, Section, field
from bionic.study.design import DesignSection
from bionic.study.engine import EngineSection
from bionic.study.hertz import HertzSection
from bionic.study.limits import check_study_sizes
from bionic.study.materials import MaterialsSection
from bionic.study.plan import PlanSection
from bionic.study.safe_yaml import excerpt, load_yaml_text, read_bounded_text, show_value
from bionic.study.sensitivity import SensitivitySection
from bionic.study.sliding import PlateSection, SlidingSection, WearSection
from bionic.study.stalk import BendingSection, CalibrationSection, StalkSection

PROFILES: tuple[str, ...] = ("quick", "standard", "paper")
_KEY_PART = re.compile(r"^(?:[A-Za-z_][A-Za-z0-9_]*|[0-9]+)$")


class Study(Section):
    """A whole study. Built-in defaults reproduce the paper's setup; see `bionic config init`."""

    name: Identifier = field("paper-default", "study name; names its folder in the workspace", source="setting")
    description: str = field(
        "Zhang et al., Lubricants 2025, 13(11), 490", "free text, never used in a deck", source="setting"
    )
    profile: Literal["quick", "standard", "paper"] = field(
        "standard",
        "quick: 2 sliding strokes, 3 calibration centre points, the bending indenter at 40 mm/s; "
        "standard: 4, 5 and 20 mm/s; paper: 8 strokes (nothing else changes)",
        source="setting",
    )
    stalk: StalkSection = StalkSection()
    materials: MaterialsSection = MaterialsSection()
    bending: BendingSection = BendingSection()
    calibration: CalibrationSection = CalibrationSection()
    plate: PlateSection = PlateSection()
    sliding: SlidingSection = SlidingSection()
    wear: WearSection = WearSection()
    design: DesignSection = DesignSection()
    hertz: HertzSection = HertzSection()
    plan: PlanSection = PlanSection()  # the menu of `bionic plan` (not in the study key)
    sensitivity: SensitivitySection = SensitivitySection()  # `bionic sensitivity` (not in the study key)
    engine: EngineSection = EngineSection()

    @model_validator(mode="after")
    def _sizes_within_limits(self) -> Study:
        try:
            check_study_sizes(self)
        except StudyError as exc:
            raise ValueError(str(exc)) from None
        return self

    def get(self, dotted: str) -> Any:
        """Value of a dotted field path, e.g. ``plate.bump_diameter_mm``."""
        node: Any = self
        for part in dotted.split("."):
            node = node[int(part)] if isinstance(node, list) else getattr(node, part)
        return node

    def with_values(self, values: dict[str, Any]) -> Study:
        """A validated copy with dotted fields replaced (e.g. one design point)."""
        data = self.model_dump(mode="python")
        for dotted, value in values.items():
            _set_dotted(data, dotted, value)
        return validate_study(data, source="study")


def _set_dotted(data: dict[str, Any], dotted: str, value: Any) -> None:
    parts = dotted.split(".")
    if not all(_KEY_PART.match(p) for p in parts):
        raise StudyError(f"--set {dotted}: a key is dotted names of letters, digits and '_'")
    node: Any = data
    for i, part in enumerate(parts[:-1]):
        if isinstance(node, list):
            node = node[_list_index(node, part, parts[: i + 1])]
            continue
        if part not in node:
            node[part] = {}
        if not isinstance(node[part], (dict, list)):
            raise StudyError(f"{'.'.join(parts[: i + 1])} is a value, not a section")
        node = node[part]
    last = parts[-1]
    if isinstance(node, list):
        node[_list_index(node, last, parts)] = value
    else:
        node[last] = value


def _list_index(node: list, part: str, parts: list[str]) -> int:
    if not part.isdigit() or int(part) >= len(node):
        raise StudyError(f"{'.'.join(parts)}: index must be 0..{len(node) - 1}")
    return int(part)


def parse_override(text: str) -> tuple[str, Any]:
    """``dotted.key=value`` -> (key, typed value); the value is read as YAML (numbers, lists)."""
    if "=" not in text:
        raise StudyError(f"--set {text!r}: expected dotted.key=value")
    key, raw = text.split("=", 1)
    key = key.strip()
    value = load_yaml_text(raw, f"--set {excerpt(key)}") if raw.strip() else ""
    return key, value


def _deep_merge(base: dict[str, Any], top: dict[str, Any]) -> dict[str, Any]:
    out = copy.deepcopy(base)
    for key, value in top.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def _profile_presets(profile: str) -> dict[str, Any]:
    """Resolution presets of every section for one profile, as a nested mapping."""
    presets: dict[str, Any] = {}
    for name, info in Study.model_fields.items():
        cls = info.annotation
        if isinstance(cls, type) and issubclass(cls, Section):
            chosen = cls.PROFILE_PRESETS.get(profile)
            if chosen:
                presets[name] = dict(chosen)
    return presets


#: what each profile is for (what it changes comes from the sections' PROFILE_PRESETS)
PROFILE_PURPOSE: dict[str, str] = {
    "quick": "for trying the pipeline in minutes: numbers show trends, not converged values",
    "standard": "the defaults, which the other profiles change",
    "paper": "the paper's sliding duration",
}


def profile_changes(profile: str) -> dict[str, tuple[Any, Any]]:
    """What a profile changes: dotted field -> (its value, the standard profile's value)."""
    ours, standard = _flatten_presets(_profile_presets(profile)), _flatten_presets(_profile_presets("standard"))
    defaults = Study.model_construct().model_dump(mode="python")
    out: dict[str, tuple[Any, Any]] = {}
    for dotted in sorted(set(ours) | set(standard)):
        section, name = dotted.split(".", 1)
        base = standard.get(dotted, defaults[section][name])
        value = ours.get(dotted, base)
        if value != base:
            out[dotted] = (value, base)
    return out


def _flatten_presets(presets: dict[str, Any]) -> dict[str, Any]:
    return {f"{section}.{name}": value for section, fields in presets.items() for name, value in fields.items()}


def describe_profile(profile: str) -> str:
    """One line saying exactly what a profile changes, from the presets themselves:
    `quick: sliding.strokes 2 (standard 4), calibration.center_points 3 (standard 5); for ...`."""
    changes = profile_changes(profile)
    what = ", ".join(f"{k} {v!r} (standard {b!r})" for k, (v, b) in changes.items())
    if not changes:
        what = ", ".join(f"{k} {v[profile]!r}" for k, v in profile_fields().items())
    purpose = PROFILE_PURPOSE.get(profile, "")
    return f"{profile}: {what}" + (f"; {purpose}" if purpose else "")


def profile_fields() -> dict[str, dict[str, Any]]:
    """Every field some profile sets: dotted field -> {profile: value} (the standard value for
    the profiles that leave it)."""
    defaults = Study.model_construct().model_dump(mode="python")
    fields: dict[str, dict[str, Any]] = {}
    for profile in PROFILES:
        for dotted in _flatten_presets(_profile_presets(profile)):
            fields.setdefault(dotted, {})
    for dotted, values in fields.items():
        section, name = dotted.split(".", 1)
        for profile in PROFILES:
            values[profile] = _flatten_presets(_profile_presets(profile)).get(dotted, defaults[section][name])
    return fields


def _describe_error(err: ErrorDetails, source: str) -> str:
    loc = ".".join(str(p) for p in err.get("loc", ()))
    kind = err.get("type", "")
    msg = str(err.get("msg", ""))
    value = err.get("input")
    if kind == "extra_forbidden":
        parent = _model_at(tuple(err["loc"][:-1]))
        allowed = ", ".join(parent.model_fields) if parent is not None else "see `bionic config init`"
        return f"{source}: unknown field '{loc}' (allowed here: {allowed})"
    if kind == "value_error" or msg.startswith("Value error, "):
        # Section validators name fields relative to their section; prefix the section's path.
        text = excerpt(msg.removeprefix("Value error, "), 300)
        return f"{source}: {loc + '.' if loc else ''}{text}"
    msg = msg.replace("Input should be ", "must be ").replace("String should match pattern", "must match")
    where = loc or "(top level)"
    return f"{source}: {where} = {show_value(value)}: {excerpt(msg, 200)}"


def _model_at(loc: tuple[Any, ...]) -> type[BaseModel] | None:
    """The section class at a location path, to list its allowed keys."""
    cls: Any = Study
    for part in loc:
        if isinstance(part, int):
            continue
        info = getattr(cls, "model_fields", {}).get(part)
        if info is None:
            return None
        ann = info.annotation
        args = getattr(ann, "__args__", ())
        cls = args[0] if args and isinstance(args[0], type) else ann
    return cls if isinstance(cls, type) and issubclass(cls, BaseModel) else None


def validate_study(data: dict[str, Any], source: str = "study") -> Study:
    """Validate a merged mapping; raise StudyError with a one-line message on the first problem."""
    try:
        return Study.model_validate(data)
    except ValidationError as exc:
        errors = exc.errors()
        first = _describe_error(errors[0], source)
        more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
        raise StudyError(first + more) from None


def read_study_file(path: Path) -> dict[str, Any]:
    """The raw mapping of a YAML study file."""
    data = load_yaml_text(read_bounded_text(Path(path)), f"study file {path}")
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise StudyError(f"study file {path}: top level must be a mapping of sections, got {type(data).__name__}")
    return data


def load_study(
    path: str | Path | None = None,
    profile: str | None = None,
    overrides: list[str] | None = None,
) -> Study:
    """Resolve a study: defaults <- profile presets <- file <- overrides, then validate."""
    file_data = read_study_file(Path(path)) if path is not None else {}
    source = str(path) if path is not None else "built-in study"
    parsed = [parse_override(o) for o in overrides or []]
    chosen = profile or next((v for k, v in parsed if k == "profile"), None) or file_data.get("profile") or "standard"
    if chosen not in PROFILES:
        raise StudyError(f"--profile {chosen!r}: allowed profiles are {', '.join(PROFILES)}")
    defaults = Study().model_dump(mode="python")
    merged = _deep_merge(_deep_merge(defaults, _profile_presets(str(chosen))), file_data)
    merged["profile"] = chosen
    for key, value in parsed:
        _set_dotted(merged, key, value)
    return validate_study(merged, source=source)


def study_to_yaml(study: Study, comments: bool = True, leave_to_profile: bool = False) -> str:
    """The resolved study as YAML; with comments, each field says what it is and its source.
    `leave_to_profile` (`bionic config init`): the fields a profile sets are written commented
    out with every profile's value, so `--profile` still chooses them."""
    lines: list[str] = []
    if comments:
        lines += [
            "# bionic study file. Units are in the field names (_mm, _N, _Pa ...).",
            "# 'paper' marks values from Zhang et al. 2025; 'assumption' marks values the paper does not",
            "# report (its Tables 1-4 are missing). Remove a line to use its default.",
        ]
        if leave_to_profile:
            lines += [
                "# The profile (quick, standard, paper; --profile beats this file's 'profile') sets the",
                "# lines commented out as '# <field>: <value>  # set by the profile'; uncomment one to pin it.",
            ]
    _emit(study, lines, indent=0, comments=comments, profiled=profile_fields() if leave_to_profile else {})
    return "\n".join(lines) + "\n"


def _scalar(value: Any) -> str:
    if isinstance(value, (tuple, list)) and all(not isinstance(v, BaseModel) for v in value):
        return "[" + ", ".join(_scalar(v) for v in value) + "]"
    if isinstance(value, float):
        text = f"{value:.10g}"
        if "e" in text and "." not in text.split("e")[0]:
            mantissa, exponent = text.split("e")
            text = f"{mantissa}.0e{exponent}"
        return text if any(c in text for c in ".e") else text + ".0"
    # one line whatever its length: a wrapped scalar's continuation lines would lose the list
    # item's indentation (a long `why` in `sensitivity.inputs` came back garbled)
    return yaml.safe_dump(value, default_flow_style=True, width=1_000_000).strip().removesuffix("...").strip()


def _emit(
    model: BaseModel,
    lines: list[str],
    indent: int,
    comments: bool,
    profiled: dict[str, dict[str, Any]] | None = None,
    prefix: str = "",
) -> None:
    pad = " " * indent
    for name, info in type(model).model_fields.items():
        per_profile = (profiled or {}).get(prefix + name)
        if per_profile is not None:
            shown = ", ".join(f"{p} {_scalar(v)}" for p, v in per_profile.items())
            lines.append(f"{pad}# {name}: {_scalar(getattr(model, name))}  # set by the profile ({shown})")
            continue
        value = getattr(model, name)
        extra = info.json_schema_extra if isinstance(info.json_schema_extra, dict) else {}
        source = extra.get("source", "assumption")
        label = "" if source == "setting" else f" ({source})"
        note = f"  # {info.description}{label}" if comments and info.description else ""
        if isinstance(value, BaseModel):
            lines.append(f"{pad}{name}:{note}")
            _emit(value, lines, indent + 2, comments, profiled, f"{prefix}{name}.")
        elif isinstance(value, list) and value and isinstance(value[0], BaseModel):
            lines.append(f"{pad}{name}:{note}")
            for item in value:
                sub: list[str] = []
                _emit(item, sub, indent + 4, comments=False)
                sub[0] = pad + "  - " + sub[0].lstrip()
                lines.extend(sub)
        else:
            lines.append(f"{pad}{name}: {_scalar(value)}{note}")
