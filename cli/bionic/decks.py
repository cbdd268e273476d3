"""Rendering LIGGGHTS input decks from Jinja templates, with untrusted-input guards.

A study file is untrusted: a deck line `shell ...` would run a program.  So a template receives
only plain numbers, booleans and fixed identifiers (file names and group names we choose),
checked here before rendering, and the rendered deck is checked for engine commands that run
code or read arbitrary files.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from functools import lru_cache
from pathlib import Path
from typing import Any

import jinja2

from bionic.errors import SecurityError

#: Strings allowed in a deck: an identifier or a plain relative file name, nothing else.
SAFE_TOKEN = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.-]{0,127}$")
#: Commands that execute programs or pull in other input: never allowed in a rendered deck.
FORBIDDEN_COMMANDS = frozenset({"shell", "python", "include", "jump", "label"})
END_SENTINEL = "BIONIC_END_OF_DECK"


def templates_dir() -> Path:
    """The templates shipped with the package (wheel) or at the repository root (editable)."""
    here = Path(__file__).resolve().parent
    for candidate in (here / "templates", here.parent.parent / "templates"):
        if candidate.is_dir():
            return candidate
    raise FileNotFoundError("bionic templates directory not found")


@lru_cache(maxsize=8)
def environment(directory: str = "") -> jinja2.Environment:
    """Jinja environment of a template folder ("" = the package's templates, which a kind's own
    folder falls back to, so its template can extend or include a package deck's blocks):
    StrictUndefined so a missing value is an error, not an empty string."""
    folders = [directory, str(templates_dir())] if directory else [str(templates_dir())]
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(folders),
        undefined=jinja2.StrictUndefined,
        autoescape=False,
        keep_trailing_newline=True,
        trim_blocks=True,
        lstrip_blocks=True,
    )
    env.filters["g"] = format_number
    return env


def format_number(value: Any) -> str:
    """A number as the engine should read it: full precision, no locale, no NaN."""
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    return repr(float(value))


def check_context(value: Any, path: str = "context") -> None:
    """Refuse anything but finite numbers, booleans, safe tokens and containers of them."""
    if value is None or isinstance(value, bool) or isinstance(value, int):
        return
    if isinstance(value, float):
        if not math.isfinite(value):
            raise SecurityError(f"deck value {path} = {value}: not a finite number")
        return
    if isinstance(value, str):
        if not SAFE_TOKEN.match(value) or ".." in value:
            raise SecurityError(f"deck value {path} = {value!r}: only identifiers may reach a deck")
        return
    if isinstance(value, Mapping):
        for key, item in value.items():
            if not isinstance(key, str) or not SAFE_TOKEN.match(key):
                raise SecurityError(f"deck key {path}.{key!r}: only identifiers may reach a deck")
            check_context(item, f"{path}.{key}")
        return
    if isinstance(value, (list, tuple)):
        for index, item in enumerate(value):
            check_context(item, f"{path}[{index}]")
        return
    raise SecurityError(f"deck value {path}: type {type(value).__name__} may not reach a deck")


def check_deck(text: str) -> None:
    """Refuse a rendered deck that contains a command able to run code or read other input."""
    for number, line in enumerate(text.splitlines(), start=1):
        tokens = line.split("#", 1)[0].split()
        if tokens and tokens[0].lower() in FORBIDDEN_COMMANDS:
            raise SecurityError(f"deck line {number}: command '{tokens[0]}' is not allowed in a bionic deck")
        if "$(" in line and "python" in line:
            raise SecurityError(f"deck line {number}: embedded python is not allowed")


def render(template: str, context: Mapping[str, Any], template_dir: str = "") -> str:
    """Render one template (from `template_dir`, default the package's templates); append the
    end-of-deck sentinel that proves the deck ran to the end."""
    check_context(dict(context))
    try:
        text = environment(str(template_dir)).get_template(template).render(**context)
    except jinja2.TemplateNotFound:
        raise FileNotFoundError(f"deck template {template!r} not found in {template_dir or templates_dir()}") from None
    check_deck(text)
    return text.rstrip("\n") + f'\n\nprint "{END_SENTINEL}"\n'
