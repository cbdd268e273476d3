"""Run kind ``sliding_grit``: the sliding test with third-body grit between stalk and plate.

New physics in the deck (docs/wear-mechanisms.md, "third-body grit"): free hard grains (type 5,
molecule 3; diameter, density, modulus, friction and rolling friction from ``wear.grit_*``) lie on
the flat part of the plate in the strip the stalk sweeps, covering ``wear.grit_coverage`` of it,
never on a bump (a grain dropped on a cap rolls off into a valley).  The stalk is lifted to clear
them and settles onto grains and bumps under the load; everything else is the sliding kind
(same stalk, drive, load, sampling and metrics).  The grains' wall contacts and all pair contacts
are dumped; `bionic.metrics.grit` turns them into the grains' load share, their transit work on
the steel and the three-body wear beside the stalk's own Archard wear.

Limits: fixed-sphere bumps and the constant (addforce) load only (the servo plate and the mesh
path would need the lift and a grain wall on the mesh).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from bionic.engine.run import RunSpec
from bionic.errors import StudyError
from bionic.kinds.base import Parsed
from bionic.kinds.sliding import (DATA_FILE, FILES, SETUP_FILE, SlidingKind, parse_sliding, read_setup,
                                  sliding_spec)
from bionic.study import Study
from bionic.units import MM

GRIT_TYPE, GRIT_MOL, N_TYPES = 5, 3, 5
#: the sliding kind's files and the grains' dumps
GRIT_FILES = {**FILES, "contacts_grit": "contacts_grit.dump", "grit_positions": "grit_positions.dump"}
#: grains placed this far above the plate and the stalk this far above the grains [m]
GRIT_GAP_M = 0.5e-6
#: most grains a run may hold (cost and memory stay bounded)
MAX_GRAINS = 3000


def place_grit(setup: dict[str, Any], diameter_m: float, coverage: float, seed: int,
               stalk_radius_m: float) -> np.ndarray:
    """Grain centres [m] on the flat plate (z = r + gap) of the strip the stalk sweeps (its length
    x the stroke widened by its radius on both sides), not touching a bump or each other; count
    = coverage x strip area / grain footprint, seeded placement."""
    r = diameter_m / 2
    half_x = float(setup["stalk_length_m"]) / 2
    y0 = float(setup["y_start_m"])
    y_lo, y_hi = y0 - stalk_radius_m, y0 + float(setup["stroke_m"]) + stalk_radius_m
    area = 2 * half_x * (y_hi - y_lo)
    n = int(round(coverage * area / (math.pi * r * r)))
    if n > MAX_GRAINS:
        raise StudyError(f"wear.grit_coverage = {coverage}: {n} grains of {diameter_m / MM:g} mm; at most "
                         f"{MAX_GRAINS} (lower the coverage or use larger grains)")
    bumps = np.asarray(setup["bump_centres_m"], float).reshape(-1, 3)
    rb = float(setup.get("bump_radius_m") or 0.0)
    rng = np.random.default_rng(1000 + int(seed))
    grains: list[np.ndarray] = []
    attempts = 0
    while len(grains) < n and attempts < 200 * max(n, 1):
        attempts += 1
        p = np.array([rng.uniform(-half_x + r, half_x - r), rng.uniform(y_lo, y_hi), r + GRIT_GAP_M])
        if len(bumps) and np.min(np.linalg.norm(bumps - p, axis=1)) < rb + r + GRIT_GAP_M:
            continue
        if grains and np.min(np.linalg.norm(np.asarray(grains) - p, axis=1)) < 2 * r + GRIT_GAP_M:
            continue
        grains.append(p)
    if len(grains) < n:
        raise StudyError(f"wear.grit_coverage = {coverage}: only {len(grains)} of {n} grains fit on the flat "
                         f"part of the swept strip")
    return np.asarray(grains).reshape(-1, 3)


def with_atoms(data: str, centres_m: np.ndarray, diameter_m: float, density: float) -> str:
    """The read_data text with grains appended to its Atoms section (ids after the last atom) and
    the atom-type count raised to N_TYPES."""
    lines = data.split("\n")
    n_atoms_line = next(i for i, line in enumerate(lines) if line.endswith(" atoms"))
    n = int(lines[n_atoms_line].split()[0])
    types_line = next(i for i, line in enumerate(lines) if line.endswith(" atom types"))
    lines[n_atoms_line] = f"{n + len(centres_m)} atoms"
    lines[types_line] = f"{N_TYPES} atom types"
    start = lines.index("Atoms") + 2
    end = start + n
    new = [f"{n + 1 + k} {GRIT_TYPE} {float(x)!r} {float(y)!r} {float(z)!r} {float(diameter_m)!r} "
           f"{float(density)!r} {GRIT_MOL}" for k, (x, y, z) in enumerate(centres_m)]
    return "\n".join(lines[:end] + new + lines[end:])


def _table(base: list[float], grit: dict[int, float], grit_grit: float) -> list[float]:
    """A 4 x 4 row-major pair table extended to 5 x 5 with the grain rows (type 5)."""
    old = np.asarray(base, float).reshape(4, 4)
    table = np.zeros((5, 5))
    table[:4, :4] = old
    for j in range(1, 5):
        table[4, j - 1] = table[j - 1, 4] = grit.get(j, 0.0)
    table[4, 4] = grit_grit
    return [float(v) for v in table.ravel()]


def sliding_grit_spec(study: Study, seed: int = 0) -> RunSpec:
    """The sliding run of ``study`` with grit grains on the plate (see module doc)."""
    if study.plate.representation != "spheres":
        raise StudyError(f"plate.representation = {study.plate.representation!r}: the grit kind needs 'spheres'")
    if study.sliding.load_mode != "addforce":
        raise StudyError(f"sliding.load_mode = {study.sliding.load_mode!r}: the grit kind needs 'addforce'")
    base = sliding_spec(study, seed)
    wear, mat = study.wear, study.materials
    setup = json.loads(base.inputs[SETUP_FILE])
    d_g = wear.grit_diameter_mm * MM
    stalk_r = study.stalk.outer_diameter_mm * MM / 2
    grains = place_grit(setup, d_g, wear.grit_coverage, seed, stalk_r)
    plate_top = float(setup["plate"]["bump_height_m"]) if setup["plate"]["n_bumps"] else 0.0
    lift = max(0.0, d_g + GRIT_GAP_M - plate_top)
    params = dict(base.params)
    e, mu_g, mu_rg = mat.stalk_steel_restitution, wear.grit_friction, wear.grit_rolling_friction
    params.update({
        "grit": True, "n_types": N_TYPES, "grit_lift_m": lift,
        "grit_end_step": int(params["settle_steps"] + sum(s["steps"] for s in params["strokes"])),
        "youngs_Pa": [*params["youngs_Pa"], wear.grit_youngs_modulus_Pa],
        "poisson": [*params["poisson"], 0.25],
        "restitution": _table(params["restitution"], {1: e, 2: e, 3: e, 4: e}, e),
        "friction": _table(params["friction"], {1: mu_g, 2: mu_g, 3: mu_g, 4: 0.0}, mu_g),
        "rolling_friction": _table(params["rolling_friction"], {1: mu_rg, 2: mu_rg, 3: mu_rg, 4: 0.0}, mu_rg),
        "cohesion_J_per_m3": _table(params["cohesion_J_per_m3"], {}, 0.0),
    })
    setup.update({"n_grit": int(len(grains)), "grit_diameter_m": d_g, "grit_first_id": int(setup["n_stalk_atoms"])
                  + int(setup["n_bump_atoms"]) + 1, "grit_lift_m": lift, "grit_coverage": wear.grit_coverage,
                  "third_body_K_ratio": wear.third_body_K_ratio, "run_kind": SlidingGritKind.name})
    inputs = dict(base.inputs)
    inputs[DATA_FILE] = with_atoms(base.inputs[DATA_FILE], grains, d_g, wear.grit_density_kg_per_m3)
    inputs[SETUP_FILE] = json.dumps(setup, indent=2, sort_keys=True) + "\n"
    outputs = tuple(dict.fromkeys([*base.outputs, GRIT_FILES["contacts_pair"], GRIT_FILES["contacts_grit"],
                                   GRIT_FILES["grit_positions"]]))
    return KIND.run_spec(params, inputs, outputs=outputs, mesh_triangles=dict(base.mesh_triangles))


def parse_sliding_grit(folder: Path) -> Parsed:
    """The sliding metrics and tables of the run plus the grit metrics (`bionic.metrics.grit`)."""
    from bionic.metrics import grit as gm
    from bionic.metrics import sliding as sm

    folder = Path(folder)
    parsed = parse_sliding(folder)
    setup = read_setup(folder)
    schedule = sm.Schedule.from_setup(setup)
    m = parsed.metrics
    m.update(gm.grit_metrics(folder, setup, schedule.contact_steps(), schedule.contact_every * schedule.timestep_s,
                             m["steady_time_s"], m["archard_volume_m3"], GRIT_FILES))
    return parsed


class SlidingGritKind(SlidingKind):
    """The sliding kind with grit: its own template, files, spec and parse (metrics decoded alike)."""

    name = "sliding_grit"
    template = "sliding_grit.lmp.j2"
    files = GRIT_FILES
    version = 1
    headline = ("grit_grains", "grit_load_mean_N", "grit_engaged_fraction", "wear_third_body_mass_loss_mg",
                "wear_grit_total_mass_loss_mg")

    def spec(self, study: Study, seed: int = 0) -> RunSpec:
        return sliding_grit_spec(study, seed)

    def parse(self, folder: Path) -> Parsed:
        return parse_sliding_grit(folder)


KIND = SlidingGritKind()


def read_sliding_grit_metrics(folder: Path) -> dict[str, float]:
    """The metrics of a done sliding_grit run (metrics.json if current, else parsed and stored)."""
    return KIND.read(folder)
