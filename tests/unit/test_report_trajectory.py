"""Trajectory (Fig. 9a): the dump reader, the frame choice, the snapshot figure, VTK frames."""

from __future__ import annotations

from pathlib import Path

import meshio
import numpy as np
import pytest

from bionic.errors import DataError
from bionic.report import trajectory as traj

HEADER = "ITEM: ATOMS id type x y z radius c_ncont f_force_wbot[3]\n"


def _frame(step: int, rows: list[tuple]) -> str:
    body = "".join(" ".join(str(v) for v in r) + "\n" for r in rows)
    return (
        f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{len(rows)}\nITEM: BOX BOUNDS ff ff ff\n"
        f"-0.01 0.01\n-0.01 0.01\n-0.001 0.01\n{HEADER}{body}"
    )


def _dump(tmp_path: Path) -> Path:
    bump = (9, 2, 0.0, 0.0, 0.0, 0.0015, 1, 0.0)
    frames = [
        _frame(0, [(1, 1, 0.0, 0.0, 0.004, 0.001, 0, 0.0), (2, 1, 0.002, 0.0, 0.004, 0.001, 0, 0.0), bump]),
        _frame(100, [(2, 1, 0.002, 0.0, 0.001, 0.001, 0, 0.12), (1, 1, 0.0, 0.0, 0.0025, 0.001, 1, 0.0), bump]),
        _frame(200, [(1, 1, 0.0, 0.0005, 0.003, 0.001, 0, 0.0), (2, 1, 0.002, 0.0005, 0.003, 0.001, 0, 0.0), bump]),
        _frame(300, [(1, 1, 0.0, 0.001, 0.0025, 0.001, 1, 0.0), (2, 1, 0.002, 0.001, 0.003, 0.001, 0, 0.0), bump]),
    ]
    path = tmp_path / traj.TRAJECTORY_DUMP
    path.write_text("".join(frames) + "ITEM: TIMESTEP\n400\nITEM: NUMBER OF ATOMS\n3\n")  # last frame cut short
    return path


def test_reader_frames_contacts_and_order(tmp_path: Path) -> None:
    frames = traj.read_trajectory(_dump(tmp_path))
    assert [f.timestep for f in frames] == [0, 100, 200, 300]  # the cut-short frame is ignored
    assert [f.contacts for f in frames] == [0, 2, 0, 1]  # a bump contact or a flat-plate force counts
    assert list(frames[1].atoms["id"]) == [1, 2, 9]  # sorted by id within a frame
    assert len(frames[0].stalk) == 2


def test_pick_frames_starts_after_landing_and_has_contact_and_disengagement(tmp_path: Path) -> None:
    chosen = traj.pick_frames(traj.read_trajectory(_dump(tmp_path)), count=2)
    assert [f.timestep for f in chosen] == [100, 200]  # most (2) and fewest (0) after landing


def test_reader_refuses_a_dump_without_the_columns(tmp_path: Path) -> None:
    path = tmp_path / "other.dump"
    path.write_text(_frame(0, [(1, 1, 0, 0, 0, 0.001, 0, 0)]).replace("c_ncont", "c_other"))
    with pytest.raises(DataError, match="c_ncont"):
        traj.read_trajectory(path)
    path.write_text(_frame(0, [(1, 1, 0, 0, 0, 0.001, 0, 0), (1, 1, 0, 0, 0, 0.001, 0, 0)]))
    with pytest.raises(DataError, match="twice"):
        traj.read_trajectory(path)


def test_snapshot_figure_and_vtk_frames(tmp_path: Path) -> None:
    frames = traj.read_trajectory(_dump(tmp_path))
    fig = traj.snapshots_figure(frames[1:3], 1e-7, title="t")
    assert len(fig.axes) == 4  # per frame: along the axis, from the side
    assert fig.axes[1].get_title(loc="left").startswith("t = 0.01 ms: 2 of 2")
    assert len(fig.axes[0].collections) == 3  # bumps, free spheres, touching spheres
    assert [t.get_text() for t in fig.axes[0].texts] == ["(a)"]
    paths = traj.write_vtk_frames(frames[1:2], tmp_path, "trajectory_bumped")
    mesh = meshio.read(str(paths[0]))
    assert mesh.points.shape == (3, 3) and [c.type for c in mesh.cells] == ["vertex"]
    assert set(mesh.point_data) == {"radius", "type", "contacts", "in_contact", "plate_force_N"}
    np.testing.assert_array_equal(np.ravel(mesh.point_data["in_contact"]), [1.0, 1.0, 1.0])
    np.testing.assert_allclose(np.ravel(mesh.point_data["plate_force_N"]), [0.0, 0.12, 0.0])


def test_snapshots_come_from_another_run_of_the_plate_when_the_chosen_one_has_no_dump(tmp_path: Path) -> None:
    """The report's Fig. 9 run (nearest the optimum) has no dump in a study run without a
    trajectory rate; a `bionic simulate --set sliding.trajectory_rate_Hz=...` run of the same plate
    kind is drawn instead (the newest such run), and none is drawn for a kind without a dump."""
    from bionic.report.context import Inputs
    from bionic.report.sections.sliding import _snapshot_run
    from bionic.report.sources import SlidingRun
    from bionic.study import load_study

    def run(name: str, case: str, dump: bool, finished: float) -> SlidingRun:
        folder = tmp_path / name
        folder.mkdir()
        (folder / "params.json").write_text('{"hash": "h"}')  # done as read_done checks it: hashes agree
        (folder / "done.json").write_text(f'{{"hash": "h", "finished": {finished}, "outputs": {{}}}}')
        if dump:
            _dump(folder)
        return SlidingRun(folder, case, {}, {}, "simulate")

    chosen = run("confirmation", "bumped", False, 3.0)
    older, newer = run("old", "bumped", True, 1.0), run("new", "bumped", True, 2.0)
    smooth = run("smooth", "smooth", False, 1.0)
    inputs = Inputs(load_study(None, profile="quick"), runs=[chosen, older, newer, smooth])
    assert _snapshot_run(inputs, "bumped", chosen) is newer
    assert _snapshot_run(inputs, "smooth", smooth) is None
    assert _snapshot_run(inputs, "bumped", older) is older  # the chosen run's own dump first
