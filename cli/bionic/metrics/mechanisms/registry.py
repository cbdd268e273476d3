"""The wear-law registry: what each wear mechanism declares, read by the study schema, the
metrics, the labels and the report.

Why: the mechanisms' names, parameters, response-curve grids and column names were written in
four places and dispatched by if/elif on the name.  Now each mechanism is one module of
`bionic.metrics.mechanisms.laws` that builds a `WearLaw` (its declaration and its compute
functions) and registers it; everything else asks the registry.  This module and the law
modules import only the standard library at import time (the computation imports numpy/pandas
inside its functions), so the schema can read it at CLI start-up without loading pandas.
"""

from __future__ import annotations

import importlib
import pkgutil
import re
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pragma: no cover
    from bionic.metrics.mechanisms.contacts import RunContacts

#: the package whose every module defines a law (imported on the first question to the registry)
LAWS_PACKAGE = "bionic.metrics.mechanisms.laws"
#: plain Archard's wear column (metrics.wear: the run's Archard + Finnie mass loss)
ARCHARD_COLUMN = "mass_loss_mg"
#: design.wear_response value that switches the wear response off
NO_WEAR_RESPONSE = "none"
#: the paper's wear test (section 2.4 / 3.3): smooth 142.5 +- 8.2 mg, bumped D 2.975 / S 1.0 51.3 mg
#: over 240 h; a law whose answer depends on K's level (the caps wearing flat) is calibrated on the
#: smooth plate's rate, 142.5 mg / 240 h
PAPER_SMOOTH_MG = 142.5
PAPER_BUMPED_MG = 51.3
PAPER_TEST_HOURS = 240.0


def paper_smooth_mg(duration_s: float) -> float:
    """The smooth plate's mass loss [mg] over ``duration_s`` at the paper's rate (142.5 mg / 240 h):
    what a calibrated curve's K is set to give."""
    return PAPER_SMOOTH_MG * duration_s / (PAPER_TEST_HOURS * 3600.0)


#: mass loss [mg] of a run at a parameter value (in the parameter's SI unit, `Parameter.si_scale`)
CurveFunction = Callable[["RunContacts", float], float]
#: a law's mass loss [mg] at each of its K levels x its reference K, at one grid value
LevelFunction = Callable[["RunContacts", float], Sequence[float]]
#: a law's metrics.json columns at the study's parameters ({setup key: SI value})
StudyFunction = Callable[["RunContacts", Mapping[str, float]], dict[str, float]]
#: bumped/smooth ratio with K calibrated on the smooth run: (smooth, bumped, SI value, smooth mg) -> ratio, K, ...
RatioFunction = Callable[["RunContacts", "RunContacts", float, float], dict[str, float]]


@dataclass(frozen=True)
class Parameter:
    """A wear law's parameter: the study field (``wear.<field>``) that sets it, its unit and
    range, and the grid of the response curve every sliding run stores."""

    field: str  # wear-section field, e.g. "engagement_length_mm"
    symbol: str  # as written in labels: "m", "lambda"
    unit: str  # unit of the field and the grid ("" = dimensionless)
    low: float  # allowed range of the field
    high: float
    neutral: float  # the value at which the law is plain Archard
    grid: tuple[float, ...]  # response-curve grid, in the field's unit
    token: str  # letter before the value in a curve column: wear_<law>_<token><value>_mass_loss_mg
    setup_key: str  # key of the SI value in sliding_setup.json, e.g. "engagement_length_m"
    si_scale: float = 1.0  # field value x si_scale = SI value

    @property
    def metric(self) -> str:
        """metrics.json column echoing the study's value (SI): wear_<setup_key>."""
        return f"wear_{self.setup_key}"

    def text(self, value: float | str) -> str:
        """'m = 0.6', 'lambda = 0.3 mm'."""
        shown = f"{value:g}" if isinstance(value, float) else value
        return f"{self.symbol} = {shown}" + (f" {self.unit}" if self.unit else "")


def _one(value: float) -> float:
    return 1.0


@dataclass(frozen=True)
class LevelCurves:
    """A law nonlinear in K (its level sets how far the caps wear) stores, per grid value, its mass
    loss at several K levels, so a fit can calibrate K on them (reconcile): metrics.json only, not
    columns of a design's results."""

    factors: tuple[float, ...]  # the levels, as factors on the reference K
    masses: LevelFunction  # (run, grid value) -> the mass loss [mg] at each factor x the reference K
    reference_K: CurveFunction  # (run, grid value) -> the reference K


@dataclass(frozen=True)
class WearLaw:
    """One wear mechanism: its declaration and its compute functions.

    ``study_column`` is the column of its mass loss at the study's parameter (a design.wear_response
    and a metrics.json column when ``wear.mechanisms`` names it; plain Archard: the run's
    mass_loss_mg); ``curve`` (needs a parameter) is the mass loss at each grid value, stored by
    every sliding run so reconcile and the optimiser can use any value without a run."""

    name: str
    title: str  # what the report calls it
    label: str  # label of its study column (report.labels)
    spread_pct: float  # spread of its bumped/smooth ratio over the stalk's discretisation (plates)
    parameter: Parameter | None = None
    study_column: str = ""
    curve_label: str = ""  # "Mass loss, track engagement": + " lambda = 0.3 mm" per curve column
    selectable: bool = True  # may be named in wear.mechanisms
    curve: CurveFunction | None = None
    #: True: the curve is at K calibrated so the smooth plate wears at the paper's rate (a law
    #: nonlinear in K: its level sets how far the caps wear), not at the run's K; never rescaled
    calibrated_curve: bool = False
    #: least fraction of its height any touched bump keeps at the end of the test, at a grid value
    #: (a law whose caps wear flat; the durability beside the mass loss)
    height_left: CurveFunction | None = None
    #: a law nonlinear in K: the mass loss at several K levels per grid value (`LevelCurves`)
    levels: LevelCurves | None = None
    #: False: the law models the caps' wear itself, so a stage of the evolving-wear loop (which
    #: wears the plate's own caps) must not evaluate it
    stage_law: bool = True
    study_metrics: StudyFunction | None = None
    calibrated_ratio: RatioFunction | None = None
    #: exponent e of the hardness in the mass loss (~ K / H^e) at a parameter value: rescales a curve to the study's H
    hardness_exponent: Callable[[float], float] = _one
    #: labels of the law's other metrics.json columns: {column: (what it is, unit)}
    labels: Mapping[str, tuple[str, str]] = field(default_factory=dict)

    def _grid_column(self, value: float, stored: object, what: str, suffix: str) -> str:
        """wear_<law>_<token><value>_<suffix>: a column the law stores per grid value (`stored` None:
        it stores no `what`, a ValueError)."""
        if self.parameter is None or stored is None:
            raise ValueError(f"wear law {self.name!r} stores no {what}")
        return f"wear_{self.name}_{self.parameter.token}{token(value)}_{suffix}"

    def curve_column(self, value: float) -> str:
        """metrics.json column of the mass loss at a grid value: wear_pressure_power_m0p6_mass_loss_mg."""
        return self._grid_column(value, self.curve, "response curve", "mass_loss_mg")

    def height_left_column(self, value: float) -> str:
        """metrics.json column of the least height fraction left on a touched bump at a grid value."""
        return self._grid_column(value, self.height_left, "height left", "height_left_fraction")

    def level_column(self, value: float, level: float) -> str:
        """metrics.json column of the mass loss at a grid value and K = level x the reference K:
        wear_pressure_power_run_in_m0p6_Kx0p25_mass_loss_mg."""
        return self._grid_column(value, self.levels, "level curve", f"Kx{token(level)}_mass_loss_mg")

    def level_reference_column(self, value: float) -> str:
        """metrics.json column of the K its level curve's factors multiply at a grid value."""
        return self._grid_column(value, self.levels, "level curve", "reference_K")

    def level_columns(self) -> tuple[str, ...]:
        if self.parameter is None or self.levels is None:
            return ()
        return tuple(
            c
            for v in self.parameter.grid
            for c in (self.level_reference_column(v), *(self.level_column(v, k) for k in self.levels.factors))
        )

    def curve_columns(self) -> tuple[str, ...]:
        if self.parameter is None or self.curve is None:
            return ()
        return tuple(self.curve_column(v) for v in self.parameter.grid)

    def parse_curve_column(self, column: str) -> str | None:
        """The value token of one of its curve columns ('0p6'), None if ``column`` is not one."""
        if self.parameter is None or self.curve is None:
            return None
        match = re.fullmatch(
            rf"wear_{re.escape(self.name)}_{re.escape(self.parameter.token)}([0-9p]+)_mass_loss_mg", column
        )
        return match.group(1) if match else None


_LAWS: dict[str, WearLaw] = {}
#: the modules of LAWS_PACKAGE (each defines its ``LAW``)
_PACKAGE_MODULES: list[str] = []
_discovered = False


def token(value: float) -> str:
    """A value as written in a column name: 0.6 -> '0p6', 1.0 -> '1'."""
    return f"{value:g}".replace(".", "p")


def token_value(text: str) -> float:
    """Inverse of `token`: '0p6' -> 0.6."""
    return float(text.replace("p", "."))


def register(law: WearLaw) -> WearLaw:
    """Add a law (a module of LAWS_PACKAGE calls this at import; a test may add its own, after the
    package's laws)."""
    _discover()
    if law.curve is not None and law.parameter is None:
        raise ValueError(f"wear law {law.name!r}: a response curve needs a parameter")
    _LAWS[law.name] = law
    return law


def unregister(name: str) -> None:
    """Remove a law (tests that registered their own)."""
    _LAWS.pop(name, None)


def _discover() -> None:
    """Import every module of LAWS_PACKAGE once (each registers its law as its ``LAW``)."""
    global _discovered
    if _discovered:
        return
    _discovered = True
    package = importlib.import_module(LAWS_PACKAGE)
    for info in pkgutil.iter_modules(package.__path__):
        _PACKAGE_MODULES.append(f"{LAWS_PACKAGE}.{info.name}")
        importlib.import_module(_PACKAGE_MODULES[-1])


def laws() -> tuple[WearLaw, ...]:
    """Every registered law: the package's by name (whatever order their modules import each other
    in), then any other in the order it was registered."""
    _discover()
    mine = {law.name for m in _PACKAGE_MODULES if isinstance(law := getattr(sys.modules.get(m), "LAW", None), WearLaw)}
    package = sorted(name for name in _LAWS if name in mine)
    return tuple(_LAWS[name] for name in [*package, *(n for n in _LAWS if n not in mine)])


def law(name: str) -> WearLaw:
    """The law called ``name`` (ValueError naming the known ones)."""
    _discover()
    if name not in _LAWS:
        raise ValueError(f"unknown wear mechanism {name!r}; known: {', '.join(w.name for w in laws())}")
    return _LAWS[name]


def curve_laws() -> tuple[WearLaw, ...]:
    """The laws that store a response curve."""
    return tuple(w for w in laws() if w.curve is not None and w.parameter is not None)


def parameters() -> tuple[Parameter, ...]:
    """Every law's parameter once (laws may share one: pressure_power and its run-in)."""
    seen: dict[str, Parameter] = {}
    for w in laws():
        if w.parameter is not None:
            seen.setdefault(w.parameter.setup_key, w.parameter)
    return tuple(seen.values())


def curve_column(name: str, value: float) -> str:
    """metrics.json column of a mechanism's mass loss at a grid value, e.g.
    wear_pressure_power_m0p6_mass_loss_mg, wear_track_engagement_l1_mass_loss_mg (lambda in mm)."""
    return law(name).curve_column(value)


def curve_columns() -> tuple[str, ...]:
    """Every response-curve column a sliding run stores (a parameter scan of each mechanism, for
    reconcile's interpolation; not responses of their own)."""
    return tuple(c for w in curve_laws() for c in w.curve_columns())


def level_columns() -> tuple[str, ...]:
    """Every level-curve column a sliding run stores (metrics.json only: a law's mass loss over K,
    for a fit that calibrates K; not a column of a design's results table)."""
    return tuple(c for w in curve_laws() for c in w.level_columns())


def height_left_columns() -> tuple[str, ...]:
    """Every height-left column a sliding run stores (the durability beside a law's curve; not a
    wear response: the least wear is not the most height)."""
    return tuple(
        w.height_left_column(v)
        for w in curve_laws()
        if w.height_left is not None and w.parameter is not None
        for v in w.parameter.grid
    )


def parse_curve_column(column: str) -> tuple[WearLaw, str] | None:
    """(law, value token) of a curve column (any value, not only the grid's); None otherwise."""
    for w in curve_laws():
        if (found := w.parse_curve_column(column)) is not None:
            return w, found
    return None


def study_columns() -> tuple[str, ...]:
    """Mass-loss columns at the study's own mechanism parameters (need wear.mechanisms to name them)."""
    return tuple(w.study_column for w in laws() if w.selectable and w.study_column)


def law_of_column(column: str) -> WearLaw | None:
    """The law whose study column ``column`` is (plain Archard for mass_loss_mg)."""
    return next((w for w in laws() if w.study_column == column), None)


def wear_responses() -> tuple[str, ...]:
    """design.wear_response's allowed values: none, plain Archard, every curve column, every study column."""
    archard = tuple(w.study_column for w in laws() if not w.selectable and w.study_column)
    return (NO_WEAR_RESPONSE, *archard, *curve_columns(), *study_columns())


def _braces(tokens: Sequence[str]) -> str:
    shown = list(tokens) if len(tokens) <= 9 else [*tokens[:2], "...", *tokens[-2:]]
    return "{" + ",".join(shown) + "}"


def wear_responses_text() -> str:
    """The allowed wear responses in one line (for an error message)."""
    archard = [w.study_column for w in laws() if not w.selectable and w.study_column]
    curves = [
        f"wear_{w.name}_{w.parameter.token}{_braces([token(v) for v in w.parameter.grid])}_mass_loss_mg"
        for w in curve_laws()
        if w.parameter is not None
    ]
    studied = [w.name for w in laws() if w.selectable and w.study_column]
    parts = [NO_WEAR_RESPONSE, *archard, *curves]
    if studied:
        parts.append("wear_" + _braces(studied) + "_mass_loss_mg")
    return ", ".join(parts)


def labels() -> dict[str, tuple[str, str]]:
    """Labels of the laws' study columns and other metrics columns: {column: (what, unit)}."""
    out: dict[str, tuple[str, str]] = {}
    for w in laws():
        if w.study_column and w.selectable:
            out[w.study_column] = (w.label, "mg")
        out.update(w.labels)
    return out


def curve_label(column: str) -> str | None:
    """'Mass loss, pressure power law m = 0.6' for a curve column (the value as written in the
    name), None for any other column."""
    found = parse_curve_column(column)
    if found is None:
        return None
    w, text = found
    return f"{w.curve_label} {w.parameter.text(text.replace('p', '.'))}" if w.parameter else None


def setup_parameters(wear: object) -> dict[str, float]:
    """Every law parameter's SI value for sliding_setup.json from a study's wear section."""
    return {p.setup_key: getattr(wear, p.field) * p.si_scale for p in parameters()}
