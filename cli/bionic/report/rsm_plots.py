"""Figures of a response-surface analysis: the surface in 3D and as contours with the design
points and the optimum (the paper's Fig. 10), predicted vs actual, residual diagnostics.

Builders return a matplotlib `Figure` (object API, Agg canvas, no pyplot state) so tests can
inspect them; `plot_*` writers save a PNG atomically through `bionic.files`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.artist import Artist
from matplotlib.figure import Figure
from scipy import stats

from bionic.doe import to_natural
from bionic.errors import DesignError
from bionic.files import save_figure
from bionic.report.figures import OKABE_ITO, panel_letters
from bionic.report.labels import describe as _describe
from bionic.report.labels import label as _label
from bionic.report.labels import unit as _unit
from bionic.report.printsize import fit_line, new_figure, printable
from bionic.rsm import ResponseSurface
from bionic.rsm.summary import saturation

GRID = 61
_POINTS, _OPTIMUM, _LIMIT = OKABE_ITO[0], OKABE_ITO[1], OKABE_ITO[1]  # colour-blind safe (Okabe & Ito)


def _pair(surface: ResponseSurface, pair: Sequence[str] | None) -> tuple[str, str]:
    if pair is None:
        if len(surface.factors) < 2:
            raise DesignError("response-surface figure: needs two factors (use the 1-factor line plot)")
        return surface.factors[0], surface.factors[1]
    if len(pair) != 2 or any(p not in surface.factors for p in pair) or pair[0] == pair[1]:
        raise DesignError(
            f"response-surface figure: pair {list(pair)} must name two different factors of {surface.factors}"
        )
    return pair[0], pair[1]


def _grid(surface: ResponseSurface, fx: str, fy: str, held: Mapping[str, float]) -> tuple[np.ndarray, ...]:
    ix, iy = surface.factors.index(fx), surface.factors.index(fy)
    xs = np.linspace(surface.region_low[ix], surface.region_high[ix], GRID)
    ys = np.linspace(surface.region_low[iy], surface.region_high[iy], GRID)
    gx, gy = np.meshgrid(xs, ys)
    points = {f: np.full(gx.size, float(held[f])) for f in surface.factors if f not in (fx, fy)}
    points[fx], points[fy] = gx.ravel(), gy.ravel()
    z = surface.predict(points).reshape(gx.shape)
    return gx, gy, z


def _held_values(surface: ResponseSurface, optimum: Any | None) -> dict[str, float]:
    centre = to_natural(np.zeros(len(surface.factors)), surface.low, surface.high)
    held = {f: float(v) for f, v in zip(surface.factors, np.atleast_1d(centre))}
    if optimum is not None:
        held.update({k: float(v) for k, v in optimum.x.items()})
    return held


def _design_points(ax: Any, pts: np.ndarray, count_color: str | None = None) -> Artist:
    """The design points on a contour plot: one open circle per distinct point, larger with
    replicates, the replicate count beside it; returns the circles (for a legend)."""
    unique, counts = np.unique(np.round(pts, 12), axis=0, return_counts=True)
    circles = ax.scatter(
        unique[:, 0],
        unique[:, 1],
        s=30 + 25 * (counts - 1),
        facecolor="white",
        edgecolor="k",
        zorder=3,
        clip_on=False,
        label="design points (size: replicates)",
    )
    for (px, py), n in zip(unique, counts):
        if n > 1:
            ax.annotate(str(n), (px, py), textcoords="offset points", xytext=(5, 5), fontsize=7, color=count_color)
    return circles


@printable
def surface_figure(
    surface: ResponseSurface,
    optimum: Any | None = None,
    pair: Sequence[str] | None = None,
    units: Mapping[str, str] | None = None,
    title: str | None = None,
) -> Figure:
    """3D surface and contour plot over two factors (others held at the optimum or the centre),
    with the design points (size = number of replicates) and the optimum marked."""
    fx, fy = _pair(surface, pair)
    units = dict(units or {})
    held = _held_values(surface, optimum)
    gx, gy, z = _grid(surface, fx, fy, held)
    fig = new_figure("double", 3.6)
    grid = fig.add_gridspec(1, 2, width_ratios=[1.0, 1.3])
    ax3 = fig.add_subplot(grid[0, 0], projection="3d")
    ax2 = fig.add_subplot(grid[0, 1])
    label = lambda f: f"{f} [{units[f]}]" if f in units else _label(f)  # noqa: E731
    ax3.plot_surface(gx, gy, z, cmap="viridis", linewidth=0, antialiased=True, alpha=0.85, rcount=30, ccount=30)
    pts = surface.data[[fx, fy]].to_numpy()
    ax3.scatter(pts[:, 0], pts[:, 1], surface.y, color="k", s=18, depthshade=False, label="runs")
    ax3.set_xlabel(label(fx))
    ax3.set_ylabel(label(fy))
    ax3.set_zlabel("")  # the response is the title's and the colour bar's: a 3D z label would run into (b)
    ax3.text2D(
        -0.02, 1.02, "(a)", transform=ax3.transAxes, ha="right", va="bottom", fontsize=9, fontweight="bold"
    )  # a 3D axes' text() takes x, y, z: the panel letter goes in 2D
    panel_letters([ax2], start=1)
    levels = 14
    filled = ax2.contourf(gx, gy, z, levels=levels, cmap="viridis")
    lines = ax2.contour(gx, gy, z, levels=levels, colors="k", linewidths=0.5)
    ax2.clabel(lines, inline=True, fontsize=7, fmt="%.4g")
    fig.colorbar(filled, ax=ax2, label=_label(surface.response))
    _design_points(ax2, pts)
    if optimum is not None:
        ox, oy = optimum.x[fx], optimum.x[fy]
        ax2.scatter(
            [ox],
            [oy],
            marker="*",
            s=260,
            color=_OPTIMUM,
            edgecolor="k",
            zorder=4,
            clip_on=False,
            label=f"optimum ({optimum.goal}): {optimum.predicted:.3g} {_unit(surface.response) or ''}".rstrip(),
        )
        ax3.scatter([ox], [oy], [optimum.predicted], marker="*", s=200, color=_OPTIMUM, depthshade=False)
    ax2.set_xlabel(label(fx))
    ax2.set_ylabel(label(fy))
    ax2.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=1, frameon=False)
    others = [f"{f} = {held[f]:.4g}" for f in surface.factors if f not in (fx, fy)]
    heading = title or f"{_label(surface.response)}: {surface.model} model"
    fig.suptitle(fit_line(heading + (f" ({', '.join(others)})" if others else ""), fig.get_figwidth(), 9.0))
    return fig


@printable
def target_contour_figure(
    surface: ResponseSurface,
    target: float,
    solution: Mapping[str, float] | None = None,
    *,
    scale: Mapping[str, tuple[float, str]] | None = None,
    title: str | None = None,
) -> Figure:
    """Filled contour of a two-factor surface over its design region with the design points (size:
    replicates), the response = `target` iso-line and the solution on it (the calibration's E_eq
    surface). `scale` {name: (divisor, unit)} shows a variable in other units, e.g.
    {"k_n": (1e12, "10¹² N/m³"), "E_eq_Pa": (1e9, "GPa")}; the others keep their labels' units."""
    from matplotlib import patheffects
    from matplotlib.lines import Line2D

    fx, fy = _pair(surface, None)
    scale = dict(scale or {})
    div = {name: scale[name][0] if name in scale else 1.0 for name in (fx, fy, surface.response)}
    label = lambda n: f"{_describe(n)} ({scale[n][1]})" if n in scale else _label(n)  # noqa: E731
    gx, gy, z = _grid(surface, fx, fy, _held_values(surface, None))
    zs = div[surface.response]
    fig = new_figure("single", 4.4)
    ax = fig.subplots()
    filled = ax.contourf(gx / div[fx], gy / div[fy], z / zs, levels=15, cmap="viridis")
    fig.colorbar(filled, ax=ax, label=label(surface.response))
    handles: list[Artist] = []  # legend entries: the target line and the point markers
    outlined = [patheffects.withStroke(linewidth=3.5, foreground="k")]
    unit = f" {scale[surface.response][1]}" if surface.response in scale else ""
    if np.nanmin(z) < target < np.nanmax(z):
        iso = ax.contour(gx / div[fx], gy / div[fy], z / zs, levels=[target / zs], colors="white", linewidths=2.0)
        iso.set(path_effects=outlined)
        handles.append(
            Line2D([], [], color="white", lw=2.0, path_effects=outlined, label=f"target {target / zs:.4g}{unit}")
        )
    pts = surface.data[[fx, fy]].to_numpy() / np.array([div[fx], div[fy]])
    handles.append(_design_points(ax, pts, count_color="white"))
    if solution is not None:
        text = ", ".join(f"{f} {solution[f] / div[f]:.4g}" for f in (fx, fy))
        handles.append(
            ax.scatter(
                [solution[fx] / div[fx]],
                [solution[fy] / div[fy]],
                marker="*",
                s=260,
                color=_OPTIMUM,
                edgecolor="k",
                zorder=4,
                clip_on=False,
                label=f"solution: {text}",
            )
        )
    ax.set_xlabel(label(fx))
    ax.set_ylabel(label(fy))
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=1, frameon=False)
    ax.set_title(fit_line(title or f"{_label(surface.response)}: {surface.model} model", fig.get_figwidth()))
    return fig


@printable
def line_figure(surface: ResponseSurface, optimum: Any | None = None, units: Mapping[str, str] | None = None) -> Figure:
    """One-factor response curve with its 95 % confidence band, the runs and the optimum."""
    f = surface.factors[0]
    xs = np.linspace(surface.region_low[0], surface.region_high[0], 200)
    y = surface.predict({f: xs})
    ci = surface.confidence_interval({f: xs})
    fig = new_figure("single", 2.9)
    ax = fig.subplots()
    ax.fill_between(xs, ci[:, 0], ci[:, 1], color=_POINTS, alpha=0.25, label="95 % confidence band")
    ax.plot(xs, y, color=_POINTS, label=f"{surface.model} model")
    ax.scatter(surface.data[f], surface.y, color="k", s=18, label="runs")
    if optimum is not None:
        ax.scatter(
            [optimum.x[f]],
            [optimum.predicted],
            marker="*",
            s=220,
            color=_OPTIMUM,
            edgecolor="k",
            zorder=4,
            label="optimum",
        )
    ax.set_xlabel(f"{f} [{units[f]}]" if units and f in units else _label(f))
    ax.set_ylabel(_label(surface.response))
    ax.grid(True, alpha=0.3)
    ax.legend()
    return fig


@printable
def predicted_vs_actual_figure(surface: ResponseSurface) -> Figure:
    """Predicted against actual responses with the 1:1 line (Design-Expert's diagnostic)."""
    fig = new_figure("single", 3.5)
    ax = fig.subplots()
    actual, predicted = surface.y, surface.fitted
    lo, hi = float(min(actual.min(), predicted.min())), float(max(actual.max(), predicted.max()))
    pad = 0.05 * (hi - lo or 1.0)
    ax.plot([lo - pad, hi + pad], [lo - pad, hi + pad], color="grey", lw=1, label="predicted = actual")
    ax.scatter(actual, predicted, color=_POINTS, edgecolor="k", zorder=3, label="runs")
    ax.set_xlabel(f"Actual: {_label(surface.response)}")
    ax.set_ylabel(f"Predicted: {_label(surface.response)}")
    flag = saturation(surface)
    ax.set_title(
        f"{surface.model}: R² {surface.r2:.4f}, adj. {surface.adj_r2:.4f}, pred. {surface.pred_r2:.4f}"
        + (f"\nnearly saturated (lack-of-fit df {flag.lack_of_fit_df}): R² no test" if flag.saturated else "")
    )
    ax.grid(True, alpha=0.3)
    ax.legend(loc="lower right")
    return fig


@printable
def residuals_figure(surface: ResponseSurface) -> Figure:
    """Externally studentized residuals: normal probability plot, vs predicted, vs run order."""
    fig = new_figure("double", 2.7)
    axes = fig.subplots(1, 3)
    with np.errstate(all="ignore"):
        resid = surface.studentized_residuals
    finite = np.isfinite(resid)
    label = "externally studentized residual"
    if not finite.any():  # every run has leverage 1 or zero residual variance: plot raw residuals
        resid, finite, label = surface.residuals, np.ones(surface.n_runs, bool), "residual"
    (osm, osr), (slope, intercept, _) = stats.probplot(resid[finite], dist="norm")
    axes[0].scatter(osr, osm, color=_POINTS, edgecolor="k")
    axes[0].plot(slope * osm + intercept, osm, color="grey", lw=1)
    axes[0].set_xlabel(label)
    axes[0].set_ylabel("normal quantile")
    axes[0].set_title("normal probability")
    axes[1].scatter(surface.fitted[finite], resid[finite], color=_POINTS, edgecolor="k")
    axes[1].set_xlabel(f"Predicted: {_label(surface.response)}")
    axes[1].set_ylabel(label)
    axes[1].set_title("residuals vs predicted")
    runs = np.arange(1, surface.n_runs + 1)
    axes[2].plot(runs[finite], resid[finite], marker="o", color=_POINTS)
    axes[2].set_xlabel("run")
    axes[2].set_ylabel(label)
    axes[2].set_title("residuals vs run")
    for ax in axes[1:]:
        ax.axhline(0, color="grey", lw=1)
        if label != "residual":
            for limit in (-3, 3):
                ax.axhline(limit, color=_LIMIT, lw=0.8, ls="--")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    panel_letters(axes)
    return fig


def plot_surface(
    surface: ResponseSurface,
    path: Path,
    optimum: Any | None = None,
    units: Mapping[str, str] | None = None,
    pair: Sequence[str] | None = None,
) -> Path:
    """Write the response-surface PNG (3D + contour; a line plot for one factor)."""
    fig = (
        line_figure(surface, optimum, units)
        if len(surface.factors) == 1
        else surface_figure(surface, optimum, pair, units)
    )
    return save_figure(fig, Path(path))


def plot_predicted_vs_actual(surface: ResponseSurface, path: Path) -> Path:
    return save_figure(predicted_vs_actual_figure(surface), Path(path))


def plot_residuals(surface: ResponseSurface, path: Path) -> Path:
    return save_figure(residuals_figure(surface), Path(path))
