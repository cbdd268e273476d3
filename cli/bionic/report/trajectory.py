"""The sliding run's trajectory (paper Fig. 9a): read the engine's dump, pick snapshot frames,
draw them (matplotlib, no GUI) and write them as VTK for ParaView.

The deck writes `trajectory.dump` (LAMMPS/LIGGGHTS `dump custom` text, which OVITO opens as is)
when `sliding.trajectory_rate_Hz` > 0: every atom (stalk spheres type 1, bump spheres type 2)
with id, type, x, y, z [m], radius [m], the number of sphere-sphere contacts (`c_ncont`: a stalk
sphere touching a bump) and the flat plate's normal force on it (`f_force_wbot[3]` [N]). A stalk
sphere is *in contact with the plate* if either is non-zero. The parser is
`bionic.outputs.read_dump_custom` (tested on fixtures, blocks cut short ignored).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from bionic.errors import DataError
from bionic.outputs import read_dump_custom
from bionic.report.printsize import new_figure, printable

TRAJECTORY_DUMP = "trajectory.dump"
STALK_TYPE, BUMP_TYPE = 1, 2
#: columns the deck writes (dump custom header names)
COLUMNS = ("id", "type", "x", "y", "z", "radius", "c_ncont", "f_force_wbot[3]")


@dataclass
class Frame:
    """One snapshot: its time step and its atoms (columns of COLUMNS, plus in_contact)."""

    timestep: int
    atoms: pd.DataFrame

    @property
    def stalk(self) -> pd.DataFrame:
        return self.atoms[self.atoms["type"] == STALK_TYPE]

    @property
    def contacts(self) -> int:
        """Stalk spheres touching the plate (flat part or a bump)."""
        return int(self.stalk["in_contact"].sum())


def read_trajectory(path: Path) -> list[Frame]:
    """The frames of a trajectory dump, in time order; DataError if a column is missing or an
    atom id repeats within a frame."""
    table = read_dump_custom(path)
    missing = [c for c in COLUMNS if c not in table.columns]
    if missing:
        raise DataError(f"{path}: column '{missing[0]}' missing (have: {', '.join(table.columns)})")
    table["in_contact"] = (table["c_ncont"] > 0) | (table["f_force_wbot[3]"] != 0.0)
    frames = []
    for step, atoms in table.groupby("timestep", sort=True):
        if atoms["id"].duplicated().any():
            raise DataError(f"{path}: time step {int(step)}: an atom id appears twice")
        frames.append(Frame(int(step), atoms.sort_values("id").reset_index(drop=True)))
    return frames


def pick_frames(frames: Sequence[Frame], count: int = 4) -> list[Frame]:
    """Snapshots for the figure: from the first frame with a contact on (the stalk has landed),
    the frames with the most and the fewest stalk spheres in contact (contact and
    disengagement, as the paper's Fig. 9a) and the rest evenly in time."""
    landed = next((i for i, f in enumerate(frames) if f.contacts > 0), None)
    if landed is None:
        return list(frames[:: max(1, len(frames) // count)][:count])
    frames = frames[landed:]  # before the stalk lands (settling from above) nothing is in contact
    chosen = {
        max(range(len(frames)), key=lambda i: frames[i].contacts),
        min(range(len(frames)), key=lambda i: frames[i].contacts),
    }
    for i in np.linspace(0, len(frames) - 1, count).round().astype(int):
        if len(chosen) >= count:
            break
        chosen.add(int(i))
    return [frames[i] for i in sorted(chosen)]


def _circles(ax, frame_atoms: pd.DataFrame, u: str, v: str, **style) -> None:
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle

    ax.add_collection(
        PatchCollection(
            [
                Circle((a * 1e3, b * 1e3), r * 1e3)
                for a, b, r in zip(frame_atoms[u], frame_atoms[v], frame_atoms["radius"])
            ],
            **style,
        )
    )


@printable
def snapshots_figure(frames: Sequence[Frame], timestep_s: float, title: str = "") -> Figure:
    """One row per frame: (left) seen along the stalk's axis (y-z: the stalk slides along y over
    the bump rows), (right) seen from the side (x-z: which stalk spheres sit on which bumps).
    Bump spheres grey, stalk spheres blue, those touching the plate vermilion; z from the plate
    (z = 0) up. Rows lettered (a), (b) ..."""
    from bionic.report.figures import OKABE_ITO, panel_letters

    if not frames:
        raise DataError("trajectory snapshots: no frames")
    n = len(frames)
    fig = new_figure("double", 1.5 * n + 0.6)
    axes = fig.subplots(n, 2, squeeze=False, width_ratios=[1.0, 3.2])
    stalk_all = pd.concat([f.stalk for f in frames])
    r_max = float(stalk_all["radius"].max())
    y0, y1 = float(stalk_all["y"].min()) - 3 * r_max, float(stalk_all["y"].max()) + 3 * r_max
    x0, x1 = float(stalk_all["x"].min()) - 2 * r_max, float(stalk_all["x"].max()) + 2 * r_max
    zmax = float(stalk_all["z"].max() + r_max)
    for (end_ax, side_ax), frame in zip(axes, frames):
        atoms, stalk = frame.atoms, frame.stalk
        bumps = atoms[atoms["type"] == BUMP_TYPE]
        near = bumps[(bumps["y"] + bumps["radius"] > y0) & (bumps["y"] - bumps["radius"] < y1)]
        # the side view shows the bump row under the stalk: bumps whose cap reaches the stalk's y band
        under = bumps[(bumps["y"] - stalk["y"].mean()).abs() < bumps["radius"] + r_max]
        for ax, (u, v), shown in ((end_ax, ("y", "z"), near), (side_ax, ("x", "z"), under)):
            _circles(ax, shown, u, v, facecolor="0.82", edgecolor="0.45", lw=0.5)
            _circles(ax, stalk[~stalk["in_contact"]], u, v, facecolor=OKABE_ITO[0], edgecolor="none", alpha=0.55)
            _circles(ax, stalk[stalk["in_contact"]], u, v, facecolor=OKABE_ITO[1], edgecolor="none", alpha=0.9)
            ax.axhline(0.0, color="k", lw=1.0)
            ax.set_ylim(-0.5, zmax * 1e3 + 0.5)
            ax.set_aspect("equal")
            ax.set_ylabel("z (mm)")
        end_ax.set_xlim(y0 * 1e3, y1 * 1e3)
        side_ax.set_xlim(x0 * 1e3, x1 * 1e3)
        side_ax.set_title(
            f"t = {frame.timestep * timestep_s * 1e3:.2f} ms: {frame.contacts} of {len(stalk)} "
            "stalk spheres touch the plate",
            loc="left",
        )
    axes[-1, 0].set_xlabel("y (mm): sliding direction")
    axes[-1, 1].set_xlabel("x (mm): along the stalk")
    panel_letters(axes[:, 0])
    if title:
        fig.suptitle(title)
    return fig


def write_vtk_frames(frames: Sequence[Frame], folder: Path, stem: str) -> list[Path]:
    """Each frame as a VTK point cloud (meshio, legacy binary; points in m, point data radius,
    type, contacts, in_contact, plate_force_N) for ParaView (Glyph filter, scale by radius)."""
    import meshio

    written = []
    for frame in frames:
        atoms = frame.atoms
        points = atoms[["x", "y", "z"]].to_numpy(dtype=float)
        cells = [("vertex", np.arange(len(points), dtype=np.int64).reshape(-1, 1))]
        data = {
            "radius": atoms["radius"].to_numpy(float),
            "type": atoms["type"].to_numpy(float),
            "contacts": atoms["c_ncont"].to_numpy(float),
            "in_contact": atoms["in_contact"].to_numpy(float),
            "plate_force_N": atoms["f_force_wbot[3]"].to_numpy(float),
        }
        path = Path(folder) / f"{stem}_{frame.timestep:09d}.vtk"
        meshio.vtk.write(str(path), meshio.Mesh(points, cells, point_data=data), binary=True, fmt_version="4.2")
        written.append(path)
    return written
