"""A sliding variant that lives outside the package: the sliding run plus inert marker spheres.
It is the whole cost of a new sliding variant - this module (hooks of `SlidingKind`) and its
template (kind_templates/sliding_markers.lmp.j2, extending the package's sliding deck); no
package module changes."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import ClassVar

from bionic.geometry.stalk_data import ExtraAtom
from bionic.kinds.sliding import FILES, Addition, AtomType, SlidingKind, SlidingSetup
from bionic.study import Study

MARKER_TYPE, MARKER_MOL = 5, 4
MARKER_DIAMETER_M = 1.0e-3


class SlidingMarkers(SlidingKind):
    """Two frictionless marker spheres at the plate's corners (type 5), nothing else changed."""

    name = "sliding_markers"
    template = "sliding_markers.lmp.j2"
    template_dir = str(Path(__file__).parent / "kind_templates")
    files: ClassVar[Mapping[str, str]] = {**FILES, "markers": "markers.dump"}

    def check(self, study: Study) -> None:
        if study.plate.representation != "spheres":
            raise ValueError("the markers variant needs fixed-sphere bumps")

    def extra_types(self, setup: SlidingSetup) -> tuple[AtomType, ...]:
        steel = setup.study.materials
        return (
            AtomType(
                steel.steel_youngs_modulus_Pa,
                steel.steel_poisson_ratio,
                restitution=(0.5,) * 5,
                friction=(0.0,) * 5,
                rolling_friction=(0.0,) * 5,
                cohesion_J_per_m3=(0.0,) * 5,
                k_finnie=(1.0,) * 5,
            ),
        )

    def extra_atoms(self, setup: SlidingSetup) -> tuple[ExtraAtom, ...]:
        x, y = setup.plate.length_m / 2 - MARKER_DIAMETER_M, setup.plate.width_m / 2 - MARKER_DIAMETER_M
        rho = setup.study.materials.steel_density_kg_per_m3
        return tuple(
            ExtraAtom(MARKER_TYPE, MARKER_MOL, (sx * x, sy * y, MARKER_DIAMETER_M), MARKER_DIAMETER_M, rho)
            for sx, sy in ((-1, -1), (1, 1))
        )

    def additions(self, setup: SlidingSetup) -> Addition:
        return Addition(setup={"run_kind": self.name, "n_markers": 2}, outputs=(self.files["markers"],))
