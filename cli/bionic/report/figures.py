"""The paper's figures from a study's own data: one builder (-> Figure) and one writer (-> PNG) each.

Builders take DataFrames/arrays with units in their column names and return a matplotlib
`Figure` (object API, Agg canvas, no pyplot state), so tests can inspect axes and labels; the
`plot_*` writers save a PNG atomically. Missing columns or empty data raise DataError naming the
figure and the column. No function here invents data: what is drawn is what the caller passes,
plus the paper's *measured* values where a figure compares with them (labelled as such).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np
import pandas as pd
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter
from scipy.signal import get_window

from bionic.errors import DataError
from bionic.files import save_figure
from bionic.metrics.sliding import SPECTRUM_ZERO_PAD
from bionic.rsm import _desirability

#: Paper section 3.3: measured mass loss after 240 h (mean, standard deviation; None = not given).
PAPER_MEASURED_MASS_LOSS_MG: dict[str, tuple[float, float | None]] = {
    "smooth": (142.5, 8.2),
    "optimum": (51.3, None),
}

_COLORS = {"smooth": "#1f77b4", "bumped": "#d62728", "optimum": "#d62728"}


def _require(frame: pd.DataFrame, columns: Iterable[str], what: str) -> None:
    if not isinstance(frame, pd.DataFrame):
        raise DataError(f"{what}: expected a table (DataFrame), got {type(frame).__name__}")
    missing = [c for c in columns if c not in frame.columns]
    if missing:
        raise DataError(f"{what}: column '{missing[0]}' missing (have: {', '.join(map(str, frame.columns)) or 'none'})")
    if frame.empty:
        raise DataError(f"{what}: the table is empty")


def _color(label: str, index: int) -> str:
    return _COLORS.get(str(label).lower(), f"C{index % 10}")


def _new(nrows: int = 1, ncols: int = 1, size: tuple[float, float] = (7.0, 4.5)) -> tuple[Figure, Any]:
    fig = Figure(figsize=size, layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False)
    for ax in axes.ravel():
        ax.grid(True, alpha=0.3)
    return fig, axes


# --- stalk calibration ----------------------------------------------------------------------------


def force_deflection_figure(curves: pd.DataFrame, title: str = "Three-point bending") -> Figure:
    """Force-deflection curves, one line per run. Columns: run, deflection_mm, force_N."""
    _require(curves, ("run", "deflection_mm", "force_N"), "force-deflection figure")
    fig, axes = _new()
    ax = axes[0, 0]
    for i, (run, group) in enumerate(curves.groupby("run", sort=False)):
        ax.plot(group["deflection_mm"], group["force_N"], color=f"C{i % 10}", lw=1.2, label=str(run))
    ax.set_xlabel("midpoint deflection [mm]")
    ax.set_ylabel("indenter force [N]")
    ax.set_title(title)
    if curves["run"].nunique() <= 15:
        ax.legend(fontsize=8, title="run")
    return fig


def plot_force_deflection(curves: pd.DataFrame, path: Path, title: str = "Three-point bending") -> Path:
    return save_figure(force_deflection_figure(curves, title), path)


def response_contour_figure(
    x: np.ndarray, y: np.ndarray, z: np.ndarray, *, x_label: str, y_label: str, z_label: str,
    points: pd.DataFrame | None = None, optimum: tuple[float, float] | None = None,
    target: float | None = None, title: str = "",
) -> Figure:
    """Filled contour of a fitted response z(x, y) on a grid, with design points and optimum.

    x, y: 1-D grid axes (len nx, ny); z: shape (ny, nx). `points` has columns x, y (design runs);
    `target` draws the z = target iso-line (e.g. the target modulus).
    """
    x, y, z = np.asarray(x, float), np.asarray(y, float), np.asarray(z, float)
    if x.ndim != 1 or y.ndim != 1 or z.shape != (y.size, x.size):
        raise DataError(f"response contour: z must have shape (len(y), len(x)) = ({y.size}, {x.size}), got {z.shape}")
    if x.size < 2 or y.size < 2 or not np.isfinite(z).all():
        raise DataError("response contour: need a grid of at least 2 x 2 finite values")
    fig, axes = _new()
    ax = axes[0, 0]
    filled = ax.contourf(x, y, z, levels=15, cmap="viridis")
    fig.colorbar(filled, ax=ax, label=z_label)
    if target is not None and z.min() < target < z.max():
        iso = ax.contour(x, y, z, levels=[target], colors="white", linewidths=1.5)
        ax.clabel(iso, fmt=lambda v: f"target {v:.4g}", fontsize=8)
    if points is not None:
        _require(points, ("x", "y"), "response contour points")
        ax.scatter(points["x"], points["y"], c="k", s=25, marker="o", label="design points", zorder=3, clip_on=False)
    if optimum is not None:
        ax.scatter([optimum[0]], [optimum[1]], c="red", s=120, marker="*", label="optimum", zorder=4, clip_on=False)
    if points is not None or optimum is not None:
        ax.legend(fontsize=8, loc="best")
    ax.set_xlabel(x_label)
    ax.set_ylabel(y_label)
    ax.grid(False)
    if title:
        ax.set_title(title)
    return fig


def plot_response_contour(x: np.ndarray, y: np.ndarray, z: np.ndarray, path: Path, **kwargs: Any) -> Path:
    return save_figure(response_contour_figure(x, y, z, **kwargs), path)


# --- sliding: Fig. 9 and the vibration spectrum --------------------------------------------------


def sliding_time_series_figure(series: Mapping[str, pd.DataFrame]) -> Figure:
    """Paper Fig. 9: normal force on the plate and the stalk's normal displacement vs time.

    `series` maps a case label (e.g. "smooth", "bumped") to a table with columns time_s,
    normal_force_N, displacement_mm.
    """
    if not series:
        raise DataError("sliding time-series figure: no series given")
    fig, axes = _new(2, 1, size=(8.0, 6.0))
    for i, (label, frame) in enumerate(series.items()):
        _require(frame, ("time_s", "normal_force_N", "displacement_mm"), f"sliding time series '{label}'")
        color = _color(label, i)
        mean = float(frame["normal_force_N"].mean())
        axes[0, 0].plot(frame["time_s"], frame["normal_force_N"], color=color, lw=0.8,
                        label=f"{label} (mean {mean:.4g} N)")
        axes[1, 0].plot(frame["time_s"], frame["displacement_mm"], color=color, lw=0.8, label=str(label))
    axes[0, 0].set_ylabel("normal force on the plate [N]")
    axes[0, 0].set_title("Normal contact force")
    axes[1, 0].set_ylabel("stalk normal displacement [mm]")
    axes[1, 0].set_xlabel("time [s]")
    axes[1, 0].set_title("Stalk vibration normal to the plate")
    for ax in axes[:, 0]:
        ax.legend(fontsize=8)
    return fig


def plot_sliding_time_series(series: Mapping[str, pd.DataFrame], path: Path) -> Path:
    return save_figure(sliding_time_series_figure(series), path)


def amplitude_spectrum(time_s: Sequence[float], values: Sequence[float],
                       pad: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Single-sided amplitude spectrum of a uniformly sampled signal (mean removed, Hann window).

    The window's coherent gain is divided out, so a sine of amplitude A on a frequency bin shows
    a peak of height A. ``pad`` > 1 zero-pads to ``pad`` x the length: the same spectrum
    interpolated between bins, so an off-bin peak shows at its frequency (as the metric
    `vibration_frequency_Hz` finds it, 8 x padded). Returns (frequency [Hz], amplitude [units
    of `values`]).
    """
    if not (isinstance(pad, int) and 1 <= pad <= 64):
        raise DataError(f"spectrum: pad = {pad!r}: must be an integer in [1, 64]")
    t = np.asarray(time_s, float)
    x = np.asarray(values, float)
    if t.ndim != 1 or t.shape != x.shape:
        raise DataError(f"spectrum: time and values must be 1-D of equal length, got {t.shape} and {x.shape}")
    if t.size < 8:
        raise DataError(f"spectrum: need at least 8 samples, got {t.size}")
    if not (np.isfinite(t).all() and np.isfinite(x).all()):
        raise DataError("spectrum: time or values contain NaN/inf")
    dt = np.diff(t)
    step = float(np.median(dt))
    if step <= 0 or np.max(np.abs(dt - step)) > 1e-6 * step:
        raise DataError(f"spectrum: samples must be uniformly spaced in time (median step {step:g} s)")
    window = get_window("hann", x.size, fftbins=True)  # periodic Hann: exact for on-bin tones
    n = pad * x.size
    spectrum = np.abs(np.fft.rfft((x - x.mean()) * window, n=n)) / window.sum()
    spectrum[1:] *= 2.0
    if n % 2 == 0:
        spectrum[-1] /= 2.0  # the Nyquist bin has no mirror image
    return np.fft.rfftfreq(n, step), spectrum


#: zero padding of the plotted spectra: the vibration metric's
SPECTRUM_PAD = SPECTRUM_ZERO_PAD


def spectrum_figure(series: Mapping[str, pd.DataFrame], column: str = "displacement_mm",
                    unit: str = "mm", max_frequency_Hz: float | None = None, title: str | None = None) -> Figure:
    """Amplitude spectrum of one column (default: the stalk's normal displacement) per case,
    zero-padded like the metric so the labelled peak is the metric's frequency."""
    if not series:
        raise DataError("spectrum figure: no series given")
    fig, axes = _new()
    ax = axes[0, 0]
    for i, (label, frame) in enumerate(series.items()):
        _require(frame, ("time_s", column), f"spectrum '{label}'")
        freq, amp = amplitude_spectrum(frame["time_s"].to_numpy(), frame[column].to_numpy(), pad=SPECTRUM_PAD)
        peak = int(np.argmax(amp[1:]) + 1) if amp.size > 1 else 0
        ax.plot(freq, amp, color=_color(label, i), lw=0.9,
                label=f"{label} (peak {amp[peak]:.3g} {unit} at {freq[peak]:.4g} Hz)")
    if max_frequency_Hz:
        ax.set_xlim(0, max_frequency_Hz)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel(f"amplitude [{unit}]")
    ax.set_title(title or f"Amplitude spectrum of {column}")
    ax.legend(fontsize=8)
    return fig


def plot_spectrum(series: Mapping[str, pd.DataFrame], path: Path, **kwargs: Any) -> Path:
    return save_figure(spectrum_figure(series, **kwargs), path)


# --- wear: Fig. 12 and maps ----------------------------------------------------------------------


def measured_mass_loss_table() -> pd.DataFrame:
    """The paper's measured mass loss (section 3.3) as a table: case, mass_loss_mg, mass_loss_std_mg."""
    return pd.DataFrame(
        [{"case": case, "mass_loss_mg": mean, "mass_loss_std_mg": np.nan if std is None else std}
         for case, (mean, std) in PAPER_MEASURED_MASS_LOSS_MG.items()]
    )


def wear_bars_figure(simulated: pd.DataFrame, measured: pd.DataFrame | None = None, *,
                     volume_label: str = "Archard wear volume [mm³]") -> Figure:
    """Paper Fig. 12: Archard wear volume (simulated) and mass loss (simulated next to measured).

    `simulated`: columns case, archard_volume_mm3 and optionally mass_loss_mg. `measured`:
    columns case, mass_loss_mg, mass_loss_std_mg (default: the paper's measurements, 3.3).
    `volume_label` says over which time the volume is taken (with its unit).
    """
    _require(simulated, ("case", "archard_volume_mm3"), "wear bars (simulated)")
    measured = measured_mass_loss_table() if measured is None else measured
    _require(measured, ("case", "mass_loss_mg"), "wear bars (measured)")
    fig, axes = _new(1, 2, size=(9.0, 4.2))
    cases = list(dict.fromkeys(list(simulated["case"]) + list(measured["case"])))
    xs = np.arange(len(cases))
    sim = simulated.set_index("case")
    vol = [float(sim["archard_volume_mm3"].get(c, np.nan)) for c in cases]
    bars = axes[0, 0].bar(xs, vol, color=[_color(c, i) for i, c in enumerate(cases)], width=0.6)
    axes[0, 0].bar_label(bars, fmt="%.3g", fontsize=8)
    axes[0, 0].set_ylabel(volume_label)
    axes[0, 0].set_title("Simulated wear volume (Archard)")
    width = 0.38
    ax = axes[0, 1]
    if "mass_loss_mg" in sim.columns:
        sim_mass = [float(sim["mass_loss_mg"].get(c, np.nan)) for c in cases]
        b1 = ax.bar(xs - width / 2, sim_mass, width, color="#7f7f7f", label="simulated")
        ax.bar_label(b1, fmt="%.3g", fontsize=8)
    meas = measured.set_index("case")
    mean = [float(meas["mass_loss_mg"].get(c, np.nan)) for c in cases]
    std = ([float(meas["mass_loss_std_mg"].get(c, np.nan)) for c in cases]
           if "mass_loss_std_mg" in meas.columns else [np.nan] * len(cases))
    err = np.nan_to_num(np.asarray(std, float), nan=0.0)
    b2 = ax.bar(xs + width / 2, mean, width, yerr=err, capsize=4, color="#2ca02c", label="measured")
    ax.bar_label(b2, labels=[_measured_label(m, s) for m, s in zip(mean, std)], fontsize=8, padding=2)
    ax.set_ylabel("mass loss [mg]")
    ax.set_title("Mass loss: simulated vs measured")
    ax.legend(fontsize=8)
    for a in axes[0]:
        a.set_xticks(xs, cases)
        a.set_xlabel("plate")
    return fig


def _measured_label(mean: float, std: float) -> str:
    if not np.isfinite(mean):
        return ""
    return f"{mean:.4g} ± {std:.2g}" if np.isfinite(std) else f"{mean:.4g}"


def plot_wear_bars(simulated: pd.DataFrame, path: Path, measured: pd.DataFrame | None = None, **kwargs: Any) -> Path:
    return save_figure(wear_bars_figure(simulated, measured, **kwargs), path)


def wear_map_figure(points_mm: np.ndarray, triangles: np.ndarray, values: np.ndarray, *,
                    label: str = "Archard wear depth [µm]", title: str = "Wear per triangle",
                    extent_mm: tuple[float, float, float, float] | None = None) -> Figure:
    """Top view of the plate, each triangle coloured by its value (x-y plane, coordinates in mm).

    `extent_mm` = (x_min, x_max, y_min, y_max) zooms onto a part of the plate (e.g. the worn strip).
    """
    pts = np.asarray(points_mm, float)
    tri = np.asarray(triangles)
    vals = np.asarray(values, float)
    if pts.ndim != 2 or pts.shape[1] not in (2, 3) or tri.ndim != 2 or tri.shape[1] != 3:
        raise DataError(f"wear map: need points (n, 2|3) and triangles (m, 3), got {pts.shape} and {tri.shape}")
    if vals.shape != (tri.shape[0],):
        raise DataError(f"wear map: {vals.size} values for {tri.shape[0]} triangles")
    if tri.size and (tri.min() < 0 or tri.max() >= pts.shape[0]):
        raise DataError(f"wear map: triangle vertex index outside 0..{pts.shape[0] - 1}")
    box = extent_mm or (pts[:, 0].min(), pts[:, 0].max(), pts[:, 1].min(), pts[:, 1].max())
    fig, axes = _new(size=_map_size(box))
    ax = axes[0, 0]
    polys = PolyCollection(pts[tri][:, :, :2], array=vals, cmap="inferno", edgecolors="face", linewidths=0.3)
    ax.add_collection(polys)
    ax.autoscale_view()
    _finish_top_view(fig, ax, polys, label, title, extent_mm)
    ax.grid(False)
    return fig


def _finish_top_view(fig: Figure, ax: Any, mappable: Any, label: str, title: str,
                     extent_mm: tuple[float, float, float, float] | None) -> None:
    """Common frame of the plate's top views: shown region, equal axes in mm, colour bar."""
    if extent_mm is not None:
        ax.set_xlim(extent_mm[0], extent_mm[1])
        ax.set_ylim(extent_mm[2], extent_mm[3])
    ax.set_aspect("equal")
    fig.colorbar(mappable, ax=ax, label=label)
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.set_title(title)


def _map_size(box: Sequence[float], width: float = 9.0) -> tuple[float, float]:
    """Figure size of a top view: the plot's aspect follows the shown region (2.8 to 6 in high)."""
    dx, dy = float(box[1] - box[0]), float(box[3] - box[2])
    aspect = dy / dx if dx > 0 and dy > 0 else 0.5
    return width, float(min(6.0, max(2.8, 0.8 * width * aspect + 1.0)))


def plot_wear_map(points_mm: np.ndarray, triangles: np.ndarray, values: np.ndarray, path: Path,
                  **kwargs: Any) -> Path:
    return save_figure(wear_map_figure(points_mm, triangles, values, **kwargs), path)


def bump_map_figure(bumps: pd.DataFrame, value: str, *, label: str, diameter_mm: float | None = None,
                    title: str = "Wear per bump", extent_mm: tuple[float, float, float, float] | None = None) -> Figure:
    """Top view of the bump centres (columns x_mm, y_mm) coloured by one per-bump column."""
    _require(bumps, ("x_mm", "y_mm", value), "bump map")
    r = (diameter_mm or 0.0) / 2
    box = extent_mm or (bumps["x_mm"].min() - r, bumps["x_mm"].max() + r, bumps["y_mm"].min() - r, bumps["y_mm"].max() + r)
    fig, axes = _new(size=_map_size(box))
    ax = axes[0, 0]
    size = 30.0 if diameter_mm is None else None
    scatter = ax.scatter(bumps["x_mm"], bumps["y_mm"], c=bumps[value], cmap="inferno", s=size or 30.0,
                         edgecolors="k", linewidths=0.3)
    if diameter_mm is not None:  # draw true-size discs
        from matplotlib.patches import Circle

        scatter.set_visible(False)
        norm = scatter.norm
        for x, y, v in zip(bumps["x_mm"], bumps["y_mm"], bumps[value]):
            ax.add_patch(Circle((x, y), diameter_mm / 2, color=scatter.cmap(norm(v))))
        ax.autoscale_view()
    _finish_top_view(fig, ax, scatter, label, title, extent_mm)
    return fig


def plot_bump_map(bumps: pd.DataFrame, value: str, path: Path, **kwargs: Any) -> Path:
    return save_figure(bump_map_figure(bumps, value, **kwargs), path)


# --- optimisation: Fig. 11 ----------------------------------------------------------------------


@dataclass(frozen=True)
class Ramp:
    """One row of the optimisation view (Design-Expert's "ramps"): a quantity's range, its value
    at the optimum and its goal. `goal`: "in range" (a factor), "min", "max" or "target"."""

    name: str
    unit: str
    low: float
    high: float
    value: float
    goal: str = "in range"
    target: float | None = None
    interval: tuple[float, float] | None = None
    reference: float | None = None
    reference_label: str = ""

    def desirability(self, y: np.ndarray | float) -> np.ndarray:
        """Derringer-Suich desirability of y with this ramp's limits (1 inside the range for a factor)."""
        ys = np.atleast_1d(np.asarray(y, float))
        if self.goal == "in range":
            return ((ys >= self.low - 1e-12) & (ys <= self.high + 1e-12)).astype(float)
        return np.array([_desirability(float(v), self.goal, self.target, self.low, self.high) for v in ys])


def optimum_ramps_figure(ramps: Sequence[Ramp], desirability: float | None = None, title: str = "") -> Figure:
    """Paper Fig. 11: each factor's range with the optimum's value, the response's desirability ramp
    with the predicted value, its prediction interval and a reference (the smooth plate), and
    the overall desirability as a bar."""
    if not ramps:
        raise DataError("optimisation figure: no factors or responses given")
    for r in ramps:
        if not (np.isfinite([r.low, r.high, r.value]).all() and r.low < r.high):
            raise DataError(f"optimisation figure: '{r.name}' needs finite low < high and a value "
                            f"(got {r.low:g}, {r.high:g}, {r.value:g})")
    rows = len(ramps) + (desirability is not None)
    fig, axes = _new(rows, 1, size=(7.5, 1.55 * rows + 0.9))
    for ax, r in zip(axes[:, 0], ramps):
        xs = np.linspace(r.low, r.high, 101)
        color = "C0" if r.goal == "in range" else "C2"
        ax.plot(xs, r.desirability(xs), color=color, lw=2.0, label="desirability ramp" if r.goal != "in range"
                else "design range")
        d = float(r.desirability(r.value)[0])
        if r.interval is not None and np.isfinite(r.interval).all():
            ax.errorbar([r.value], [d], xerr=[[r.value - r.interval[0]], [r.interval[1] - r.value]], fmt="none",
                        ecolor="C3", capsize=4, lw=1.2, label="95 % prediction interval")
        ax.plot([r.value], [d], "o", color="C3", ms=8, zorder=4, label="optimum")
        right = r.value > (r.low + r.high) / 2
        ax.annotate(f"{r.value:.4g} {r.unit}".strip(), (r.value, d), textcoords="offset points",
                    xytext=(-8 if right else 8, -14), ha="right" if right else "left", fontsize=9, color="C3")
        if r.reference is not None and np.isfinite(r.reference):
            ax.axvline(r.reference, color="k", ls="--", lw=1.0, label=r.reference_label or "reference")
        lo = min([r.low, r.value] + ([r.interval[0]] if r.interval is not None else [])
                 + ([r.reference] if r.reference is not None else []))
        hi = max([r.high, r.value] + ([r.interval[1]] if r.interval is not None else [])
                 + ([r.reference] if r.reference is not None else []))
        pad = 0.05 * (hi - lo)
        ax.set_xlim(lo - pad, hi + pad)
        ax.set_ylim(-0.15, 1.25)
        ax.set_yticks([0, 1])
        ax.set_xlabel(f"{r.name} [{r.unit or '-'}]")
        ax.set_ylabel("d [-]")
        goal = "factor: in the design range" if r.goal == "in range" else f"response: goal {r.goal}"
        ax.set_title(f"{r.name} ({goal})", fontsize=9, loc="left")
        ax.legend(fontsize=7, loc="best", ncol=2)
    if desirability is not None:
        ax = axes[-1, 0]
        ax.barh([0], [desirability], color="C2", height=0.5)
        ax.text(min(desirability, 0.85) + 0.01, 0, f"{desirability:.3f}", va="center", fontsize=9)
        ax.set_xlim(0, 1)
        ax.set_yticks([])
        ax.set_xlabel("overall desirability [-]")
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


def plot_optimum_ramps(ramps: Sequence[Ramp], path: Path, desirability: float | None = None, title: str = "") -> Path:
    return save_figure(optimum_ramps_figure(ramps, desirability, title), path)


# --- Hertz: Fig. 7 ------------------------------------------------------------------------------



def _log_axis_125(axis: Any) -> None:
    """Log axis with plain-number ticks at 1, 2, 5 x 10^k (readable without exponents)."""
    axis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    axis.set_major_formatter(FuncFormatter(lambda v, _pos: f"{v:g}"))
    axis.set_minor_formatter(NullFormatter())


HERTZ_COLUMNS = ("bump_radius_mm", "stalk_flat_area_mm2", "stalk_bump_area_mm2", "stalk_bump_p0_MPa",
                 "stalk_flat_p0_MPa", "grain_flat_area_mm2", "grain_bump_area_mm2", "grain_bump_p0_MPa",
                 "grain_flat_p0_MPa")


def hertz_figure(table: pd.DataFrame, paper: Mapping[str, Mapping[str, float]] | None = None) -> Figure:
    """Paper Fig. 7: contact area vs bump radius, (a) grain, (b) stalk; flat plate as a dashed line.

    Right axes: maximum contact pressure p0. `paper` (optional) adds the paper's reported values
    at R = 0 and R = 10 mm as open markers, labelled as reported (not computed) values.
    """
    _require(table, HERTZ_COLUMNS, "Hertz figure")
    fig, axes = _new(1, 2, size=(11.0, 4.6))
    r = table["bump_radius_mm"]
    for ax, body, name in ((axes[0, 0], "grain", "(a) grain (ellipsoid)"), (axes[0, 1], "stalk", "(b) stalk (cylinder)")):
        ax.plot(r, table[f"{body}_bump_area_mm2"], color="C0", lw=1.8, label="area, single bump")
        ax.axhline(float(table[f"{body}_flat_area_mm2"].iloc[0]), color="C0", ls="--", lw=1.2,
                   label="area, flat plate")
        if f"{body}_bump_a_over_R" in table.columns:
            large = table[table[f"{body}_bump_a_over_R"] > 0.1]["bump_radius_mm"]
            if len(large):
                ax.axvspan(0, float(large.max()), color="0.85", zorder=0, label="contact not small vs R (a/R > 0.1)")
        if paper and body in paper:
            ref = paper[body]
            ax.plot([0.0, 10.0], [ref["area_at_0_mm2"], ref["area_at_10_mm2"]], ls="none", marker="o",
                    mfc="none", mec="k", ms=7, label="paper 2.3, reported (R = 0 and 10 mm)")
        ax.set_yscale("log")
        ax.set_xlabel("bump radius R [mm]")
        ax.set_ylabel("contact area A [mm²]")
        ax.set_title(name)
        ax.set_xlim(left=-0.02 * float(r.max()))
        _log_axis_125(ax.yaxis)
        twin = ax.twinx()
        twin.plot(r, table[f"{body}_bump_p0_MPa"], color="C3", lw=1.2, ls=":", label="p0, single bump")
        twin.axhline(float(table[f"{body}_flat_p0_MPa"].iloc[0]), color="C3", ls="-.", lw=1.0,
                     label="p0, flat plate")
        twin.set_yscale("log")
        _log_axis_125(twin.yaxis)
        twin.set_ylabel("maximum contact pressure p0 [MPa]", color="C3")
        lines, labels = ax.get_legend_handles_labels()
        lines2, labels2 = twin.get_legend_handles_labels()
    fig.legend(lines + lines2, labels + labels2, fontsize=8, loc="outside lower center", ncol=4)
    fig.suptitle("Hertz contact under the same load Q")
    return fig


def plot_hertz(table: pd.DataFrame, path: Path, paper: Mapping[str, Mapping[str, float]] | None = None) -> Path:
    return save_figure(hertz_figure(table, paper), path)
