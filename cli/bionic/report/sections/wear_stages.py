"""Wear that changes the plate (optional, `bionic wear-stages`, docs/wear-evolving.md): mass loss
against time for the smooth and the bumped plate per mechanism, from wear_stages.csv, and the
bumps' height left from bump_heights.csv."""

from __future__ import annotations

import math

import pandas as pd
from matplotlib.figure import Figure

from bionic import study_files as sf
from bionic.report import sources as src
from bionic.report.context import Context, Facts, SectionSpec, g
from bionic.report.html import Item, Section
from bionic.report.printsize import new_figure, printable

KEY = "wear_stages"
TITLE = "Wear that changes the plate: mass loss against time"
PLOT = "wear_stages.png"
CONTACT_PLOT = "wear_stages_contact.png"
MAP_PLOT = "bump_heights.png"


@printable
def mass_loss_time_figure(table: pd.DataFrame) -> Figure:
    """(a) mass loss [mg] against time [h], one colour per mechanism, bumped solid, smooth
    dashed, a marker at every stage end; (b) bumped / smooth against time."""
    fig = new_figure("double", 3.0)
    axes = fig.subplots(1, 2, squeeze=False)[0]
    for index, mechanism in enumerate(dict.fromkeys(table["mechanism"])):
        rows = table[table["mechanism"] == mechanism]
        bumped = rows[rows["plate"] == "bumped"].sort_values("time_h")
        smooth = rows[rows["plate"] == "smooth"].sort_values("time_h")
        colour = f"C{index}"
        driving = bool(bumped["drives_geometry"].any())
        name = f"{mechanism}{' (wears the caps)' if driving else ''}"
        axes[0].plot(bumped["time_h"], bumped["mass_loss_mg"], "-o", color=colour, ms=3, label=f"{name}, bumped")
        axes[0].plot(smooth["time_h"], smooth["mass_loss_mg"], "--", color=colour, lw=1.0, label=f"{name}, smooth")
        ratio = bumped["mass_loss_mg"].to_numpy() / smooth["mass_loss_mg"].to_numpy()
        axes[1].plot(bumped["time_h"], ratio, "-o", color=colour, ms=3, label=mechanism)
    for ax in axes:
        ax.set_xscale("log")
        ax.set_xlabel("Test time (h)")
        ax.grid(True, alpha=0.3)
    axes[0].set_yscale("log")
    axes[0].set_ylabel("Mass loss (mg)")
    axes[0].set_title("(a) mass loss against time")
    axes[0].legend(fontsize="x-small")
    axes[1].set_ylabel("Bumped / smooth")
    axes[1].set_title("(b) bumped / smooth")
    axes[1].legend(fontsize="x-small")
    return fig


@printable
def contact_time_figure(table: pd.DataFrame) -> Figure:
    """(a) mean contact pressure [MPa] and (b) mean contact-patch area [mm^2] of each stage's run
    against the stage's end time [h], bumped and smooth plate: how the caps' flattening spreads the
    load.  The run is the one on the stage's start plate (`wear.stage_rule` start; its plate's time
    is the CSV's contact_time_h) or on its end plate (trapezoid).  The columns belong to the
    stage's run (one per plate and stage), not to a mechanism."""
    from matplotlib.ticker import FormatStrFormatter, LogLocator

    fig = new_figure("double", 2.8)
    axes = fig.subplots(1, 2, squeeze=False)[0]
    runs = table.drop_duplicates(["stage", "plate"]).sort_values("time_h")
    for plate, style in (("bumped", "-o"), ("smooth", "--s")):
        rows = runs[runs["plate"] == plate]
        axes[0].plot(rows["time_h"], rows["contact_pressure_mean_MPa"], style, ms=3, label=plate)
        axes[1].plot(rows["time_h"], rows["patch_area_mean_mm2"], style, ms=3, label=plate)
    for ax, label, title in (
        (axes[0], "Mean contact pressure (MPa)", "(a) pressure of each stage's run"),
        (axes[1], "Mean contact-patch area (mm$^2$)", "(b) patch area"),
    ):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.yaxis.set_major_formatter(FormatStrFormatter("%g"))  # 4, not 4 x 10^0
        ax.yaxis.set_minor_locator(LogLocator(subs=(2.0, 5.0)))  # labelled 2 and 5 between decades
        ax.yaxis.set_minor_formatter(FormatStrFormatter("%g"))
        ax.set_xlabel("Test time (h)")
        ax.set_ylabel(label)
        ax.set_title(title)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="x-small")
    return fig


@printable
def bump_height_map_figure(heights: pd.DataFrame, bump_diameter_mm: float) -> Figure:
    """Map of the bumped plate at the end of the test: every bump a disc of the bump diameter at
    its centre, coloured by the depth worn off its cap [um] (white: unworn); worn bumps outlined.
    The title gives the height left of the worn bumps against the full height.  The stalk lies
    along x and slides along y."""
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle

    fig = new_figure("double", 2.6)
    ax = fig.subplots()
    worn_um = heights["worn_depth_mm"].to_numpy(float) * 1e3
    worn = worn_um > 0
    full_mm = float((heights["height_left_mm"] + heights["worn_depth_mm"]).max())
    discs = PatchCollection(
        [Circle((x, y), bump_diameter_mm / 2) for x, y in zip(heights["x_mm"], heights["y_mm"])],
        cmap="magma_r",
        edgecolors=["black" if w else "0.6" for w in worn],
        linewidths=0.6,
    )
    discs.set_array(worn_um)
    discs.set_clim(0.0, max(float(worn_um.max()), 1e-3))
    ax.add_collection(discs)
    ax.set_xlim(heights["x_mm"].min() - bump_diameter_mm, heights["x_mm"].max() + bump_diameter_mm)
    ax.set_ylim(heights["y_mm"].min() - bump_diameter_mm, heights["y_mm"].max() + bump_diameter_mm)
    ax.set_aspect("equal")
    ax.set_xlabel("x, along the stalk (mm)")
    ax.set_ylabel("y, sliding (mm)")
    left = heights.loc[worn, "height_left_mm"]
    span = f"; height left {left.min():.3g}-{left.max():.3g} of {full_mm:.3g} mm" if worn.any() else ""
    ax.set_title(f"Depth worn per bump: {int(worn.sum())} of {len(heights)} bumps worn (outlined){span}")
    fig.colorbar(discs, ax=ax, label="Worn depth (µm)", location="bottom", shrink=0.5, aspect=30)
    return fig


def build(ctx: Context) -> tuple[Section, Facts]:
    s = Section(KEY, TITLE, f"{ctx.cmd('bionic wear-stages')} --set wear.stages=8 --check-stages")
    table = src.read_csv_file(ctx.study_dir / sf.WEAR_STAGES_CSV)
    heights = src.read_csv_file(ctx.study_dir / sf.BUMP_HEIGHTS_CSV)
    if table is None:
        s.status = "missing"
        s.todo.append(f"Not run yet (optional): wear in stages on a plate that wears. Produce with {s.command}.")
        return s, Facts()
    s.items.append(Item(ctx.figure(mass_loss_time_figure, PLOT, table), "mass loss against time, both plates"))
    s.items.append(
        Item(ctx.figure(contact_time_figure, CONTACT_PLOT, table), "contact pressure and patch area against time")
    )
    s.items.append(Item(ctx.csv(table, sf.WEAR_STAGES_CSV), "every stage, plate and mechanism", folded=True))
    end = table[table["stage"] == table["stage"].max()]
    headline: dict[str, object] = {"wear_stages": int(table["stage"].max())}
    for mechanism in dict.fromkeys(end["mechanism"]):
        rows = end[end["mechanism"] == mechanism].set_index("plate")["mass_loss_mg"]
        ratio = float(rows["bumped"] / rows["smooth"]) if float(rows["smooth"]) > 0 else math.nan
        headline[f"wear_stages_{mechanism}_ratio"] = ratio
        s.notes.append(
            f"{mechanism}: bumped {g(rows['bumped'])} mg, smooth {g(rows['smooth'])} mg at "
            f"{g(end['time_h'].iloc[0])} h; bumped/smooth {g(ratio)}"
        )
    driver = table.loc[table["drives_geometry"].astype(bool) & (table["plate"] == "bumped"), "mechanism"]
    s.notes.append(
        f"{int(table['stage'].max())} stage(s); the caps are worn by {driver.iloc[0] if len(driver) else '?'}, "
        "the other mechanisms are evaluated on the same worn plates (docs/wear-evolving.md)"
    )
    if heights is not None:
        s.items.append(
            Item(
                ctx.figure(bump_height_map_figure, MAP_PLOT, heights, float(ctx.study.plate.bump_diameter_mm)),
                "height left per bump at the end of the test (a map of the plate)",
            )
        )
        s.items.append(Item(ctx.csv(heights, sf.BUMP_HEIGHTS_CSV), "height left per bump", folded=True))
        worn = heights[heights["worn_depth_mm"] > 0]
        if len(worn):
            full_mm = float((heights["height_left_mm"] + heights["worn_depth_mm"]).max())
            flat = int((worn["height_left_mm"] <= 0).sum())
            s.notes.append(
                f"{len(worn)} bumps worn: height left {g(worn['height_left_mm'].min())}-"
                f"{g(worn['height_left_mm'].max())} mm of {g(full_mm)} mm" + (f"; {flat} worn flat" if flat else "")
            )
    convergence = src.read_csv_file(ctx.study_dir / sf.WEAR_STAGES_CONVERGENCE_CSV)
    if convergence is None:
        s.notes.append(
            "stage count not checked (--check-stages runs the loop at half the stages too and "
            "compares every mechanism, within 2 %)"
        )
    else:
        s.items.append(
            Item(ctx.csv(convergence, sf.WEAR_STAGES_CONVERGENCE_CSV), "N / 2 against N stages", folded=True)
        )
        converged = convergence["converged"].astype(bool)
        headline["wear_stages_count_converged"] = bool(converged.all())
        for row, ok in zip(convergence.itertuples(index=False), converged, strict=True):
            line = (
                f"{row.mechanism}: {g(row.mass_loss_half_mg)} -> {g(row.mass_loss_mg)} mg from {row.stages_half} "
                f"to {row.stages} stages ({100 * float(row.change):+.1f} %)"
            )
            if ok:
                s.notes.append(line)
            else:
                s.todo.append(f"Stage count not converged: {line}; raise wear.stages.")
    s.status = "done" if heights is not None else "partial"
    return s, Facts(headline)


SECTION = SectionSpec(
    KEY,
    TITLE,
    reads=(sf.WEAR_STAGES_CSV, sf.BUMP_HEIGHTS_CSV),
    uses=(),
    build=build,
)
