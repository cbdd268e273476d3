"""Unit factors shared by every module (one definition): study files give lengths in mm,
decks and metrics work in SI.  And the one reader of the unit a variable name carries in its
suffix (``normal_force_per_patch_mean_N`` -> N): labels, the optimiser's axes and the report's
column names all ask `unit_suffix`."""

from __future__ import annotations

#: metres per millimetre
MM = 1.0e-3
#: metres per micrometre
UM = 1.0e-6
#: seconds per hour (wear tests are given in hours, the simulation in seconds)
SECONDS_PER_HOUR = 3600.0

#: unit suffixes of variable names -> the unit as a page shows it
UNIT_SUFFIXES: dict[str, str] = {
    "N_per_m3": "N/m³",
    "N_per_m": "N/m",
    "N_m2": "N m²",
    "N_m": "N m",
    "m_per_s": "m/s",
    "mm_per_s": "mm/s",
    "m3": "m³",
    "mm3": "mm³",
    "mm2": "mm²",
    "MPa": "MPa",
    "GPa": "GPa",
    "Pa": "Pa",
    "Hz": "Hz",
    "mm": "mm",
    "mg": "mg",
    "kg": "kg",
    "um": "µm",
    "m": "m",
    "s": "s",
    "h": "h",
    "N": "N",
    "deg": "deg",
    "rad": "rad",
    "pct": "%",
    "percent": "%",
}
_LONGEST_FIRST = sorted(UNIT_SUFFIXES, key=len, reverse=True)


def unit_suffix(name: str) -> str:
    """The unit suffix of a variable name or dotted study field: the longest known suffix after an
    underscore ('sliding_speed_m_per_s' -> 'm_per_s', 'plate.bump_diameter_mm' -> 'mm'; '' if none)."""
    stem = name.rsplit(".", 1)[-1]
    return next((s for s in _LONGEST_FIRST if stem.endswith("_" + s)), "")


def unit_text(name: str) -> str:
    """The unit of a variable name as a page shows it ('m³', 'µm', 'N/m³'; '' if none)."""
    return UNIT_SUFFIXES.get(unit_suffix(name), "")


def unit_ascii(name: str) -> str:
    """The unit of a variable name in plain text ('m3', 'um', 'N/m3', '%'; '' if none)."""
    return unit_text(name).translate(_ASCII)


_ASCII = str.maketrans({"³": "3", "²": "2", "µ": "u"})


def unit_of(path: str) -> str:
    """The unit in a study field name in plain text: plate.bump_diameter_mm -> mm ('' if none)."""
    return unit_ascii(path)
