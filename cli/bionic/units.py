"""Unit factors shared by every module (one definition): study files give lengths in mm,
decks and metrics work in SI."""

from __future__ import annotations

#: metres per millimetre
MM = 1.0e-3
#: metres per micrometre
UM = 1.0e-6

#: unit suffixes of study field and metric names (`_mm`, `_N_per_m3` ...), for `unit_of`
UNIT_SUFFIXES = ("mm", "um", "m", "N", "Pa", "GPa", "MPa", "s", "Hz", "deg", "rad", "kg", "mg",
                 "N_per_m", "N_per_m3", "mm_per_s", "m_per_s", "h", "m3")


def unit_of(path: str) -> str:
    """The unit in a study field name: plate.bump_diameter_mm -> mm ('' if none)."""
    name = path.rsplit(".", 1)[-1]
    for suffix in sorted(UNIT_SUFFIXES, key=len, reverse=True):
        if name.endswith("_" + suffix):
            return suffix.replace("_per_", "/")
    return ""
