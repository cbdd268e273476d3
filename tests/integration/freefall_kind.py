"""A run kind that lives outside the package: one sphere in free fall.  It is the whole cost of
a new kind - this module and its template (kind_templates/freefall.lmp.j2); the test registers it
and the package's Runner, registry and post-condition checks handle the rest."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bionic.engine.run import RunSpec
from bionic.kinds.base import Parsed, RunKind

GRAVITY = 9.81
MM = 1.0e-3


class FreeFall(RunKind):
    name = "freefall"
    template = "freefall.lmp.j2"
    template_dir = str(Path(__file__).parent / "kind_templates")
    files = {"trajectory": "trajectory.txt"}

    def spec(self, study, seed: int = 0) -> RunSpec:
        """The study's stalk sphere dropped from 10 mm (+ 0.1 mm per seed)."""
        diameter = study.stalk.sphere_diameter_mm * MM
        steps = 2000
        params = {
            "box_height_m": 0.02,
            "skin_m": diameter / 2,
            "timestep_s": 1.0e-5,
            "gravity_m_per_s2": GRAVITY,
            "drop_height_m": 0.01 + seed * 1.0e-4,
            "diameter_m": diameter,
            "steps": steps,
            "sample_every": 100,
        }
        return self.run_spec(params, outputs=(self.files["trajectory"],))

    def parse(self, folder: Path) -> Parsed:
        import json

        params = json.loads((Path(folder) / "params.json").read_text())["params"]
        data = np.loadtxt(Path(folder) / self.files["trajectory"], comments="#", ndmin=2)
        if data.shape[0] < 3 or data.shape[1] != 3:
            raise ValueError(f"{self.files['trajectory']}: expected rows of step z vz")
        t = data[:, 0] * params["timestep_s"]
        slope = np.polyfit(t, data[:, 2], 1)[0]
        fallen = params["drop_height_m"] - data[-1, 1]
        return Parsed({"gravity_fit_m_per_s2": float(-slope), "fallen_m": float(fallen), "time_s": float(t[-1])})
