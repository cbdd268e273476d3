"""The response surfaces the producers fitted, refitted from the study folder for the report's
figures (every format and dpi), each checked against what the producer recorded."""

from __future__ import annotations

import math
from typing import Any

import pandas as pd

from bionic import rsm
from bionic import study_files as sf
from bionic.errors import DataError
from bionic.report import rsm_plots
from bionic.report.context import JsonDoc
from bionic.study import Study


def check_close(refit: float, recorded: Any, what: str) -> None:
    """Refuse a refit that does not reproduce a number the producer recorded (1e-6 relative)."""
    if not math.isclose(float(refit), float(recorded), rel_tol=1e-6, abs_tol=1e-12):
        raise DataError(
            f"refitting gives {what} {float(refit):.6g}, the file says {float(recorded):.6g} "
            "(the data or model changed since)"
        )


def refit_calibration(summary: JsonDoc | None, design: pd.DataFrame | None) -> rsm.ResponseSurface:
    """The E_eq surface `bionic calibrate` fitted, refitted from calibration_design.csv with the
    model, coding ranges and region calibration.json records; checked against its R^2 and
    prediction at the solution. DataError (the reason) if the study folder lacks any of it."""
    if not summary or design is None or "design" not in summary:
        raise DataError(f"{sf.CALIBRATION_JSON} or {sf.CALIBRATION_DESIGN_CSV} lacks the design (an older study)")
    spec = summary["design"]
    factors = [sf.CALIBRATION_KN, sf.CALIBRATION_KT]
    surface = rsm.fit_response_surface(
        design,
        factors,
        sf.CALIBRATION_RESPONSE,
        model=str(spec["model"]),
        ranges={f: tuple(spec["factorial_levels"][f]) for f in factors},
        region={f: tuple(spec["region"][f]) for f in factors},
    )
    check_close(surface.r2, summary["fit"]["r2"], "R^2")
    solution = {
        sf.CALIBRATION_KN: [float(summary["normal_stiffness_N_per_m3"])],
        sf.CALIBRATION_KT: [float(summary["tangential_stiffness_N_per_m3"])],
    }
    check_close(surface.predict(pd.DataFrame(solution))[0], summary["predicted_modulus_Pa"], "E_eq at the solution")
    return surface


def refit_design(
    optimum: JsonDoc | None, results: pd.DataFrame | None, study: Study, response: str
) -> tuple[rsm.ResponseSurface, rsm.Optimum]:
    """The surface `bionic optimize` chose for `response`, refitted from results.csv (baseline rows
    left out, as optimize does) with optimum.json's terms and the study's coding ranges, checked
    against the recorded coded coefficients; and the recorded optimum. DataError if not possible."""
    if not optimum or results is None:
        raise DataError(f"no {sf.OPTIMUM_JSON} or {sf.RESULTS_CSV}")
    analysis = next((a for a in optimum.get("analyses", []) or [] if a.get("response") == response), None)
    if analysis is None or not analysis.get("letters") or not analysis.get("terms"):
        raise DataError(f"{sf.OPTIMUM_JSON} does not record the model's terms (an older study)")
    letters = analysis["letters"]
    factors = [str(letters[k]) for k in sorted(letters)]
    ranges = {f.name: (float(f.low), float(f.high)) for f in study.design.factors}
    data, _ = sf.split_baseline(results)
    surface = rsm.fit_response_surface(
        data,
        factors,
        response,
        ranges=ranges if set(factors) <= set(ranges) else None,
        terms=[t for t in analysis["terms"] if t != "Intercept"],
        _label=str(analysis.get("model") or "custom"),
    )
    recorded = analysis.get("coefficients_coded") or {}
    refit = surface.coefficients_coded
    if set(recorded) != set(refit.index):
        raise DataError(
            f"refitting gives the terms {', '.join(refit.index)}, {sf.OPTIMUM_JSON} has {', '.join(recorded)}"
        )
    for term, value in recorded.items():
        check_close(refit[term], value, f"the coded coefficient {term}")
    o = analysis["optimum"]
    chosen = rsm.Optimum(
        goal=str(o["goal"]),
        x={k: float(v) for k, v in o["x"].items()},
        x_coded={k: float(v) for k, v in (o.get("x_coded") or {}).items()},
        predicted=float(o["predicted"]),
        interval=tuple(o["interval"]),
        confidence=tuple(o.get("confidence_interval") or o["interval"]),
        on_edge=bool(o.get("on_edge")),
        edge=dict(o.get("edge") or {}),
    )
    return surface, chosen


def surface_or_line(surface: rsm.ResponseSurface, optimum: rsm.Optimum | None) -> Any:
    """Fig. 10 as bionic optimize draws it (labels with units from bionic.report.labels)."""
    if len(surface.factors) == 1:
        return rsm_plots.line_figure(surface, optimum)
    return rsm_plots.surface_figure(surface, optimum)
