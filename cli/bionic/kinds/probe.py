"""The probe kind: a few spheres settling on a plate under gravity.  A tiny real engine run that
proves the engine works end to end (`bionic doctor`) and exercises every failure path of the
engine layer in tests; its metric is a force balance (the wall carries the spheres' weight)."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from bionic.engine.run import PARAMS, RunSpec
from bionic.kinds.base import Parsed, RunKind

if TYPE_CHECKING:  # pragma: no cover
    from bionic.study import Study

GRAVITY = 9.81
#: the last fraction of the samples taken as settled
SETTLED_FRACTION = 0.2


class ProbeKind(RunKind):
    name = "probe"
    template = "probe.lmp.j2"
    files = {"force": "force.txt", "print": "print.txt", "mesh": "plate.stl"}

    def spec(self, study: Study | None = None, seed: int = 0) -> RunSpec:
        """The default probe; `seed` shifts the spheres (distinct runs for batches)."""
        return probe_spec(seed_offset=seed * 1e-4)

    def parse(self, folder: Path) -> Parsed:
        from bionic.outputs import read_table_file

        params = json.loads((Path(folder) / PARAMS).read_text(encoding="utf-8"))["params"]
        table = read_table_file(Path(folder) / self.files["force"])
        mass = len(params["positions"]) * params["density"] * math.pi / 6 * params["diameter"] ** 3
        # c_fz is the sum of forces on the atoms: gravity + wall; settled -> the wall force = weight
        tail = table.iloc[int((1 - SETTLED_FRACTION) * len(table)) :, 1]
        if tail.empty:
            raise ValueError(f"{self.files['force']}: no samples")
        weight = mass * GRAVITY
        return Parsed({"weight_N": weight, "wall_force_N": float(tail.mean()) + weight})


KIND = ProbeKind()


def probe_spec(
    spheres: int = 3,
    steps: int = 8000,
    diameter_m: float = 0.002,
    density: float = 1000.0,
    seed_offset: float = 0.0,
    wall_model: str = "hertz",
    mesh_stl: str | None = None,
    mesh_triangles: int | None = None,
    extra_outputs: tuple[str, ...] = (),
) -> RunSpec:
    """Spec of the probe deck; `seed_offset` shifts the spheres (distinct runs for batches).

    `mesh_stl` (STL text) puts the spheres on a mesh plate instead of a primitive plane; the
    other options exist so tests can provoke each failure path of the engine layer with the
    real binary (a bad style, a truncated mesh, a missing output)."""
    files = KIND.files
    spacing = 1.5 * diameter_m
    positions = [(i - (spheres - 1) / 2) * spacing + seed_offset for i in range(spheres)]
    params: dict[str, Any] = {
        "half_box": spheres * spacing + 0.005,
        "box_height": 0.02,
        "skin": diameter_m / 2,
        "youngs_modulus": 5.0e6,
        "poisson": 0.3,
        "restitution": 0.3,
        "friction": 0.5,
        "timestep": 1.0e-5,
        "positions": positions,
        "drop_height": diameter_m,
        "diameter": diameter_m,
        "density": density,
        "steps": int(steps),
        "thermo_every": max(1, steps // 10),
        "sample_every": max(1, steps // 100),
        "wall_model": wall_model,
        "mesh_file": files["mesh"] if mesh_stl is not None else None,
    }
    inputs = {files["mesh"]: mesh_stl} if mesh_stl is not None else {}
    triangles = {"plate": mesh_triangles} if mesh_stl is not None and mesh_triangles is not None else {}
    return KIND.run_spec(
        params, inputs, outputs=(files["force"], files["print"], *extra_outputs), mesh_triangles=triangles
    )


def square_plate_stl(half_width_m: float, z_m: float = 0.0) -> str:
    """ASCII STL of a flat square plate made of two triangles."""
    h = half_width_m
    corners = [(-h, -h), (h, -h), (h, h), (-h, h)]
    facets = [(corners[0], corners[1], corners[2]), (corners[0], corners[2], corners[3])]
    lines = ["solid plate"]
    for tri in facets:
        lines += ["facet normal 0 0 1", " outer loop"]
        lines += [f"  vertex {x!r} {y!r} {z_m!r}" for x, y in tri]
        lines += [" endloop", "endfacet"]
    lines.append("endsolid plate")
    return "\n".join(lines) + "\n"


@dataclass
class ProbeResult:
    folder: Path
    weight_N: float
    wall_force_N: float


def read_probe(folder: Path, spec: Any = None) -> ProbeResult:
    """Settled spheres: the wall carries their weight (force balance).  Parses the outputs
    directly (a probe folder may be checked before or without done.json)."""
    metrics = KIND.parse(Path(folder)).metrics
    return ProbeResult(Path(folder), metrics["weight_N"], metrics["wall_force_N"])
