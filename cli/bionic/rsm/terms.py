"""Model terms: monomials in the coded factors, the named models, the model matrix, its
derivatives and alias detection.

Terms are named Design-Expert style with letters, A = first factor (I is skipped): ``A``,
``AB``, ``A^2``, ``A^2B``.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from bionic.errors import DesignError

MODELS: tuple[str, ...] = ("linear", "2fi", "quadratic", "cubic", "reduced-cubic")
CANDIDATES: tuple[str, ...] = ("linear", "2fi", "quadratic", "cubic")
MODEL_LABELS = {
    "linear": "Linear",
    "2fi": "2FI",
    "quadratic": "Quadratic",
    "cubic": "Cubic",
    "reduced-cubic": "Reduced cubic",
}
LETTERS = "ABCDEFGHJK"  # Design-Expert skips I
ALIAS_TOL = 1e-8


@dataclass(frozen=True, order=True)
class Term:
    """A monomial in the coded factors: one exponent per factor (all zero: the intercept)."""

    powers: tuple[int, ...]

    @property
    def order(self) -> int:
        return sum(self.powers)

    def name(self, symbols: Sequence[str] = LETTERS, joiner: str = "") -> str:
        """Design-Expert style name: Intercept, A, AB, A^2, A^2B (joiner '*' for natural names)."""
        if self.order == 0:
            return "Intercept"
        parts = [f"{symbols[i]}" + (f"^{p}" if p > 1 else "") for i, p in enumerate(self.powers) if p]
        return joiner.join(parts)

    def contains(self, other: Term) -> bool:
        """True if `other` divides this term (A^2B contains A, B, AB, A^2)."""
        return other != self and all(s >= o for s, o in zip(self.powers, other.powers))


def unit_term(k: int, *indices: int) -> Term:
    """The product of the factors at `indices` (repeats raise the power): unit_term(2, 0, 0) = A^2."""
    vec = [0] * k
    for i in indices:
        vec[i] += 1
    return Term(tuple(vec))


def model_terms(model: str, n_factors: int) -> list[Term]:
    """The terms of a named model, in Design-Expert's order (intercept, main, 2FI, squares, cubic)."""
    if model not in MODELS:
        raise DesignError(f"model = {model!r}: allowed are {', '.join(MODELS)}")
    k = n_factors
    terms = [Term((0,) * k)] + [unit_term(k, i) for i in range(k)]
    if model in ("2fi", "quadratic", "cubic", "reduced-cubic"):
        terms += [unit_term(k, i, j) for i, j in itertools.combinations(range(k), 2)]
    if model in ("quadratic", "cubic", "reduced-cubic"):
        terms += [unit_term(k, i, i) for i in range(k)]
    if model in ("cubic", "reduced-cubic"):
        cubic = [unit_term(k, i, i, j) for i in range(k) for j in range(k) if i != j]
        cubic += [unit_term(k, i, j, l) for i, j, l in itertools.combinations(range(k), 3)]
        cubic += [unit_term(k, i, i, i) for i in range(k)]
        terms += sorted(set(cubic), key=lambda t: (-max(t.powers), [-p for p in t.powers]))
    return terms


def parse_terms(names: Sequence[str], n_factors: int) -> list[Term]:
    """Terms from Design-Expert names ('A', 'AB', 'A^2', 'A^2B'); the intercept is always added."""
    terms = [Term((0,) * n_factors)]
    for name in names:
        if name == "Intercept":
            continue
        term = parse_term(name, n_factors)
        if term not in terms:
            terms.append(term)
    return terms


def parse_term(name: str, n_factors: int) -> Term:
    """One term from its name: letters, each optionally followed by ^power ('*' ignored)."""
    text = name.replace("*", "")
    if not text:
        raise DesignError(f"model term {name!r}: empty")
    powers = [0] * n_factors
    i = 0
    while i < len(text):
        letter = text[i]
        if letter not in LETTERS[:n_factors]:
            raise DesignError(
                f"model term {name!r}: {letter!r} is not a factor letter ({', '.join(LETTERS[:n_factors])})"
            )
        i += 1
        power = 1
        if i < len(text) and text[i] == "^":
            j = i + 1
            while j < len(text) and text[j].isdigit():
                j += 1
            if j == i + 1:
                raise DesignError(f"model term {name!r}: '^' needs a power")
            power = int(text[i + 1 : j])
            i = j
        powers[LETTERS.index(letter)] += power
    return Term(tuple(powers))


def model_matrix(coded: np.ndarray, terms: Sequence[Term]) -> np.ndarray:
    """Columns = terms evaluated at coded points (n x p)."""
    coded = np.atleast_2d(np.asarray(coded, dtype=float))
    columns = [np.prod(coded ** np.asarray(t.powers, dtype=float), axis=1) for t in terms]
    return np.column_stack(columns)


def gradient_matrix(x: np.ndarray, terms: Sequence[Term]) -> np.ndarray:
    """d(term)/dx_i at one coded point: (p x k)."""
    k = len(x)
    grad = np.zeros((len(terms), k))
    for r, term in enumerate(terms):
        for i in range(k):
            p = term.powers[i]
            if p == 0:
                continue
            value = p * x[i] ** (p - 1)
            for j in range(k):
                if j != i and term.powers[j]:
                    value *= x[j] ** term.powers[j]
            grad[r, i] = value
    return grad


def hessian_tensor(x: np.ndarray, terms: Sequence[Term]) -> np.ndarray:
    """d2(term)/dx_i dx_j at one coded point: (p x k x k)."""
    k = len(x)
    hess = np.zeros((len(terms), k, k))
    for r, term in enumerate(terms):
        for i in range(k):
            for j in range(k):
                powers = list(term.powers)
                coef = 1.0
                for axis in (i, j):
                    coef *= powers[axis]
                    powers[axis] -= 1
                    if powers[axis] < 0:
                        coef = 0.0
                        break
                if coef:
                    hess[r, i, j] = coef * np.prod([x[m] ** powers[m] for m in range(k)])
    return hess


def find_aliases(matrix: np.ndarray, names: Sequence[str]) -> dict[str, str]:
    """Columns that are linear combinations of the columns before them: {term: 'A^3 = A'}.

    Checked in model order (as Design-Expert reports aliases): a later term is aliased with the
    estimable terms before it.
    """
    aliases: dict[str, str] = {}
    kept: list[int] = []
    for j in range(matrix.shape[1]):
        col = matrix[:, j]
        scale = max(1.0, float(np.linalg.norm(col)))
        if kept:
            basis = matrix[:, kept]
            coef, *_ = np.linalg.lstsq(basis, col, rcond=None)
            residual = float(np.linalg.norm(col - basis @ coef))
        else:
            coef, residual = np.zeros(0), float(np.linalg.norm(col))
        if residual <= ALIAS_TOL * scale:
            aliases[names[j]] = f"{names[j]} = {_combination(coef, [names[i] for i in kept])}"
        else:
            kept.append(j)
    return aliases


def _combination(coef: np.ndarray, names: Sequence[str]) -> str:
    """'2 B - B^3' from coefficients and term names (tiny coefficients dropped)."""
    text = ""
    for c, name in zip(coef, names):
        if abs(c) <= 1e-6:
            continue
        size = "" if math.isclose(abs(c), 1.0, rel_tol=1e-9) and name != "Intercept" else f"{abs(c):.4g} "
        body = size.strip() if name == "Intercept" else f"{size}{name}"
        text += (" - " if c < 0 else " + ") + body if text else ("-" if c < 0 else "") + body
    return text or "0"
