"""How a reconcile writes numbers and verdicts for a reader (reconcile.md, the CLI, the report).

One place so every output says the same: a number that is not defined (nan: chi^2/dof with no
degree of freedom left, a p-value of a test that cannot be made) is written "not defined", not
"nan"; a verdict word is written once ("ambiguous: ...", never "ambiguous: ambiguous: ...").
Light (no numpy): the report section imports it.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pragma: no cover
    from bionic.reconcile.problem import Verdict

NOT_DEFINED = "not defined"
EXACTLY_DETERMINED = "exactly determined"


def number(value: object, spec: str = ".3g") -> str:
    """`value` formatted with `spec`; nan or a missing value is "not defined", inf "infinite"."""
    if value is None:
        return NOT_DEFINED
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return str(value)
    if math.isnan(value):
        return NOT_DEFINED
    if math.isinf(value):
        return "infinite" if value > 0 else "-infinite"
    return format(value, spec)


def verdict_line(verdict: Verdict | str, words: str) -> str:
    """'<verdict>: <words>' with the verdict word written once (the headline words of most verdicts
    already begin with it)."""
    word = str(verdict)
    text = words.strip()
    if text == word or text.startswith(word + ":") or text.startswith(word + " "):
        return text
    return f"{word}: {text}" if text else word
