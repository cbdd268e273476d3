"""The plate as a VTK file with per-triangle values, for ParaView, written and read with meshio.

Legacy binary VTK 4.2 (`DATASET UNSTRUCTURED_GRID`, triangle cells, CELL_DATA scalars (m,) or
vectors (m, 3)): the format ParaView (every version since 5.0), VisIt, VTK and meshio read.
Binary float64, so a read-back gives the same values exactly (tested). The title goes into the file's header line.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from bionic.errors import DataError

#: A cell-data array name: it becomes a VTK token, so no spaces or special characters.
_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]{0,63}$")
_TITLE = re.compile(r"^[ -~]{0,200}$")


@dataclass
class PolyData:
    """Triangles with per-cell arrays: points (n, 3), triangles (m, 3) int, cell_data name -> (m,) or (m, 3)."""

    points: np.ndarray
    triangles: np.ndarray
    cell_data: dict[str, np.ndarray] = field(default_factory=dict)
    title: str = ""


def mesh_from_triangles(vectors: np.ndarray, decimals: int = 12) -> tuple[np.ndarray, np.ndarray]:
    """Shared-vertex mesh from triangle corner coordinates (m, 3, 3), e.g. numpy-stl `Mesh.vectors`.

    Corners equal after rounding to `decimals` digits become one point, so ParaView sees a
    connected surface. Returns (points (n, 3), triangles (m, 3)).
    """
    corners = np.asarray(vectors, dtype=float)
    if corners.ndim != 3 or corners.shape[1:] != (3, 3):
        raise DataError(f"triangles: expected corner coordinates of shape (m, 3, 3), got {corners.shape}")
    flat = corners.reshape(-1, 3)
    _, first, inverse = np.unique(np.round(flat, decimals), axis=0, return_index=True, return_inverse=True)
    points = flat[first]
    return points, inverse.reshape(-1, 3).astype(np.int64)


def _check(points: np.ndarray, triangles: np.ndarray, cell_data: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    if points.ndim != 2 or points.shape[1] != 3 or points.shape[0] == 0:
        raise DataError(f"VTK points: expected shape (n, 3) with n > 0, got {points.shape}")
    if triangles.ndim != 2 or triangles.shape[1] != 3 or triangles.shape[0] == 0:
        raise DataError(f"VTK triangles: expected shape (m, 3) with m > 0, got {triangles.shape}")
    if not np.isfinite(points).all():
        raise DataError("VTK points: contain NaN or inf")
    if triangles.min() < 0 or triangles.max() >= points.shape[0]:
        raise DataError(f"VTK triangles: vertex index outside 0..{points.shape[0] - 1}")
    m = triangles.shape[0]
    arrays: dict[str, np.ndarray] = {}
    for name, values in cell_data.items():
        if not isinstance(name, str) or not _NAME.match(name):
            raise DataError(f"VTK cell data name {name!r}: letters, digits and '_' only, starting with a letter")
        arr = np.asarray(values, dtype=float)
        if arr.shape not in ((m,), (m, 3)):
            raise DataError(f"VTK cell data '{name}': shape {arr.shape}, expected ({m},) or ({m}, 3) for {m} triangles")
        if not np.isfinite(arr).all():
            raise DataError(f"VTK cell data '{name}': contains NaN or inf")
        arrays[name] = arr
    return arrays


def write_vtk_polydata(
    path: Path,
    points_m: np.ndarray,
    triangles: np.ndarray,
    cell_data: Mapping[str, np.ndarray] | None = None,
    title: str = "bionic plate",
) -> Path:
    """Write triangles + per-triangle arrays (scalars (m,) or vectors (m, 3)) as legacy VTK 4.2
    (meshio), atomically (a temp file in the same folder, then renamed)."""
    import os

    import meshio

    points = np.asarray(points_m, dtype=float)
    tris = np.asarray(triangles)
    if not np.issubdtype(tris.dtype, np.integer):
        raise DataError(f"VTK triangles: vertex indices must be integers, got {tris.dtype}")
    arrays = _check(points, tris, dict(cell_data or {}))
    if not _TITLE.match(title):
        raise DataError("VTK title: printable ASCII on one line, at most 200 characters")
    mesh = meshio.Mesh(
        points, [("triangle", tris.astype(np.int64))], cell_data={name: [arr] for name, arr in arrays.items()}
    )
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        meshio.vtk.write(str(tmp), mesh, binary=True, fmt_version="4.2")
        first, _name, rest = tmp.read_bytes().split(b"\n", 2)
        tmp.write_bytes(b"\n".join([first, title.encode("ascii"), rest]))  # meshio writes its own name there
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def write_plate_vtk(
    path: Path, vectors_m: np.ndarray, cell_data: Mapping[str, np.ndarray] | None = None, title: str = "bionic plate"
) -> Path:
    """The plate from triangle corners (numpy-stl `Mesh.vectors`, metres) with per-triangle arrays."""
    points, tris = mesh_from_triangles(vectors_m)
    return write_vtk_polydata(path, points, tris, cell_data, title)


def read_vtk_polydata(path: Path) -> PolyData:
    """Read a triangle VTK file with meshio (raises DataError on anything else)."""
    import meshio

    path = Path(path)
    try:
        mesh = meshio.read(str(path), file_format="vtk")
        title = path.read_bytes()[:512].split(b"\n", 2)[1].decode("ascii", errors="replace").strip()
    except (Exception, SystemExit) as exc:  # noqa: BLE001 - meshio raises many types, some readers exit
        raise DataError(f"VTK file {path}: cannot read ({exc.__class__.__name__}: {exc})") from None
    blocks = [i for i, block in enumerate(mesh.cells) if block.type == "triangle"]
    if len(blocks) != 1 or len(mesh.cells) != 1:
        raise DataError(
            f"VTK file {path}: expected one block of triangles, got "
            f"{', '.join(b.type for b in mesh.cells) or 'no cells'}"
        )
    cell = {name: np.asarray(values[0], dtype=float) for name, values in mesh.cell_data.items()}
    cell = {name: (arr[:, 0] if arr.ndim == 2 and arr.shape[1] == 1 else arr) for name, arr in cell.items()}
    return PolyData(np.asarray(mesh.points, dtype=float), np.asarray(mesh.cells[0].data, dtype=np.int64), cell, title)
