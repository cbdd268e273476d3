"""Scale (nuisance) parameters: study values that set an absolute level the measurement calibrates.

Some study values are assumptions that only set the level of a prediction: the Archard wear
coefficient K (not reported by the paper) multiplies every predicted mass loss.  Comparing an
uncalibrated level with a measurement tests the assumption, not the model: the gap would be the
scale.  Such a value is fitted as part of the base model (and of every candidate model), before
the gap is judged:

* the prediction of a row the scale acts on is ``c * m`` (c = value / study value; the response
  is linear in the value, so the fit is an exact weighted least-squares ratio, no engine runs);
* c is calibrated on the scale's *reference rows* when any are measured (for K: smooth-plate
  rows -- the plain plate is the reference experiment of a wear coefficient, and no library
  effect of the bump geometry acts there), else on all rows it acts on;
* the rows it is not calibrated on are compared with the prediction's uncertainty included
  (var = u^2 + m^2 var(c)); the chi^2 is the generalised one of these correlated residuals,
  so it has exactly n - (number of scales) degrees of freedom under the model.

Which values are scales and why (docs/reconcile.md): K for mass loss (a material-pair constant
the paper does not report; mass loss is exactly proportional to it).  Not scales: the bond
normal stiffness (it is the study's calibration to the paper's bending modulus, and a free
level would absorb the hollow-section effects the bending data test), the stalk contact modulus
(the parameter of the `indentation` effect, whose span signature the data test).
A new scale is one entry of :data:`SCALES`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from bionic.study import Study


@dataclass(frozen=True)
class Scale:
    """A study value the measurements calibrate (see the module docstring)."""

    name: str
    title: str
    field: str  # dotted study path
    symbol: str
    unit: str
    responses: tuple[str, ...]  # responses proportional to the value
    reference: Callable[[Study], bool]  # is a row (its study) a reference row?
    reference_words: str
    why: str

    def value(self, study: Study) -> float:
        return float(study.get(self.field))

    def apply(self, study: Study, value: float) -> Study:
        return study.with_values({self.field: float(value)})

    def times(self, study: Study, factor: float) -> Study:
        """`study` with the value at factor x its own, copied without validating the whole study again
        (a fit asks for thousands; a positive factor on a validated positive value stays valid)."""
        section, name = self.field.split(".")
        part = getattr(study, section)
        return study.model_copy(update={section: part.model_copy(update={name: factor * float(getattr(part, name))})})


ARCHARD_K = Scale(
    name="archard_K",
    title="Archard wear coefficient",
    field="wear.archard_K",
    symbol="K",
    unit="-",
    responses=("mass_loss_mg",),
    reference=lambda row: row.plate.kind == "smooth",
    reference_words="smooth-plate rows (the plain plate is a wear coefficient's reference test)",
    why="K is not reported by the paper (the study assumes 1e-5); the predicted mass loss is exactly "
    "proportional to it (Archard and Finnie volumes are both K/H x an integral of the same runs)",
)

#: the scale parameters; a new one is one entry
SCALES: dict[str, Scale] = {s.name: s for s in (ARCHARD_K,)}


#: (scale name, factor) -> the raw predictions of every row with that scale at factor x its study value
AtScale = Callable[[str, float], np.ndarray]


class ScaleDependent(np.ndarray):
    """Raw predictions (at the study's scales) of a model some of whose rows are not proportional to
    a scale (a law nonlinear in K: the run-in), with `at_scale` giving every row at any factor.  The
    Calibrator fits the factor on the scale's reference rows, where the response is proportional to
    it, and takes the other rows from `at_scale` at the fitted factor, their variance through the
    derivative in the factor.  Arithmetic gives plain arrays (`at_scale` is dropped), so a product of
    signatures carries it explicitly (`scale_response`, `with_scale_response`)."""

    at_scale: AtScale | None

    def __array_finalize__(self, obj: object) -> None:
        self.at_scale = None


def with_scale_response(values: np.ndarray, at_scale: AtScale) -> ScaleDependent:
    """`values` as raw predictions that know themselves at any scale factor."""
    out = np.asarray(values, float).view(ScaleDependent)
    out.at_scale = at_scale
    return out


def scale_response(pred: object) -> AtScale | None:
    """The predictions' `at_scale`, None for predictions proportional to every scale."""
    return getattr(pred, "at_scale", None)


#: relative step of the central difference of a nonlinear row in the scale factor
_FACTOR_STEP = 1e-3
#: a reference row must be proportional to its scale within this (else the calibration is not exact)
_LINEAR_TOLERANCE = 1e-6


@dataclass
class ScaleFit:
    scale: Scale
    acts: np.ndarray  # rows the scale multiplies
    reference: np.ndarray  # rows it is calibrated on
    factor: float
    factor_var: float


@dataclass
class Calibrated:
    """Predictions with the scales fitted: the scaled values, marginal z, generalised chi^2."""

    predictions: np.ndarray
    z: np.ndarray
    u_total: np.ndarray
    chi2: float
    fits: list[ScaleFit]

    @property
    def k(self) -> int:
        return len(self.fits)


class Calibrator:
    """Fits the scales of the measured responses to any vector of raw predictions."""

    def __init__(
        self,
        y: np.ndarray,
        s: np.ndarray,
        responses: Sequence[str],
        rows: Sequence[Study],
        scales: Sequence[Scale] | None = None,
        sigma_known: bool = True,
    ) -> None:
        self.y = np.asarray(y, float)
        self.s = np.asarray(s, float) if sigma_known else np.ones(len(y))
        self.sigma_known = sigma_known
        response_of_row = np.asarray(list(responses))
        self.plan: list[tuple[Scale, np.ndarray, np.ndarray]] = []
        for scale in SCALES.values() if scales is None else scales:
            acts = np.isin(response_of_row, scale.responses)
            if not acts.any():
                continue
            ref = acts & np.array([scale.reference(r) for r in rows], bool)
            self.plan.append((scale, acts, ref if ref.any() else acts))

    @property
    def k(self) -> int:
        return len(self.plan)

    def __call__(self, pred: np.ndarray, keep: np.ndarray | None = None) -> Calibrated:
        """Scale `pred` (rows outside `keep` are predicted but do not calibrate or count); rows of
        predictions that are a ScaleDependent are taken at the fitted factor (module docstring)."""
        at_scale = scale_response(pred)
        pred = np.asarray(pred, float).copy()
        n = len(pred)
        keep = np.ones(n, bool) if keep is None else np.asarray(keep, bool)
        y, s = self.y, self.s
        u_tot = s.copy()
        chi2 = 0.0
        covered = np.zeros(n, bool)
        fits: list[ScaleFit] = []
        for scale, acts, ref in self.plan:
            cal = ref & keep
            if not cal.any():
                cal = acts & keep
            m = pred[cal]
            w = 1.0 / s[cal] ** 2
            denom = float(np.sum(w * m * m))
            if denom <= 0:
                factor, var = 1.0, math.inf
            else:
                factor = float(np.sum(w * y[cal] * m) / denom)
                var = 1.0 / denom
                if not self.sigma_known:
                    dof = int(cal.sum()) - 1
                    sse = float(np.sum(w * (y[cal] - factor * m) ** 2))
                    var *= sse / dof if dof > 0 else math.nan
            raw = pred.copy()
            pred[acts] = factor * raw[acts]
            slope = raw  # d prediction / d factor
            nonlinear = acts & ~ref if ref is not acts else np.zeros(n, bool)
            if at_scale is not None and nonlinear.any() and math.isfinite(factor) and factor > 0:
                if (cal & nonlinear).any():  # no reference row kept (leave-one-out): fit on the others' curves
                    factor, var = _nonlinear_factor(at_scale, scale, y, s, cal, factor, self.sigma_known)
                    pred[acts] = factor * raw[acts]
                pred, slope = _nonlinear_rows(at_scale, scale, factor, raw, pred, nonlinear, cal & ~nonlinear)
            fits.append(ScaleFit(scale, acts, cal, factor, var))
            covered |= acts
            test = acts & keep & ~cal
            chi2 += float(np.sum(((y[cal] - pred[cal]) / s[cal]) ** 2))
            if test.any():
                mt = slope[test]
                rt = y[test] - pred[test]
                var_v = var if math.isfinite(var) else 0.0
                cov = np.diag(s[test] ** 2) + var_v * np.outer(mt, mt)
                u_tot[test] = np.sqrt(s[test] ** 2 + var_v * mt**2)
                try:
                    chi2 += float(rt @ np.linalg.solve(cov, rt))
                except np.linalg.LinAlgError:  # non-finite predictions: no valid fit at this point
                    chi2 = math.inf
        rest = keep & ~covered
        chi2 += float(np.sum(((y[rest] - pred[rest]) / s[rest]) ** 2))
        if not math.isfinite(chi2):
            chi2 = math.inf
        z = (y - pred) / u_tot
        return Calibrated(pred, z, u_tot, chi2, fits)

    def describe(self, cal: Calibrated, base: Study, labels: Sequence[str]) -> list[dict[str, Any]]:
        """The fitted scales as plain data (reconcile.json, the report)."""
        out = []
        for f in cal.fits:
            v0 = f.scale.value(base)
            se = math.sqrt(f.factor_var) if math.isfinite(f.factor_var) else math.nan
            out.append(
                {
                    "name": f.scale.name,
                    "title": f.scale.title,
                    "field": f.scale.field,
                    "symbol": f.scale.symbol,
                    "unit": f.scale.unit,
                    "study_value": v0,
                    "value": f.factor * v0,
                    "se": se * v0,
                    "factor": f.factor,
                    "factor_se": se,
                    "dof_used": 1,
                    "calibrated_on": [str(labels[int(i)]) for i in np.flatnonzero(f.reference)],
                    "acts_on": [str(labels[int(i)]) for i in np.flatnonzero(f.acts)],
                    "reference": f.scale.reference_words,
                    "why": f.scale.why,
                    "words": f"{f.scale.title} {f.scale.symbol} = {f.factor * v0:.4g} ± {se * v0:.2g} "
                    f"(study value {v0:.3g}; calibrated on "
                    f"{', '.join(str(labels[int(i)]) for i in np.flatnonzero(f.reference))})",
                }
            )
        return out

    def apply_to_study(self, cal: Calibrated, study: Study) -> Study:
        """The study with every fitted scale set to its calibrated value."""
        for f in cal.fits:
            study = f.scale.apply(study, f.factor * f.scale.value(study))
        return study


def _nonlinear_rows(
    at_scale: AtScale,
    scale: Scale,
    factor: float,
    raw: np.ndarray,
    pred: np.ndarray,
    rows: np.ndarray,
    reference: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """(predictions, d predictions / d factor) with `rows` (the scale acts on them, they are not its
    reference rows) taken from `at_scale` at the fitted factor (central difference for the
    derivative).  A `reference` row must be proportional to the scale (what makes the fit exact):
    else a ValueError names it."""
    mid = np.asarray(at_scale(scale.name, factor), float)
    finite = reference & np.isfinite(mid) & np.isfinite(raw)  # a row outside the curves' range is NaN either way
    off = finite & ~np.isclose(mid, factor * raw, rtol=_LINEAR_TOLERANCE, atol=0.0)
    if off.any():
        names = ", ".join(str(int(i)) for i in np.flatnonzero(off))
        raise ValueError(f"scale {scale.name}: reference rows {names} are not proportional to it")
    up = np.asarray(at_scale(scale.name, factor * (1.0 + _FACTOR_STEP)), float)
    down = np.asarray(at_scale(scale.name, factor * (1.0 - _FACTOR_STEP)), float)
    pred, slope = pred.copy(), raw.copy()
    pred[rows] = mid[rows]
    slope[rows] = ((up - down) / (2.0 * _FACTOR_STEP * factor))[rows]
    return pred, slope


def _nonlinear_factor(
    at_scale: AtScale,
    scale: Scale,
    y: np.ndarray,
    s: np.ndarray,
    cal: np.ndarray,
    start: float,
    sigma_known: bool,
) -> tuple[float, float]:
    """(factor, its variance) by weighted least squares of rows not proportional to the scale
    (bounded Brent in log factor within 1000x of the proportional fit `start`; Gauss-Newton variance)."""
    from scipy import optimize

    w = 1.0 / s[cal] ** 2

    def sse(log_f: float) -> float:
        r = y[cal] - np.asarray(at_scale(scale.name, math.exp(log_f)), float)[cal]
        value = float(np.sum(w * r * r))
        return value if math.isfinite(value) else math.inf

    centre = math.log(start)
    best = optimize.minimize_scalar(sse, bounds=(centre - math.log(1e3), centre + math.log(1e3)), method="bounded")
    factor = math.exp(float(best.x))
    up = np.asarray(at_scale(scale.name, factor * (1.0 + _FACTOR_STEP)), float)[cal]
    down = np.asarray(at_scale(scale.name, factor * (1.0 - _FACTOR_STEP)), float)[cal]
    d = (up - down) / (2.0 * _FACTOR_STEP * factor)
    info = float(np.sum(w * d * d))
    var = 1.0 / info if info > 0 and math.isfinite(info) else math.inf
    if not sigma_known:
        dof = int(cal.sum()) - 1
        var *= float(best.fun) / dof if dof > 0 else math.nan
    return factor, var
