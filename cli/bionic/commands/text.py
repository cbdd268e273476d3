"""Numbers and lines for people: values rounded to meaningful digits with their unit (never a
16-digit float or a Python repr), used by every command's terminal output."""

from __future__ import annotations

import math

from bionic.workflows.study_summary import CalibrationSummary, OptimumSummary, StudySummary


def sig(value: float | None, digits: int = 3, unit: str = "") -> str:
    """`value` to `digits` significant digits ('0.0628', '12', '1.82e12'), then its unit; '-' if absent."""
    if value is None or not math.isfinite(value):
        return "-"
    if value != 0 and not 1e-3 <= abs(value) < 1e5:
        mantissa, exponent = f"{value:.{digits - 1}e}".split("e")
        text = f"{mantissa}e{int(exponent)}"
    else:
        text = f"{value:.{digits}g}"
    return f"{text} {unit}" if unit else text


def optimum_lines(optimum: OptimumSummary | None, role: str) -> list[str]:
    """'force optimum: D = 3.02 mm, S = 12 mm', then indented: the predicted response with its unit
    and 95 % prediction interval, the change vs the smooth plate, the confirmation runs; or why
    there is none. Each line fits 80 columns for the study's own response names."""
    if optimum is None:
        step = "optimize" if role == "force" else "optimize_wear"
        return [f"{role} optimum: not run yet (bionic study --only {step})"]
    at = ", ".join(f"{f.name} = {sig(f.value, 3, f.unit)}" for f in optimum.factors)
    lines = [f"{role} optimum: {at}" + (" (on the edge of the design region)" if optimum.on_edge else "")]
    value = f"  {optimum.response} = {sig(optimum.predicted, 3, optimum.unit)}"
    if optimum.interval is not None:
        lo, hi = optimum.interval
        value += f" (95 % PI {sig(lo)} to {sig(hi, 3, optimum.unit)})"
    lines.append(value)
    more = []
    if optimum.change_vs_baseline_percent is not None:
        more.append(f"{optimum.change_vs_baseline_percent:+.1f} % vs the smooth plate")
    if optimum.confirmed_mean is not None:
        runs = optimum.confirmation_runs
        more.append(
            f"{runs} confirmation run{'s' if runs != 1 else ''}: mean {sig(optimum.confirmed_mean, 3, optimum.unit)}"
        )
    if more:
        lines.append("  " + "; ".join(more))
    if optimum.confirmed_inside_interval is False:
        where = ""
        if optimum.confirmation_interval is not None:
            lo, hi = optimum.confirmation_interval
            where = f" {sig(lo)} to {sig(hi, 3, optimum.unit)}"
        lines.append(f"  not confirmed: their mean is outside its 95 % PI{where}")
    return lines


def calibration_lines(calibration: CalibrationSummary | None) -> list[str]:
    """'calibrated stalk: k_n = 1.82e12 N/m^3, k_t = ...', the verification run; or why there is none."""
    if calibration is None:
        return ["calibrated stalk: not run yet (bionic study --only calibrate)"]
    lines = [
        f"calibrated stalk: k_n = {sig(calibration.normal_stiffness_N_per_m3, 3, 'N/m^3')}, "
        f"k_t = {sig(calibration.tangential_stiffness_N_per_m3, 3, 'N/m^3')}"
    ]
    if calibration.verified_modulus_Pa is not None:
        check = f"  verification run: E_eq = {sig(calibration.verified_modulus_Pa / 1e9, 3, 'GPa')}"
        if calibration.relative_error is not None and calibration.target_modulus_Pa is not None:
            target = sig(calibration.target_modulus_Pa / 1e9, 3, "GPa")
            check += f", {100 * calibration.relative_error:+.2f} % off the {target} target"
        lines.append(check)
    return lines


def summary_lines(summary: StudySummary) -> list[str]:
    """The lines `bionic study` ends with: calibration, both optima, the report's path."""
    lines = calibration_lines(summary.calibration) + optimum_lines(summary.force, "force")
    if summary.wear_off:
        lines.append("wear optimum: none sought (design.wear_response = none)")
    else:
        lines += optimum_lines(summary.wear, "wear")
    if summary.report_html is not None:
        lines.append(f"report: {summary.report_html}")
    else:
        lines.append("report: not built yet (bionic study --only report)")
    lines.append(f"study folder: {summary.study_dir}")
    return lines
