"""Numbers as the page shows them: display units (mm, mm³, MPa, mg ... beside a front page in mm)
and significant digits, never six-digit SI floats.

The CSVs keep SI and the variable names (a script reads them); only the rendered table converts.
`display_unit` maps an SI unit to the unit shown and its factor; `sig` writes a number with
`digits` significant digits (plain decimals from 1e-3 to 1e5, else a power of ten);
`display_table` turns a table into labelled text cells: a column whose name carries an SI unit is
converted as a whole, a row named by a variable in the first text column ("metric") is
converted along the row.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from decimal import ROUND_HALF_UP, Decimal

import pandas as pd

from bionic.report import labels

#: SI unit (as labels.unit writes it) -> (unit shown, factor from SI)
DISPLAY_UNITS: dict[str, tuple[str, float]] = {
    "m": ("mm", 1e3),
    "m²": ("mm²", 1e6),
    "m³": ("mm³", 1e9),
    "m/s": ("mm/s", 1e3),
    "Pa": ("MPa", 1e-6),
    "kg": ("mg", 1e6),
}
#: significant digits of a table cell: enough to compare runs, not the solver's round-off
DIGITS = 4
_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")
#: text columns whose cells may name a variable (the row's unit)
NAME_COLUMNS = ("metric", "quantity", "name")


def display_unit(unit: str) -> tuple[str, float]:
    """(unit shown, factor from `unit`): SI lengths, areas, volumes, pressures, masses in the
    report's units; any other unit unchanged with factor 1."""
    return DISPLAY_UNITS.get(unit, (unit, 1.0))


def sig(value: object, digits: int = DIGITS) -> str:
    """`value` with `digits` significant digits: 2.19962e-17 -> '2.2 × 10⁻¹⁷', 0.002 -> '0.002',
    1811354168.2 -> '1.811 × 10⁹', 12.0 -> '12', 123456.7 -> '1.235 × 10⁵', 12345.6 -> '12346'
    (plain decimals keep their integer digits), integers whole; NaN/None -> ''; other text unchanged."""
    if value is None or isinstance(value, bool):
        return "" if value is None else str(value)
    if isinstance(value, str):
        try:
            number = float(value)
        except ValueError:
            return value
        if value.strip().lstrip("-").isdigit():
            return value.strip()
    elif isinstance(value, int):
        return str(value)
    else:
        try:
            number = float(value)  # type: ignore[arg-type]  # numpy scalars and the like
        except (TypeError, ValueError):
            return str(value)
    if math.isnan(number):
        return ""
    if math.isinf(number):
        return "∞" if number > 0 else "-∞"
    if number == 0:
        return "0"
    magnitude = abs(number)
    if 1e-3 <= magnitude < 1e5:  # plain decimals, trailing zeros dropped (12 not 12.0)
        decimals = max(0, digits - 1 - math.floor(math.log10(magnitude)))
        text = str(Decimal(repr(number)).quantize(Decimal(1).scaleb(-decimals), rounding=ROUND_HALF_UP))
        return text.rstrip("0").rstrip(".") if "." in text else text
    mantissa, exponent = f"{number:.{digits - 1}e}".split("e")
    mantissa = mantissa.rstrip("0").rstrip(".")
    return f"{mantissa} × 10{str(int(exponent)).translate(_SUPERSCRIPT)}"


def _header(column: str) -> tuple[str, float]:
    """A column's shown header (label with the display unit) and the factor of its values."""
    name = str(column)
    if "_" not in name and labels.LABELS.get(name) is None:
        return name[:1].upper() + name[1:], 1.0
    unit, factor = display_unit(labels.unit(name))
    what = labels.describe(name)
    return (f"{what} ({unit})" if unit else what), factor


def _row_unit(name: object) -> tuple[str, float] | None:
    """A row named by a variable: its label in the display unit and the factor of its values."""
    if not labels.is_variable(name):
        return None
    unit, factor = display_unit(labels.unit(str(name)))
    what = labels.describe(str(name))
    return (f"{what} ({unit})" if unit else what), factor


def _cell(value: object, factor: float, digits: int) -> str:
    if factor != 1.0 and not isinstance(value, bool):
        try:
            value = float(value)  # type: ignore[arg-type]  # a number stored as text converts too
        except (TypeError, ValueError):
            return sig(value, digits)
        return sig(value * factor, digits)
    return sig(value, digits)


def display_table(
    frame: pd.DataFrame, digits: int = DIGITS, name_columns: Sequence[str] = NAME_COLUMNS
) -> pd.DataFrame:
    """A copy of `frame` for the page, every cell text: headers and variable-named rows labelled
    in display units, numbers converted and written with `digits` significant digits."""
    row_column = next((c for c in name_columns if c in frame.columns), None)
    headers: list[str] = []
    factors: list[float] = []
    for column in frame.columns:
        header, factor = _header(str(column))
        headers.append(header)
        factors.append(factor)
    rows: list[list[str]] = []
    for _, record in frame.iterrows():
        row_unit = _row_unit(record[row_column]) if row_column is not None else None
        cells = []
        for column, factor in zip(frame.columns, factors):
            value = record[column]
            if column == row_column:
                cells.append(row_unit[0] if row_unit else sig(value, digits))
            elif row_unit is not None and factor == 1.0:
                cells.append(_cell(value, row_unit[1], digits))
            else:
                cells.append(_cell(value, factor, digits))
        rows.append(cells)
    shown = pd.DataFrame(rows, columns=pd.Index(headers), dtype=object)
    return shown.reindex(columns=headers) if len(frame) else pd.DataFrame(columns=pd.Index(headers))
