"""Wear (Fig. 12): Archard volume and mass loss of the chosen runs next to the paper's
measurement, wear maps of both plates on one scale, wear per bump, the plates as VTK."""

from __future__ import annotations

from typing import Any

from bionic.kinds.sliding import FILES as SLIDING_FILES
from bionic.kinds.sliding import KIND as SLIDING
from bionic.report import figures as fg
from bionic.report import front
from bionic.report import sources as src
from bionic.report import tables as tb
from bionic.report.context import Context, Facts, Inputs, SectionSpec
from bionic.report.html import Item, Section
from bionic.report.vtk import write_plate_vtk

KEY = "wear"


def build(ctx: Context) -> tuple[Section, Facts]:
    inp = ctx.inputs
    headline: dict[str, object] = {}
    s = Section(
        KEY, "Wear: Archard volume and mass loss smooth vs bumped (Fig. 12), wear maps, VTK", ctx.cmd("bionic doe")
    )
    choice = inp.choice
    runs = [(case, run) for case, run in (("smooth", choice.smooth), ("bumped", choice.bumped)) if run]
    if not runs:
        s.todo.append(
            f"Not run yet: sliding runs. Produce with {ctx.cmd('bionic doe')} "
            f"(or {ctx.cmd('bionic simulate')} --plate smooth / --plate bumped)."
        )
        return s, Facts(headline)
    table = tb.wear_table(runs)
    s.items.append(Item(ctx.csv(table, "wear.csv"), "simulated wear of the runs shown"))
    duration = float(table["test_duration_h"].iloc[0])
    ctx.figure(
        fg.wear_bars_figure,
        "wear_bars.png",
        table,
        measured=tb.measured(),
        volume_label=f"Archard volume over {duration:g} h (mm³)",
    )
    s.items.insert(
        0,
        Item(
            "wear_bars.png",
            f"Fig. 12: Archard volume and mass loss over the test duration "
            f"({duration:g} h), simulated next to the paper's measurement "
            f"(3.3; bumped = the optimised plate there)",
        ),
    )
    panels: list[dict[str, Any]] = []
    for case, run in runs:
        s.items += _wear_maps(ctx, case, run, s, panels)
    if panels:
        extent = tb.union_extent([p.pop("extent") for p in panels])
        ctx.figure(
            fg.wear_maps_figure,
            "wear_map.png",
            panels,
            extent_mm=extent,
            label=f"Archard depth over {duration:g} h (µm), binned and smoothed, square-root scale",
        )
        s.items.insert(
            1,
            Item(
                "wear_map.png",
                "Plate wear seen from above, smooth and bumped on one colour scale: "
                "the per-triangle Archard depth over the test duration averaged over "
                f"{fg.WEAR_BIN_MM:g} mm bins (each triangle's volume spread over its area) and smoothed "
                f"by a Gaussian of {fg.WEAR_SMOOTH_MM:g} mm (the engine assigns each contact to one "
                "facet, which otherwise shows as the mesh's pattern); white: no wear; bump outlines "
                "grey; zoomed to the worn region + 3 mm",
            ),
        )
    s.notes.append(
        "VTK: the plate's top surface (plate.stl of the run) as triangles (legacy VTK 4.2, meshio) in "
        "metres with per-triangle "
        "CELL_DATA: archard_depth_m / archard_volume_m3 (simulated time), archard_depth_test_m "
        "(over the test duration), contact_time_s, finnie_integral_N_m, body (0 flat, k bump k-1) "
        "and body_archard_volume_m3 (the whole bump's volume on each of its triangles). Open in "
        "ParaView, colour by a cell array."
    )
    if not choice.smooth:
        s.todo.append(f"Not run yet: the smooth plate. Produce with {ctx.cmd('bionic simulate')} --plate smooth.")
    if not choice.bumped:
        s.todo.append(f"Not run yet: a bumped plate. Produce with {ctx.cmd('bionic simulate')} --plate bumped.")
    for case, run in runs:
        headline[f"{case}_archard_volume_m3"] = run.metrics.get("archard_volume_m3")
    s.status = "done" if len(runs) == 2 else "partial"
    return s, Facts(headline)


def _wear_maps(ctx: Context, case: str, run: src.SlidingRun, s: Section, panels: list[dict[str, Any]]) -> list[Item]:
    items: list[Item] = []
    plate = tb.plate_wear(run)
    if plate is None:
        s.notes.append(
            f"{case}: no {SLIDING_FILES['plate_stl']} / {SLIDING_FILES['wear_triangles_csv']} in "
            f"{run.folder.name}; no wear map"
        )
        return items
    vectors_m, wear = plate
    scale = tb.duration_scale(run.metrics)
    depth_um = wear["archard_depth_m"].to_numpy() * scale * 1e6
    extent = tb.worn_extent(wear, depth_um, vectors_m)
    panel: dict[str, Any] = {
        "title": run.plate_words(),
        "vectors_mm": vectors_m * 1e3,
        "volume": depth_um * wear["area_m2"].to_numpy() * 1e6
        if "area_m2" in wear.columns
        else depth_um * tb.triangle_areas_mm2(vectors_m * 1e3),
        "extent": extent or tb.plate_extent(vectors_m),
        "bumps": [],
    }
    panels.append(panel)
    if depth_um.size and float(depth_um.max()) > 0:
        bump_mm = float(run.metrics.get("bump_diameter_m", 0.0)) * 1e3
        s.notes.append(
            f"{case}: deepest triangle {depth_um.max() / 1e3:.3g} mm over the test duration"
            + (f" (bumps {bump_mm:.3g} mm across)" if bump_mm > 0 else "")
            + ": a per-triangle depth is the triangle's volume over its area, so it is MESH-DEPENDENT "
            "(it follows the plate's triangle sizes and the engine's one-facet-per-contact attribution); "
            "the volumes, mass losses and the binned map are not"
        )
    bodies = src.read_csv_file(run.folder / SLIDING_FILES["wear_bodies_csv"])
    cell = tb.plate_cell_data(wear, bodies, depth_um)
    frame = tb.bump_wear(bodies, scale) if run.metrics.get("bump_diameter_m", 0.0) > 0 else None
    if frame is not None:
        d_mm = float(run.metrics["bump_diameter_m"]) * 1e3
        panel["bumps"] = [(x, y, d_mm) for x, y in zip(frame["x_mm"], frame["y_mm"])]
        worn = frame[frame["archard_volume_m3"] > 0]
        box = worn if len(worn) else frame
        extent_b = (
            box["x_mm"].min() - d_mm,
            box["x_mm"].max() + d_mm,
            box["y_mm"].min() - d_mm,
            box["y_mm"].max() + d_mm,
        )
        bname = f"bump_wear_{case}.png"
        ctx.figure(
            fg.bump_map_figure,
            bname,
            frame,
            "archard_volume_test_mm3",
            label=f"Archard volume, {run.metrics.get('test_duration_h', 0):g} h (mm³)",
            diameter_mm=d_mm,
            title=f"{run.plate_words()}: wear per bump",
            extent_mm=extent_b,
        )
        items.append(
            Item(
                bname,
                f"{case}: Archard volume of each bump over the test duration (true-size "
                "discs, outlined; white: not touched)",
            )
        )
        items.append(Item(ctx.csv(frame, f"wear_bumps_{case}.csv"), f"{case}: wear per bump", inline=False))
    vtk_name = f"plate_wear_{case}.vtk"
    write_plate_vtk(ctx.staging / vtk_name, vectors_m, cell, title=f"bionic plate wear {case} {run.folder.name}")
    ctx.written(vtk_name)
    items.append(Item(vtk_name, f"{case}: the plate with per-triangle wear for ParaView"))
    items.append(Item(ctx.csv(wear, f"wear_triangles_{case}.csv"), f"{case}: wear per triangle", inline=False))
    return items


def _front(inputs: Inputs) -> tuple[front.Finding, ...]:
    return (
        *front.conclusion_finding(inputs.study, inputs.choice, inputs.wear_response),
        *front.wear_finding(inputs.choice, inputs.wear_response),
    )


SECTION = SectionSpec(
    KEY,
    "Wear (Fig. 12)",
    reads=(
        f"{SLIDING.name}/*/{SLIDING_FILES['wear_triangles_csv']}",
        f"{SLIDING.name}/*/{SLIDING_FILES['wear_bodies_csv']}",
        f"{SLIDING.name}/*/{SLIDING_FILES['plate_stl']}",
    ),
    uses=("results", "runs"),
    build=build,
    front=_front,
)
