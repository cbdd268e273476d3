"""Designs of experiments in coded units, and the coding between coded and natural units.

Coded units: a factor's natural range [low, high] maps to [-1, +1] (centre 0).  Designs are
returned in *standard order*: for a central composite design the factorial points (Yates order,
the first factor changing fastest), then the axial points (-alpha, +alpha for factor 1, then
factor 2, ...), then the centre points.  Scaling to natural units is a separate function
(`to_natural`), so a design can be checked in coded units first.

pyDOE3 builds the Box-Behnken and general-factorial blocks, imported where they are built: its
package import loads all its designs and scipy.stats (~2 s), so the CCD's two blocks (the 2-level
factorial and the star points, a few lines each) are built here, equal to pyDOE3's `ff2n` and
`star` (tested), and planning the default design never imports pyDOE3.  Its rotatable alpha is
the textbook one; its "orthogonal" alpha is the alpha for *orthogonal blocking* (two blocks), not
the alpha that makes the quadratic terms orthogonal, so the orthogonal alpha is computed here
from Myers & Montgomery's formula (see `ccd_alpha`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from bionic.errors import DesignError

CCD_VARIANTS: tuple[str, ...] = ("face", "rotatable", "orthogonal", "inscribed")
DESIGN_KINDS: tuple[str, ...] = ("ccd", "box-behnken", "full-factorial")

#: point types in a design table
FACTORIAL, AXIAL, CENTER, EDGE = "factorial", "axial", "center", "edge"


def _check_n_factors(n_factors: int, minimum: int, what: str) -> None:
    if isinstance(n_factors, bool) or not isinstance(n_factors, (int, np.integer)):
        raise DesignError(f"n_factors = {n_factors!r}: must be an integer")
    if not minimum <= n_factors <= 10:
        raise DesignError(f"n_factors = {n_factors}: a {what} needs {minimum} to 10 factors")


def _check_center_points(center_points: int) -> None:
    if isinstance(center_points, bool) or not isinstance(center_points, (int, np.integer)) or center_points < 0:
        raise DesignError(f"center_points = {center_points!r}: must be an integer >= 0")


def _check_variant(variant: str) -> None:
    if variant not in CCD_VARIANTS:
        raise DesignError(f"ccd variant = {variant!r}: allowed are {', '.join(CCD_VARIANTS)}")


def _factorial_2level(n_factors: int) -> np.ndarray:
    """2^k factorial in Yates (standard) order: the first factor changes fastest (= pyDOE3's
    `ff2n` with its columns reversed)."""
    bits = (np.arange(2**n_factors)[:, None] >> np.arange(n_factors)) & 1
    return np.where(bits == 1, 1.0, -1.0)


def _star_unit(n_factors: int) -> np.ndarray:
    """Axial points at +-1 on each axis, in order -x1, +x1, -x2, ... (= pyDOE3's `star(n, "faced")`)."""
    axial = np.zeros((2 * n_factors, n_factors))
    for i in range(n_factors):
        axial[2 * i : 2 * i + 2, i] = (-1.0, 1.0)
    return axial


def rotatable_alpha(n_factors: int) -> float:
    """Rotatable CCD: alpha = F^(1/4), F = 2^k factorial points (Box & Hunter 1957)."""
    return float((2**n_factors) ** 0.25)


def orthogonal_alpha(n_factors: int, center_points: int) -> float:
    """Orthogonal CCD (quadratic-term columns orthogonal), Myers & Montgomery:

    alpha = (Q F / 4)^(1/4), Q = (sqrt(F + T) - sqrt(F))^2, F = 2^k, T = 2k + n0.
    """
    f = 2.0**n_factors
    t = 2.0 * n_factors + center_points
    q = (math.sqrt(f + t) - math.sqrt(f)) ** 2
    return float((q * f / 4.0) ** 0.25)


def ccd_alpha(n_factors: int, variant: str = "face", center_points: int = 1) -> float:
    """Axial distance of a CCD relative to the factorial distance.

    face: 1; rotatable: (2^k)^(1/4); orthogonal: Myers & Montgomery's formula with the given
    centre points; inscribed: the rotatable ratio (the axial points sit at +-1 and the factorial
    points at +-1/alpha, so the design stays inside [-1, 1]).
    """
    _check_n_factors(n_factors, 2, "central composite design")
    _check_center_points(center_points)
    _check_variant(variant)
    if variant == "face":
        return 1.0
    if variant in ("rotatable", "inscribed"):
        return rotatable_alpha(n_factors)
    return orthogonal_alpha(n_factors, center_points)


def central_composite(n_factors: int, variant: str = "face", center_points: int = 1) -> np.ndarray:
    """CCD in coded units, rows in standard order: 2^k factorial, 2k axial, n0 centre points."""
    alpha = ccd_alpha(n_factors, variant, center_points)
    factorial = _factorial_2level(n_factors)
    axial_unit = _star_unit(n_factors)
    if variant == "inscribed":
        factorial = factorial / alpha
        axial = axial_unit
    else:
        axial = axial_unit * alpha
    centre = np.zeros((center_points, n_factors))
    return np.vstack([factorial, axial, centre]).astype(float)


def ccd_point_types(n_factors: int, center_points: int) -> list[str]:
    """Point type of every row of `central_composite` (factorial, axial, center)."""
    return [FACTORIAL] * 2**n_factors + [AXIAL] * (2 * n_factors) + [CENTER] * center_points


def box_behnken(n_factors: int, center_points: int = 1) -> np.ndarray:
    """Box-Behnken design (3 to 10 factors) in coded units: edge mid-points, then centre points."""
    _check_n_factors(n_factors, 3, "Box-Behnken design")
    _check_center_points(center_points)
    from pyDOE3 import bbdesign

    return np.asarray(bbdesign(n_factors, center=center_points), dtype=float)


def full_factorial(levels: Sequence[int]) -> np.ndarray:
    """General full factorial in coded units: each factor's levels equally spaced over [-1, 1],
    Yates order (the first factor changes fastest)."""
    levels = list(levels)
    if not levels or len(levels) > 10:
        raise DesignError(f"levels = {levels}: give 1 to 10 factors' level counts")
    for i, count in enumerate(levels):
        if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or not 2 <= count <= 21:
            raise DesignError(f"levels[{i}] = {count!r}: a factor needs an integer 2 to 21 levels")
    from pyDOE3 import fullfact

    index = np.asarray(fullfact(levels), dtype=float)
    spans = np.asarray(levels, dtype=float) - 1.0
    return -1.0 + 2.0 * index / spans


def _bounds(
    low: np.ndarray | Sequence[float] | float, high: np.ndarray | Sequence[float] | float
) -> tuple[np.ndarray, np.ndarray]:
    lo = np.atleast_1d(np.asarray(low, dtype=float))
    hi = np.atleast_1d(np.asarray(high, dtype=float))
    if lo.shape != hi.shape:
        raise DesignError(f"low has {lo.size} values, high has {hi.size}: give one pair per factor")
    for i, (a, b) in enumerate(zip(lo, hi)):
        if not (math.isfinite(a) and math.isfinite(b)) or not a < b:
            raise DesignError(f"factor {i}: low = {a:g}, high = {b:g}: low must be finite and below high")
    return lo, hi


def _check_columns(arr: np.ndarray, lo: np.ndarray, what: str) -> None:
    columns = arr.shape[-1] if arr.ndim else 1
    if lo.size != 1 and columns != lo.size:
        raise DesignError(f"{what} values have {columns} columns, ranges are given for {lo.size} factors")


def to_natural(
    coded: np.ndarray | Sequence[float] | Sequence[Sequence[float]] | float,
    low: np.ndarray | Sequence[float] | float,
    high: np.ndarray | Sequence[float] | float,
) -> np.ndarray:
    """Coded -> natural units, column by column: x = centre + coded * half-range."""
    lo, hi = _bounds(low, high)
    arr = np.asarray(coded, dtype=float)
    _check_columns(arr, lo, "coded")
    if lo.size == 1:
        lo, hi = lo[0], hi[0]
    return (lo + hi) / 2.0 + arr * (hi - lo) / 2.0


def to_coded(
    natural: np.ndarray | Sequence[float] | Sequence[Sequence[float]] | float,
    low: np.ndarray | Sequence[float] | float,
    high: np.ndarray | Sequence[float] | float,
) -> np.ndarray:
    """Natural -> coded units, column by column: coded = (x - centre) / half-range."""
    lo, hi = _bounds(low, high)
    arr = np.asarray(natural, dtype=float)
    _check_columns(arr, lo, "natural")
    if lo.size == 1:
        lo, hi = lo[0], hi[0]
    return (arr - (lo + hi) / 2.0) / ((hi - lo) / 2.0)


@dataclass(frozen=True)
class Factor:
    """A design factor: short name, the study field it sets, natural low/high (the +-1 levels)."""

    name: str
    low: float
    high: float
    path: str = ""


def build_design(
    kind: str, n_factors: int, *, variant: str = "face", center_points: int = 1, levels: int = 3
) -> tuple[np.ndarray, list[str]]:
    """A design of the given family in coded units and the point type of every row."""
    if kind == "ccd":
        coded = central_composite(n_factors, variant, center_points)
        return coded, ccd_point_types(n_factors, center_points)
    if kind == "box-behnken":
        coded = box_behnken(n_factors, center_points)
        types = [CENTER if not np.any(row) else EDGE for row in coded]
        return coded, types
    if kind == "full-factorial":
        coded = full_factorial([levels] * n_factors)
        # odd level counts contain the centre once already; center_points counts all centre runs
        extra = center_points - (1 if levels % 2 else 0)
        if extra > 0:
            coded = np.vstack([coded, np.zeros((extra, n_factors))])
        types = [CENTER if not np.any(row) else FACTORIAL for row in coded]
        return coded, types
    raise DesignError(f"design kind = {kind!r}: allowed are {', '.join(DESIGN_KINDS)}")


def design_table(
    factors: Sequence[Factor], kind: str = "ccd", *, variant: str = "face", center_points: int = 1, levels: int = 3
) -> pd.DataFrame:
    """The design as a table: std_order, point_type, coded_<name> and <name> (natural) columns.

    Factor low/high are the coded -1/+1 levels; circumscribed CCD axial points lie outside them.
    """
    names = [f.name for f in factors]
    if len(set(names)) != len(names):
        raise DesignError(f"factor names {names}: must be unique")
    coded, types = build_design(kind, len(factors), variant=variant, center_points=center_points, levels=levels)
    natural = to_natural(coded, [f.low for f in factors], [f.high for f in factors])
    table = pd.DataFrame({"std_order": np.arange(1, len(coded) + 1), "point_type": types})
    for j, name in enumerate(names):
        table[f"coded_{name}"] = coded[:, j]
    for j, name in enumerate(names):
        table[name] = natural[:, j]
    return table
