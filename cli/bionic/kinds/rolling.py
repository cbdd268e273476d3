"""The rolling kind: a free stalk on an inclined steel plane (tilted gravity), either representation.

The plane is the wall z = 0 and gravity is tilted by ``incline_deg`` about the stalk's axis (x),
so the stalk runs down +y.  A rigid cylinder of contact radius r and axial moment of inertia I
rolls without slip at ``a = g sin(th) / (1 + I / (m r^2))`` when the friction coefficient is at
least ``tan(th) / (1 + m r^2 / I)`` and slides at ``a = g (sin(th) - mu cos(th))`` below it.  The
deck records the stalk's centre of mass and the mean spin of its contact spheres; the parser
fits the acceleration after the settling contact and compares it with the law the friction
selects (docs/round-stalk.md).
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from bionic.engine.run import RunSpec
from bionic.errors import StudyError
from bionic.geometry.stalk import StalkModel, build_stalk, timestep_for
from bionic.geometry.stalk_data import rigid_body_file, stalk_data_file
from bionic.kinds.base import Parsed, RunKind
from bionic.study import Study
from bionic.study.limits import check_count
from bionic.units import MM

GRAVITY_M_PER_S2 = 9.81
FILES = {"data": "stalk.data", "bodies": "rigid_bodies.txt", "geometry": "geometry.json", "output": "rolling.txt"}
STALK_TYPE, STEEL_TYPE, ANCHOR_TYPE = 1, 2, 3
STALK_MOL = 1


@dataclass(frozen=True)
class RollingSetup:
    """The incline test (not a study section yet: the engine test and docs/round-stalk.md set it)."""

    incline_deg: float = 10.0
    friction: float = 0.5
    stalk_length_mm: float = 20.0
    duration_s: float = 0.03
    #: the acceleration is fitted on t > settle_fraction * duration (after the first contact settles)
    settle_fraction: float = 0.3
    samples: int = 300

    def __post_init__(self) -> None:
        if not 0 < self.incline_deg < 60:
            raise StudyError(f"rolling incline_deg = {self.incline_deg}: must be in (0, 60)")
        if not self.friction >= 0:
            raise StudyError(f"rolling friction = {self.friction}: must be >= 0")
        if not (self.stalk_length_mm > 0 and self.duration_s > 0 and 0 <= self.settle_fraction < 0.9):
            raise StudyError("rolling: stalk_length_mm and duration_s must be positive, settle_fraction in [0, 0.9)")


def rolling_inertia(model: StalkModel) -> tuple[float, float, float]:
    """(mass, axial moment of inertia about the stalk's axis, contact radius) of the stalk as a
    rigid body: the slices' exact values, or for the truss its spheres' (each sphere's own 2/5 m
    r^2 included) with the outer radius as contact radius."""
    if model.rigid is not None:
        n = model.n_slices
        return model.rigid.slice_mass_kg * n, model.rigid.axial_inertia_kg_m2 * n, model.rigid.contact_radius_m
    m = model.masses_kg()
    e = np.asarray(model.axis_direction)
    rel = model.positions_m - np.asarray(model.axis_origin_m)
    radial2 = np.sum(rel**2, axis=1) - (rel @ e) ** 2
    inertia = float(np.sum(m * (radial2 + 0.1 * model.diameters_m**2)))
    outer = float(np.max(np.sqrt(radial2) + model.diameters_m / 2))
    return float(m.sum()), inertia, outer


def rolling_laws(incline_deg: float, friction: float, inertia_ratio: float) -> dict[str, float | str]:
    """The rigid-cylinder answer: rolling and sliding accelerations, the critical friction and
    which regime the friction selects (inertia_ratio = I / (m r^2))."""
    th = math.radians(incline_deg)
    roll = GRAVITY_M_PER_S2 * math.sin(th) / (1 + inertia_ratio)
    slide = GRAVITY_M_PER_S2 * (math.sin(th) - friction * math.cos(th))
    mu_crit = math.tan(th) / (1 + 1 / inertia_ratio)
    regime = "rolling" if friction >= mu_crit else "sliding"
    return {
        "rolling_m_per_s2": roll,
        "sliding_m_per_s2": slide,
        "critical_friction": mu_crit,
        "regime": regime,
        "expected_m_per_s2": roll if regime == "rolling" else slide,
    }


def rolling_spec(study: Study, seed: int = 0, setup: RollingSetup | None = None) -> RunSpec:
    """The RunSpec of one incline run (seed: the stalk's placement along its axis, as elsewhere)."""
    setup = setup or RollingSetup()
    st = study.stalk
    model = build_stalk(st, setup.stalk_length_mm * MM).placed(seed)
    model = model.translated((0.0, 0.0, -model.lowest_point_m()))
    rigid = model.rigid is not None
    mass, inertia, radius = rolling_inertia(model)
    laws = rolling_laws(setup.incline_deg, setup.friction, inertia / (mass * radius**2))
    dt = timestep_for(model, study.engine.timestep_safety, study.engine.timestep_s)
    check_count(
        "rolling steps",
        setup.duration_s / dt,
        study.engine.limits.max_steps,
        "engine.limits.max_steps",
        f"a timestep of {dt:.3g} s over {setup.duration_s:g} s",
    )
    steps = int(math.ceil(setup.duration_s / dt))
    sample_every = max(1, steps // setup.samples)
    th = math.radians(setup.incline_deg)
    travel = GRAVITY_M_PER_S2 * math.sin(th) * setup.duration_s**2 / 2
    d = st.outer_diameter_mm * MM
    pos = model.positions_m
    margin = 2 * d
    box = (
        float(pos[:, 0].min()) - margin,
        float(pos[:, 0].max()) + margin,
        -margin,
        travel + margin,
        -margin,
        float(pos[:, 2].max()) + margin,
    )
    data = stalk_data_file(
        model,
        box,
        n_atom_types=3 if rigid else 2,
        stalk_type=STALK_TYPE,
        stalk_molecule=STALK_MOL,
        anchor_type=ANCHOR_TYPE if rigid else None,
    )
    mat = study.materials
    d_s = float(np.max(model.diameters_m))
    params: dict[str, Any] = {
        "comm_cutoff_m": 1.2 * model.max_bond_length_m() + d_s,
        "skin_m": 0.1 * d_s,
        "stalk_youngs_modulus_Pa": mat.stalk_youngs_modulus_Pa,
        "steel_youngs_modulus_Pa": mat.steel_youngs_modulus_Pa,
        "stalk_poisson_ratio": mat.stalk_poisson_ratio,
        "steel_poisson_ratio": mat.steel_poisson_ratio,
        "restitution": mat.stalk_steel_restitution,
        "friction": setup.friction,
        "timestep_s": dt,
        "gravity_y": math.sin(th),
        "gravity_z": -math.cos(th),
        "steps": steps,
        "sample_every": sample_every,
        "thermo_every": max(1, steps // 10),
        "rigid": rigid,
        "seed": int(seed),
    }
    inputs = {FILES["data"]: data}
    if rigid:
        params["anchor_type"] = ANCHOR_TYPE
        inputs[FILES["bodies"]] = rigid_body_file(model, STALK_MOL)
    geometry = {
        "setup": asdict(setup),
        "representation": st.representation,
        "timestep_s": dt,
        "mass_kg": mass,
        "axial_inertia_kg_m2": inertia,
        "contact_radius_m": radius,
        "inertia_ratio": inertia / (mass * radius**2),
        "laws": laws,
        "stalk_atoms": model.n_atoms,
    }
    inputs[FILES["geometry"]] = json.dumps(geometry, indent=2, sort_keys=True) + "\n"
    return KIND.run_spec(params, inputs, outputs=(FILES["output"],))


def parse_rolling(folder: Path) -> Parsed:
    """The fitted acceleration down the incline, the contact spheres' slip and the law's answer."""
    folder = Path(folder)
    geometry = json.loads((folder / FILES["geometry"]).read_text(encoding="utf-8"))
    table = np.loadtxt(folder / FILES["output"], comments="#", ndmin=2)
    if table.shape[0] < 10 or table.shape[1] != 5:
        raise ValueError(f"{FILES['output']}: expected at least 10 rows of step t y_cm z_cm omega_x")
    t, y, z, spin = table[:, 1], table[:, 2], table[:, 3], table[:, 4]
    late = t > geometry["setup"]["settle_fraction"] * t[-1]
    c = np.polyfit(t[late], y[late], 2)
    accel = 2.0 * float(c[0])
    speed = np.polyval(np.polyder(c), t[late])
    moving = speed > 0.25 * float(speed.max())
    radius = geometry["contact_radius_m"]
    slip = 1.0 + spin[late][moving] * radius / speed[moving]
    laws = geometry["laws"]
    expected = laws["expected_m_per_s2"]
    return Parsed(
        {
            "representation": geometry["representation"],
            "acceleration_m_per_s2": accel,
            "expected_m_per_s2": expected,
            "relative_error": accel / expected - 1.0,
            "regime": laws["regime"],
            "rolling_m_per_s2": laws["rolling_m_per_s2"],
            "sliding_m_per_s2": laws["sliding_m_per_s2"],
            "critical_friction": laws["critical_friction"],
            "inertia_ratio": geometry["inertia_ratio"],
            "slip_mean": float(np.mean(slip)) if slip.size else math.nan,
            "com_z_range_m": float(z[late].max() - z[late].min()),
            "timestep_s": geometry["timestep_s"],
            "stalk_atoms": geometry["stalk_atoms"],
        }
    )


class RollingKind(RunKind):
    name = "rolling"
    template = "rolling.lmp.j2"
    files = FILES
    experiment = "rolling"

    def spec(self, study: Study | None, seed: int = 0) -> RunSpec:
        if study is None:
            raise StudyError("a rolling run needs a study")
        return rolling_spec(study, seed)

    def parse(self, folder: Path) -> Parsed:
        return parse_rolling(folder)


KIND = RollingKind()
