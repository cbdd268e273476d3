"""The paper's figures from a study's own data: one builder (-> Figure) and one writer (-> PNG) each.

Builders take DataFrames/arrays with units in their column names and return a matplotlib
`Figure` (object API, Agg canvas, no pyplot state), so tests can inspect axes and labels; the
`plot_*` writers save a PNG atomically. Missing columns or empty data raise DataError naming the
figure and the column. No function here invents data: what is drawn is what the caller passes,
plus the paper's *measured* values where a figure compares with them (labelled as such).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure
from matplotlib.layout_engine import ConstrainedLayoutEngine
from matplotlib.patches import Patch
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

from bionic.errors import DataError
from bionic.files import save_figure
from bionic.metrics.sliding import SPECTRUM_ZERO_PAD, amplitude_spectrum
from bionic.report import labels
from bionic.report.printsize import DOUBLE_COLUMN_IN, Width, fit_line, new_figure, printable

#: Paper section 3.3: measured mass loss after 240 h (mean, standard deviation; None = not given).
PAPER_MEASURED_MASS_LOSS_MG: dict[str, tuple[float, float | None]] = {
    "smooth": (142.5, 8.2),
    "optimum": (51.3, None),
}

#: Okabe & Ito's colour-blind-safe palette (Nature Methods 8, 441 (2011)); smooth blue, bumped vermilion
OKABE_ITO = ("#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#F0E442", "#000000")
#: Paul Tol's "muted" qualitative palette: 9 colour-blind-safe colours, distinct in print
TOL_MUTED = ("#332288", "#88CCEE", "#44AA99", "#117733", "#999933", "#DDCC77", "#CC6677", "#882255", "#AA4499")
#: perceptually uniform colour map of the maps (light = more wear reads on paper and screen)
MAP_CMAP = "viridis"
_COLORS = {
    "smooth": OKABE_ITO[0],
    "bumped": OKABE_ITO[1],
    "optimum": OKABE_ITO[1],
    "measured": OKABE_ITO[2],
    "simulated": "#7f7f7f",
}


def _require(frame: pd.DataFrame, columns: Iterable[str], what: str) -> None:
    if not isinstance(frame, pd.DataFrame):
        raise DataError(f"{what}: expected a table (DataFrame), got {type(frame).__name__}")
    missing = [c for c in columns if c not in frame.columns]
    if missing:
        raise DataError(f"{what}: column '{missing[0]}' missing (have: {', '.join(map(str, frame.columns)) or 'none'})")
    if frame.empty:
        raise DataError(f"{what}: the table is empty")


def _color(label: str, index: int) -> str:
    return _COLORS.get(str(label).lower(), OKABE_ITO[(index + 2) % len(OKABE_ITO)])


def panel_letters(axes: Iterable[Any], start: int = 0) -> None:
    """Bold "(a)", "(b)" ... at the top left of each panel, outside the plot area, like the paper's."""
    for i, ax in enumerate(axes):
        ax.text(
            -0.02,
            1.02,
            f"({chr(ord('a') + start + i)})",
            transform=ax.transAxes,
            ha="right",
            va="bottom",
            fontsize=9,
            fontweight="bold",
        )


def _new(nrows: int = 1, ncols: int = 1, width: Width = "double", height_in: float = 3.2) -> tuple[Figure, Any]:
    """A print-size figure (`printsize.new_figure`) with a grid of axes, light grid lines."""
    fig = new_figure(width, height_in)
    axes = fig.subplots(nrows, ncols, squeeze=False)
    for ax in axes.ravel():
        ax.grid(True, alpha=0.3)
    return fig, axes


# --- stalk calibration ----------------------------------------------------------------------------


@printable
def force_deflection_figure(
    curves: pd.DataFrame,
    title: str = "Three-point bending",
    *,
    target_stiffness_N_per_m: float | None = None,
    target_label: str = "target",
    highlight: str | None = None,
    legend_title: str | None = None,
) -> Figure:
    """Force-deflection curves, one line per run. Columns: run, deflection_mm, force_N and
    optionally label (the legend text; runs with the same label, e.g. centre replicates, share
    one colour and one legend entry).

    Up to 9 distinct labels get Paul Tol's muted colours, more a viridis ramp. The label
    `highlight` (e.g. the verification run) is drawn black and thicker; `target_stiffness_N_per_m`
    adds the line F = k x deflection of the target modulus, dashed.
    """
    _require(curves, ("run", "deflection_mm", "force_N"), "force-deflection figure")
    curves = curves.assign(
        label=curves["label"].astype(str) if "label" in curves.columns else curves["run"].astype(str)
    )
    fig, axes = _new(height_in=4.2)
    ax = axes[0, 0]
    others = [lab for lab in dict.fromkeys(curves["label"]) if lab != highlight]
    if len(others) <= len(TOL_MUTED):
        palette: dict[str, Any] = {lab: TOL_MUTED[i] for i, lab in enumerate(others)}
    else:
        from matplotlib import colormaps

        ramp = colormaps["viridis"]
        palette = {lab: ramp(i / max(1, len(others) - 1)) for i, lab in enumerate(others)}
    legend: dict[str, Any] = {}
    for _run, group in curves.groupby(curves["run"].astype(str), sort=False):
        name = str(group["label"].iloc[0])
        top = name == highlight
        (line,) = ax.plot(
            group["deflection_mm"],
            group["force_N"],
            color="k" if top else palette[name],
            lw=2.0 if top else 1.3,
            zorder=3 if top else 2,
        )
        legend.setdefault(name, line)
    if target_stiffness_N_per_m is not None and np.isfinite(target_stiffness_N_per_m):
        xs = np.array([0.0, float(curves["deflection_mm"].max())])
        (legend[target_label],) = ax.plot(
            xs, target_stiffness_N_per_m * xs * 1e-3, color="k", ls="--", lw=1.2, zorder=4
        )
    ax.set_xlabel("Midpoint deflection (mm)")
    ax.set_ylabel("Indenter force (N)")
    ax.set_title(title)
    if len(legend) <= 16:
        fig.legend(
            list(legend.values()),
            list(legend),
            fontsize=7,
            loc="outside lower center",
            ncol=1 if len(legend) <= 4 else 2,
            frameon=False,
            title=legend_title,
            title_fontsize=7,
        )
    return fig


def plot_force_deflection(curves: pd.DataFrame, path: Path, title: str = "Three-point bending", **kwargs: Any) -> Path:
    return save_figure(force_deflection_figure(curves, title, **kwargs), path)


@printable
def response_contour_figure(
    x: np.ndarray,
    y: np.ndarray,
    z: np.ndarray,
    *,
    x_label: str,
    y_label: str,
    z_label: str,
    points: pd.DataFrame | None = None,
    optimum: tuple[float, float] | None = None,
    target: float | None = None,
    title: str = "",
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
    fig, axes = _new(width="single", height_in=3.0)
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


@printable
def sliding_time_series_figure(series: Mapping[str, pd.DataFrame]) -> Figure:
    """Paper Fig. 9: normal force on the plate and the stalk's normal displacement vs time.

    `series` maps a case label (e.g. "smooth", "bumped") to a table with columns time_s,
    normal_force_N, displacement_mm.
    """
    if not series:
        raise DataError("sliding time-series figure: no series given")
    fig, axes = _new(2, 1, height_in=4.4)
    for i, (label, frame) in enumerate(series.items()):
        _require(frame, ("time_s", "normal_force_N", "displacement_mm"), f"sliding time series '{label}'")
        color = _color(label, i)
        mean = float(frame["normal_force_N"].mean())
        axes[0, 0].plot(
            frame["time_s"], frame["normal_force_N"], color=color, lw=0.8, label=f"{label} (mean {mean:.4g} N)"
        )
        axes[1, 0].plot(frame["time_s"], frame["displacement_mm"], color=color, lw=0.8, label=str(label))
    axes[0, 0].set_ylabel("Normal force (N)")
    axes[0, 0].set_title("Normal contact force of the plate on the stalk")
    axes[1, 0].set_ylabel("Normal displacement (mm)")
    axes[1, 0].set_xlabel("Time from the start of the steady window (s)")
    axes[1, 0].set_title("Stalk vibration normal to the plate")
    for ax in axes[:, 0]:
        ax.legend(fontsize=7, loc="best", frameon=True, framealpha=0.85, edgecolor="none")
    panel_letters(axes[:, 0])
    return fig


def plot_sliding_time_series(series: Mapping[str, pd.DataFrame], path: Path) -> Path:
    return save_figure(sliding_time_series_figure(series), path)


#: zero padding of the plotted spectra: the vibration metric's
SPECTRUM_PAD = SPECTRUM_ZERO_PAD


#: a spectral maximum is called a peak only if it is this many times the spectrum's median over
#: all frequencies up to Nyquist (the noise floor; white noise's maximum is ~3.5 x its median) ...
PEAK_OVER_NOISE = 10.0
#: ... and at least this large [mm]: 1 nm, far above round-off (a smooth plate's 1e-16 mm) and
#: far below any vibration a reader would look at
PEAK_FLOOR_MM = 1e-6


def frequency_resolution_Hz(time_s: np.ndarray) -> float:
    """The frequency resolution of a spectrum of a window of samples: 1 / its duration [Hz]
    (zero padding interpolates between bins, it does not resolve finer); NaN for < 2 samples."""
    t = np.asarray(time_s, float)
    if t.size < 2:
        return float("nan")
    span = float(t[-1] - t[0]) * t.size / (t.size - 1)  # n samples cover n sample intervals
    return 1.0 / span if span > 0 else float("nan")


def spectral_peak(
    freq: np.ndarray, amp: np.ndarray, max_frequency_Hz: float | None = None, floor: float = PEAK_FLOOR_MM
) -> tuple[float, float] | None:
    """(frequency, amplitude) of the highest maximum above 0 Hz within the plotted band, if it
    stands out of the noise: amplitude >= PEAK_OVER_NOISE x the median amplitude of the whole
    spectrum (0 < f <= Nyquist) and >= `floor`; None for a spectrum of noise (nothing is
    labelled a peak then)."""
    positive = freq > 0
    band = positive & ((freq <= max_frequency_Hz) if max_frequency_Hz else True)
    if band.sum() < 3:
        return None
    f, a = freq[band], amp[band]
    i = int(np.argmax(a))
    noise = float(np.median(amp[positive]))
    if not (a[i] >= floor and a[i] >= PEAK_OVER_NOISE * noise):
        return None
    return float(f[i]), float(a[i])


@printable
def spectrum_figure(
    series: Mapping[str, pd.DataFrame],
    column: str = "displacement_mm",
    unit: str = "mm",
    max_frequency_Hz: float | None = None,
    title: str | None = None,
) -> Figure:
    """Amplitude spectrum of one column (default: the stalk's normal displacement) per case,
    zero-padded like the metric so the labelled peak is the metric's frequency. A case's legend
    names its peak only if `spectral_peak` finds one (else "no peak above the noise")."""
    if not series:
        raise DataError("spectrum figure: no series given")
    fig, axes = _new(height_in=3.0)
    ax = axes[0, 0]
    for i, (label, frame) in enumerate(series.items()):
        _require(frame, ("time_s", column), f"spectrum '{label}'")
        freq, amp = amplitude_spectrum(frame["time_s"].to_numpy(), frame[column].to_numpy(), pad=SPECTRUM_PAD)
        peak = spectral_peak(freq, amp, max_frequency_Hz)
        color = _color(label, i)
        resolution = frequency_resolution_Hz(frame["time_s"].to_numpy())
        text = (
            f"{label}: peak {peak[1]:.3g} {unit} at {peak[0]:.0f} Hz (resolution 1/window = {resolution:.2g} Hz)"
            if peak
            else f"{label}: no peak above the noise (max {amp[1:].max():.2g} {unit})"
        )
        ax.plot(freq, amp, color=color, lw=1.0, label=text)
        if peak:
            ax.plot([peak[0]], [peak[1]], "v", color=color, ms=6)
            if np.isfinite(resolution):  # the band the peak frequency is known to
                ax.axvspan(peak[0] - resolution / 2, peak[0] + resolution / 2, color=color, alpha=0.12, lw=0)
    if max_frequency_Hz:
        ax.set_xlim(0, max_frequency_Hz)
    ax.set_xlabel("Frequency (Hz)")
    ax.set_ylabel(f"Amplitude ({unit})")
    ax.set_title(title or f"Amplitude spectrum of {column}")
    ax.legend(fontsize=8, frameon=False)
    return fig


def plot_spectrum(series: Mapping[str, pd.DataFrame], path: Path, **kwargs: Any) -> Path:
    return save_figure(spectrum_figure(series, **kwargs), path)


# --- wear: Fig. 12 and maps ----------------------------------------------------------------------


def measured_mass_loss_table() -> pd.DataFrame:
    """The paper's measured mass loss (section 3.3) as a table: case, mass_loss_mg, mass_loss_std_mg."""
    return pd.DataFrame(
        [
            {"case": case, "mass_loss_mg": mean, "mass_loss_std_mg": np.nan if std is None else std}
            for case, (mean, std) in PAPER_MEASURED_MASS_LOSS_MG.items()
        ]
    )


@printable
def wear_bars_figure(
    simulated: pd.DataFrame, measured: pd.DataFrame | None = None, *, volume_label: str = "Archard wear volume (mm³)"
) -> Figure:
    """Paper Fig. 12: Archard wear volume (simulated) and mass loss (simulated next to measured).

    `simulated`: columns case, archard_volume_mm3 and optionally mass_loss_mg. `measured`:
    columns case, mass_loss_mg, mass_loss_std_mg (default: the paper's measurements, 3.3).
    `volume_label` says over which time the volume is taken (with its unit).
    """
    _require(simulated, ("case", "archard_volume_mm3"), "wear bars (simulated)")
    measured = measured_mass_loss_table() if measured is None else measured
    _require(measured, ("case", "mass_loss_mg"), "wear bars (measured)")
    fig, axes = _new(1, 2, height_in=3.0)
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
        b1 = ax.bar(xs - width / 2, sim_mass, width, color=_COLORS["simulated"], label="simulated")
        ax.bar_label(b1, fmt="%.3g", fontsize=8)
    meas = measured.set_index("case")
    mean = [float(meas["mass_loss_mg"].get(c, np.nan)) for c in cases]
    std = (
        [float(meas["mass_loss_std_mg"].get(c, np.nan)) for c in cases]
        if "mass_loss_std_mg" in meas.columns
        else [np.nan] * len(cases)
    )
    err = np.nan_to_num(np.asarray(std, float), nan=0.0)
    b2 = ax.bar(
        xs + width / 2, mean, width, yerr=err, capsize=4, color=_COLORS["measured"], label="measured (paper 3.3)"
    )
    ax.bar_label(b2, labels=[_measured_label(m, s) for m, s in zip(mean, std)], fontsize=8, padding=2)
    ax.set_ylabel("Mass loss (mg)")
    ax.set_title("Mass loss: simulated vs measured")
    if "mass_loss_mg" in sim.columns and "smooth" in sim.index and "smooth" in meas.index:
        simulated, measured_smooth = float(sim["mass_loss_mg"]["smooth"]), float(meas["mass_loss_mg"]["smooth"])
        if simulated > 0 and np.isfinite(measured_smooth):
            ax.text(
                0.02,
                0.97,
                "simulated = Archard at the study's assumed\nK and speed (neither reported): a scale;\n"
                f"measured / simulated, smooth plate = {measured_smooth / simulated:.3g}",
                transform=ax.transAxes,
                ha="left",
                va="top",
                fontsize=7,
            )
    ax.legend(fontsize=7, frameon=False, loc="center right")
    tops = [v + e for v, e in zip(mean, err) if np.isfinite(v)]
    tops += [float(v) for v in (sim["mass_loss_mg"] if "mass_loss_mg" in sim.columns else []) if np.isfinite(v)]
    if tops:
        ax.set_ylim(0, 1.6 * max(tops))  # room for the note above the bars
    for a in axes[0]:
        a.set_xticks(xs, cases)
        a.set_xlabel("Plate")
        if a is axes[0, 0]:
            a.margins(y=0.15)
    panel_letters(axes[0])
    return fig


def _measured_label(mean: float, std: float) -> str:
    if not np.isfinite(mean):
        return ""
    return f"{mean:.4g} ± {std:.2g}" if np.isfinite(std) else f"{mean:.4g}"


def plot_wear_bars(simulated: pd.DataFrame, path: Path, measured: pd.DataFrame | None = None, **kwargs: Any) -> Path:
    return save_figure(wear_bars_figure(simulated, measured, **kwargs), path)


@printable
def wear_map_figure(
    points_mm: np.ndarray,
    triangles: np.ndarray,
    values: np.ndarray,
    *,
    label: str = "Archard wear depth [µm]",
    title: str = "Wear per triangle",
    extent_mm: tuple[float, float, float, float] | None = None,
) -> Figure:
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
    fig, axes = _new(height_in=_map_height_in(box))
    ax = axes[0, 0]
    polys = PolyCollection(pts[tri][:, :, :2], array=vals, cmap=MAP_CMAP, edgecolors="face", linewidths=0.3)
    ax.add_collection(polys)
    ax.autoscale_view()
    _finish_top_view(fig, ax, polys, label, title, extent_mm)
    ax.grid(False)
    return fig


def _finish_top_view(
    fig: Figure, ax: Any, mappable: Any, label: str, title: str, extent_mm: tuple[float, float, float, float] | None
) -> None:
    """Common frame of the plate's top views: shown region, equal axes in mm, colour bar."""
    if extent_mm is not None:
        ax.set_xlim(extent_mm[0], extent_mm[1])
        ax.set_ylim(extent_mm[2], extent_mm[3])
    ax.set_aspect("equal")
    engine = fig.get_layout_engine()
    if not isinstance(engine, ConstrainedLayoutEngine):  # a programming error: top views are made by _new
        raise TypeError("a top view needs a figure with the constrained layout (made by _new)")
    engine.set(w_pad=0.12, h_pad=0.08)  # room for the rotated y label of a flat map
    fig.colorbar(mappable, ax=ax, label=label, orientation="horizontal", location="bottom", shrink=0.6, aspect=30)
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title(title)


def _map_height_in(box: Sequence[float], width_in: float = DOUBLE_COLUMN_IN) -> float:
    """Height of a double-column top view with its colour bar below: the plot's aspect follows
    the shown region (2 to 6 in high)."""
    dx, dy = float(box[1] - box[0]), float(box[3] - box[2])
    aspect = dy / dx if dx > 0 and dy > 0 else 0.5
    return float(min(6.0, max(2.0, 0.85 * width_in * aspect + 1.2)))


def plot_wear_map(points_mm: np.ndarray, triangles: np.ndarray, values: np.ndarray, path: Path, **kwargs: Any) -> Path:
    return save_figure(wear_map_figure(points_mm, triangles, values, **kwargs), path)


#: bin edge of the rasterised wear maps [mm]: finer than a bump's contact cap, coarser than the
#: flat plate's triangles are fine, so neither a triangle checkerboard nor empty bins show
WEAR_BIN_MM = 0.25
#: Gaussian smoothing of the wear maps [mm]: the engine attributes each contact to one facet, so
#: the per-triangle depth carries the mesh's pattern (a checkerboard on the flat plate); a
#: volume-conserving blur at about the flat plate's facet size shows the worn area instead
WEAR_SMOOTH_MM = 0.35


def rasterise_wear(
    vectors_mm: np.ndarray, volume: np.ndarray, extent_mm: Sequence[float], bin_mm: float = WEAR_BIN_MM
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-triangle wear volumes spread evenly over their triangles (top view) and summed on a
    square grid: returns (x edges, y edges, volume per bin area (ny, nx)), the wear depth
    averaged over each bin. The total is conserved (every triangle's volume lands in the grid
    if the triangle lies inside `extent_mm`): each worn triangle is split into k^2 equal
    sub-triangles (k from its size over the bin) whose centroids carry volume / k^2."""
    tri = np.asarray(vectors_mm, float)[:, :, :2]
    vol = np.asarray(volume, float)
    if tri.shape[0] != vol.shape[0]:
        raise DataError(f"wear raster: {vol.size} values for {tri.shape[0]} triangles")
    x0, x1, y0, y1 = (float(v) for v in extent_mm)
    xe = np.arange(x0, x1 + bin_mm, bin_mm)
    ye = np.arange(y0, y1 + bin_mm, bin_mm)
    total = np.zeros((ye.size - 1, xe.size - 1))
    worn = np.flatnonzero(vol > 0)
    for i in worn:
        a, b, c = tri[i]
        size = max(np.linalg.norm(b - a), np.linalg.norm(c - a), np.linalg.norm(c - b))
        k = int(min(40, max(1, np.ceil(3.0 * size / bin_mm))))
        u, v = [], []
        for p_ in range(k):
            for q in range(k - p_):
                u.append((p_ + 1 / 3) / k)
                v.append((q + 1 / 3) / k)
                if p_ + q < k - 1:
                    u.append((p_ + 2 / 3) / k)
                    v.append((q + 2 / 3) / k)
        uu, vv = np.array(u), np.array(v)
        pts = a + np.outer(uu, b - a) + np.outer(vv, c - a)
        h, _, _ = np.histogram2d(pts[:, 1], pts[:, 0], bins=(ye, xe), weights=np.full(uu.size, vol[i] / uu.size))
        total += h
    return xe, ye, total / (bin_mm * bin_mm)


@printable
def wear_maps_figure(
    panels: Sequence[Mapping[str, Any]],
    *,
    label: str,
    extent_mm: Sequence[float],
    bin_mm: float = WEAR_BIN_MM,
    smooth_mm: float = WEAR_SMOOTH_MM,
) -> Figure:
    """The plates' top views side by side on one colour scale: each panel a mapping with
    title, vectors_mm (triangle corners), volume (per triangle, in the unit of `label` x mm^2,
    e.g. um mm^2 for a depth in um) and optionally bumps (x_mm, y_mm, diameter_mm: drawn as
    outlines). Bins without wear are left white; one colour scale for all panels (perceptual
    viridis, square-root stretched so a shallow wide strip and deep bump caps both show).
    The raster is smoothed by a Gaussian of `smooth_mm` (the engine's facet pattern)."""
    from matplotlib.colors import PowerNorm
    from matplotlib.patches import Circle

    if not panels:
        raise DataError("wear maps: no plates given")
    from scipy.ndimage import gaussian_filter

    rasters = []
    for p in panels:
        xe, ye, depth = rasterise_wear(p["vectors_mm"], p["volume"], extent_mm, bin_mm)
        if smooth_mm > 0:
            depth = gaussian_filter(depth, sigma=smooth_mm / bin_mm, mode="constant", truncate=2.5)
        rasters.append((xe, ye, depth))
    worn = np.concatenate([r[2][r[2] > 0] for r in rasters])
    box = tuple(float(v) for v in extent_mm)
    aspect = (box[3] - box[2]) / (box[1] - box[0])
    fig = new_figure("double", len(panels) * (0.8 * DOUBLE_COLUMN_IN * aspect + 0.35) + 0.9)
    axes = fig.subplots(len(panels), 1, squeeze=False, sharex=True, sharey=True)[:, 0]
    norm = None
    blank_below = 0.0
    if worn.size:
        top = float(worn.max())
        norm = PowerNorm(gamma=0.5, vmin=0.0, vmax=top)
        blank_below = 5e-3 * top
    mesh = None
    for ax, panel, (xe, ye, depth) in zip(axes, panels, rasters):
        if norm is not None:  # white below 0.5 % of the deepest bin (the blur's far tail)
            shown = np.ma.masked_where(depth < blank_below, depth)
            mesh = ax.pcolormesh(xe, ye, shown, cmap=MAP_CMAP, norm=norm, shading="flat", rasterized=True)
        for x, y, d in panel.get("bumps", ()) or ():
            ax.add_patch(Circle((x, y), d / 2, fill=False, ec="0.35", lw=0.6))
        ax.set_xlim(box[0], box[1])
        ax.set_ylim(box[2], box[3])
        ax.set_aspect("equal")
        ax.set_title(str(panel.get("title", "")), loc="left", x=0.04)
        ax.set_ylabel("y (mm)")
        ax.set_facecolor("white")
    axes[-1].set_xlabel("x (mm): sliding direction")
    if mesh is not None:
        fig.colorbar(
            mesh, ax=list(axes), label=label, orientation="horizontal", location="bottom", shrink=0.6, aspect=30
        )
    panel_letters(axes)
    return fig


@printable
def bump_map_figure(
    bumps: pd.DataFrame,
    value: str,
    *,
    label: str,
    diameter_mm: float | None = None,
    title: str = "Wear per bump",
    extent_mm: tuple[float, float, float, float] | None = None,
) -> Figure:
    """Top view of the bump centres (columns x_mm, y_mm) coloured by one per-bump column; with a
    diameter the bumps are true-size discs, every bump outlined and unworn ones (value 0) left
    white, so a reader sees which bumps the stalk touched. Only bumps whose centre lies in
    `extent_mm` are drawn and the view is widened to hold their whole discs (none is cut); the
    colour bar lies below the map (a flat strip of bumps is not squashed by a tall bar)."""
    from matplotlib.colors import Normalize
    from matplotlib.patches import Circle

    _require(bumps, ("x_mm", "y_mm", value), "bump map")
    r = (diameter_mm or 0.0) / 2
    if extent_mm is not None:
        inside = bumps["x_mm"].between(extent_mm[0], extent_mm[1]) & bumps["y_mm"].between(extent_mm[2], extent_mm[3])
        bumps = bumps[inside] if inside.any() else bumps
    pad = max(r, 0.2) * 0.25
    box = (
        float(bumps["x_mm"].min()) - r - pad,
        float(bumps["x_mm"].max()) + r + pad,
        float(bumps["y_mm"].min()) - r - pad,
        float(bumps["y_mm"].max()) + r + pad,
    )
    fig, axes = _new(height_in=_map_height_in(box))
    ax = axes[0, 0]
    vals = bumps[value].to_numpy(dtype=float)
    worn = vals > 0
    norm = Normalize(vmin=0.0, vmax=float(vals.max()) if worn.any() else 1.0)
    scatter = ax.scatter(
        bumps["x_mm"], bumps["y_mm"], c=vals, cmap=MAP_CMAP, norm=norm, s=30.0, edgecolors="0.3", linewidths=0.5
    )
    if diameter_mm is not None:  # draw true-size discs
        scatter.set_visible(False)
        for x, y, v, w in zip(bumps["x_mm"], bumps["y_mm"], vals, worn):
            ax.add_patch(Circle((x, y), r, fc=scatter.cmap(norm(v)) if w else "white", ec="0.3", lw=0.6))
    title = f"{title} ({int(worn.sum())} of {len(vals)} bumps shown touched)"
    _finish_top_view(fig, ax, scatter, label, title, box)
    ax.grid(False)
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
        # here, not at import: bionic.rsm loads statsmodels (~1.5 s), which e.g. `bionic bend` never needs
        from bionic.rsm.desirability import desirability as _rsm_desirability

        ys = np.atleast_1d(np.asarray(y, float))
        if self.goal == "in range":
            return ((ys >= self.low - 1e-12) & (ys <= self.high + 1e-12)).astype(float)
        target = self.target
        return np.array(
            [
                float(
                    _rsm_desirability(
                        float(v),
                        self.goal,
                        self.low,
                        self.high,
                        target=(float(v) if self.goal == "target" and target is None else target),
                    )
                )
                for v in ys
            ]
        )


@printable
def optimum_ramps_figure(ramps: Sequence[Ramp], desirability: float | None = None, title: str = "") -> Figure:
    """Paper Fig. 11, one compact row per quantity: a factor's design range (grey band) with the
    optimum's value; a response's desirability ramp (0 at the unwanted end, 1 at the goal) with
    the predicted value, its 95 % prediction interval and a reference (the smooth plate, dashed);
    the overall desirability as a bar. Each row says its name and unit at the left; one legend."""
    if not ramps:
        raise DataError("optimisation figure: no factors or responses given")
    for r in ramps:
        if not (np.isfinite([r.low, r.high, r.value]).all() and r.low < r.high):
            raise DataError(
                f"optimisation figure: '{r.name}' needs finite low < high and a value "
                f"(got {r.low:g}, {r.high:g}, {r.value:g})"
            )
    rows = len(ramps) + (desirability is not None)
    fig = new_figure("double", 0.78 * rows + 0.75 + (0.25 if title else 0.0))
    axes = fig.subplots(rows, 1, squeeze=False)[:, 0]
    handles: dict[str, Any] = {}
    for ax, r in zip(axes, ramps):
        unit = f" ({r.unit})" if r.unit else ""
        d = float(r.desirability(r.value)[0])
        if r.goal == "in range":
            ax.axvspan(r.low, r.high, ymin=0.3, ymax=0.7, color="0.85", lw=0)
            handles.setdefault("design range of a factor", Patch(facecolor="0.85"))
            y = 0.5
        else:
            xs = np.linspace(r.low, r.high, 101)
            (line,) = ax.plot(xs, r.desirability(xs), color=OKABE_ITO[2], lw=1.5)
            handles.setdefault(f"desirability ramp (goal {r.goal})", line)
            y = d
        if r.interval is not None and np.isfinite(r.interval).all():
            bar = ax.errorbar(
                [r.value],
                [y],
                xerr=[[r.value - r.interval[0]], [r.interval[1] - r.value]],
                fmt="none",
                ecolor=OKABE_ITO[1],
                capsize=3,
                lw=1.0,
            )
            handles.setdefault("95 % prediction interval of one run", bar)
        (dot,) = ax.plot([r.value], [y], "o", color=OKABE_ITO[1], ms=5, zorder=4, label="optimum")
        handles.setdefault("optimum", dot)
        spans = [r.low, r.high, r.value]
        spans += list(r.interval) if r.interval is not None and np.isfinite(r.interval).all() else []
        lo, hi = min(spans), max(spans)
        pad = 0.06 * (hi - lo)
        ax.set_xlim(lo - pad, hi + pad)
        where = (r.value - lo) / (hi - lo) if hi > lo else 0.5
        ax.annotate(
            f"{r.value:.3g} {r.unit}".rstrip() + ("" if r.goal == "in range" else f"  (d = {d:.2f})"),
            (r.value, y),
            textcoords="offset points",
            xytext=(6 if where < 0.2 else -6 if where > 0.8 else 0, 6),
            ha="left" if where < 0.2 else "right" if where > 0.8 else "center",
            va="bottom",
            color=OKABE_ITO[1],
        )
        if r.reference is not None and np.isfinite(r.reference):
            name = r.reference_label or "reference"
            ref = ax.axvline(r.reference, color="k", ls="--", lw=0.9)
            handles.setdefault(name, ref)
            if (
                not lo - pad <= r.reference <= hi + pad
            ):  # far outside the ramp: an arrow at the edge, not a squashed ramp
                ref.set_visible(False)
                if handles.get(name) is ref:  # named in the row itself: no empty legend entry
                    del handles[name]
                right = r.reference > hi
                ax.annotate(
                    f"{name}: {r.reference:.3g} {r.unit} ".replace("  ", " ") + ("→" if right else "←"),
                    (1.0 if right else 0.0, 0.5),
                    xycoords="axes fraction",
                    ha="right" if right else "left",
                    va="center",
                )
        ax.set_ylim(-0.1, 1.45)
        ax.set_yticks([0, 1] if r.goal != "in range" else [])
        ax.set_ylabel(f"{labels.describe(r.name)}{unit}", rotation=0, ha="right", va="center", wrap=True)
        ax.grid(True, axis="x", alpha=0.3)
        ax.grid(False, axis="y")
        for side in ("top", "right"):
            ax.spines[side].set_visible(False)
    if desirability is not None:
        ax = axes[-1]
        ax.barh([0.5], [desirability], color=OKABE_ITO[2], height=0.45)
        ax.text(min(desirability, 0.88) + 0.01, 0.5, f"{desirability:.2f}", va="center")
        ax.set_xlim(0, 1)
        ax.set_ylim(0, 1)
        ax.set_yticks([])
        ax.set_ylabel("Overall desirability (0-1)", rotation=0, ha="right", va="center")
        for side in ("top", "right"):
            ax.spines[side].set_visible(False)
    fig.legend(
        list(handles.values()),
        list(handles),
        loc="outside lower center",
        ncol=min(3, len(handles)),
        frameon=False,
    )
    if title:
        fig.suptitle(fit_line(title, fig.get_figwidth(), 9.0))
    return fig


def plot_optimum_ramps(ramps: Sequence[Ramp], path: Path, desirability: float | None = None, title: str = "") -> Path:
    return save_figure(optimum_ramps_figure(ramps, desirability, title), path)


# --- Hertz: Fig. 7 ------------------------------------------------------------------------------


#: colours of the three plates of "Which plate" (Okabe-Ito: smooth blue as elsewhere)
PLATE_COLORS = {"smooth": OKABE_ITO[0], "force-optimal": OKABE_ITO[1], "wear-optimal": OKABE_ITO[2]}


@printable
def plates_figure(
    table: pd.DataFrame,
    runs: pd.DataFrame | None = None,
    *,
    columns: Mapping[str, str],
    labels_by_role: Mapping[str, str],
    factor_columns: Sequence[str] = (),
    title: str = "",
) -> Figure:
    """The smooth, the force-optimal and the wear-optimal plate side by side: (a) the design
    (force) response, (b) the wear response. Bar = mean of the runs at the plate (confirmation
    runs; smooth: its baseline run), dots = the single runs, diamond with whiskers = the surface's
    prediction with its 95 % prediction interval of one run, text = change vs smooth (%) of the
    runs (of the prediction if the plate has no confirmation run, bar hatched).

    `table`: plates.which_plate_table's; `columns`: its columns_for(); `labels_by_role`: axis
    labels with units for "force" and "wear"."""
    _require(table, ("plate", *columns.values()), "which-plate figure")
    fig, axes = _new(1, 2, height_in=3.3)
    plates = list(table["plate"])
    xs = np.arange(len(plates))
    ticks = []
    for _, row in table.iterrows():
        values = [f"{c.split('_')[0]} {float(row[c]):.3g}" for c in factor_columns if np.isfinite(float(row[c]))]
        ticks.append(str(row["plate"]) + ("\n" + ", ".join(values) + " mm" if values else ""))
    for ax, role in zip(axes[0], ("force", "wear")):
        confirmed = table[columns[f"{role}_confirmed"]].astype(float).to_numpy()
        predicted = table[columns[f"{role}_predicted"]].astype(float).to_numpy()
        low = table[columns[f"{role}_low"]].astype(float).to_numpy()
        high = table[columns[f"{role}_high"]].astype(float).to_numpy()
        shown = np.where(np.isfinite(confirmed), confirmed, predicted)
        change = np.where(
            np.isfinite(confirmed),
            table[columns[f"{role}_change_confirmed"]].astype(float),
            table[columns[f"{role}_change_predicted"]].astype(float),
        )
        colors = [PLATE_COLORS.get(p, OKABE_ITO[(i + 3) % len(OKABE_ITO)]) for i, p in enumerate(plates)]
        bars = ax.bar(xs, np.nan_to_num(shown), width=0.55, color=colors, alpha=0.85, edgecolor="black", linewidth=0.6)
        for bar, ok in zip(bars, np.isfinite(confirmed)):
            if not ok:
                bar.set_hatch("//")
                bar.set_alpha(0.45)
        tops = np.nan_to_num(shown).copy()
        if runs is not None and len(runs):
            mine = runs[runs["role"] == role]
            for i, plate in enumerate(plates):
                values = mine.loc[mine["plate"] == plate, "value"].to_numpy(dtype=float)
                if len(values):
                    ax.plot(
                        np.full(len(values), xs[i] - 0.1),
                        values,
                        "o",
                        color="black",
                        markersize=3.5,
                        label="single runs" if i == 0 else None,
                        zorder=3,
                    )
                    tops[i] = max(tops[i], float(np.nanmax(values)))
        ok = np.isfinite(predicted)
        if ok.any():
            err = np.vstack([predicted - low, high - predicted])[:, ok]
            ax.errorbar(
                xs[ok] + 0.12,
                predicted[ok],
                yerr=np.nan_to_num(err),
                fmt="D",
                color="black",
                markerfacecolor="white",
                markersize=5,
                capsize=3,
                linewidth=0.9,
                label="predicted, 95 % PI",
                zorder=4,
            )
            tops = np.where(ok & np.isfinite(high), np.fmax(tops, high), tops)
        for i, (c, p) in enumerate(zip(change, plates)):
            if np.isfinite(c) and p != "smooth":
                ax.annotate(
                    f"{c:+.0f} %",
                    (xs[i], tops[i]),
                    xytext=(0, 4),
                    textcoords="offset points",
                    ha="center",
                    va="bottom",
                    fontsize=8,
                )
        handles, names = ax.get_legend_handles_labels()
        handles.insert(0, Patch(facecolor="#d9d9d9", edgecolor="black", linewidth=0.6))
        names.insert(0, "mean of the runs")
        ax.set_xticks(xs, ticks, fontsize=8)
        ax.set_ylabel(labels_by_role[role])
        ax.set_ylim(bottom=0)
        ax.margins(y=0.15)
        ax.legend(handles, names, fontsize=7, frameon=False, loc="upper right")
    axes[0, 0].set_title("Design (force) response")
    axes[0, 1].set_title("Wear response")
    if title:
        fig.suptitle(title)
    panel_letters(axes[0])
    return fig


def _log_axis_125(axis: Any) -> None:
    """Log axis with plain-number ticks at 1, 2, 5 x 10^k (readable without exponents)."""
    axis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    axis.set_major_formatter(FuncFormatter(lambda v, _pos: f"{v:g}"))
    axis.set_minor_formatter(NullFormatter())


HERTZ_COLUMNS = (
    "bump_radius_mm",
    "stalk_flat_area_mm2",
    "stalk_bump_area_mm2",
    "stalk_bump_p0_MPa",
    "stalk_flat_p0_MPa",
    "grain_flat_area_mm2",
    "grain_bump_area_mm2",
    "grain_bump_p0_MPa",
    "grain_flat_p0_MPa",
)


@printable
def hertz_figure(table: pd.DataFrame, paper: Mapping[str, Mapping[str, float]] | None = None) -> Figure:
    """Paper Fig. 7: contact area vs bump radius, (a) grain, (b) stalk; flat plate as a dashed line.

    Right axes: maximum contact pressure p0. `paper` (optional) adds the paper's reported values
    at R = 0 and R = 10 mm as open markers, labelled as reported (not computed) values.
    """
    _require(table, HERTZ_COLUMNS, "Hertz figure")
    fig, axes = _new(1, 2, height_in=3.6)
    r = table["bump_radius_mm"]
    for ax, body, name in (
        (axes[0, 0], "grain", "(a) grain (ellipsoid)"),
        (axes[0, 1], "stalk", "(b) stalk (cylinder)"),
    ):
        ax.plot(r, table[f"{body}_bump_area_mm2"], color="C0", lw=1.8, label="area, single bump")
        ax.axhline(float(table[f"{body}_flat_area_mm2"].iloc[0]), color="C0", ls="--", lw=1.2, label="area, flat plate")
        if f"{body}_bump_a_over_R" in table.columns:
            large = table[table[f"{body}_bump_a_over_R"] > 0.1]["bump_radius_mm"]
            if len(large):
                ax.axvspan(0, float(large.max()), color="0.85", zorder=0, label="contact not small vs R (a/R > 0.1)")
        if paper and body in paper:
            ref = paper[body]
            ax.plot(
                [0.0, 10.0],
                [ref["area_at_0_mm2"], ref["area_at_10_mm2"]],
                ls="none",
                marker="o",
                mfc="none",
                mec="k",
                ms=7,
                label="paper 2.3, reported (R = 0 and 10 mm)",
            )
        ax.set_yscale("log")
        ax.set_xlabel("Bump radius R (mm)")
        ax.set_ylabel("Contact area A (mm²)")
        ax.set_title(name)
        ax.set_xlim(left=-0.02 * float(r.max()))
        _log_axis_125(ax.yaxis)
        twin = ax.twinx()
        twin.plot(r, table[f"{body}_bump_p0_MPa"], color="C3", lw=1.2, ls=":", label="p0, single bump")
        twin.axhline(float(table[f"{body}_flat_p0_MPa"].iloc[0]), color="C3", ls="-.", lw=1.0, label="p0, flat plate")
        twin.set_yscale("log")
        _log_axis_125(twin.yaxis)
        twin.set_ylabel("Maximum contact pressure p0 (MPa)", color="C3")
        lines, labels = ax.get_legend_handles_labels()
        lines2, labels2 = twin.get_legend_handles_labels()
    fig.legend(lines + lines2, labels + labels2, fontsize=8, loc="outside lower center", ncol=4)
    fig.suptitle("Hertz contact under the same load Q")
    return fig


def plot_hertz(table: pd.DataFrame, path: Path, paper: Mapping[str, Mapping[str, float]] | None = None) -> Path:
    return save_figure(hertz_figure(table, paper), path)


@printable
def mechanism_ranking_figure(table: pd.DataFrame) -> Figure:
    """The plates under each wear mechanism side by side: per mechanism (group), each plate's mean
    mass loss over the smooth plate's under the same law (bar; smooth = 1), rank 1 marked. The
    ratio, not the level, is each law's prediction (K is not calibrated per law).

    `table`: mechanism_ranking.rank_plates(...).table."""
    _require(table, ("mechanism", "plate", "mass_loss_mg", "rank"), "mechanism-ranking figure")
    fig, axes = _new(1, 1, width="double", height_in=2.9)
    ax = axes[0, 0]
    mechanisms = list(dict.fromkeys(table["mechanism"]))
    plates = list(dict.fromkeys(table["plate"]))
    width = 0.8 / max(len(plates), 1)
    for j, plate in enumerate(plates):
        xs, ratios, ranks = [], [], []
        for i, mechanism in enumerate(mechanisms):
            rows = table[table["mechanism"] == mechanism]
            mine = rows[rows["plate"] == plate]
            smooth = rows[rows["plate"] == "smooth"]["mass_loss_mg"]
            if mine.empty or smooth.empty or not float(smooth.iloc[0]):
                continue
            xs.append(i - 0.4 + width * (j + 0.5))
            ratios.append(float(mine["mass_loss_mg"].iloc[0]) / float(smooth.iloc[0]))
            ranks.append(int(mine["rank"].iloc[0]))
        color = PLATE_COLORS.get(plate, OKABE_ITO[(j + 3) % len(OKABE_ITO)])
        ax.bar(xs, ratios, width=width * 0.95, color=color, edgecolor="black", linewidth=0.6, label=plate)
        for x, r, k in zip(xs, ratios, ranks):
            ax.annotate(
                f"{r:.2f}" + (" *" if k == 1 else ""),
                (x, r),
                xytext=(0, 3),
                textcoords="offset points",
                ha="center",
                va="bottom",
                fontsize=7,
            )
    ax.axhline(1.0, color="black", linewidth=0.6, linestyle=":")
    ax.set_xticks(range(len(mechanisms)), [m.replace(", ", "\n") for m in mechanisms], fontsize=8)
    ax.set_ylabel("mass loss / smooth plate's\n(same law)")
    ax.set_ylim(bottom=0)
    ax.margins(y=0.18)
    ax.legend(fontsize=7, frameon=False, loc="upper right", title="* least wear", title_fontsize=7)
    return fig
