"""One definition of each unit factor and of the unit-from-name parser: every module takes MM,
SECONDS_PER_HOUR and a name's unit from bionic.units."""

from __future__ import annotations

import ast
from functools import cache
from pathlib import Path

import bionic
from bionic.units import MM, SECONDS_PER_HOUR, UM, unit_ascii, unit_suffix, unit_text

PACKAGE = Path(bionic.__file__).parent


@cache  # each test walks every module of the package: parsed once for the three of them
def _assigned_names(path: Path) -> frozenset[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names = set()
    for node in tree.body:
        if isinstance(node, ast.Assign):
            names |= {t.id for t in node.targets if isinstance(t, ast.Name)}
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
    return frozenset(names)


def test_mm_and_um_are_defined_once() -> None:
    owners = {
        name: [p.relative_to(PACKAGE).as_posix() for p in sorted(PACKAGE.rglob("*.py")) if name in _assigned_names(p)]
        for name in ("MM", "UM")
    }
    assert owners == {"MM": ["units.py"], "UM": ["units.py"]}
    assert (MM, UM) == (1.0e-3, 1.0e-6)


def test_seconds_per_hour_is_defined_once() -> None:
    owners = [
        p.relative_to(PACKAGE).as_posix()
        for p in sorted(PACKAGE.rglob("*.py"))
        if "SECONDS_PER_HOUR" in _assigned_names(p)
    ]
    assert owners == ["units.py"] and SECONDS_PER_HOUR == 3600.0


def test_the_unit_of_a_name_is_its_longest_known_suffix() -> None:
    """The one parser: labels, the optimiser's axes and the plate table's column names use it."""
    cases = {
        "normal_force_per_patch_mean_N": ("N", "N", "N"),
        "wear_pressure_power_m0p6_mass_loss_mg": ("mg", "mg", "mg"),
        "sliding_speed_m_per_s": ("m_per_s", "m/s", "m/s"),
        "normal_stiffness_N_per_m3": ("N_per_m3", "N/m³", "N/m3"),
        "finnie_integral_N_m": ("N_m", "N m", "N m"),
        "archard_volume_m3": ("m3", "m³", "m3"),
        "plate.bump_diameter_mm": ("mm", "mm", "mm"),
        "grain_um": ("um", "µm", "um"),
        "change_percent": ("percent", "%", "%"),
        "friction_coefficient": ("", "", ""),
        "seed": ("", "", ""),
        "plate.mm": ("", "", ""),
    }
    assert {name: (unit_suffix(name), unit_text(name), unit_ascii(name)) for name in cases} == cases


def test_no_other_module_keeps_a_unit_suffix_table() -> None:
    """The three copies (report.labels, report.plates, workflows.optimize) are gone."""
    offenders = [
        p.relative_to(PACKAGE).as_posix()
        for p in sorted(PACKAGE.rglob("*.py"))
        if p.name != "units.py" and _assigned_names(p) & {"_UNIT_SUFFIX", "_UNIT_SUFFIXES", "UNIT_SUFFIXES"}
    ]
    assert offenders == []
