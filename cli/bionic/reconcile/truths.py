"""Hidden truths that are not the simulator, and how a reconcile's answer is scored against them.

A reconcile tested only on data its own simulator made (the same runs, the same response curves,
the true parameter on the stored grid) is close to inverting itself.  The truths here are other
models of the wear rig, written down analytically, each a function of a measured row's study
(plate, stalk, load) giving the plate's mass loss up to one common factor (the wear coefficient the
measurement calibrates):

* `archard` -- Archard's law as the textbook states it: V = K F s / H, the same on every plate.
* `load_power` -- wear growing faster than the load, V ~ F^n with n > 1 (a mild-to-severe wear
  transition: K rising with the load), the same on every plate.
* `rigid_cylinder` -- a quasi-static rigid-cylinder model of the rig: the stalk is a rigid cylinder
  lying on the plate; on the smooth plate a Hertz line contact over its length, on a bumped plate
  it rests on the caps of every other row of the hexagonal lattice (the row parity nearest below
  it: n = L / (sqrt(3) p) caps, p = D + S), each cap a Hertz cylinder-on-sphere ellipse carrying
  F / (n cos phi) at the flank angle phi (sin phi = dy / (R_s + R), dy uniform in [0, p/4]), slipping
  a path 1 / cos phi longer than the stalk travels; the local law dh/ds = K (p/H)^m integrated over
  each Hertz patch in closed form.  Its load sharing (every carrying cap alike, no dynamics, no
  bounce, no friction) is not the simulator's; the Hertz formulas are the textbook ones
  (bionic.geometry.hertz).
* `contact_fatigue` -- Archard plus surface fatigue per load cycle: each passage over a cap is a
  load cycle whose damage grows as p^k (k = 3), integrated like the pressure law on the rigid
  cylinder's patches; bumps wear *more* than the smooth plate (its line contact's pressure is an
  order of magnitude lower).

`Expected` is the honest verdict of one case, written before it is run; `score` is the one check
of a reconcile's `Outcome` against it (used by the tests of the real reconcile and by those that
show degenerate reconcilers fail).  Light: math and the study only.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

from bionic.geometry.hertz import cylinder_on_flat, cylinder_on_sphere, effective_modulus_Pa
from bionic.reconcile.problem import Verdict
from bionic.study import Study
from bionic.units import MM

#: flank positions averaged over one half row (dy in [0, p/4]) by the midpoint rule
_FLANK_STEPS = 64


def _contact_modulus_Pa(study: Study) -> float:
    m = study.materials
    return effective_modulus_Pa(
        m.stalk_youngs_modulus_Pa, m.stalk_poisson_ratio, m.steel_youngs_modulus_Pa, m.steel_poisson_ratio
    )


def _line_integral(m: float) -> float:
    """int_{-1}^{1} (1 - u^2)^(m/2) du (the Hertz line contact's p^m over its width, in units of p0^m b)."""
    return math.sqrt(math.pi) * math.gamma(m / 2.0 + 1.0) / math.gamma(m / 2.0 + 1.5)


def pressure_integral(study: Study, m: float) -> float:
    """The rigid-cylinder model's int p^m dA per unit sliding distance [Pa^m m^2] (module docstring):
    the wear volume per metre of sliding divided by K / H^m."""
    if m < 0:
        raise ValueError(f"pressure exponent m = {m}: must be >= 0")
    load = float(study.sliding.load_N)
    radius = study.stalk.outer_diameter_mm / 2.0 * MM
    length = study.sliding.stalk_length_mm * MM
    modulus = _contact_modulus_Pa(study)
    plate = study.plate
    if plate.kind == "smooth":
        line = cylinder_on_flat(load, radius, length, modulus)
        return length * line.max_pressure_Pa**m * line.half_width_m * _line_integral(m)
    bump = plate.bump_diameter_mm / 2.0 * MM
    pitch = (plate.bump_diameter_mm + plate.bump_spacing_mm) * MM
    caps = max(length / (math.sqrt(3.0) * pitch), 1.0)
    total = 0.0
    for step in range(_FLANK_STEPS):
        dy = (step + 0.5) / _FLANK_STEPS * pitch / 4.0
        cos_phi = math.sqrt(1.0 - (dy / (radius + bump)) ** 2)
        patch = cylinder_on_sphere(load / (caps * cos_phi), radius, bump, modulus)
        total += caps * patch.max_pressure_Pa**m * patch.area_m2 * 2.0 / (m + 2.0) / cos_phi
    return total / _FLANK_STEPS


@dataclass(frozen=True)
class Truth:
    """A hidden truth: its name, what it is in words, its family ("in": a library effect of the
    simulator itself; "out": another model) and, for an analytic truth, the mass loss of a row's
    study up to the common factor (`relative`); an in-family truth is the library effect `effect`
    at `theta`, evaluated by the simulator."""

    name: str
    words: str
    family: str
    relative: Callable[[Study], float] | None = None
    effect: str | None = None
    theta: float | None = None


def archard(study: Study) -> float:
    """V ~ F (Archard, independent of the plate)."""
    return float(study.sliding.load_N)


def load_power(exponent: float, reference_N: float = 0.5) -> Callable[[Study], float]:
    """V ~ F^n, the same on every plate."""

    def relative(study: Study) -> float:
        return (float(study.sliding.load_N) / reference_N) ** exponent

    return relative


def rigid_cylinder(m: float) -> Callable[[Study], float]:
    """The pressure law at exponent m on the rigid cylinder's Hertz patches."""

    def relative(study: Study) -> float:
        return pressure_integral(study, m)

    return relative


def contact_fatigue(reference: Study, share: float = 0.8, k: float = 3.0) -> Callable[[Study], float]:
    """Archard plus fatigue per load cycle, V ~ F / F_ref + share x I_k / I_k(reference): on the
    `reference` plate (the paper's bumped plate at its load) fatigue adds `share` of the Archard
    wear, so bumped / smooth ~ 1 + share there."""
    f_ref = float(reference.sliding.load_N)
    i_ref = pressure_integral(reference, k)

    def relative(study: Study) -> float:
        return float(study.sliding.load_N) / f_ref + share * pressure_integral(study, k) / i_ref

    return relative


def mass_losses_mg(relative: Callable[[Study], float], rows: Sequence[Study], level_mg: float) -> list[float]:
    """The truth's mass loss of every row, scaled so the first row loses `level_mg`."""
    values = [relative(r) for r in rows]
    return [level_mg * v / values[0] for v in values]


# ------------------------------------------------------------------------------ scoring
@dataclass(frozen=True)
class Expected:
    """The honest answer to one case, written before it is run: the verdicts allowed, the effect
    that must be named first when the verdict names one (None: any not forbidden), its parameter
    within `tolerance` (absolute, the effect's own unit), effects that must never be named, and the
    argument in words."""

    verdicts: frozenset[Verdict]
    names: str | None = None
    theta: float | None = None
    tolerance: float | None = None
    forbidden: frozenset[str] = frozenset()
    words: str = ""

    def describe(self) -> str:
        allowed = " or ".join(sorted(str(v) for v in self.verdicts))
        named = f", naming {self.names}" if self.names else ""
        theta = f" at {self.theta:g} ± {self.tolerance:g}" if self.theta is not None and self.tolerance else ""
        never = f"; never {', '.join(sorted(self.forbidden))}" if self.forbidden else ""
        return f"{allowed}{named}{theta}{never}"


@dataclass(frozen=True)
class Outcome:
    """What a reconciler answered: its verdict, the effects it named (in order), the tied
    candidates of an ambiguous answer and the fitted parameters (of the named or tied effects)."""

    verdict: Verdict
    named: tuple[str, ...] = ()
    tied: tuple[str, ...] = ()
    parameters: Mapping[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class Check:
    passed: bool
    why: str


def score(expected: Expected, got: Outcome) -> Check:
    """The one hidden-effect check (module docstring): the verdict is one of the expected; an
    "effect" verdict names exactly the expected effect (no unneeded extra claim); "prior edge" or
    "partly explained" names it first; "ambiguous" has it among the tied; its parameter is within
    the tolerance; no forbidden effect is named."""
    verdict = Verdict(got.verdict)
    if verdict not in expected.verdicts:
        return Check(False, f"verdict {verdict}, expected {expected.describe()}")
    bad = sorted(set(got.named) & expected.forbidden)
    if bad:
        return Check(False, f"named {', '.join(bad)}, which must never be named here")
    target = expected.names
    if target is not None:
        if verdict == Verdict.EFFECT and got.named != (target,):
            return Check(False, f"effect names {', '.join(got.named) or 'nothing'}, expected exactly {target}")
        if verdict.names_effect and got.named[:1] != (target,):
            return Check(False, f"{verdict} names {', '.join(got.named) or 'nothing'} first, expected {target}")
        if verdict == Verdict.AMBIGUOUS and target not in got.tied:
            return Check(False, f"ambiguous between {', '.join(got.tied) or 'nothing'}, without {target}")
        if expected.theta is not None and expected.tolerance is not None:
            value = got.parameters.get(target, math.nan)
            if not abs(value - expected.theta) <= expected.tolerance:
                return Check(False, f"{target} = {value:.4g}, expected {expected.theta:g} ± {expected.tolerance:g}")
    return Check(True, "as expected")
