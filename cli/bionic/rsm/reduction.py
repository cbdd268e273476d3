"""Model reduction: which term backward elimination drops next.

Design-Expert's backward elimination removes the least significant term (largest p above
alpha out) and refits, until every remaining term is significant.  With `hierarchical`, a term
stays while a higher-order term of the model contains it (A stays while AB or A^2 does).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from bionic.errors import DesignError
from bionic.rsm.terms import LETTERS, Term


def check_alpha_out(alpha_out: float) -> None:
    if not 0 < alpha_out < 1:
        raise DesignError(f"alpha_out = {alpha_out}: must be between 0 and 1")


def removable(terms: Sequence[Term], hierarchical: bool = True) -> list[Term]:
    """The non-intercept terms elimination may drop (with `hierarchical`: those no other term contains)."""
    body = [t for t in terms if t.order > 0]
    if not hierarchical:
        return body
    return [t for t in body if not any(other.contains(t) for other in body)]


def term_to_drop(
    terms: Sequence[Term], pvalues: Mapping[str, float], alpha_out: float, hierarchical: bool = True
) -> str | None:
    """The name of the removable term with the largest p > alpha_out, or None when elimination
    stops (all removable terms significant, or only one term left besides the intercept)."""
    if len(terms) <= 2:
        return None
    candidates = [(float(pvalues[t.name(LETTERS)]), t.name(LETTERS)) for t in removable(terms, hierarchical)]
    candidates = [c for c in candidates if c[0] > alpha_out]
    return max(candidates)[1] if candidates else None
