"""The wear_press kind: one stalk sphere pressed at constant (quasi-static) speed onto one bump
cap, unworn or worn flat (`geometry.plate.worn_cap`), as a mesh or as a fixed sphere.  Its
metrics compare the engine's force against indentation with Hertz (docs/wear-evolving.md):

* on a worn cap's plateau the exact contact is a sphere on a plane: F = 4/3 E* sqrt(r) d^1.5
  (r the stalk sphere's radius), valid while the contact radius sqrt(r d) stays inside the plateau;
* on an unworn cap, a sphere on a sphere: R* = r R / (r + R) (what the fixed-sphere bumps give,
  and what the mesh path misses: a facet is a plane to the engine, docs/sliding.md).

Indentation d = the sphere's travel below first contact (known from the geometry: the sphere's
bottom at the cap top).  Not part of a study: a measurement kind (bench, integration test)."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Literal

import numpy as np

from bionic.engine.run import PARAMS, RunSpec
from bionic.geometry import hertz
from bionic.geometry.cap import plateau_radius_m
from bionic.geometry.plate import PlateMesh, stl_bytes, worn_cap
from bionic.kinds.base import Parsed, RunKind

if TYPE_CHECKING:  # pragma: no cover
    from bionic.study import Study

#: samples below this fraction of the peak force are left out of the fit (first-contact noise)
FIT_FROM_FRACTION = 0.05


@dataclass(frozen=True)
class CapPress:
    """One press: the bump (radius R, flattening f, height left h), its representation, the stalk
    sphere (diameter, moduli: index 0 stalk, 1 steel), where it presses (x offset from the bump's
    axis) and how deep."""

    bump_radius_m: float
    height_left_m: float
    representation: Literal["mesh", "spheres"]
    sphere_diameter_m: float
    youngs_Pa: tuple[float, float]
    poisson: tuple[float, float]
    offset_m: float = 0.0
    depth_m: float = 20e-6
    flattening_m: float = 0.0
    segments: int = 16
    chord_tolerance_m: float = 10e-6
    speed_m_per_s: float = 2e-3
    timestep_s: float = 1e-6
    density_kg_per_m3: float = 1000.0

    @classmethod
    def of(
        cls,
        study: Study,
        height_left_m: float,
        representation: Literal["mesh", "spheres"],
        offset_m: float = 0.0,
        depth_m: float = 20e-6,
    ) -> CapPress:
        """A press with the study's bump, stalk sphere and materials."""
        m, pl = study.materials, study.plate
        return cls(
            bump_radius_m=pl.bump_diameter_mm * 0.5e-3,
            height_left_m=height_left_m,
            representation=representation,
            sphere_diameter_m=study.stalk.sphere_diameter_mm * 1e-3,
            youngs_Pa=(m.stalk_youngs_modulus_Pa, m.steel_youngs_modulus_Pa),
            poisson=(m.stalk_poisson_ratio, m.steel_poisson_ratio),
            flattening_m=pl.bump_flattening_mm * 1e-3,
            offset_m=offset_m,
            depth_m=depth_m,
        )

    @property
    def full_height_m(self) -> float:
        return self.bump_radius_m - self.flattening_m

    @property
    def worn(self) -> bool:
        return self.height_left_m < self.full_height_m

    def surface_z_m(self) -> float:
        """Height of the cap's surface under the sphere's axis (plateau or sphere)."""
        r_p = plateau_radius_m(self.bump_radius_m, self.flattening_m, self.height_left_m) if self.worn else 0.0
        if abs(self.offset_m) <= r_p:
            return self.height_left_m
        return math.sqrt(max(self.bump_radius_m**2 - self.offset_m**2, 0.0)) - self.flattening_m

    def first_contact_z_m(self) -> float:
        """Sphere-centre height at first contact: on the plateau its bottom touches the plane; on
        the spherical part the two spheres touch (|centre - bump centre| = r + R)."""
        r, R = self.sphere_diameter_m / 2, self.bump_radius_m
        r_p = plateau_radius_m(R, self.flattening_m, self.height_left_m) if self.worn else 0.0
        if self.worn and abs(self.offset_m) <= r_p:
            return self.height_left_m + r
        return math.sqrt(max((r + R) ** 2 - self.offset_m**2, 0.0)) - self.flattening_m

    def hertz_force_N(self, depth_m: np.ndarray) -> np.ndarray:
        """The analytic force at indentation d: sphere on plane (plateau) or on sphere (rim, unworn).
        On the sphere the indentation along z is converted to the overlap along the centre line."""
        r, R = self.sphere_diameter_m / 2, self.bump_radius_m
        E = hertz.effective_modulus_Pa(self.youngs_Pa[0], self.poisson[0], self.youngs_Pa[1], self.poisson[1])
        d = np.clip(np.asarray(depth_m, float), 0.0, None)
        r_p = plateau_radius_m(R, self.flattening_m, self.height_left_m) if self.worn else 0.0
        if self.worn and abs(self.offset_m) <= r_p:
            return 4.0 / 3.0 * E * math.sqrt(r) * d**1.5
        z0 = self.first_contact_z_m() + self.flattening_m
        dist = np.sqrt(self.offset_m**2 + (z0 - d) ** 2)
        overlap = np.clip(r + R - dist, 0.0, None)
        normal_z = (z0 - d) / dist
        return 4.0 / 3.0 * E * math.sqrt(r * R / (r + R)) * overlap**1.5 * normal_z

    def cap_mesh(self) -> PlateMesh:
        """The cap alone (no flat plate: the sphere never reaches it)."""
        from bionic.geometry.plate import CapTessellation

        tess = CapTessellation(self.chord_tolerance_m)
        tris, _ = worn_cap(self.bump_radius_m, self.flattening_m, self.height_left_m, self.segments, tess)
        tris = np.array(tris)
        return PlateMesh(tris, np.ones(len(tris), dtype=int), closed=False)


class CapPressKind(RunKind):
    name = "wear_press"
    template = "wear_press.lmp.j2"
    files = {"press": "press.txt", "cap_stl": "cap.stl"}
    version = 1

    def spec(self, study: Study | None = None, seed: int = 0) -> RunSpec:
        """A worn cap of the study's bump (0.25 mm worn off) pressed at its centre."""
        from bionic.study import load_study

        chosen = study or load_study(None)
        return press_spec(CapPress.of(chosen, chosen.plate.bump_diameter_mm * 0.5e-3 - 0.25e-3, "mesh"))

    def parse(self, folder: Path) -> Parsed:
        data = np.loadtxt(Path(folder) / self.files["press"], comments="#", ndmin=2)
        if data.shape[0] < 10 or data.shape[1] != 3:
            raise ValueError(f"{self.files['press']}: expected rows of step z fz")
        p = json.loads((Path(folder) / PARAMS).read_text(encoding="utf-8"))["params"]
        press = CapPress(**p["press"])
        depth = press.first_contact_z_m() - data[:, 1]
        force = data[:, 2]
        analytic = press.hertz_force_N(depth)
        loaded = (force > FIT_FROM_FRACTION * force.max()) & (depth > 0)
        if not loaded.any():
            raise ValueError(f"{self.files['press']}: the sphere never touched the cap")
        ratio = force[loaded] / analytic[loaded]
        # the indentation at which the measured force reaches the analytic one's value at full depth
        return Parsed(
            {
                "force_max_N": float(force.max()),
                "analytic_force_max_N": float(analytic[loaded][-1]),
                "force_ratio_at_max": float(force[loaded][-1] / analytic[loaded][-1]),
                "force_ratio_mean": float(ratio.mean()),
                "force_ratio_min": float(ratio.min()),
                "force_ratio_max": float(ratio.max()),
                "samples": float(loaded.sum()),
            }
        )


KIND = CapPressKind()


def press_spec(press: CapPress) -> RunSpec:
    """The run of one press: the sphere starts 2 um above first contact and travels depth + 2 um."""
    r = press.sphere_diameter_m / 2
    z0 = press.first_contact_z_m() + 2e-6
    travel = press.depth_m + 2e-6
    steps = int(math.ceil(travel / press.speed_m_per_s / press.timestep_s))
    params = {
        "press": {k: (list(v) if isinstance(v, tuple) else v) for k, v in press.__dict__.items()},
        "half_box_m": press.bump_radius_m + abs(press.offset_m) + 4 * r,
        "box_bottom_m": -press.bump_radius_m - 2 * r,
        "box_top_m": z0 + 4 * r,
        "skin_m": r,
        "youngs_Pa": list(press.youngs_Pa),
        "poisson": list(press.poisson),
        "restitution": 0.5,
        "friction": 0.0,  # the normal law only (friction on an inclined facet adds to fz)
        "timestep_s": press.timestep_s,
        "start_m": [press.offset_m, 0.0, z0],
        "sphere_diameter_m": press.sphere_diameter_m,
        "density_kg_per_m3": press.density_kg_per_m3,
        "bump_diameter_m": 2 * press.bump_radius_m,
        "flattening_m": press.flattening_m,
        "speed_m_per_s": press.speed_m_per_s,
        "mesh": press.representation == "mesh",
        "steps": steps,
        "thermo_every": max(1, steps // 10),
        "sample_every": max(1, steps // 200),
    }
    files = KIND.files
    if press.representation == "mesh":
        mesh = press.cap_mesh()
        return KIND.run_spec(
            params,
            {files["cap_stl"]: stl_bytes(mesh, "bionic_cap")},
            outputs=(files["press"],),
            mesh_triangles={"cap": mesh.n_triangles},
        )
    return KIND.run_spec(params, outputs=(files["press"],))
