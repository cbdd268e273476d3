"""VTK plate output (meshio): every array read back by meshio itself and by VTK when installed,
exact read-back, shared vertices, bad input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from stl import mesh as stl_mesh

from bionic.errors import DataError
from bionic.report.vtk import mesh_from_triangles, read_vtk_polydata, write_plate_vtk, write_vtk_polydata

# a 2 x 1 mm plate strip made of 4 triangles (3 x 2 grid of points), coordinates in metres
POINTS = np.array([[x, y, 0.0] for y in (0.0, 1e-3) for x in (0.0, 1e-3, 2e-3)])
TRIS = np.array([[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4]])
WEAR = np.array([1.5e-7, 0.0, 2.0 / 3.0 * 1e-6, 1e-9])
FORCE = np.array([[0.0, 0.0, 0.25], [0.1, 0.0, 0.2], [0.0, -0.1, 1.0 / 3.0], [0.0, 0.0, 0.0]])


def test_header_and_meshio_reads_every_array(tmp_path: Path) -> None:
    import meshio

    path = write_vtk_polydata(
        tmp_path / "plate.vtk", POINTS, TRIS, {"wear_depth_m": WEAR, "normal_force_N": FORCE}, title="plate D3 S1"
    )
    head = path.read_bytes().split(b"\n")[:4]
    assert head == [b"# vtk DataFile Version 4.2", b"plate D3 S1", b"BINARY", b"DATASET UNSTRUCTURED_GRID"]
    mesh = meshio.read(str(path))  # the library on its own, by the file's extension
    assert [block.type for block in mesh.cells] == ["triangle"]
    np.testing.assert_array_equal(mesh.points, POINTS)
    np.testing.assert_array_equal(mesh.cells[0].data, TRIS)
    assert set(mesh.cell_data) == {"wear_depth_m", "normal_force_N"}
    np.testing.assert_array_equal(np.ravel(mesh.cell_data["wear_depth_m"][0]), WEAR)
    np.testing.assert_array_equal(mesh.cell_data["normal_force_N"][0], FORCE)


def test_read_back_is_exact(tmp_path: Path) -> None:
    path = write_vtk_polydata(
        tmp_path / "plate.vtk", POINTS, TRIS, {"wear_depth_m": WEAR, "normal_force_N": FORCE}, title="plate D3 S1"
    )
    data = read_vtk_polydata(path)
    assert data.title == "plate D3 S1"
    np.testing.assert_array_equal(data.points, POINTS)
    np.testing.assert_array_equal(data.triangles, TRIS)
    np.testing.assert_array_equal(data.cell_data["wear_depth_m"], WEAR)  # binary float64: exact
    np.testing.assert_array_equal(data.cell_data["normal_force_N"], FORCE)


def test_vtk_library_reads_every_array(tmp_path: Path) -> None:
    """ParaView's own reader (VTK's legacy unstructured-grid reader) sees every array."""
    vtk = pytest.importorskip("vtk")
    from vtk.util.numpy_support import vtk_to_numpy  # type: ignore[import-not-found]

    path = write_vtk_polydata(tmp_path / "plate.vtk", POINTS, TRIS, {"wear_depth_m": WEAR, "normal_force_N": FORCE})
    reader = vtk.vtkUnstructuredGridReader()
    reader.SetFileName(str(path))
    reader.Update()
    out = reader.GetOutput()
    assert out.GetNumberOfPoints() == 6 and out.GetNumberOfCells() == 4
    np.testing.assert_array_equal(vtk_to_numpy(out.GetPoints().GetData()), POINTS)
    np.testing.assert_array_equal(vtk_to_numpy(out.GetCellData().GetArray("wear_depth_m")), WEAR)
    np.testing.assert_array_equal(vtk_to_numpy(out.GetCellData().GetArray("normal_force_N")), FORCE)


def test_stl_vectors_become_a_connected_mesh(tmp_path: Path) -> None:
    plate = stl_mesh.Mesh(np.zeros(len(TRIS), dtype=stl_mesh.Mesh.dtype))
    plate.vectors[:] = POINTS[TRIS]
    points, tris = mesh_from_triangles(plate.vectors)
    assert points.shape == (6, 3) and tris.shape == (4, 3)  # 12 corners -> 6 shared points
    np.testing.assert_allclose(points[tris], POINTS[TRIS].astype(np.float32), rtol=0, atol=1e-12)
    data = read_vtk_polydata(write_plate_vtk(tmp_path / "p.vtk", plate.vectors, {"wear_depth_m": WEAR}))
    assert data.triangles.shape == (4, 3) and data.cell_data["wear_depth_m"].shape == (4,)


@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"cell_data": {"wear_depth_m": WEAR[:3]}}, ["wear_depth_m", "(3,)", "4 triangles"]),
        ({"cell_data": {"wear depth": WEAR}}, ["wear depth"]),
        ({"cell_data": {"wear_depth_m": np.array([np.nan, 0, 0, 0])}}, ["wear_depth_m", "NaN"]),
        ({"triangles": np.array([[0, 1, 9]])}, ["vertex index"]),
        ({"triangles": TRIS.astype(float)}, ["integers"]),
        ({"title": "two\nlines"}, ["title"]),
    ],
)
def test_bad_input(tmp_path: Path, kwargs: dict, words: list[str]) -> None:
    args = {"points_m": POINTS, "triangles": TRIS, "cell_data": None, **kwargs}
    with pytest.raises(DataError) as info:
        write_vtk_polydata(tmp_path / "bad.vtk", **args)
    for word in words:
        assert word in str(info.value)
    assert not (tmp_path / "bad.vtk").exists()


def test_reader_refuses_other_files(tmp_path: Path) -> None:
    other = tmp_path / "x.vtk"
    other.write_text("# vtk DataFile Version 3.0\nx\nBINARY\nDATASET POLYDATA\n")
    with pytest.raises(DataError, match="cannot read"):
        read_vtk_polydata(other)
