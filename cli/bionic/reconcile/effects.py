"""The effect library: named physical extensions of the simulation model.

Each effect says in one sentence what it adds, names its parameter with unit and prior range,
which experiment kinds and responses it can change, and how it changes the study: ``engine``
values change the deck (a new run), ``post`` values change only how a run's outputs are turned
into the measured quantity (evaluated from the same run, no engine cost).  An effect is switched
on by ``apply(study, theta)``, a validated study with the effect at parameter ``theta``.

For fitting, the model's response is interpolated between simulated parameter values in the
effect's *coordinate* (a monotone transform of theta in which the response, or its reciprocal
for compliance-like effects, is close to linear); the base model sits at the effect's neutral
coordinate (e.g. the solid stalk is the hollow tube with moment-of-inertia fraction 1).
``scaling`` gives the approximate power law of the relative effect on each condition (used to
say which measurement would separate two candidates whose signatures look alike); ``switch_off``
names a measurement in which the effect vanishes (e.g. grit-free stalks), for the same purpose.

``run_kind`` maps the run kind of a measured row (its ``kind`` column) to the kind that simulates
it with the effect on: the identity for most effects; ``wear_third_body_grit`` runs ``sliding``
rows as ``sliding_grit`` (grains in the deck).  An effect with an empty ``engine`` and such a
switch costs one run of the other kind per condition; its parameter is post-processing of it;
``adds`` is what its mechanism adds to a response read from a run of that kind (the grains'
three-body wear).

An effect's own limits live in it too: ``available`` (the study), ``needs_rows`` (the measured
rows, e.g. bumped plates), ``cap`` (an upper bound from the rows' studies, e.g. a wall below half
the thinnest diameter).  ``on_rows`` is the range an effect gets on the measured rows: its prior
evaluated on every row's study and intersected (a bump flattening below 0.4 of the *smallest*
bump diameter measured), capped, its grid taken from the most limiting row and kept only where
it makes a valid study of every row; when nothing is left the effect is left out with one line
saying why (never an error).  ``floor_at_base``: the effect only adds to the response it models,
so its range starts where it stops lowering the model (candidates.py applies it on the runs).
The workflow names no effect: a new effect is one ``register``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

from bionic.errors import DataError, StudyError
from bionic.metrics.wear import mass_loss_mg
from bionic.study import Study

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

Metrics = Mapping[str, Any]


def _no_need(study: Study, observations: pd.DataFrame) -> str | None:
    return None


def _no_cap(hi: float, rows: Sequence[Study]) -> float:
    return hi


def _adds_nothing(response: str, metrics: Metrics, study: Study) -> float:
    return 0.0


@dataclass(frozen=True)
class RowRange:
    """An effect's range on the measured rows (`Effect.on_rows`): fit bounds, simulated grid, one
    line when they differ from the study's own (`adapted`), or why the effect is left out."""

    bounds: tuple[float, float]
    grid: tuple[float, ...]
    adapted: str | None = None
    left_out: str | None = None


@dataclass(frozen=True)
class Effect:
    """One candidate extension of the model (see the module docstring)."""

    name: str
    title: str
    description: str
    parameter: str
    symbol: str
    unit: str
    scale: float  # display unit per SI-or-study unit of theta (e.g. 1e-12)
    display_unit: str
    kinds: tuple[str, ...]
    responses: tuple[str, ...]
    prior: Callable[[Study], tuple[float, float]]
    grid: Callable[[Study], tuple[float, ...]]
    engine: Callable[[float, Study], dict[str, Any]]
    post: Callable[[float, Study], dict[str, Any]]
    coordinate: Callable[[float, Study], float]
    neutral_coordinate: Callable[[Study], float | None]
    neutral_side: str  # "high" | "low": prior end where the effect vanishes
    log_scale: bool = False  # fit in log(theta)
    reciprocal: bool = False  # interpolate 1/y (compliance-like effects)
    scaling: dict[str, float] = field(default_factory=dict)
    available: Callable[[Study], str | None] = lambda study: None
    how: str = ""  # how it changes the study, in words
    notes: str = ""
    run_kind: Callable[[str], str] = lambda kind: kind  # measured kind -> run kind with the effect on
    switch_off: str = ""  # a measurement in which the effect vanishes (separating words)
    needs_rows: Callable[[Study, pd.DataFrame], str | None] = _no_need  # why the measured rows miss it
    cap: Callable[[float, Sequence[Study]], float] = _no_cap  # upper fit bound given the rows' studies
    adds: Callable[[str, Metrics, Study], float] = _adds_nothing  # added to a response of its own run kind
    range_words: str = ""  # why the prior depends on a row's study (shown when the range adapts)
    floor_at_base: bool = False  # its mechanism only adds: the range starts where it stops lowering the model
    floor_words: str = ""  # the floor's argument, in words
    #: its response is not proportional to a scale (a law nonlinear in K): its model gives the rows at
    #: any scale factor (scales.ScaleDependent), so the scale is fitted on its reference rows and the
    #: other rows are predicted at the fitted value, not multiplied by it
    scale_nonlinear: bool = False

    @property
    def exact(self) -> bool:
        """True when the effect is post-processing only: evaluated exactly at every theta from one
        run per condition (the base runs, or the runs of its own kind when it switches the kind)."""
        return not self.engine(1.0, Study())

    def switches_kind(self, kind: str) -> bool:
        """True when rows of measured `kind` are simulated by another run kind with the effect on."""
        return self.run_kind(kind) != kind

    def own_run_kind(self, run_kind: str) -> bool:
        """True when `run_kind` is a kind this effect switches measured rows to (its `adds` applies)."""
        return any(self.run_kind(k) == run_kind != k for k in self.kinds)

    def why_not(self, base: Study, observations: pd.DataFrame) -> str | None:
        """Why the effect cannot be tried on these measured rows (None: it can)."""
        why = self.available(base)
        if why is None and not (set(self.kinds) & set(observations["kind"])):
            why = f"acts on {', '.join(self.kinds)} experiments; none measured"
        if why is None and not (set(self.responses) & set(observations["response"])):
            why = f"changes {', '.join(self.responses)}; none measured"
        return why if why is not None else self.needs_rows(base, observations)

    def bounds(self, base: Study, rows: Sequence[Study]) -> tuple[float, float]:
        """The fit range on these rows (`on_rows`; an effect left out is a DataError)."""
        got = self.on_rows(base, rows)
        if got.left_out is not None:
            raise DataError(f"effect {self.name}: {got.left_out}")
        return got.bounds

    def _valid_on(self, theta: float, rows: Sequence[Study], values: Callable[[float, Study], dict[str, Any]]) -> bool:
        """True when `values(theta, row)` makes a valid study of every row."""
        for row in rows:
            try:
                row.with_values(values(theta, row))
            except StudyError:
                return False
        return True

    def _bracket(self, study: Study, lo: float, hi: float, grid: Sequence[float]) -> tuple[float, float]:
        """The prior [lo, hi] cut to where the simulated points (and the base model) bracket it."""
        if self.exact:
            return lo, hi
        if not grid:
            return lo, lo
        if self.neutral_coordinate(study) is None:  # the base model is not on this effect's curve
            return max(lo, min(grid)), min(hi, max(grid))
        if self.neutral_side == "high":
            return max(lo, min(grid)), hi
        return lo, min(hi, max(grid))

    def _range_text(self, lo: float, hi: float) -> str:
        return f"{lo * self.scale:.3g}-{hi * self.scale:.3g} {self.display_unit}".rstrip()

    def on_rows(self, base: Study, rows: Sequence[Study]) -> RowRange:
        """The range on these rows (module docstring): the prior of every row intersected and
        capped, the grid of the most limiting row where it makes valid studies of every row, the
        fit range those points bracket; `left_out` (one line) when nothing is left."""
        studies = [base, *rows]
        priors = [self.prior(s) for s in studies]
        lo, hi = max(p[0] for p in priors), min(p[1] for p in priors)
        hi = self.cap(hi, rows)
        own = self.fit_range(base)
        limiting = studies[min(range(len(studies)), key=lambda i: priors[i][1])]
        simulated = tuple(float(t) for t in self.grid(limiting))
        grid = tuple(t for t in simulated if lo <= t <= hi and self._valid_on(t, rows, self.engine))
        why = f" ({self.range_words})" if self.range_words else ""
        if not hi > lo:
            return RowRange(
                (lo, hi),
                grid,
                left_out=f"no {self.parameter} is possible on these rows: range {self._range_text(lo, hi)}{why}",
            )
        flo, fhi = self._bracket(base, lo, hi, grid)
        if not fhi > flo:
            return RowRange(
                (flo, fhi),
                grid,
                left_out=f"none of its simulated {self.symbol} "
                f"({', '.join(f'{t * self.scale:.3g}' for t in simulated)} {self.display_unit}) fits these rows "
                f"(range {self._range_text(lo, hi)}{why})",
            )
        for end in (flo, fhi):
            if not self._valid_on(end, rows, lambda t, r: {**self.engine(t, r), **self.post(t, r)}):
                return RowRange(
                    (flo, fhi),
                    grid,
                    left_out=f"{self.symbol} = {end * self.scale:.3g} {self.display_unit} makes an "
                    f"invalid study of a measured row (range {self._range_text(flo, fhi)})",
                )
        adapted = None
        if (flo, fhi) != own or (not self.exact and grid != tuple(float(t) for t in self.grid(base))):
            grid_words = (
                f", simulated at {', '.join(f'{t * self.scale:.3g}' for t in grid)} {self.display_unit}".rstrip()
                if not self.exact
                else ""
            )
            adapted = (
                f"{self.parameter} range {self._range_text(flo, fhi)} on these rows{grid_words} (the study's own: "
                f"{self._range_text(*own)}){why}"
            )
        return RowRange((flo, fhi), grid, adapted)

    def apply(self, study: Study, theta: float) -> Study:
        """The study with this effect switched on at parameter theta (validated)."""
        return study.with_values({**self.engine(theta, study), **self.post(theta, study)})

    def fit_range(self, study: Study) -> tuple[float, float]:
        """Parameter range a fit may use on the study's own plate and stalk: the prior, cut to where
        simulated points bracket it (`on_rows`: the same on measured rows)."""
        lo, hi = self.prior(study)
        return self._bracket(study, lo, hi, tuple(self.grid(study)))

    def describe(self, theta: float, se: float | None = None, span: tuple[float, float] | None = None) -> str:
        """Words a user understands, e.g. 'hollow cross-section: wall thickness 0.45 ± 0.05 mm'.

        An infinite se, or one wider than the fit range `span`, is 'not identifiable' (the data do not
        pin the parameter inside its range); a se that is not defined (nan) is said so."""
        value = theta * self.scale
        head = f"{self.title}: {self.parameter}"
        if se is not None and (math.isinf(se) or (span is not None and se > abs(span[1] - span[0]) > 0)):
            where = f" within {self._range_text(*span)}" if span is not None else ""
            return (
                f"{head} not identifiable (fit at {value:.3g} {self.display_unit}".rstrip()
                + f"; the data do not pin it{where})"
            )
        if se is None or not math.isfinite(se):
            tail = "" if se is None else " (uncertainty not defined)"
            return f"{head} {value:.4g} {self.display_unit}".rstrip() + tail
        err = se * self.scale
        if err > 0:
            exponent = int(math.floor(math.log10(err)))
            leading = err / 10.0**exponent
            digits = max(0, -exponent + (1 if leading < 2.95 else 0))
        else:
            digits = 3
        if digits > 6 or abs(value) >= 1e4 or (0 < abs(value) < 1e-3):  # not "0.000000 ± 0.000000"
            return f"{head} {value:.3g} ± {err:.2g} {self.display_unit}".rstrip()
        return f"{head} {value:.{digits}f} ± {err:.{digits}f} {self.display_unit}".rstrip()

    def card(self, study: Study) -> dict[str, Any]:
        """The library entry as plain data (reconcile.json, `bionic reconcile --list-effects`)."""
        lo, hi = self.prior(study)
        return {
            "name": self.name,
            "title": self.title,
            "description": self.description,
            "parameter": self.parameter,
            "symbol": self.symbol,
            "unit": self.unit,
            "prior": [lo, hi],
            "grid": list(self.grid(study)),
            "kinds": list(self.kinds),
            "responses": list(self.responses),
            "changes_study": self.how,
            "run_kind": {k: self.run_kind(k) for k in self.kinds if self.switches_kind(k)},
            "engine_cost": self._cost(study),
            "scaling": dict(self.scaling),
            "available": self.available(study) or "yes",
            "notes": self.notes,
        }

    def _cost(self, study: Study) -> str:
        switched = [self.run_kind(k) for k in self.kinds if self.switches_kind(k)]
        if self.exact and switched:
            return (
                f"one {', '.join(switched)} run per condition (the parameter is post-processing of it; the "
                f"re-simulation reuses it)"
            )
        if self.exact:
            return "none (post-processing of the base runs)"
        return f"{len(self.grid(study))} extra runs per condition (fewer when a grid point is the base)"


# ------------------------------------------------------------------------------ helpers
def _d_mm(study: Study) -> float:
    return float(study.stalk.outer_diameter_mm)


def _moment_fraction(w_mm: float, d_mm: float) -> float:
    """I_hollow / I_solid of a tube of outer diameter d and wall w (1 for a solid rod)."""
    inner = max(d_mm - 2.0 * w_mm, 0.0)
    return 1.0 - (inner / d_mm) ** 4


def _has_field(section: Any, name: str) -> bool:
    return name in type(section).model_fields


def _solid_only(study: Study) -> str | None:
    return None if study.stalk.section == "solid" else "the study's stalk is already hollow"


#: hollow-wall fits stay below this fraction of the thinnest stalk's diameter (2w < d)
WALL_CAP_FRACTION = 0.45


def _wall_cap(hi: float, rows: Sequence[Study]) -> float:
    """A wall must stay below half the thinnest diameter of the measured stalks."""
    return min(hi, WALL_CAP_FRACTION * min(r.stalk.outer_diameter_mm for r in rows))


def _plates_of_rows(base: Study, observations: pd.DataFrame, response: str | None = None) -> list[str]:
    """The plate kind of every sliding row (of `response`, if given; a blank plate_kind: the study's)."""
    sliding = observations[observations["kind"] == "sliding"]
    if response is not None:
        sliding = sliding[sliding["response"] == response]
    return [
        base.plate.kind if "plate_kind" not in sliding or v is None or (isinstance(v, float) and math.isnan(v)) else v
        for v in (sliding["plate_kind"] if "plate_kind" in sliding else [None] * len(sliding))
    ]


def _bumped_rows(base: Study, observations: pd.DataFrame) -> str | None:
    """Bump flattening acts only when a sliding row is on a bumped plate (a blank plate_kind: the study's)."""
    if "bumped" in _plates_of_rows(base, observations):
        return None
    return "acts on bumped plates; only smooth plates measured"


def _smooth_and_bumped_mass_loss(base: Study, observations: pd.DataFrame) -> str | None:
    """The run-in needs K calibrated where it is linear (a smooth plate's mass loss) and a bumped
    plate's mass loss to act on."""
    plates = _plates_of_rows(base, observations, "mass_loss_mg")
    if "smooth" not in plates:
        return (
            "needs a smooth plate's mass loss: its loss is not proportional to K on bumps, so K is calibrated "
            "on the smooth rows (no caps to flatten); none measured"
        )
    return None if "bumped" in plates else "acts on bumped plates; no bumped plate's mass loss measured"


# ------------------------------------------------------------------------------ the library
HOLLOW_SECTION = Effect(
    name="hollow_section",
    title="hollow cross-section",
    description="The real stalk is a hollow tube with wall thickness w, not a solid rod of the same wall "
    "material: it bends more easily (I and shear area of the annulus) and weighs less.",
    parameter="wall thickness",
    symbol="w",
    unit="mm",
    scale=1.0,
    display_unit="mm",
    kinds=("bending", "sliding"),
    responses=("bending_modulus_Pa", "bending_stiffness_N_per_m", "normal_force_N"),
    prior=lambda s: (0.2, 2.0),
    grid=lambda s: (0.4,),
    engine=lambda w, s: {"stalk.section": "hollow", "stalk.wall_thickness_mm": float(w)},
    post=lambda w, s: {},
    coordinate=lambda w, s: _moment_fraction(w, _d_mm(s)),
    neutral_coordinate=lambda s: 1.0,
    neutral_side="high",
    scaling={"span_mm": 0.0, "stalk_diameter_mm": 2.0},
    available=_solid_only,
    cap=_wall_cap,
    range_words="w below 0.45 of the thinnest stalk diameter measured (a tube needs 2w < d)",
    how="stalk.section: hollow, stalk.wall_thickness_mm: w (the bonds get the annulus' I and area; "
    "the bond stiffness per area, i.e. the wall material, is unchanged)",
    notes="interpolated in the moment-of-inertia fraction 1 - (1 - 2w/d)^4, in which the bending stiffness "
    "is linear (EI = k_n a I_annulus): one simulated wall plus the solid stalk (fraction 1) suffice. "
    "The fit is capped below 0.45 d of the thinnest stalk.",
)

HOLLOW_MODULUS = Effect(
    name="hollow_modulus",
    title="hollow cross-section (modulus on the tube's I)",
    description="The measured modulus was evaluated with the hollow tube's I = pi/64 [d^4 - (d-2w)^4] "
    "(paper Eq. 2), the model's with the solid I of its flexurally equivalent chain: "
    "referring the model to the tube multiplies its modulus by I_solid / I_hollow "
    "(the paper's moment-of-inertia correction, 2.164 vs 1.814 GPa).",
    parameter="wall thickness",
    symbol="w",
    unit="mm",
    scale=1.0,
    display_unit="mm",
    kinds=("bending",),
    responses=("bending_modulus_Pa",),
    prior=lambda s: (0.2, 2.0),
    grid=lambda s: (),
    engine=lambda w, s: {},
    post=lambda w, s: {"bending.modulus_section": "hollow", "stalk.wall_thickness_mm": float(w)},
    coordinate=lambda w, s: w,
    neutral_coordinate=lambda s: None,
    neutral_side="high",
    scaling={"span_mm": 0.0, "stalk_diameter_mm": 2.5},
    available=lambda s: (
        None if s.bending.modulus_section == "solid" else "the study's modulus is already on the hollow I"
    ),
    cap=_wall_cap,
    range_words="w below 0.45 of the thinnest stalk diameter measured (a tube needs 2w < d)",
    how="bending.modulus_section: hollow, stalk.wall_thickness_mm: w (post-processing: the same runs)",
    notes="changes no physics: the bending stiffness is the model's; only the I in Eq. (2) changes.",
)

SHEAR_COMPLIANCE = Effect(
    name="shear_compliance",
    title="transverse shear compliance",
    description="The stalk is softer in shear than the bond assumes (Timoshenko beam): the extra "
    "deflection L / (4 kappa G A) lowers the apparent modulus at short spans (~ d^2 / L^2).",
    parameter="bond tangential stiffness",
    symbol="k_t",
    unit="N/m^3",
    scale=1e-12,
    display_unit="x 1e12 N/m^3",
    kinds=("bending",),
    responses=("bending_modulus_Pa", "bending_stiffness_N_per_m"),
    prior=lambda s: (0.12 * s.stalk.bond.tangential_stiffness_N_per_m3, s.stalk.bond.tangential_stiffness_N_per_m3),
    grid=lambda s: (0.12 * s.stalk.bond.tangential_stiffness_N_per_m3,),
    engine=lambda k, s: {"stalk.bond.tangential_stiffness_N_per_m3": float(k)},
    post=lambda k, s: {},
    coordinate=lambda k, s: 1e12 / k,
    neutral_coordinate=lambda s: 1e12 / s.stalk.bond.tangential_stiffness_N_per_m3,
    neutral_side="high",
    log_scale=True,
    reciprocal=True,
    scaling={"span_mm": -2.0, "stalk_diameter_mm": 2.0},
    how="stalk.bond.tangential_stiffness_N_per_m3: k_t (the truss' face diagonals carry GA = k_t A_b a)",
    notes="interpolated as 1/E linear in 1/k_t (Timoshenko: shear compliance L / (4 kappa G A) adds to the "
    "bending compliance): one simulated k_t plus the base suffice.",
)


def _indentation_available(study: Study) -> str | None:
    if not _has_field(study.bending, "deflection_basis"):
        return "this bionic has no bending.deflection_basis field"
    return None


INDENTATION = Effect(
    name="indentation",
    title="local indentation at the loading points",
    description="The measured deflection is the crosshead travel, which includes the local (Hertzian) "
    "indentation of the stalk at the indenter and the supports; its compliance does not grow "
    "with the span, so it lowers the apparent modulus most at short spans (~ d^4 / L^3).",
    parameter="stalk contact modulus",
    symbol="E_c",
    unit="Pa",
    scale=1e-6,
    display_unit="MPa",
    kinds=("bending",),
    responses=("bending_modulus_Pa", "bending_stiffness_N_per_m"),
    prior=lambda s: (2.0e7, 1.0e9),
    grid=lambda s: (2.0e7, 1.0e8, 1.0e9),
    engine=lambda e, s: {"materials.stalk_youngs_modulus_Pa": float(e)},
    post=lambda e, s: {"bending.deflection_basis": "crosshead"},
    coordinate=lambda e, s: (e / 1e8) ** (-0.6),
    neutral_coordinate=lambda s: None,
    neutral_side="high",
    log_scale=True,
    reciprocal=True,
    scaling={"span_mm": -3.0, "stalk_diameter_mm": 3.7},
    available=_indentation_available,
    how="bending.deflection_basis: crosshead (deflection from the indenter travel), "
    "materials.stalk_youngs_modulus_Pa: E_c (contact stiffness of the stalk)",
    notes="interpolated as 1/E in E_c^(-0.6) (the excess crosshead compliance measured on the model falls "
    "as E_c^-0.6, near Hertz' E^(-2/3)) over three simulated E_c; the axis deflection of the base model is "
    "not the E_c -> infinity limit of the crosshead (the steel tools' own contact compliance remains), so "
    "the base is not on this curve and the fit stays within the simulated E_c. Hertz makes the effect "
    "depend on the force level too (F^(-1/3)): the stiffness at two load levels separates it from shear.",
)

FREE_ROTATION = Effect(
    name="free_rotation",
    title="free sphere rotation with rolling resistance",
    description="The stalk's surface rolls as well as slides on the plate: with free rotation the "
    "resistance is the rolling friction mu_r, not the sliding friction, so the friction "
    "coefficient and the slip (Archard wear) drop.",
    parameter="rolling friction coefficient",
    symbol="mu_r",
    unit="-",
    scale=1.0,
    display_unit="",
    kinds=("sliding",),
    responses=("friction_coefficient", "mass_loss_mg"),
    prior=lambda s: (0.05, s.materials.stalk_steel_friction),
    grid=lambda s: (0.05,),
    engine=lambda m, s: {"sliding.sphere_rotation": "free", "materials.stalk_steel_rolling_friction": float(m)},
    post=lambda m, s: {},
    coordinate=lambda m, s: m,
    neutral_coordinate=lambda s: (
        float(s.materials.stalk_steel_friction) if s.sliding.sphere_rotation == "locked" else None
    ),
    neutral_side="high",
    scaling={"load_N": 0.0, "speed_mm_per_s": 0.0},
    available=lambda s: None if s.sliding.sphere_rotation == "locked" else "the study's spheres already rotate",
    how="sliding.sphere_rotation: free, materials.stalk_steel_rolling_friction: mu_r",
    notes="the locked model is taken as free rotation with mu_r = mu (rolling resistance at least the sliding "
    "friction keeps the spheres from rolling); the friction coefficient is interpolated linearly in mu_r "
    "between one simulated mu_r and that point (rolling: friction ~ mu_r).",
)

COHESION = Effect(
    name="cohesion",
    title="wet-stalk adhesion (cohesion)",
    description="A wet stalk sticks to the steel (SJKR cohesion): the adhesion adds to the normal load in "
    "the contacts, so friction and wear per unit applied load rise, most at small loads.",
    parameter="cohesion energy density",
    symbol="c",
    unit="J/m^3",
    scale=1e-3,
    display_unit="kJ/m^3",
    kinds=("sliding",),
    responses=("friction_coefficient", "normal_force_N", "normal_force_per_contact_N", "mass_loss_mg"),
    prior=lambda s: (0.0, 3.0e5),
    grid=lambda s: (3.0e5,),
    engine=lambda c, s: {"sliding.cohesion_energy_density_J_per_m3": float(c)},
    post=lambda c, s: {},
    coordinate=lambda c, s: c,
    neutral_coordinate=lambda s: float(s.sliding.cohesion_energy_density_J_per_m3),
    neutral_side="low",
    scaling={"load_N": -1.0},
    how="sliding.cohesion_energy_density_J_per_m3: c",
)

FINNIE_WEAR = Effect(
    name="finnie_wear",
    title="impact (Finnie) wear added to Archard wear",
    description="Besides sliding (Archard) wear the stalk's impacts on the bump flanks cut the steel "
    "(Finnie erosion, angle-dependent): the mass loss rises where contacts are steep and fast.",
    parameter="Finnie weight",
    symbol="w_F",
    unit="-",
    scale=1e-9,
    display_unit="x 1e9",
    kinds=("sliding",),
    responses=("mass_loss_mg",),
    prior=lambda s: (0.0, 1.0e11),
    grid=lambda s: (),
    engine=lambda w, s: {},
    post=lambda w, s: {"wear.finnie_weight": float(w)},
    coordinate=lambda w, s: w,
    neutral_coordinate=lambda s: None,
    neutral_side="low",
    scaling={"speed_mm_per_s": 1.0},
    how="wear.finnie_weight: w_F (post-processing of the same runs' contact data: V = K/H (Archard "
    "integral + w_F x Finnie integral))",
)

BUMP_FLATTENING = Effect(
    name="bump_flattening",
    title="wear-driven flattening of the bump tops",
    description="After hours of wear the bump tops are flattened: a spherical cap of height D/2 - f "
    "instead of a hemisphere, which changes the contact pressure and the friction on bumped plates.",
    parameter="flattening",
    symbol="f",
    unit="mm",
    scale=1.0,
    display_unit="mm",
    kinds=("sliding",),
    responses=("friction_coefficient", "normal_force_per_contact_N", "mass_loss_mg"),
    prior=lambda s: (0.0, 0.4 * s.plate.bump_diameter_mm),
    grid=lambda s: (0.2 * s.plate.bump_diameter_mm, 0.4 * s.plate.bump_diameter_mm),
    engine=lambda f, s: {"plate.bump_flattening_mm": float(f)},
    post=lambda f, s: {},
    coordinate=lambda f, s: f,
    neutral_coordinate=lambda s: float(s.plate.bump_flattening_mm),
    neutral_side="low",
    scaling={"plate_kind": 0.0},
    needs_rows=_bumped_rows,
    range_words="f up to 0.4 D of the smallest bump diameter measured: a cap of height D/2 - f needs f < D/2, "
    "kept 20 % below it",
    how="plate.bump_flattening_mm: f (bumped plates only; a smooth plate is unchanged)",
    notes="prior [0, 0.4 D] on the smallest D of the measured rows (f < D/2 is a cap at all; 0.4 D leaves a "
    "cap of height 0.1 D, a bump worn nearly flat); simulated at 0.2 D and 0.4 D of that row.",
)

#: the library: a registry of effects, name -> Effect.  A new effect is one additive entry:
#: define an Effect and `register` it (docs/reconcile.md, "Adding an effect").
LIBRARY: dict[str, Effect] = {}


def register(effect: Effect) -> Effect:
    """Add one effect to the library (names are unique); returns it, so it can decorate a definition."""
    if effect.name in LIBRARY:
        raise ValueError(f"effect {effect.name!r} is already in the library")
    LIBRARY[effect.name] = effect
    return effect


for _effect in (
    HOLLOW_SECTION,
    HOLLOW_MODULUS,
    SHEAR_COMPLIANCE,
    INDENTATION,
    FREE_ROTATION,
    COHESION,
    FINNIE_WEAR,
    BUMP_FLATTENING,
):
    register(_effect)


# ------------------------------------------------------------------------------ wear mechanisms
# Post-processing effects: every sliding run stores the mechanism's response curve
# (bionic.metrics.mechanisms.mechanism_curves), so a parameter value costs no run;
# predict_response reads the mass loss of the study's wear.mechanisms from it.
WEAR_PRESSURE_POWER = register(
    Effect(
        name="wear_pressure_power",
        title="pressure-dependent wear law on the Hertz contact patches",
        description="The local wear law is dh/ds = K (p/H)^m instead of Archard's m = 1, evaluated on the continuum "
        "contact patches (the stalk's line contact on the flat plate, the stalk-on-cap ellipses) with "
        "the patch force from the simulation: with m < 1 (soft-abrasive wear limited by the contact "
        "area) the high-pressure bump contacts wear less per unit load than the line contact.",
        parameter="pressure exponent",
        symbol="m",
        unit="-",
        scale=1.0,
        display_unit="",
        kinds=("sliding",),
        responses=("mass_loss_mg",),
        prior=lambda s: (0.0, 1.0),
        grid=lambda s: (),
        engine=lambda m, s: {},
        post=lambda m, s: {"wear.mechanisms": ("pressure_power",), "wear.pressure_exponent": float(m)},
        coordinate=lambda m, s: m,
        neutral_coordinate=lambda s: 1.0,
        neutral_side="high",
        scaling={"load_N": 0.12, "bump_spacing_mm": -0.02},  # bumped/smooth ratio, measured 0.5 -> 1 N, S 1 -> 3 mm
        how="wear.mechanisms: [pressure_power], wear.pressure_exponent: m (post-processing of the same runs: "
        "the run's stored curve of the mass loss over m)",
        notes="initial cap geometry (docs/wear-mechanisms.md: -64 % at m = 0.59, but the initial caps last minutes "
        "of the 240 h; with the caps wearing flat (pressure_power_run_in on the worn-cap contact, "
        "docs/wear-evolving.md) no m in [0, 1] gives -64 %; that law is the effect wear_run_in).",
    )
)

WEAR_TRACK_ENGAGEMENT = register(
    Effect(
        name="wear_track_engagement",
        title="abrasive engagement growing along uninterrupted contact tracks",
        description="Ploughing grooves form along an uninterrupted contact track: the wear rate of a track rises "
        "as 1 - exp(-s/lambda) with its continuous sliding length s and restarts when the stalk leaves "
        "the surface; the bumps interrupt the tracks (median 60 um on a bump), the smooth plate's line "
        "contact never breaks.",
        parameter="engagement length",
        symbol="lambda",
        unit="mm",
        scale=1.0,
        display_unit="mm",
        kinds=("sliding",),
        responses=("mass_loss_mg",),
        prior=lambda s: (0.0, 5.0),
        grid=lambda s: (),
        engine=lambda lam, s: {},
        post=lambda lam, s: {"wear.mechanisms": ("track_engagement",), "wear.engagement_length_mm": float(lam)},
        coordinate=lambda lam, s: lam,
        neutral_coordinate=lambda s: 0.0,
        neutral_side="low",
        scaling={"load_N": 0.25, "bump_spacing_mm": -0.03},  # bumped/smooth ratio, measured 0.5 -> 1 N, S 1 -> 3 mm
        how="wear.mechanisms: [track_engagement], wear.engagement_length_mm: lambda (post-processing of the same "
        "runs: the run's stored curve of the mass loss over lambda)",
    )
)


#: the same parameter and prior as the pressure law (m = 1: a cap's rate does not depend on its shape)
WEAR_RUN_IN = register(
    replace(
        WEAR_PRESSURE_POWER,
        name="wear_run_in",
        title="pressure-dependent wear with the bump caps wearing flat over the test (run-in)",
        description="The local wear law is dh/ds = K (p/H)^m, and the bump caps wear flat as the test goes on: "
        "each touched bump keeps the contact duty of the simulation (force, slip, how often it is touched) "
        "while its cap's contact is re-evaluated on the worn cap (ellipse, plateau strip, flat punch) over the "
        "whole test; with m < 1 a flattening cap's wear per unit load rises toward the line contact's, so the "
        "bumped plate's advantage shrinks with time and with K's level.",
        post=lambda m, s: {
            "wear.mechanisms": ("pressure_power_run_in",),
            "wear.pressure_exponent": float(m),
            "wear.run_in_level": "archard_K",
        },
        # bumped/smooth ratio, measured at m = 0.3 with K at the paper's smooth rate (20 mm quick stalk, the
        # same K at both values): 0.5 -> 1 N, S 1 -> 3 mm, weighed at 24 -> 240 h (at m = 0 / 0.6: 0.083 /
        # 0.040, -0.17 / -0.03, 0.14 / 0.05); the initial-cap law's and track engagement's ratios do not
        # move with the weighing time
        scaling={"load_N": 0.065, "bump_spacing_mm": -0.10, "test_duration_h": 0.09},
        needs_rows=_smooth_and_bumped_mass_loss,
        scale_nonlinear=True,
        how="wear.mechanisms: [pressure_power_run_in], wear.pressure_exponent: m, wear.run_in_level: archard_K "
        "(post-processing of the same runs: each run's stored level curves of the mass loss over m and K)",
        notes="the bumped plate's loss is not proportional to K (K's level sets how far the caps flatten: its "
        "elasticity in K is 1.0-1.13), so K is fitted on the smooth rows, where it is, and the bumped rows are "
        "predicted at the fitted K with its uncertainty through their derivative in K (scales.py); the mass "
        "loss depends on K, H and the duration only through K H^-m T. On the paper's plate no m in [0, 1] "
        "gives -64 % (docs/wear-evolving.md).",
    )
)


def _grit_available(study: Study) -> str | None:
    """The sliding_grit kind's limits (kinds/sliding_grit.py): fixed-sphere bumps, constant load."""
    if study.plate.representation != "spheres":
        return f"plate.representation = {study.plate.representation!r}: the grit run kind needs 'spheres'"
    if study.sliding.load_mode != "addforce":
        return f"sliding.load_mode = {study.sliding.load_mode!r}: the grit run kind needs 'addforce'"
    return None


#: prior of K_3/K (docs/wear-mechanisms.md, "third-body grit", argues both ends).
#: Lower end 1: a hard grain (silica, HV ~1000) cuts the steel at least as readily per unit of its
#: load x transit distance as the stalk's soft-abrasive contact does per unit of its own (K_3 >= K);
#: the decisive physical floor is stronger and is applied on the runs (Effect.floor_at_base): the
#: grains' wear of the plate they carry the stalk on is at least the stalk's own wear they replace.
#: Upper end 30: three-body abrasion by loose hard grains has K_3 ~ 1e-4 - 1e-3 (Rabinowicz 1995,
#: ch. 8); K_3/K = 30 at K_3 = 1e-3 means a stalk whose own two-body K is 3.3e-5, ten times below the
#: Archard K the smooth plate's loss calibrates without grit (3.3e-4): beyond that the grains would do
#: practically all the wear, a claim the paper's worn surfaces (soft-abrasive micro-cutting by the
#: stalk) do not support.
GRIT_K_RATIO_MIN = 1.0
GRIT_K_RATIO_MAX = 30.0


def third_body_mass_loss_mg(metrics: Metrics, study: Study) -> float:
    """Three-body (grit) mass loss [mg] of a sliding_grit run at the study's K_3 = third_body_K_ratio x
    archard_K and H: K_3/H x the grains' transit work on the steel, scaled from the steady window to the
    test duration (bionic.metrics.grit; linear in K_3, so one run serves every ratio)."""
    wear = study.wear
    volume = wear.third_body_K_ratio * wear.archard_K / wear.hardness_Pa * float(metrics["grit_transit_work_N_m"])
    return mass_loss_mg(
        volume, float(metrics["steady_time_s"]), wear.test_duration_h, study.materials.steel_density_kg_per_m3
    )


def _grit_adds(response: str, metrics: Metrics, study: Study) -> float:
    """On a sliding_grit run the grains' three-body wear adds to the stalk's own mass loss."""
    return third_body_mass_loss_mg(metrics, study) if response == "mass_loss_mg" else 0.0


WEAR_THIRD_BODY_GRIT = register(
    Effect(
        name="wear_third_body_grit",
        title="third-body grit wear, grains trapped in the valleys",
        description="Hard grains carried by field straw (soil grit, shed silica) lie on the plate and abrade it as "
        "a third body under the stalk (three-body abrasion: dV = K_3/H x the grain's load x its transit "
        "distance over the steel); on a bumped plate the valleys trap them below the bump tops that carry "
        "the stalk, so there only the stalk's own two-body wear remains.",
        parameter="three-body / two-body wear coefficient ratio",
        symbol="K_3/K",
        unit="-",
        scale=1.0,
        display_unit="",
        kinds=("sliding",),
        responses=("mass_loss_mg",),
        prior=lambda s: (GRIT_K_RATIO_MIN, GRIT_K_RATIO_MAX),
        grid=lambda s: (),
        engine=lambda r, s: {},
        post=lambda r, s: {"wear.third_body_K_ratio": float(r)},
        run_kind=lambda kind: "sliding_grit" if kind == "sliding" else kind,
        adds=_grit_adds,
        coordinate=lambda r, s: r,
        # with grit the smooth stalk rests on grains (0 N on the steel): at K_3/K = 0 the model is not the
        # grit-free base model, whose runs have no grains at all
        neutral_coordinate=lambda s: None,
        neutral_side="low",
        # both wear volumes are linear in the load (three-body: Rabinowicz; two-body: Archard), so the bumped /
        # smooth ratio is to first order load-independent (not simulated at another load)
        scaling={"load_N": 0.0},
        available=_grit_available,
        switch_off="measure the smooth plate with grit-free (washed) stalks (its loss falls to the bumped "
        "plate's two-body level if the grit explains the gap)",
        how="run kind sliding_grit (grains of wear.grit_* on the flat plate, at the study's settings: one run per "
        "condition), wear.third_body_K_ratio: K_3/K (post-processing of that run: the three-body volume is "
        "linear in K_3)",
        floor_at_base=True,
        floor_words="below it the grains would wear the plate they carry the stalk on less than the stalk's own "
        "contact they replace: grit that abrades less than the contact it replaces is not an abrasive third "
        "body (it would be a protective third-body layer, another hypothesis)",
        notes="the base model is not on this effect's curve (with grit the smooth stalk rests on the grains, at "
        "K_3/K = 0 its wear is ~0, not Archard's), so the comparison with the base is not nested: the "
        "likelihood-ratio p is indicative, BIC (one parameter more) decides. Prior [1, 30] (GRIT_K_RATIO_MIN, "
        "GRIT_K_RATIO_MAX), raised on the runs to where the grains' wear reaches the stalk's own wear on every "
        "row they carry the stalk (floor_at_base): grit can lower the bumped/smooth ratio, never raise it. "
        "The grit runs use the study's wear.grit_* (coverage 2 %, 0.3 mm grains).",
    )
)


def select_effects(names: list[str] | None) -> list[Effect]:
    """The named effects (all when None); unknown names are a StudyError naming the allowed ones."""
    from bionic.errors import StudyError

    if not names:
        return list(LIBRARY.values())
    chosen = []
    for name in names:
        if name not in LIBRARY:
            raise StudyError(f"--effects {name!r}: unknown effect (allowed: {', '.join(LIBRARY)})")
        chosen.append(LIBRARY[name])
    return chosen
